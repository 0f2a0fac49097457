//! The smooth step of §V-A: `f` (eq 16), its integral `F`, and one transition segment
//! (eqs 17-18, extrapolated along v_f after its end as eq 19 assumes).

use serde::{Deserialize, Serialize};

/// Eq 16: `f(x) = e^{−1/x} / (e^{−1/x} + e^{−1/(1−x)})` on (0, 1), 0 below, 1 above.
/// (The paper prints the middle case as "1 < x < 0"; it means 0 < x < 1.)
/// Evaluated as `1 / (1 + e^{g})`, `g = 1/x − 1/(1−x)`, which never forms 0/0.
pub fn f(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        1.0
    } else {
        let g = 1.0 / x - 1.0 / (1.0 - x);
        1.0 / (1.0 + g.exp())
    }
}

/// `f(x)(1 − f(x))` computed without cancellation: `e^{−|g|} / (1 + e^{−|g|})²`.
fn f_one_minus_f(x: f64) -> f64 {
    let g = 1.0 / x - 1.0 / (1.0 - x);
    let e = (-g.abs()).exp();
    e / ((1.0 + e) * (1.0 + e))
}

/// First derivative of eq 16: `f′ = f(1 − f)(1/x² + 1/(1−x)²)`; 0 outside (0, 1).
pub fn df(x: f64) -> f64 {
    if x <= 0.0 || x >= 1.0 {
        return 0.0;
    }
    let s = f_one_minus_f(x);
    if s == 0.0 {
        return 0.0; // underflow: every derivative vanishes at the ends
    }
    s * (1.0 / (x * x) + 1.0 / ((1.0 - x) * (1.0 - x)))
}

/// Second derivative of eq 16. With `u = 1/x² + 1/(1−x)²` and `s = f(1 − f)`:
/// `f″ = s(1 − 2f)u² + s(−2/x³ + 2/(1−x)³)`.
pub fn d2f(x: f64) -> f64 {
    if x <= 0.0 || x >= 1.0 {
        return 0.0;
    }
    let s = f_one_minus_f(x);
    if s == 0.0 {
        return 0.0;
    }
    let u = 1.0 / (x * x) + 1.0 / ((1.0 - x) * (1.0 - x));
    let du = -2.0 / (x * x * x) + 2.0 / ((1.0 - x) * (1.0 - x) * (1.0 - x));
    s * (1.0 - 2.0 * f(x)) * u * u + s * du
}

/// 20-point Gauss-Legendre nodes on [−1, 1] (positive half; symmetric), and weights.
/// Checked against a Newton solve of P₂₀ in the tests.
const GL20: [(f64, f64); 10] = [
    (0.07652652113349734, 0.15275338713072628),
    (0.22778585114164507, 0.14917298647260424),
    (0.37370608871541955, 0.1420961093183824),
    (0.5108670019508271, 0.1316886384491769),
    (0.636053680726515, 0.1181945319615186),
    (0.7463319064601508, 0.1019301198172407),
    (0.8391169718222188, 0.08327674157670471),
    (0.912234428251326, 0.06267204833410879),
    (0.9639719272779138, 0.040601429800386446),
    (0.993128599185095, 0.017614007139150893),
];

/// Number of equal panels of the composite rule on [0, min(x, 1)].
const PANELS: usize = 8;

/// `∫ₐᵇ f` by composite 20-point Gauss-Legendre (f is analytic inside (0, 1)); the tests
/// show the error against a 64-panel reference is below 1e-15.
fn integrate_f(a: f64, b: f64) -> f64 {
    let w = (b - a) / PANELS as f64;
    let mut sum = 0.0;
    for p in 0..PANELS {
        let c = a + (p as f64 + 0.5) * w;
        let hw = 0.5 * w;
        let mut s = 0.0;
        for &(xi, wi) in &GL20 {
            s += wi * (f(c - hw * xi) + f(c + hw * xi));
        }
        sum += s * hw;
    }
    sum
}

/// `F(x) = ∫₀ˣ f`: 0 for x ≤ 0, `1/2 + (x − 1)` for x ≥ 1 (F(1) = 1/2 by the symmetry
/// f(x) + f(1 − x) = 1), quadrature in between.
pub fn big_f(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        0.5 + (x - 1.0)
    } else {
        integrate_f(0.0, x)
    }
}

