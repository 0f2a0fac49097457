//! `drape plan`'s error type, in a leaf module: every part of the command uses it.

use std::path::PathBuf;

use crate::survey::scaleout::ScaleoutError;
use crate::survey::SurveyError;

/// Why `drape plan` refused or failed; each message says which input is at fault.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The map file could not be read or holds no usable profile.
    #[error("map {}: {message}", path.display())]
    Map { path: PathBuf, message: String },
    /// The line is shorter than the optimal planner's receding horizon.
    #[error("the line is {length} m long, shorter than the planner's horizon (planner.horizon_distance = {horizon} m); choose a longer line or --set planner.horizon_distance=…")]
    LineShorterThanHorizon { length: f64, horizon: f64 },
    /// The whole line is more QP steps than the planner allows in one horizon.
    #[error("the line needs {steps} QP steps of planner.plan_dt = {plan_dt} s at {speed} m/s, more than the planner's 5000; raise planner.plan_dt or split the line")]
    LineTooLong {
        steps: usize,
        plan_dt: f64,
        speed: f64,
    },
    /// A `--set` is not `planner.NAME=VALUE`, names no Planner parameter, or has a bad value.
    #[error("--set {0}")]
    Set(String),
    /// The parameters are out of the Planner's valid ranges.
    #[error("planner parameters: {0}")]
    Params(#[from] planner::model::PlannerError),
    /// The QP of the whole line has no solution with these parameters.
    #[error("the optimal planner's QP over the whole line (jerk_weight = {lambda}) has no plan: {source} — e.g. the map rises faster than planner.v_max, a_max, j_max let the vehicle climb")]
    Qp {
        lambda: f64,
        #[source]
        source: planner::optimal::QpError,
    },
    /// A command-line value out of range (names the option).
    #[error("{0}")]
    Options(String),
    /// The check's scale-out (its tasks, or the per-run files merged) failed or was refused
    /// (boxed: it is the largest of these errors, and every `Result` carries its size).
    #[error(transparent)]
    Scaleout(Box<ScaleoutError>),
    /// The survey's machinery (system, reduction filters, files, figures) failed (boxed,
    /// as the next largest).
    #[error(transparent)]
    Survey(Box<SurveyError>),
    /// The closed loop the prediction linearises could not be read or is not modelled.
    #[error("closed-loop prediction: {0}")]
    ClosedLoop(Box<super::closed_loop::ClosedLoopError>),
    /// The reduction's filters refused the trajectory (e.g. too short a line).
    #[error("in-band jerk: {0}")]
    Reduce(#[from] crate::reduce::ReduceError),
}

impl From<super::closed_loop::ClosedLoopError> for PlanError {
    fn from(e: super::closed_loop::ClosedLoopError) -> Self {
        PlanError::ClosedLoop(Box::new(e))
    }
}

impl From<ScaleoutError> for PlanError {
    fn from(e: ScaleoutError) -> Self {
        PlanError::Scaleout(Box::new(e))
    }
}

impl From<SurveyError> for PlanError {
    fn from(e: SurveyError) -> Self {
        PlanError::Survey(Box::new(e))
    }
}
