//! Scale-out of `drape survey` (docs/scale-out.md): plan, task, merge.
//!
//! * `drape survey … --plan tasks.jsonl` writes every run of the survey as one self-contained
//!   [`Task`] line, from the same [`plan::plan`] the local survey runs; nothing is run.
//! * `drape task tasks.jsonl --index i..j -o part/` runs those tasks and writes each run's
//!   [`RunResult`] to `part/<task id>.json` (staged and renamed, so a retried or duplicated
//!   task only rewrites the same bytes).
//! * `drape survey … --merge part/ [--plan tasks.jsonl] -o DIR` aggregates the per-run files
//!   through the same [`report::write_outputs`] as a local survey, so `summary.csv` is byte
//!   for byte the local one.
//!
//! Every task carries its plan's identity ([`plan_identity`]: a SHA-256 of everything that
//! makes the plan's results), and so does every per-run file (its task is in it); a per-run
//! file ends with a checksum of its own content ([`seal`]). The merge recomputes the identity
//! from its own arguments and FMUs and refuses any file that differs, naming the field.
//!
//! A task line is plain JSON (serde_json, reals as shortest round-trip decimals, read back
//! exactly with `float_roundtrip`). A per-run file is JSON5 (json5 crate): the results hold
//! `NaN` (e.g. a response that could not be estimated), which plain JSON cannot; json5 writes
//! reals as Rust's round-trip decimal and reads them back exactly.

use std::collections::BTreeMap;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::batch::progress_bar;
use super::error::SurveyError;
use super::files::create_dir;
use super::finite;
use super::plan::{self, SurveyOptions, SurveyPlan};
use super::report::{self, SurveyOutput};
use super::runner::{RunResult, RunSpec, Survey};
use super::scenario::Scenario;
use super::study::{self, StudyOptions, StudyPlan};
use crate::reduce::ResponseModel;
use drape_engine::fmu::sha256_hex;

/// The format of a task line and of a per-run file; bumped when either changes shape.
pub const FORMAT: u32 = 3;
/// The drape version that plans and runs tasks (a task from another version is refused).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// Per-run files larger than this are refused by the merge (one with its series kept is 5.7 MB on the default track).
pub const MAX_RUN_FILE: u64 = 256 << 20;
/// Task files larger than this are refused (the default 360-run plan is 277 kB).
pub const MAX_TASK_FILE: u64 = 1 << 30;
/// A task line longer than this is refused by `drape task - --serve` (a line is about 1 kB).
pub const MAX_TASK_LINE: u64 = 1 << 20;
/// Longest task id: `<id>.json` and its temporary `.<id>.json.XXXXXX.tmp` stay within the
/// 255 bytes of a file name.
pub const MAX_ID: usize = 200;
/// How a per-run file's last line starts: `// sha256 <hex>` of every byte before that line.
pub const CHECKSUM_LINE: &str = "// sha256 ";

/// One run of a survey, self-contained: with the same drape version and FMUs, any machine
/// reproduces the run bit for bit from this line alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub format: u32,
    pub drape_version: String,
    /// The plan's identity ([`plan_identity`]), the same in every task of a plan.
    pub plan: String,
    /// Unique within its plan, stable for the same arguments: the per-run file's name
    /// (ASCII letters, digits, `-` and `_` only).
    pub id: String,
    /// Position in the plan (0-based), what `drape task --index` selects.
    pub index: usize,
    /// [`RunSpec::label`], for messages.
    pub label: String,
    pub scenario: String,
    /// The track-length override of the survey, if any (m).
    pub track_length: Option<f64>,
    /// The whole scenario, when the run's is not a built-in one as named: a `drape plan
    /// --check` flight's (the built-in `scenario` on the line's site, with the line's length
    /// and speed and the envelope asked for). Absent from a survey's or study's task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inline_scenario: Option<Box<Scenario>>,
    /// The system file as planned (`drape task --system` replaces it on a worker).
    pub system: PathBuf,
    /// SHA-256 of the system file as planned (a worker's system file must have it too).
    pub system_sha256: String,
    /// Gravimeter responses estimated besides the raw reduction ([`ResponseModel::label`]).
    pub responses: Vec<String>,
    /// GUID of each component's FMU (component name → GUID) when planned.
    pub fmus: BTreeMap<String, String>,
    /// SHA-256 of each component's FMU archive (component name → hex) when planned.
    pub fmu_sha256: BTreeMap<String, String>,
    /// The `cal:delay` calibration of this run's gravimeter [value, low, high] (s), flown
    /// once by the planning process so that no worker flies the calibration line again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<[f64; 3]>,
    /// Everything else of the run: case, planner, estimator, sampling, seed, seafloor, the
    /// extra overrides (`--set`), whether its series is kept for the figures.
    pub spec: RunSpec,
}

