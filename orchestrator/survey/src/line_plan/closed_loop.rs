//! What the closed loop adds to a depth setpoint's in-band jerk: the vehicle does not fly the
//! setpoint, it flies the loop's response to it (the PD law of eq 9 on the observer's estimate,
//! eqs 13–15, driving the heave of eq 10), plus the loop's response to the depth sensor's and
//! the DVL's white noise. At constant depth the second term is all the jerk there is, and eq 8
//! on it is the whole gap between the stationary noise floor and a flight (docs/plan.md).
//!
//! The loop is linearised about `ż = 0` (the quadratic drags α, α′ drop out; the constant
//! buoyancies γ, γ′ only offset the depth), saturation ignored. State `x = (z, ż, ẑ, v̂)`:
//!
//! ```text
//! z̈  = β ż + τ                              (eq 10, vehicle)
//! ẑ' = v̂ + L1 (z + n_z − ẑ)                 (eq 14)
//! v̂' = β′ v̂ + τ + L2 (ż + n_v − v̂)          (eq 15)
//! τ  = C1 (z_goal − ẑ) + C2 v̂               (eq 9)
//! ```
//!
//! The setpoint is held over each sample interval (the master's zero-order hold), so the
//! tracked depth is exact for the linear loop: `x_{k+1} = Φ x_k + Γ z_goal_k` with
//! `[Φ Γ; 0 1] = exp([A B; 0 0] Δt)`. The noise `n_z` (σ_z) and `n_v` (σ_v = dvl_sigma +
//! dvl_fraction · speed) is white per sample and held; its jerk variance through the
//! reduction's zero-phase Butterworth `B` and third difference `D3` is
//! `σ² (1/π) ∫₀^π |H(iω/Δt)|² sinc²(ω/2π) |B(ω)|⁴ |D3(ω)|² dω`.

use nalgebra::{Complex, Matrix4, SMatrix, Vector4};

use crate::reduce::noise::simpson;
use crate::reduce::Butterworth;
use crate::survey::runner::{CONTROLLER, SENSORS, VEHICLE};
use crate::survey::sensors::{boolean_parameter, real_parameters};
use crate::survey::{SensorParams, SurveyError};
use drape_engine::System;

/// The linearised loop's parameters, as the shipped system sets them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoop {
    /// Vehicle linear drag β (the Vehicle's `beta`), 1/s.
    pub beta: f64,
    /// Estimator's β′ (`beta_p`), 1/s.
    pub beta_p: f64,
    /// PD gains C1 (1/s²), C2 (1/s) of eq 9.
    pub c1: f64,
    pub c2: f64,
    /// Observer gains L1, L2 of eqs 14–15, 1/s.
    pub l1: f64,
    pub l2: f64,
    /// Depth sensor σ_z, m (white per sample).
    pub depth_sigma: f64,
    /// DVL σ_v = dvl_sigma + dvl_per_speed · speed, m/s (white per sample).
    pub dvl_sigma: f64,
    pub dvl_per_speed: f64,
    /// Sample interval, s.
    pub dt: f64,
}

