//! Scale-out of `drape survey` (docs/scale-out.md): plan, task, merge.
//!
//! * `drape survey … --plan tasks.jsonl` writes every run of the survey as one self-contained
//!   [`Task`] line, from the same [`report::plan`] the local survey runs; nothing is run.
//! * `drape task tasks.jsonl --index i..j -o part/` runs those tasks and writes each run's
//!   [`RunResult`] to `part/<task id>.json` (staged and renamed, so a retried or duplicated
//!   task only rewrites the same bytes).
//! * `drape survey … --merge part/ [--plan tasks.jsonl] -o DIR` aggregates the per-run files
//!   through the same [`report::write_outputs`] as a local survey, so `summary.csv` is byte
//!   for byte the local one.
//!
//! A task line is plain JSON (serde_json, reals as shortest round-trip decimals, read back
//! exactly with `float_roundtrip`). A per-run file is JSON5 (json5 crate): the results hold
//! `NaN` (e.g. a response that could not be estimated), which plain JSON cannot; json5 writes
//! reals as Rust's round-trip decimal and reads them back exactly.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::report::{self, SurveyOptions, SurveyPlan};
use super::runner::{RunResult, RunSpec, Survey};
use super::study::{self, StudyOptions, StudyPlan};
use super::SurveyError;
use crate::reduce::ResponseModel;

/// The format of a task line and of a per-run file; bumped when either changes shape.
pub const FORMAT: u32 = 2;
/// The drape version that plans and runs tasks (a task from another version is refused).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// Per-run files larger than this are refused by the merge (one with its series kept is 5.7 MB on the default track).
pub const MAX_RUN_FILE: u64 = 256 << 20;
/// Task files larger than this are refused (the default 360-run plan is 277 kB).
pub const MAX_TASK_FILE: u64 = 1 << 30;

/// One run of a survey, self-contained: with the same drape version and FMUs, any machine
/// reproduces the run bit for bit from this line alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub format: u32,
    pub drape_version: String,
    /// Unique within its plan, stable for the same arguments: the per-run file's name.
    pub id: String,
    /// Position in the plan (0-based), what `drape task --index` selects.
    pub index: usize,
    /// [`RunSpec::label`], for messages.
    pub label: String,
    pub scenario: String,
    /// The track-length override of the survey, if any (m).
    pub track_length: Option<f64>,
    /// The system file as planned (`drape task --system` replaces it on a worker).
    pub system: PathBuf,
    /// Gravimeter responses estimated besides the raw reduction ([`ResponseModel::label`]).
    pub responses: Vec<String>,
    /// GUID of each component's FMU (component name → GUID) when planned.
    pub fmus: BTreeMap<String, String>,
    /// The `cal:delay` calibration of this run's gravimeter [value, low, high] (s), flown
    /// once by the planning process so that no worker flies the calibration line again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<[f64; 3]>,
    /// Everything else of the run: case, planner, estimator, sampling, seed, seafloor, the
    /// extra overrides (`--set`), whether its series is kept for the figures.
    pub spec: RunSpec,
}

/// What `drape task` writes for one task: the task and its result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    pub format: u32,
    pub drape_version: String,
    pub task: Task,
    pub result: RunResult,
}

