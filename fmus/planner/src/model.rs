//! Trajectory planners of §IV-E and §V: constant depth, constant altitude and the smoothed
//! planner (eqs 16-21). Pure Rust, no FFI. z is depth, positive down; altitude is height
//! above the seafloor, positive up, so the seafloor depth is `D = depth + altitude`.
//! Design choices and defaults: `docs/planner.md`.

use crate::optimal::{self, Plan, PriorMap, QpError, QpProblem, QpSolver};
use crate::smooth::{Kinematics, Segment};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use thiserror::Error;

/// Errors of the planner model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlannerError {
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
    /// Time went backwards or is not finite.
    #[error("time {time} is not after the previous communication point {previous}")]
    InvalidTime { time: f64, previous: f64 },
    /// Mode `optimal` needs a prior map.
    #[error("mode `optimal` needs a prior map (parameter `prior_map_csv`, or `prior_map_file` with `prior_map_line`, or in the FMI 3.0 build `prior_map_n` with the arrays `prior_map_x` and `prior_map_depth`)")]
    MissingPriorMap,
}

/// Which planner runs. An enum (FMI Enumeration, values 1..) so further planners can be added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// §IV-E1: hold a depth.
    ConstantDepth,
    /// §IV-E2: follow the measured altitude to `altitude_target` at the sensor rate.
    ConstantAltitude,
    /// §V: smoothed, predictive planner.
    Smoothed,
    /// Receding-horizon QP on a prior map: in-band jerk against altitude (docs/planner.md).
    Optimal,
}

/// How eq 20 extrapolates the seafloor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EnvelopeSource {
    /// Extrapolate the measured seafloor depth D = depth + altitude (default). Equals eq 20
    /// as printed when the vehicle depth did not change over [t − t_past, t].
    SeafloorDepth,
    /// Eq 20 exactly as printed: the slope is taken from the altitude history alone.
    AltitudeLiteral,
}

/// Planner parameters (units SI; see `docs/planner.md` for defaults and reasons).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub mode: Mode,
    /// Constant depth: use `depth_target` (true) or the prior-seafloor rule (false).
    pub use_depth_target: bool,
    /// Constant depth held when `use_depth_target`, m.
    pub depth_target: f64,
    /// Shallowest depth of the prior seafloor map, m (constant depth without a target holds
    /// `prior_shallowest_seafloor_depth − altitude_target`).
    pub prior_shallowest_seafloor_depth: f64,
    /// Altitude held by constant altitude, and the clearance of the prior rule, m.
    pub altitude_target: f64,
    /// Lower edge a₋ of the altitude envelope (eq 20), m.
    pub altitude_min: f64,
    /// Upper edge a₊ of the altitude envelope (eq 20), m.
    pub altitude_max: f64,
    /// Hard safety floor: no planned path goes below this altitude, m.
    pub altitude_min_safe: f64,
    /// Smoothed: time between trajectory updates, s (§V: 0.1 Hz).
    pub update_period: f64,
    /// Smoothed: transition length t_f (eqs 17-18), s.
    pub t_f: f64,
    /// Smoothed: prediction horizon t_predict (eqs 19-20), s.
    pub t_predict: f64,
    /// Smoothed: look-back of the altitude history in eq 20, s.
    pub t_past: f64,
    /// Path-independent noise n_indep of eq 21, (m/s²)².
    pub n_indep: f64,
    /// Coefficient k of the path-dependent noise n_path = k (v_f − v_i)² (eq 21), 1/s².
    pub n_path_coeff: f64,
    /// Expected depth of the anomaly below the seafloor (eq 5), m.
    pub mbsf: f64,
    /// GM of the point-mass anomaly (eq 4), m³/s² (only scales the SNR).
    pub anomaly_gm: f64,
    /// Largest |v_f| considered, m/s.
    pub v_max: f64,
    /// Number of grid candidates for v_f, evenly spaced on [−v_max, v_max].
    pub n_candidates: u32,
    /// Seafloor extrapolation used by eq 20.
    pub envelope_source: EnvelopeSource,
    /// Safety layer (smoothed mode): it takes over when the measured altitude, or the
    /// altitude the current plan is predicted to give within `safety_lookahead`, falls below
    /// `altitude_min − safety_margin`, m.
    pub safety_margin: f64,
    /// Safety layer: look-ahead of the check, and lead of the climb target, s.
    pub safety_lookahead: f64,
    /// Safety layer: baseline of the measured seafloor trend it extrapolates, s.
    pub safety_trend_past: f64,
    /// Safety layer: largest climb speed of its setpoint (not limited by `v_max`), m/s.
    pub v_recover: f64,
    /// Safety layer: length of its climb transitions (eqs 17-18), and their replanning period, s.
    pub safety_t_f: f64,
    /// Optimal: λ, weight of the in-band jerk energy against mean altitude, s⁵/m.
    pub jerk_weight: f64,
    /// Optimal: ε, weight of the full-band jerk energy (keeps the plan smooth), s⁵/m.
    pub jerk_regularization: f64,
    /// Optimal: cut-off of the reduction's low-pass (the jerk penalty's pass band), Hz.
    pub passband_hz: f64,
    /// Optimal: QP grid step, s.
    pub plan_dt: f64,
    /// Optimal: receding horizon ahead of the vehicle, m.
    pub horizon_distance: f64,
    /// Optimal: period of the QP updates, s (the map is known ahead, so replanning more
    /// often than the map offset changes buys nothing; docs/planner.md "Replan period").
    pub replan_period: f64,
    /// Optimal: along-track speed (the vehicle's constant surge u), m/s.
    pub speed: f64,
    /// Optimal: along-track position at the planner's t = 0, m.
    pub x_start: f64,
    /// Optimal: largest planned |vertical acceleration|, m/s².
    pub a_max: f64,
    /// Optimal: largest planned |jerk|, m/s³.
    pub j_max: f64,
    /// Optimal: error bound of the prior map's depth, m (the floor keeps it in reserve).
    pub map_error: f64,
    /// Optimal: lowest planned altitude above the map's lower bound (map − map_error), m; its
    /// safety layer engages at `map_clearance − safety_margin` (in place of `altitude_min`).
    pub map_clearance: f64,
    /// Optimal: time constant of the online map-offset estimate from the measured seafloor, s;
    /// 0 = no offset (the map as given).
    pub map_bias_window: f64,
}

