//! `drape survey`: run every configuration of a scenario and write `summary.md`,
//! `summary.csv`, `fig5.png` and `fig7.png` into `<out>/<scenario>/`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::plot;
use super::runner::{default_system_path, RunResult, RunSpec, Survey};
use super::scenario::Scenario;
use super::sensors::SensorParams;
use super::student::Interval;
use super::summary::{self, Group, Metric, Planner, Row, Summary, Table};
pub use super::summary::{PARETO_PLANNER, PARETO_RESPONSE};
use super::SurveyError;
use crate::reduce::{noise_floor, ResponseModel, Stencil, MGAL};

/// The 3-point stencil of the headline rows.
const THREE: Option<Stencil> = Some(Stencil::ThreePoint);
use drape_engine::LoadOptions;

/// Confidence level of every interval.
pub const LEVEL: f64 = 0.95;
/// Default number of seeds of `drape survey` (about a minute on 2 cores, docs/case-study.md).
pub const DEFAULT_SEEDS: u32 = 8;
/// The gravimeter sampling mode used for the figures and the headline table.
pub const HEADLINE_SAMPLING: &str = "interval_mean";
/// The optimal planner's λ (`planner.jerk_weight`) swept for the Pareto figure: two decades
/// either side of the Planner's default 1e7, from near constant altitude to near constant depth.
pub const DEFAULT_PARETO_LAMBDAS: [f64; 5] = [1e5, 1e6, 1e7, 1e8, 1e9];
/// The sampling mode with zero effective timing offset against the 3-point stencil; its
/// Fig. 7 is drawn as well.
pub const ZERO_OFFSET_SAMPLING: &str = "stencil_matched";

/// Options of [`survey`].
#[derive(Clone, Debug)]
pub struct SurveyOptions {
    pub scenario: String,
    pub seeds: u32,
    /// First seed (seeds are `first_seed .. first_seed + seeds`).
    pub first_seed: u32,
    /// Results go to `<out_dir>/<scenario>/`.
    pub out_dir: PathBuf,
    pub system: PathBuf,
    pub load: LoadOptions,
    /// Gravimeter sampling modes (default: every item of the SensorSuite's enumeration).
    pub samplings: Option<Vec<String>>,
    /// Planner modes (default: every item of the Planner's enumeration).
    pub planners: Option<Vec<String>>,
    /// Extra parameter overrides (`component.variable`, value) for every run.
    pub extra: Vec<(String, String)>,
    /// Override the scenario's track length (m), e.g. for a quick test.
    pub track_length: Option<f64>,
    /// Show a progress bar on stderr (when it is a terminal).
    pub progress: bool,
    /// Draw the figures.
    pub figures: bool,
    /// Also write every run's recording as CSV into this directory.
    pub dump_runs: Option<PathBuf>,
    /// Gravimeter responses estimated on every run besides the raw reduction (default
    /// `ResponseModel::ESTIMATED`).
    pub responses: Option<Vec<crate::reduce::ResponseModel>>,
    /// λ values of the optimal planner's Pareto sweep (headline sampling, estimator on, same
    /// seeds, separate rows); empty skips it.
    pub pareto_lambdas: Vec<f64>,
    /// When set, a signal it catches stops handing out runs and ends the running ones at
    /// their next step boundary; the survey then returns [`SurveyError::Interrupted`]
    /// without writing its outputs.
    pub interrupt: Option<drape_engine::output::Interrupt>,
}

impl Default for SurveyOptions {
    fn default() -> Self {
        SurveyOptions {
            scenario: "magma_chamber".into(),
            seeds: DEFAULT_SEEDS,
            first_seed: 1,
            out_dir: PathBuf::from("results"),
            system: default_system_path(),
            load: LoadOptions::from_env(),
            samplings: None,
            planners: None,
            extra: Vec::new(),
            track_length: None,
            progress: true,
            figures: true,
            dump_runs: None,
            responses: None,
            pareto_lambdas: DEFAULT_PARETO_LAMBDAS.to_vec(),
            interrupt: None,
        }
    }
}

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