/// Everything that can go wrong in plan, task and merge.
#[derive(Debug, thiserror::Error)]
pub enum ScaleoutError {
    #[error(transparent)]
    Survey(#[from] SurveyError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Output(#[from] drape_engine::output::OutputError),
    #[error("{} line {line}: not a drape task: {message}", path.display())]
    BadTask {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{}: {count} tasks, none selected by --index {index} (indices 0..{count})", path.display())]
    BadIndex {
        path: PathBuf,
        index: String,
        count: usize,
    },
    #[error("--index `{0}`: expected i, i..j (j excluded) or i..=j")]
    IndexSyntax(String),
    #[error("task {id}: planned by drape {planned} (task format {format}), this is drape {VERSION} (format {FORMAT}); plan it again with this drape")]
    Version {
        id: String,
        planned: String,
        format: u32,
    },
    #[error("task {id}: component `{component}` was planned with FMU GUID {planned}, but {} has GUID {found}", path.display())]
    Guid {
        id: String,
        component: String,
        planned: String,
        found: String,
        path: PathBuf,
    },
    #[error("task {id}: component `{component}` was planned, the system has no such component")]
    MissingComponent { id: String, component: String },
    #[error("{}: corrupt per-run file: {message}", path.display())]
    CorruptRun { path: PathBuf, message: String },
    #[error("{}: per-run file of another run: {message}", path.display())]
    ForeignRun { path: PathBuf, message: String },
    #[error("the plan {} does not match these survey arguments: {message}", path.display())]
    PlanMismatch { path: PathBuf, message: String },
    #[error("{missing} of {total} runs have no result in {}: {names}; run them (drape task … --index I) or merge with --partial", dir.display())]
    Missing {
        missing: usize,
        total: usize,
        dir: PathBuf,
        names: String,
    },
    #[error("{failed} of {total} tasks failed (the others were written); first: {first}")]
    Failed {
        failed: usize,
        total: usize,
        first: Box<SurveyError>,
    },
}

/// Name usable as a file stem: ASCII letters and digits kept, everything else `_`.
fn file_stem(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// Component name → GUID of the loaded system's FMUs.
pub fn fmu_guids(sv: &Survey) -> BTreeMap<String, String> {
    sv.system
        .components
        .iter()
        .map(|c| (c.name.clone(), c.fmu.info().guid.clone()))
        .collect()
}

/// The tasks of a survey plan, in the plan's order.
pub fn tasks(opt: &SurveyOptions, sv: &Survey, plan: &SurveyPlan) -> Vec<Task> {
    make_tasks(
        &opt.scenario,
        opt.track_length,
        &opt.system,
        sv,
        &plan.specs,
    )
}

/// The tasks of `specs` (a survey's or a study's runs), in order.
pub fn make_tasks(
    scenario: &str,
    track_length: Option<f64>,
    system: &Path,
    sv: &Survey,
    specs: &[RunSpec],
) -> Vec<Task> {
    let fmus = fmu_guids(sv);
    let responses: Vec<String> = sv.responses.iter().map(|r| r.label()).collect();
    let calibrated = sv.responses.contains(&ResponseModel::CalibratedDelay);
    specs
        .iter()
        .enumerate()
        .map(|(index, spec)| {
            let label = spec.label();
            Task {
                format: FORMAT,
                drape_version: VERSION.to_string(),
                id: format!("{index:05}-{}", file_stem(&label)),
                index,
                label,
                scenario: scenario.to_string(),
                track_length,
                system: system.to_path_buf(),
                responses: responses.clone(),
                fmus: fmus.clone(),
                // A failed calibration is left to the worker, which records why.
                calibration: calibrated.then(|| sv.calibrated_delay(spec).ok()).flatten(),
                spec: spec.clone(),
            }
        })
        .collect()
}

/// One line per task.
pub fn to_lines(tasks: &[Task]) -> Result<String, ScaleoutError> {
    let mut out = String::new();
    for t in tasks {
        let line = serde_json::to_string(t).map_err(|e| ScaleoutError::BadTask {
            path: PathBuf::from(&t.id),
            line: t.index + 1,
            message: e.to_string(),
        })?;
        out.push_str(&line);
        out.push('\n');
    }
    Ok(out)
}

/// Read tasks from a file, or from stdin for `-`. Blank lines are skipped.
pub fn read_tasks(path: &Path) -> Result<Vec<Task>, ScaleoutError> {
    let text = if path == Path::new("-") {
        let mut s = String::new();
        std::io::stdin()
            .take(MAX_TASK_FILE)
            .read_to_string(&mut s)
            .map_err(|source| ScaleoutError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        s
    } else {
        let bytes = drape_engine::output::read_bounded(path, MAX_TASK_FILE, "a task file")?;
        String::from_utf8(bytes).map_err(|e| ScaleoutError::BadTask {
            path: path.to_path_buf(),
            line: 0,
            message: e.to_string(),
        })?
    };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let t: Task = serde_json::from_str(line).map_err(|e| ScaleoutError::BadTask {
            path: path.to_path_buf(),
            line: i + 1,
            message: e.to_string(),
        })?;
        out.push(t);
    }
    Ok(out)
}

/// Parse `--index`: `i`, `i..j` (j excluded) or `i..=j`, as a half-open range.
pub fn parse_index(s: &str) -> Result<std::ops::Range<usize>, ScaleoutError> {
    let bad = || ScaleoutError::IndexSyntax(s.to_string());
    let num = |t: &str| t.trim().parse::<usize>().map_err(|_| bad());
    if let Some((a, b)) = s.split_once("..=") {
        let (a, b) = (num(a)?, num(b)?);
        return (a <= b).then(|| a..b + 1).ok_or_else(bad);
    }
    if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (num(a)?, num(b)?);
        return (a < b).then_some(a..b).ok_or_else(bad);
    }
    let a = num(s)?;
    Ok(a..a + 1)
}

/// Refuse a task of another drape version or task format.
pub fn check_version(t: &Task) -> Result<(), ScaleoutError> {
    if t.drape_version != VERSION || t.format != FORMAT {
        return Err(ScaleoutError::Version {
            id: t.id.clone(),
            planned: t.drape_version.clone(),
            format: t.format,
        });
    }
    Ok(())
}

/// Refuse a task whose FMU GUIDs differ from those of the loaded system.
pub fn check_fmus(t: &Task, sv: &Survey) -> Result<(), ScaleoutError> {
    for (component, planned) in &t.fmus {
        let c = sv
            .system
            .components
            .iter()
            .find(|c| &c.name == component)
            .ok_or_else(|| ScaleoutError::MissingComponent {
                id: t.id.clone(),
                component: component.clone(),
            })?;
        let found = &c.fmu.info().guid;
        if found != planned {
            return Err(ScaleoutError::Guid {
                id: t.id.clone(),
                component: component.clone(),
                planned: planned.clone(),
                found: found.clone(),
                path: c.fmu.path().to_path_buf(),
            });
        }
    }
    Ok(())
}

/// Where `drape task` writes a task's result.
pub fn run_file_path(dir: &Path, t: &Task) -> PathBuf {
    dir.join(format!("{}.json", t.id))
}

/// Options of [`run_tasks`].
#[derive(Clone, Debug)]
pub struct TaskOptions {
    /// Replaces the task's system file.
    pub system: Option<PathBuf>,
    pub load: drape_engine::LoadOptions,
    pub out_dir: PathBuf,
    /// Also write every run's recording as CSV here.
    pub dump_runs: Option<PathBuf>,
    pub progress: bool,
    pub interrupt: Option<drape_engine::output::Interrupt>,
}

/// What loads a [`Survey`]: tasks that agree on it share one.
type LoadKey = (String, Option<u64>, PathBuf, Vec<String>);

/// Surveys loaded by [`run_tasks_cached`], by what loaded them: `drape task --serve` keeps
/// them across batches, so a batch pays no FMU unpacking, hashing or loading.
#[derive(Default)]
pub struct SurveyCache(Vec<(LoadKey, Survey)>);

fn load_key(t: &Task) -> LoadKey {
    (
        t.scenario.clone(),
        t.track_length.map(f64::to_bits),
        t.system.clone(),
        t.responses.clone(),
    )
}

/// Run `tasks` (in parallel on the rayon pool) and write each result; returns the files written.
/// Every task is checked (version, FMU GUIDs) before any runs.
pub fn run_tasks(tasks: &[Task], opt: &TaskOptions) -> Result<Vec<PathBuf>, ScaleoutError> {
    run_tasks_cached(tasks, opt, &mut SurveyCache::default())
}

/// [`run_tasks`], loading each survey only if `cache` does not hold it yet.
pub fn run_tasks_cached(
    tasks: &[Task],
    opt: &TaskOptions,
    cache: &mut SurveyCache,
) -> Result<Vec<PathBuf>, ScaleoutError> {
    for t in tasks {
        check_version(t)?;
    }
    report::create_dir(&opt.out_dir)?;
    let mut groups: Vec<(_, Vec<&Task>)> = Vec::new();
    for t in tasks {
        let k = load_key(t);
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, v)) => v.push(t),
            None => groups.push((k, vec![t])),
        }
    }
    let mut written = Vec::new();
    let mut failures = Vec::new();
    for (key, group) in groups {
        let first = group[0];
        let slot = match cache.0.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let system = opt.system.clone().unwrap_or_else(|| first.system.clone());
                let sv = report::prepare(&first.scenario, first.track_length, &system, &opt.load)?;
                cache.0.push((key, sv));
                cache.0.len() - 1
            }
        };
        let sv = &mut cache.0[slot].1;
        sv.responses = first
            .responses
            .iter()
            .map(|r| r.parse::<ResponseModel>())
            .collect::<Result<_, _>>()
            .map_err(|e| ScaleoutError::BadTask {
                path: PathBuf::from(&first.id),
                line: first.index + 1,
                message: e.to_string(),
            })?;
        if let Some(d) = &opt.dump_runs {
            report::create_dir(d)?;
            sv.dump_dir = Some(d.clone());
        }
        sv.interrupt = opt.interrupt.clone();
        let sv = &*sv;
        for t in &group {
            check_fmus(t, sv)?;
            if let Some(d) = t.calibration {
                sv.preset_calibration(&t.spec, d);
            }
        }
        let specs: Vec<RunSpec> = group.iter().map(|t| t.spec.clone()).collect();
        let bar = report::progress_bar(specs.len() as u64, opt.progress, "drape task");
        let results = sv.run_all(&specs, &|| bar.inc(1));
        bar.finish_and_clear();
        for (t, r) in group.iter().zip(results) {
            match r {
                Ok(result) => {
                    let file = RunFile {
                        format: FORMAT,
                        drape_version: VERSION.to_string(),
                        task: (*t).clone(),
                        result,
                    };
                    let path = run_file_path(&opt.out_dir, t);
                    let text = json5::to_string(&file).map_err(|e| ScaleoutError::CorruptRun {
                        path: path.clone(),
                        message: e.to_string(),
                    })?;
                    drape_engine::output::write_atomic(&path, text.as_bytes())?;
                    written.push(path);
                }
                Err(e) => failures.push(e),
            }
        }
    }
    if failures
        .iter()
        .any(|e| matches!(e, SurveyError::RunInterrupted { .. }))
    {
        let completed = written.len();
        let total = tasks.len();
        let (mut stopped, mut not_started, mut signal) = (0, 0, "a signal");
        for e in &failures {
            if let SurveyError::RunInterrupted {
                signal: s, started, ..
            } = e
            {
                signal = s;
                if *started {
                    stopped += 1;
                } else {
                    not_started += 1;
                }
            }
        }
        return Err(SurveyError::Interrupted {
            signal,
            completed,
            stopped,
            not_started,
            total,
        }
        .into());
    }
    let failed = failures.len();
    if let Some(first) = failures.into_iter().next() {
        return Err(ScaleoutError::Failed {
            failed,
            total: tasks.len(),
            first: Box::new(first),
        });
    }
    Ok(written)
}

