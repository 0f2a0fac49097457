//! `drape regress`: run a suite of cases and compare each with its baseline
//! (`docs/regression.md`).
//!
//! Each case runs as its own `drape run` worker process, at most `jobs` at a time. Processes
//! rather than the rayon pool because a case exists to catch a broken FMU: one that aborts,
//! segfaults, hangs or corrupts the heap inside a shared process would take every other case
//! (and the report) down with it; as a child it costs one case, and a hang is killed at the
//! case's timeout. A worker's CSV is exactly what `drape run` writes, so a baseline is a
//! plain `drape run` result plus the `# baseline_…` provenance lines.
//!
//! Provenance: the baseline's `# component …` header lines give each FMU's GUID and the
//! SHA-256 of its `.fmu`; the new run's must match. A different GUID (another variable
//! table) always fails the case; a different binary fails it as "binary changed" unless the
//! suite says `binary_change = "warn"`.
//!
//! What a verdict is computed on: the paths are made absolute once, here in the parent
//! (the suite's folder, `--report`), and workers get absolute `-o` paths. A case's output
//! file (and its `.partial` and `.stderr`) is deleted before its worker starts and must
//! exist as a regular file afterwards, so only what this run's worker wrote is compared.
//! The baseline and the output are read through the bounded reader within the case's
//! timeout. Nothing a run writes (the report folder's `cases/`, `plots/`, `report.md`,
//! `report.html`, the JUnit file) may be a baseline or the suite file; `--update` writes
//! only baselines of this suite, never through a symbolic link, and replaces an existing
//! file only if it is a baseline (`# baseline_case:` first line).
//!
//! Workers run in their own process group with their own `TMPDIR` (a temporary folder of
//! this process): a timeout kills the group; SIGINT, SIGTERM or SIGHUP (with
//! [`Options::interrupt`]) stop starting cases, send SIGTERM to each running worker's group
//! (SIGKILL after [`GRACE`]), and the run returns with the unfinished cases as errors, so
//! the temporary folders are removed. On Linux a worker also gets SIGKILL when this process
//! dies without cleaning up (`PR_SET_PDEATHSIG`).

pub mod cli;
mod error;
pub mod junit;
mod outcome;
pub mod report;
pub mod suite;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::compare::{self, Table};
use crate::output::Interrupt;
pub use error::RegressError;
pub use outcome::{CaseResult, Outcome, Status};
pub use suite::{BinaryChange, Case, Suite};

/// How long an interrupted worker may take to stop at its step boundary before its process
/// group is killed.
pub const GRACE: Duration = Duration::from_secs(5);

/// How to run a suite.
#[derive(Debug, Clone)]
pub struct Options {
    /// The `drape` executable the workers run.
    pub exe: PathBuf,
    pub jobs: usize,
    /// Re-bless: write the baseline of every case that does not pass.
    pub update: bool,
    pub filter: Option<String>,
    /// Where worker CSVs, plots and the reports go (default: a temporary directory).
    pub report_dir: Option<PathBuf>,
    /// The JUnit file the caller will write (checked before anything runs, and an earlier
    /// one removed so that it cannot be mistaken for this run's).
    pub junit: Option<PathBuf>,
    /// Signals that stop the run (see the module documentation); `None`: none handled.
    pub interrupt: Option<Interrupt>,
}

impl Options {
    /// `jobs` workers of `exe`, nothing else set.
    pub fn new(exe: PathBuf, jobs: usize) -> Options {
        Options {
            exe,
            jobs,
            update: false,
            filter: None,
            report_dir: None,
            junit: None,
            interrupt: None,
        }
    }
    fn interrupted(&self) -> Option<&'static str> {
        self.interrupt.as_ref().and_then(Interrupt::received)
    }
}

/// One FMU as recorded in a CSV header: `# component <name>: fmu=… model=… guid=… sha256=…`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FmuStamp {
    pub component: String,
    pub guid: String,
    pub sha256: String,
}

/// The FMU stamps of a table's header.
pub fn stamps(t: &Table) -> Vec<FmuStamp> {
    t.meta
        .iter()
        .filter_map(|(k, v)| {
            let component = k.strip_prefix("component ")?;
            let field = |f: &str| {
                v.split_whitespace()
                    .find_map(|w| w.strip_prefix(f))
                    .unwrap_or("")
                    .to_string()
            };
            Some(FmuStamp {
                component: component.to_string(),
                guid: field("guid="),
                sha256: field("sha256="),
            })
        })
        .collect()
}

