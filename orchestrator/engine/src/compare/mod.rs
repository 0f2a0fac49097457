//! `drape compare`: one result CSV against a reference, column by column
//! (`docs/regression.md`).
//!
//! Two ways to compare a column (the [`Tolerance`] says which):
//! * **point-wise**: `|new − ref| ≤ atol + rtol·|ref|` row by row. The two files must have
//!   the same time grid (times equal to 1e-9 of the time span): a reference row without a
//!   NEW row at its time, or a NEW row at a time the reference lacks, fails the comparison,
//!   and the verdict says which rows.
//! * **tube** ([`tube`], csv-compare's algorithm): every NEW sample, at its own time, must
//!   lie in the band swept by a rectangle of `±dx` s × `±dy` around the reference polyline.
//!   NEW may have another grid, but every reference row needs a NEW sample within
//!   `max(dx, the reference's step there)`, NEW must reach both ends to within `dx`, and a
//!   NEW sample farther than `dx` outside the reference's time range fails.
//!
//! Either way a non-finite reference value (NaN, ±inf) passes only where NEW holds the same
//! value at the same time. Both files' `# status:` lines are read ([`Table::incomplete`]):
//! an incomplete file fails the comparison unless [`Spec::allow_partial`], which compares
//! the time range both files cover. A reference of one row fails: it checks nothing.

pub mod cli;
pub mod plot;
pub mod table;
pub mod tube;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

pub use table::{RunStatus, Table};
pub use tube::TubeSize;

/// Everything that can go wrong reading or comparing result files (not a failed comparison:
/// that is a [`ColumnReport`] with `passed == false`).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Refused by the bounded reader (not a regular file, too large) or unreadable.
    #[error(transparent)]
    Input(#[from] crate::output::OutputError),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
    #[error("{}: no column line or no data rows", path.display())]
    Empty { path: PathBuf },
    #[error("{} line {line}: column {column:?}: {text:?} is not a number", path.display())]
    Parse {
        path: PathBuf,
        line: u64,
        column: String,
        text: String,
    },
    #[error("{} line {line}: time {time} is before the previous row's {previous}", path.display())]
    TimeOrder {
        path: PathBuf,
        line: u64,
        time: f64,
        previous: f64,
    },
    #[error("{} line {line}: a second row at time {time} (two rows at one time are refused: which one is compared would hide the other)", path.display())]
    DuplicateTime { path: PathBuf, line: u64, time: f64 },
    #[error("{}: column {column:?} appears twice (columns {first} and {second}): which one would be compared?", path.display())]
    DuplicateColumn {
        path: PathBuf,
        column: String,
        first: usize,
        second: usize,
    },
    #[error("{} line {line}: rows after the status line \"# status: {status}\" (a status line ends a file)", path.display())]
    AfterStatus {
        path: PathBuf,
        line: u64,
        status: String,
    },
    #[error("{}: no column {column:?} (columns: {available})", path.display())]
    MissingColumn {
        path: PathBuf,
        column: String,
        available: String,
    },
    #[error("{}: column {column:?} is not numeric (line {line}: {text:?})", path.display())]
    NonNumeric {
        path: PathBuf,
        column: String,
        line: u64,
        text: String,
    },
    #[error("{}: no numeric columns to compare", path.display())]
    NoColumns { path: PathBuf },
    #[error("tolerance for {column:?}: {message}")]
    Tolerance { column: String, message: String },
    #[error("plot {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
}

/// How one column is compared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
    /// `Some(tol)`: tube mode with csv-compare's relative size `tol` (its `dy` gets `atol`
    /// added; `rtol` is not used).
    pub tube: Option<f64>,
    /// Tube half-width in seconds instead of `tol·(time span)`.
    pub tube_width: Option<f64>,
}

impl Default for Tolerance {
    /// Point-wise, `rtol = 1e-6`, `atol = 1e-12`: a rerun of the same binaries on the same
    /// machine is bit-identical, so anything beyond rounding is a change.
    fn default() -> Self {
        Tolerance {
            rtol: 1e-6,
            atol: 1e-12,
            tube: None,
            tube_width: None,
        }
    }
}