/// A progress bar on stderr when it is a terminal (hidden otherwise).
pub fn progress_bar(len: u64, show: bool, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !(show && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} runs  {{elapsed}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Load the scenario (applying a track-length override) and the system.
pub fn prepare(
    scenario: &str,
    track_length: Option<f64>,
    system: &Path,
    load: &LoadOptions,
) -> Result<Survey, SurveyError> {
    let mut sc = Scenario::builtin(scenario)?;
    if let Some(l) = track_length {
        sc.track.length = l;
        sc.validate()?;
    }
    Survey::new(system, load, sc)
}

fn select(
    all: &[String],
    wanted: &Option<Vec<String>>,
    what: &str,
) -> Result<Vec<String>, SurveyError> {
    match wanted {
        None => Ok(all.to_vec()),
        Some(w) => {
            for x in w {
                if !all.contains(x) {
                    return Err(SurveyError::Options(format!(
                        "unknown {what} `{x}` (the FMU offers: {})",
                        all.join(", ")
                    )));
                }
            }
            Ok(w.clone())
        }
    }
}

/// Collect results, failing with the first error if any run failed, or with
/// [`SurveyError::Interrupted`] (counting what was done) if a signal ended any run.
pub fn collect(
    results: Vec<Result<RunResult, SurveyError>>,
) -> Result<Vec<RunResult>, SurveyError> {
    let total = results.len();
    let mut signal = None;
    let (mut stopped, mut not_started) = (0, 0);
    for r in &results {
        if let Err(SurveyError::RunInterrupted {
            signal: s, started, ..
        }) = r
        {
            signal = Some(*s);
            if *started {
                stopped += 1;
            } else {
                not_started += 1;
            }
        }
    }
    if let Some(signal) = signal {
        return Err(SurveyError::Interrupted {
            signal,
            completed: results.iter().filter(|r| r.is_ok()).count(),
            stopped,
            not_started,
            total,
        });
    }
    let mut ok = Vec::with_capacity(total);
    let mut first = None;
    let mut failed = 0;
    for r in results {
        match r {
            Ok(r) => ok.push(r),
            Err(e) => {
                failed += 1;
                first.get_or_insert(e);
            }
        }
    }
    match first {
        None => Ok(ok),
        Some(first) => Err(SurveyError::Runs {
            failed,
            total,
            first: Box::new(first),
        }),
    }
}

/// Create a directory (and parents).
pub fn create_dir(dir: &Path) -> Result<(), SurveyError> {
    std::fs::create_dir_all(dir).map_err(|source| SurveyError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Write a text file.
/// Written staged (drape_engine::output): a full disk or a kill never leaves a cut file.
pub fn write_text(path: &Path, text: &str) -> Result<(), SurveyError> {
    drape_engine::output::write_atomic(path, text.as_bytes()).map_err(|e| SurveyError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// Write rows as CSV.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), SurveyError> {
    let io = |e: csv::Error| SurveyError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| io(e.into_error().into()))?;
    write_text_bytes(path, &bytes)
}

fn write_text_bytes(path: &Path, bytes: &[u8]) -> Result<(), SurveyError> {
    drape_engine::output::write_atomic(path, bytes).map_err(|e| SurveyError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// The runs of a survey and what its report needs to group them: made once by [`plan`], for
/// the local run ([`survey`]) and for the scale-out plan ([`super::scaleout`]) alike.
#[derive(Clone, Debug)]
pub struct SurveyPlan {
    pub samplings: Vec<String>,
    pub planners: Vec<String>,
    pub headline: String,
    pub seeds: Vec<u32>,
    /// Every run of the survey, in the order of `summary.csv`'s aggregation: the runs of the
    /// tables, then those of the Pareto sweep.
    pub specs: Vec<RunSpec>,
    /// The λ values of the Pareto sweep actually run (empty if skipped).
    pub lambdas: Vec<f64>,
    /// For each of `specs`: the index into `lambdas` of a Pareto sweep run, `None` otherwise.
    pub pareto_of: Vec<Option<usize>>,
    /// Warnings of the planning (e.g. a skipped Pareto sweep), for the summary.
    pub warnings: Vec<String>,
}

/// Split `results` (those of `plan.specs` in their order, some possibly missing after a
/// partial merge) into the tables' runs and the Pareto sweep's runs per λ.
fn split_pareto(
    plan: &SurveyPlan,
    results: Vec<RunResult>,
) -> (Vec<RunResult>, Vec<(f64, Vec<RunResult>)>) {
    let mut main = Vec::with_capacity(results.len());
    let mut pareto: Vec<(f64, Vec<RunResult>)> =
        plan.lambdas.iter().map(|&l| (l, Vec::new())).collect();
    let mut next = 0;
    for r in results {
        // Results come in plan order; a result is matched to the first planned spec equal
        // to its own from where the previous one matched.
        let at = plan.specs[next..]
            .iter()
            .position(|s| *s == r.spec)
            .map(|i| next + i);
        match at.and_then(|i| {
            next = i + 1;
            plan.pareto_of[i]
        }) {
            Some(li) => pareto[li].1.push(r),
            None => main.push(r),
        }
    }
    (main, pareto)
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

/// Load the system and make every run of the survey (nothing is run). Every run the survey
/// does is made here (and aggregated in [`write_outputs`]): `drape survey --plan` lists these.
pub fn plan(opt: &SurveyOptions) -> Result<(Survey, SurveyPlan), SurveyError> {
    if opt.seeds == 0 {
        return Err(SurveyError::Options("--seeds must be at least 1".into()));
    }
    let mut sv = prepare(&opt.scenario, opt.track_length, &opt.system, &opt.load)?;
    if let Some(d) = &opt.dump_runs {
        create_dir(d)?;
        sv.dump_dir = Some(d.clone());
    }
    if let Some(r) = &opt.responses {
        sv.responses = r.clone();
    }
    sv.interrupt = opt.interrupt.clone();
    let samplings = select(
        &sv.sampling_modes,
        &opt.samplings,
        "gravimeter_sampling mode",
    )?;
    let planners = match &opt.planners {
        None => sv.default_planners(),
        named => select(&sv.planner_modes, named, "planner mode")?,
    };
    let headline = if samplings.iter().any(|s| s == HEADLINE_SAMPLING) {
        HEADLINE_SAMPLING.to_string()
    } else {
        samplings[0].clone()
    };
    let seeds: Vec<u32> = (0..opt.seeds)
        .map(|i| opt.first_seed.saturating_add(i))
        .collect();
    let mut specs = Vec::new();
    for case in 0..sv.scenario.cases.len() {
        for sampling in &samplings {
            for planner in &planners {
                for estimator in [true, false] {
                    for &seed in &seeds {
                        let mut s = sv.spec(case, planner, estimator, sampling, seed);
                        s.extra.extend(opt.extra.iter().cloned());
                        s.keep_series = estimator
                            && (*sampling == headline || sampling == ZERO_OFFSET_SAMPLING)
                            && seed == seeds[0];
                        specs.push(s);
                    }
                }
            }
        }
    }
    let mut warnings = Vec::new();
    // The Pareto sweep: the optimal planner at each λ, headline sampling, estimator on, the
    // same seeds; run in the same pool after the runs above, kept apart so no other row changes.
    let mut lambdas = Vec::new();
    if !opt.pareto_lambdas.is_empty() {
        if let Some(bad) = opt
            .pareto_lambdas
            .iter()
            .find(|l| !(l.is_finite() && **l > 0.0))
        {
            return Err(SurveyError::Options(format!(
                "--pareto-lambdas: {bad} is not a positive jerk_weight"
            )));
        }
        if sv.planner_modes.iter().any(|p| p == PARETO_PLANNER) {
            lambdas = opt.pareto_lambdas.clone();
        } else {
            warnings.push(format!(
                "no Pareto sweep: the Planner FMU has no `{PARETO_PLANNER}` mode"
            ));
        }
    }
    let n_main = specs.len();
    for case in 0..sv.scenario.cases.len() {
        for &lambda in &lambdas {
            for &seed in &seeds {
                let mut s = sv.spec(case, PARETO_PLANNER, true, &headline, seed);
                s.extra.extend(opt.extra.iter().cloned());
                s.extra.push((
                    format!("{}.jerk_weight", super::runner::PLANNER),
                    format!("{lambda:?}"),
                ));
                specs.push(s);
            }
        }
    }
    let mut pareto_of = vec![None; n_main];
    for _case in 0..sv.scenario.cases.len() {
        for li in 0..lambdas.len() {
            pareto_of.extend(std::iter::repeat_n(Some(li), seeds.len()));
        }
    }
    let plan = SurveyPlan {
        samplings,
        planners,
        headline,
        seeds,
        specs,
        lambdas,
        pareto_of,
        warnings,
    };
    Ok((sv, plan))
}

/// Aggregate the results of a plan's runs into `summary.md`, `summary.csv` and the figures;
/// `notes` are added to the summary's warnings (e.g. a partial merge).
pub fn write_outputs(
    opt: &SurveyOptions,
    sv: &Survey,
    plan: &SurveyPlan,
    results: Vec<RunResult>,
    started: Instant,
    notes: &[String],
) -> Result<SurveyOutput, SurveyError> {
    let SurveyPlan {
        samplings,
        planners,
        headline,
        seeds,
        ..
    } = plan;
    let dir = opt.out_dir.join(&sv.scenario.name);
    create_dir(&dir)?;
    let mut warnings = sv.warnings.clone();
    warnings.extend(plan.warnings.iter().cloned());
    warnings.extend(notes.iter().cloned());
    let (results, pareto) = split_pareto(plan, results);
    let mut figures = Vec::new();
    if opt.figures {
        for case in 0..sv.scenario.cases.len() {
            let label = &sv.scenario.cases[case].label;
            let suffix = if case == 0 {
                String::new()
            } else {
                format!("_{label}")
            };
            let runs = |sampling: &str| -> Vec<(&str, &super::runner::Series)> {
                results
                    .iter()
                    .filter(|r| r.spec.case == case && r.spec.sampling == sampling)
                    .filter_map(|r| r.series.as_ref().map(|s| (r.spec.planner.as_str(), s)))
                    .collect()
            };
            let title = format!(
                "{} — {label}, `{headline}`, seed {}",
                sv.scenario.name, seeds[0]
            );
            let head = runs(headline);
            let p5 = dir.join(format!("fig5{suffix}.png"));
            match plot::staged(&p5, |t| plot::fig5(t, &title, &head, &sv.scenario)) {
                Ok(()) => figures.push(p5),
                Err(e) => warnings.push(format!("figure not drawn: {e}")),
            }
            let p7 = dir.join(format!("fig7{suffix}.png"));
            match plot::staged(&p7, |t| plot::fig7(t, &title, &head)) {
                Ok(()) => figures.push(p7),
                Err(e) => warnings.push(format!("figure not drawn: {e}")),
            }
            let compensated: Vec<(&str, super::runner::Series)> = head
                .iter()
                .filter(|(_, s)| !s.recovered_delay.is_empty())
                .map(|(p, s)| {
                    let mut c = (*s).clone();
                    c.recovered = s.recovered_delay.clone();
                    (*p, c)
                })
                .collect();
            if !compensated.is_empty() {
                let refs: Vec<(&str, &super::runner::Series)> =
                    compensated.iter().map(|(p, s)| (*p, s)).collect();
                let title = format!(
                    "{} — {label}, `{headline}` + estimated delay, seed {}",
                    sv.scenario.name, seeds[0]
                );
                let p = dir.join(format!("fig7{suffix}_delay.png"));
                match plot::fig7(&p, &title, &refs) {
                    Ok(()) => figures.push(p),
                    Err(e) => warnings.push(format!("figure not drawn: {e}")),
                }
            }
            let zero = runs(ZERO_OFFSET_SAMPLING);
            if headline != ZERO_OFFSET_SAMPLING && !zero.is_empty() {
                let title = format!(
                    "{} — {label}, `{ZERO_OFFSET_SAMPLING}` (zero timing offset), seed {}",
                    sv.scenario.name, seeds[0]
                );
                let p = dir.join(format!("fig7{suffix}_{ZERO_OFFSET_SAMPLING}.png"));
                match plot::staged(&p, |t| plot::fig7(t, &title, &zero)) {
                    Ok(()) => figures.push(p),
                    Err(e) => warnings.push(format!("figure not drawn: {e}")),
                }
            }
        }
    }
    let elapsed_s = started.elapsed().as_secs_f64();
    let ctx = Context {
        sv,
        sensors: sv.sensor_params(&opt.extra)?,
        samplings,
        planners,
        seeds,
        headline,
        elapsed_s,
        threads: rayon::current_num_threads(),
        pareto_runs: pareto.iter().map(|(_, r)| r.len()).sum(),
    };
    let mut rows = csv_rows(&ctx, &results)?;
    rows.extend(pareto_rows(&ctx, &results, &pareto));
    let summary = Summary { rows };
    if opt.figures && !pareto.is_empty() {
        for (case, c) in sv.scenario.cases.iter().enumerate() {
            let suffix = if case == 0 {
                String::new()
            } else {
                format!("_{}", c.label)
            };
            let p = dir.join(format!("pareto{suffix}.png"));
            let points = pareto_points(&summary, &c.label);
            let title = format!(
                "{} — {}, `{headline}`, estimator on, {} seeds",
                sv.scenario.name,
                c.label,
                seeds.len()
            );
            match plot::staged(&p, |t| plot::pareto(t, &title, &PARETO_RESPONSE, &points)) {
                Ok(()) => figures.push(p),
                Err(e) => warnings.push(format!("figure not drawn: {e}")),
            }
        }
    }
    let summary_csv = dir.join("summary.csv");
    summary.write_csv(&summary_csv)?;
    let summary_md = dir.join("summary.md");
    write_text(
        &summary_md,
        &markdown(&ctx, &results, &summary, &warnings, &figures)?,
    )?;
    Ok(SurveyOutput {
        dir,
        summary_md,
        summary_csv,
        figures,
        results,
        pareto,
        summary,
        warnings,
        elapsed_s,
    })
}

struct Context<'a> {
    sv: &'a Survey,
    /// The SensorSuite parameters of the survey's runs (before per-run sweeps).
    sensors: SensorParams,
    samplings: &'a [String],
    planners: &'a [String],
    seeds: &'a [u32],
    headline: &'a str,
    elapsed_s: f64,
    threads: usize,
    /// Runs of the Pareto sweep (beside `results`; counted in the time).
    pareto_runs: usize,
}

type Key = (usize, String, String, bool);

fn group(results: &[RunResult]) -> BTreeMap<Key, Vec<&RunResult>> {
    let mut g: BTreeMap<Key, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        let s = &r.spec;
        g.entry((s.case, s.sampling.clone(), s.planner.clone(), s.estimator))
            .or_default()
            .push(r);
    }
    for v in g.values_mut() {
        v.sort_by_key(|r| r.spec.seed);
    }
    g
}

/// The analytic depth+gravimeter+rate noise floor of a stationary vehicle with the SensorSuite
/// parameters `sensors` (σ's, sample rate, lever arm, free-water gradient) at θ_eq (m/s²).
pub fn floor(sensors: &SensorParams, stencil: Stencil, speed: f64) -> Result<f64, SurveyError> {
    let spec = sensors.noise_floor_spec(stencil, speed / super::runner::RESOLUTION);
    noise_floor(&spec)
        .map(|f| f.total)
        .map_err(|source| SurveyError::Reduce {
            label: "noise floor".into(),
            source,
        })
}

/// Per-seed noise reduction by the estimator, % (paired by seed).
fn reductions(on: &[&RunResult], off: &[&RunResult], stencil: Stencil) -> Vec<f64> {
    let pick = |r: &RunResult| match stencil {
        Stencil::ThreePoint => r.three_point.std,
        Stencil::FivePoint => r.five_point.std,
    };
    on.iter()
        .filter_map(|a| {
            off.iter()
                .find(|b| b.spec.seed == a.spec.seed)
                .map(|b| 100.0 * (1.0 - pick(a) / pick(b)))
        })
        .collect()
}

fn csv_rows(ctx: &Context<'_>, results: &[RunResult]) -> Result<Vec<Row>, SurveyError> {
    let g = group(results);
    let sc = &ctx.sv.scenario;
    let paper = &sc.paper;
    let mut rows = Vec::new();
    let nan = f64::NAN;
    let mut push = |table: Table,
                    k: &Key,
                    stencil: Option<Stencil>,
                    metric: Metric,
                    iv: Interval,
                    scale: f64,
                    paper: f64| {
        let key = summary::Key {
            table,
            group: Some(Group::new(&sc.cases[k.0].label, &k.1, &k.2, k.3)),
            stencil,
            metric,
        };
        rows.push(Row::of(key, iv, scale, paper));
    };
    let three = Some(Stencil::ThreePoint);
    for (k, runs) in &g {
        for stencil in Stencil::ALL {
            let pick = |r: &RunResult| match stencil {
                Stencil::ThreePoint => r.three_point,
                Stencil::FivePoint => r.five_point,
            };
            let std: Vec<f64> = runs.iter().map(|r| pick(r).std).collect();
            let mean: Vec<f64> = runs.iter().map(|r| pick(r).mean).collect();
            let truth: Vec<f64> = runs.iter().map(|r| pick(r).mean_true).collect();
            let table = Table::of_stencil(stencil);
            let with_paper = k.3 && stencil == Stencil::ThreePoint;
            let p_std = if with_paper {
                paper.std_mgal.get(&k.2).copied().unwrap_or(nan)
            } else {
                nan
            };
            let p_mean = if with_paper {
                paper.mean_mgal.get(&k.2).copied().unwrap_or(nan)
            } else {
                nan
            };
            let st = Some(stencil);
            push(
                table,
                k,
                st,
                Metric::StdMgal,
                Interval::of(&std, LEVEL),
                1.0 / MGAL,
                p_std,
            );
            push(
                table,
                k,
                st,
                Metric::MeanMgal,
                Interval::of(&mean, LEVEL),
                1.0 / MGAL,
                p_mean,
            );
            push(
                table,
                k,
                st,
                Metric::MeanTrueMgal,
                Interval::of(&truth, LEVEL),
                1.0 / MGAL,
                nan,
            );
        }
        let models: Vec<String> = runs
            .first()
            .map(|r| r.responses.iter().map(|x| x.model.clone()).collect())
            .unwrap_or_default();
        for (mi, model) in models.iter().enumerate() {
            let get = |f: &dyn Fn(&super::runner::ResponseStats) -> f64| -> Vec<f64> {
                runs.iter()
                    .filter_map(|r| r.responses.get(mi).map(f))
                    .filter(|v| v.is_finite())
                    .collect()
            };
            let model: ResponseModel = model.parse().map_err(|source| SurveyError::Reduce {
                label: format!("response model of a run: `{model}`"),
                source,
            })?;
            let table = Table::Response(model);
            let mgal = 1.0 / MGAL;
            for (metric, vals, scale) in [
                (Metric::StdMgal, get(&|x| x.stats.std), mgal),
                (Metric::MeanMgal, get(&|x| x.stats.mean), mgal),
                (Metric::DelayMs, get(&|x| x.delay[0]), 1e3),
                (
                    Metric::DelayHalfWidthMs,
                    get(&|x| 0.5 * (x.delay[2] - x.delay[1])),
                    1e3,
                ),
                (Metric::TimeConstantS, get(&|x| x.time_constant[0]), 1.0),
                (
                    Metric::TimeConstantHalfWidthS,
                    get(&|x| 0.5 * (x.time_constant[2] - x.time_constant[1])),
                    1.0,
                ),
            ] {
                if vals.is_empty() {
                    continue;
                }
                push(
                    table,
                    k,
                    three,
                    metric,
                    Interval::of(&vals, LEVEL),
                    scale,
                    nan,
                );
                if let Some((min, max)) = metric.spread() {
                    let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
                    let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    let base = Interval::of(&vals, LEVEL);
                    for (m, v) in [(min, lo), (max, hi)] {
                        let iv = Interval {
                            mean: v,
                            half_width: 0.0,
                            ..base
                        };
                        push(table, k, three, m, iv, scale, nan);
                    }
                }
            }
            let poor = get(&|x| f64::from(u8::from(x.poorly_determined)));
            let count = poor.iter().sum::<f64>();
            let iv = Interval {
                mean: count,
                half_width: 0.0,
                ..Interval::of(&poor, LEVEL)
            };
            push(table, k, three, Metric::PoorlyDeterminedRuns, iv, 1.0, nan);
            let failed = get(&|x| f64::from(u8::from(x.error.is_some())));
            let iv = Interval {
                mean: failed.iter().sum::<f64>(),
                half_width: 0.0,
                ..Interval::of(&failed, LEVEL)
            };
            push(table, k, three, Metric::FailedRuns, iv, 1.0, nan);
        }
        let peak: Vec<f64> = runs.iter().map(|r| r.peak_true).collect();
        push(
            Table::Signal,
            k,
            three,
            Metric::PeakTrueMgal,
            Interval::of(&peak, LEVEL),
            1.0 / MGAL,
            nan,
        );
        let at: Vec<f64> = runs.iter().map(|r| r.recovered_at_peak).collect();
        push(
            Table::Signal,
            k,
            three,
            Metric::RecoveredAtPeakMgal,
            Interval::of(&at, LEVEL),
            1.0 / MGAL,
            nan,
        );
        let alt: Vec<f64> = runs.iter().map(|r| r.min_altitude).collect();
        let min_alt = alt.iter().cloned().fold(f64::INFINITY, f64::min);
        let mut iv = Interval::of(&alt, LEVEL);
        push(
            Table::Altitude,
            k,
            None,
            Metric::MinAltitudeMeanM,
            iv,
            1.0,
            nan,
        );
        iv = Interval {
            mean: min_alt,
            half_width: 0.0,
            ..iv
        };
        push(
            Table::Altitude,
            k,
            None,
            Metric::MinAltitudeOverSeedsM,
            iv,
            1.0,
            nan,
        );
        let floor_m = sc.survey.altitude_min_safe;
        for (metric, limit) in [
            (Metric::RunsBelowSafetyFloor, floor_m),
            (Metric::RunsBelowSeafloor, 0.0),
        ] {
            let count = alt.iter().filter(|&&a| a < limit).count() as f64;
            let c = Interval {
                mean: count,
                half_width: 0.0,
                ..iv
            };
            push(Table::Altitude, k, None, metric, c, 1.0, nan);
        }
        let mean_alt: Vec<f64> = runs.iter().map(|r| r.mean_altitude_window).collect();
        push(
            Table::Altitude,
            k,
            None,
            Metric::MeanAltitudeM,
            Interval::of(&mean_alt, LEVEL),
            1.0,
            nan,
        );
        for (metric, f) in [
            (
                Metric::InbandJerkRms,
                (|r: &RunResult| r.inband_jerk_rms) as fn(&RunResult) -> f64,
            ),
            (Metric::SetpointInbandJerkRms, |r| {
                r.setpoint_inband_jerk_rms
            }),
            (Metric::SetpointJerkRms, |r| r.setpoint_jerk_rms),
            (Metric::SaturatedCommands, |r| r.saturated_commands),
        ] {
            let v: Vec<f64> = runs.iter().map(|r| f(r)).collect();
            push(
                Table::Mechanism,
                k,
                None,
                metric,
                Interval::of(&v, LEVEL),
                1.0,
                nan,
            );
        }
    }
    for (k, on) in g.iter().filter(|(k, _)| k.3) {
        let off_key = (k.0, k.1.clone(), k.2.clone(), false);
        if let Some(off) = g.get(&off_key) {
            for stencil in Stencil::ALL {
                let red = reductions(on, off, stencil);
                let p = if stencil == Stencil::ThreePoint {
                    paper.estimator_noise_reduction_pct.unwrap_or(nan)
                } else {
                    nan
                };
                push(
                    Table::Ablation,
                    k,
                    Some(stencil),
                    Metric::NoiseReductionPct,
                    Interval::of(&red, LEVEL),
                    1.0,
                    p,
                );
            }
        }
    }
    for stencil in Stencil::ALL {
        let f = floor(&ctx.sensors, stencil, sc.track.speed)? / MGAL;
        rows.push(Row {
            key: summary::Key {
                table: Table::Floor,
                group: None,
                stencil: Some(stencil),
                metric: Metric::NoiseFloorMgal,
            },
            n: 0,
            value: f,
            ci_low: f,
            ci_high: f,
            paper: paper.std_mgal.get("constant_depth").copied().unwrap_or(nan),
        });
    }
    Ok(rows)
}

/// The `planner` column of a Pareto sweep row.
pub fn pareto_label(lambda: f64) -> String {
    Planner::Swept(lambda).to_string()
}

/// The Pareto metrics of one group of runs (same case, planner, λ; headline sampling,
/// estimator on): (metric, interval over seeds, scale to the CSV's unit).
fn pareto_metrics(runs: &[&RunResult], floor_m: f64) -> Vec<(Metric, Interval, f64)> {
    let mgal = 1.0 / MGAL;
    let of = |f: &dyn Fn(&RunResult) -> f64| -> Interval {
        let v: Vec<f64> = runs
            .iter()
            .map(|r| f(r))
            .filter(|v| v.is_finite())
            .collect();
        Interval::of(&v, LEVEL)
    };
    let exact = |value: f64| Interval {
        mean: value,
        half_width: 0.0,
        ..Interval::of(&[], LEVEL)
    };
    let n_exact = |value: f64| Interval {
        n: runs.len(),
        ..exact(value)
    };
    let label = PARETO_RESPONSE.label();
    let compensated = |r: &RunResult| {
        r.responses
            .iter()
            .find(|x| x.model == label)
            .map_or(f64::NAN, |x| x.stats.std)
    };
    let min_alt = runs
        .iter()
        .map(|r| r.min_altitude)
        .fold(f64::INFINITY, f64::min);
    let below = |limit: f64| runs.iter().filter(|r| r.min_altitude < limit).count() as f64;
    vec![
        (Metric::StdMgal, of(&|r| r.three_point.std), mgal),
        (Metric::StdCompensatedMgal, of(&compensated), mgal),
        (Metric::MeanAltitudeM, of(&|r| r.mean_altitude_window), 1.0),
        (Metric::MeanTrueMgal, of(&|r| r.three_point.mean_true), mgal),
        (Metric::MinAltitudeOverSeedsM, n_exact(min_alt), 1.0),
        (Metric::RunsBelowSafetyFloor, n_exact(below(floor_m)), 1.0),
        (Metric::RunsBelowSeafloor, n_exact(below(0.0)), 1.0),
    ]
}

/// The `pareto` rows of summary.csv: every planner of the survey at the headline sampling
/// (estimator on) and the optimal planner at each swept λ, per case.
fn pareto_rows(
    ctx: &Context<'_>,
    results: &[RunResult],
    pareto: &[(f64, Vec<RunResult>)],
) -> Vec<Row> {
    let sc = &ctx.sv.scenario;
    let floor_m = sc.survey.altitude_min_safe;
    let mut rows = Vec::new();
    if pareto.is_empty() {
        return rows;
    }
    for (case, c) in sc.cases.iter().enumerate() {
        let mut groups: Vec<(Planner, Vec<&RunResult>)> = Vec::new();
        for p in ctx.planners {
            let runs: Vec<&RunResult> = results
                .iter()
                .filter(|r| {
                    r.spec.case == case
                        && r.spec.estimator
                        && r.spec.sampling == ctx.headline
                        && r.spec.planner == *p
                })
                .collect();
            if !runs.is_empty() {
                groups.push((Planner::Mode(p.clone()), runs));
            }
        }
        for (lambda, runs) in pareto {
            let runs: Vec<&RunResult> = runs.iter().filter(|r| r.spec.case == case).collect();
            groups.push((Planner::Swept(*lambda), runs));
        }
        for (planner, runs) in groups {
            let mut metrics = pareto_metrics(&runs, floor_m);
            if let Planner::Swept(l) = planner {
                let iv = Interval {
                    n: runs.len(),
                    mean: l,
                    half_width: 0.0,
                    ..Interval::of(&[], LEVEL)
                };
                metrics.insert(0, (Metric::JerkWeight, iv, 1.0));
            }
            let group = Group {
                case: c.label.clone(),
                sampling: ctx.headline.to_string(),
                planner,
                estimator: true,
            };
            for (metric, iv, scale) in metrics {
                let key = summary::Key {
                    table: Table::Pareto,
                    group: Some(group.clone()),
                    stencil: Some(Stencil::ThreePoint),
                    metric,
                };
                rows.push(Row::of(key, iv, scale, f64::NAN));
            }
        }
    }
    rows
}

/// The metric of one planner's Pareto rows, as [value, low, high] (NaN when absent).
fn pareto_value(rows: &[&Row], planner: &Planner, metric: Metric) -> Option<Row> {
    rows.iter()
        .find(|r| {
            r.key.metric == metric && r.key.group.as_ref().is_some_and(|g| g.planner == *planner)
        })
        .map(|r| (*r).clone())
}

/// The Pareto figure's points of one case, in the order of the `pareto` rows.
fn pareto_points(summary: &Summary, case: &str) -> Vec<plot::ParetoPoint> {
    let (rows, planners) = summary.pareto(case);
    planners
        .into_iter()
        .map(|planner| {
            let get = |metric: Metric| {
                pareto_value(&rows, &planner, metric)
                    .map_or([f64::NAN; 3], |r| [r.value, r.ci_low, r.ci_high])
            };
            let lambda = get(Metric::JerkWeight)[0];
            plot::ParetoPoint {
                label: if lambda.is_finite() {
                    format!("λ = {lambda:e}")
                } else {
                    planner.to_string()
                },
                swept: lambda.is_finite(),
                std: get(Metric::StdMgal),
                std_compensated: get(Metric::StdCompensatedMgal),
                mean_altitude: get(Metric::MeanAltitudeM),
                mean_true: get(Metric::MeanTrueMgal),
            }
        })
        .collect()
}

fn cell(r: Option<&Row>, digits: usize) -> String {
    match r {
        None => "—".into(),
        Some(r) if r.ci_low.is_finite() && r.ci_high.is_finite() && r.n > 1 => format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            r.value,
            r.ci_low,
            r.ci_high,
            d = digits
        ),
        Some(r) => format!("{:.d$}", r.value, d = digits),
    }
}

fn paper_cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "—".into()
    }
}

fn markdown(
    ctx: &Context<'_>,
    results: &[RunResult],
    summary: &Summary,
    warnings: &[String],
    figures: &[PathBuf],
) -> Result<String, SurveyError> {
    let sc = &ctx.sv.scenario;
    let mut m = String::new();
    let (x0, x1) = sc.x_range();
    let _ = writeln!(m, "# drape survey: {}\n", sc.title);
    let _ = writeln!(
        m,
        "Generated by `drape survey --scenario {} --seeds {}` ({} runs{} through the real FMUs of \
         `{}` in {:.1} s on {} threads). Seeds {}..={}; every seed is a new seafloor realisation \
         and new sensor noise. Intervals are {:.0} % Student-t confidence intervals of the mean \
         over seeds. All gravity values in mGal. Choices and their reasons: `docs/case-study.md`.\n",
        sc.name,
        ctx.seeds.len(),
        results.len(),
        if ctx.pareto_runs > 0 {
            format!(" and {} of the Pareto sweep", ctx.pareto_runs)
        } else {
            String::new()
        },
        ctx.sv.system.path.display(),
        ctx.elapsed_s,
        ctx.threads,
        ctx.seeds[0],
        ctx.seeds[ctx.seeds.len() - 1],
        LEVEL * 100.0
    );
    for w in warnings {
        let _ = writeln!(m, "> **Warning:** {w}\n");
    }
    let _ = writeln!(m, "## Setup\n");
    let _ = writeln!(m, "| item | value |\n|---|---|");
    let _ = writeln!(
        m,
        "| track | x = {x0} … {x1} m at {} m/s ({} s), anomaly centred at x = 0 |",
        sc.track.speed,
        sc.duration()
    );
    let sv = &sc.survey;
    let _ = writeln!(
        m,
        "| survey altitude | {} m (constant altitude; constant depth's clearance over the shallowest point); smoothed envelope [{}, {}] m; safety floor {} m |",
        sv.altitude, sv.altitude_min, sv.altitude_max, sv.altitude_min_safe
    );
    let sf = &sc.seafloor;
    let n = results.len().max(1) as f64;
    let slope = results.iter().map(|r| r.seafloor_rms_slope).sum::<f64>() / n;
    let relief = results.iter().map(|r| r.seafloor_std).sum::<f64>() / n;
    let _ = writeln!(
        m,
        "| seafloor | von Kármán: mean depth {} m, rms height {} m, length {} m, Hurst {}, regional slope {}; measured along the line (mean over runs): rms slope {slope:.3}, depth std {relief:.1} m |",
        sf.mean_depth, sf.rms_height, sf.length, sf.hurst, sf.slope
    );
    for i in 0..sc.cases.len() {
        let c = sc.resolve_case(i)?;
        let _ = writeln!(
            m,
            "| case `{}` | {:?}, radius {} m, Δρ = {:.1} kg/m³, depth below seafloor {:.1} m, peak {:.3} mGal |",
            c.label,
            c.shape,
            c.radius,
            c.density_contrast,
            c.depth_below_seafloor,
            c.peak / MGAL
        );
    }
    let _ = writeln!(
        m,
        "| reduction | 5th-order Butterworth forward-backward at fc = u/{} m = {} Hz; lever arm ({}, {}, {}) m and free-water gradient {:.5} mGal/m on both sides |",
        super::runner::RESOLUTION,
        sc.track.speed / super::runner::RESOLUTION,
        ctx.sensors.lever.x,
        ctx.sensors.lever.y,
        ctx.sensors.lever.z,
        ctx.sensors.free_water_gradient / MGAL
    );
    let _ = writeln!(
        m,
        "| gravimeter sampling modes | {} (headline and figures: `{}`) |\n",
        ctx.samplings.join(", "),
        ctx.headline
    );

    let floor3 = floor(&ctx.sensors, Stencil::ThreePoint, sc.track.speed)? / MGAL;
    let sn = &ctx.sensors;
    for (ci, case) in sc.cases.iter().enumerate() {
        let cl = &case.label;
        let _ = writeln!(m, "## Table II — case `{cl}`\n");
        let _ = writeln!(
            m,
            "3-point stencil (eq 6), estimator on. Std. deviation = std(recovered − true anomaly at the gravimeter) over the evaluation window; signal mean = mean recovered anomaly (signed; the paper quotes magnitudes).\n"
        );
        for s in ctx.samplings {
            let on = |p: &str| Group::new(cl, s, p, true);
            let _ = writeln!(m, "### gravimeter_sampling = `{s}`\n");
            let mut head = "| | ".to_string();
            let mut sep = "|---|".to_string();
            for p in ctx.planners {
                let _ = write!(head, "{p} | paper | ");
                sep.push_str("---|---|");
            }
            let _ = writeln!(m, "{}\n{sep}", head.trim_end());
            for (metric, name) in [
                (Metric::StdMgal, "Std. deviation"),
                (Metric::MeanMgal, "Signal mean"),
                (Metric::MeanTrueMgal, "True mean"),
            ] {
                let mut line = format!("| {name} | ");
                for p in ctx.planners {
                    let r = summary.at(Table::Table2, &on(p), THREE, metric);
                    let _ = write!(
                        line,
                        "{} | {} | ",
                        cell(r, 3),
                        paper_cell(r.map_or(f64::NAN, |r| r.paper))
                    );
                }
                let _ = writeln!(m, "{}", line.trim_end());
            }
            for (metric, name) in [
                (Metric::PeakTrueMgal, "True peak"),
                (Metric::RecoveredAtPeakMgal, "Recovered at the peak"),
            ] {
                let mut line = format!("| {name} | ");
                for p in ctx.planners {
                    let r = summary.at(Table::Signal, &on(p), THREE, metric);
                    let _ = write!(line, "{} | | ", cell(r, 3));
                }
                let _ = writeln!(m, "{}", line.trim_end());
            }
            let mut line = "| Std., estimator off | ".to_string();
            for p in ctx.planners {
                let off = Group::new(cl, s, p, false);
                let r = summary.at(Table::Table2, &off, THREE, Metric::StdMgal);
                let _ = write!(line, "{} | | ", cell(r, 3));
            }
            let _ = writeln!(m, "{}\n", line.trim_end());
        }

        response_tables(&mut m, ctx, summary, cl, floor3);

        let _ = writeln!(m, "## Estimator ablation — case `{cl}`\n");
        let _ = writeln!(
            m,
            "Noise reduction = 1 − std(on)/std(off), paired by seed, 3-point stencil (paper: {}).\n",
            sc.paper
                .estimator_noise_reduction_pct
                .map_or("—".to_string(), |p| format!("{p} %"))
        );
        let mut head = "| sampling | ".to_string();
        let mut sep = "|---|".to_string();
        for p in ctx.planners {
            let _ = write!(head, "{p} | ");
            sep.push_str("---|");
        }
        let _ = writeln!(m, "{}\n{sep}", head.trim_end());
        for s in ctx.samplings {
            let mut line = format!("| {s} | ");
            for p in ctx.planners {
                let g = Group::new(cl, s, p, true);
                let r = summary.at(Table::Ablation, &g, THREE, Metric::NoiseReductionPct);
                let _ = write!(line, "{} % | ", cell(r, 1));
            }
            let _ = writeln!(m, "{}", line.trim_end());
        }
        let _ = writeln!(m);

        let _ = writeln!(
            m,
            "## 3-point vs 5-point stencil — case `{cl}` (std, estimator on)\n"
        );
        let mut head = "| sampling | ".to_string();
        let mut sep = "|---|".to_string();
        for p in ctx.planners {
            let _ = write!(head, "{p} 3-pt | {p} 5-pt | ");
            sep.push_str("---|---|");
        }
        let _ = writeln!(m, "{}\n{sep}", head.trim_end());
        for s in ctx.samplings {
            let mut line = format!("| {s} | ");
            for p in ctx.planners {
                let g = Group::new(cl, s, p, true);
                let a = summary.at(Table::Table2, &g, THREE, Metric::StdMgal);
                let five = Some(Stencil::FivePoint);
                let b = summary.at(Table::Stencil, &g, five, Metric::StdMgal);
                let _ = write!(line, "{} | {} | ", cell(a, 3), cell(b, 3));
            }
            let _ = writeln!(m, "{}", line.trim_end());
        }
        let _ = writeln!(m);

        let _ = writeln!(m, "## Noise floor and mechanism — case `{cl}`\n");
        let _ = writeln!(
            m,
            "Analytic floor of a stationary vehicle (`reduce::noise_floor`: depth {} mm, gravimeter {} mGal, PHINS rates {} °/s with the lever arm, {} Hz, 3-point stencil, zero-phase 5th-order Butterworth): **{floor3:.4} mGal** (paper's constant depth: {}).\n",
            short(sn.depth_sigma * 1e3),
            short(sn.gravimeter_sigma / MGAL),
            short(sn.rate_sigma.to_degrees()),
            short(sn.sample_rate),
            paper_cell(sc.paper.std_mgal.get("constant_depth").copied().unwrap_or(f64::NAN))
        );
        let _ = writeln!(
            m,
            "Excess = √(std² − floor²): the path-dependent part. In-band jerk = rms of the vehicle's z⃛ after the same low-pass; eq 8 makes a timing offset δ cost |δ|·jerk, so excess/jerk is the effective offset.\n"
        );
        let _ = writeln!(m, "| sampling | planner | std / floor | excess (mGal) | in-band jerk (m/s³) | excess/jerk (s) | setpoint jerk in band / all (m/s³) | commands saturated |\n|---|---|---|---|---|---|---|---|");
        for s in ctx.samplings {
            for p in ctx.planners {
                let g = Group::new(cl, s, p, true);
                let st = summary.at(Table::Table2, &g, THREE, Metric::StdMgal);
                let mech = |metric| summary.at(Table::Mechanism, &g, None, metric);
                let j = mech(Metric::InbandJerkRms);
                let sat = mech(Metric::SaturatedCommands);
                let sp_in = mech(Metric::SetpointInbandJerkRms);
                let sp_all = mech(Metric::SetpointJerkRms);
                if let (Some(st), Some(j)) = (st, j) {
                    let excess = (st.value.powi(2) - floor3.powi(2)).max(0.0).sqrt();
                    let _ = writeln!(
                        m,
                        "| {s} | {p} | {:.3} | {excess:.3} | {:.3e} | {:.3} | {:.2e} / {:.2e} | {:.0} |",
                        st.value / floor3,
                        j.value,
                        excess * MGAL / j.value.max(1e-300),
                        sp_in.map_or(f64::NAN, |r| r.value),
                        sp_all.map_or(f64::NAN, |r| r.value),
                        sat.map_or(0.0, |r| r.value)
                    );
                }
            }
        }
        let _ = writeln!(m);

        let _ = writeln!(m, "## Altitudes — case `{cl}` (estimator on)\n");
        let _ = writeln!(
            m,
            "Envelope [{}, {}] m, safety floor {} m. Minimum = lowest true altitude over the whole run (all seeds).\n",
            sv.altitude_min, sv.altitude_max, sv.altitude_min_safe
        );
        let _ = writeln!(m, "| sampling | planner | minimum altitude (m) | mean altitude in window (m) | runs below the safety floor | runs below the seafloor |\n|---|---|---|---|---|---|");
        for s in ctx.samplings {
            for p in ctx.planners {
                let g = Group::new(cl, s, p, true);
                let alt = |metric| summary.at(Table::Altitude, &g, None, metric);
                let lo = alt(Metric::MinAltitudeOverSeedsM);
                let mean = alt(Metric::MeanAltitudeM);
                let below = alt(Metric::RunsBelowSafetyFloor);
                let under = alt(Metric::RunsBelowSeafloor);
                if let Some(lo) = lo {
                    let count = |r: Option<&Row>| {
                        r.map_or("—".to_string(), |r| format!("{:.0} of {}", r.value, r.n))
                    };
                    let _ = writeln!(
                        m,
                        "| {s} | {p} | {:.2} | {} | {} | {} |",
                        lo.value,
                        cell(mean, 1),
                        count(below),
                        count(under)
                    );
                }
            }
        }
        let _ = writeln!(m);
        pareto_table(&mut m, ctx, summary, cl);
        let _ = ci;
    }
    if !figures.is_empty() {
        let _ = writeln!(m, "## Figures\n");
        for f in figures {
            if let Some(name) = f.file_name() {
                let name = name.to_string_lossy();
                let _ = writeln!(m, "![{name}]({name})\n");
            }
        }
    }
    let total: f64 = results.iter().map(|r| r.elapsed_s).sum();
    let _ = writeln!(
        m,
        "---\nRuns: {} (mean {:.2} s each, CPU time summed over threads {:.1} s). `summary.csv` has every number above (long format: table, case, sampling, planner, estimator, stencil, metric, n, value, ci_low, ci_high, paper).",
        results.len(),
        total / results.len().max(1) as f64,
        total
    );
    Ok(m)
}

fn pareto_table(m: &mut String, ctx: &Context<'_>, summary: &Summary, cl: &str) {
    let (pr, planners) = summary.pareto(cl);
    if pr.is_empty() {
        return;
    }
    let sv = &ctx.sv.scenario.survey;
    let _ = writeln!(m, "## Pareto — case `{cl}`\n");
    let _ = writeln!(
        m,
        "The optimal planner's trade-off as its λ (`planner.jerk_weight`, weight on the in-band \
         jerk energy against mean altitude) is swept over the same seeds, beside every planner at \
         its default (`{}`, estimator on, 3-point stencil). Std = std(recovered − true) over the \
         window, raw and compensated with the `{PARETO_RESPONSE}` response (one delay per gravimeter from its calibration line); \
         mean altitude over the window; true mean = mean true anomaly at the gravimeter over the \
         window (the signal a planner buys by flying low). Further left is less noise; a lower \
         altitude and a larger |true mean| are more signal; figure `pareto.png`. Safety floor {} m.\n",
        ctx.headline, sv.altitude_min_safe
    );
    let _ = writeln!(
        m,
        "| planner / λ | std raw (mGal) | std `{PARETO_RESPONSE}` (mGal) | mean altitude (m) | true mean (mGal) | minimum altitude (m) | runs below the safety floor | runs below the seafloor |\n|---|---|---|---|---|---|---|---|"
    );
    for planner in &planners {
        let f = |metric: Metric| pareto_value(&pr, planner, metric);
        let count =
            |r: Option<&Row>| r.map_or("—".to_string(), |r| format!("{:.0} of {}", r.value, r.n));
        let name = match f(Metric::JerkWeight) {
            Some(l) => format!("{PARETO_PLANNER}, λ = {:e}", l.value),
            None => planner.to_string(),
        };
        let _ = writeln!(
            m,
            "| {name} | {} | {} | {} | {} | {} | {} | {} |",
            cell(f(Metric::StdMgal).as_ref(), 3),
            cell(f(Metric::StdCompensatedMgal).as_ref(), 3),
            cell(f(Metric::MeanAltitudeM).as_ref(), 1),
            cell(f(Metric::MeanTrueMgal).as_ref(), 3),
            f(Metric::MinAltitudeOverSeedsM)
                .map_or("—".to_string(), |r| format!("{:.2}", r.value)),
            count(f(Metric::RunsBelowSafetyFloor).as_ref()),
            count(f(Metric::RunsBelowSeafloor).as_ref()),
        );
    }
    let _ = writeln!(m);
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

/// `v` to 6 significant digits, shortest form (a sensor σ in the summary's prose).
fn short(v: f64) -> String {
    let text = format!("{v:.5e}");
    text.parse::<f64>().map_or(text, |r| format!("{r}"))
}

fn response_tables(m: &mut String, ctx: &Context<'_>, summary: &Summary, cl: &str, floor3: f64) {
    let models = summary.responses();
    if models.is_empty() {
        return;
    }
    let cal_seed = super::runner::CALIBRATION_SEED;
    let _ = writeln!(
        m,
        "## Gravimeter response estimated from the data — case `{cl}`\n\n\
         Std of recovered − true (mGal), 3-point stencil, estimator on: raw (`none`) and with the \
         response estimated from the run's own data (no truth) and applied to the VIGA \
         (docs/post-processing.md); `cal:delay` is one delay per gravimeter, estimated once on a \
         calibration line (constant altitude, estimator on, seed {cal_seed}) and applied to every run. \
         The noise floor is {floor3:.4} mGal.\n"
    );
    let mut head = "| sampling | response | ".to_string();
    let mut sep = "|---|---|".to_string();
    for p in ctx.planners {
        let _ = write!(head, "{p} | ");
        sep.push_str("---|");
    }
    let _ = writeln!(m, "{}\n{sep}", head.trim_end());
    for s in ctx.samplings {
        let on = |p: &str| Group::new(cl, s, p, true);
        let mut line = format!("| {s} | none | ");
        for p in ctx.planners {
            let r = summary.at(Table::Table2, &on(p), THREE, Metric::StdMgal);
            let _ = write!(line, "{} | ", cell(r, 3));
        }
        let _ = writeln!(m, "{}", line.trim_end());
        for model in &models {
            let table = Table::Response(*model);
            let mut line = format!("| {s} | {model} | ");
            for p in ctx.planners {
                let r = summary.at(table, &on(p), THREE, Metric::StdMgal);
                let _ = write!(line, "{} | ", cell(r, 3));
            }
            let _ = writeln!(m, "{}", line.trim_end());
        }
    }
    let _ = writeln!(m);
    let dt = 1.0 / ctx.sensors.sample_rate;
    let lag = ctx.sensors.gravimeter_lag;
    let _ = writeln!(
        m,
        "Estimated delay δ̂ (ms, positive = the gravimeter reads late; mean over seeds [95 % interval], \
         min … max over seeds, mean half width of the per-run interval from the criterion's curvature and the in-band residual) against the \
         sampling mode's documented delay (docs/sensor-suite.md, staircase column; \
         `first_order_lag`: T/2 + T/(e^(T/τ_L) − 1) with τ_L = {lag} s). \
         For `lag` the delay beside the lag and the time constant τ̂ (s).\n"
    );
    let _ = writeln!(
        m,
        "| sampling | documented (ms) | response | planner | δ̂ (ms) | min … max | per-run ± (ms) | τ̂ (s) | poorly determined runs |\n|---|---|---|---|---|---|---|---|---|"
    );
    for s in ctx.samplings {
        let doc = documented_delay(s, dt, lag) * 1e3;
        for model in &models {
            let table = Table::Response(*model);
            for p in ctx.planners {
                let g = Group::new(cl, s, p, true);
                let f = |metric| summary.at(table, &g, THREE, metric);
                let Some(d) = f(Metric::DelayMs) else {
                    continue;
                };
                let lo = f(Metric::DelayMsMin).map_or(f64::NAN, |r| r.value);
                let hi = f(Metric::DelayMsMax).map_or(f64::NAN, |r| r.value);
                let hw = f(Metric::DelayHalfWidthMs).map_or(f64::NAN, |r| r.value);
                let tau = f(Metric::TimeConstantS);
                let failed = f(Metric::FailedRuns).map_or(0.0, |r| r.value);
                let poor = f(Metric::PoorlyDeterminedRuns).map_or("—".to_string(), |r| {
                    if failed > 0.0 {
                        format!("{:.0} of {} ({failed:.0} failed)", r.value, r.n)
                    } else {
                        format!("{:.0} of {}", r.value, r.n)
                    }
                });
                let _ = writeln!(
                    m,
                    "| {s} | {doc:.1} | {model} | {p} | {} | {lo:.2} … {hi:.2} | {hw:.2} | {} | {poor} |",
                    cell(Some(d), 2),
                    tau.map_or("—".to_string(), |t| cell(Some(t), 4)),
                );
            }
        }
    }
    let _ = writeln!(m);
}