/// Differences between the baseline's FMUs and the new run's: `(interface changed, binary
/// changed)` messages.
pub fn provenance_diff(baseline: &[FmuStamp], new: &[FmuStamp]) -> (Vec<String>, Vec<String>) {
    let (mut guid, mut bin) = (Vec::new(), Vec::new());
    for n in new {
        match baseline.iter().find(|b| b.component == n.component) {
            None => guid.push(format!(
                "component {}: not in the baseline's header",
                n.component
            )),
            Some(b) => {
                if b.guid != n.guid {
                    guid.push(format!(
                        "component {}: GUID {} in the baseline, {} now",
                        n.component, b.guid, n.guid
                    ));
                } else if b.sha256 != n.sha256 {
                    bin.push(format!(
                        "component {}: FMU SHA-256 {} in the baseline, {} now",
                        n.component,
                        short(&b.sha256),
                        short(&n.sha256)
                    ));
                }
            }
        }
    }
    for b in baseline {
        if !new.iter().any(|n| n.component == b.component) {
            guid.push(format!(
                "component {}: in the baseline, not in the run",
                b.component
            ));
        }
    }
    (guid, bin)
}

fn short(h: &str) -> &str {
    h.get(..12).unwrap_or(h)
}

/// How a worker ended.
enum Worker {
    Done,
    Failed { code: Option<i32>, stderr: String },
    TimedOut,
    Interrupted(&'static str),
}

/// Sends `sig` to the process group a worker leads (its own children with it).
#[cfg(unix)]
fn signal_group(child: &Child, sig: i32) {
    if let Ok(pid) = i32::try_from(child.id()) {
        // SAFETY: kill(2) has no memory effects; the group is our own unreaped child's.
        unsafe {
            libc::kill(-pid, sig);
        }
    }
}

/// Kills what is left of the worker's group and reaps the worker.
fn kill_and_reap(child: &mut Child) {
    #[cfg(unix)]
    signal_group(child, libc::SIGKILL);
    let _ = child.kill();
    let _ = child.wait();
}

/// The worker in its own process group (so that a timeout or a signal reaches the FMU
/// probes it starts too), and on Linux killed if this process dies first.
#[cfg(unix)]
fn own_group(cmd: &mut Command) {
    use std::os::unix::process::CommandExt;
    cmd.process_group(0);
    #[cfg(target_os = "linux")]
    {
        let parent = std::process::id() as libc::pid_t;
        // SAFETY: only async-signal-safe calls (prctl, getppid) between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(
                    libc::PR_SET_PDEATHSIG,
                    libc::SIGKILL as libc::c_ulong,
                    0,
                    0,
                    0,
                ) != 0
                {
                    return Err(std::io::Error::last_os_error());
                }
                // The parent may have died before prctl: then do not run at all.
                if libc::getppid() != parent {
                    return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
                }
                Ok(())
            });
        }
    }
}

/// The first and last 64 KiB of a worker's stderr (what the messages are taken from).
fn read_stderr(path: &Path) -> String {
    use std::io::{Read, Seek, SeekFrom};
    const PART: u64 = 64 * 1024;
    let Ok(mut f) = std::fs::File::open(path) else {
        return String::new();
    };
    let len = f.metadata().map_or(0, |m| m.len());
    let mut head = Vec::new();
    let _ = (&mut f).take(PART).read_to_end(&mut head);
    let mut text = String::from_utf8_lossy(&head).into_owned();
    if len > 2 * PART {
        let mut tail = Vec::new();
        if f.seek(SeekFrom::Start(len - PART)).is_ok() {
            let _ = f.take(PART).read_to_end(&mut tail);
        }
        text.push_str(&format!("\n[… {} bytes left out …]\n", len - 2 * PART));
        text.push_str(&String::from_utf8_lossy(&tail));
    } else if len > PART {
        let mut rest = Vec::new();
        let _ = f.take(PART).read_to_end(&mut rest);
        text.push_str(&String::from_utf8_lossy(&rest));
    }
    text
}

struct WorkerRun<'a> {
    exe: &'a Path,
    dir: &'a Path,
    args: &'a [String],
    deadline: Instant,
    stderr_path: &'a Path,
    tmpdir: &'a Path,
}

