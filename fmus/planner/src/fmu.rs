//! The Planner FMU: variable table (single source of truth) and the [`Model`] glue.
//! Planners: [`crate::model`]; smooth step: [`crate::smooth`].

use crate::model::{EnvelopeSource, Mode, Params, Planner, PlannerError, PlannerEvent};
use crate::optimal::PriorMap;
use drape_export::units::*;
use drape_export::{
    Ctx, DefaultExperiment, Dep, FmiEnum, Model, ModelError, StepOutcome, Table, Values, Var,
};
use drape_world::bathymetry::{BathyError, BathymetryMap, Line, VerticalSense};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// GM of the anomaly, m³/s².
pub const M3_PER_S2: Unit = Unit::new("m3/s2").m(3).s(-2);
/// λ and ε of the optimal planner: metres of altitude per (m²/s⁵) of jerk energy.
pub const S5_PER_M: Unit = Unit::new("s5/m").m(-1).s(5);

// The FMI Enumerations: items, index conversion and start value from the Rust enums.
drape_export::fmi_enum! {
    Mode as "PlannerMode", "Trajectory planner", default Params::DEFAULT.mode, {
        ConstantDepth => ("constant_depth", "Hold depth_target, or (use_depth_target = false) prior_shallowest_seafloor_depth − altitude_target"),
        ConstantAltitude => ("constant_altitude", "Follow the measured altitude to altitude_target at the sensor rate"),
        Smoothed => ("smoothed", "Smoothed predictive planner of §V (eqs 16-21)"),
        Optimal => ("optimal", "Receding-horizon QP on the prior map: in-band jerk energy against mean altitude (needs prior_map_csv or prior_map_file)"),
    }
}

drape_export::fmi_enum! {
    EnvelopeSource as "EnvelopeSource", "Seafloor extrapolation in eq 20", default Params::DEFAULT.envelope_source, {
        SeafloorDepth => ("seafloor_depth", "Extrapolate the measured seafloor depth (depth + altitude)"),
        AltitudeLiteral => ("altitude_literal", "Eq 20 as printed: slope from the altitude history alone"),
    }
}

// Inputs
pub const DEPTH: Var = Var::real(1, "depth")
    .input()
    .start(1900.0)
    .unit(&M)
    .describe("Measured depth, positive down");
pub const ALTITUDE: Var = Var::real(2, "altitude")
    .input()
    .start(100.0)
    .unit(&M)
    .describe("Measured altitude above the seafloor (DVL), positive up");
// Outputs
pub const Z_GOAL: Var = Var::real(10, "z_goal")
    .output()
    .unit(&M)
    .describe("Depth setpoint at the end of the step (smoothed: eq 18), positive down")
    .initial_depends_on(&[Dep::on(&DEPTH), Dep::on(&ALTITUDE)]);
pub const V_GOAL: Var = Var::real(11, "v_goal")
    .output()
    .unit(&M_PER_S)
    .describe("Setpoint velocity (smoothed: derivative of eq 18; constant altitude: rate over the step; constant depth: 0)");
// Parameters
/// Starts at `Params::DEFAULT.mode` = `constant_depth`, the safe planner (docs/planner.md,
/// "Default mode"): SSP tools that cannot set an Enumeration (libcosim 0.11.2) then run the
/// default survey.
pub const MODE: Var = Var::enumeration_of::<Mode>(1, "mode")
    .parameter()
    .describe("Planner: constant_depth, constant_altitude, smoothed or optimal");
pub const N_CANDIDATES: Var = Var::integer(2, "n_candidates")
    .parameter()
    .start_int(Params::DEFAULT.n_candidates as i32)
    .describe("Grid candidates for v_f on [−v_max, v_max] (plus v_i and the three envelope-targeting velocities)");
pub const ENVELOPE_SOURCE: Var = Var::enumeration_of::<EnvelopeSource>(3, "envelope_source")
    .parameter()
    .describe("Seafloor extrapolation of eq 20");