impl Params {
    /// The documented defaults, also the FMU's start values: `mode` is `constant_depth`, the
    /// safe planner the FMU starts in (docs/planner.md "Default mode").
    pub const DEFAULT: Params = Params {
        mode: Mode::ConstantDepth,
        use_depth_target: false,
        depth_target: 1900.0,
        prior_shallowest_seafloor_depth: 1950.0,
        altitude_target: 20.0,
        altitude_min: 15.0,
        altitude_max: 40.0,
        altitude_min_safe: 5.0,
        update_period: 10.0,
        t_f: 10.0,
        t_predict: 60.0,
        t_past: 30.0,
        n_indep: 6.5e-6,
        n_path_coeff: 1.67e-9,
        mbsf: 700.0,
        anomaly_gm: 20.97,
        v_max: 0.3,
        n_candidates: 61,
        envelope_source: EnvelopeSource::SeafloorDepth,
        safety_margin: 3.0,
        safety_lookahead: 30.0,
        safety_trend_past: 10.0,
        v_recover: 1.0,
        safety_t_f: 5.0,
        jerk_weight: 1.0e7,
        jerk_regularization: 1.0e5,
        passband_hz: 0.1,
        plan_dt: 4.0,
        horizon_distance: 360.0,
        replan_period: 60.0,
        speed: 1.0,
        x_start: 0.0,
        a_max: 0.05,
        j_max: 0.01,
        map_error: 5.0,
        map_bias_window: 600.0,
        map_clearance: 10.0,
    };
}

impl Default for Params {
    fn default() -> Self {
        Params::DEFAULT
    }
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), PlannerError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(PlannerError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}

