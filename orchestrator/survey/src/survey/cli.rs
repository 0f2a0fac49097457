//! The `drape survey` and `drape study` subcommands (argument structs and their handlers,
//! those of `--plan` and `--merge` on top of `scaleout`; `main.rs` only dispatches to them;
//! `drape task` is `scaleout::task_main`, `drape reduce` is `reduce::cli`). Exit codes as the
//! rest of the CLI: 0 success, 1 bad input or a failed run, 3 a survey or study ended by
//! SIGINT, SIGTERM or SIGHUP (running runs stop at their next step boundary, nothing is
//! written).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::error::SurveyError;
use super::plan::{SurveyOptions, DEFAULT_SEEDS};
use super::prior_map::PriorMapOverrides;
use super::report::survey as run_survey;
use super::scaleout::{self, ScaleoutError};
use super::study::{study as run_study, StudyOptions};
use crate::reduce;
use drape_engine::LoadOptions;

/// `drape survey`.
#[derive(Args, Debug, Clone)]
pub struct SurveyArgs {
    /// Seeds per configuration (each a new seafloor and new noise); 100 for the full study.
    #[arg(long, default_value_t = DEFAULT_SEEDS)]
    pub seeds: u32,
    /// Output directory; results go to <DIR>/<scenario>/.
    // The doc line is the --help text, so `<DIR>` stays as the user reads it (not HTML).
    #[allow(rustdoc::invalid_html_tags)]
    #[arg(short, long, default_value = "results")]
    pub output: PathBuf,
    /// Scenario: magma_chamber (default), magma_chamber_700m, mef_cylinder.
    #[arg(long, default_value = "magma_chamber")]
    pub scenario: String,
    /// Only these gravimeter_sampling modes (comma-separated; default all).
    #[arg(long, value_delimiter = ',')]
    pub sampling: Vec<String>,
    /// Only these planner modes (comma-separated; default every mode of the Planner FMU).
    #[arg(long, value_delimiter = ',')]
    pub planners: Vec<String>,
    #[command(flatten)]
    pub run: RunArgs,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Also write every run's recording as CSV into this directory.
    #[arg(long)]
    pub dump_runs: Option<PathBuf>,
    /// Gravimeter responses estimated on every run besides the raw reduction
    /// (comma-separated: delay, lag, fir:N, delay=SECONDS, cal:delay = one delay per gravimeter
    /// from its calibration line; default delay,lag,fir:5,cal:delay).
    #[arg(long, value_delimiter = ',')]
    pub responses: Vec<String>,
    /// λ values (`planner.jerk_weight`) of the optimal planner's Pareto sweep (comma-separated,
    /// headline sampling, estimator on, same seeds; `--pareto-lambdas ''` skips it).
    #[arg(long, value_delimiter = ',', default_value = "1e5,1e6,1e7,1e8,1e9")]
    pub pareto_lambdas: Vec<String>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub scaleout: ScaleoutArgs,
}

/// `drape study`.
#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    /// Seeds per sweep point.
    #[arg(long, default_value_t = 3)]
    pub seeds: u32,
    #[arg(short, long, default_value = "results")]
    pub output: PathBuf,
    #[arg(long, default_value = "magma_chamber")]
    pub scenario: String,
    /// Only these sweeps: timing_offset, roughness, bandwidth, estimator_gains, smoothing_time,
    /// response_delay, prior_map_rms, prior_map_footprint, map_clearance.
    #[arg(long, value_delimiter = ',')]
    pub sweeps: Vec<String>,
    /// Only the first N values of each sweep (and N maps of map_clearance; a quick check).
    #[arg(long)]
    pub max_values: Option<usize>,
    #[command(flatten)]
    pub run: RunArgs,
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub scaleout: ScaleoutArgs,
}