impl Tolerance {
    /// Rejects negative or non-finite tolerances.
    pub fn check(&self, column: &str) -> Result<(), CompareError> {
        let bad = |what: &str, v: f64| CompareError::Tolerance {
            column: column.to_string(),
            message: format!("{what} = {v} must be finite and >= 0"),
        };
        for (what, v) in [("rtol", Some(self.rtol)), ("atol", Some(self.atol))]
            .into_iter()
            .chain([("tube", self.tube), ("tube_width", self.tube_width)])
        {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(bad(what, v));
                }
            }
        }
        Ok(())
    }

    /// A short description for reports: `rtol 1e-6 atol 1e-12` or `tube 0.002 (±0.2 s, ±0.01)`.
    pub fn describe(&self, size: Option<TubeSize>) -> String {
        match (self.tube, size) {
            (Some(_), Some(s)) => format!("tube ±{:.3e} s ±{:.3e}", s.dx, s.dy),
            (Some(t), None) => format!("tube {t:e}"),
            _ => format!("rtol {:e} atol {:e}", self.rtol, self.atol),
        }
    }
}

/// What to compare: the columns (empty: every numeric column of the reference) and their
/// tolerances.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Spec {
    pub columns: Vec<String>,
    pub default: Tolerance,
    /// Per-column overrides of `default`.
    pub per_column: Vec<(String, Tolerance)>,
    /// An incomplete file (failed status, a drape CSV without status) is not by itself a
    /// failure: the time range both files cover is compared, and the verdict says so.
    pub allow_partial: bool,
}

impl Spec {
    pub fn tolerance(&self, column: &str) -> Tolerance {
        self.per_column
            .iter()
            .find(|(c, _)| c == column)
            .map_or(self.default, |(_, t)| *t)
    }
}

/// How the time grids compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grid {
    /// Same times: compared row by row, no interpolation.
    Equal,
    /// Different times: point-wise columns compare the rows at common times and fail for
    /// the others; the tube is evaluated at NEW's times.
    Different,
}

/// Rows of one file (0-based data row index and time).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rows(pub Vec<(usize, f64)>);

impl Rows {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// `rows 101–601 (t = 10 … 60 s)`: 1-based row numbers as runs, at most four of them.
    pub fn describe(&self) -> String {
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for &(k, _) in &self.0 {
            match runs.last_mut() {
                Some(r) if r.1 + 1 == k => r.1 = k,
                _ => runs.push((k, k)),
            }
        }
        let mut parts: Vec<String> = runs
            .iter()
            .take(4)
            .map(|&(a, b)| {
                if a == b {
                    format!("{}", a + 1)
                } else {
                    format!("{}–{}", a + 1, b + 1)
                }
            })
            .collect();
        if runs.len() > 4 {
            parts.push(format!("and {} more runs", runs.len() - 4));
        }
        let word = if self.0.len() == 1 { "row" } else { "rows" };
        let times = match (self.0.first(), self.0.last()) {
            (Some(a), Some(b)) if self.0.len() > 1 => format!("t = {} … {} s", a.1, b.1),
            (Some(a), _) => format!("t = {} s", a.1),
            _ => String::new(),
        };
        format!("{word} {} ({times})", parts.join(", "))
    }
}

/// One column's verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnReport {
    pub name: String,
    pub tolerance: Tolerance,
    pub tube: Option<TubeSize>,
    pub passed: bool,
    /// Largest `|new − ref|` (at the compared times) and its time.
    pub max_deviation: f64,
    pub at: Option<f64>,
    /// Largest amount by which a point exceeds what is allowed (point-wise: `|Δ|` minus the
    /// allowed `atol + rtol·|ref|`; tube: distance outside the tube), and its time; 0 if none.
    pub worst_excess: f64,
    pub worst_at: Option<f64>,
    /// Points compared and points that failed.
    pub points: usize,
    pub failed_points: usize,
    /// First failing time.
    pub first_failure: Option<f64>,
    /// Tube: reference rows NEW has no sample near (see the module documentation).
    pub missing: Rows,
    /// Tube: NEW rows farther than `dx` outside the reference's time range.
    pub extra: Rows,
    /// Why a column fails apart from values (rows missing or past the reference, a
    /// non-finite reference value NEW does not match, a tube that cannot be sized).
    pub note: Option<String>,
}