impl Params {
    /// Validate; the error names the first bad parameter.
    pub fn validate(&self) -> Result<(), PlannerError> {
        check("depth_target", self.depth_target, true, "must be finite")?;
        check(
            "prior_shallowest_seafloor_depth",
            self.prior_shallowest_seafloor_depth,
            true,
            "must be finite",
        )?;
        let s = self.altitude_min_safe;
        check("altitude_min_safe", s, s > 0.0, "must be > 0")?;
        check(
            "altitude_min",
            self.altitude_min,
            self.altitude_min > s,
            "must be > altitude_min_safe",
        )?;
        check(
            "altitude_max",
            self.altitude_max,
            self.altitude_max > self.altitude_min,
            "must be > altitude_min",
        )?;
        check(
            "altitude_target",
            self.altitude_target,
            self.altitude_target >= s,
            "must be >= altitude_min_safe",
        )?;
        check("t_f", self.t_f, self.t_f > 0.0, "must be > 0")?;
        check(
            "update_period",
            self.update_period,
            self.update_period >= self.t_f,
            "must be >= t_f (overlapping transitions would make the acceleration jump)",
        )?;
        check(
            "t_predict",
            self.t_predict,
            self.t_predict >= self.t_f,
            "must be >= t_f (eq 19)",
        )?;
        check("t_past", self.t_past, self.t_past > 0.0, "must be > 0")?;
        check("n_indep", self.n_indep, self.n_indep > 0.0, "must be > 0")?;
        check(
            "n_path_coeff",
            self.n_path_coeff,
            self.n_path_coeff >= 0.0,
            "must be >= 0",
        )?;
        check("mbsf", self.mbsf, self.mbsf >= 0.0, "must be >= 0")?;
        check(
            "anomaly_gm",
            self.anomaly_gm,
            self.anomaly_gm != 0.0,
            "must be nonzero",
        )?;
        check("v_max", self.v_max, self.v_max > 0.0, "must be > 0")?;
        check(
            "n_candidates",
            self.n_candidates as f64,
            self.n_candidates >= 2,
            "must be >= 2",
        )?;
        check(
            "safety_margin",
            self.safety_margin,
            self.safety_margin >= 0.0 && self.altitude_min - self.safety_margin > s,
            "must be >= 0 and keep altitude_min − safety_margin > altitude_min_safe",
        )?;
        check(
            "safety_lookahead",
            self.safety_lookahead,
            self.safety_lookahead >= 0.0,
            "must be >= 0",
        )?;
        check(
            "safety_trend_past",
            self.safety_trend_past,
            self.safety_trend_past > 0.0,
            "must be > 0",
        )?;
        check(
            "v_recover",
            self.v_recover,
            self.v_recover > 0.0,
            "must be > 0",
        )?;
        check(
            "safety_t_f",
            self.safety_t_f,
            self.safety_t_f > 0.0 && self.safety_t_f <= self.safety_lookahead,
            "must be > 0 and <= safety_lookahead",
        )?;
        let pos = |name, v: f64| check(name, v, v > 0.0, "must be > 0");
        check(
            "jerk_weight",
            self.jerk_weight,
            self.jerk_weight >= 0.0,
            "must be >= 0",
        )?;
        pos("jerk_regularization", self.jerk_regularization)?;
        check(
            "passband_hz",
            self.passband_hz,
            self.passband_hz > 0.0 && self.passband_hz * self.plan_dt < 0.5,
            "must be > 0 and below the QP grid's Nyquist frequency 1/(2 plan_dt)",
        )?;
        check(
            "plan_dt",
            self.plan_dt,
            self.plan_dt > 0.0 && self.plan_dt <= self.replan_period,
            "must be > 0 and <= replan_period",
        )?;
        pos("speed", self.speed)?;
        check(
            "horizon_distance",
            self.horizon_distance,
            self.horizon_distance >= 2.0 * self.speed * self.replan_period
                && self.horizon_distance / (self.speed * self.plan_dt) <= 5000.0,
            "must cover two replan_periods and at most 5000 QP steps",
        )?;
        check("x_start", self.x_start, true, "must be finite")?;
        // Only the optimal mode flies at map_clearance (the other modes' safety layer keeps
        // altitude_min), so only there must its trigger stay above the safety floor.
        check(
            "map_clearance",
            self.map_clearance,
            self.map_clearance > 0.0
                && (self.mode != Mode::Optimal
                    || self.map_clearance - self.safety_margin > self.altitude_min_safe),
            "must be > 0 and, in mode optimal, keep map_clearance − safety_margin > altitude_min_safe",
        )?;
        pos("a_max", self.a_max)?;
        pos("j_max", self.j_max)?;
        check(
            "map_error",
            self.map_error,
            self.map_error >= 0.0,
            "must be >= 0",
        )?;
        check(
            "map_bias_window",
            self.map_bias_window,
            self.map_bias_window >= 0.0,
            "must be >= 0 (0 = no online offset)",
        )?;
        Ok(())
    }

    /// The depth held by constant depth.
    pub fn constant_depth(&self) -> f64 {
        if self.use_depth_target {
            self.depth_target
        } else {
            self.prior_shallowest_seafloor_depth - self.altitude_target
        }
    }

    /// Eq 21 with the signal of eqs 4-5: `(GM/d²)² / (n_indep + k (v_f − v_i)²)`, `d = a + mbsf`.
    pub fn snr(&self, altitude: f64, v_f: f64, v_i: f64) -> f64 {
        let d = (altitude + self.mbsf).max(1e-3);
        let g = self.anomaly_gm / (d * d);
        g * g / (self.n_indep + self.n_path_coeff * (v_f - v_i).powi(2))
    }
}

/// Something the FMU wrapper should log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlannerEvent {
    /// No candidate ends inside the envelope; the nearest (safe) one was taken.
    OutsideEnvelope { time: f64, v_f: f64, distance: f64 },
    /// No candidate keeps the safety floor; the planner climbs as hard as allowed.
    NoSafeCandidate { time: f64, v_f: f64 },
    /// Smoothed: the safety layer took over (once per episode). `altitude` is the measured
    /// altitude, `predicted` the lowest altitude the abandoned plan was predicted to give
    /// within `safety_lookahead`.
    SafetyRecovery {
        time: f64,
        altitude: f64,
        predicted: f64,
    },
    /// Constant depth / altitude: the setpoint was raised to keep the safety floor.
    SafetyClamp { time: f64, z_goal: f64 },
    /// Optimal: the QP had no solution (`infeasible`: the map rises faster than the vehicle
    /// can climb; otherwise the solver failed); the planner climbs (safety layer).
    InfeasibleHorizon { time: f64, infeasible: bool },
}

/// How the last update chose v_f.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Choice {
    /// Best SNR among the safe candidates inside the envelope.
    BestSnr,
    /// Nearest to the envelope among the safe candidates.
    NearestEnvelope,
    /// Shallowest prediction (no safe candidate).
    Escape,
}

/// Diagnostics of one smoothed-planner update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    pub time: f64,
    pub z0: f64,
    pub v_i: f64,
    pub v_f: f64,
    /// Eq 19 for the chosen v_f.
    pub z_pred: f64,
    /// Envelope depths at t + t_predict (eq 20): shallow edge z₋ and deep edge z₊.
    pub z_shallow: f64,
    pub z_deep: f64,
    /// Seafloor depth now and its extrapolation slope, m and m/s.
    pub seafloor: f64,
    pub seafloor_rate: f64,
    pub snr: f64,
    pub n_inside: u32,
    pub n_safe: u32,
    pub choice: Choice,
}