fn run_worker(w: &WorkerRun<'_>, opts: &Options) -> Result<Worker, RegressError> {
    let err_file = std::fs::File::create(w.stderr_path).map_err(|source| RegressError::Io {
        path: w.stderr_path.to_path_buf(),
        source,
    })?;
    let mut cmd = Command::new(w.exe);
    cmd.args(w.args)
        .current_dir(w.dir)
        .env("TMPDIR", w.tmpdir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err_file);
    #[cfg(unix)]
    own_group(&mut cmd);
    let mut child = cmd.spawn().map_err(|source| RegressError::Spawn {
        exe: w.exe.to_path_buf(),
        source,
    })?;
    let mut stopping: Option<(&'static str, Instant)> = None;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) => {}
            Err(source) => {
                kill_and_reap(&mut child);
                return Err(RegressError::Spawn {
                    exe: w.exe.to_path_buf(),
                    source,
                });
            }
        }
        match stopping {
            None => {
                if let Some(sig) = opts.interrupted() {
                    // Let the worker stop at its step boundary and clean up.
                    #[cfg(unix)]
                    signal_group(&child, libc::SIGTERM);
                    #[cfg(not(unix))]
                    let _ = child.kill();
                    stopping = Some((sig, Instant::now() + GRACE));
                } else if Instant::now() > w.deadline {
                    kill_and_reap(&mut child);
                    break None;
                }
            }
            Some((sig, until)) => {
                if Instant::now() > until {
                    kill_and_reap(&mut child);
                    return Ok(Worker::Interrupted(sig));
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    if let Some((sig, _)) = stopping {
        return Ok(Worker::Interrupted(sig));
    }
    let stderr = read_stderr(w.stderr_path);
    Ok(match status {
        None => Worker::TimedOut,
        Some(s) if s.success() => Worker::Done,
        Some(s) => {
            #[cfg(unix)]
            let code = {
                use std::os::unix::process::ExitStatusExt;
                s.code().or_else(|| s.signal().map(|g| -g))
            };
            #[cfg(not(unix))]
            let code = s.code();
            Worker::Failed { code, stderr }
        }
    })
}

/// `git rev-parse HEAD` of the suite's directory (with ` (dirty)` for local changes), if any.
pub fn git_commit(dir: &Path) -> Option<String> {
    let out = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(dir)
        .stderr(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let head = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let dirty = Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .current_dir(dir)
        .stderr(Stdio::null())
        .output()
        .ok()
        .is_some_and(|o| o.status.success() && !o.stdout.is_empty());
    Some(if dirty {
        format!("{head} (dirty)")
    } else {
        head
    })
}

fn tail(s: &str, lines: usize) -> String {
    let v: Vec<&str> = s.lines().collect();
    v[v.len().saturating_sub(lines)..].join("\n")
}

/// Why `--update` must not write `target` (a case's baseline), if it must not: a path on
/// the way that resolves outside the suite's folder, a symbolic link (neither written
/// through nor replaced), something other than a regular file, or a file that is not a
/// baseline (its first line is not `# baseline_case: …`).
fn refuse_bless(target: &Path, dir: &Path) -> Option<String> {
    match suite::resolve_existing(target) {
        Some(real) if real.starts_with(dir) => {}
        Some(real) => {
            return Some(format!(
                "{} resolves to {}, outside the suite's folder",
                target.display(),
                real.display()
            ))
        }
        None => return Some(format!("{} cannot be resolved", target.display())),
    }
    let Ok(m) = std::fs::symlink_metadata(target) else {
        return None;
    };
    if m.file_type().is_symlink() {
        return Some(format!(
            "{} is a symbolic link: --update neither writes through it nor replaces it",
            target.display()
        ));
    }
    if !m.is_file() {
        return Some(format!("{} is not a regular file", target.display()));
    }
    use std::io::Read;
    let mut head = Vec::new();
    let first_line_ok = std::fs::File::open(target)
        .and_then(|f| f.take(4096).read_to_end(&mut head))
        .is_ok()
        && head.starts_with(b"# baseline_case: ");
    (!first_line_ok).then(|| {
        format!(
            "{} exists and is not a baseline written by drape regress --update (its first line is not `# baseline_case: …`): not overwritten; remove it if it should be replaced",
            target.display()
        )
    })
}

/// Writes `new`'s CSV as the baseline with `# baseline_…` provenance lines in front,
/// staged beside it and renamed into place (never through a link).
fn bless(case: &Case, suite: &Suite, body: &str, args: &[String]) -> Result<(), String> {
    let target = suite.dir.join(&case.baseline);
    if let Some(why) = refuse_bless(&target, &suite.dir) {
        return Err(why);
    }
    if let Some(p) = target.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))?;
        // Created inside (checked above), and still inside now that it exists.
        if !std::fs::canonicalize(p).is_ok_and(|c| c.starts_with(&suite.dir)) {
            return Err(format!(
                "{} does not resolve inside the suite's folder",
                p.display()
            ));
        }
    }
    let mut text = format!(
        "# baseline_case: {}\n# baseline_made_by: drape {} regress --update\n# baseline_git_commit: {}\n# baseline_command: drape {}\n",
        case.name,
        env!("CARGO_PKG_VERSION"),
        git_commit(&suite.dir).unwrap_or_else(|| "none".into()),
        args.join(" ")
    );
    text.push_str(body);
    crate::output::write_atomic(&target, text.as_bytes()).map_err(|e| e.to_string())
}

/// A case's `.fmu` that is not where the suite says is looked for by file name in the
/// suite's `fmu_dirs`, then in `DRAPE_FMU_DIR` (as system files' FMUs are).
fn resolve_fmu(system: &Path, suite: &Suite) -> PathBuf {
    let is_fmu = system
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"));
    if !is_fmu || suite.dir.join(system).exists() {
        return system.to_path_buf();
    }
    let Some(file) = system.file_name() else {
        return system.to_path_buf();
    };
    let env: Vec<PathBuf> = std::env::var_os("DRAPE_FMU_DIR")
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default();
    // Workers run in the suite's directory: suite fmu_dirs stay relative to it, the
    // environment's are made absolute.
    let suite_dirs = suite
        .fmu_dirs
        .iter()
        .map(|d| d.join(file))
        .find(|p| suite.dir.join(p).is_file());
    suite_dirs
        .or_else(|| {
            env.iter()
                .map(|d| std::path::absolute(d.join(file)).unwrap_or_else(|_| d.join(file)))
                .find(|p| p.is_file())
        })
        .unwrap_or_else(|| system.to_path_buf())
}

/// Removes what an earlier run left at `p` (a link is removed, not followed).
fn remove_stale(p: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(p) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("{}: {e}", p.display())),
        Ok(m) if m.is_dir() => {
            std::fs::remove_dir_all(p).map_err(|e| format!("{}: {e}", p.display()))
        }
        Ok(_) => std::fs::remove_file(p).map_err(|e| format!("{}: {e}", p.display())),
    }
}