/// Why the loop cannot be modelled.
#[derive(Debug, thiserror::Error)]
pub enum ClosedLoopError {
    #[error(transparent)]
    Parameters(#[from] SurveyError),
    /// A flag of the system that this linear model does not cover.
    #[error("the closed-loop prediction models the estimator on with explicit gains c1, c2; the system sets {0}")]
    Unmodelled(&'static str),
    /// The loop's parameters make it unstable (or not finite): no stationary response.
    #[error("the closed loop (c1 = {c1}, c2 = {c2}, l1 = {l1}, l2 = {l2}, beta = {beta}) is not stable: no prediction")]
    Unstable {
        c1: f64,
        c2: f64,
        l1: f64,
        l2: f64,
        beta: f64,
    },
}

impl ClosedLoop {
    /// The loop of `system` (no overrides) with the sensors `sensors` (σ_z, sample rate).
    pub fn read(system: &System, sensors: &SensorParams) -> Result<ClosedLoop, ClosedLoopError> {
        if boolean_parameter(system, CONTROLLER, &[], "gains_from_design")? {
            return Err(ClosedLoopError::Unmodelled(
                "controller.gains_from_design = true",
            ));
        }
        if !boolean_parameter(system, CONTROLLER, &[], "estimator_enabled")? {
            return Err(ClosedLoopError::Unmodelled(
                "controller.estimator_enabled = false",
            ));
        }
        let [beta_p, c1, c2, l1, l2] =
            real_parameters(system, CONTROLLER, &[], ["beta_p", "c1", "c2", "l1", "l2"])?;
        let [beta] = real_parameters(system, VEHICLE, &[], ["beta"])?;
        let [dvl, fraction] = real_parameters(system, SENSORS, &[], ["dvl_sigma", "dvl_fraction"])?;
        // The DVL's σ grows with |v| (or |ż| alone); at ż ≈ 0 that is the speed or nothing.
        let of_speed = boolean_parameter(system, SENSORS, &[], "dvl_fraction_of_speed")?;
        let lp = ClosedLoop {
            beta,
            beta_p,
            c1,
            c2,
            l1,
            l2,
            depth_sigma: sensors.depth_sigma,
            dvl_sigma: dvl,
            dvl_per_speed: if of_speed { fraction } else { 0.0 },
            dt: 1.0 / sensors.sample_rate,
        };
        lp.check()?;
        Ok(lp)
    }

    /// The loop matrix `A` of `ẋ = A x + b_goal z_goal + b_z n_z + b_v n_v`.
    fn a(&self) -> Matrix4<f64> {
        let (c1, c2, l1, l2) = (self.c1, self.c2, self.l1, self.l2);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            0.0, self.beta, -c1, c2,
            l1, 0.0, -l1, 1.0,
            0.0, l2, -c1, self.beta_p - l2 + c2,
        );
        a
    }

    fn b_goal(&self) -> Vector4<f64> {
        Vector4::new(0.0, self.c1, 0.0, self.c1)
    }

    /// Stable: every eigenvalue of `A` in the left half plane (and all finite).
    fn check(&self) -> Result<(), ClosedLoopError> {
        let a = self.a();
        let stable = a.iter().all(|x| x.is_finite())
            && self.dt > 0.0
            && a.complex_eigenvalues().iter().all(|e| e.re < 0.0);
        if stable {
            Ok(())
        } else {
            Err(ClosedLoopError::Unstable {
                c1: self.c1,
                c2: self.c2,
                l1: self.l1,
                l2: self.l2,
                beta: self.beta,
            })
        }
    }

    /// The depth the loop flies for setpoint `goal` (one value per sample, held), from rest on
    /// `goal[0]`.
    pub fn track(&self, goal: &[f64]) -> Vec<f64> {
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(self.a() * self.dt));
        m.fixed_view_mut::<4, 1>(0, 4)
            .copy_from(&(self.b_goal() * self.dt));
        let e = m.exp();
        let phi: Matrix4<f64> = e.fixed_view::<4, 4>(0, 0).into();
        let gamma: Vector4<f64> = e.fixed_view::<4, 1>(0, 4).into();
        let g0 = goal.first().copied().unwrap_or(0.0);
        let mut x = Vector4::new(g0, 0.0, g0, 0.0);
        goal.iter()
            .map(|&g| {
                let z = x[0];
                x = phi * x + gamma * g;
                z
            })
            .collect()
    }