/// One candidate's evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub v_f: f64,
    pub z_pred: f64,
    pub inside: bool,
    pub safe: bool,
    /// Distance of z_pred to the envelope interval (0 inside), m.
    pub distance: f64,
    pub snr: f64,
}

/// Outputs at one communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    pub z_goal: f64,
    pub v_goal: f64,
    pub events: Vec<PlannerEvent>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Sample {
    t: f64,
    depth: f64,
    altitude: f64,
}

/// The planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Planner {
    pub params: Params,
    /// Current transition (smoothed mode).
    pub segment: Segment,
    /// Scheduled time of the next update, s.
    pub next_update: f64,
    /// Time of the last update, s.
    pub last_update: f64,
    /// Last setpoint, m (for v_goal in constant altitude).
    pub z_goal: f64,
    pub last_time: f64,
    /// Diagnostics of the last smoothed update.
    pub last_selection: Option<Selection>,
    /// Smoothed: the safety layer is flying the climb setpoint (not eq 18).
    pub recovering: bool,
    /// Smoothed: number of safety-layer episodes so far.
    pub recoveries: u32,
    /// Last setpoint velocity, m/s.
    pub v_goal: f64,
    clamped: bool,
    history: VecDeque<Sample>,
    /// Optimal: the prior map.
    pub map: Option<PriorMap>,
    /// Optimal: the current plan (the setpoint when not recovering).
    pub plan: Option<Plan>,
    /// Optimal: estimated offset measured seafloor − map, m (None before the first sample).
    pub map_bias: Option<f64>,
    /// Optimal: QPs solved, and those without a solution.
    pub qp_solves: u32,
    pub qp_failures: u32,
    /// Optimal: the clarabel solver kept between updates (a cache, not state: a restored or
    /// cloned planner rebuilds it and plans the same to the bit).
    #[serde(skip)]
    qp: QpSolver,
}

fn finite(name: &'static str, value: f64) -> Result<(), PlannerError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlannerError::NonFiniteInput { name, value })
    }
}

/// Slack for comparing times and envelope edges (absorbs rounding of k·h sums).
const TIME_EPS: f64 = 1e-6;
const DEPTH_EPS: f64 = 1e-9;

impl Planner {
    /// Start at `t_start` from the first measurements. The smoothed planner starts level
    /// (v_i = 0) at the measured depth and plans its first transition immediately.
    pub fn new(
        params: Params,
        t_start: f64,
        depth: f64,
        altitude: f64,
    ) -> Result<(Self, Output), PlannerError> {
        Self::with_map(params, None, t_start, depth, altitude)
    }

    /// [`Planner::new`] with a prior map (required by mode `optimal`, unused otherwise).
    pub fn with_map(
        params: Params,
        map: Option<PriorMap>,
        t_start: f64,
        depth: f64,
        altitude: f64,
    ) -> Result<(Self, Output), PlannerError> {
        let mut p = Self::unstarted(params, map, t_start, depth)?;
        finite("time", t_start)?;
        finite("depth", depth)?;
        finite("altitude", altitude)?;
        let out = p.advance(t_start, depth, altitude);
        Ok((p, out))
    }

    /// A planner that has not taken its first measurement: validated, no plan yet. Off-line
    /// tools (`drape plan`) ask it for [`Planner::qp_problem`] to plan with the FMU's own QP.
    pub fn unstarted(
        params: Params,
        map: Option<PriorMap>,
        t_start: f64,
        depth: f64,
    ) -> Result<Self, PlannerError> {
        params.validate()?;
        if params.mode == Mode::Optimal && map.is_none() {
            return Err(PlannerError::MissingPriorMap);
        }
        Ok(Planner {
            params,
            segment: Segment::cruise(t_start, depth, 0.0, params.t_f),
            next_update: t_start,
            last_update: f64::NEG_INFINITY,
            z_goal: depth,
            last_time: t_start,
            last_selection: None,
            recovering: false,
            recoveries: 0,
            v_goal: 0.0,
            clamped: false,
            history: VecDeque::new(),
            map,
            plan: None,
            map_bias: None,
            qp_solves: 0,
            qp_failures: 0,
            qp: QpSolver::default(),
        })
    }

    /// The communication point `t` (end of a step) with the measurements sampled there.
    pub fn step(&mut self, t: f64, depth: f64, altitude: f64) -> Result<Output, PlannerError> {
        if !(t.is_finite() && t > self.last_time) {
            return Err(PlannerError::InvalidTime {
                time: t,
                previous: self.last_time,
            });
        }
        finite("depth", depth)?;
        finite("altitude", altitude)?;
        Ok(self.advance(t, depth, altitude))
    }