pub const USE_DEPTH_TARGET: Var = Var::boolean(1, "use_depth_target")
    .parameter()
    .start_bool(Params::DEFAULT.use_depth_target)
    .describe("constant_depth: true holds depth_target; false holds prior_shallowest_seafloor_depth − altitude_target");
pub const DEPTH_TARGET: Var = Var::real(100, "depth_target")
    .parameter()
    .start(Params::DEFAULT.depth_target)
    .unit(&M)
    .describe("constant_depth: depth held when use_depth_target is true");
pub const PRIOR_SHALLOWEST: Var = Var::real(101, "prior_shallowest_seafloor_depth")
    .parameter()
    .start(Params::DEFAULT.prior_shallowest_seafloor_depth)
    .unit(&M)
    .describe("constant_depth: shallowest seafloor depth of the prior map (used when use_depth_target is false)");
pub const ALTITUDE_TARGET: Var = Var::real(102, "altitude_target")
    .parameter()
    .start(Params::DEFAULT.altitude_target)
    .unit(&M)
    .describe("constant_altitude: altitude held; constant_depth: clearance over the prior shallowest point");
pub const ALTITUDE_MIN: Var = Var::real(103, "altitude_min")
    .parameter()
    .start(Params::DEFAULT.altitude_min)
    .unit(&M)
    .describe("smoothed: lower edge a₋ of the altitude envelope (eq 20)");
pub const ALTITUDE_MAX: Var = Var::real(104, "altitude_max")
    .parameter()
    .start(Params::DEFAULT.altitude_max)
    .unit(&M)
    .describe("smoothed: upper edge a₊ of the altitude envelope (eq 20)");
pub const ALTITUDE_MIN_SAFE: Var = Var::real(105, "altitude_min_safe")
    .parameter()
    .start(Params::DEFAULT.altitude_min_safe)
    .unit(&M)
    .describe("Hard safety floor: no planned path goes below this altitude (all modes)");
pub const UPDATE_PERIOD: Var = Var::real(106, "update_period")
    .parameter()
    .start(Params::DEFAULT.update_period)
    .unit(&S)
    .describe("smoothed: time between trajectory updates (§V: 0.1 Hz); must be >= t_f");
pub const T_F: Var = Var::real(107, "t_f")
    .parameter()
    .start(Params::DEFAULT.t_f)
    .unit(&S)
    .describe("smoothed: transition length t_f (eqs 17-18)");
pub const T_PREDICT: Var = Var::real(108, "t_predict")
    .parameter()
    .start(Params::DEFAULT.t_predict)
    .unit(&S)
    .describe("smoothed: prediction horizon t_predict (eqs 19-20)");
pub const T_PAST: Var = Var::real(109, "t_past")
    .parameter()
    .start(Params::DEFAULT.t_past)
    .unit(&S)
    .describe(
        "smoothed: look-back of the seafloor/altitude history in eq 20 (t − t_past of the paper)",
    );
pub const N_INDEP: Var = Var::real(110, "n_indep")
    .parameter()
    .start(Params::DEFAULT.n_indep)
    .unit(&M2_PER_S4)
    .display("mGal2")
    .describe(
        "smoothed: path-independent noise n_indep of eq 21 (same unit as the signal (GM/d²)²)",
    );
pub const N_PATH_COEFF: Var = Var::real(111, "n_path_coeff")
    .parameter()
    .start(Params::DEFAULT.n_path_coeff)
    .unit(&PER_S2)
    .describe("smoothed: n_path = n_path_coeff·(v_f − v_i)² (eq 21)");
pub const MBSF: Var = Var::real(112, "mbsf")
    .parameter()
    .start(Params::DEFAULT.mbsf)
    .unit(&M)
    .describe("smoothed: expected anomaly depth below the seafloor (eq 5)");
pub const ANOMALY_GM: Var = Var::real(113, "anomaly_gm")
    .parameter()
    .start(Params::DEFAULT.anomaly_gm)
    .unit(&M3_PER_S2)
    .describe("smoothed: GM of the point anomaly (eq 4); scales the SNR only, never the choice");
