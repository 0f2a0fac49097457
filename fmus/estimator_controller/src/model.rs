//! State estimator (paper eqs 12-15) and PD depth controller (eq 9). Pure Rust, no FFI.
//!
//! Conventions (`docs/conventions.md`): `z` is depth, positive down; `tau` is the commanded
//! acceleration, positive down, entering the vehicle as `z̈ = α|ż|ż + βż + γ + τ` (eq 10).
//!
//! With these signs eq 9, `τ = C1 (z_goal − z) + C2 ż`, needs `C1 > 0` (too shallow ⇒ push
//! down) and `C2 < 0` (sinking ⇒ push up). Linearised about `ż = 0` the closed loop is
//! `z̈ − (β + C2) ż + C1 z = C1 z_goal + γ`, i.e. `ω_n² = C1`, `2ζω_n = −(β + C2)`.
//! See `docs/estimator-controller.md` for the gain design.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Table I heave parameters (the truth the vehicle uses), SI.
pub const TABLE_I_ALPHA: f64 = -0.6118;
/// Table I linear drag β, 1/s.
pub const TABLE_I_BETA: f64 = -0.1532;
/// Table I net buoyancy γ, m/s².
pub const TABLE_I_GAMMA: f64 = -2.175e-3;

/// Fraction by which the estimator's model parameters are off Table I (§IV-D: "varied by 10 %").
pub const MODEL_ERROR: f64 = 0.10;

/// Designed closed-loop natural frequency ω_n, rad/s (docs/estimator-controller.md).
pub const DESIGN_OMEGA_N: f64 = 0.2;
/// Designed closed-loop damping ratio ζ.
pub const DESIGN_ZETA: f64 = 0.7;

/// Errors of the estimator-controller model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EcError {
    /// A parameter is out of its valid range.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// An input is not a finite number.
    #[error("input `{name}` = {value} is not finite")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// The step size is not positive and finite.
    #[error("step size {0} is not positive and finite")]
    InvalidStep(f64),
}

/// Parameters of the estimator and the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Estimator's quadratic drag α′ (eq 13/15), 1/m. Default 0.9·α (see docs).
    pub alpha_p: f64,
    /// Estimator's linear drag β′, 1/s. Default 0.9·β.
    pub beta_p: f64,
    /// Estimator's net buoyancy γ′, m/s². Default 0.9·γ.
    pub gamma_p: f64,
    /// Proportional gain C1 of eq 9, 1/s². Must be > 0 for a stable loop.
    pub c1: f64,
    /// Derivative gain C2 of eq 9, 1/s (negative with z down).
    pub c2: f64,
    /// Depth innovation gain L1 of eq 14, 1/s.
    pub l1: f64,
    /// Velocity innovation gain L2 of eq 15, 1/s.
    pub l2: f64,
    /// Thrust limit: |τ| is clipped to this, m/s².
    pub tau_max: f64,
    /// When false the controller uses the raw measurements and z_est/v_est echo them.
    pub estimator_enabled: bool,
    /// Maximum RK4 substep for the observer, s (further reduced for large gains).
    pub substep: f64,
}

/// Default C1 = ω_n², 1/s².
pub const DEFAULT_C1: f64 = DESIGN_OMEGA_N * DESIGN_OMEGA_N;
/// Default C2 = −(2ζω_n + β), 1/s.
pub const DEFAULT_C2: f64 = -(2.0 * DESIGN_ZETA * DESIGN_OMEGA_N + TABLE_I_BETA);
/// Default L1 (steady-state Kalman design, rounded to 4 significant digits), 1/s.
pub const DEFAULT_L1: f64 = 28.12;
/// Default L2 (steady-state Kalman design, rounded to 4 significant digits), 1/s.
pub const DEFAULT_L2: f64 = 1.406;
/// Default thrust limit, m/s² (terminal heave speed ≈ 0.52 m/s).
pub const DEFAULT_TAU_MAX: f64 = 0.25;

impl Params {
    /// The documented defaults (also the FMU's start values).
    pub const DEFAULT: Params = Params {
        alpha_p: (1.0 - MODEL_ERROR) * TABLE_I_ALPHA,
        beta_p: (1.0 - MODEL_ERROR) * TABLE_I_BETA,
        gamma_p: (1.0 - MODEL_ERROR) * TABLE_I_GAMMA,
        c1: DEFAULT_C1,
        c2: DEFAULT_C2,
        l1: DEFAULT_L1,
        l2: DEFAULT_L2,
        tau_max: DEFAULT_TAU_MAX,
        estimator_enabled: true,
        substep: 0.01,
    };
}

impl Default for Params {
    fn default() -> Self {
        Params::DEFAULT
    }
}