/// What the reading thread hands back: NEW's text and table, and the baseline (`Err`: why
/// there is none to compare with).
type ReadBack = (Result<(String, Table), String>, Result<Table, String>);

/// Reads NEW and the baseline (bounded) in a thread and waits for it until `deadline` or a
/// signal: a slow file system costs the case, not the suite.
fn read_within(
    output: &Path,
    baseline: &Path,
    deadline: Instant,
    opts: &Options,
) -> Result<ReadBack, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    let (output, baseline) = (output.to_path_buf(), baseline.to_path_buf());
    std::thread::spawn(move || {
        let new = crate::output::read_text_bounded(
            &output,
            compare::table::MAX_CSV_BYTES,
            "a result CSV",
        )
        .map_err(|e| e.to_string())
        .and_then(|text| {
            Table::parse(&output, &text)
                .map(|t| (text, t))
                .map_err(|e| e.to_string())
        });
        let base = match std::fs::symlink_metadata(&baseline) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!(
                "field `baseline`: {} does not exist (create it with --update)",
                baseline.display()
            )),
            _ => Table::read(&baseline).map_err(|e| format!("field `baseline`: {e}")),
        };
        let _ = tx.send((new, base));
    });
    loop {
        if let Some(sig) = opts.interrupted() {
            return Err(format!("interrupted by {sig} while reading the results"));
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(
                "reading the baseline and the worker's result took longer than the case's timeout"
                    .into(),
            );
        }
        match rx.recv_timeout(left.min(Duration::from_millis(50))) {
            Ok(r) => return Ok(r),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err("the thread reading the results ended without an answer".into())
            }
        }
    }
}

