//! Vehicle physics: heave (eq 10) and pitch (eq 11) of the paper, Table I defaults.
//! Pure Rust, no FFI. Sign conventions: see `docs/conventions.md`.
//!
//! * `z` is depth, positive down; `z_dot > 0` is sinking.
//! * `tau` is the controller's commanded acceleration (m/s²), positive down.
//! * `gamma` is the net buoyancy acceleration: negative means positively buoyant (rises when `tau = 0`).
//! * `theta` is pitch (rad), positive nose up; `theta_eq` is wrapped to (-π, π].
//!
//! Eq 10 prints `α|ż|`, but α is in m⁻¹ and eq 13 (the same model inside the estimator)
//! has `α|ż|ż`: only the quadratic drag is dimensionally consistent, so we implement it.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Degrees to radians.
pub const DEG: f64 = PI / 180.0;

/// Table I of the paper, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Nonlinear (quadratic) drag α, 1/m.
    pub alpha: f64,
    /// Linear drag β, 1/s.
    pub beta: f64,
    /// Net buoyancy γ, m/s² (negative: positively buoyant).
    pub gamma: f64,
    /// Equilibrium pitch θ_eq, rad (Table I: 354° = −6°).
    pub theta_eq: f64,
    /// Righting moment k1, 1/s².
    pub k1: f64,
    /// Damping moment k2, 1/s.
    pub k2: f64,
    /// Acceleration moment k3, rad/m (Table I: −50°/m).
    pub k3: f64,
    /// Velocity moment k4, rad/(m·s) (Table I: 3°/(m·s)).
    pub k4: f64,
    /// Horizontal speed u, m/s (the paper assumes it constant).
    pub u: f64,
}

impl Params {
    /// Table I (and u = 1 m/s), also the FMU's start values.
    pub const DEFAULT: Params = Params {
        alpha: -0.6118,
        beta: -0.1532,
        gamma: -2.175e-3,
        theta_eq: -6.0 * DEG,
        k1: -1.0,
        k2: -2.0,
        k3: -50.0 * DEG,
        k4: 3.0 * DEG,
        u: 1.0,
    };
}

impl Default for Params {
    fn default() -> Self {
        Params::DEFAULT
    }
}

/// The vehicle's continuous state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    pub x: f64,
    pub z: f64,
    pub z_dot: f64,
    pub theta: f64,
    pub theta_dot: f64,
}

/// Time derivatives of [`State`] plus the accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derivatives {
    pub x_dot: f64,
    pub z_dot: f64,
    pub z_ddot: f64,
    pub theta_dot: f64,
    pub theta_ddot: f64,
}

/// Wrap an angle to (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    // Fast path for |a| < 2π (every RK4 substep): `rem_euclid` is `a % 2π`, plus 2π if
    // negative, and `a % 2π = a` exactly here, so skipping the `fmod` gives the same bits.
    let mut w = if a.abs() < 2.0 * PI {
        if a < 0.0 {
            a + 2.0 * PI
        } else {
            a
        }
    } else {
        a.rem_euclid(2.0 * PI)
    };
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

impl Params {
    /// Heave acceleration, eq 10 with quadratic drag: z̈ = α|ż|ż + βż + γ + τ.
    pub fn heave_accel(&self, z_dot: f64, tau: f64) -> f64 {
        self.alpha * z_dot.abs() * z_dot + self.beta * z_dot + self.gamma + tau
    }

    /// Pitch acceleration, eq 11: θ̈ = k1(θ − θ_eq) + k2θ̇ + k3z̈ + k4ż.
    pub fn pitch_accel(&self, theta: f64, theta_dot: f64, z_dot: f64, z_ddot: f64) -> f64 {
        self.k1 * wrap_angle(theta - self.theta_eq)
            + self.k2 * theta_dot
            + self.k3 * z_ddot
            + self.k4 * z_dot
    }

    /// Full right-hand side at a state under a held command `tau`.
    pub fn derivatives(&self, s: &State, tau: f64) -> Derivatives {
        let z_ddot = self.heave_accel(s.z_dot, tau);
        let theta_ddot = self.pitch_accel(s.theta, s.theta_dot, s.z_dot, z_ddot);
        Derivatives {
            x_dot: self.u,
            z_dot: s.z_dot,
            z_ddot,
            theta_dot: s.theta_dot,
            theta_ddot,
        }
    }