/// `drape survey … --plan FILE`: write the survey's tasks; returns how many.
pub fn write_plan(opt: &SurveyOptions, path: &Path) -> Result<usize, ScaleoutError> {
    let (sv, plan) = report::plan(opt)?;
    let tasks = tasks(opt, &sv, &plan);
    drape_engine::output::write_atomic(path, to_lines(&tasks)?.as_bytes())?;
    Ok(tasks.len())
}

/// Read and check the per-run file of `t` in `dir`: `None` if it does not exist.
fn read_run(dir: &Path, t: &Task) -> Result<Option<RunResult>, ScaleoutError> {
    let path = run_file_path(dir, t);
    if !path.exists() {
        return Ok(None);
    }
    let bytes = drape_engine::output::read_bounded(&path, MAX_RUN_FILE, "a per-run file")?;
    let corrupt = |message: String| ScaleoutError::CorruptRun {
        path: path.clone(),
        message,
    };
    let text = String::from_utf8(bytes).map_err(|e| corrupt(e.to_string()))?;
    let f: RunFile = json5::from_str(&text).map_err(|e| corrupt(e.to_string()))?;
    let foreign = |message: String| ScaleoutError::ForeignRun {
        path: path.clone(),
        message,
    };
    if f.drape_version != VERSION || f.format != FORMAT {
        return Err(foreign(format!(
            "written by drape {} (format {}), this is drape {VERSION} (format {FORMAT})",
            f.drape_version, f.format
        )));
    }
    if f.task.spec != t.spec || f.result.spec != t.spec {
        return Err(foreign(format!(
            "it holds `{}`, the plan's task {} is `{}`",
            f.result.spec.label(),
            t.id,
            t.label
        )));
    }
    if f.task.fmus != t.fmus {
        return Err(foreign(format!(
            "it was run with other FMUs than planned ({:?}, planned {:?})",
            f.task.fmus, t.fmus
        )));
    }
    Ok(Some(f.result))
}

