//! `drape study`: small sweeps around the case study, each a CSV and a plot in
//! `<out>/<scenario>/study/`, plus `study/summary.md`.
//!
//! * `timing_offset`: gravimeter delay d with the `stencil_matched` sampling (whose own
//!   offset is zero, so the effective offset is exactly −d): the excess noise
//!   √(std² − std(d = 0)²) against d, beside eq 8's prediction d·rms(in-band jerk).
//! * `roughness`: the seafloor's rms height.
//! * `bandwidth`: the PD controller's natural frequency ω_n (the EstimatorController's
//!   `design_omega_n` with `gains_from_design`; its `design_zeta` 0.7).
//! * `estimator_gains`: the controller's own L1, L2 (start values) scaled by a common factor.
//! * `smoothing_time`: the smoothed planner's transition length t_f (= update period, and
//!   t_predict ≥ t_f): longer transitions move the setpoint's jerk below the filter's cutoff.
//! * `response_delay`: gravimeter delay d with the default `interval_mean` sampling and the
//!   delay estimated from the data (docs/post-processing.md): δ̂ against d + T/2, and the
//!   compensated std.
//! * `prior_map_rms`, `prior_map_footprint`: the prior map's depth-error rms and beam
//!   footprint, for the planners that fly on the map (constant depth, optimal): std, lowest
//!   altitude and the runs below the safety floor (`below_floor`, these sweeps' own column).
//! * `map_clearance`: the optimal planner's `map_clearance` on each map of those two sweeps
//!   (rms at the default footprint, the wider footprints at the default rms), with the map's
//!   columns; `map_clearance_safe.csv` derives, map by map, the smallest swept value from which
//!   on no run went below the floor (`clearance`).
//!
//! Layout: `kind` and `sweeps` say what each sweep varies, `plan` makes the runs, `rows`
//! aggregates their results into one typed result (`clearance` its derived table), and
//! `figure` and `markdown` print it; the
//! submodules do not use this one, which only wires them ([`study`], [`write_outputs`]).

mod clearance;
mod figure;
mod kind;
mod markdown;
mod options;
mod plan;
mod rows;
mod sweeps;

use std::time::Instant;

use crate::survey::batch::{collect, progress_bar};
use crate::survey::error::SurveyError;
use crate::survey::files::{create_dir, write_csv, write_text};
use crate::survey::runner::{RunResult, Survey};

pub use clearance::{SafeBound, SafeClearance};
pub use kind::{SweepKind, SWEEPS};
pub use options::StudyOptions;
pub use plan::{plan, StudyPlan};
pub use rows::StudyRow;

/// Run the sweeps and write their CSVs, plots and `study/summary.md`. Returns the rows.
pub fn study(opt: &StudyOptions) -> Result<Vec<StudyRow>, SurveyError> {
    let started = Instant::now();
    let (sv, plan) = plan(opt)?;
    let only = plan.specs();
    let bar = progress_bar(only.len() as u64, opt.progress, "drape study");
    let results = collect(sv.run_all(&only, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    write_outputs(opt, &sv, &plan, results, started, &[])
}

/// Aggregate the results of a plan's runs into the sweeps' CSVs, plots and
/// `study/summary.md`; `notes` are added to its warnings (e.g. a partial merge).
pub fn write_outputs(
    opt: &StudyOptions,
    sv: &Survey,
    plan: &StudyPlan,
    results: Vec<RunResult>,
    started: Instant,
    notes: &[String],
) -> Result<Vec<StudyRow>, SurveyError> {
    let dir = opt.out_dir.join(&sv.scenario.name).join("study");
    create_dir(&dir)?;
    let sensors = sv.sensor_params(&opt.extra)?;
    let floor = crate::survey::aggregate::floor(
        &sensors,
        crate::reduce::Stencil::ThreePoint,
        sv.scenario.track.speed,
    )?;
    let header = markdown::Header {
        title: &sv.scenario.title,
        seeds: opt.seeds,
        elapsed_s: started.elapsed().as_secs_f64(),
        warnings: sv.warnings.iter().chain(notes).collect(),
    };
    let result = rows::aggregate(plan, &results, floor, sensors.sample_rate);
    let mut figures = Vec::new();
    for s in &result.sweeps {
        write_csv(&dir.join(format!("{}.csv", s.sweep.name)), &s.rows)?;
        if s.sweep.kind.crosses_maps() {
            write_csv(&dir.join(format!("{}_safe.csv", s.sweep.name)), &s.safe)?;
        }
        figures.push(figure::draw(&dir, s, result.safety_floor));
    }
    write_text(
        &dir.join("summary.md"),
        &markdown::summary(&header, &result, &figures),
    )?;
    Ok(result.into_rows())
}
