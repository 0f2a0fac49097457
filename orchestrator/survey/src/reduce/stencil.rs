//! Finite-difference derivatives on uniformly sampled data: the 3-point (eq 6) and
//! 5-point (eq 7) second-derivative stencils, and first-derivative stencils of the
//! matching order (used to get pitch and roll accelerations from the PHINS rates), and
//! the central third difference (a vertical jerk: eq 8's cost of a timing offset).
//!
//! **Ends.** A stencil of half width `h` (1 for 3-point, 2 for 5-point) needs `h`
//! samples on each side, so for an input of length `n` the output has `n − 2h`
//! values and output sample `j` belongs to input sample `j + h`. The `h` samples at
//! each end are *dropped*, never filled by a one-sided formula or by copying: the
//! caller always knows which input sample each value belongs to.

use serde::{Deserialize, Serialize};

use super::error::ReduceError;

/// Which finite-difference stencil to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stencil {
    /// Eq 6: `(z₊₁ − 2z₀ + z₋₁)/Δt²`, error O(z⁽⁴⁾Δt²). First derivative: `(y₊₁ − y₋₁)/(2Δt)`.
    #[default]
    ThreePoint,
    /// Eq 7: `(−z₊₂ + 16z₊₁ − 30z₀ + 16z₋₁ − z₋₂)/(12Δt²)`, error O(z⁽⁶⁾Δt⁴).
    /// First derivative: `(−y₊₂ + 8y₊₁ − 8y₋₁ + y₋₂)/(12Δt)`.
    FivePoint,
}

impl Stencil {
    /// Both stencils, for comparisons.
    pub const ALL: [Stencil; 2] = [Stencil::ThreePoint, Stencil::FivePoint];

    /// Samples needed on each side of the centre (1 or 2); that many are dropped at each end.
    pub fn half_width(self) -> usize {
        match self {
            Stencil::ThreePoint => 1,
            Stencil::FivePoint => 2,
        }
    }

    /// Number of points in the stencil (3 or 5).
    pub fn points(self) -> usize {
        2 * self.half_width() + 1
    }

    /// The second-derivative taps on `z[i − h] … z[i + h]` (to be divided by Δt²).
    pub fn taps(self) -> Vec<f64> {
        match self {
            Stencil::ThreePoint => vec![1.0, -2.0, 1.0],
            Stencil::FivePoint => [-1.0, 16.0, -30.0, 16.0, -1.0]
                .iter()
                .map(|v| v / 12.0)
                .collect(),
        }
    }

    /// Short name used in tables and file names (`"3-point"`, `"5-point"`).
    pub fn label(self) -> &'static str {
        match self {
            Stencil::ThreePoint => "3-point",
            Stencil::FivePoint => "5-point",
        }
    }

    /// Second derivative of `z` sampled every `dt` seconds (eq 6 or eq 7).
    /// Returns `z.len() − 2·half_width()` values; value `j` belongs to input sample `j + half_width()`.
    pub fn second_derivative(self, z: &[f64], dt: f64) -> Result<Vec<f64>, ReduceError> {
        check(self.points(), z.len(), dt, "second-derivative stencil")?;
        let inv = 1.0 / (dt * dt);
        Ok(match self {
            Stencil::ThreePoint => z
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]) * inv)
                .collect(),
            Stencil::FivePoint => z
                .windows(5)
                .map(|w| (-w[4] + 16.0 * w[3] - 30.0 * w[2] + 16.0 * w[1] - w[0]) * (inv / 12.0))
                .collect(),
        })
    }

    /// First derivative of `y` sampled every `dt` seconds, central stencil of the same
    /// half width (and so the same dropped ends) as [`Stencil::second_derivative`].
    pub fn first_derivative(self, y: &[f64], dt: f64) -> Result<Vec<f64>, ReduceError> {
        check(self.points(), y.len(), dt, "first-derivative stencil")?;
        Ok(match self {
            Stencil::ThreePoint => y.windows(3).map(|w| (w[2] - w[0]) / (2.0 * dt)).collect(),
            Stencil::FivePoint => y
                .windows(5)
                .map(|w| (-w[4] + 8.0 * w[3] - 8.0 * w[1] + w[0]) / (12.0 * dt))
                .collect(),
        })
    }

    /// Frequency response of the second-derivative stencil at normalised angular
    /// frequency `w = 2π f Δt` (rad/sample). It is real (the stencil is symmetric) and
    /// tends to `−(w/Δt)²`, the ideal `(iω)²`, as `w → 0`.
    pub fn second_derivative_response(self, w: f64, dt: f64) -> f64 {
        match self {
            Stencil::ThreePoint => (2.0 * w.cos() - 2.0) / (dt * dt),
            Stencil::FivePoint => {
                (-2.0 * (2.0 * w).cos() + 32.0 * w.cos() - 30.0) / (12.0 * dt * dt)
            }
        }
    }

    /// Frequency response of the first-derivative stencil at `w = 2π f Δt`, divided by `i`
    /// (the stencil is antisymmetric, so its response is purely imaginary); tends to `w/Δt`.
    pub fn first_derivative_response(self, w: f64, dt: f64) -> f64 {
        match self {
            Stencil::ThreePoint => w.sin() / dt,
            Stencil::FivePoint => (8.0 * w.sin() - (2.0 * w).sin()) / (6.0 * dt),
        }
    }
}