/// What `drape task` writes for one task: the task and its result (then, on the file's last
/// line, its checksum: [`seal`]).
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
    #[error("{}: no tasks in it", path.display())]
    NoTasks { path: PathBuf },
    #[error("{}: {count} tasks, none selected by --index {index} (indices 0..{count})", path.display())]
    BadIndex {
        path: PathBuf,
        index: String,
        count: usize,
    },
    #[error("--index `{0}`: expected i, i..j (j excluded) or i..=j")]
    IndexSyntax(String),
    #[error("--index `{index}`: {what} overflows (indices are at most {})", usize::MAX - 1)]
    IndexOverflow { index: String, what: String },
    #[error("task {id}: planned by drape {planned} (task format {format}), this is drape {VERSION} (format {FORMAT}); plan it again with this drape")]
    Version {
        id: String,
        planned: String,
        format: u32,
    },
    #[error("task at index {index}: id {id:?} is not a plain file name ({reason}); its per-run file is `<id>.json` inside -o, so an id is ASCII letters, digits, `-` and `_`, at most {MAX_ID} bytes")]
    BadId {
        index: usize,
        id: String,
        reason: String,
    },
    #[error("task {id} is given twice (indices {first} and {second}): both would write {id}.json")]
    DuplicateId {
        id: String,
        first: usize,
        second: usize,
    },
    #[error("task {id}: component `{component}` was planned with FMU GUID {planned}, but {} has GUID {found}", path.display())]
    Guid {
        id: String,
        component: String,
        planned: String,
        found: String,
        path: PathBuf,
    },
    #[error("task {id}: component `{component}` was planned with the FMU archive of SHA-256 {planned}, but {} has SHA-256 {found} (another build of the FMU)", path.display())]
    FmuHash {
        id: String,
        component: String,
        planned: String,
        found: String,
        path: PathBuf,
    },
    #[error("task {id}: component `{component}` was planned, the system has no such component")]
    MissingComponent { id: String, component: String },
    #[error("task {id}: the system's component `{component}` has no planned FMU {what} (the task's `{field}` names {named}); a task names the FMU of every component")]
    Unplanned {
        id: String,
        component: String,
        what: &'static str,
        field: &'static str,
        named: String,
    },
    #[error("task {id}: planned with a system file of SHA-256 {planned}, but {} has SHA-256 {found}", path.display())]
    SystemHash {
        id: String,
        planned: String,
        found: String,
        path: PathBuf,
    },
    #[error("{}: {kind}, not a regular file: refused as {what} before it was opened", path.display())]
    NotRegularIn {
        path: PathBuf,
        kind: &'static str,
        what: &'static str,
    },
    #[error("{}: exists and is not a regular file (a symlink, a directory or a device); drape task writes per-run files only as regular files of their own", path.display())]
    NotRegularOut { path: PathBuf },
    #[error("{}: corrupt per-run file: {message}", path.display())]
    CorruptRun { path: PathBuf, message: String },
    #[error("{}: per-run file {message}", path.display())]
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
    #[error("none of the {total} runs has a result in {}: --partial merges the runs that are there, and there are none", dir.display())]
    NothingToMerge { total: usize, dir: PathBuf },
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

/// Component name → SHA-256 of the loaded system's FMU archives.
pub fn fmu_hashes(sv: &Survey) -> BTreeMap<String, String> {
    sv.system
        .components
        .iter()
        .map(|c| (c.name.clone(), c.fmu.sha256().to_string()))
        .collect()
}

/// What a plan's identity is the hash of.
#[derive(Serialize)]
struct Identity<'a> {
    format: u32,
    drape_version: &'a str,
    scenario: &'a str,
    track_length: Option<f64>,
    /// Left out when absent, so a survey's identity is what it was before flights had one.
    #[serde(skip_serializing_if = "Option::is_none")]
    inline_scenario: Option<&'a Scenario>,
    system_sha256: &'a str,
    responses: &'a [String],
    fmus: &'a BTreeMap<String, String>,
    fmu_sha256: &'a BTreeMap<String, String>,
    /// Every run in order: case, planner, estimator, sampling, seed, seafloor, overrides
    /// (`--set`, `--set-file`, the Pareto sweep's λ), which runs keep their series.
    specs: &'a [RunSpec],
}

/// The identity of a plan: SHA-256 (hex) of the JSON of everything that makes its results,
/// the drape version and task format, scenario, track length, the inline scenario (a
/// flight's), system file hash, responses,
/// every FMU's GUID and archive hash, and every run's spec in order (sampling, seeds,
/// planners, estimator, seafloor, overrides). The system file's path is left out (it may
/// differ between machines; its content is in).
#[allow(clippy::too_many_arguments)]
pub fn plan_identity(
    scenario: &str,
    track_length: Option<f64>,
    inline_scenario: Option<&Scenario>,
    system_sha256: &str,
    responses: &[String],
    fmus: &BTreeMap<String, String>,
    fmu_sha256: &BTreeMap<String, String>,
    specs: &[RunSpec],
) -> Result<String, ScaleoutError> {
    let id = Identity {
        format: FORMAT,
        drape_version: VERSION,
        scenario,
        track_length,
        inline_scenario,
        system_sha256,
        responses,
        fmus,
        fmu_sha256,
        specs,
    };
    let json = serde_json::to_vec(&id).map_err(|e| ScaleoutError::BadTask {
        path: PathBuf::from("(plan)"),
        line: 0,
        message: e.to_string(),
    })?;
    Ok(sha256_hex(&json))
}

/// The tasks of a survey plan, in the plan's order.
pub fn tasks(
    opt: &SurveyOptions,
    sv: &Survey,
    plan: &SurveyPlan,
) -> Result<Vec<Task>, ScaleoutError> {
    make_tasks(
        &opt.scenario,
        opt.track_length,
        None,
        &opt.system,
        sv,
        &plan.specs,
    )
}

