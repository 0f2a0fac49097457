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

pub mod cli;
pub mod junit;
pub mod report;
pub mod suite;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::compare::{self, Comparison, Table};
pub use suite::{BinaryChange, Case, Suite};

#[derive(Debug, thiserror::Error)]
pub enum RegressError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {what}: {message}", path.display())]
    Suite {
        path: PathBuf,
        what: String,
        message: String,
    },
    #[error("--filter {0:?} matches no case")]
    NoCase(String),
    #[error("cannot start the worker {}: {source}", exe.display())]
    Spawn {
        exe: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Compare(#[from] compare::CompareError),
}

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

/// A case's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Pass,
    /// Values out of tolerance.
    Fail,
    /// The baseline came from other FMUs (GUID, or binary with `binary_change = "fail"`).
    Provenance,
    /// The worker failed (FMU error, crash, timeout, bad case) or the baseline is unusable.
    Error,
    /// `--update` wrote the baseline.
    Updated,
}

impl Status {
    pub fn label(&self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "FAIL",
            Status::Provenance => "CHANGED-FMU",
            Status::Error => "ERROR",
            Status::Updated => "updated",
        }
    }
    pub fn ok(&self) -> bool {
        matches!(self, Status::Pass | Status::Updated)
    }
}

/// Everything about one case's run.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub name: String,
    pub status: Status,
    /// One line for the console.
    pub summary: String,
    /// Details: the comparison table, the worker's stderr, provenance differences.
    pub details: String,
    pub comparison: Option<Comparison>,
    /// Binary changes tolerated by `binary_change = "warn"`.
    pub warnings: Vec<String>,
    pub seconds: f64,
    /// The worker's CSV.
    pub output: PathBuf,
    pub plots: Vec<PathBuf>,
}

/// The whole run.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub suite: String,
    pub results: Vec<CaseResult>,
    pub seconds: f64,
    pub report_dir: PathBuf,
}

impl Outcome {
    pub fn count(&self, s: &Status) -> usize {
        self.results.iter().filter(|r| &r.status == s).count()
    }

    /// "N cases: … passed, … failed, … errors, … changed FMU, … updated (T s)", as the
    /// console and the Markdown report both print it.
    pub fn tally(&self) -> String {
        format!(
            "{} cases: {} passed, {} failed, {} errors, {} changed FMU, {} updated ({:.1} s)",
            self.results.len(),
            self.count(&Status::Pass),
            self.count(&Status::Fail),
            self.count(&Status::Error),
            self.count(&Status::Provenance),
            self.count(&Status::Updated),
            self.seconds
        )
    }
    pub fn passed(&self) -> bool {
        self.results.iter().all(|r| r.status.ok())
    }
}

/// How a worker ended.
enum Worker {
    Done,
    Failed { code: Option<i32>, stderr: String },
    TimedOut,
}

fn run_worker(
    exe: &Path,
    dir: &Path,
    args: &[String],
    timeout: f64,
    stderr_path: &Path,
) -> Result<Worker, RegressError> {
    let err_file = std::fs::File::create(stderr_path).map_err(|source| RegressError::Io {
        path: stderr_path.to_path_buf(),
        source,
    })?;
    let mut child = Command::new(exe)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err_file)
        .spawn()
        .map_err(|source| RegressError::Spawn {
            exe: exe.to_path_buf(),
            source,
        })?;
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) => {}
            Err(source) => {
                return Err(RegressError::Spawn {
                    exe: exe.to_path_buf(),
                    source,
                })
            }
        }
        if start.elapsed().as_secs_f64() > timeout {
            // Our own child, by its handle.
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = std::fs::read_to_string(stderr_path).unwrap_or_default();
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

/// Writes `new`'s CSV as the baseline with `# baseline_…` provenance lines in front.
fn bless(case: &Case, suite: &Suite, new_csv: &Path, args: &[String]) -> Result<(), RegressError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RegressError::Io { path, source }
    };
    let body = std::fs::read_to_string(new_csv).map_err(io(new_csv))?;
    let target = suite.dir.join(&case.baseline);
    if let Some(p) = target.parent() {
        std::fs::create_dir_all(p).map_err(io(p))?;
    }
    let mut text = format!(
        "# baseline_case: {}\n# baseline_made_by: drape {} regress --update\n# baseline_git_commit: {}\n# baseline_command: drape {}\n",
        case.name,
        env!("CARGO_PKG_VERSION"),
        git_commit(&suite.dir).unwrap_or_else(|| "none".into()),
        args.join(" ")
    );
    text.push_str(&body);
    std::fs::write(&target, text).map_err(io(&target))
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