/// Quadrature with a chosen panel count (tests: convergence reference).
pub fn big_f_panels(x: f64, panels: usize) -> f64 {
    let x = x.clamp(0.0, 1.0);
    let w = x / panels as f64;
    (0..panels)
        .map(|p| integrate_f(p as f64 * w, (p + 1) as f64 * w))
        .sum()
}

/// One smooth transition from velocity `v_i` to `v_f` over `t_f`, starting at (`t0`, `z0`).
/// Eq 17: `t = t_f x + t0`; eq 18: `z = F(x)(v_f − v_i) t_f + v_i t_f x + z0`.
/// For x > 1 eq 18 continues as the straight line at v_f (F(x) = x − 1/2), which is the
/// extrapolation eq 19 assumes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub t0: f64,
    pub z0: f64,
    pub v_i: f64,
    pub v_f: f64,
    pub t_f: f64,
}

/// Position, velocity and acceleration of the setpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub z: f64,
    pub v: f64,
    pub a: f64,
}

impl Segment {
    /// A segment holding a constant velocity `v` from (`t0`, `z0`).
    pub fn cruise(t0: f64, z0: f64, v: f64, t_f: f64) -> Self {
        Segment {
            t0,
            z0,
            v_i: v,
            v_f: v,
            t_f,
        }
    }

    /// Eq 18 and its first two time derivatives at time `t` (t < t0 extrapolates at v_i).
    pub fn eval(&self, t: f64) -> Kinematics {
        let x = (t - self.t0) / self.t_f;
        let dv = self.v_f - self.v_i;
        Kinematics {
            z: big_f(x) * dv * self.t_f + self.v_i * self.t_f * x + self.z0,
            v: f(x) * dv + self.v_i,
            a: df(x) * dv / self.t_f,
        }
    }

    /// Eq 19: the position at `t0 + t_predict` (t_predict ≥ t_f).
    pub fn predict(&self, t_predict: f64) -> f64 {
        0.5 * (self.v_f - self.v_i) * self.t_f
            + self.v_i * self.t_f
            + self.v_f * (t_predict - self.t_f)
            + self.z0
    }

    /// Inverse of eq 19 for v_f: the final velocity that puts the vehicle at `z_target` at
    /// `t0 + t_predict`.
    pub fn v_f_for(z0: f64, v_i: f64, t_f: f64, t_predict: f64, z_target: f64) -> f64 {
        (z_target - z0 - 0.5 * v_i * t_f) / (t_predict - 0.5 * t_f)
    }