/// Compare a plan read from a file with the tasks of these arguments.
fn check_plan(path: &Path, planned: &[Task], now: &[Task]) -> Result<(), ScaleoutError> {
    let mismatch = |message: String| ScaleoutError::PlanMismatch {
        path: path.to_path_buf(),
        message,
    };
    if planned.len() != now.len() {
        return Err(mismatch(format!(
            "{} tasks planned, these arguments make {}",
            planned.len(),
            now.len()
        )));
    }
    for (p, n) in planned.iter().zip(now) {
        check_version(p)?;
        // The system path may differ between machines; everything else must agree.
        let same = Task {
            system: n.system.clone(),
            ..p.clone()
        };
        if p.fmus != n.fmus {
            return Err(mismatch(format!(
                "task {} was planned with FMU GUIDs {:?}, the FMUs loaded here have {:?}",
                p.id, p.fmus, n.fmus
            )));
        }
        if p.spec.extra != n.spec.extra {
            // --set, --set-file and the Pareto sweep's λ (`--pareto-lambdas`) all land here.
            return Err(mismatch(format!(
                "task {} (`{}`) was planned with the overrides {:?}, these arguments make {:?}",
                p.id, p.label, p.spec.extra, n.spec.extra
            )));
        }
        if &same != n {
            return Err(mismatch(format!(
                "task {} is `{}` in the plan, these arguments make {} `{}`",
                p.id, p.label, n.id, n.label
            )));
        }
    }
    Ok(())
}