pub const V_MAX: Var = Var::real(114, "v_max")
    .parameter()
    .start(Params::DEFAULT.v_max)
    .unit(&M_PER_S)
    .describe("smoothed: largest |v_f| considered");
pub const SAFETY_MARGIN: Var = Var::real(115, "safety_margin")
    .parameter()
    .start(Params::DEFAULT.safety_margin)
    .unit(&M)
    .describe("smoothed safety layer: takes over when the measured or predicted altitude falls below altitude_min − safety_margin; hands back above altitude_min − safety_margin/2");
pub const SAFETY_LOOKAHEAD: Var = Var::real(116, "safety_lookahead")
    .parameter()
    .start(Params::DEFAULT.safety_lookahead)
    .unit(&S)
    .describe("smoothed safety layer: look-ahead of the check on the current plan, and lead of the climb target");
pub const SAFETY_TREND_PAST: Var = Var::real(117, "safety_trend_past")
    .parameter()
    .start(Params::DEFAULT.safety_trend_past)
    .unit(&S)
    .describe("smoothed safety layer: baseline of the measured seafloor trend it extrapolates");
pub const V_RECOVER: Var = Var::real(118, "v_recover")
    .parameter()
    .start(Params::DEFAULT.v_recover)
    .unit(&M_PER_S)
    .describe("smoothed safety layer: largest climb speed of its setpoint (not limited by v_max)");
pub const SAFETY_T_F: Var = Var::real(119, "safety_t_f")
    .parameter()
    .start(Params::DEFAULT.safety_t_f)
    .unit(&S)
    .describe("smoothed safety layer: length and replanning period of its climb transitions (eqs 17-18); <= safety_lookahead");

pub const PRIOR_MAP_CSV: Var = Var::string(1, "prior_map_csv")
    .parameter()
    .start_str("")
    .describe("optimal: prior bathymetric map, CSV of x (m), depth (m, positive down); relative paths resolve against the FMU resources; empty = none (required by optimal)");
pub const PRIOR_MAP_FILE: Var = Var::string(2, "prior_map_file")
    .parameter()
    .start_str("")
    .describe("optimal: prior map as a grid or soundings (.tif/.tiff GeoTIFF, .asc ESRI ASCII, .xyz/.csv/.txt x y z), sampled along prior_map_line; relative paths resolve against the FMU resources; empty = none; not with prior_map_csv");
pub const PRIOR_MAP_LINE: Var = Var::string(3, "prior_map_line")
    .parameter()
    .start_str("")
    .describe("optimal: the survey line on prior_map_file, \"X0,Y0:X1,Y1\" in the map's projected metres; the plan's x is the distance along it from X0,Y0");
pub const PRIOR_MAP_VALUES: Var = Var::string(4, "prior_map_values")
    .parameter()
    .start_str("auto")
    .describe("optimal: prior_map_file holds depth (positive down), elevation (positive up, negated) or auto (from the values' sign; mixed signs refused)");
pub const PRIOR_MAP_STEP: Var = Var::real(133, "prior_map_step")
    .parameter()
    .start(0.0)
    .unit(&M)
    .describe("optimal: spacing of the samples of prior_map_file along prior_map_line (the line is split evenly, at most this); 0 = the map's cell size");
// FMI 3.0 only: the prior map as arrays, with no file (the FMI 2.0 build has prior_map_csv).
pub const PRIOR_MAP_N: Var = Var::structural(1, "prior_map_n")
    .describe("optimal (FMI 3.0): number of nodes of prior_map_x and prior_map_depth; 0 = none (the prior map comes from prior_map_csv or prior_map_file); set in Configuration Mode");
pub const PRIOR_MAP_X: Var = Var::real_array(134, "prior_map_x", &PRIOR_MAP_N)
    .unit(&M)
    .describe("optimal (FMI 3.0): prior map nodes' x, strictly increasing, at least 2; the same profile as prior_map_csv's rows; not with prior_map_csv or prior_map_file");