fn check(name: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), EcError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(EcError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}

impl Params {
    /// Validate every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<(), EcError> {
        check("alpha_p", self.alpha_p, true, "must be finite")?;
        check("beta_p", self.beta_p, true, "must be finite")?;
        check("gamma_p", self.gamma_p, true, "must be finite")?;
        check(
            "c1",
            self.c1,
            self.c1 > 0.0,
            "must be > 0 (z is positive down)",
        )?;
        check("c2", self.c2, true, "must be finite")?;
        // The RK4 substep count grows with the gains (gain·dt ≤ 0.5); 1e4 1/s keeps it ≤ 2000 per 0.1 s.
        check(
            "l1",
            self.l1,
            (0.0..=1e4).contains(&self.l1),
            "must be in [0, 1e4]",
        )?;
        check(
            "l2",
            self.l2,
            (0.0..=1e4).contains(&self.l2),
            "must be in [0, 1e4]",
        )?;
        check("tau_max", self.tau_max, self.tau_max > 0.0, "must be > 0")?;
        check("substep", self.substep, self.substep > 0.0, "must be > 0")?;
        Ok(())
    }

    /// Estimator model acceleration, eq 13 with the primed parameters.
    pub fn model_accel(&self, v: f64, tau: f64) -> f64 {
        self.alpha_p * v.abs() * v + self.beta_p * v + self.gamma_p + tau
    }

    /// Unsaturated PD law, eq 9: τ = C1 (z_goal − z) + C2 ż.
    pub fn pd(&self, z_goal: f64, z: f64, z_dot: f64) -> f64 {
        self.c1 * (z_goal - z) + self.c2 * z_dot
    }
}

/// Measurements the estimator-controller receives at one communication point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Depth sensor, m, positive down.
    pub depth: f64,
    /// DVL vertical velocity, m/s, positive down.
    pub dvl_velocity: f64,
}

impl Measurement {
    fn validate(&self) -> Result<(), EcError> {
        for (name, value) in [("depth", self.depth), ("dvl_velocity", self.dvl_velocity)] {
            if !value.is_finite() {
                return Err(EcError::NonFiniteInput { name, value });
            }
        }
        Ok(())
    }
}

/// Something the FMU wrapper should log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum EcEvent {
    /// The command hit `tau_max` for the first time in this episode (reported once).
    FirstSaturation {
        /// The unsaturated command, m/s².
        tau_unsaturated: f64,
        /// The applied (clipped) command, m/s².
        tau: f64,
    },
}

/// Output of one step (or of initialisation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Command for the next interval, m/s², positive down.
    pub tau: f64,
    /// Estimated depth, m.
    pub z_est: f64,
    /// Estimated vertical velocity, m/s.
    pub v_est: f64,
    /// Event to log, if any.
    pub event: Option<EcEvent>,
}

/// The estimator-controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatorController {
    pub params: Params,
    /// Estimated depth (eq 14 state), m.
    pub z_est: f64,
    /// Estimated velocity (eq 15 state), m/s.
    pub v_est: f64,
    /// Command currently applied by the vehicle (held over the next step), m/s².
    pub tau: f64,
    /// Whether the saturation has already been reported this episode.
    pub saturation_reported: bool,
    /// Number of commands that were clipped this episode.
    pub saturated_commands: u64,
}

impl EstimatorController {
    /// Initialise from the first measurements and setpoint. The estimator starts at the raw
    /// measurements; the returned output carries the first command τ_0.
    pub fn new(params: Params, meas: Measurement, z_goal: f64) -> Result<(Self, Output), EcError> {
        params.validate()?;
        meas.validate()?;
        if !z_goal.is_finite() {
            return Err(EcError::NonFiniteInput {
                name: "z_goal",
                value: z_goal,
            });
        }
        let mut ec = EstimatorController {
            params,
            z_est: meas.depth,
            v_est: meas.dvl_velocity,
            tau: 0.0,
            saturation_reported: false,
            saturated_commands: 0,
        };
        let out = ec.command(z_goal);
        Ok((ec, out))
    }

    /// Observer right-hand side (eqs 14-15). Eq 15 writes the drag on `ż_est`; we use the
    /// estimated velocity state `v_est` (eq 12: ż = v) so that the depth innovation
    /// `L1 (z_meas − z_est)` does not leak depth noise into the drag term.
    fn rhs(&self, z: f64, v: f64, meas: &Measurement) -> (f64, f64) {
        let p = &self.params;
        (
            v + p.l1 * (meas.depth - z),
            p.model_accel(v, self.tau) + p.l2 * (meas.dvl_velocity - v),
        )
    }