    fn advance(&mut self, t: f64, depth: f64, altitude: f64) -> Output {
        let dt = t - self.last_time;
        self.last_time = t;
        self.push_history(t, depth, altitude);
        let mut events = Vec::new();
        let p = self.params;
        let floor_goal = depth + altitude - p.altitude_min_safe;
        let (z_goal, v_goal) = match p.mode {
            Mode::ConstantDepth | Mode::ConstantAltitude => {
                let z = if p.mode == Mode::ConstantDepth {
                    p.constant_depth()
                } else {
                    depth + altitude - p.altitude_target
                };
                let z = if z > floor_goal {
                    if !self.clamped {
                        events.push(PlannerEvent::SafetyClamp {
                            time: t,
                            z_goal: floor_goal,
                        });
                    }
                    self.clamped = true;
                    floor_goal
                } else {
                    self.clamped = false;
                    z
                };
                let v = if p.mode == Mode::ConstantDepth || dt <= 0.0 {
                    0.0
                } else {
                    (z - self.z_goal) / dt
                };
                (z, v)
            }
            Mode::Smoothed => self.smoothed(t, depth, altitude, &mut events),
            Mode::Optimal => self.optimal(t, dt, depth, altitude, &mut events),
        };
        self.z_goal = z_goal;
        self.v_goal = v_goal;
        Output {
            z_goal,
            v_goal,
            events,
        }
    }

    /// Smoothed mode at communication point `t`: the scheduled eq 16-21 update, then the
    /// safety layer (docs/planner.md, "Safety layer").
    fn smoothed(
        &mut self,
        t: f64,
        depth: f64,
        altitude: f64,
        events: &mut Vec<PlannerEvent>,
    ) -> (f64, f64) {
        let p = self.params;
        let trigger = p.altitude_min - p.safety_margin;
        let (d_now, rate) = self.seafloor_trend(t);
        // The vehicle's lag behind the previous setpoint, counted only where it costs clearance.
        let lag = (depth - self.z_goal).max(0.0);
        if !self.recovering {
            // The setpoint now. A new plan or climb starts at (t, k.z, k.v), so k's position
            // and velocity stay the setpoint's this step: one `eval` per step.
            let k = self.segment.eval(t);
            if t >= self.next_update - TIME_EPS {
                let (seg, sel, e) = self.plan(t, k);
                self.commit(t, seg, sel);
                events.extend(e);
            }
            let predicted = self.plan_clearance(&self.segment, t, d_now, rate) - lag;
            if altitude >= trigger && predicted >= trigger {
                return (k.z, k.v);
            }
            self.recovering = true;
            self.recoveries += 1;
            events.push(PlannerEvent::SafetyRecovery {
                time: t,
                altitude,
                predicted,
            });
            // Abandon the transition: climb from the current setpoint position and velocity.
            self.segment = self.climb(t, k, d_now, rate);
            return (k.z, k.v);
        }
        let k = self.segment.eval(t);
        if t - self.segment.t0 < p.safety_t_f - TIME_EPS {
            return (k.z, k.v); // the climb transition is still running
        }
        let release = p.altitude_min - 0.5 * p.safety_margin;
        if altitude >= release {
            let (seg, sel, e) = self.plan(t, k);
            if self.plan_clearance(&seg, t, d_now, rate) - lag >= release {
                self.recovering = false;
                self.commit(t, seg, sel);
                events.extend(e);
                return (k.z, k.v);
            }
        }
        self.segment = self.climb(t, k, d_now, rate);
        (k.z, k.v)
    }

    /// The lowest altitude the mode plans for: `map_clearance` (optimal) or `altitude_min`.
    fn floor_altitude(&self) -> f64 {
        match self.params.mode {
            Mode::Optimal => self.params.map_clearance,
            _ => self.params.altitude_min,
        }
    }

    /// Along-track position at planner time `t` (constant surge from `x_start`).
    pub fn x_at(&self, t: f64) -> f64 {
        self.params.x_start + self.params.speed * t
    }

    /// Optimal: the map offset used by the floor, clamped to ±map_error.
    pub fn map_offset(&self) -> f64 {
        let e = self.params.map_error;
        self.map_bias.unwrap_or(0.0).clamp(-e, e)
    }

    /// Optimal: the QP of an update at `t` from the setpoint state `start`.
    pub fn qp_problem(&self, t: f64, start: Kinematics) -> Option<QpProblem> {
        let p = &self.params;
        let map = self.map.as_ref()?;
        let n = (p.horizon_distance / (p.speed * p.plan_dt)).ceil().max(1.0) as usize;
        let c = self.map_offset();
        let z_floor = (1..=n)
            .map(|k| {
                map.depth_at(self.x_at(t + k as f64 * p.plan_dt)) + c
                    - p.map_error
                    - p.map_clearance
            })
            .collect();
        let taps = 2 * (1.0 / (p.passband_hz * p.plan_dt)).ceil() as usize + 1;
        Some(QpProblem {
            h: p.plan_dt,
            start,
            z_floor,
            lambda: p.jerk_weight,
            epsilon: p.jerk_regularization,
            fir: optimal::lowpass_fir(p.passband_hz, p.plan_dt, taps),
            v_max: p.v_max,
            a_max: p.a_max,
            j_max: p.j_max,
        })
    }