pub const PRIOR_MAP_DEPTH: Var = Var::real_array(135, "prior_map_depth", &PRIOR_MAP_N)
    .unit(&M)
    .describe("optimal (FMI 3.0): prior map depth (positive down) at each prior_map_x");
pub const JERK_WEIGHT: Var = Var::real(120, "jerk_weight")
    .parameter()
    .start(Params::DEFAULT.jerk_weight)
    .unit(&S5_PER_M)
    .describe("optimal: λ, weight of the in-band jerk energy (eq 8's path noise) against the mean altitude above the floor");
pub const JERK_REGULARIZATION: Var = Var::real(121, "jerk_regularization")
    .parameter()
    .start(Params::DEFAULT.jerk_regularization)
    .unit(&S5_PER_M)
    .describe(
        "optimal: ε, weight of the full-band jerk energy (keeps the plan smooth out of band)",
    );
pub const PASSBAND_HZ: Var = Var::real(122, "passband_hz")
    .parameter()
    .start(Params::DEFAULT.passband_hz)
    .unit(&HZ)
    .describe("optimal: cut-off of the reduction's low-pass; the jerk penalty's FIR pass band");
pub const PLAN_DT: Var = Var::real(123, "plan_dt")
    .parameter()
    .start(Params::DEFAULT.plan_dt)
    .unit(&S)
    .describe("optimal: QP grid step (piecewise-constant jerk); <= replan_period");
pub const HORIZON_DISTANCE: Var = Var::real(124, "horizon_distance")
    .parameter()
    .start(Params::DEFAULT.horizon_distance)
    .unit(&M)
    .describe("optimal: receding horizon ahead of the vehicle");
pub const REPLAN_PERIOD: Var = Var::real(131, "replan_period")
    .parameter()
    .start(Params::DEFAULT.replan_period)
    .unit(&S)
    .describe(
        "optimal: period of the QP updates; >= plan_dt, horizon_distance >= 2 speed replan_period",
    );
pub const MAP_CLEARANCE: Var = Var::real(132, "map_clearance")
    .parameter()
    .start(Params::DEFAULT.map_clearance)
    .unit(&M)
    .describe("optimal: lowest planned altitude above map − map_error; its safety layer engages at map_clearance − safety_margin");
pub const SPEED: Var = Var::real(125, "speed")
    .parameter()
    .start(Params::DEFAULT.speed)
    .unit(&M_PER_S)
    .describe("optimal: along-track speed (the Vehicle's u) for the position on the map");
pub const X_START: Var = Var::real(126, "x_start")
    .parameter()
    .start(Params::DEFAULT.x_start)
    .unit(&M)
    .describe("optimal: along-track position at the first doStep (the Vehicle's x0)");
pub const A_MAX: Var = Var::real(127, "a_max")
    .parameter()
    .start(Params::DEFAULT.a_max)
    .unit(&M_PER_S2)
    .describe("optimal: largest planned vertical acceleration (below the controller's tau_max)");
pub const J_MAX: Var = Var::real(128, "j_max")
    .parameter()
    .start(Params::DEFAULT.j_max)
    .unit(&M_PER_S3)
    .describe("optimal: largest planned jerk");
pub const MAP_ERROR: Var = Var::real(129, "map_error")
    .parameter()
    .start(Params::DEFAULT.map_error)
    .unit(&M)
    .describe("optimal: error bound of the prior map; the planned floor is map − map_error − map_clearance (after the online offset)");
pub const MAP_BIAS_WINDOW: Var = Var::real(130, "map_bias_window")
    .parameter()
    .start(Params::DEFAULT.map_bias_window)
    .unit(&S)
    .describe("optimal: time constant of the online offset measured seafloor − map (clamped to ±map_error); 0 = no offset, the map as given");

