//! The survey as data: one [`SurveyResult`] computed from a plan's runs holds everything
//! its outputs show (setup, runs, summary rows, noise floor, warnings); the printers of
//! [`super::print`] write `summary.csv`, `summary.md` and the figures from it.

use std::path::PathBuf;
use std::time::Instant;

use super::aggregate::{self, floor, Setup};
use super::error::SurveyError;
use super::plan::{SurveyOptions, SurveyPlan};
use super::runner::{RunResult, Survey};
use super::scenario::{ResolvedCase, Scenario};
use super::sensors::SensorParams;
use super::summary::Summary;
use crate::reduce::{Stencil, MGAL};

/// Everything a survey's outputs are written from.
#[derive(Clone, Debug)]
pub struct SurveyResult {
    pub scenario: Scenario,
    /// Each of the scenario's cases with its derived quantities.
    pub cases: Vec<ResolvedCase>,
    /// The system file the runs went through.
    pub system: PathBuf,
    /// The SensorSuite parameters of the survey's runs (before per-run sweeps).
    pub sensors: SensorParams,
    pub samplings: Vec<String>,
    pub planners: Vec<String>,
    /// The sampling mode of the figures and the headline table.
    pub headline: String,
    pub seeds: Vec<u32>,
    /// The tables' runs.
    pub runs: Vec<RunResult>,
    /// The Pareto sweep's runs (λ, its runs over the seeds), kept apart from `runs`.
    pub pareto: Vec<(f64, Vec<RunResult>)>,
    pub summary: Summary,
    /// The analytic noise floor with the 3-point stencil, mGal.
    pub floor_mgal: f64,
    /// The system's, the plan's and the caller's warnings (figures add theirs when drawn).
    pub warnings: Vec<String>,
    /// Wall-clock time from the start of the survey to this result, s.
    pub elapsed_s: f64,
    /// Threads of the pool the runs shared.
    pub threads: usize,
}

impl SurveyResult {
    /// Aggregate `results` (those of `plan`'s runs, in its order) into the survey's result;
    /// `notes` are added to its warnings (e.g. a partial merge).
    pub fn compute(
        opt: &SurveyOptions,
        sv: &Survey,
        plan: &SurveyPlan,
        results: Vec<RunResult>,
        started: Instant,
        notes: &[String],
    ) -> Result<SurveyResult, SurveyError> {
        let sc = &sv.scenario;
        let mut warnings = sv.warnings.clone();
        warnings.extend(plan.warnings.iter().cloned());
        warnings.extend(notes.iter().cloned());
        let (runs, pareto) = plan.split_pareto(results);
        let elapsed_s = started.elapsed().as_secs_f64();
        let sensors = sv.sensor_params(&opt.extra)?;
        let setup = Setup {
            scenario: sc,
            sensors: &sensors,
            planners: &plan.planners,
            headline: &plan.headline,
        };
        let summary = aggregate::summary(&setup, &runs, &pareto)?;
        let cases = (0..sc.cases.len())
            .map(|i| sc.resolve_case(i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SurveyResult {
            scenario: sc.clone(),
            cases,
            system: sv.system.path.clone(),
            sensors,
            samplings: plan.samplings.clone(),
            planners: plan.planners.clone(),
            headline: plan.headline.clone(),
            seeds: plan.seeds.clone(),
            floor_mgal: floor(&sensors, Stencil::ThreePoint, sc.track.speed)? / MGAL,
            runs,
            pareto,
            summary,
            warnings,
            elapsed_s,
            threads: rayon::current_num_threads(),
        })
    }

    /// Runs of the Pareto sweep (beside `runs`; counted in the time).
    pub fn pareto_runs(&self) -> usize {
        self.pareto.iter().map(|(_, r)| r.len()).sum()
    }

    /// The seafloor along the line, mean over the tables' runs: rms slope and depth std (m).
    pub fn seafloor_relief(&self) -> (f64, f64) {
        let n = self.runs.len().max(1) as f64;
        let slope = self.runs.iter().map(|r| r.seafloor_rms_slope).sum::<f64>() / n;
        let relief = self.runs.iter().map(|r| r.seafloor_std).sum::<f64>() / n;
        (slope, relief)
    }

    /// The suffix of case `case`'s figure files: none for the first, `_<label>` otherwise.
    pub fn case_suffix(&self, case: usize) -> String {
        if case == 0 {
            String::new()
        } else {
            format!("_{}", self.scenario.cases[case].label)
        }
    }
}

/// The documented effective delay of a sampling mode against the 3-point stencil (s,
/// positive = late; docs/sensor-suite.md, the staircase column with no extra delay): the
/// negative of the table's offset δ.
pub fn documented_delay(sampling: &str, sample_interval: f64, lag_time_constant: f64) -> f64 {
    let t = sample_interval;
    match sampling {
        "before_command" | "interval_mean" => t / 2.0,
        "after_command" => -t / 2.0,
        "first_order_lag" => t / 2.0 + t / ((t / lag_time_constant).exp() - 1.0),
        _ => 0.0,
    }
}
