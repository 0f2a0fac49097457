//! [`PlanRequest`] → [`LinePlan`]: the optimal planner's QP over the whole line with the
//! Planner FMU's own code (`Planner::qp_problem`, `optimal::solve`), constant depth and
//! constant altitude on the same map, and each one's eq 8 prediction with the survey's own
//! in-band jerk (`survey::runner::inband_jerk`), filters and noise floor.

use std::path::Path;

use planner::model::{Mode, Params, Planner};
use planner::optimal::{self, Plan, PriorMap};
use planner::smooth::Kinematics;

use super::closed_loop::ClosedLoop;
use super::error::PlanError;
use super::{LinePlan, MapProfile, PlanRequest, Prediction, SweepPoint, Trajectory};
use crate::reduce::butter::{cutoff_from_resolution, DEFAULT_EDGE_PERIODS, DEFAULT_ORDER};
use crate::reduce::stencil::{third_derivative, THIRD_DIFFERENCE_HALF_WIDTH};
use crate::reduce::{Butterworth, Stencil, MGAL};
use crate::survey::aggregate::floor;
use crate::survey::result::documented_delay;
use crate::survey::runner::{inband_jerk, RESOLUTION};

/// The most QP steps the Planner allows in one horizon (`Params::validate`).
const MAX_QP_STEPS: f64 = 5000.0;

/// Compute the plan of `req`.
pub fn plan(req: &PlanRequest) -> Result<LinePlan, PlanError> {
    let map = &req.map;
    let length = map.distance.last().copied().unwrap_or(0.0);
    let params = planner_params(req, length)?;
    let prior = prior_map(map)?;
    let mut sensors = req.gravimeter.sensors;
    if let Some(s) = req.gravimeter_sigma_mgal {
        if !(s.is_finite() && s >= 0.0) {
            return Err(PlanError::Options(format!(
                "--gravimeter-sigma {s}: must be >= 0 mGal"
            )));
        }
        sensors.gravimeter_sigma = s * MGAL;
    }
    let dt = 1.0 / sensors.sample_rate;
    let speed = params.speed;
    let time: Vec<f64> = (0..=((length / speed) / dt).floor() as usize)
        .map(|k| k as f64 * dt)
        .collect();
    let distance: Vec<f64> = time.iter().map(|t| speed * t).collect();
    let map_depth: Vec<f64> = distance.iter().map(|&x| prior.depth_at(x)).collect();
    let timing_raw = documented_delay(&req.gravimeter.sampling, dt, sensors.gravimeter_lag)
        + req.gravimeter.delay;
    let floor_mgal = floor(&sensors, Stencil::ThreePoint, speed)? / MGAL;
    let timing = (timing_raw, req.timing_uncertainty);
    let pred = Predictor::new(dt, speed, time.len(), floor_mgal, timing, &req.closed_loop)?;
    let grid = Grid {
        time: &time,
        distance: &distance,
        map_depth: &map_depth,
    };
    let line = solve_line(&params, &prior, map_depth[0])?;
    let optimal = pred.trajectory("optimal", &grid, |t| line.eval(t))?;
    let constant_depth = params.constant_depth();
    let constant_depth_plan = pred.trajectory("constant_depth", &grid, |_| Kinematics {
        z: constant_depth,
        v: 0.0,
        a: 0.0,
    })?;
    let constant_altitude = pred.trajectory("constant_altitude", &grid, |t| {
        // The map profile at the speed: depth map − altitude_target, its rate from the slope.
        let x = speed * t;
        let h = dt / 2.0;
        let slope = (prior.depth_at(x + speed * h) - prior.depth_at(x - speed * h)) / (2.0 * h);
        Kinematics {
            z: prior.depth_at(x) - params.altitude_target,
            v: slope,
            a: 0.0,
        }
    })?;
    let sweep = sweep(&params, &prior, &pred, &grid, &req.lambdas)?;
    let reserve = params.map_error + params.map_clearance;
    Ok(LinePlan {
        map: map.clone(),
        params,
        planner_sets: req.planner_sets.clone(),
        speed,
        length,
        sample_interval: dt,
        cutoff_hz: pred.cutoff_hz,
        window: pred.window.clone(),
        // Rounded to 12 digits: 1e-6 m/s² is 0.1 mGal, not 0.09999999999999999.
        gravimeter_sigma_mgal: (sensors.gravimeter_sigma / MGAL * 1e12).round() / 1e12,
        floor_mgal: pred.floor_mgal,
        closed_loop: req.closed_loop,
        noise_jerk: pred.noise_jerk,
        timing_raw,
        sampling: req.gravimeter.sampling.clone(),
        timing_compensated: req.timing_uncertainty,
        safety_floor: map_depth.iter().map(|d| d - reserve).collect(),
        constant_depth,
        optimal,
        constant_depth_plan,
        constant_altitude,
        sweep,
        check: None,
    })
}