pub const TABLE: Table = Table {
    model_identifier: "Planner",
    description: "Depth setpoint: constant depth, constant altitude, or the smoothed predictive planner of §V (eqs 16-21)",
    variables: &[
        DEPTH,
        ALTITUDE,
        Z_GOAL,
        V_GOAL,
        MODE,
        N_CANDIDATES,
        ENVELOPE_SOURCE,
        USE_DEPTH_TARGET,
        DEPTH_TARGET,
        PRIOR_SHALLOWEST,
        ALTITUDE_TARGET,
        ALTITUDE_MIN,
        ALTITUDE_MAX,
        ALTITUDE_MIN_SAFE,
        UPDATE_PERIOD,
        T_F,
        T_PREDICT,
        T_PAST,
        N_INDEP,
        N_PATH_COEFF,
        MBSF,
        ANOMALY_GM,
        V_MAX,
        SAFETY_MARGIN,
        SAFETY_LOOKAHEAD,
        SAFETY_TREND_PAST,
        V_RECOVER,
        SAFETY_T_F,
        PRIOR_MAP_CSV,
        PRIOR_MAP_FILE,
        PRIOR_MAP_LINE,
        PRIOR_MAP_VALUES,
        PRIOR_MAP_STEP,
        JERK_WEIGHT,
        JERK_REGULARIZATION,
        PASSBAND_HZ,
        PLAN_DT,
        HORIZON_DISTANCE,
        SPEED,
        X_START,
        A_MAX,
        J_MAX,
        MAP_ERROR,
        MAP_BIAS_WINDOW,
        REPLAN_PERIOD,
        MAP_CLEARANCE,
        PRIOR_MAP_N,
        PRIOR_MAP_X,
        PRIOR_MAP_DEPTH,
    ],
    enum_types: &[Mode::TYPE, EnvelopeSource::TYPE],
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 600.0,
        step: 0.1,
    },
    documentation: r#"<p>Smoothed planner (§V). Smooth step, eq 16, and its integral F (Gauss-Legendre quadrature, F(1) = 1/2):</p>
<pre>f(x) = e^{−1/x} / (e^{−1/x} + e^{−1/(1−x)}),  0 &lt; x &lt; 1</pre>
<p>Every update_period it starts a transition from the current setpoint (z0, v_i) to a chosen v_f (eqs 17-18):</p>
<pre>x = (t − t0)/t_f,  z(t) = F(x)(v_f − v_i) t_f + v_i t_f x + z0</pre>
<p>evaluated at every communication point (a straight line at v_f after x = 1). v_f maximises eq 21,
SNR = (GM/d²)² / (n_indep + n_path_coeff (v_f − v_i)²) with d = altitude + mbsf at t0 + t_predict (eqs 4-5, 19),
among candidates whose eq-19 prediction lies in the envelope of eq 20 (seafloor extrapolated from t_past ago)
and whose whole path keeps altitude_min_safe above the extrapolated seafloor. No candidate inside: the nearest
safe one, with a warning; none safe: the shallowest, with a warning.
Safety layer: when the measured altitude, or the altitude the current plan gives within safety_lookahead over the
seafloor trend of the last safety_trend_past, falls below altitude_min − safety_margin, the transition is abandoned and
the setpoint climbs in transitions of safety_t_f (at most v_recover, not limited by v_max) towards the envelope floor until
the vehicle is back above altitude_min − safety_margin/2 and a new plan from the current setpoint passes the same check
(warning once per episode).
Optimal: every replan_period a convex QP over horizon_distance ahead (clarabel), from the current setpoint's
position, velocity and acceleration: minimise jerk_weight · (energy of the jerk low-passed at passband_hz) + jerk_regularization ·
(jerk energy) + mean altitude above the floor, subject to depth ≤ map + offset − map_error − map_clearance at every grid
sample, |v| ≤ v_max, |a| ≤ a_max, |jerk| ≤ j_max. The offset is the measured seafloor minus the map, averaged over
map_bias_window. No solution: a climb clearing the map floor, with a warning; measured altitude below
map_clearance − safety_margin: the safety layer's climb.
constant_depth / constant_altitude are clamped to altitude_min_safe above the measured seafloor.
Details and defaults: docs/planner.md. Source: fmus/planner/src/model.rs, smooth.rs.</p>"#,
};

