//! `drape plan` (docs/plan.md): which depth profile to fly along one line of a bathymetry
//! map. It computes one typed [`LinePlan`] ([`compute`]): the optimal planner's QP over the
//! whole line (the Planner FMU's own `qp_problem` and solver), constant depth and constant
//! altitude on the same map, and each one's eq 8 prediction (in-band jerk through the
//! reduction's own low-pass and stencil, the noise floor of the survey); then separate
//! printers ([`mod@print`]) write trajectory.csv, plan.md, plan.png, the λ sweep and, with
//! `--check`, the closed-loop check ([`crate::flight::fly`]) beside the prediction.
//!
//! * [`map`]: the map along the line (a profile CSV `x, depth`, or a grid through
//!   `drape_world::bathymetry`).
//! * [`compute`]: [`PlanRequest`] → [`LinePlan`].
//! * [`cli`]: `drape plan`'s arguments and driver.

pub mod cli;
pub mod closed_loop;
pub mod compute;
pub mod error;
pub mod map;
pub mod print;

pub use error::PlanError;

use crate::survey::SensorParams;

/// The map along the line: depth (m, positive down) at distances (m) from the line's start.
#[derive(Clone, Debug, PartialEq)]
pub struct MapProfile {
    pub distance: Vec<f64>,
    pub depth: Vec<f64>,
    /// Sampling step along the line, m.
    pub step: f64,
    /// One provenance line: the file, its format and extent.
    pub describe: String,
    /// The line, as given (or the profile's x range).
    pub line: String,
}

/// The SensorSuite as the plan's prediction needs it (read from the loaded FMU).
#[derive(Clone, Debug, PartialEq)]
pub struct Gravimeter {
    pub sensors: SensorParams,
    /// `gravimeter_sampling`'s start value (item name).
    pub sampling: String,
    /// `gravimeter_delay`, s.
    pub delay: f64,
}

/// Everything [`compute::plan`] needs.
#[derive(Clone, Debug)]
pub struct PlanRequest {
    pub map: MapProfile,
    /// Along-track speed, m/s (None: the Planner's default `speed`).
    pub speed: Option<f64>,
    /// `planner.*` overrides without the component: (name, value).
    pub planner_sets: Vec<(String, String)>,
    pub gravimeter: Gravimeter,
    /// The vehicle, estimator and controller as the prediction linearises them.
    pub closed_loop: closed_loop::ClosedLoop,
    /// Gravimeter white noise σ_g, mGal (None: the SensorSuite's).
    pub gravimeter_sigma_mgal: Option<f64>,
    /// Timing uncertainty left after compensation, s (None: not predicted).
    pub timing_uncertainty: Option<f64>,
    /// λ values of the sweep (empty: no sweep).
    pub lambdas: Vec<f64>,
}

/// One trajectory on the plan's time grid (the gravimeter's sample interval).
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// `optimal`, `constant_depth` or `constant_altitude` (the survey's planner names).
    pub planner: String,
    pub time: Vec<f64>,
    pub distance: Vec<f64>,
    /// Depth setpoint, m (positive down), and its rate, m/s.
    pub depth: Vec<f64>,
    pub velocity: Vec<f64>,
    pub map_depth: Vec<f64>,
    /// The depth low-passed by the reduction's Butterworth, then its third difference, m/s³
    /// (NaN at the two samples each end the stencil lacks).
    pub inband_jerk: Vec<f64>,
    /// The depth the linearised closed loop flies for this setpoint, noise-free
    /// ([`closed_loop::ClosedLoop::track`]), m.
    pub flown_depth: Vec<f64>,
    pub stats: Prediction,
}

/// What a trajectory gives: clearance and the eq 8 prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Clearance over the map (map depth − depth), m: lowest and mean over the line.
    pub min_clearance: f64,
    pub mean_clearance: f64,
    /// Lowest clearance of the flown depth (the loop's response to the setpoint), m.
    pub flown_min_clearance: f64,
    /// rms of the setpoint's in-band jerk over the reduction's window, m/s³.
    pub inband_jerk_rms: f64,
    /// rms of the in-band jerk the vehicle is predicted to fly: the closed loop's response to
    /// the setpoint and to the sensors' noise ([`closed_loop`]), m/s³.
    pub flown_jerk_rms: f64,
    /// Eq 8 excess (mGal) on the flown jerk with the raw timing offset, and predicted std
    /// √(floor² + excess²).
    pub excess_raw_mgal: f64,
    pub std_raw_mgal: f64,
    /// The same with `--timing-uncertainty` (None when not given).
    pub excess_compensated_mgal: Option<f64>,
    pub std_compensated_mgal: Option<f64>,
}

/// One point of the λ sweep: the optimal planner at `jerk_weight = lambda`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    pub lambda: f64,
    pub stats: Prediction,
}

/// The computed plan of one line: the printers' only input.
#[derive(Clone, Debug)]
pub struct LinePlan {
    pub map: MapProfile,
    /// The Planner parameters of the optimal plan (mode optimal, the whole line as horizon).
    pub params: planner::model::Params,
    /// The `planner.*` overrides as given.
    pub planner_sets: Vec<(String, String)>,
    pub speed: f64,
    /// Line length, m.
    pub length: f64,
    /// Time step of the trajectories (the gravimeter's sample interval), s.
    pub sample_interval: f64,
    /// The reduction's low-pass cut-off u/λ, Hz, and its window (rows of the trajectories).
    pub cutoff_hz: f64,
    pub window: std::ops::Range<usize>,
    /// Gravimeter σ_g (mGal), the noise floor after the reduction (mGal).
    pub gravimeter_sigma_mgal: f64,
    pub floor_mgal: f64,
    /// The linearised closed loop and the in-band jerk rms its sensors' noise alone flies at
    /// the line's speed, m/s³ (in every trajectory's flown jerk).
    pub closed_loop: closed_loop::ClosedLoop,
    pub noise_jerk: f64,
    /// Raw timing offset (sampling mode's documented delay + gravimeter_delay), s; the mode.
    pub timing_raw: f64,
    pub sampling: String,
    pub timing_compensated: Option<f64>,
    /// The QP's floor (map − map_error − map_clearance) on the trajectories' grid, m.
    pub safety_floor: Vec<f64>,
    /// Depth held by constant depth, m.
    pub constant_depth: f64,
    pub optimal: Trajectory,
    pub constant_depth_plan: Trajectory,
    pub constant_altitude: Trajectory,
    pub sweep: Vec<SweepPoint>,
    /// The closed-loop check (`--check`): the three planners flown through the FMUs.
    pub check: Option<crate::flight::FlightResult>,
}

impl LinePlan {
    /// The three trajectories, optimal first.
    pub fn trajectories(&self) -> [&Trajectory; 3] {
        [
            &self.optimal,
            &self.constant_depth_plan,
            &self.constant_altitude,
        ]
    }
}

/// Where a plan came from, for the outputs' headers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// The command line as run.
    pub command: String,
    /// drape's version.
    pub version: String,
    /// Seeds of the closed-loop check, if any.
    pub seeds: Option<std::ops::Range<u64>>,
}