/// The Planner FMU's parameters (its start values, then `--set planner.*`, then `--speed`)
/// in mode optimal from x = 0, checked by the Planner's own `validate`, with the whole line
/// as the QP's horizon.
pub fn planner_params(req: &PlanRequest, length: f64) -> Result<Params, PlanError> {
    let mut p = planner::fmu::params_with(&req.planner_sets).map_err(PlanError::Set)?;
    if let Some(s) = req.speed {
        p.speed = s;
    }
    p.mode = Mode::Optimal;
    p.x_start = 0.0;
    // Constant depth's prior rule on this map: its shallowest point minus altitude_target.
    p.prior_shallowest_seafloor_depth = req.map.depth.iter().copied().fold(f64::INFINITY, f64::min);
    p.validate()?;
    if length < p.horizon_distance {
        return Err(PlanError::LineShorterThanHorizon {
            length,
            horizon: p.horizon_distance,
        });
    }
    let steps = (length / (p.speed * p.plan_dt)).ceil();
    if steps > MAX_QP_STEPS {
        return Err(PlanError::LineTooLong {
            steps: steps as usize,
            plan_dt: p.plan_dt,
            speed: p.speed,
        });
    }
    p.horizon_distance = length;
    p.validate()?;
    Ok(p)
}

/// The map as the Planner's prior map (x = distance along the line).
pub fn prior_map(map: &MapProfile) -> Result<PriorMap, PlanError> {
    PriorMap::new(
        map.distance.clone(),
        map.depth.clone(),
        Path::new(&map.describe),
    )
    .map_err(|e| PlanError::Map {
        path: map.describe.clone().into(),
        message: e.to_string(),
    })
}

/// Where the whole-line plan starts: `altitude_target` above the map, or the QP's floor when
/// that is shallower (the Planner FMU's first update starts from its measured state; the
/// survey starts the optimal planner's vehicle at `altitude_target`).
pub fn start_depth(p: &Params, map_depth_0: f64) -> f64 {
    (map_depth_0 - p.altitude_target).min(map_depth_0 - p.map_error - p.map_clearance)
}

/// The optimal plan of the whole line: the FMU's `qp_problem` at t = 0 (horizon = the line,
/// map offset 0) solved by its `optimal::solve`, from rest at [`start_depth`].
pub fn solve_line(p: &Params, map: &PriorMap, map_depth_0: f64) -> Result<Plan, PlanError> {
    let z0 = start_depth(p, map_depth_0);
    let planner = Planner::unstarted(*p, Some(map.clone()), 0.0, z0)?;
    let start = Kinematics {
        z: z0,
        v: 0.0,
        a: 0.0,
    };
    // `qp_problem` is None only without a map, and this planner has one.
    let qp = planner
        .qp_problem(0.0, start)
        .ok_or_else(|| PlanError::Options("the planner has no prior map".into()))?;
    let qp_error = |source| PlanError::Qp {
        lambda: p.jerk_weight,
        source,
    };
    let plan = optimal::solve(&qp, 0.0).map_err(qp_error)?;
    floor_kept(&qp, &plan).map_err(qp_error)?;
    Ok(plan)
}

/// Depth by which a plan may pass its QP floor at a node before it is refused, m: far above
/// the interior-point solver's tolerance, far below any clearance that matters.
pub const FLOOR_TOLERANCE: f64 = 0.01;

/// The solver's status is not the verdict: a badly scaled problem (e.g. a tiny `j_max`) can come
/// back "solved" with the plan far below its floor. Refuse a plan that passes the QP's own floor
/// by more than [`FLOOR_TOLERANCE`] at any node.
fn floor_kept(qp: &optimal::QpProblem, plan: &Plan) -> Result<(), optimal::QpError> {
    let worst = qp
        .z_floor
        .iter()
        .enumerate()
        .map(|(k, floor)| (k + 1, plan.eval((k + 1) as f64 * qp.h).z - floor))
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    if worst.1 > FLOOR_TOLERANCE || worst.1.is_nan() {
        return Err(optimal::QpError::Infeasible(format!(
            "the solver's plan is {:.2} m below its floor at t = {} s (node {}): the parameters make the floor unreachable",
            worst.1,
            worst.0 as f64 * qp.h,
            worst.0
        )));
    }
    Ok(())
}

/// The λ sweep: the optimal plan at each `jerk_weight`.
fn sweep(
    p: &Params,
    map: &PriorMap,
    pred: &Predictor,
    grid: &Grid,
    lambdas: &[f64],
) -> Result<Vec<SweepPoint>, PlanError> {
    lambdas
        .iter()
        .map(|&lambda| {
            let q = Params {
                jerk_weight: lambda,
                ..*p
            };
            q.validate()?;
            let line = solve_line(&q, map, grid.map_depth[0])?;
            let t = pred.trajectory("optimal", grid, |t| line.eval(t))?;
            Ok(SweepPoint {
                lambda,
                stats: t.stats,
            })
        })
        .collect()
}