    /// Number of RK4 substeps for an interval `h`: at most `substep` long, and short
    /// enough that `rate · dt ≤ 0.5` for the stiffest observer mode (RK4 is stable to 2.78).
    fn substeps(&self, h: f64) -> u64 {
        let p = &self.params;
        let rate =
            p.l1.max(p.l2 + p.beta_p.abs() + 2.0 * p.alpha_p.abs() * self.v_est.abs());
        let by_len = (h / p.substep - 1e-9).ceil();
        let by_rate = (h * rate / 0.5).ceil();
        by_len.max(by_rate).clamp(1.0, 1e6) as u64
    }

    /// Integrate eqs 14-15 over `h` with τ and the measurement held (RK4).
    fn integrate(&mut self, meas: &Measurement, h: f64) {
        let n = self.substeps(h);
        let dt = h / n as f64;
        let (mut z, mut v) = (self.z_est, self.v_est);
        for _ in 0..n {
            let (a1, b1) = self.rhs(z, v, meas);
            let (a2, b2) = self.rhs(z + 0.5 * dt * a1, v + 0.5 * dt * b1, meas);
            let (a3, b3) = self.rhs(z + 0.5 * dt * a2, v + 0.5 * dt * b2, meas);
            let (a4, b4) = self.rhs(z + dt * a3, v + dt * b3, meas);
            z += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
            v += dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        }
        self.z_est = z;
        self.v_est = v;
    }

    /// Compute (and store) the saturated command from the current estimate.
    fn command(&mut self, z_goal: f64) -> Output {
        let p = &self.params;
        let raw = p.pd(z_goal, self.z_est, self.v_est);
        let tau = raw.clamp(-p.tau_max, p.tau_max);
        let mut event = None;
        if tau != raw {
            self.saturated_commands += 1;
            if !self.saturation_reported {
                self.saturation_reported = true;
                event = Some(EcEvent::FirstSaturation {
                    tau_unsaturated: raw,
                    tau,
                });
            }
        }
        self.tau = tau;
        Output {
            tau,
            z_est: self.z_est,
            v_est: self.v_est,
            event,
        }
    }