/// The result of comparing two files.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub reference: PathBuf,
    pub new: PathBuf,
    pub grid: Grid,
    pub reference_rows: usize,
    pub new_rows: usize,
    pub columns: Vec<ColumnReport>,
    /// Numeric columns of NEW not in the reference (not compared).
    pub extra: Vec<String>,
    /// Why the reference cannot vouch for anything (incomplete, one row): each fails.
    pub reference_problems: Vec<String>,
    /// Why NEW is not a complete run: each fails.
    pub new_problems: Vec<String>,
    /// Point-wise columns: rows of one file without a row at the same time in the other
    /// (each fails).
    pub row_problems: Vec<String>,
    /// What was not compared and why (`--allow-partial`).
    pub notes: Vec<String>,
    /// A file is incomplete in a way [`Spec::allow_partial`] would accept.
    pub allow_partial_applies: bool,
}

impl Comparison {
    pub fn passed(&self) -> bool {
        self.reference_problems.is_empty()
            && self.new_problems.is_empty()
            && self.row_problems.is_empty()
            && self.columns.iter().all(|c| c.passed)
    }
    /// Every file-level reason for failing, one line each.
    pub fn problems(&self) -> impl Iterator<Item = &String> {
        self.reference_problems
            .iter()
            .chain(&self.new_problems)
            .chain(&self.row_problems)
    }
    pub fn failed_columns(&self) -> impl Iterator<Item = &ColumnReport> {
        self.columns.iter().filter(|c| !c.passed)
    }
}

/// Are the two time grids the same (to 1e-9 of the span, which absorbs fmpy's
/// `0.30000000000000004` against drape's `0.3`)?
pub fn equal_grids(a: &[f64], b: &[f64]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let span = match (a.first(), a.last()) {
        (Some(x), Some(y)) => (y - x).abs().max(f64::MIN_POSITIVE),
        _ => return true,
    };
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9 * span)
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

struct Acc {
    max_dev: f64,
    at: Option<f64>,
    excess: f64,
    excess_at: Option<f64>,
    points: usize,
    failed: usize,
    first: Option<f64>,
}

impl Acc {
    fn new() -> Acc {
        Acc {
            max_dev: 0.0,
            at: None,
            excess: 0.0,
            excess_at: None,
            points: 0,
            failed: 0,
            first: None,
        }
    }
    /// `dev`: |Δ| (NaN = NaN mismatch; `None`: no reference value to measure it from),
    /// `excess`: beyond what is allowed (> 0 or NaN fails).
    fn add(&mut self, t: f64, dev: Option<f64>, excess: f64) {
        self.points += 1;
        if let Some(dev) = dev {
            let dev = if dev.is_nan() { f64::INFINITY } else { dev };
            if dev > self.max_dev {
                self.max_dev = dev;
                self.at = Some(t);
            }
        }
        let excess = if excess.is_nan() {
            f64::INFINITY
        } else {
            excess
        };
        if excess > 0.0 {
            self.failed += 1;
            self.first.get_or_insert(t);
            if excess > self.excess {
                self.excess = excess;
                self.excess_at = Some(t);
            }
        }
    }
}

/// Two times are the same row when they differ by at most this (1e-9 of the files' joint
/// time span, which absorbs fmpy's `0.30000000000000004` against drape's `0.3`).
fn time_eps(a: &[f64], b: &[f64]) -> f64 {
    let lo = a[0].min(b[0]);
    let hi = a[a.len() - 1].max(b[b.len() - 1]);
    1e-9 * (hi - lo).abs().max(f64::MIN_POSITIVE)
}

/// Rows of `a` and `b` at the same times; rows of `a` without a partner; rows of `b`
/// without one. Both increasing.
fn align(a: &[f64], b: &[f64], eps: f64) -> (Vec<(usize, usize)>, Rows, Rows) {
    let (mut pairs, mut only_a, mut only_b) = (Vec::new(), Vec::new(), Vec::new());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if i == a.len() {
            only_b.push((j, b[j]));
            j += 1;
        } else if j == b.len() {
            only_a.push((i, a[i]));
            i += 1;
        } else if (a[i] - b[j]).abs() <= eps {
            pairs.push((i, j));
            i += 1;
            j += 1;
        } else if a[i] < b[j] {
            only_a.push((i, a[i]));
            i += 1;
        } else {
            only_b.push((j, b[j]));
            j += 1;
        }
    }
    (pairs, Rows(only_a), Rows(only_b))
}

/// The row of `t` (increasing) at time `x` to within `eps`.
fn row_at(t: &[f64], x: f64, eps: f64) -> Option<usize> {
    let i = t.partition_point(|&v| v < x - eps);
    (i < t.len() && (t[i] - x).abs() <= eps).then_some(i)
}