fn run_case(case: &Case, suite: &Suite, opts: &Options, work: &Path, tmp: &Path) -> CaseResult {
    let started = Instant::now();
    let deadline = started + Duration::from_secs_f64(case.timeout.min(1e9));
    let output = work.join("cases").join(format!("{}.csv", case.name));
    let mut r = CaseResult {
        name: case.name.clone(),
        status: Status::Error,
        summary: String::new(),
        details: String::new(),
        comparison: None,
        warnings: Vec::new(),
        seconds: 0.0,
        output: output.clone(),
        plots: Vec::new(),
    };
    let finish = |mut r: CaseResult| {
        r.seconds = started.elapsed().as_secs_f64();
        r
    };
    let stderr_path = work.join("cases").join(format!("{}.stderr", case.name));
    let plots = work.join("plots").join(&case.name);
    // What an earlier run left: only this run's worker output may be compared.
    for p in [
        &output,
        &crate::output::with_suffix(&output, ".partial"),
        &stderr_path,
        &plots,
    ] {
        if let Err(e) = remove_stale(p) {
            r.summary = format!("cannot remove the earlier run's file: {e}");
            return finish(r);
        }
    }
    let worker_tmp = tmp.join(&case.name);
    if let Err(e) = std::fs::create_dir_all(&worker_tmp) {
        r.summary = format!("{}: {e}", worker_tmp.display());
        return finish(r);
    }
    let mut case = case.clone();
    case.system = resolve_fmu(&case.system, suite);
    let case = &case;
    let mut args = case.run_args(&suite.fmu_dirs);
    let shown_args = args.clone();
    args.push("--quiet".into());
    args.push("-o".into());
    args.push(output.display().to_string());
    let w = WorkerRun {
        exe: &opts.exe,
        dir: &suite.dir,
        args: &args,
        deadline,
        stderr_path: &stderr_path,
        tmpdir: &worker_tmp,
    };
    let worker = run_worker(&w, opts);
    let _ = std::fs::remove_dir_all(&worker_tmp);
    match worker {
        Err(e) => {
            r.summary = e.to_string();
            return finish(r);
        }
        Ok(Worker::TimedOut) => {
            r.summary = format!(
                "worker killed after the case's timeout of {} s",
                case.timeout
            );
            return finish(r);
        }
        Ok(Worker::Interrupted(sig)) => {
            r.summary = format!("interrupted by {sig}: the worker was stopped");
            return finish(r);
        }
        Ok(Worker::Failed { code, stderr }) => {
            let last = stderr
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            let first = stderr
                .lines()
                .find(|l| l.starts_with("drape:"))
                .unwrap_or(last);
            r.summary = match code {
                Some(3) => format!(
                    "run failed mid-run: {}",
                    first
                        .trim_start_matches("drape: ")
                        .trim_start_matches("run failed: ")
                ),
                Some(1) => format!("bad case: {}", first.trim_start_matches("drape: ")),
                Some(c) if c < 0 => format!("worker crashed (signal {})", -c),
                Some(c) => format!("worker exited with status {c}: {first}"),
                None => "worker ended without a status".into(),
            };
            r.details = format!("$ drape {}\n{}", shown_args.join(" "), tail(&stderr, 30));
            return finish(r);
        }
        Ok(Worker::Done) => {}
    }
    // Deleted before the worker started: a regular file here now is the worker's.
    if !std::fs::symlink_metadata(&output).is_ok_and(|m| m.is_file()) {
        r.summary = format!(
            "the worker exited 0 but wrote no result at {}",
            output.display()
        );
        return finish(r);
    }
    let baseline_path = suite.dir.join(&case.baseline);
    let (new, baseline) = match read_within(&output, &baseline_path, deadline, opts) {
        Ok(x) => x,
        Err(e) => {
            r.summary = e;
            return finish(r);
        }
    };
    let (new_text, new) = match new {
        Ok(t) => t,
        Err(e) => {
            r.summary = format!("worker output unreadable: {e}");
            return finish(r);
        }
    };
    if let Some((_, why)) = new.incomplete() {
        // Never blessed: a run that did not complete is no baseline.
        r.summary = format!("the worker's result is incomplete: {why}");
        return finish(r);
    }
    let blessed = |mut r: CaseResult, was: String| {
        match bless(case, suite, &new_text, &shown_args) {
            Ok(()) => {
                r.status = Status::Updated;
                r.summary = format!("baseline written to {} ({was})", case.baseline.display());
            }
            Err(e) => {
                r.status = Status::Error;
                r.summary = format!("--update: {e} ({was})");
            }
        }
        finish(r)
    };
    let baseline = match baseline {
        Ok(b) => b,
        Err(msg) => {
            if opts.update {
                return blessed(r, format!("was: {msg}"));
            }
            r.summary = msg;
            return finish(r);
        }
    };
    let base_stamps = stamps(&baseline);
    let (guid, bin) = if base_stamps.is_empty() {
        r.warnings
            .push("the baseline has no FMU provenance (not written by drape)".into());
        (Vec::new(), Vec::new())
    } else {
        provenance_diff(&base_stamps, &stamps(&new))
    };
    let cmp = match compare::compare(&baseline, &new, &case.spec) {
        Ok(c) => c,
        Err(e) => {
            if opts.update {
                return blessed(r, format!("was: {e}"));
            }
            r.summary = format!("cannot compare: {e}");
            return finish(r);
        }
    };
    let mut details = compare::render(&cmp);
    if !cmp.reference_problems.is_empty() {
        // The baseline cannot vouch for anything: no verdict on the values.
        let why = format!("baseline unusable: {}", cmp.reference_problems.join("; "));
        r.comparison = Some(cmp);
        if opts.update {
            return blessed(r, format!("was: {why}"));
        }
        r.summary = why;
        r.details = details;
        return finish(r);
    }
    let failing: Vec<String> = cmp
        .problems()
        .cloned()
        .chain(cmp.failed_columns().map(|c| {
            format!(
                "{} (max |Δ| {:.3e} at t = {} s)",
                c.name,
                c.max_deviation,
                c.at.map_or("-".into(), |t| t.to_string())
            )
        }))
        .collect();
    let mut status = if cmp.passed() {
        Status::Pass
    } else {
        Status::Fail
    };
    let mut summary = if cmp.passed() {
        format!("{} columns within tolerance", cmp.columns.len())
    } else {
        let cols = cmp.failed_columns().count();
        format!(
            "{} of {} columns out of tolerance{}: {}",
            cols,
            cmp.columns.len(),
            match cmp.problems().count() {
                0 => String::new(),
                n => format!(", {n} problem(s) with the rows"),
            },
            failing.join(", ")
        )
    };
    if !guid.is_empty() || (!bin.is_empty() && case.binary_change == BinaryChange::Fail) {
        status = Status::Provenance;
        // Binary-only changes count here only under `binary_change = "fail"`.
        let counted: &[String] = if case.binary_change == BinaryChange::Fail {
            &bin
        } else {
            r.warnings.extend(bin.iter().cloned());
            &[]
        };
        let what: Vec<String> = guid.iter().chain(counted).cloned().collect();
        summary = format!(
            "baseline made by other FMUs ({}); values: {}",
            what.join("; "),
            if cmp.passed() {
                "within tolerance"
            } else {
                "out of tolerance"
            }
        );
        details = format!("{}\n\n{details}", what.join("\n"));
    } else if !bin.is_empty() {
        r.warnings.extend(bin.iter().cloned());
    }
    if opts.update && status != Status::Pass {
        r.comparison = Some(cmp);
        return blessed(r, format!("was {}", status.label()));
    }
    if !cmp.passed() {
        for col in cmp.failed_columns() {
            let title = format!("{}: {}", case.name, col.name);
            match compare::plot::column(&plots, &title, &baseline, &new, col) {
                Ok(p) => r.plots.push(p),
                Err(e) => details.push_str(&format!("\nplot: {e}")),
            }
        }
    }
    r.status = status;
    r.summary = summary;
    r.details = details;
    r.comparison = Some(cmp);
    finish(r)
}