    /// Terminal heave velocity under a constant `tau`: the root of α|v|v + βv + γ + τ = 0.
    /// Closed form of the quadratic on the branch whose sign matches the root.
    pub fn terminal_velocity(&self, tau: f64) -> f64 {
        let c = self.gamma + tau;
        // f(v) = α|v|v + βv + c is strictly decreasing for α, β < 0, so the sign of
        // the root is the sign of c (f(0) = c).
        let s = if c >= 0.0 { 1.0 } else { -1.0 };
        // On that branch: s·α v² + β v + c = 0.
        let a = s * self.alpha;
        if a == 0.0 {
            return -c / self.beta;
        }
        let disc = self.beta * self.beta - 4.0 * a * c;
        // Numerically stable root selection (Numerical Recipes 5.6).
        let q = -0.5 * (self.beta + self.beta.signum() * disc.sqrt());
        let r1 = q / a;
        let r2 = c / q;
        if r1 * s >= 0.0 && (r2 * s < 0.0 || r1.abs() < r2.abs()) {
            r1
        } else {
            r2
        }
    }

    /// Steady pitch for a constant heave velocity `v` (z̈ = θ̇ = θ̈ = 0 in eq 11).
    pub fn steady_pitch(&self, v: f64) -> f64 {
        self.theta_eq - self.k4 * v / self.k1
    }
}

/// Default maximum RK4 substep, s: 4 substeps per 0.1 s step instead of 10 at 0.01 s, which
/// moves the gravimeter output by at most 0.0021 mGal on the default survey (the budget is
/// 0.01 mGal; docs/vehicle.md, "Integration").
pub const DEFAULT_SUBSTEP: f64 = 0.025;

/// Vehicle integrator: fixed-substep classical RK4 with the command held over the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    pub params: Params,
    pub state: State,
    /// Maximum RK4 substep, s.
    pub substep: f64,
}

impl Vehicle {
    pub fn new(params: Params, state: State, substep: f64) -> Self {
        Vehicle {
            params,
            state,
            substep,
        }
    }

    fn rk4(&self, s: &State, tau: f64, h: f64) -> State {
        let p = &self.params;
        let add = |s: &State, d: &Derivatives, k: f64| State {
            x: s.x + k * d.x_dot,
            z: s.z + k * d.z_dot,
            z_dot: s.z_dot + k * d.z_ddot,
            theta: s.theta + k * d.theta_dot,
            theta_dot: s.theta_dot + k * d.theta_ddot,
        };
        let k1 = p.derivatives(s, tau);
        let k2 = p.derivatives(&add(s, &k1, h / 2.0), tau);
        let k3 = p.derivatives(&add(s, &k2, h / 2.0), tau);
        let k4 = p.derivatives(&add(s, &k3, h), tau);
        let c = h / 6.0;
        State {
            x: s.x + c * (k1.x_dot + 2.0 * k2.x_dot + 2.0 * k3.x_dot + k4.x_dot),
            z: s.z + c * (k1.z_dot + 2.0 * k2.z_dot + 2.0 * k3.z_dot + k4.z_dot),
            z_dot: s.z_dot + c * (k1.z_ddot + 2.0 * k2.z_ddot + 2.0 * k3.z_ddot + k4.z_ddot),
            theta: s.theta
                + c * (k1.theta_dot + 2.0 * k2.theta_dot + 2.0 * k3.theta_dot + k4.theta_dot),
            theta_dot: s.theta_dot
                + c * (k1.theta_ddot + 2.0 * k2.theta_ddot + 2.0 * k3.theta_ddot + k4.theta_ddot),
        }
    }

    /// Advance by `h` seconds with `tau` held, using `ceil(h / substep)` equal RK4 substeps.
    /// Equal substeps make the result independent of how a long interval is split into
    /// communication steps whenever each step is a whole number of substeps.
    pub fn advance(&mut self, tau: f64, h: f64) {
        if h <= 0.0 {
            return;
        }
        let n = (h / self.substep - 1e-9).ceil().max(1.0) as u64;
        let dt = h / n as f64;
        let mut s = self.state;
        for _ in 0..n {
            s = self.rk4(&s, tau, dt);
        }
        self.state = s;
    }

