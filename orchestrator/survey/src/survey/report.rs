//! `drape survey`: plan the runs ([`super::plan`]), run them, compute one
//! [`SurveyResult`] from them ([`super::result`]) and print it ([`super::print`]) as
//! `summary.md`, `summary.csv`, `fig5.png`, `fig7.png`… into `<out>/<scenario>/`.

use std::path::PathBuf;
use std::time::Instant;

use super::batch::{collect, progress_bar};
use super::error::SurveyError;
use super::plan::{plan, SurveyOptions, SurveyPlan};
use super::print;
use super::result::SurveyResult;
use super::runner::{RunResult, Survey};
use super::summary::Summary;

/// What [`survey`] produced.
#[derive(Debug)]
pub struct SurveyOutput {
    pub dir: PathBuf,
    pub summary_md: PathBuf,
    pub summary_csv: PathBuf,
    pub figures: Vec<PathBuf>,
    pub results: Vec<RunResult>,
    /// The Pareto sweep's runs (λ, its runs over the seeds), kept apart from `results`.
    pub pareto: Vec<(f64, Vec<RunResult>)>,
    pub summary: Summary,
    pub warnings: Vec<String>,
    pub elapsed_s: f64,
}

/// Run the case study and write its outputs.
pub fn survey(opt: &SurveyOptions) -> Result<SurveyOutput, SurveyError> {
    let started = Instant::now();
    let (sv, plan) = plan(opt)?;
    let bar = progress_bar(plan.specs.len() as u64, opt.progress, "drape survey");
    let results = collect(sv.run_all(&plan.specs, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    write_outputs(opt, &sv, &plan, results, started, &[])
}

/// Aggregate the results of a plan's runs into one [`SurveyResult`] and print it as
/// `summary.md`, `summary.csv` and the figures; `notes` are added to the summary's warnings
/// (e.g. a partial merge).
pub fn write_outputs(
    opt: &SurveyOptions,
    sv: &Survey,
    plan: &SurveyPlan,
    results: Vec<RunResult>,
    started: Instant,
    notes: &[String],
) -> Result<SurveyOutput, SurveyError> {
    let result = SurveyResult::compute(opt, sv, plan, results, started, notes)?;
    let dir = opt.out_dir.join(&result.scenario.name);
    let written = print::write(&result, &dir, opt.figures)?;
    Ok(SurveyOutput {
        dir,
        summary_md: written.summary_md,
        summary_csv: written.summary_csv,
        figures: written.figures,
        results: result.runs,
        pareto: result.pareto,
        summary: result.summary,
        warnings: written.warnings,
        elapsed_s: result.elapsed_s,
    })
}