/// Where each file the run writes goes, checked before anything runs: none may be a
/// baseline or the suite file (resolved, links followed), and the JUnit path must not be a
/// folder or other non-regular file.
fn check_outputs(
    suite: &Suite,
    work: Option<&Path>,
    junit: Option<&Path>,
) -> Result<(), RegressError> {
    let inputs: Vec<(PathBuf, String)> = suite
        .cases
        .iter()
        .filter_map(|c| {
            let p = suite.dir.join(&c.baseline);
            suite::resolve_existing(&p).map(|r| (r, format!("the baseline of case {:?}", c.name)))
        })
        .chain(suite::resolve_existing(&suite.path).map(|p| (p, "the suite file".to_string())))
        .collect();
    let hit = |p: &Path, whole_tree: bool| {
        inputs
            .iter()
            .find(|(i, _)| if whole_tree { i.starts_with(p) } else { i == p })
    };
    if let Some(w) = work {
        let real = suite::resolve_existing(w).unwrap_or_else(|| w.to_path_buf());
        for (sub, tree) in [
            ("cases", true),
            ("plots", true),
            ("report.md", false),
            ("report.html", false),
        ] {
            // Resolved itself: `cases` may be a link to the baselines' folder.
            let at = suite::resolve_existing(&w.join(sub)).unwrap_or_else(|| real.join(sub));
            if let Some((_, what)) = hit(&at, tree) {
                return Err(RegressError::Output {
                    option: "--report",
                    path: w.to_path_buf(),
                    message: format!(
                        "its {sub} would overwrite {what}: choose a folder that holds no baseline there"
                    ),
                });
            }
        }
        if let Ok(m) = std::fs::metadata(w) {
            if !m.is_dir() {
                return Err(RegressError::Output {
                    option: "--report",
                    path: w.to_path_buf(),
                    message: "exists and is not a folder".into(),
                });
            }
        }
    }
    if let Some(j) = junit {
        let parent = j.parent().filter(|p| !p.as_os_str().is_empty());
        if let Some(m) = parent.and_then(|p| std::fs::metadata(p).ok()) {
            if !m.is_dir() {
                return Err(RegressError::Output {
                    option: "--junit",
                    path: j.to_path_buf(),
                    message: "its parent is not a folder".into(),
                });
            }
        }
        if let Ok(m) = std::fs::metadata(j) {
            if !m.is_file() {
                return Err(RegressError::Output {
                    option: "--junit",
                    path: j.to_path_buf(),
                    message:
                        "exists and is not a regular file (a folder?): the JUnit report is a file"
                            .into(),
                });
            }
        }
        let real = suite::resolve_existing(j).unwrap_or_else(|| j.to_path_buf());
        let in_report = work.and_then(suite::resolve_existing).is_some_and(|w| {
            ["report.md", "report.html"]
                .iter()
                .any(|f| real == w.join(f))
        });
        if let Some((_, what)) = hit(&real, false) {
            return Err(RegressError::Output {
                option: "--junit",
                path: j.to_path_buf(),
                message: format!("would overwrite {what}"),
            });
        }
        if in_report {
            return Err(RegressError::Output {
                option: "--junit",
                path: j.to_path_buf(),
                message: "is one of --report's own files".into(),
            });
        }
    }
    Ok(())
}