    /// One communication step t_k → t_k + h. `meas` and `z_goal` are sampled at t_k + h.
    /// The estimator is integrated over the interval with the command τ_k (the one the
    /// vehicle applied) and the newest measurement held; the returned τ_{k+1} is applied
    /// by the vehicle during the next interval.
    pub fn step(&mut self, meas: Measurement, z_goal: f64, h: f64) -> Result<Output, EcError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(EcError::InvalidStep(h));
        }
        meas.validate()?;
        if !z_goal.is_finite() {
            return Err(EcError::NonFiniteInput {
                name: "z_goal",
                value: z_goal,
            });
        }
        if self.params.estimator_enabled {
            self.integrate(&meas, h);
        } else {
            self.z_est = meas.depth;
            self.v_est = meas.dvl_velocity;
        }
        Ok(self.command(z_goal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meas(depth: f64, dvl_velocity: f64) -> Measurement {
        Measurement {
            depth,
            dvl_velocity,
        }
    }

    #[test]
    fn pd_signs_push_toward_the_goal_and_damp() {
        let p = Params::default();
        // Too shallow (z < z_goal) at rest: push down (τ > 0).
        assert!(p.pd(10.0, 9.0, 0.0) > 0.0);
        // Too deep: push up.
        assert!(p.pd(10.0, 11.0, 0.0) < 0.0);
        // On the goal but sinking: push up (damping).
        assert!(p.pd(10.0, 10.0, 0.1) < 0.0);
    }

    #[test]
    fn velocity_observer_decays_at_l2_minus_beta() {
        // Linear truth (α = α′ = 0, β = β′, γ = γ′): v̇ = βv + γ + τ with τ chosen so that the
        // true velocity is a constant v*. With a held exact measurement the observer error is
        // e(t) = e0 exp(−(L2 − β) t) exactly.
        let params = Params {
            alpha_p: 0.0,
            beta_p: TABLE_I_BETA,
            gamma_p: TABLE_I_GAMMA,
            c1: 1e-6,
            c2: 0.0,
            ..Params::default()
        };
        let v_star = 0.05;
        let tau = -(TABLE_I_BETA * v_star + TABLE_I_GAMMA);
        let e0 = 0.01;
        let (mut ec, _) = EstimatorController::new(params, meas(0.0, v_star + e0), 0.0).unwrap();
        ec.tau = tau;
        let h = 0.1;
        for k in 1..=50 {
            let t = k as f64 * h;
            ec.step(meas(v_star * t, v_star), 0.0, h).unwrap();
            ec.tau = tau; // keep the command fixed (the controller is not under test)
            let expected = v_star + e0 * (-(params.l2 - TABLE_I_BETA) * t).exp();
            assert!(
                (ec.v_est - expected).abs() < 1e-9 * e0,
                "t {t}: {} vs {expected}",
                ec.v_est
            );
        }
    }

    #[test]
    fn depth_observer_tracks_a_held_sample_at_l1() {
        // With v_est = 0 exactly (L2 large, still DVL, α′ = β′ = γ′ = 0, τ = 0) the depth error
        // decays as exp(−L1 t) towards the held sample.
        let params = Params {
            alpha_p: 0.0,
            beta_p: 0.0,
            gamma_p: 0.0,
            c1: 1e-6,
            c2: 0.0,
            ..Params::default()
        };
        let (mut ec, _) = EstimatorController::new(params, meas(0.0, 0.0), 0.0).unwrap();
        ec.tau = 0.0;
        ec.step(meas(1.0, 0.0), 0.0, 0.1).unwrap();
        let expected = 1.0 - (-params.l1 * 0.1).exp();
        // RK4 on ẋ = −L1 x with x = L1·dt = 0.28 per substep: truncation ≈ 10·x⁵/120 ≈ 1.5e-4
        // relative per unit decay; the exact RK4 amplification factor must match to rounding.
        let x = params.l1 * 0.01;
        let g = 1.0 - x + x * x / 2.0 - x.powi(3) / 6.0 + x.powi(4) / 24.0;
        assert!(
            (ec.z_est - (1.0 - g.powi(10))).abs() < 1e-14,
            "{}",
            ec.z_est
        );
        assert!(
            (ec.z_est - expected).abs() < 1e-4,
            "{} vs {expected}",
            ec.z_est
        );
    }

    #[test]
    fn disabled_estimator_passes_raw_measurements() {
        let params = Params {
            estimator_enabled: false,
            ..Params::default()
        };
        let (mut ec, out0) = EstimatorController::new(params, meas(50.0, 0.01), 51.0).unwrap();
        assert_eq!((out0.z_est, out0.v_est), (50.0, 0.01));
        for (d, v) in [(50.1, 0.02), (49.7, -0.3), (52.0, 0.0)] {
            let out = ec.step(meas(d, v), 51.0, 0.1).unwrap();
            assert_eq!((out.z_est, out.v_est), (d, v));
            let expected = params.pd(51.0, d, v).clamp(-params.tau_max, params.tau_max);
            assert_eq!(out.tau, expected);
        }
    }

    #[test]
    fn saturation_is_reported_once() {
        let params = Params::default();
        let (mut ec, out0) = EstimatorController::new(params, meas(0.0, 0.0), 100.0).unwrap();
        assert_eq!(out0.tau, params.tau_max);
        assert!(matches!(out0.event, Some(EcEvent::FirstSaturation { .. })));
        let mut events = 0;
        for _ in 0..20 {
            let out = ec.step(meas(0.0, 0.0), 100.0, 0.1).unwrap();
            assert_eq!(out.tau, params.tau_max);
            events += out.event.is_some() as usize;
        }
        assert_eq!(events, 0);
        assert_eq!(ec.saturated_commands, 21);
        // Deep side clips symmetrically.
        let out = ec.step(meas(0.0, 0.0), -100.0, 0.1).unwrap();
        assert_eq!(out.tau, -params.tau_max);
    }

    #[test]
    fn bad_parameters_and_inputs_are_typed_errors() {
        let bad = Params {
            tau_max: -1.0,
            ..Params::default()
        };
        match EstimatorController::new(bad, meas(0.0, 0.0), 0.0) {
            Err(EcError::InvalidParameter { name, .. }) => assert_eq!(name, "tau_max"),
            other => panic!("{other:?}"),
        }
        let bad = Params {
            c1: f64::NAN,
            ..Params::default()
        };
        assert!(matches!(
            EstimatorController::new(bad, meas(0.0, 0.0), 0.0),
            Err(EcError::InvalidParameter { name: "c1", .. })
        ));
        let (mut ec, _) = EstimatorController::new(Params::default(), meas(0.0, 0.0), 0.0).unwrap();
        assert!(matches!(
            ec.step(meas(f64::NAN, 0.0), 0.0, 0.1),
            Err(EcError::NonFiniteInput { name: "depth", .. })
        ));
        assert!(matches!(
            ec.step(meas(0.0, 0.0), f64::INFINITY, 0.1),
            Err(EcError::NonFiniteInput { name: "z_goal", .. })
        ));
        assert!(matches!(
            ec.step(meas(0.0, 0.0), 0.0, 0.0),
            Err(EcError::InvalidStep(_))
        ));
    }
}