/// The FMU's state: the planner and the time origin (the first doStep's start time).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlannerFmu {
    planner: Planner,
    /// FMU time of the planner's t = 0, fixed at the first doStep (initialize sees no time).
    t0: Option<f64>,
    z_goal: f64,
    v_goal: f64,
}

fn params(v: &Values) -> Result<Params, ModelError> {
    let n = v.integer(&N_CANDIDATES);
    let n_candidates = u32::try_from(n)
        .map_err(|_| ModelError::parameter(N_CANDIDATES.name, format!("{n} must be >= 2")))?;
    Ok(Params {
        mode: Mode::read(v, &MODE)?,
        use_depth_target: v.boolean(&USE_DEPTH_TARGET),
        depth_target: v.real(&DEPTH_TARGET),
        prior_shallowest_seafloor_depth: v.real(&PRIOR_SHALLOWEST),
        altitude_target: v.real(&ALTITUDE_TARGET),
        altitude_min: v.real(&ALTITUDE_MIN),
        altitude_max: v.real(&ALTITUDE_MAX),
        altitude_min_safe: v.real(&ALTITUDE_MIN_SAFE),
        update_period: v.real(&UPDATE_PERIOD),
        t_f: v.real(&T_F),
        t_predict: v.real(&T_PREDICT),
        t_past: v.real(&T_PAST),
        n_indep: v.real(&N_INDEP),
        n_path_coeff: v.real(&N_PATH_COEFF),
        mbsf: v.real(&MBSF),
        anomaly_gm: v.real(&ANOMALY_GM),
        v_max: v.real(&V_MAX),
        n_candidates,
        envelope_source: EnvelopeSource::read(v, &ENVELOPE_SOURCE)?,
        safety_margin: v.real(&SAFETY_MARGIN),
        safety_lookahead: v.real(&SAFETY_LOOKAHEAD),
        safety_trend_past: v.real(&SAFETY_TREND_PAST),
        v_recover: v.real(&V_RECOVER),
        safety_t_f: v.real(&SAFETY_T_F),
        jerk_weight: v.real(&JERK_WEIGHT),
        jerk_regularization: v.real(&JERK_REGULARIZATION),
        passband_hz: v.real(&PASSBAND_HZ),
        plan_dt: v.real(&PLAN_DT),
        horizon_distance: v.real(&HORIZON_DISTANCE),
        replan_period: v.real(&REPLAN_PERIOD),
        map_clearance: v.real(&MAP_CLEARANCE),
        speed: v.real(&SPEED),
        x_start: v.real(&X_START),
        a_max: v.real(&A_MAX),
        j_max: v.real(&J_MAX),
        map_error: v.real(&MAP_ERROR),
        map_bias_window: v.real(&MAP_BIAS_WINDOW),
    })
}

/// The parameters the FMU initialises with when a host sets `sets` (variable name, value as
/// text: a number, `true`/`false`, or an Enumeration item's name or index) on its start
/// values, before [`Params::validate`]: off-line tools (`drape plan`) read the FMU's own
/// parameters this way. The error names the variable and says what is wrong.
pub fn params_with(sets: &[(String, String)]) -> Result<Params, String> {
    let mut v = Values::from_table(&TABLE);
    for (name, text) in sets {
        let var = TABLE
            .by_name(name)
            .ok_or_else(|| format!("`{name}`: the Planner FMU has no such variable"))?;
        if var.causality != drape_export::Causality::Parameter {
            return Err(format!("`{name}`: not a parameter of the Planner FMU"));
        }
        let t = text.trim();
        let bad = |what: &str| format!("`{name}` = `{text}`: not {what}");
        match var.ty {
            drape_export::VarType::Real => v.set_real(var, t.parse().map_err(|_| bad("a number"))?),
            drape_export::VarType::Integer => {
                v.set_integer(var, t.parse().map_err(|_| bad("an integer"))?)
            }
            drape_export::VarType::Boolean => match t {
                "true" | "1" => v.set_boolean(var, true),
                "false" | "0" => v.set_boolean(var, false),
                _ => return Err(bad("true or false")),
            },
            drape_export::VarType::Enumeration(e) => {
                let i = e
                    .value_of(t)
                    .or_else(|| t.parse().ok().filter(|i| e.name_of(*i).is_some()));
                let items: Vec<&str> = e.items.iter().map(|(n, _)| *n).collect();
                v.set_integer(
                    var,
                    i.ok_or_else(|| bad(&format!("one of {}", items.join(", "))))?,
                )
            }
            drape_export::VarType::String => v.set_string(var, t),
        }
    }
    params(&v).map_err(|e| e.to_string())
}