/// The run options `drape survey`, `drape study` and `drape fit-snr` share.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Extra parameter override for every run, `component.variable=value` (repeatable), e.g.
    /// `--set planner.jerk_weight=1e5` for a λ sweep of the optimal planner.
    #[arg(long = "set")]
    pub set: Vec<String>,
    /// Overrides from a file: lines component.variable=value, `#` comments (repeatable;
    /// applied before --set), e.g. the `planner_snr.set` of `drape fit-snr`.
    #[arg(long = "set-file", value_name = "FILE")]
    pub set_file: Vec<PathBuf>,
    /// Track length in m (default: the scenario's).
    #[arg(long)]
    pub track_length: Option<f64>,
    /// Prior map's multibeam footprint, FWHM in m (default: the scenario's `[prior_map]`
    /// table, else 50).
    #[arg(long, value_name = "M")]
    pub map_footprint: Option<f64>,
    /// Prior map's depth error rms in m, of the offset and of the correlated error each
    /// (default: the scenario's, else 1.5).
    #[arg(long, value_name = "M")]
    pub map_error_rms: Option<f64>,
    /// Prior map's correlation length of the correlated error in m (default: the
    /// scenario's, else 200).
    #[arg(long, value_name = "M")]
    pub map_error_correlation: Option<f64>,
    /// System file (default systems/auv_survey.ssd).
    #[arg(long)]
    pub system: Option<PathBuf>,
    /// Extra directories to look for FMUs in (before DRAPE_FMU_DIR and target/fmus).
    #[arg(long = "fmu-dir")]
    pub fmu_dirs: Vec<PathBuf>,
}

impl RunArgs {
    /// The overrides of `--set-file` files then `--set`, each checked (`--set` wins, being
    /// last).
    pub fn overrides(&self) -> Result<Vec<(String, String)>, String> {
        let files = &self.set_file;
        let mut out = drape_engine::set_file::read_set_files(files).map_err(|e| e.to_string())?;
        for s in &self.set {
            out.push(drape_engine::RunConfig::parse_set(s).map_err(|e| e.to_string())?);
        }
        Ok(out)
    }

    /// The `--map-*` overrides of the prior map's quality.
    pub fn prior_map(&self) -> PriorMapOverrides {
        PriorMapOverrides {
            footprint_fwhm_m: self.map_footprint,
            depth_error_rms_m: self.map_error_rms,
            error_correlation_m: self.map_error_correlation,
        }
    }

    /// Where the FMUs are looked for.
    pub fn load(&self) -> LoadOptions {
        LoadOptions::from_env_with(&self.fmu_dirs)
    }
}

/// Plan and merge (docs/scale-out.md), the same for `drape survey` and `drape study`.
#[derive(Args, Debug, Clone)]
pub struct ScaleoutArgs {
    /// Write every run as one task line to FILE and run nothing (docs/scale-out.md); with
    /// --merge, the plan to check the per-run files against.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Aggregate the per-run files of `drape task` in DIR instead of running.
    #[arg(long, value_name = "DIR")]
    pub merge: Option<PathBuf>,
    /// With --merge: merge even if runs are missing (the summary names them).
    #[arg(long, requires = "merge")]
    pub partial: bool,
}

fn nonempty(v: &[String]) -> Option<Vec<String>> {
    (!v.is_empty()).then(|| v.to_vec())
}

/// Installs the signal handlers of a survey or study (as `drape run` does).
fn install_interrupt() -> Result<drape_engine::output::Interrupt, ExitCode> {
    drape_engine::output::Interrupt::install().map_err(|e| {
        eprintln!("drape: error: cannot install the signal handlers: {e}");
        ExitCode::from(1)
    })
}