/// The tasks of `specs` on `sv`, whose scenario each task carries whole (a flight's: its site
/// is no built-in scenario), in order.
pub fn inline_tasks(
    system: &Path,
    sv: &Survey,
    specs: &[RunSpec],
) -> Result<Vec<Task>, ScaleoutError> {
    let sc = &sv.scenario;
    make_tasks(&sc.name, None, Some(sc), system, sv, specs)
}

/// The tasks of `specs` (a survey's, a study's or a flight's runs), in order.
pub fn make_tasks(
    scenario: &str,
    track_length: Option<f64>,
    inline_scenario: Option<&Scenario>,
    system: &Path,
    sv: &Survey,
    specs: &[RunSpec],
) -> Result<Vec<Task>, ScaleoutError> {
    let fmus = fmu_guids(sv);
    let fmu_sha256 = fmu_hashes(sv);
    let responses: Vec<String> = sv.responses.iter().map(|r| r.label()).collect();
    let plan = plan_identity(
        scenario,
        track_length,
        inline_scenario,
        &sv.system.sha256,
        &responses,
        &fmus,
        &fmu_sha256,
        specs,
    )?;
    let calibrated = sv.responses.contains(&ResponseModel::CalibratedDelay);
    Ok(specs
        .iter()
        .enumerate()
        .map(|(index, spec)| {
            let label = spec.label();
            Task {
                format: FORMAT,
                drape_version: VERSION.to_string(),
                plan: plan.clone(),
                id: format!("{index:05}-{}", file_stem(&label)),
                index,
                label,
                scenario: scenario.to_string(),
                track_length,
                inline_scenario: inline_scenario.map(|s| Box::new(s.clone())),
                system: system.to_path_buf(),
                system_sha256: sv.system.sha256.clone(),
                responses: responses.clone(),
                fmus: fmus.clone(),
                fmu_sha256: fmu_sha256.clone(),
                // A failed calibration is left to the worker, which records why.
                calibration: calibrated.then(|| sv.calibrated_delay(spec).ok()).flatten(),
                spec: spec.clone(),
            }
        })
        .collect())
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

/// Read a user-named input whole (a task file, a plan, a per-run file): what the path names
/// (symlinks followed) must be a regular file, checked here first so that a FIFO, a device, a
/// socket or a directory is refused by kind before anything opens it, then
/// [`drape_engine::output::read_bounded`] checks again, opens and reads at most `limit` bytes.
fn read_input(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, ScaleoutError> {
    let m = std::fs::metadata(path).map_err(|source| ScaleoutError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if !m.is_file() {
        let kind = drape_engine::output::file_kind(m.file_type());
        return Err(ScaleoutError::NotRegularIn {
            path: path.to_path_buf(),
            kind,
            what,
        });
    }
    Ok(drape_engine::output::read_bounded(path, limit, what)?)
}

/// `bytes` as text, or which line (1-based) holds the first byte that is not UTF-8.
fn utf8_text(bytes: Vec<u8>) -> Result<String, (usize, String)> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        (
            line,
            format!(
                "not UTF-8 (byte {:#04x} at offset {at})",
                bytes.get(at).copied().unwrap_or(0)
            ),
        )
    })
}

/// Read tasks from a file, or from stdin for `-`. Blank lines are skipped. A file goes
/// through `read_input` (a FIFO, a device or a directory is refused before it is opened,
/// and anything over [`MAX_TASK_FILE`]).
pub fn read_tasks(path: &Path) -> Result<Vec<Task>, ScaleoutError> {
    let bytes = if path == Path::new("-") {
        let mut b = Vec::new();
        std::io::stdin()
            .take(MAX_TASK_FILE + 1)
            .read_to_end(&mut b)
            .map_err(|source| ScaleoutError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if b.len() as u64 > MAX_TASK_FILE {
            return Err(drape_engine::output::OutputError::TooLarge {
                path: path.to_path_buf(),
                size: b.len() as u64,
                limit: MAX_TASK_FILE,
                what: "a task file",
            }
            .into());
        }
        b
    } else {
        read_input(path, MAX_TASK_FILE, "a task file")?
    };
    let text = utf8_text(bytes).map_err(|(line, message)| ScaleoutError::BadTask {
        path: path.to_path_buf(),
        line,
        message,
    })?;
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
    let after = |b: usize| {
        b.checked_add(1)
            .ok_or_else(|| ScaleoutError::IndexOverflow {
                index: s.to_string(),
                what: format!("{b} + 1"),
            })
    };
    if let Some((a, b)) = s.split_once("..=") {
        let (a, b) = (num(a)?, num(b)?);
        if a > b {
            return Err(bad());
        }
        return Ok(a..after(b)?);
    }
    if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (num(a)?, num(b)?);
        return (a < b).then_some(a..b).ok_or_else(bad);
    }
    let a = num(s)?;
    Ok(a..after(a)?)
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

/// Refuse a task id that is not a plain file name: its per-run file `<id>.json` must lie
/// inside the output directory (`../../x`, `/tmp/x`, `.hidden` and the like are refused).
pub fn check_id(t: &Task) -> Result<(), ScaleoutError> {
    let bad = |reason: String| ScaleoutError::BadId {
        index: t.index,
        id: t.id.clone(),
        reason,
    };
    if t.id.is_empty() {
        return Err(bad("it is empty".into()));
    }
    if t.id.len() > MAX_ID {
        return Err(bad(format!("it is {} bytes long", t.id.len())));
    }
    if let Some(c) =
        t.id.chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(bad(format!("it holds {c:?}")));
    }
    Ok(())
}

