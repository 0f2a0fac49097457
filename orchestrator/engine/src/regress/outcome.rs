//! The verdicts: one per case and the whole run's, which every printer (console, Markdown,
//! JUnit) reads.

use std::path::PathBuf;

use crate::compare::Comparison;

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
    /// The signal that stopped the run, if one did (its unfinished cases are errors).
    pub interrupted: Option<&'static str>,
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
        self.interrupted.is_none() && self.results.iter().all(|r| r.status.ok())
    }
}