/// The message and exit code of a survey or study that ended with `e`. An interruption
/// says what was written (nothing in `dir`; the dumps of completed runs) and exits 3.
fn report_failure(e: &SurveyError, what: &str, dir: &Path, dumps: Option<&Path>) -> ExitCode {
    if let SurveyError::Interrupted { completed, .. } = e {
        eprintln!("drape: {what} {e}");
        eprintln!(
            "drape: nothing was written to {} (no summary, no tables, no figures); \
             the temporary directories were removed",
            dir.display()
        );
        if let Some(d) = dumps {
            eprintln!(
                "drape: {} holds the recordings of the {completed} completed runs only \
                 (each whole, ending with its status line)",
                d.display()
            );
        }
        return ExitCode::from(3);
    }
    eprintln!("drape: error: {e}");
    ExitCode::from(1)
}

/// What `drape survey` and `drape study` do first: check the overrides, then install the
/// signal handlers.
fn start(
    run: &RunArgs,
    command: &str,
) -> Result<(Vec<(String, String)>, drape_engine::output::Interrupt), ExitCode> {
    let extra = run.overrides().map_err(|e| {
        eprintln!("drape {command}: error: {e}");
        ExitCode::FAILURE
    })?;
    Ok((extra, install_interrupt()?))
}

/// Handle `drape survey`.
pub fn survey(a: &SurveyArgs) -> ExitCode {
    let (extra, interrupt) = match start(&a.run, "survey") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let opt = match survey_options(a, extra, interrupt) {
        Ok(o) => o,
        Err(code) => return code,
    };
    let so = &a.scaleout;
    if let Some(dir) = &so.merge {
        return merge_main(&opt, dir, so.plan.as_deref(), so.partial);
    }
    if let Some(plan) = &so.plan {
        return plan_main(&opt, plan);
    }
    survey_done(&opt, run_survey(&opt))
}

/// The survey options of `drape survey`'s arguments (a bad `--responses` is reported).
fn survey_options(
    a: &SurveyArgs,
    extra: Vec<(String, String)>,
    interrupt: drape_engine::output::Interrupt,
) -> Result<SurveyOptions, ExitCode> {
    let mut pareto_lambdas = Vec::new();
    for v in a.pareto_lambdas.iter().filter(|v| !v.trim().is_empty()) {
        match v.trim().parse::<f64>() {
            Ok(l) if l.is_finite() && l > 0.0 => pareto_lambdas.push(l),
            _ => {
                eprintln!("drape survey: --pareto-lambdas: `{v}` is not a positive number");
                return Err(ExitCode::FAILURE);
            }
        }
    }
    let mut opt = SurveyOptions {
        pareto_lambdas,
        scenario: a.scenario.clone(),
        seeds: a.seeds,
        out_dir: a.output.clone(),
        load: a.run.load(),
        samplings: nonempty(&a.sampling),
        planners: nonempty(&a.planners),
        extra,
        track_length: a.run.track_length,
        prior_map: a.run.prior_map(),
        progress: !a.quiet,
        figures: !a.no_figures,
        dump_runs: a.dump_runs.clone(),
        interrupt: Some(interrupt),
        ..SurveyOptions::default()
    };
    if let Some(s) = &a.run.system {
        opt.system = s.clone();
    }
    if !a.responses.is_empty() {
        let parsed: Result<Vec<reduce::ResponseModel>, _> =
            a.responses.iter().map(|r| r.parse()).collect();
        match parsed {
            Ok(v) => opt.responses = Some(v),
            Err(e) => {
                eprintln!("drape: error: --responses: {e}");
                return Err(ExitCode::from(1));
            }
        }
    }
    Ok(opt)
}

/// What `drape survey` prints and returns after a survey or a merge.
fn survey_done(
    opt: &SurveyOptions,
    done: Result<super::report::SurveyOutput, SurveyError>,
) -> ExitCode {
    match done {
        Ok(out) => {
            for w in &out.warnings {
                eprintln!("drape: warning: {w}");
            }
            eprintln!(
                "drape: {} runs in {:.1} s -> {} ({} figures)",
                out.results.len(),
                out.elapsed_s,
                out.summary_md.display(),
                out.figures.len()
            );
            ExitCode::SUCCESS
        }
        Err(e) => report_failure(
            &e,
            "survey",
            &opt.out_dir.join(&opt.scenario),
            opt.dump_runs.as_deref(),
        ),
    }
}