/// What [`merge`] found.
#[derive(Debug)]
pub struct Merged {
    pub output: report::SurveyOutput,
    /// Tasks without a result (only with `partial`).
    pub missing: Vec<Task>,
}

/// `drape survey … --merge DIR [--plan FILE] [--partial]`: aggregate per-run files into the
/// same outputs as a local survey with these options.
pub fn merge(
    opt: &SurveyOptions,
    dir: &Path,
    plan_file: Option<&Path>,
    partial: bool,
) -> Result<Merged, ScaleoutError> {
    let started = Instant::now();
    let (sv, plan) = report::plan(opt)?;
    let planned = read_plan(&sv, plan_file)?;
    let tasks = tasks(opt, &sv, &plan);
    let (results, missing, notes) = gather(&tasks, dir, planned, partial)?;
    let output = report::write_outputs(opt, &sv, &plan, results, started, &notes)?;
    Ok(Merged { output, missing })
}

/// The plan file's tasks, if one was given; their calibrations are preset in `sv`, so the
/// merge does not fly the calibration lines again (the planning process flew them). Version,
/// GUIDs and arguments are [`check_plan`]'s, as before.
fn read_plan<'a>(
    sv: &Survey,
    plan_file: Option<&'a Path>,
) -> Result<Option<(&'a Path, Vec<Task>)>, ScaleoutError> {
    let Some(p) = plan_file else {
        return Ok(None);
    };
    let planned = read_tasks(p)?;
    for t in &planned {
        if let Some(d) = t.calibration {
            sv.preset_calibration(&t.spec, d);
        }
    }
    Ok(Some((p, planned)))
}