/// Refuse a task whose FMUs or system file differ from those of the loaded system: every
/// component of the system must be planned with its FMU's GUID and archive hash (an empty
/// `fmus` is refused), no other component may be planned, and the system file's hash must
/// be the planned one.
pub fn check_fmus(t: &Task, sv: &Survey) -> Result<(), ScaleoutError> {
    let named = |m: &BTreeMap<String, String>| {
        if m.is_empty() {
            "no component".to_string()
        } else {
            m.keys()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    for c in &sv.system.components {
        let Some(planned) = t.fmus.get(&c.name) else {
            return Err(ScaleoutError::Unplanned {
                id: t.id.clone(),
                component: c.name.clone(),
                what: "GUID",
                field: "fmus",
                named: named(&t.fmus),
            });
        };
        let found = &c.fmu.info().guid;
        if found != planned {
            return Err(ScaleoutError::Guid {
                id: t.id.clone(),
                component: c.name.clone(),
                planned: planned.clone(),
                found: found.clone(),
                path: c.fmu.path().to_path_buf(),
            });
        }
        let Some(planned) = t.fmu_sha256.get(&c.name) else {
            return Err(ScaleoutError::Unplanned {
                id: t.id.clone(),
                component: c.name.clone(),
                what: "archive hash",
                field: "fmu_sha256",
                named: named(&t.fmu_sha256),
            });
        };
        let found = c.fmu.sha256();
        if found != planned {
            return Err(ScaleoutError::FmuHash {
                id: t.id.clone(),
                component: c.name.clone(),
                planned: planned.clone(),
                found: found.to_string(),
                path: c.fmu.path().to_path_buf(),
            });
        }
    }
    for component in t.fmus.keys().chain(t.fmu_sha256.keys()) {
        if !sv.system.components.iter().any(|c| &c.name == component) {
            return Err(ScaleoutError::MissingComponent {
                id: t.id.clone(),
                component: component.clone(),
            });
        }
    }
    if t.system_sha256 != sv.system.sha256 {
        return Err(ScaleoutError::SystemHash {
            id: t.id.clone(),
            planned: t.system_sha256.clone(),
            found: sv.system.sha256.clone(),
            path: sv.system.path.clone(),
        });
    }
    Ok(())
}

/// Where `drape task` writes a task's result (the id checked by [`check_id`]).
pub fn run_file_path(dir: &Path, t: &Task) -> PathBuf {
    dir.join(format!("{}.json", t.id))
}

/// A per-run file's text: `body`, then a last line `// sha256 <hex>` of `body`'s bytes (a
/// JSON5 comment).
pub fn seal(body: &str) -> String {
    format!("{body}\n{CHECKSUM_LINE}{}\n", sha256_hex(body.as_bytes()))
}

/// The body of a sealed per-run file, if its checksum line is there and agrees.
fn unseal(text: &str) -> Result<&str, String> {
    let trimmed = text.strip_suffix('\n').unwrap_or(text);
    let (body, last) = trimmed.rsplit_once('\n').unwrap_or(("", trimmed));
    let Some(sum) = last.strip_prefix(CHECKSUM_LINE) else {
        return Err(format!(
            "no checksum line at its end (`{CHECKSUM_LINE}…`): the file is cut, or was not written by drape task (format {FORMAT})"
        ));
    };
    let sum = sum.trim();
    if sum.len() != 64 || !sum.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(format!(
            "its checksum line is incomplete (`{CHECKSUM_LINE}{sum}`): the file is cut"
        ));
    }
    let found = sha256_hex(body.as_bytes());
    if sum != found {
        return Err(format!(
            "checksum mismatch: its content has SHA-256 {found}, its checksum line says {sum}: the file was changed after drape task wrote it"
        ));
    }
    Ok(body)
}

/// Write a per-run file inside `dir` without following a symlink: an existing destination
/// that is not a regular file is refused, the content goes to a new temporary file beside it
/// (created exclusively, so never through a planted link), which is renamed over it.
fn write_run_file(dir: &Path, name: &str, text: &str) -> Result<PathBuf, ScaleoutError> {
    use std::io::Write;
    let path = dir.join(name);
    let io = |source| ScaleoutError::Io {
        path: path.clone(),
        source,
    };
    match std::fs::symlink_metadata(&path) {
        Ok(m) if !m.file_type().is_file() => {
            return Err(ScaleoutError::NotRegularOut { path });
        }
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(e)),
    }
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // As File::create would (the umask applies), not tempfile's 0600.
        b.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = b.tempfile_in(dir).map_err(io)?;
    tmp.write_all(text.as_bytes())
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(io)?;
    tmp.persist(&path).map_err(|e| io(e.error))?;
    Ok(path)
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
type LoadKey = (
    String,
    Option<u64>,
    Option<Box<Scenario>>,
    PathBuf,
    Vec<String>,
);

/// Surveys loaded by [`run_tasks_cached`], by what loaded them: `drape task --serve` keeps
/// them across batches, so a batch pays no FMU unpacking, hashing or loading.
#[derive(Default)]
pub struct SurveyCache(Vec<(LoadKey, Survey)>);

fn load_key(t: &Task) -> LoadKey {
    (
        t.scenario.clone(),
        t.track_length.map(f64::to_bits),
        t.inline_scenario.clone(),
        t.system.clone(),
        t.responses.clone(),
    )
}

/// Run `tasks` (in parallel on the rayon pool) and write each result; returns the files written.
/// Every task is checked (version, id, FMU GUIDs and hashes, system file) before any runs.
pub fn run_tasks(tasks: &[Task], opt: &TaskOptions) -> Result<Vec<PathBuf>, ScaleoutError> {
    run_tasks_cached(tasks, opt, &mut SurveyCache::default())
}

/// [`run_tasks`], loading each survey only if `cache` does not hold it yet.
pub fn run_tasks_cached(
    tasks: &[Task],
    opt: &TaskOptions,
    cache: &mut SurveyCache,
) -> Result<Vec<PathBuf>, ScaleoutError> {
    check_tasks(tasks)?;
    let groups = load_groups(tasks);
    // Every group's survey is loaded and every task checked against it before anything is
    // written or run.
    let mut slots = Vec::with_capacity(groups.len());
    for (key, group) in &groups {
        slots.push(cache.prepare(key, group, opt)?);
    }
    create_dir(&opt.out_dir)?;
    if let Some(d) = &opt.dump_runs {
        create_dir(d)?;
    }
    let mut written = Vec::new();
    let mut failures = Vec::new();
    for ((_, group), slot) in groups.iter().zip(slots) {
        let sv = &mut cache.0[slot].1;
        if let Some(d) = &opt.dump_runs {
            sv.dump_dir = Some(d.clone());
        }
        sv.interrupt = opt.interrupt.clone();
        run_group(sv, group, opt, &mut written, &mut failures)?;
    }
    outcome(written, failures, tasks.len())
}

/// Every task's version and id are fine, and no id is there twice.
fn check_tasks(tasks: &[Task]) -> Result<(), ScaleoutError> {
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for t in tasks {
        check_version(t)?;
        check_id(t)?;
        if let Some(&first) = seen.get(t.id.as_str()) {
            return Err(ScaleoutError::DuplicateId {
                id: t.id.clone(),
                first,
                second: t.index,
            });
        }
        seen.insert(&t.id, t.index);
    }
    Ok(())
}

/// The tasks grouped by what loads their survey, groups and tasks in their first order.
fn load_groups(tasks: &[Task]) -> Vec<(LoadKey, Vec<&Task>)> {
    let mut groups: Vec<(LoadKey, Vec<&Task>)> = Vec::new();
    for t in tasks {
        let k = load_key(t);
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, v)) => v.push(t),
            None => groups.push((k, vec![t])),
        }
    }
    groups
}