/// Distance from `x` to the nearest time of `t` (increasing, not empty).
fn nearest(t: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&v| v < x);
    let after = t.get(i).map_or(f64::INFINITY, |v| v - x);
    let before = i.checked_sub(1).map_or(f64::INFINITY, |k| x - t[k]);
    after.min(before)
}

/// Compares the columns of `spec` (or all of the reference's numeric columns).
pub fn compare(reference: &Table, new: &Table, spec: &Spec) -> Result<Comparison, CompareError> {
    let names: Vec<String> = if spec.columns.is_empty() {
        reference
            .numeric_names()
            .into_iter()
            .map(str::to_string)
            .collect()
    } else {
        spec.columns.clone()
    };
    if names.is_empty() {
        return Err(CompareError::NoColumns {
            path: reference.path.clone(),
        });
    }
    for name in &names {
        spec.tolerance(name).check(name)?;
        reference.column(name)?;
        new.column(name)?;
    }
    let (mut reference_problems, mut new_problems, mut notes) =
        (Vec::new(), Vec::new(), Vec::new());
    let mut allow_partial_applies = false;
    // Incomplete files: failures, or with allow_partial the range both cover.
    let eps = time_eps(&reference.time, &new.time);
    let (mut r_tab, mut n_tab) = (
        std::borrow::Cow::Borrowed(reference),
        std::borrow::Cow::Borrowed(new),
    );
    for (who, t, problems) in [
        ("the reference", reference, &mut reference_problems),
        ("NEW", new, &mut new_problems),
    ] {
        let Some((acceptable, why)) = t.incomplete() else {
            continue;
        };
        if !(spec.allow_partial && acceptable) {
            allow_partial_applies |= acceptable;
            problems.push(format!("{who} {}: {why}", t.path.display()));
            continue;
        }
        let end = t.time[t.time.len() - 1];
        notes.push(format!(
            "--allow-partial: {who} is incomplete ({why}); compared up to its last row at t = {end} s"
        ));
        if std::ptr::eq(t, reference) {
            n_tab = std::borrow::Cow::Owned(n_tab.until(end + eps));
        } else {
            r_tab = std::borrow::Cow::Owned(r_tab.until(end + eps));
        }
    }
    let (reference_t, new_t) = (&*r_tab, &*n_tab);
    if reference_t.time.len() < 2 {
        reference_problems.push(format!(
            "the reference {} has {} row (t = {} s): a single row checks nothing",
            reference.path.display(),
            reference_t.time.len(),
            reference_t.time[0]
        ));
    }
    let grid = if equal_grids(&reference_t.time, &new_t.time) {
        Grid::Equal
    } else {
        Grid::Different
    };
    let (pairs, only_ref, only_new) = align(&reference_t.time, &new_t.time, eps);
    let mut row_problems = Vec::new();
    let pointwise: Vec<&str> = names
        .iter()
        .filter(|n| spec.tolerance(n).tube.is_none())
        .map(String::as_str)
        .collect();
    if !pointwise.is_empty() {
        if !only_ref.is_empty() {
            row_problems.push(format!(
                "NEW has no row at {} of the reference's {} times: reference {} (point-wise columns need the same time grid)",
                only_ref.len(),
                reference_t.time.len(),
                only_ref.describe()
            ));
        }
        if !only_new.is_empty() {
            row_problems.push(format!(
                "NEW has {} rows at times the reference does not have: NEW {} (point-wise columns need the same time grid)",
                only_new.len(),
                only_new.describe()
            ));
        }
    }
    let mut columns = Vec::with_capacity(names.len());
    for name in &names {
        let tol = spec.tolerance(name);
        let r = reference_t.column(name)?;
        let n = new_t.column(name)?;
        columns.push(match tol.tube {
            None => pointwise_column(name, (&reference_t.time, r), n, &pairs, tol),
            Some(rel) => tube_column(
                name,
                (&reference_t.time, r),
                (&new_t.time, n),
                rel,
                tol,
                grid,
                eps,
            ),
        });
    }
    let extra = new
        .numeric_names()
        .into_iter()
        .filter(|n| !reference.names.iter().any(|r| r == n))
        .map(str::to_string)
        .collect();
    Ok(Comparison {
        reference: reference.path.clone(),
        new: new.path.clone(),
        grid,
        reference_rows: reference.time.len(),
        new_rows: new.time.len(),
        columns,
        extra,
        reference_problems,
        new_problems,
        row_problems,
        notes,
        allow_partial_applies,
    })
}