/// What [`gather`] returns: the results, the tasks without a file, the notes for the summary.
type Gathered = (Vec<RunResult>, Vec<Task>, Vec<String>);

/// The results of `tasks` from their per-run files in `dir`, checked against the plan file;
/// also the tasks without a file (only with `partial`) and the notes for the summary.
fn gather(
    tasks: &[Task],
    dir: &Path,
    planned: Option<(&Path, Vec<Task>)>,
    partial: bool,
) -> Result<Gathered, ScaleoutError> {
    if let Some((p, planned)) = planned {
        check_plan(p, &planned, tasks)?;
    }
    if !dir.is_dir() {
        return Err(ScaleoutError::Io {
            path: dir.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such directory"),
        });
    }
    // Parsing is most of a merge's reading (JSON5, for the NaNs): the files are read on the
    // rayon pool, then taken in the plan's order, so the first bad file named is the plan's
    // first.
    let read: Vec<_> = {
        use rayon::prelude::*;
        tasks.par_iter().map(|t| read_run(dir, t)).collect()
    };
    let mut results = Vec::with_capacity(tasks.len());
    let mut missing = Vec::new();
    for (t, r) in tasks.iter().zip(read) {
        match r? {
            Some(r) => results.push(r),
            None => missing.push(t.clone()),
        }
    }
    let names = |m: &[Task]| {
        const SHOWN: usize = 20;
        let mut s: Vec<String> = m
            .iter()
            .take(SHOWN)
            .map(|t| format!("{} (index {})", t.id, t.index))
            .collect();
        if m.len() > SHOWN {
            s.push(format!("and {} more", m.len() - SHOWN));
        }
        s.join(", ")
    };
    let mut notes = Vec::new();
    if !missing.is_empty() {
        if !partial {
            return Err(ScaleoutError::Missing {
                missing: missing.len(),
                total: tasks.len(),
                dir: dir.to_path_buf(),
                names: names(&missing),
            });
        }
        notes.push(format!(
            "partial merge (--partial): {} of {} runs are missing and left out of every statistic: {}",
            missing.len(),
            tasks.len(),
            names(&missing)
        ));
    }
    notes.push(format!(
        "merged from {} per-run files in {} (drape task); the time and thread count above are the merge's",
        results.len(),
        dir.display()
    ));
    Ok((results, missing, notes))
}

/// The tasks of a study plan, in the plan's order.
pub fn study_tasks(opt: &StudyOptions, sv: &Survey, plan: &StudyPlan) -> Vec<Task> {
    make_tasks(
        &opt.scenario,
        opt.track_length,
        &opt.system,
        sv,
        &plan.specs(),
    )
}

/// `drape study … --plan FILE`: write the study's tasks; returns how many.
pub fn write_study_plan(opt: &StudyOptions, path: &Path) -> Result<usize, ScaleoutError> {
    let (sv, plan) = study::plan(opt)?;
    let tasks = study_tasks(opt, &sv, &plan);
    drape_engine::output::write_atomic(path, to_lines(&tasks)?.as_bytes())?;
    Ok(tasks.len())
}

/// `drape study … --merge DIR [--plan FILE] [--partial]`: the same outputs as a local study.
pub fn merge_study(
    opt: &StudyOptions,
    dir: &Path,
    plan_file: Option<&Path>,
    partial: bool,
) -> Result<(Vec<study::StudyRow>, Vec<Task>), ScaleoutError> {
    let started = Instant::now();
    let (sv, plan) = study::plan(opt)?;
    let planned = read_plan(&sv, plan_file)?;
    let tasks = study_tasks(opt, &sv, &plan);
    let (results, missing, notes) = gather(&tasks, dir, planned, partial)?;
    let rows = study::write_outputs(opt, &sv, &plan, results, started, &notes)?;
    Ok((rows, missing))
}