impl SurveyCache {
    /// The slot of the survey that `key` loads (loading it if it is not there yet), set to
    /// the group's responses, with every task of `group` checked against its FMUs.
    fn prepare(
        &mut self,
        key: &LoadKey,
        group: &[&Task],
        opt: &TaskOptions,
    ) -> Result<usize, ScaleoutError> {
        let first = group[0];
        let slot = match self.0.iter().position(|(k, _)| k == key) {
            Some(i) => i,
            None => {
                let system = opt.system.clone().unwrap_or_else(|| first.system.clone());
                let sv = match &first.inline_scenario {
                    Some(sc) => {
                        sc.validate()?;
                        Survey::new(&system, &opt.load, sc.as_ref().clone())?
                    }
                    None => plan::prepare(&first.scenario, first.track_length, &system, &opt.load)?,
                };
                self.0.push((key.clone(), sv));
                self.0.len() - 1
            }
        };
        let sv = &mut self.0[slot].1;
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
        for t in group {
            check_fmus(t, sv)?;
        }
        Ok(slot)
    }
}

/// Run one group's tasks on its survey and write each result; the files written go to
/// `written`, the runs that failed to `failures`.
fn run_group(
    sv: &Survey,
    group: &[&Task],
    opt: &TaskOptions,
    written: &mut Vec<PathBuf>,
    failures: &mut Vec<SurveyError>,
) -> Result<(), ScaleoutError> {
    for t in group {
        if let Some(d) = t.calibration {
            sv.preset_calibration(&t.spec, d);
        }
    }
    let specs: Vec<RunSpec> = group.iter().map(|t| t.spec.clone()).collect();
    let bar = progress_bar(specs.len() as u64, opt.progress, "drape task");
    let results = sv.run_all(&specs, &|| bar.inc(1));
    bar.finish_and_clear();
    for (t, r) in group.iter().zip(results) {
        match r {
            Ok(result) => written.push(write_result(t, result, &opt.out_dir)?),
            Err(e) => failures.push(e),
        }
    }
    Ok(())
}

/// Write a task's per-run file into `dir`.
fn write_result(t: &Task, result: RunResult, dir: &Path) -> Result<PathBuf, ScaleoutError> {
    let file = RunFile {
        format: FORMAT,
        drape_version: VERSION.to_string(),
        task: t.clone(),
        result,
    };
    let text = json5::to_string(&file).map_err(|e| ScaleoutError::CorruptRun {
        path: run_file_path(dir, t),
        message: e.to_string(),
    })?;
    write_run_file(dir, &format!("{}.json", t.id), &seal(&text))
}

/// The files written, or what ended the runs of `total` tasks: a signal (counting the runs
/// it stopped and those it kept from starting), else the failed runs.
fn outcome(
    written: Vec<PathBuf>,
    failures: Vec<SurveyError>,
    total: usize,
) -> Result<Vec<PathBuf>, ScaleoutError> {
    if failures
        .iter()
        .any(|e| matches!(e, SurveyError::RunInterrupted { .. }))
    {
        let completed = written.len();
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
            total,
            first: Box::new(first),
        });
    }
    Ok(written)
}