    /// Accelerations at the current state under command `tau`.
    pub fn accelerations(&self, tau: f64) -> Derivatives {
        self.params.derivatives(&self.state, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn terminal_velocity_is_the_root() {
        let p = Params::default();
        for tau in [-0.05, -0.01, 0.0, 0.002175, 0.01, 0.1] {
            let v = p.terminal_velocity(tau);
            let f = p.heave_accel(v, tau);
            assert!(f.abs() < 1e-15, "tau {tau}: residual {f}");
        }
    }

    #[test]
    fn integrates_to_terminal_velocity() {
        let p = Params::default();
        let tau = 0.05;
        let mut v = Vehicle::new(p, State::default(), 0.01);
        for _ in 0..2000 {
            v.advance(tau, 0.1);
        }
        let vt = p.terminal_velocity(tau);
        assert!(rel(v.state.z_dot, vt) < 1e-9, "{} vs {vt}", v.state.z_dot);
    }

    #[test]
    fn steady_pitch_matches_closed_form() {
        let p = Params::default();
        let tau = 0.05;
        let vt = p.terminal_velocity(tau);
        let state = State {
            z_dot: vt,
            theta: p.theta_eq,
            ..State::default()
        };
        let mut v = Vehicle::new(p, state, 0.01);
        for _ in 0..1000 {
            v.advance(tau, 0.1);
        }
        let th = p.steady_pitch(vt);
        assert!(rel(v.state.theta, th) < 1e-9, "{} vs {th}", v.state.theta);
        // pitch moves nose-up for sinking with k4 > 0 and k1 < 0
        assert!(th > p.theta_eq);
    }

    #[test]
    fn rk4_is_fourth_order() {
        let p = Params::default();
        let s0 = State {
            // keep z_dot > 0 so |z_dot| stays smooth (RK4 order drops at a sign change)
            z_dot: 0.2,
            theta: 0.2,
            theta_dot: 0.1,
            ..State::default()
        };
        let run = |sub: f64| {
            let mut v = Vehicle::new(p, s0, sub);
            v.advance(0.3, 4.0);
            v.state
        };
        let reference = run(1e-4);
        let e1 = (run(0.4).z - reference.z).abs() + (run(0.4).theta - reference.theta).abs();
        let e2 = (run(0.2).z - reference.z).abs() + (run(0.2).theta - reference.theta).abs();
        let ratio = e1 / e2;
        assert!((12.0..20.0).contains(&ratio), "error ratio {ratio}");
    }

    #[test]
    fn step_splitting_is_exact() {
        let p = Params::default();
        let s0 = State {
            z: 2000.0,
            z_dot: 0.1,
            ..State::default()
        };
        let mut a = Vehicle::new(p, s0, 0.01);
        let mut b = Vehicle::new(p, s0, 0.01);
        for _ in 0..1000 {
            a.advance(0.02, 0.1);
        }
        for _ in 0..100 {
            b.advance(0.02, 1.0);
        }
        // Same substep sequence up to rounding of dt = h / n.
        assert!((a.state.z - b.state.z).abs() < 1e-9);
        assert!((a.state.z_dot - b.state.z_dot).abs() < 1e-12);
        assert!((a.state.theta - b.state.theta).abs() < 1e-12);
        assert!((a.state.x - b.state.x).abs() < 1e-9);
    }

    #[test]
    fn sign_conventions() {
        let p = Params::default();
        // Positive buoyancy (gamma < 0): with no command the vehicle rises (z decreases).
        let mut v = Vehicle::new(p, State::default(), 0.01);
        v.advance(0.0, 10.0);
        assert!(v.state.z < 0.0 && v.state.z_dot < 0.0);
        // A positive command drives it down.
        let mut v = Vehicle::new(p, State::default(), 0.01);
        v.advance(0.1, 10.0);
        assert!(v.state.z > 0.0);
        assert_eq!(wrap_angle(354.0 * DEG), wrap_angle(-6.0 * DEG));
        // The fast path gives exactly the bits of the rem_euclid form.
        let reference = |a: f64| {
            let mut w = a.rem_euclid(2.0 * PI);
            if w > PI {
                w -= 2.0 * PI;
            }
            w
        };
        let edges = [
            0.0,
            -0.0,
            PI,
            -PI,
            2.0 * PI,
            -2.0 * PI,
            1e-300,
            -1e-300,
            7.0,
            -7.0,
        ];
        let grid = (-40_000..=40_000).map(|i| i as f64 * 1.7e-4);
        for a in edges.into_iter().chain(grid) {
            for a in [
                a,
                f64::from_bits(a.to_bits() + 1),
                f64::from_bits(a.to_bits().max(1) - 1),
            ] {
                assert_eq!(wrap_angle(a).to_bits(), reference(a).to_bits(), "{a:e}");
            }
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}