/// Samples on each side of the centre the third difference needs (its dropped ends).
pub const THIRD_DIFFERENCE_HALF_WIDTH: usize = 2;

/// Third derivative of `z` sampled every `dt` seconds, by the central difference
/// `(z₊₂ − 2z₊₁ + 2z₋₁ − z₋₂)/(2Δt³)` (error O(z⁽⁵⁾Δt²)). Returns `z.len() − 4` values; value
/// `j` belongs to input sample `j + 2` ([`THIRD_DIFFERENCE_HALF_WIDTH`]).
pub fn third_derivative(z: &[f64], dt: f64) -> Result<Vec<f64>, ReduceError> {
    let points = 2 * THIRD_DIFFERENCE_HALF_WIDTH + 1;
    check(points, z.len(), dt, "third-difference stencil")?;
    Ok(z.windows(points)
        .map(|w| (w[4] - 2.0 * w[3] + 2.0 * w[1] - w[0]) / (2.0 * dt.powi(3)))
        .collect())
}

fn check(points: usize, len: usize, dt: f64, what: &'static str) -> Result<(), ReduceError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ReduceError::InvalidParameter {
            name: "dt",
            value: dt,
            reason: "the sample interval must be finite and positive",
        });
    }
    if len < points {
        return Err(ReduceError::TooShort {
            what,
            len,
            min: points,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Polynomial `Σ c_k t^k` and its first and second derivatives.
    fn poly(c: &[f64], t: f64) -> (f64, f64, f64) {
        let mut p = 0.0;
        let mut d1 = 0.0;
        let mut d2 = 0.0;
        for (k, &ck) in c.iter().enumerate() {
            let k = k as i32;
            p += ck * t.powi(k);
            if k >= 1 {
                d1 += ck * f64::from(k) * t.powi(k - 1);
            }
            if k >= 2 {
                d2 += ck * f64::from(k * (k - 1)) * t.powi(k - 2);
            }
        }
        (p, d1, d2)
    }

    fn max_err_on_poly(stencil: Stencil, c: &[f64], second: bool) -> f64 {
        let dt = 0.1;
        let t: Vec<f64> = (0..60).map(|i| -3.0 + dt * i as f64).collect();
        let z: Vec<f64> = t.iter().map(|&t| poly(c, t).0).collect();
        let d = if second {
            stencil.second_derivative(&z, dt).unwrap()
        } else {
            stencil.first_derivative(&z, dt).unwrap()
        };
        let h = stencil.half_width();
        assert_eq!(d.len(), z.len() - 2 * h);
        d.iter()
            .enumerate()
            .map(|(j, v)| {
                let (_, d1, d2) = poly(c, t[j + h]);
                let exact = if second { d2 } else { d1 };
                (v - exact).abs() / (1.0 + exact.abs())
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn three_point_exact_on_cubics_not_on_quartics() {
        let cubic = [0.7, -1.3, 2.1, 0.9];
        let e = max_err_on_poly(Stencil::ThreePoint, &cubic, true);
        assert!(e < 1e-9, "3-point on a cubic: {e}");
        let e = max_err_on_poly(Stencil::ThreePoint, &cubic[..3], false);
        assert!(e < 1e-9, "3-point first derivative on a quadratic: {e}");
        // degree 4: error is z''''Δt²/12 = 24·c4·0.01/12 = 0.02·c4, clearly visible
        let quartic = [0.7, -1.3, 2.1, 0.9, 1.0];
        let e = max_err_on_poly(Stencil::ThreePoint, &quartic, true);
        assert!(e > 1e-4, "3-point should not be exact on a quartic: {e}");
    }

    #[test]
    fn five_point_exact_on_quintics_not_on_sextics() {
        let quintic = [0.7, -1.3, 2.1, 0.9, -0.4, 0.25];
        let e = max_err_on_poly(Stencil::FivePoint, &quintic, true);
        assert!(e < 1e-9, "5-point on a quintic: {e}");
        let quartic = [0.7, -1.3, 2.1, 0.9, -0.4];
        let e = max_err_on_poly(Stencil::FivePoint, &quartic, false);
        assert!(e < 1e-9, "5-point first derivative on a quartic: {e}");
        let sextic = [0.7, -1.3, 2.1, 0.9, -0.4, 0.25, 1.0];
        let e = max_err_on_poly(Stencil::FivePoint, &sextic, true);
        assert!(e > 1e-6, "5-point should not be exact on a sextic: {e}");
    }

    fn sine_max_err(stencil: Stencil, dt: f64) -> f64 {
        let om = 2.0 * std::f64::consts::PI * 0.2;
        let n = (20.0 / dt) as usize;
        let z: Vec<f64> = (0..n).map(|i| (om * i as f64 * dt + 0.3).sin()).collect();
        let d = stencil.second_derivative(&z, dt).unwrap();
        let h = stencil.half_width();
        d.iter()
            .enumerate()
            .map(|(j, v)| (v + om * om * (om * (j + h) as f64 * dt + 0.3).sin()).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn five_point_error_shrinks_as_dt4_three_point_as_dt2() {
        for (stencil, order) in [(Stencil::FivePoint, 4.0), (Stencil::ThreePoint, 2.0)] {
            let errs: Vec<f64> = [0.2, 0.1, 0.05]
                .iter()
                .map(|&dt| sine_max_err(stencil, dt))
                .collect();
            for pair in errs.windows(2) {
                let measured = (pair[0] / pair[1]).log2();
                assert!(
                    (measured - order).abs() < 0.1,
                    "{stencil:?}: convergence order {measured}, expected {order} ({errs:?})"
                );
            }
        }
    }

    #[test]
    fn responses_match_the_stencils_on_a_sampled_sine() {
        // A sampled cos(w n) through a symmetric stencil comes out scaled by the response.
        let dt = 0.1;
        for stencil in Stencil::ALL {
            for w in [0.05, 0.7, 2.5] {
                let z: Vec<f64> = (0..40).map(|i| (w * i as f64).cos()).collect();
                let d = stencil.second_derivative(&z, dt).unwrap();
                let h = stencil.half_width();
                let r = stencil.second_derivative_response(w, dt);
                for (j, v) in d.iter().enumerate() {
                    assert!((v - r * (w * (j + h) as f64).cos()).abs() < 1e-9 * (1.0 + r.abs()));
                }
                let d1 = stencil.first_derivative(&z, dt).unwrap();
                let r1 = stencil.first_derivative_response(w, dt);
                for (j, v) in d1.iter().enumerate() {
                    // d/dt cos → −sin scaled by the response
                    let expect = -r1 * (w * (j + h) as f64).sin();
                    assert!((v - expect).abs() < 1e-9 * (1.0 + r1.abs()));
                }
            }
        }
    }

    #[test]
    fn third_difference_exact_on_quartics_not_on_quintics() {
        let dt = 0.1;
        let t: Vec<f64> = (0..60).map(|i| -3.0 + dt * i as f64).collect();
        // z⃛ of Σ c_k t^k.
        let third = |c: &[f64], t: f64| -> f64 {
            (3..c.len())
                .map(|k| c[k] * (k * (k - 1) * (k - 2)) as f64 * t.powi(k as i32 - 3))
                .sum()
        };
        let max_err = |c: &[f64]| {
            let z: Vec<f64> = t.iter().map(|&t| poly(c, t).0).collect();
            let d = third_derivative(&z, dt).unwrap();
            assert_eq!(d.len(), z.len() - 2 * THIRD_DIFFERENCE_HALF_WIDTH);
            d.iter()
                .enumerate()
                .map(|(j, v)| {
                    let exact = third(c, t[j + THIRD_DIFFERENCE_HALF_WIDTH]);
                    (v - exact).abs() / (1.0 + exact.abs())
                })
                .fold(0.0, f64::max)
        };
        let quartic = [0.7, -1.3, 2.1, 0.9, -0.4];
        assert!(max_err(&quartic) < 1e-8, "{}", max_err(&quartic));
        // degree 5: error is z⁽⁵⁾Δt²/4 = 120·c5·0.01/4 = 0.3·c5
        let quintic = [0.7, -1.3, 2.1, 0.9, -0.4, 1.0];
        assert!(max_err(&quintic) > 1e-3, "{}", max_err(&quintic));
        assert!(matches!(
            third_derivative(&[1.0; 4], dt),
            Err(ReduceError::TooShort { len: 4, min: 5, .. })
        ));
    }

    #[test]
    fn too_short_and_bad_dt_are_errors() {
        assert!(matches!(
            Stencil::FivePoint.second_derivative(&[1.0; 4], 0.1),
            Err(ReduceError::TooShort { len: 4, min: 5, .. })
        ));
        assert!(matches!(
            Stencil::ThreePoint.first_derivative(&[1.0; 2], 0.1),
            Err(ReduceError::TooShort { len: 2, min: 3, .. })
        ));
        assert!(Stencil::ThreePoint
            .second_derivative(&[1.0; 3], 0.1)
            .is_ok());
        for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Stencil::ThreePoint.second_derivative(&[1.0; 5], dt),
                Err(ReduceError::InvalidParameter { name: "dt", .. })
            ));
        }
    }
}