    fn solve_qp(&mut self, t: f64, start: Kinematics) -> Result<Plan, QpError> {
        self.qp_solves += 1;
        let r = match self.qp_problem(t, start) {
            Some(q) => self.qp.solve(&q, t),
            None => Err(QpError::Solver("no prior map".to_string())),
        };
        if r.is_err() {
            self.qp_failures += 1;
        }
        r
    }

    /// Optimal: the setpoint's state now (the plan, or the climb while recovering).
    fn optimal_state(&self, t: f64) -> Kinematics {
        match (&self.plan, self.recovering) {
            (Some(plan), false) => plan.eval(t),
            _ => self.segment.eval(t),
        }
    }

    /// Optimal: a climb that clears the map floor over the safety look-ahead (used when the
    /// QP has no solution): eqs 17-18 over `safety_t_f`, climbing or holding only.
    fn map_climb(&self, t: f64, now: Kinematics) -> Segment {
        // The shallowest map floor of the whole horizon: safe whatever lies ahead.
        let target = self
            .qp_problem(t, now)
            .map(|q| q.z_floor.iter().copied().fold(now.z, f64::min))
            .unwrap_or(now.z);
        self.climb_to(t, now, target)
    }

    /// Optimal mode at communication point `t`: the online map correction, the scheduled QP
    /// update from the current setpoint state (so z, v, a are continuous at a replan), and
    /// the safety layer on the measured altitude (docs/planner.md, "Optimal planner").
    fn optimal(
        &mut self,
        t: f64,
        dt: f64,
        depth: f64,
        altitude: f64,
        events: &mut Vec<PlannerEvent>,
    ) -> (f64, f64) {
        let p = self.params;
        // map_bias_window = 0: no online offset, the map as given (as `drape plan` plans it).
        if let Some(map) = self.map.as_ref().filter(|_| p.map_bias_window > 0.0) {
            let r = depth + altitude - map.depth_at(self.x_at(t));
            let w = (dt / p.map_bias_window).clamp(0.0, 1.0);
            self.map_bias = Some(match self.map_bias {
                None => r,
                Some(b) => b + w * (r - b),
            });
        }
        let trigger = p.map_clearance - p.safety_margin;
        let (d_now, rate) = self.seafloor_trend(t);
        if !self.recovering {
            if t >= self.next_update - TIME_EPS {
                let now = self.optimal_state(t);
                match self.solve_qp(t, now) {
                    Ok(plan) => {
                        self.plan = Some(plan);
                        self.schedule(t);
                    }
                    Err(e) => {
                        events.push(PlannerEvent::InfeasibleHorizon {
                            time: t,
                            infeasible: matches!(e, QpError::Infeasible(_)),
                        });
                        self.recovering = true;
                        self.recoveries += 1;
                        self.segment = self.map_climb(t, now);
                        let k = self.segment.eval(t);
                        return (k.z, k.v);
                    }
                }
            }
            let k = self.optimal_state(t);
            if altitude >= trigger {
                return (k.z, k.v);
            }
            self.recovering = true;
            self.recoveries += 1;
            events.push(PlannerEvent::SafetyRecovery {
                time: t,
                altitude,
                predicted: altitude,
            });
            self.segment = self.climb(t, k, d_now, rate);
            let k = self.segment.eval(t);
            return (k.z, k.v);
        }
        let k = self.segment.eval(t);
        if t - self.segment.t0 < p.safety_t_f - TIME_EPS {
            return (k.z, k.v);
        }
        let release = p.map_clearance - 0.5 * p.safety_margin;
        if altitude >= release {
            if let Ok(plan) = self.solve_qp(t, k) {
                self.plan = Some(plan);
                self.recovering = false;
                self.schedule(t);
                return (k.z, k.v);
            }
        }
        let mc = self.map_climb(t, k);
        let sc = self.climb(t, k, d_now, rate);
        // The steeper of the two climbs (smaller v_f: shallower).
        self.segment = if mc.v_f <= sc.v_f { mc } else { sc };
        (k.z, k.v)
    }

    /// Keep the QP schedule on `t + n·replan_period` (restarted at `t` after a safety-layer
    /// episode).
    fn schedule(&mut self, t: f64) {
        self.last_update = t;
        if self.next_update < t - TIME_EPS {
            self.next_update = t;
        }
        while self.next_update <= t + TIME_EPS {
            self.next_update += self.params.replan_period;
        }
    }

    /// The safety layer's climb transition from the setpoint state `now`: eqs 17-18 over
    /// `safety_t_f` to the final velocity whose eq-19 prediction reaches the envelope floor
    /// over the seafloor extrapolated `safety_lookahead` ahead (the seafloor now when it
    /// falls), limited to `[−v_recover, 0]`: it climbs or holds, never dives.
    fn climb(&self, t: f64, now: Kinematics, d_now: f64, rate: f64) -> Segment {
        let p = &self.params;
        let target = d_now.min(d_now + rate * p.safety_lookahead) - self.floor_altitude();
        self.climb_to(t, now, target)
    }