/// `drape survey … --plan FILE`: write the survey's tasks; returns how many.
pub fn write_plan(opt: &SurveyOptions, path: &Path) -> Result<usize, ScaleoutError> {
    let (sv, plan) = plan::plan(opt)?;
    let tasks = tasks(opt, &sv, &plan)?;
    drape_engine::output::write_atomic(path, to_lines(&tasks)?.as_bytes())?;
    Ok(tasks.len())
}

/// The first field in which two tasks differ (the system file's path left out: it may differ
/// between machines, its hash may not; and the plan's identity, which the callers compare
/// after every field), with both values as JSON; `None` if they agree. The
/// fields that tell plans apart come first when `plan_first`, those that tell the runs of one
/// plan apart otherwise. A spec is compared field by field (`spec.extra`).
fn task_difference(a: &Task, b: &Task, plan_first: bool) -> Option<(String, String, String)> {
    use serde_json::Value;
    let show = |v: Option<&Value>| {
        let s = v.map_or_else(|| "nothing".to_string(), Value::to_string);
        if s.chars().count() > 300 {
            format!("{}…", s.chars().take(300).collect::<String>())
        } else {
            s
        }
    };
    let (Ok(Value::Object(x)), Ok(Value::Object(y))) =
        (serde_json::to_value(a), serde_json::to_value(b))
    else {
        return Some(("(task)".into(), a.label.clone(), b.label.clone()));
    };
    const PLAN: &[&str] = &[
        "format",
        "drape_version",
        "scenario",
        "track_length",
        "inline_scenario",
        "system_sha256",
        "responses",
        "fmus",
        "fmu_sha256",
    ];
    const RUN: &[&str] = &["id", "index", "label", "spec", "calibration"];
    let (first, second) = if plan_first { (PLAN, RUN) } else { (RUN, PLAN) };
    let keys = first
        .iter()
        .chain(second)
        .map(|k| k.to_string())
        .chain(x.keys().cloned())
        .chain(y.keys().cloned());
    for k in keys {
        // The identity (`plan`) is compared last, by the callers: a field names more.
        if k == "system" || k == "plan" || x.get(&k) == y.get(&k) {
            continue;
        }
        if k == "inline_scenario" {
            // A flight's scenario is named down to the value that differs
            // (`inline_scenario.site.detail_rms`, `inline_scenario.site.map.17`).
            let (path, p, q) =
                leaf_difference(k, x.get("inline_scenario"), y.get("inline_scenario"));
            return Some((path, show(p), show(q)));
        }
        if let (Some(Value::Object(sx)), Some(Value::Object(sy))) = (x.get(&k), y.get(&k)) {
            for sk in sx.keys().chain(sy.keys()) {
                if sx.get(sk) != sy.get(sk) {
                    return Some((format!("{k}.{sk}"), show(sx.get(sk)), show(sy.get(sk))));
                }
            }
        }
        return Some((k.clone(), show(x.get(&k)), show(y.get(&k))));
    }
    None
}

/// Where `a` and `b` (which differ) first differ below `path`: into objects, and arrays of
/// one length, as far as they go.
fn leaf_difference<'v>(
    path: String,
    a: Option<&'v serde_json::Value>,
    b: Option<&'v serde_json::Value>,
) -> (
    String,
    Option<&'v serde_json::Value>,
    Option<&'v serde_json::Value>,
) {
    use serde_json::Value;
    let inner = match (a, b) {
        (Some(Value::Object(x)), Some(Value::Object(y))) => x
            .keys()
            .chain(y.keys())
            .find(|k| x.get(*k) != y.get(*k))
            .map(|k| (k.clone(), x.get(k), y.get(k))),
        (Some(Value::Array(x)), Some(Value::Array(y))) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .position(|(p, q)| p != q)
            .map(|i| (i.to_string(), x.get(i), y.get(i))),
        _ => None,
    };
    match inner {
        Some((k, p, q)) => leaf_difference(format!("{path}.{k}"), p, q),
        None => (path, a, b),
    }
}