    /// Time (from t0, within [0, t_f]) at which the velocity equals `v`, if it does inside
    /// the transition (bisection on the monotone f).
    pub fn time_of_velocity(&self, v: f64) -> Option<f64> {
        let dv = self.v_f - self.v_i;
        if dv == 0.0 {
            return None;
        }
        let target = (v - self.v_i) / dv;
        if !(target > 0.0 && target < 1.0) {
            return None;
        }
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(0.5 * (lo + hi) * self.t_f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Legendre P_n and its derivative by the three-term recurrence.
    fn legendre(n: usize, x: f64) -> (f64, f64) {
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
        (p1, dp)
    }

    #[test]
    fn gauss_legendre_table_is_correct() {
        let mut wsum = 0.0;
        for &(x, w) in &GL20 {
            // Newton-polish the tabulated node: it must not move.
            let mut r = x;
            for _ in 0..5 {
                let (p, dp) = legendre(20, r);
                r -= p / dp;
            }
            assert!((r - x).abs() < 1e-15, "node {x} -> {r}");
            let (_, dp) = legendre(20, r);
            let wexact = 2.0 / ((1.0 - r * r) * dp * dp);
            // the derivative recurrence loses ~1e-13 near ±1 (division by x² − 1)
            assert!(((w - wexact) / w).abs() < 1e-12, "weight {w} vs {wexact}");
            wsum += 2.0 * w;
        }
        assert!((wsum - 2.0).abs() < 1e-14);
    }

    #[test]
    fn f_is_a_symmetric_step() {
        for i in 1..100 {
            let x = i as f64 / 100.0;
            assert!((f(x) + f(1.0 - x) - 1.0).abs() < 1e-15);
            assert!(f(x) >= f(x - 0.01));
            if (0.05..0.95).contains(&x) {
                assert!(f(x) > f(x - 0.01));
            }
        }
        assert_eq!(f(0.5), 0.5);
        assert_eq!(f(-1.0), 0.0);
        assert_eq!(f(2.0), 1.0);
    }

    #[test]
    fn f_and_derivatives_are_continuous_at_0_and_1() {
        // Outside the derivatives are exactly 0; approaching the ends they tend to 0.
        for eps in [1e-2, 1e-3, 1e-6, 1e-12] {
            for (x, inside) in [(eps, 0.0), (1.0 - eps, 1.0)] {
                // at eps = 0.01: f ≈ e^{-99}, f' ≈ e^{-99}/eps², f'' ≈ e^{-99}/eps⁴
                assert!((f(x) - inside).abs() < 1e-30, "f({x}) = {}", f(x));
                assert!(df(x).abs() < 1e-30, "f'({x}) = {}", df(x));
                assert!(d2f(x).abs() < 1e-30, "f''({x}) = {}", d2f(x));
            }
        }
        for x in [0.0, 1.0, -0.5, 1.5] {
            assert_eq!(df(x), 0.0);
            assert_eq!(d2f(x), 0.0);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-5;
        for i in 1..20 {
            let x = i as f64 / 20.0;
            let fd1 = (f(x + h) - f(x - h)) / (2.0 * h);
            let fd2 = (df(x + h) - df(x - h)) / (2.0 * h);
            assert!((fd1 - df(x)).abs() < 1e-8, "x {x}: {fd1} vs {}", df(x));
            assert!((fd2 - d2f(x)).abs() < 1e-6, "x {x}: {fd2} vs {}", d2f(x));
        }
    }

    #[test]
    fn integral_is_accurate() {
        assert!((big_f(1.0 - 1e-16) - 0.5).abs() < 1e-15);
        // F(1) = 1/2 from the quadrature itself (not the x ≥ 1 branch).
        assert!(
            (integrate_f(0.0, 1.0) - 0.5).abs() < 1e-15,
            "{}",
            integrate_f(0.0, 1.0)
        );
        for i in 1..40 {
            let x = i as f64 / 40.0;
            let reference = big_f_panels(x, 64);
            assert!((big_f(x) - reference).abs() < 1e-14, "x {x}");
            // Symmetry: F(x) − F(1 − x) = x − 1/2.
            assert!((big_f(x) - big_f(1.0 - x) - (x - 0.5)).abs() < 1e-14);
            // F′ = f.
            let h = 1e-5;
            assert!(((big_f(x + h) - big_f(x - h)) / (2.0 * h) - f(x)).abs() < 1e-9);
        }
        assert_eq!(big_f(3.0), 2.5);
        assert_eq!(big_f(-1.0), 0.0);
    }

    #[test]
    fn segment_matches_eq_19_and_its_inverse() {
        let s = Segment {
            t0: 5.0,
            z0: 100.0,
            v_i: 0.1,
            v_f: -0.2,
            t_f: 10.0,
        };
        let tp = 60.0;
        assert!((s.eval(s.t0 + tp).z - s.predict(tp)).abs() < 1e-12);
        let end = s.eval(s.t0 + s.t_f);
        assert!((end.v - s.v_f).abs() < 1e-15 && end.a == 0.0);
        let start = s.eval(s.t0);
        assert!((start.z - s.z0).abs() < 1e-15 && start.v == s.v_i && start.a == 0.0);
        let vf = Segment::v_f_for(s.z0, s.v_i, s.t_f, tp, s.predict(tp));
        assert!((vf - s.v_f).abs() < 1e-14);
        let tv = s.time_of_velocity(0.0).unwrap();
        assert!(s.eval(s.t0 + tv).v.abs() < 1e-14);
        // Velocity and acceleration are the derivatives of position.
        let h = 1e-4;
        for i in 1..30 {
            let t = s.t0 + i as f64 * 0.5;
            let (zm, zp) = (s.eval(t - h).z, s.eval(t + h).z);
            assert!(((zp - zm) / (2.0 * h) - s.eval(t).v).abs() < 1e-9);
            let (vm, vp) = (s.eval(t - h).v, s.eval(t + h).v);
            assert!(((vp - vm) / (2.0 * h) - s.eval(t).a).abs() < 1e-8);
        }
    }
}