    /// A climb transition from `now` (eqs 17-18 over `safety_t_f`) to the final velocity
    /// whose eq-19 prediction reaches depth `target` in `safety_lookahead`, limited to
    /// `[−v_recover, 0]`: it climbs or holds, never dives.
    fn climb_to(&self, t: f64, now: Kinematics, target: f64) -> Segment {
        let p = &self.params;
        let v_f = Segment::v_f_for(now.z, now.v, p.safety_t_f, p.safety_lookahead, target)
            .clamp(-p.v_recover, 0.0);
        Segment {
            t0: t,
            z0: now.z,
            v_i: now.v,
            v_f,
            t_f: p.safety_t_f,
        }
    }

    /// Measured seafloor depth now and its trend over `safety_trend_past` (the safety
    /// layer's extrapolation, independent of eq 20's `t_past` and `envelope_source`).
    pub fn seafloor_trend(&self, t: f64) -> (f64, f64) {
        let (now, past, span) =
            self.lookback(t, self.params.safety_trend_past, |s| s.depth + s.altitude);
        (now, if span > 0.0 { (now - past) / span } else { 0.0 })
    }

    /// Smallest altitude `seafloor + rate·τ − z(t + τ)` the segment gives over
    /// τ ∈ [0, safety_lookahead]. Exact by the argument of [`Planner::min_clearance`]: the
    /// clearance is monotone-derivative on the transition and linear after it.
    pub fn plan_clearance(&self, seg: &Segment, t: f64, seafloor: f64, rate: f64) -> f64 {
        let end = t + self.params.safety_lookahead;
        let clear = |s: f64| seafloor + rate * (s - t) - seg.z_at(s);
        let inner = [Some(seg.t_f), seg.time_of_velocity(rate)];
        inner
            .into_iter()
            .flatten()
            .map(|tau| seg.t0 + tau)
            .filter(|s| *s > t && *s < end)
            .map(clear)
            .fold(clear(t).min(clear(end)), f64::min)
    }

    fn push_history(&mut self, t: f64, depth: f64, altitude: f64) {
        self.history.push_back(Sample { t, depth, altitude });
        // Keep one sample older than t − max(t_past, safety_trend_past) for the interpolation.
        let keep = self.params.t_past.max(self.params.safety_trend_past);
        while self.history.len() > 2 && self.history[1].t <= t - keep {
            self.history.pop_front();
        }
    }

    /// (seafloor-or-altitude value at t, value at t − t_past, their time difference), by
    /// linear interpolation of the history; the oldest sample if the history is shorter.
    fn lookback(&self, t: f64, past: f64, value: impl Fn(&Sample) -> f64) -> (f64, f64, f64) {
        let now = self.history.back().map(&value).unwrap_or(0.0);
        let target = t - past;
        let Some(first) = self.history.front() else {
            return (now, now, 0.0);
        };
        if first.t >= target {
            return (now, value(first), t - first.t);
        }
        // The history is in time order (push_history appends): the first sample at or after
        // `target` by bisection; it and its predecessor bracket `target` (first.t < target).
        let i = self.history.partition_point(|s| s.t < target);
        if let (Some(a), Some(b)) = (self.history.get(i.wrapping_sub(1)), self.history.get(i)) {
            let s = if b.t > a.t {
                (target - a.t) / (b.t - a.t)
            } else {
                0.0
            };
            return (now, value(a) + s * (value(b) - value(a)), t - target);
        }
        (now, value(first), t - first.t)
    }

    /// Predicted seafloor (depth now, rate) per eq 20 and the chosen [`EnvelopeSource`].
    pub fn seafloor_prediction(&self, t: f64) -> (f64, f64) {
        let tp = self.params.t_past;
        let (d_now, _, _) = self.lookback(t, tp, |s| s.depth + s.altitude);
        let (now, past, span) = match self.params.envelope_source {
            EnvelopeSource::SeafloorDepth => self.lookback(t, tp, |s| s.depth + s.altitude),
            EnvelopeSource::AltitudeLiteral => self.lookback(t, tp, |s| s.altitude),
        };
        let rate = if span > 0.0 { (now - past) / span } else { 0.0 };
        (d_now, rate)
    }

    /// The candidate final velocities: the grid on [−v_max, v_max], v_i itself, and the
    /// three velocities whose eq-19 prediction lands exactly on the shallow edge, the deep
    /// edge and the middle of the envelope (when within ±v_max).
    pub fn candidate_velocities(&self, z0: f64, v_i: f64, z_shallow: f64, z_deep: f64) -> Vec<f64> {
        let p = &self.params;
        let n = p.n_candidates as usize;
        let mut v: Vec<f64> = (0..n)
            .map(|i| p.v_max * (2.0 * i as f64 / (n - 1) as f64 - 1.0))
            .collect();
        let extra = [v_i].into_iter().chain(
            [z_shallow, z_deep, 0.5 * (z_shallow + z_deep)]
                .map(|z| Segment::v_f_for(z0, v_i, p.t_f, p.t_predict, z)),
        );
        v.extend(extra.filter(|x| x.abs() <= p.v_max + 1e-12));
        v
    }