/// `drape task`.
#[derive(clap::Args, Debug, Clone)]
pub struct TaskArgs {
    /// Task file from `drape survey … --plan`, or `-` for stdin.
    pub tasks: PathBuf,
    /// Tasks to run: i, i..j (j excluded) or i..=j, 0-based (default: all). With --chunk K,
    /// the chunk numbers instead (chunk c is tasks c·K .. c·K+K).
    #[arg(long)]
    pub index: Option<String>,
    /// Chunk size for --index (e.g. a Slurm array index per chunk of K runs).
    #[arg(long)]
    pub chunk: Option<usize>,
    /// Directory of the per-run files (`<task id>.json`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// System file (default: the one in each task).
    #[arg(long)]
    pub system: Option<PathBuf>,
    /// Extra directories to look for FMUs in.
    #[arg(long = "fmu-dir")]
    pub fmu_dirs: Vec<PathBuf>,
    /// Also write every run's recording as CSV into this directory.
    #[arg(long)]
    pub dump_runs: Option<PathBuf>,
    /// Runs in parallel (default: the rayon default, one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    /// Stay up for many batches (with `-`): a blank line on stdin ends a batch, which runs
    /// and is answered by one JSON line on stdout, `{"files":[names]}` or `{"error":text}`;
    /// the end of stdin ends drape. The FMUs are loaded once, not per batch.
    #[arg(long, conflicts_with_all = ["index", "chunk"])]
    pub serve: bool,
}

/// The answer to one batch of `drape task --serve`.
#[derive(Serialize)]
#[serde(rename_all = "lowercase")]
enum ServeReply {
    /// The per-run files written, by name, in the batch's order.
    Files(Vec<String>),
    Error(String),
}

/// Parse one batch of task lines (`line0` is the 1-based line number of its first line).
fn parse_batch(lines: &[String], line0: usize) -> Result<Vec<Task>, ScaleoutError> {
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| ScaleoutError::BadTask {
                path: PathBuf::from("-"),
                line: line0 + i,
                message: e.to_string(),
            })
        })
        .collect()
}

/// `drape task - --serve`: run batches from stdin until it ends, the surveys loaded once.
fn serve(opt: &TaskOptions) -> Result<(), ScaleoutError> {
    use std::io::{BufRead, Write};
    let io = |source| ScaleoutError::Io {
        path: PathBuf::from("-"),
        source,
    };
    let mut cache = SurveyCache::default();
    let (stdin, stdout) = (std::io::stdin(), std::io::stdout());
    let mut batch: Vec<String> = Vec::new();
    let mut line0 = 1;
    let mut lines = stdin.lock().lines();
    loop {
        let line = lines.next().transpose().map_err(io)?;
        match &line {
            Some(l) if !l.trim().is_empty() => {
                batch.push(l.clone());
                continue;
            }
            _ if batch.is_empty() => {}
            _ => {
                let done = parse_batch(&batch, line0)
                    .and_then(|tasks| run_tasks_cached(&tasks, opt, &mut cache));
                let reply = match done {
                    Ok(files) => ServeReply::Files(
                        files
                            .iter()
                            .filter_map(|p| p.file_name())
                            .map(|n| n.to_string_lossy().into_owned())
                            .collect(),
                    ),
                    Err(e @ ScaleoutError::Survey(SurveyError::Interrupted { .. })) => {
                        return Err(e)
                    }
                    Err(e) => ServeReply::Error(e.to_string()),
                };
                let text = serde_json::to_string(&reply).map_err(|e| io(e.into()))?;
                let mut out = stdout.lock();
                writeln!(out, "{text}")
                    .and_then(|()| out.flush())
                    .map_err(io)?;
            }
        }
        line0 += batch.len() + 1;
        batch.clear();
        if line.is_none() {
            return Ok(());
        }
    }
}

/// Select the tasks of `--index`/`--chunk`.
pub fn select(
    all: Vec<Task>,
    path: &Path,
    index: Option<&str>,
    chunk: Option<usize>,
) -> Result<Vec<Task>, ScaleoutError> {
    let Some(index) = index else {
        return Ok(all);
    };
    let mut r = parse_index(index)?;
    if let Some(k) = chunk {
        if k == 0 {
            return Err(ScaleoutError::IndexSyntax(format!(
                "{index} with --chunk 0"
            )));
        }
        r = r.start.saturating_mul(k)..r.end.saturating_mul(k).min(all.len());
    }
    if r.start >= all.len() {
        return Err(ScaleoutError::BadIndex {
            path: path.to_path_buf(),
            index: index.to_string(),
            count: all.len(),
        });
    }
    let end = r.end.min(all.len());
    Ok(all.into_iter().skip(r.start).take(end - r.start).collect())
}