fn report(
    name: &str,
    tol: Tolerance,
    size: Option<TubeSize>,
    acc: Acc,
    missing: Rows,
    extra: Rows,
    notes: Vec<String>,
) -> ColumnReport {
    let note = (!notes.is_empty()).then(|| notes.join("; "));
    let passed = acc.failed == 0 && note.is_none() && acc.points > 0;
    ColumnReport {
        name: name.to_string(),
        tolerance: tol,
        tube: size,
        passed,
        max_deviation: acc.max_dev,
        at: acc.at,
        worst_excess: acc.excess,
        worst_at: acc.excess_at,
        points: acc.points,
        failed_points: acc.failed,
        first_failure: acc.first,
        missing,
        extra,
        note,
    }
}

/// One point-wise column over the rows at common times (`pairs` of reference and NEW rows).
fn pointwise_column(
    name: &str,
    (rt, ry): (&[f64], &[f64]),
    ny: &[f64],
    pairs: &[(usize, usize)],
    tol: Tolerance,
) -> ColumnReport {
    let mut acc = Acc::new();
    for &(i, j) in pairs {
        let (t, r, v) = (rt[i], ry[i], ny[j]);
        if same(r, v) {
            acc.add(t, Some(0.0), 0.0);
            continue;
        }
        // A non-finite reference (or NEW) value other than the same one: |Δ| is inf or
        // NaN, and so is the excess: a failure.
        let dev = (v - r).abs();
        acc.add(t, Some(dev), dev - (tol.atol + tol.rtol * r.abs()));
    }
    report(
        name,
        tol,
        None,
        acc,
        Rows::default(),
        Rows::default(),
        Vec::new(),
    )
}

/// One tube column, evaluated at NEW's times.
fn tube_column(
    name: &str,
    (rt, ry): (&[f64], &[f64]),
    (nt, ny): (&[f64], &[f64]),
    rel: f64,
    tol: Tolerance,
    grid: Grid,
    eps: f64,
) -> ColumnReport {
    let mut acc = Acc::new();
    let mut notes = Vec::new();
    let s = TubeSize::relative(rt, ry, rel, tol.atol, tol.tube_width);
    if let Some((lo, hi)) = TubeSize::overflow(ry) {
        notes.push(format!(
            "the reference's values span {lo:e} … {hi:e}: {rel} × that range overflows, so no finite tube exists (compare this column point-wise)"
        ));
    }
    let (lo, hi) = tube::bounds(rt, ry, s, nt);
    let (r0, r1) = (rt[0], rt[rt.len() - 1]);
    let mut extra = Vec::new();
    let mut nonfinite: Vec<String> = Vec::new();
    for (k, (&t, &v)) in nt.iter().zip(ny).enumerate() {
        if t < r0 - s.dx - eps || t > r1 + s.dx + eps {
            extra.push((k, t));
            continue;
        }
        // At a reference row holding NaN or ±inf only the same value passes.
        if let Some(i) = row_at(rt, t, eps).filter(|&i| !ry[i].is_finite()) {
            if same(ry[i], v) {
                acc.add(t, Some(0.0), 0.0);
            } else {
                acc.add(t, Some(f64::INFINITY), f64::INFINITY);
                nonfinite.push(format!("t = {t} s: reference {}, NEW {v}", ry[i]));
            }
            continue;
        }
        let (l, h) = (lo[k], hi[k]);
        let r = match grid {
            Grid::Equal => ry[k],
            Grid::Different => tube::interp(rt, ry, t),
        };
        let dev = if same(r, v) {
            Some(0.0)
        } else {
            r.is_finite().then(|| (v - r).abs())
        };
        // No finite reference value in the window: no band, so nothing passes.
        let excess = if l.is_nan() || h.is_nan() || !v.is_finite() {
            f64::INFINITY
        } else {
            (v - h).max(l - v).max(0.0)
        };
        acc.add(t, dev, excess);
    }
    // Reference rows holding NaN or ±inf that NEW has no row for.
    for (&t, &r) in rt.iter().zip(ry) {
        if !r.is_finite() && row_at(nt, t, eps).is_none() {
            acc.add(t, None, f64::INFINITY);
            nonfinite.push(format!("t = {t} s: reference {r}, NEW has no row"));
        }
    }
    if !nonfinite.is_empty() {
        let more = if nonfinite.len() > 3 {
            format!("; and {} more", nonfinite.len() - 3)
        } else {
            String::new()
        };
        notes.push(format!(
            "the reference is not finite at {} times NEW does not match ({}{more})",
            nonfinite.len(),
            nonfinite[..nonfinite.len().min(3)].join("; ")
        ));
    }
    // Every reference row needs a NEW sample within max(dx, its step), and the ends within dx.
    let (n0, n1) = (nt[0], nt[nt.len() - 1]);
    let mut missing = Vec::new();
    for (i, &t) in rt.iter().enumerate() {
        let step = [
            i.checked_sub(1).map_or(0.0, |j| t - rt[j]),
            rt.get(i + 1).map_or(0.0, |x| x - t),
        ];
        let reach = s.dx.max(step[0]).max(step[1]) + eps;
        if t < n0 - s.dx - eps || t > n1 + s.dx + eps || nearest(nt, t) > reach {
            missing.push((i, t));
        }
    }
    let (missing, extra) = (Rows(missing), Rows(extra));
    if !missing.is_empty() {
        notes.push(format!(
            "NEW covers [{n0}, {n1}] s and has no sample near {} of the reference's {} rows (within the tube's half-width {:.3e} s, or the reference's step there): reference {}",
            missing.len(),
            rt.len(),
            s.dx,
            missing.describe()
        ));
    }
    if !extra.is_empty() {
        notes.push(format!(
            "NEW has {} rows farther than the tube's half-width {:.3e} s outside the reference's time range [{r0}, {r1}] s: NEW {}",
            extra.len(),
            s.dx,
            extra.describe()
        ));
    }
    report(name, tol, Some(s), acc, missing, extra, notes)
}