    /// Evaluate every candidate of an update at time `t` from the setpoint state (z0, v_i).
    pub fn evaluate(
        &self,
        t: f64,
        z0: f64,
        v_i: f64,
        seafloor: f64,
        rate: f64,
    ) -> (Vec<Candidate>, f64, f64) {
        let p = &self.params;
        let d_pred = seafloor + rate * p.t_predict;
        let z_shallow = d_pred - p.altitude_max;
        let z_deep = d_pred - p.altitude_min;
        let cands = self
            .candidate_velocities(z0, v_i, z_shallow, z_deep)
            .into_iter()
            .map(|v_f| {
                let seg = Segment {
                    t0: t,
                    z0,
                    v_i,
                    v_f,
                    t_f: p.t_f,
                };
                let z_pred = seg.predict(p.t_predict);
                let distance = if z_pred < z_shallow - DEPTH_EPS {
                    z_shallow - z_pred
                } else if z_pred > z_deep + DEPTH_EPS {
                    z_pred - z_deep
                } else {
                    0.0
                };
                Candidate {
                    v_f,
                    z_pred,
                    inside: distance == 0.0,
                    safe: self.min_clearance(&seg, seafloor, rate)
                        >= p.altitude_min_safe - DEPTH_EPS,
                    distance,
                    snr: p.snr(d_pred - z_pred, v_f, v_i),
                }
            })
            .collect();
        (cands, z_shallow, z_deep)
    }

    /// Smallest predicted altitude `D(τ) − z(τ)` over τ ∈ [0, t_predict], with the seafloor
    /// extrapolated linearly. On [0, t_f] the clearance has derivative `rate − v(τ)`, monotone
    /// because v is; it can have an interior minimum only where v(τ) = rate. After t_f both
    /// are straight lines, so the ends suffice.
    pub fn min_clearance(&self, seg: &Segment, seafloor: f64, rate: f64) -> f64 {
        let p = &self.params;
        let clear = |tau: f64| seafloor + rate * tau - seg.z_at(seg.t0 + tau);
        let mut m = clear(0.0).min(clear(p.t_f)).min(clear(p.t_predict));
        if let Some(tau) = seg.time_of_velocity(rate) {
            m = m.min(clear(tau));
        }
        m
    }

    /// Make an update the current plan and keep the schedule on the grid
    /// `t + n·update_period` (restarted at `t` after a safety-layer episode).
    fn commit(&mut self, t: f64, seg: Segment, sel: Selection) {
        self.segment = seg;
        self.last_selection = Some(sel);
        self.last_update = t;
        if self.next_update < t - TIME_EPS {
            self.next_update = t;
        }
        while self.next_update <= t + TIME_EPS {
            self.next_update += self.params.update_period;
        }
    }

    /// One smoothed-planner update (§V-B) at time `t` from the setpoint state `now`: the new
    /// segment, its diagnostics and the warning it calls for.
    fn plan(&self, t: f64, now: Kinematics) -> (Segment, Selection, Option<PlannerEvent>) {
        let p = self.params;
        let (seafloor, rate) = self.seafloor_prediction(t);
        let (cands, z_shallow, z_deep) = self.evaluate(t, now.z, now.v, seafloor, rate);
        let n_inside = cands.iter().filter(|c| c.inside && c.safe).count() as u32;
        let n_safe = cands.iter().filter(|c| c.safe).count() as u32;
        let better_snr = |a: &&Candidate, b: &&Candidate| {
            a.snr
                .total_cmp(&b.snr)
                .then_with(|| (b.v_f - now.v).abs().total_cmp(&(a.v_f - now.v).abs()))
        };
        let (best, choice) = if let Some(c) = cands
            .iter()
            .filter(|c| c.inside && c.safe)
            .max_by(better_snr)
        {
            (*c, Choice::BestSnr)
        } else if let Some(c) = cands.iter().filter(|c| c.safe).min_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then_with(|| b.snr.total_cmp(&a.snr))
        }) {
            (*c, Choice::NearestEnvelope)
        } else {
            let c = cands
                .iter()
                .min_by(|a, b| a.z_pred.total_cmp(&b.z_pred))
                .copied()
                .unwrap_or(Candidate {
                    v_f: -p.v_max,
                    z_pred: f64::NAN,
                    inside: false,
                    safe: false,
                    distance: f64::NAN,
                    snr: 0.0,
                });
            (c, Choice::Escape)
        };
        let seg = Segment {
            t0: t,
            z0: now.z,
            v_i: now.v,
            v_f: best.v_f,
            t_f: p.t_f,
        };
        let sel = Selection {
            time: t,
            z0: now.z,
            v_i: now.v,
            v_f: best.v_f,
            z_pred: best.z_pred,
            z_shallow,
            z_deep,
            seafloor,
            seafloor_rate: rate,
            snr: best.snr,
            n_inside,
            n_safe,
            choice,
        };
        let event = match choice {
            Choice::BestSnr => None,
            Choice::NearestEnvelope => Some(PlannerEvent::OutsideEnvelope {
                time: t,
                v_f: best.v_f,
                distance: best.distance,
            }),
            Choice::Escape => Some(PlannerEvent::NoSafeCandidate {
                time: t,
                v_f: best.v_f,
            }),
        };
        (seg, sel, event)
    }
}