/// Runs the suite's (filtered) cases on `opts.jobs` workers; results in suite order.
/// `on_done` is called as each case finishes (for the console). Relative paths (the
/// suite's folder, `report_dir`, `junit`) are made absolute here, once.
pub fn run(
    suite: &Suite,
    opts: &Options,
    on_done: &(dyn Fn(&CaseResult) + Sync),
) -> Result<Outcome, RegressError> {
    let mut suite = suite.clone();
    suite.check_paths()?;
    let suite = &suite;
    let abs = |p: &Path| {
        std::path::absolute(p).map_err(|source| RegressError::Io {
            path: p.to_path_buf(),
            source,
        })
    };
    let mut opts = opts.clone();
    opts.report_dir = opts.report_dir.as_deref().map(abs).transpose()?;
    opts.junit = opts.junit.as_deref().map(abs).transpose()?;
    let opts = &opts;
    let cases: Vec<&Case> = suite
        .cases
        .iter()
        .filter(|c| {
            opts.filter
                .as_deref()
                .is_none_or(|p| suite::matches(p, &c.name))
        })
        .collect();
    if cases.is_empty() {
        return Err(RegressError::NoCase(
            opts.filter.clone().unwrap_or_default(),
        ));
    }
    check_outputs(suite, opts.report_dir.as_deref(), opts.junit.as_deref())?;
    let tempdir = |what: &str| {
        tempfile::Builder::new()
            .prefix(what)
            .tempdir()
            .map_err(|source| RegressError::Io {
                path: std::env::temp_dir(),
                source,
            })
    };
    // The workers' TMPDIR: whatever a killed worker leaves there goes with this folder.
    let tmp = tempdir("drape-regress-tmp-")?;
    let temp;
    let work = match &opts.report_dir {
        Some(d) => d.clone(),
        None => {
            temp = tempdir("drape-regress-")?;
            temp.path().to_path_buf()
        }
    };
    let cases_dir = work.join("cases");
    std::fs::create_dir_all(&cases_dir).map_err(|source| RegressError::Io {
        path: cases_dir.clone(),
        source,
    })?;
    // Created now: check again where they really are (a link made meanwhile).
    check_outputs(suite, Some(&work), opts.junit.as_deref())?;
    // An earlier run's reports must not pass for this run's if this one is cut short.
    let stale: Vec<PathBuf> = [work.join("report.md"), work.join("report.html")]
        .into_iter()
        .chain(opts.junit.clone())
        .collect();
    for p in &stale {
        if std::fs::symlink_metadata(p).is_ok_and(|m| !m.is_dir()) {
            std::fs::remove_file(p).map_err(|source| RegressError::Io {
                path: p.clone(),
                source,
            })?;
        }
    }
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; cases.len()]);
    let jobs = opts.jobs.clamp(1, cases.len());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                if opts.interrupted().is_some() {
                    break;
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(k) else { break };
                let r = run_case(case, suite, opts, &work, tmp.path());
                on_done(&r);
                if let Ok(mut v) = results.lock() {
                    v[k] = Some(r);
                }
            });
        }
    });
    let interrupted = opts.interrupted();
    let results: Vec<CaseResult> = results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .zip(&cases)
        .map(|(r, c)| {
            r.unwrap_or_else(|| CaseResult {
                name: c.name.clone(),
                status: Status::Error,
                summary: format!(
                    "not run: interrupted by {}",
                    interrupted.unwrap_or("a signal")
                ),
                details: String::new(),
                comparison: None,
                warnings: Vec::new(),
                seconds: 0.0,
                output: work.join("cases").join(format!("{}.csv", c.name)),
                plots: Vec::new(),
            })
        })
        .collect();
    let outcome = Outcome {
        suite: suite.name.clone(),
        results,
        seconds: started.elapsed().as_secs_f64(),
        report_dir: work.clone(),
        interrupted,
    };
    if opts.report_dir.is_some() {
        report::write(&outcome, &work)?;
    }
    Ok(outcome)
}