    /// rms of the in-band jerk (through `filter` and the third difference) of the depth the
    /// loop flies at `speed` m/s in response to the sensors' noise alone, m/s³.
    pub fn noise_jerk(&self, filter: &Butterworth, speed: f64) -> f64 {
        let a = self.a().map(|x| Complex::new(x, 0.0));
        let dvl = self.dvl_sigma + self.dvl_per_speed * speed;
        let (s_z, s_v) = (self.depth_sigma.powi(2), dvl.powi(2));
        let dt3 = self.dt.powi(3);
        let density = |w: f64| {
            if w == 0.0 {
                return 0.0;
            }
            let s = Complex::new(0.0, w / self.dt);
            let m = Matrix4::<Complex<f64>>::identity() * s - a;
            let Some(inv) = m.try_inverse() else {
                return f64::NAN;
            };
            // Columns 2 and 3 of (sI − A)⁻¹ carry n_z (gain L1) and n_v (gain L2) to z.
            let hz = (inv[(0, 2)] * self.l1).norm_sqr();
            let hv = (inv[(0, 3)] * self.l2).norm_sqr();
            let half = w / 2.0;
            let sinc2 = (half.sin() / half).powi(2);
            let b4 = filter.magnitude_at(w).powi(4);
            let d3 = ((2.0 * w).sin() - 2.0 * w.sin()) / dt3;
            (s_z * hz + s_v * hv) * sinc2 * b4 * d3 * d3
        };
        simpson(density).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::butter::DEFAULT_ORDER;
    use crate::reduce::stencil::third_derivative;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// The shipped defaults: Table I's β, the estimator's 0.9 β, the designed gains, the
    /// sensors' σ at 1 m/s.
    fn shipped() -> ClosedLoop {
        ClosedLoop {
            beta: -0.1532,
            beta_p: 0.9 * -0.1532,
            c1: 0.04,
            c2: -(0.28 - 0.1532),
            l1: 28.12,
            l2: 1.406,
            depth_sigma: 24e-9 * 4000.0,
            dvl_sigma: 0.002,
            dvl_per_speed: 0.004,
            dt: 0.1,
        }
    }

    fn filter() -> Butterworth {
        Butterworth::lowpass(DEFAULT_ORDER, 0.1, 10.0).unwrap()
    }

    #[test]
    fn a_held_step_is_tracked_without_steady_error_and_a_ramp_lags_by_the_loop_s_constant() {
        let lp = shipped();
        let step: Vec<f64> = (0..3000).map(|k| if k < 10 { 0.0 } else { 1.0 }).collect();
        let z = lp.track(&step);
        assert!((z[2999] - 1.0).abs() < 1e-9, "{}", z[2999]);
        // ζ = 0.7 about the designed ω_n: an overshoot of a few per cent, not more.
        let peak = z.iter().copied().fold(f64::MIN, f64::max);
        assert!(peak > 1.0 && peak < 1.1, "{peak}");
        // A ramp r t: the loop settles at a constant lag; for this type-1 loop (the PD's D
        // term acts on ż, not on the error) it is r·(−β − C2)/C1 = r·2ζ/ω_n.
        let r = 0.01;
        let ramp: Vec<f64> = (0..6000).map(|k| r * k as f64 * 0.1).collect();
        let z = lp.track(&ramp);
        let lag = ramp[5999] - z[5999];
        let expect = r * (-lp.beta - lp.c2) / lp.c1;
        assert!(
            (lag - expect).abs() < 0.01 * expect + r * 0.1,
            "{lag} vs {expect}"
        );
    }

    /// Monte Carlo of the same linear loop, discretised finely and driven by held white
    /// noise, through the reduction's filter and stencil: its in-band jerk rms agrees with
    /// the spectral integral.
    #[test]
    fn noise_jerk_matches_a_monte_carlo_of_the_linear_loop() {
        let lp = shipped();
        let predicted = lp.noise_jerk(&filter(), 1.0);
        let sub = 10;
        let h = lp.dt / sub as f64;
        let a = lp.a();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let (nz, nv) = (
            Normal::new(0.0, lp.depth_sigma).unwrap(),
            Normal::new(0.0, lp.dvl_sigma + lp.dvl_per_speed).unwrap(),
        );
        let n = 200_000;
        let mut x = Vector4::zeros();
        let mut z = Vec::with_capacity(n);
        for _ in 0..n {
            z.push(x[0]);
            let b = Vector4::new(
                0.0,
                0.0,
                lp.l1 * nz.sample(&mut rng),
                lp.l2 * nv.sample(&mut rng),
            );
            for _ in 0..sub {
                // RK4 of the linear loop with the held noise.
                let f = |x: &Vector4<f64>| a * x + b;
                let k1 = f(&x);
                let k2 = f(&(x + k1 * (h / 2.0)));
                let k3 = f(&(x + k2 * (h / 2.0)));
                let k4 = f(&(x + k3 * h));
                x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
        }
        let zf = filter().filtfilt(&z).unwrap();
        let j = third_derivative(&zf[1000..n - 1000], lp.dt).unwrap();
        let rms = (j.iter().map(|v| v * v).sum::<f64>() / j.len() as f64).sqrt();
        let rel = (rms - predicted).abs() / predicted;
        assert!(
            rel < 0.03,
            "Monte Carlo {rms} vs spectral {predicted} ({rel})"
        );
        // The DVL dominates: without it the jerk drops by two orders of magnitude.
        let quiet = ClosedLoop {
            dvl_sigma: 0.0,
            dvl_per_speed: 0.0,
            ..lp
        }
        .noise_jerk(&filter(), 1.0);
        assert!(quiet < predicted / 50.0, "{quiet} vs {predicted}");
    }

    #[test]
    fn an_unstable_loop_is_refused_naming_its_gains() {
        let bad = ClosedLoop {
            c2: 1.0,
            ..shipped()
        };
        let e = bad.check().unwrap_err().to_string();
        assert!(e.contains("c2 = 1") && e.contains("not stable"), "{e}");
        assert!(shipped().check().is_ok());
    }
}