/// Handle `drape study`.
pub fn study(a: &StudyArgs) -> ExitCode {
    let (extra, interrupt) = match start(&a.run, "study") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut opt = StudyOptions {
        scenario: a.scenario.clone(),
        seeds: a.seeds,
        out_dir: a.output.clone(),
        load: a.run.load(),
        track_length: a.run.track_length,
        prior_map: a.run.prior_map(),
        sweeps: nonempty(&a.sweeps),
        max_values: a.max_values,
        progress: !a.quiet,
        interrupt: Some(interrupt),
        extra,
        ..StudyOptions::default()
    };
    if let Some(s) = &a.run.system {
        opt.system = s.clone();
    }
    let so = &a.scaleout;
    if so.merge.is_some() || so.plan.is_some() {
        return study_main(&opt, so.merge.as_deref(), so.plan.as_deref(), so.partial);
    }
    let started = std::time::Instant::now();
    match run_study(&opt) {
        Ok(rows) => {
            eprintln!(
                "drape: study: {} rows in {:.1} s -> {}",
                rows.len(),
                started.elapsed().as_secs_f64(),
                opt.out_dir.join(&opt.scenario).join("study").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => report_failure(
            &e,
            "study",
            &opt.out_dir.join(&opt.scenario).join("study"),
            None,
        ),
    }
}

/// `drape survey … --plan FILE`.
fn plan_main(opt: &SurveyOptions, path: &Path) -> ExitCode {
    match scaleout::write_plan(opt, path) {
        Ok(n) => {
            eprintln!(
                "drape survey: planned {n} runs -> {} (run them with `drape task {} --index I -o DIR`)",
                path.display(),
                path.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("drape survey: error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `drape survey … --merge DIR [--plan FILE] [--partial]`.
fn merge_main(opt: &SurveyOptions, dir: &Path, plan: Option<&Path>, partial: bool) -> ExitCode {
    match scaleout::merge(opt, dir, plan, partial) {
        Ok(m) => {
            if !m.missing.is_empty() {
                eprintln!(
                    "drape survey: warning: partial merge, {} runs missing (named in {})",
                    m.missing.len(),
                    m.output.summary_md.display()
                );
            }
            survey_done(opt, Ok(m.output))
        }
        Err(ScaleoutError::Survey(e)) => survey_done(opt, Err(e)),
        Err(e) => {
            eprintln!("drape survey: error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `drape study … --plan FILE` and `drape study … --merge DIR [--plan FILE] [--partial]`.
fn study_main(
    opt: &StudyOptions,
    merge_dir: Option<&Path>,
    plan: Option<&Path>,
    partial: bool,
) -> ExitCode {
    let fail = |e: &ScaleoutError| {
        eprintln!("drape study: error: {e}");
        ExitCode::from(1)
    };
    match (merge_dir, plan) {
        (Some(dir), plan) => match scaleout::merge_study(opt, dir, plan, partial) {
            Ok((rows, missing)) => {
                if !missing.is_empty() {
                    eprintln!(
                        "drape study: warning: partial merge, {} runs missing (named in study/summary.md)",
                        missing.len()
                    );
                }
                eprintln!(
                    "drape: study: {} rows merged -> {}",
                    rows.len(),
                    opt.out_dir.join(&opt.scenario).join("study").display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        (None, Some(path)) => match scaleout::write_study_plan(opt, path) {
            Ok(n) => {
                eprintln!("drape study: planned {n} runs -> {}", path.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e),
        },
        // The caller dispatches here only with one of them.
        (None, None) => {
            eprintln!("drape study: error: neither --plan nor --merge given");
            ExitCode::from(2)
        }
    }
}