/// Handle `drape task`.
pub fn task_main(a: &TaskArgs) -> ExitCode {
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("drape task: error: {e}");
        ExitCode::from(1)
    };
    if let Some(n) = a.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            return fail(&e);
        }
    }
    if a.serve && a.tasks != Path::new("-") {
        return fail(&"--serve reads its tasks from stdin: give `-` as the task file");
    }
    let all = if a.serve {
        Ok(Vec::new())
    } else {
        read_tasks(&a.tasks)
    };
    let selected = match all.and_then(|all| select(all, &a.tasks, a.index.as_deref(), a.chunk)) {
        Ok(s) => s,
        Err(e) => return fail(&e),
    };
    let interrupt = match drape_engine::output::Interrupt::install() {
        Ok(i) => i,
        Err(e) => return fail(&format!("cannot install the signal handlers: {e}")),
    };
    let opt = TaskOptions {
        system: a.system.clone(),
        load: drape_engine::LoadOptions::from_env_with(&a.fmu_dirs),
        out_dir: a.output.clone(),
        dump_runs: a.dump_runs.clone(),
        progress: !a.quiet,
        interrupt: Some(interrupt),
    };
    if a.serve {
        return match serve(&opt) {
            Ok(()) => ExitCode::SUCCESS,
            Err(ScaleoutError::Survey(e @ SurveyError::Interrupted { .. })) => {
                eprintln!("drape task: {e}; the per-run files of completed runs are kept");
                ExitCode::from(3)
            }
            Err(e) => fail(&e),
        };
    }
    let started = Instant::now();
    match run_tasks(&selected, &opt) {
        Ok(written) => {
            eprintln!(
                "drape task: {} runs in {:.1} s -> {}",
                written.len(),
                started.elapsed().as_secs_f64(),
                a.output.display()
            );
            ExitCode::SUCCESS
        }
        Err(ScaleoutError::Survey(e @ SurveyError::Interrupted { .. })) => {
            eprintln!("drape task: {e}; the per-run files of completed runs are kept");
            ExitCode::from(3)
        }
        Err(e) => fail(&e),
    }
}

/// `drape survey … --plan FILE`.
pub fn plan_main(opt: &SurveyOptions, path: &Path) -> ExitCode {
    match write_plan(opt, path) {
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
pub fn merge_main(opt: &SurveyOptions, dir: &Path, plan: Option<&Path>, partial: bool) -> ExitCode {
    match merge(opt, dir, plan, partial) {
        Ok(m) => {
            if !m.missing.is_empty() {
                eprintln!(
                    "drape survey: warning: partial merge, {} runs missing (named in {})",
                    m.missing.len(),
                    m.output.summary_md.display()
                );
            }
            super::cli::survey_done(opt, Ok(m.output))
        }
        Err(ScaleoutError::Survey(e)) => super::cli::survey_done(opt, Err(e)),
        Err(e) => {
            eprintln!("drape survey: error: {e}");
            ExitCode::from(1)
        }
    }
}

/// `drape study … --plan FILE` and `drape study … --merge DIR [--plan FILE] [--partial]`.
pub fn study_main(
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
        (Some(dir), plan) => match merge_study(opt, dir, plan, partial) {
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
        (None, Some(path)) => match write_study_plan(opt, path) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_forms() {
        assert_eq!(parse_index("3").unwrap(), 3..4);
        assert_eq!(parse_index("2..5").unwrap(), 2..5);
        assert_eq!(parse_index("2..=5").unwrap(), 2..6);
        for bad in ["", "a", "5..2", "5..5", "-1", "1..=x", "3..=2"] {
            assert!(parse_index(bad).is_err(), "{bad}");
        }
    }
}
