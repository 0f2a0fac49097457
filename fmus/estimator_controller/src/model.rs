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
    /// Maximum substep for the observer, s (further reduced for large velocity gains): RK4
    /// for eq 15; eq 14 is solved exactly over each substep.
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
        substep: 0.05,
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
    /// The depth update's weights for the last `x = L1·dt` (two transcendental calls per
    /// step saved; not part of the state).
    #[serde(skip)]
    weights: WeightCache,
}

/// `HermiteWeights` of one `x`, kept between steps. Equal to any other cache: it is a pure
/// function of the parameters and the step, so states compare (and serialize) without it.
#[derive(Debug, Clone, Copy, Default)]
struct WeightCache(Option<(f64, HermiteWeights)>);

impl PartialEq for WeightCache {
    fn eq(&self, _: &WeightCache) -> bool {
        true
    }
}

impl WeightCache {
    fn get(&mut self, x: f64) -> HermiteWeights {
        match self.0 {
            Some((cx, w)) if cx.to_bits() == x.to_bits() => w,
            _ => {
                let w = HermiteWeights::new(x);
                self.0 = Some((x, w));
                w
            }
        }
    }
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
            weights: WeightCache::default(),
        };
        let out = ec.command(z_goal);
        Ok((ec, out))
    }

    /// Velocity right-hand side (eq 15). Eq 15 writes the drag on `ż_est`; we use the
    /// estimated velocity state `v_est` (eq 12: ż = v) so that the depth innovation
    /// `L1 (z_meas − z_est)` does not leak depth noise into the drag term. With that choice
    /// eq 15 does not involve `z_est`, and eq 14 is linear in it.
    fn v_rhs(&self, v: f64, meas: &Measurement) -> f64 {
        let p = &self.params;
        p.model_accel(v, self.tau) + p.l2 * (meas.dvl_velocity - v)
    }

    /// Number of substeps for an interval `h`: at most `substep` long, and short enough that
    /// `rate · dt ≤ 0.5` for the velocity equation's linearisation (RK4 is stable to 2.78).
    /// The depth equation is solved exactly and sets no limit.
    fn substeps(&self, h: f64) -> u64 {
        let p = &self.params;
        let rate = p.l2 + p.beta_p.abs() + 2.0 * p.alpha_p.abs() * self.v_est.abs();
        let by_len = (h / p.substep - 1e-9).ceil();
        let by_rate = (h * rate / 0.5).ceil();
        by_len.max(by_rate).clamp(1.0, 1e6) as u64
    }

    /// Integrate eqs 14-15 over `h` with τ and the measurement held. Eq 15 (velocity, slow
    /// and nonlinear) by RK4; eq 14 (depth, `ż = −L1 (z − d) + v`, stiff: L1·h ≈ 2.8) exactly
    /// for `v` the cubic Hermite interpolant of each substep's end values and slopes:
    /// `z₁ = d + e^{−x}(z₀ − d) + dt·∫₀¹ e^{−x(1−s)} v(s) ds` with `x = L1·dt`
    /// (docs/estimator-controller.md).
    fn integrate(&mut self, meas: &Measurement, h: f64) {
        let n = self.substeps(h);
        let dt = h / n as f64;
        let w = self.weights.get(self.params.l1 * dt);
        let d = meas.depth;
        let (mut z, mut v) = (self.z_est, self.v_est);
        let mut b1 = self.v_rhs(v, meas);
        for _ in 0..n {
            let b2 = self.v_rhs(v + 0.5 * dt * b1, meas);
            let b3 = self.v_rhs(v + 0.5 * dt * b2, meas);
            let b4 = self.v_rhs(v + dt * b3, meas);
            let v1 = v + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
            // The slope at the end is the next substep's first stage.
            let m1 = self.v_rhs(v1, meas);
            z = d + w.decay * (z - d) + dt * (w.v0 * v + w.v1 * v1 + dt * (w.m0 * b1 + w.m1 * m1));
            v = v1;
            b1 = m1;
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

/// Weights of the exact depth update over one substep: `e^{−x}`, and `∫₀¹ e^{−x(1−s)} H(s) ds`
/// for the four cubic Hermite basis functions H (values `v0`, `v1`; slopes `m0`, `m1`, per
/// unit of `dt`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct HermiteWeights {
    decay: f64,
    v0: f64,
    m0: f64,
    v1: f64,
    m1: f64,
}

impl HermiteWeights {
    fn new(x: f64) -> HermiteWeights {
        let i = moments(x);
        HermiteWeights {
            decay: (-x).exp(),
            v0: 2.0 * i[3] - 3.0 * i[2] + i[0],
            m0: i[3] - 2.0 * i[2] + i[1],
            v1: -2.0 * i[3] + 3.0 * i[2],
            m1: i[3] - i[2],
        }
    }
}

/// `I_k = ∫₀¹ e^{−x(1−s)} s^k ds`, k = 0..3, x ≥ 0. From x = 0.5 up by the recurrence
/// `I_k = (1 − k·I_{k−1})/x` (integration by parts; its cancellation grows like x^{−k}, at most
/// 8 ulp here); below by the series `I_k = Σₙ (−x)ⁿ k!/(n+k+1)!` (16 terms: truncation below
/// 0.5¹⁶/17! ≈ 4e-20).
fn moments(x: f64) -> [f64; 4] {
    let mut i = [0.0; 4];
    if x >= 0.5 {
        i[0] = -(-x).exp_m1() / x;
        for k in 1..4 {
            i[k] = (1.0 - k as f64 * i[k - 1]) / x;
        }
        return i;
    }
    for (k, ik) in i.iter_mut().enumerate() {
        // term n = (−x)ⁿ k!/(n+k+1)!, from n = 0: k!/(k+1)! = 1/(k+1).
        let mut term = 1.0 / (k as f64 + 1.0);
        let mut sum = term;
        for n in 1..16 {
            term *= -x / (n + k + 1) as f64;
            sum += term;
        }
        *ik = sum;
    }
    i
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
            let rate = params.l2 - TABLE_I_BETA;
            let expected = v_star + e0 * (-rate * t).exp();
            // RK4 at 2 substeps per step (x = rate·dt ≈ 0.078): exactly its amplification
            // factor per substep, and within its truncation (x⁵/120 per substep) of e^{−rate t}.
            let x = rate * 0.05;
            let g = 1.0 - x + x * x / 2.0 - x.powi(3) / 6.0 + x.powi(4) / 24.0;
            let rk4 = v_star + e0 * g.powi(2 * k);
            assert!(
                (ec.v_est - rk4).abs() < 1e-15,
                "t {t}: {} vs {rk4}",
                ec.v_est
            );
            assert!(
                (ec.v_est - expected).abs() < 2e-7 * e0,
                "t {t}: {} vs {expected}",
                ec.v_est
            );
        }
    }

    #[test]
    fn depth_observer_is_exact_for_a_linearly_changing_velocity() {
        // α′ = β′ = γ′ = 0 and L2 = 0: v̇ = τ, so v = v0 + τ t (RK4 is exact on it), and eq 14,
        // ż = −L1 (z − d) + v, has the closed form
        // z(t) = d + (v(t) − τ/L1)/L1 + (z0 − d − (v0 − τ/L1)/L1) e^{−L1 t}.
        // L1 = 0.05 and 1.0 (x = L1·dt = 0.0025, 0.05) take the series side of `moments`,
        // 28.12 (x = 1.406) its recurrence.
        for l1 in [28.12, 1.0, 0.05, 0.0] {
            let params = Params {
                alpha_p: 0.0,
                beta_p: 0.0,
                gamma_p: 0.0,
                l1,
                l2: 0.0,
                c1: 1e-6,
                c2: 0.0,
                ..Params::default()
            };
            let (z0, v0, d, tau) = (3.0, 0.2, 5.0, 0.03);
            let (mut ec, _) = EstimatorController::new(params, meas(z0, v0), 0.0).unwrap();
            for k in 1..=30 {
                // τ held (the command is not under test); z restarts from each step's start.
                ec.tau = tau;
                let (zs, vs) = (ec.z_est, ec.v_est);
                ec.step(meas(d, 0.0), 0.0, 0.1).unwrap();
                let h = 0.1;
                let expected = if l1 == 0.0 {
                    zs + vs * h + tau * h * h / 2.0
                } else {
                    let (v1, a) = (vs + tau * h, (vs - tau / l1) / l1);
                    d + (v1 - tau / l1) / l1 + (zs - d - a) * (-l1 * h).exp()
                };
                assert!(
                    (ec.z_est - expected).abs() < 1e-12 * (1.0 + expected.abs()),
                    "L1 {l1}, step {k}: {} vs {expected}",
                    ec.z_est
                );
                assert!((ec.v_est - (v0 + tau * h * k as f64)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn hermite_weights_match_their_integrals_on_both_sides_of_the_series_switch() {
        // I_k = ∫₀¹ e^{−x(1−s)} s^k ds by composite Simpson (error ~1e-16), then the weights
        // must reproduce ∫₀¹ e^{−x(1−s)} p(s) ds for a cubic p given by its end values and slopes.
        for x in [
            0.0, 1e-8, 1e-3, 0.2, 0.499_999, 0.5, 0.500_001, 1.406, 2.8, 40.0,
        ] {
            let n = 20_000;
            let mut simpson = [0.0; 4];
            for j in 0..=n {
                let s = j as f64 / n as f64;
                let w = if j == 0 || j == n {
                    1.0
                } else if j % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let f = (-x * (1.0 - s)).exp();
                for (k, m) in simpson.iter_mut().enumerate() {
                    *m += w * f * s.powi(k as i32) / (3.0 * n as f64);
                }
            }
            let i = moments(x);
            for k in 0..4 {
                assert!(
                    (i[k] - simpson[k]).abs() < 1e-13,
                    "x {x}, I_{k}: {} vs {}",
                    i[k],
                    simpson[k]
                );
            }
            // p(s) = 1 − 2s + 3s² + 5s³: p(0) = 1, p(1) = 7, p′(0) = −2, p′(1) = 19.
            let w = HermiteWeights::new(x);
            let exact = simpson[0] - 2.0 * simpson[1] + 3.0 * simpson[2] + 5.0 * simpson[3];
            let ours = w.v0 * 1.0 + w.v1 * 7.0 + w.m0 * -2.0 + w.m1 * 19.0;
            assert!((ours - exact).abs() < 1e-12, "x {x}: {ours} vs {exact}");
            assert!((w.decay - (-x).exp()).abs() < 1e-16);
        }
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