fn to_model_error(e: PlannerError) -> ModelError {
    match e {
        PlannerError::InvalidParameter { name, .. } => ModelError::parameter(name, e.to_string()),
        PlannerError::NonFiniteInput { name, .. } => ModelError::input(name, e.to_string()),
        PlannerError::InvalidTime { .. } => ModelError::other(e),
        PlannerError::MissingPriorMap => ModelError::parameter(PRIOR_MAP_CSV.name, e.to_string()),
    }
}

fn log_events(ctx: &mut Ctx, t0: f64, events: &[PlannerEvent]) {
    for e in events {
        let msg = match *e {
            PlannerEvent::OutsideEnvelope { time, v_f, distance } => format!(
                "t = {} s: no candidate ends inside the altitude envelope; took the nearest (v_f = {v_f:.4} m/s, {distance:.3} m outside)",
                t0 + time
            ),
            PlannerEvent::NoSafeCandidate { time, v_f } => format!(
                "t = {} s: no candidate keeps altitude_min_safe; climbing (v_f = {v_f:.4} m/s)",
                t0 + time
            ),
            PlannerEvent::SafetyRecovery { time, altitude, predicted } => format!(
                "t = {} s: safety layer: measured altitude {altitude:.3} m, plan predicted {predicted:.3} m within safety_lookahead (trigger altitude_min − safety_margin); climbing to the envelope floor",
                t0 + time
            ),
            PlannerEvent::InfeasibleHorizon { time, infeasible } => format!(
                "t = {} s: optimal: {}; climbing to clear the map floor",
                t0 + time,
                if infeasible { "infeasible horizon (the map rises faster than the vehicle can climb)" } else { "the QP solver failed" }
            ),
            PlannerEvent::SafetyClamp { time, z_goal } => format!(
                "t = {} s: setpoint raised to {z_goal:.3} m to keep altitude_min_safe",
                t0 + time
            ),
        };
        // Expected planner behaviour, not numerical trouble: fmi2OK (docs/reliability.md).
        ctx.limit(&msg);
    }
}

/// A map parameter's path; a relative one resolves against the resources.
fn resolve(file: &str, resource_dir: Option<&Path>) -> PathBuf {
    let path = PathBuf::from(file);
    match resource_dir {
        Some(b) if path.is_relative() => b.join(path),
        _ => path,
    }
}

/// The prior map from `prior_map_csv`, `prior_map_file` or (FMI 3.0) the arrays
/// `prior_map_x`/`prior_map_depth` (at most one; none: no map).
fn load_map(values: &Values, resource_dir: Option<&Path>) -> Result<Option<PriorMap>, ModelError> {
    let csv = values.string(&PRIOR_MAP_CSV).trim();
    let file = values.string(&PRIOR_MAP_FILE).trim();
    if values.uint64(&PRIOR_MAP_N) > 0 {
        if !(csv.is_empty() && file.is_empty()) {
            return Err(ModelError::parameter(
                PRIOR_MAP_N.name,
                "set either the arrays prior_map_x/prior_map_depth or prior_map_csv/prior_map_file, not both",
            ));
        }
        return PriorMap::from_nodes(
            values.real_array(&PRIOR_MAP_X),
            values.real_array(&PRIOR_MAP_DEPTH),
            Path::new("prior_map_x, prior_map_depth"),
        )
        .map(Some)
        .map_err(|e| ModelError::parameter(PRIOR_MAP_X.name, e.to_string()));
    }
    match (csv.is_empty(), file.is_empty()) {
        (true, true) => Ok(None),
        (false, false) => Err(ModelError::parameter(
            PRIOR_MAP_FILE.name,
            "set either prior_map_csv (a profile) or prior_map_file (a map and prior_map_line), not both".to_string(),
        )),
        (false, true) => PriorMap::from_csv_path(&resolve(csv, resource_dir))
            .map(Some)
            .map_err(|e| ModelError::parameter(PRIOR_MAP_CSV.name, e.to_string())),
        (true, false) => sample_map(values, &resolve(file, resource_dir)).map(Some),
    }
}