fn opt_t(t: Option<f64>) -> String {
    t.map_or("-".to_string(), |t| format!("{t}"))
}

/// The console table: one line per column, then the failures in words.
pub fn render(c: &Comparison) -> String {
    let mut s = format!(
        "reference {} ({} rows)\nnew       {} ({} rows)\ngrid      {}\n",
        c.reference.display(),
        c.reference_rows,
        c.new.display(),
        c.new_rows,
        match c.grid {
            Grid::Equal => "equal time grids: compared row by row (no interpolation)",
            Grid::Different =>
                "different time grids: point-wise at the common times only (the other rows fail); tube evaluated at NEW's times",
        }
    );
    for p in c.problems() {
        s.push_str(&format!("FAIL {p}\n"));
    }
    for n in &c.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    let w = c
        .columns
        .iter()
        .map(|x| x.name.len())
        .max()
        .unwrap_or(6)
        .max(6);
    s.push_str(&format!(
        "{:<w$}  {:<32}  {:>12}  {:>12}  {:>12}  verdict\n",
        "column", "tolerance", "max |Δ|", "at t [s]", "excess"
    ));
    for col in &c.columns {
        s.push_str(&format!(
            "{:<w$}  {:<32}  {:>12.4e}  {:>12}  {:>12.4e}  {}\n",
            col.name,
            col.tolerance.describe(col.tube),
            col.max_deviation,
            opt_t(col.at),
            col.worst_excess,
            if col.passed { "pass" } else { "FAIL" }
        ));
    }
    for col in c.failed_columns() {
        s.push_str(&format!("FAIL {}: ", col.name));
        if col.failed_points > 0 {
            s.push_str(&format!(
                "{} of {} points out of tolerance, first at t = {} s, worst at t = {} s (by {:.4e})",
                col.failed_points,
                col.points,
                opt_t(col.first_failure),
                opt_t(col.worst_at),
                col.worst_excess
            ));
        }
        if let Some(n) = &col.note {
            if col.failed_points > 0 {
                s.push_str("; ");
            }
            s.push_str(n);
        }
        if col.points == 0 {
            s.push_str("no comparable points");
        }
        s.push('\n');
    }
    if !c.extra.is_empty() {
        s.push_str(&format!(
            "not compared (only in NEW): {}\n",
            c.extra.join(", ")
        ));
    }
    let problems = c.problems().count();
    s.push_str(&format!(
        "{}: {} of {} columns pass{}\n",
        if c.passed() { "PASS" } else { "FAIL" },
        c.columns.iter().filter(|x| x.passed).count(),
        c.columns.len(),
        match problems {
            0 => String::new(),
            1 => "; 1 problem with the files (above)".to_string(),
            n => format!("; {n} problems with the files (above)"),
        }
    ));
    s
}