/// Read and check the per-run file of `t` in `dir`: `None` if there is none. In order: a
/// regular file within [`MAX_RUN_FILE`] (a FIFO or device is refused before it is opened),
/// UTF-8, its checksum line agrees, JSON5 of a [`RunFile`], this drape's version and format,
/// every real finite (NaN allowed), its task is the plan's task `t` in every field (the plan's
/// identity included), its result is of that task.
fn read_run(dir: &Path, t: &Task) -> Result<Option<RunResult>, ScaleoutError> {
    let path = run_file_path(dir, t);
    match std::fs::symlink_metadata(&path) {
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(ScaleoutError::Io { path, source }),
    }
    let bytes = read_input(&path, MAX_RUN_FILE, "a per-run file")?;
    let corrupt = |message: String| ScaleoutError::CorruptRun {
        path: path.clone(),
        message,
    };
    let text = utf8_text(bytes).map_err(|(line, m)| corrupt(format!("line {line}: {m}")))?;
    let body = unseal(&text).map_err(corrupt)?;
    let f: RunFile = json5::from_str(body).map_err(|e| corrupt(e.to_string()))?;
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
    if let Some(inf) = finite::first_infinite(&f) {
        let place = match inf.row_column() {
            Some((column, row)) => format!("row {row} of column `{column}`"),
            None => format!("field `{}`", inf.path_text()),
        };
        return Err(corrupt(format!(
            "{} in {place}: a per-run file holds finite reals (or NaN where a statistic could not be computed)",
            inf.value
        )));
    }
    let same_plan = f.task.plan == t.plan;
    if let Some((field, file, plan)) = task_difference(&f.task, t, !same_plan) {
        let of = if same_plan {
            "of another run"
        } else {
            "of another plan"
        };
        return Err(foreign(format!(
            "{of}: its task's `{field}` is {file}, the plan's task {} (`{}`) has {plan}",
            t.id, t.label
        )));
    }
    if f.task.plan != t.plan {
        return Err(foreign(format!(
            "of another plan: its task's `plan` (the plan's identity) is {}, these arguments make {} (task {})",
            f.task.plan, t.plan, t.id
        )));
    }
    let spec_json = |s: &RunSpec| serde_json::to_value(s).ok();
    if spec_json(&f.result.spec) != spec_json(&t.spec) {
        return Err(foreign(format!(
            "of another run: its result is of `{}`, its task (the plan's task {}) is `{}`",
            f.result.spec.label(),
            t.id,
            t.label
        )));
    }
    let models: Vec<&str> = f
        .result
        .responses
        .iter()
        .map(|r| r.model.as_str())
        .collect();
    if models != t.responses.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(foreign(format!(
            "of another run: its `result.responses` are {models:?}, its task (the plan's task {}) lists {:?}",
            t.id, t.responses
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
        // The system path may differ between machines; everything else must agree.
        if let Some((field, planned, here)) = task_difference(p, n, true) {
            return Err(mismatch(format!(
                "task {} (`{}`): its `{field}` is {planned} in the plan, these arguments make {here}",
                p.id, p.label
            )));
        }
    }
    // Every field agrees task by task; the identity also covers what no single task shows.
    if let Some((p, n)) = planned.iter().zip(now).find(|(p, n)| p.plan != n.plan) {
        return Err(mismatch(format!(
            "task {}: the plan's identity is {}, these arguments make {}",
            p.id, p.plan, n.plan
        )));
    }
    Ok(())
}

/// What [`merge`] found.
#[derive(Debug)]
pub struct Merged {
    pub output: SurveyOutput,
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
    let (sv, plan) = plan::plan(opt)?;
    let planned = read_plan(&sv, plan_file)?;
    let tasks = tasks(opt, &sv, &plan)?;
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
    if results.is_empty() && !tasks.is_empty() {
        // Also with --partial: a summary of no run says nothing, and exit 0 would say it.
        return Err(ScaleoutError::NothingToMerge {
            total: tasks.len(),
            dir: dir.to_path_buf(),
        });
    }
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

/// The results of `tasks` (a flight's) from their per-run files in `dir`, in the tasks'
/// order: every run must be there, each file checked as a survey's merge checks it, and the
/// plan file (if given) against `tasks` as well.
pub fn gather_complete(
    sv: &Survey,
    tasks: &[Task],
    dir: &Path,
    plan_file: Option<&Path>,
) -> Result<Vec<RunResult>, ScaleoutError> {
    let planned = read_plan(sv, plan_file)?;
    Ok(gather(tasks, dir, planned, false)?.0)
}

/// The tasks of a study plan, in the plan's order.
pub fn study_tasks(
    opt: &StudyOptions,
    sv: &Survey,
    plan: &StudyPlan,
) -> Result<Vec<Task>, ScaleoutError> {
    make_tasks(
        &opt.scenario,
        opt.track_length,
        None,
        &opt.system,
        sv,
        &plan.specs(),
    )
}

/// `drape study … --plan FILE`: write the study's tasks; returns how many.
pub fn write_study_plan(opt: &StudyOptions, path: &Path) -> Result<usize, ScaleoutError> {
    let (sv, plan) = study::plan(opt)?;
    let tasks = study_tasks(opt, &sv, &plan)?;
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
    let tasks = study_tasks(opt, &sv, &plan)?;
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

/// One line of `--serve`'s stdin: its text, or why it cannot be a task line.
enum ServeLine {
    Text(String),
    Bad(String),
}

/// Read one line (without its end) of at most [`MAX_TASK_LINE`] bytes; `None` at the end of
/// the input. A longer line is read to its end and dropped; a line that is not UTF-8 is kept
/// as the reason it is refused. Only a read error of the input itself is an error.
fn read_serve_line(input: &mut impl BufRead) -> std::io::Result<Option<ServeLine>> {
    let mut buf = Vec::new();
    let n = input
        .by_ref()
        .take(MAX_TASK_LINE + 1)
        .read_until(b'\n', &mut buf)?;
    if n == 0 {
        return Ok(None);
    }
    if buf.last() == Some(&b'\n') {
        buf.pop();
    } else if buf.len() as u64 > MAX_TASK_LINE {
        // Skip the rest of the line, in bounded pieces.
        let mut skipped = buf.len() as u64;
        loop {
            let mut rest = Vec::new();
            let n = input
                .by_ref()
                .take(MAX_TASK_LINE)
                .read_until(b'\n', &mut rest)?;
            skipped += n as u64;
            if n == 0 || rest.last() == Some(&b'\n') {
                break;
            }
        }
        return Ok(Some(ServeLine::Bad(format!(
            "longer than {MAX_TASK_LINE} bytes ({skipped} or more); a task line is about 1 kB"
        ))));
    }
    Ok(Some(match utf8_text(buf) {
        Ok(s) => ServeLine::Text(s),
        Err((_, why)) => ServeLine::Bad(why),
    }))
}

/// `drape task - --serve`: run batches from stdin until it ends, the surveys loaded once. A
/// batch with a line that is not a task (not UTF-8, too long, not JSON of a task) is answered
/// with `{"error": …}` naming the line and not run; the next batch is read as usual.
fn serve(opt: &TaskOptions) -> Result<(), ScaleoutError> {
    use std::io::Write;
    let io = |source| ScaleoutError::Io {
        path: PathBuf::from("-"),
        source,
    };
    let mut cache = SurveyCache::default();
    let (stdin, stdout) = (std::io::stdin(), std::io::stdout());
    let mut input = stdin.lock();
    let mut batch: Vec<String> = Vec::new();
    // The first line of this batch that cannot be a task: its number and why.
    let mut bad: Option<(usize, String)> = None;
    let mut batch_bytes = 0u64;
    let mut line0 = 1;
    let mut lines_in_batch = 0;
    loop {
        let line = read_serve_line(&mut input).map_err(io)?;
        let eof = line.is_none();
        match line {
            Some(ServeLine::Text(l)) if !l.trim().is_empty() => {
                lines_in_batch += 1;
                batch_bytes += l.len() as u64;
                if bad.is_none() && batch_bytes > MAX_TASK_FILE {
                    bad = Some((
                        line0 + lines_in_batch - 1,
                        format!("the batch is over {MAX_TASK_FILE} bytes"),
                    ));
                }
                if bad.is_none() {
                    batch.push(l);
                }
                continue;
            }
            Some(ServeLine::Bad(why)) => {
                lines_in_batch += 1;
                if bad.is_none() {
                    bad = Some((line0 + lines_in_batch - 1, why));
                }
                continue;
            }
            _ if lines_in_batch == 0 => {}
            _ => {
                let done = match bad.take() {
                    Some((line, message)) => Err(ScaleoutError::BadTask {
                        path: PathBuf::from("-"),
                        line,
                        message: format!("{message}; the batch was not run"),
                    }),
                    None => parse_batch(&batch, line0)
                        .and_then(|tasks| run_tasks_cached(&tasks, opt, &mut cache)),
                };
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
        line0 += lines_in_batch + 1;
        lines_in_batch = 0;
        batch_bytes = 0;
        batch.clear();
        if eof {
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
        let times = |i: usize| {
            i.checked_mul(k)
                .ok_or_else(|| ScaleoutError::IndexOverflow {
                    index: index.to_string(),
                    what: format!("{i} × --chunk {k}"),
                })
        };
        r = times(r.start)?..times(r.end)?.min(all.len());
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
        read_tasks(&a.tasks).and_then(|all| {
            if all.is_empty() {
                Err(ScaleoutError::NoTasks {
                    path: a.tasks.clone(),
                })
            } else {
                Ok(all)
            }
        })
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
        // The end of `..=` past usize::MAX is refused, not wrapped to an empty range.
        let max = usize::MAX.to_string();
        for over in [format!("0..={max}"), max.clone()] {
            let e = parse_index(&over).unwrap_err();
            assert!(
                matches!(e, ScaleoutError::IndexOverflow { .. })
                    && e.to_string().contains("overflows"),
                "{e}"
            );
        }
        assert_eq!(parse_index(&format!("0..{max}")).unwrap(), 0..usize::MAX);
    }

    #[test]
    fn a_sealed_per_run_file_opens_and_any_change_is_refused() {
        let body = "{\n  format: 3,\n  x: NaN,\n}";
        let text = seal(body);
        assert_eq!(unseal(&text).unwrap(), body);
        let changed = text.replacen("format: 3", "format: 4", 1);
        assert!(unseal(&changed).unwrap_err().contains("checksum mismatch"));
        for cut in [&text[..text.len() / 2], &text[..text.len() - 10]] {
            assert!(unseal(cut).unwrap_err().contains("cut"), "{cut}");
        }
        assert!(unseal("").unwrap_err().contains("no checksum line"));
    }

    #[test]
    fn task_ids_are_plain_file_names() {
        let spec = RunSpec {
            case: 0,
            planner: "p".into(),
            estimator: true,
            sampling: "s".into(),
            seed: 1,
            seafloor: super::super::scenario::Seafloor {
                mean_depth: 100.0,
                rms_height: 1.0,
                length: 10.0,
                hurst: 0.8,
                slope: 0.0,
            },
            prior_map: Default::default(),
            extra: Vec::new(),
            keep_series: false,
        };
        let task = |id: &str| Task {
            format: FORMAT,
            drape_version: VERSION.into(),
            plan: String::new(),
            id: id.into(),
            index: 0,
            label: String::new(),
            scenario: String::new(),
            track_length: None,
            inline_scenario: None,
            system: PathBuf::new(),
            system_sha256: String::new(),
            responses: Vec::new(),
            fmus: BTreeMap::new(),
            fmu_sha256: BTreeMap::new(),
            calibration: None,
            spec: spec.clone(),
        };
        assert!(check_id(&task("00001-case_0_planner_x")).is_ok());
        let long = "a".repeat(MAX_ID + 1);
        for bad in [
            "", "../../x", "/tmp/x", ".hidden", "a/b", "..", "a\0b", "é", &long,
        ] {
            let e = check_id(&task(bad)).unwrap_err();
            assert!(matches!(e, ScaleoutError::BadId { .. }), "{bad}: {e}");
        }
    }
}