/// `prior_map_file` sampled along `prior_map_line`: x is the distance along the line.
fn sample_map(values: &Values, path: &Path) -> Result<PriorMap, ModelError> {
    let err = |var: &Var, e: &dyn std::fmt::Display| ModelError::parameter(var.name, e.to_string());
    let line_text = values.string(&PRIOR_MAP_LINE);
    if line_text.trim().is_empty() {
        return Err(err(
            &PRIOR_MAP_LINE,
            &"prior_map_file needs prior_map_line \"X0,Y0:X1,Y1\"",
        ));
    }
    let line: Line = line_text.parse().map_err(|e| err(&PRIOR_MAP_LINE, &e))?;
    let sense: VerticalSense = values
        .string(&PRIOR_MAP_VALUES)
        .parse()
        .map_err(|e| err(&PRIOR_MAP_VALUES, &e))?;
    let map = BathymetryMap::load(path, sense).map_err(|e| err(&PRIOR_MAP_FILE, &e))?;
    let step = values.real(&PRIOR_MAP_STEP);
    let step = if step == 0.0 {
        map.resolution().min(line.length())
    } else {
        step
    };
    let profile = map.sample_line(&line, step).map_err(|e| match e {
        BathyError::BadStep { .. } => err(&PRIOR_MAP_STEP, &e),
        _ => err(&PRIOR_MAP_LINE, &e),
    })?;
    if let Some(k) = profile.depth.iter().position(|&z| z < 0.0) {
        let what = format!(
            "{}: depth {} m at {} m along the line is above the sea surface (are the values elevations?)",
            path.display(),
            profile.depth[k],
            profile.distance[k]
        );
        return Err(err(&PRIOR_MAP_VALUES, &what));
    }
    PriorMap::new(profile.distance, profile.depth, path).map_err(|e| err(&PRIOR_MAP_FILE, &e))
}

impl Model for PlannerFmu {
    const TABLE: &'static Table = &TABLE;

    fn initialize(values: &Values, ctx: &mut Ctx) -> Result<Self, ModelError> {
        let p = params(values)?;
        let map = load_map(values, ctx.resource_dir())?;
        let (planner, out) =
            Planner::with_map(p, map, 0.0, values.real(&DEPTH), values.real(&ALTITUDE))
                .map_err(to_model_error)?;
        log_events(ctx, 0.0, &out.events);
        Ok(PlannerFmu {
            planner,
            t0: None,
            z_goal: out.z_goal,
            v_goal: out.v_goal,
        })
    }

    fn calculate_outputs(&mut self, values: &mut Values) {
        values.set_real(&Z_GOAL, self.z_goal);
        values.set_real(&V_GOAL, self.v_goal);
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        ctx: &mut Ctx,
    ) -> Result<StepOutcome, ModelError> {
        let t0 = *self.t0.get_or_insert(time);
        let out = self
            .planner
            .step(
                time + step - t0,
                values.real(&DEPTH),
                values.real(&ALTITUDE),
            )
            .map_err(to_model_error)?;
        log_events(ctx, t0, &out.events);
        self.z_goal = out.z_goal;
        self.v_goal = out.v_goal;
        Ok(StepOutcome::Continue)
    }
}

drape_export::export_fmu!(PlannerFmu);