/// The trajectories' common grid.
struct Grid<'a> {
    time: &'a [f64],
    distance: &'a [f64],
    map_depth: &'a [f64],
}

/// What turns a trajectory into its prediction.
#[derive(Clone, Debug)]
struct Predictor {
    dt: f64,
    cutoff_hz: f64,
    window: std::ops::Range<usize>,
    floor_mgal: f64,
    timing_raw: f64,
    timing_compensated: Option<f64>,
    closed_loop: ClosedLoop,
    noise_jerk: f64,
}

impl Predictor {
    /// The reduction's cut-off (u/λ) and window (5 cut-off periods dropped at each end), and
    /// the closed loop's noise jerk at `speed`.
    fn new(
        dt: f64,
        speed: f64,
        n: usize,
        floor_mgal: f64,
        (timing_raw, timing_compensated): (f64, Option<f64>),
        closed_loop: &ClosedLoop,
    ) -> Result<Predictor, PlanError> {
        if let Some(t) = timing_compensated.filter(|t| !(t.is_finite() && *t >= 0.0)) {
            return Err(PlanError::Options(format!(
                "--timing-uncertainty {t}: must be >= 0 s"
            )));
        }
        let cutoff_hz = cutoff_from_resolution(speed, RESOLUTION)?;
        let f = Butterworth::lowpass(DEFAULT_ORDER, cutoff_hz, 1.0 / dt)?;
        let edge = f.edge_samples(DEFAULT_EDGE_PERIODS)?;
        if n <= 2 * edge + 1 {
            return Err(PlanError::Options(format!(
                "the line is too short for the reduction: it drops {} s at each end (5 periods of its {cutoff_hz} Hz cut-off)",
                edge as f64 * dt
            )));
        }
        Ok(Predictor {
            dt,
            cutoff_hz,
            window: edge..n - edge,
            floor_mgal,
            timing_raw,
            timing_compensated,
            closed_loop: *closed_loop,
            noise_jerk: closed_loop.noise_jerk(&f, speed),
        })
    }

    /// The trajectory `at(t)` on `grid`, its in-band jerk and its prediction.
    fn trajectory(
        &self,
        planner: &str,
        grid: &Grid,
        at: impl Fn(f64) -> Kinematics,
    ) -> Result<Trajectory, PlanError> {
        let k: Vec<Kinematics> = grid.time.iter().map(|&t| at(t)).collect();
        let depth: Vec<f64> = k.iter().map(|k| k.z).collect();
        let velocity = k.iter().map(|k| k.v).collect();
        let f = Butterworth::lowpass(DEFAULT_ORDER, self.cutoff_hz, 1.0 / self.dt)?;
        let j = third_derivative(&f.filtfilt(&depth)?, self.dt)?;
        let pad = [f64::NAN; THIRD_DIFFERENCE_HALF_WIDTH];
        let series: Vec<f64> = pad.iter().chain(&j).chain(&pad).copied().collect();
        let w = &self.window;
        let rms = inband_jerk(&depth, self.dt, self.cutoff_hz, w.start, w.end)?;
        let tracked = self.closed_loop.track(&depth);
        let tracked_rms = inband_jerk(&tracked, self.dt, self.cutoff_hz, w.start, w.end)?;
        let flown = tracked_rms.hypot(self.noise_jerk);
        let flown_min_clearance = grid
            .map_depth
            .iter()
            .zip(&tracked)
            .map(|(m, z)| m - z)
            .fold(f64::INFINITY, f64::min);
        let clearance: Vec<f64> = grid
            .map_depth
            .iter()
            .zip(&depth)
            .map(|(m, z)| m - z)
            .collect();
        let n = clearance.len() as f64;
        let std = |excess: f64| (self.floor_mgal.powi(2) + excess.powi(2)).sqrt();
        let excess_raw = self.timing_raw.abs() * flown / MGAL;
        let excess_c = self.timing_compensated.map(|t| t * flown / MGAL);
        Ok(Trajectory {
            planner: planner.to_string(),
            time: grid.time.to_vec(),
            distance: grid.distance.to_vec(),
            depth,
            velocity,
            map_depth: grid.map_depth.to_vec(),
            inband_jerk: series,
            flown_depth: tracked,
            stats: Prediction {
                min_clearance: clearance.iter().copied().fold(f64::INFINITY, f64::min),
                flown_min_clearance,
                mean_clearance: clearance.iter().sum::<f64>() / n,
                inband_jerk_rms: rms,
                flown_jerk_rms: flown,
                excess_raw_mgal: excess_raw,
                std_raw_mgal: std(excess_raw),
                excess_compensated_mgal: excess_c,
                std_compensated_mgal: excess_c.map(std),
            },
        })
    }
}