/// The console summary after all cases.
pub fn render(o: &Outcome) -> String {
    let mut s = String::new();
    for r in o.results.iter().filter(|r| !r.status.ok()) {
        s.push_str(&format!(
            "\n=== {} {}: {}\n",
            r.status.label(),
            r.name,
            r.summary
        ));
        if !r.details.is_empty() {
            s.push_str(&r.details);
            if !r.details.ends_with('\n') {
                s.push('\n');
            }
        }
        for p in &r.plots {
            s.push_str(&format!("plot: {}\n", p.display()));
        }
    }
    let warned = o.results.iter().filter(|r| !r.warnings.is_empty()).count();
    if warned > 0 {
        // The same FMU change shows in many cases: each message once, with its count.
        let mut seen: Vec<(&str, usize)> = Vec::new();
        for w in o.results.iter().flat_map(|r| &r.warnings) {
            match seen.iter_mut().find(|(m, _)| *m == w) {
                Some(e) => e.1 += 1,
                None => seen.push((w, 1)),
            }
        }
        s.push_str(&format!(
            "\nnote: {warned} case(s) ran other FMU binaries than their baselines' (tolerated: binary_change = \"warn\") or have a baseline without provenance:\n"
        ));
        for (m, n) in seen {
            s.push_str(&format!("  {m} ({n} case(s))\n"));
        }
    }
    s.push_str(&format!("\n{}: {}\n", o.suite, o.tally()));
    if let Some(sig) = o.interrupted {
        s.push_str(&format!(
            "interrupted by {sig}: running workers were stopped, no further case was started; this is no verdict\n"
        ));
    }
    s
}

/// One console line per finished case.
pub fn line(r: &CaseResult) -> String {
    format!(
        "{:<12} {:<28} {:>6.1} s  {}",
        r.status.label(),
        r.name,
        r.seconds,
        r.summary
    )
}
