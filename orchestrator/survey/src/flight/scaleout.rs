//! A flight through the survey's scale-out (docs/scale-out.md), by the survey's own machinery:
//! `drape plan … --check --plan FILE` writes each run as a [`Task`] carrying the flight's
//! scenario whole (the base scenario on the line's site, its length, speed and envelope; see
//! [`Task::inline_scenario`]), `drape task` runs them as it runs a survey's, and `drape plan
//! … --check --merge DIR` reads the per-run files through the survey merge's checks into the
//! same [`FlightResult`] as [`super::fly`].

use std::path::Path;

use super::{prepare, FlightResult, FlightSpec};
use crate::survey::scaleout::{self, ScaleoutError, Task};

/// The tasks of `spec`'s flight, in the order of its rows.
pub fn tasks(spec: &FlightSpec) -> Result<Vec<Task>, ScaleoutError> {
    let f = prepare(spec)?;
    scaleout::inline_tasks(&f.system, &f.survey, &f.specs)
}

/// `drape plan … --check --plan FILE`: write the flight's tasks; returns how many.
pub fn write_plan(spec: &FlightSpec, path: &Path) -> Result<usize, ScaleoutError> {
    let tasks = tasks(spec)?;
    drape_engine::output::write_atomic(path, scaleout::to_lines(&tasks)?.as_bytes())?;
    Ok(tasks.len())
}

/// `drape plan … --check --merge DIR [--plan FILE]`: the flight's result from the per-run
/// files in `dir`. The tasks are made again from `spec` (so a file of another flight, site,
/// survey or drape is refused naming the field), every run must be there, and a plan file, if
/// given, must be these tasks.
pub fn merge(
    spec: &FlightSpec,
    dir: &Path,
    plan_file: Option<&Path>,
) -> Result<FlightResult, ScaleoutError> {
    let f = prepare(spec)?;
    let tasks = scaleout::inline_tasks(&f.system, &f.survey, &f.specs)?;
    let runs = scaleout::gather_complete(&f.survey, &tasks, dir, plan_file)?;
    Ok(f.result(&runs)?)
}