fn run_case(case: &Case, suite: &Suite, opts: &Options, work: &Path) -> CaseResult {
    let started = Instant::now();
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
    let mut case = case.clone();
    case.system = resolve_fmu(&case.system, suite);
    let case = &case;
    let mut args = case.run_args(&suite.fmu_dirs);
    let shown_args = args.clone();
    args.push("--quiet".into());
    args.push("-o".into());
    args.push(output.display().to_string());
    let stderr_path = work.join("cases").join(format!("{}.stderr", case.name));
    match run_worker(&opts.exe, &suite.dir, &args, case.timeout, &stderr_path) {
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
    let new = match Table::read(&output) {
        Ok(t) => t,
        Err(e) => {
            r.summary = format!("worker output unreadable: {e}");
            return finish(r);
        }
    };
    let baseline_path = suite.dir.join(&case.baseline);
    let baseline = if baseline_path.exists() {
        Table::read(&baseline_path).map_err(|e| format!("field `baseline`: {e}"))
    } else {
        Err(format!(
            "field `baseline`: {} does not exist (create it with --update)",
            baseline_path.display()
        ))
    };
    let blessed = |mut r: CaseResult, was: String| {
        match bless(case, suite, &output, &shown_args) {
            Ok(()) => {
                r.status = Status::Updated;
                r.summary = format!("baseline written to {} ({was})", case.baseline.display());
            }
            Err(e) => {
                r.status = Status::Error;
                r.summary = format!("--update: {e}");
            }
        }
        finish(r)
    };
    let baseline = match baseline {
        Ok(b) => b,
        Err(msg) => {
            if opts.update {
                return blessed(r, "it had none".into());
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
    let failing: Vec<String> = cmp
        .failed_columns()
        .map(|c| {
            format!(
                "{} (max |Δ| {:.3e} at t = {} s)",
                c.name,
                c.max_deviation,
                c.at.map_or("-".into(), |t| t.to_string())
            )
        })
        .collect();
    let mut details = compare::render(&cmp);
    let mut status = if cmp.passed() {
        Status::Pass
    } else {
        Status::Fail
    };
    let mut summary = if cmp.passed() {
        format!("{} columns within tolerance", cmp.columns.len())
    } else {
        format!(
            "{} of {} columns out of tolerance: {}",
            failing.len(),
            cmp.columns.len(),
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
        let dir = work.join("plots").join(&case.name);
        for col in cmp.failed_columns() {
            let title = format!("{}: {}", case.name, col.name);
            match compare::plot::column(&dir, &title, &baseline, &new, col) {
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

/// Runs the suite's (filtered) cases on `opts.jobs` workers; results in suite order.
/// `on_done` is called as each case finishes (for the console).
pub fn run(
    suite: &Suite,
    opts: &Options,
    on_done: &(dyn Fn(&CaseResult) + Sync),
) -> Result<Outcome, RegressError> {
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
    let temp;
    let work = match &opts.report_dir {
        Some(d) => d.clone(),
        None => {
            temp = tempfile::tempdir().map_err(|source| RegressError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
            temp.path().to_path_buf()
        }
    };
    let cases_dir = work.join("cases");
    std::fs::create_dir_all(&cases_dir).map_err(|source| RegressError::Io {
        path: cases_dir.clone(),
        source,
    })?;
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; cases.len()]);
    let jobs = opts.jobs.clamp(1, cases.len());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(k) else { break };
                let r = run_case(case, suite, opts, &work);
                on_done(&r);
                if let Ok(mut v) = results.lock() {
                    v[k] = Some(r);
                }
            });
        }
    });
    let results: Vec<CaseResult> = results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect();
    let outcome = Outcome {
        suite: suite.name.clone(),
        results,
        seconds: started.elapsed().as_secs_f64(),
        report_dir: work.clone(),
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
