//! `drape compare`: one result CSV against a reference, column by column
//! (`docs/regression.md`).
//!
//! Two ways to compare a column (the [`Tolerance`] says which):
//! * **point-wise**: `|new − ref| ≤ atol + rtol·|ref|` at every reference time. Equal time
//!   grids (same length, times equal to 1e-9 of the time span) are compared row by row;
//!   otherwise NEW is interpolated linearly onto the reference's times, and reference times
//!   outside NEW's range fail (a run that ended early is a regression).
//! * **tube** ([`tube`], csv-compare's algorithm): every NEW sample, at its own time, must
//!   lie in the band swept by a rectangle of `±dx` s × `±dy` around the reference polyline.
//!   NEW must also reach both ends of the reference to within `dx`.
//!
//! NaN equals NaN at the same place and nothing else.

pub mod cli;
pub mod plot;
pub mod table;
pub mod tube;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

pub use table::Table;
pub use tube::TubeSize;

/// Everything that can go wrong reading or comparing result files (not a failed comparison:
/// that is a [`ColumnReport`] with `passed == false`).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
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
}

impl Spec {
    pub fn tolerance(&self, column: &str) -> Tolerance {
        self.per_column
            .iter()
            .find(|(c, _)| c == column)
            .map_or(self.default, |(_, t)| *t)
    }
}

/// How the time grids were aligned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grid {
    /// Same times: compared row by row, no interpolation.
    Equal,
    /// Different times: NEW interpolated linearly onto the reference's times (point-wise);
    /// the tube is evaluated at NEW's times.
    Interpolated,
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
    /// Why a column fails apart from values (NEW ends early, NaN mismatch).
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
    /// NEW's `# status:` line when it is not `completed …`.
    pub new_status: Option<String>,
}

impl Comparison {
    pub fn passed(&self) -> bool {
        self.columns.iter().all(|c| c.passed)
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
    /// `dev`: |Δ| (NaN = NaN mismatch), `excess`: beyond what is allowed (> 0 fails).
    fn add(&mut self, t: f64, dev: f64, excess: f64) {
        self.points += 1;
        let dev = if dev.is_nan() { f64::INFINITY } else { dev };
        let excess = if excess.is_nan() {
            f64::INFINITY
        } else {
            excess
        };
        if dev > self.max_dev {
            self.max_dev = dev;
            self.at = Some(t);
        }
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
    let grid = if equal_grids(&reference.time, &new.time) {
        Grid::Equal
    } else {
        Grid::Interpolated
    };
    let mut columns = Vec::with_capacity(names.len());
    for name in &names {
        let tol = spec.tolerance(name);
        tol.check(name)?;
        let r = reference.column(name)?;
        let n = new.column(name)?;
        columns.push(compare_column(
            name,
            (&reference.time, r),
            (&new.time, n),
            tol,
            grid,
        ));
    }
    let extra = new
        .numeric_names()
        .into_iter()
        .filter(|n| !reference.names.iter().any(|r| r == n))
        .map(str::to_string)
        .collect();
    let new_status = new
        .meta("status")
        .filter(|s| !s.starts_with("completed"))
        .map(str::to_string);
    Ok(Comparison {
        reference: reference.path.clone(),
        new: new.path.clone(),
        grid,
        reference_rows: reference.time.len(),
        new_rows: new.time.len(),
        columns,
        extra,
        new_status,
    })
}

/// One column; `grid` from [`equal_grids`] of the two time vectors.
pub fn compare_column(
    name: &str,
    (rt, ry): (&[f64], &[f64]),
    (nt, ny): (&[f64], &[f64]),
    tol: Tolerance,
    grid: Grid,
) -> ColumnReport {
    let mut acc = Acc::new();
    let mut note = None;
    let mut size = None;
    match tol.tube {
        None => {
            let (n0, n1) = (nt[0], nt[nt.len() - 1]);
            let eps = 1e-9 * (rt[rt.len() - 1] - rt[0]).abs();
            let mut outside = 0;
            for (i, (&t, &r)) in rt.iter().zip(ry).enumerate() {
                let v = match grid {
                    Grid::Equal => ny[i],
                    Grid::Interpolated => {
                        if t < n0 - eps || t > n1 + eps {
                            outside += 1;
                            acc.add(t, f64::INFINITY, f64::INFINITY);
                            continue;
                        }
                        tube::interp(nt, ny, t)
                    }
                };
                if same(r, v) {
                    acc.add(t, 0.0, 0.0);
                    continue;
                }
                let dev = (v - r).abs();
                acc.add(t, dev, dev - (tol.atol + tol.rtol * r.abs()));
            }
            if outside > 0 {
                note = Some(format!(
                    "{outside} reference times outside NEW's time range [{n0}, {n1}] s"
                ));
            }
        }
        Some(rel) => {
            let s = TubeSize::relative(rt, ry, rel, tol.atol, tol.tube_width);
            size = Some(s);
            let (lo, hi) = tube::bounds(rt, ry, s, nt);
            for (k, (&t, &v)) in nt.iter().zip(ny).enumerate() {
                let (l, h) = (lo[k], hi[k]);
                let r = match grid {
                    Grid::Equal => ry[k],
                    Grid::Interpolated => tube::interp(rt, ry, t),
                };
                if l.is_nan() {
                    // Beyond the reference's time range by more than dx: not comparable.
                    continue;
                }
                let dev = if same(r, v) { 0.0 } else { (v - r).abs() };
                let excess = if v.is_nan() {
                    f64::NAN
                } else {
                    (v - h).max(l - v).max(0.0)
                };
                acc.add(t, dev, excess);
            }
            let (r0, r1) = (rt[0], rt[rt.len() - 1]);
            let (n0, n1) = (nt[0], nt[nt.len() - 1]);
            if n0 > r0 + s.dx || n1 < r1 - s.dx {
                note = Some(format!(
                    "NEW covers [{n0}, {n1}] s, the reference [{r0}, {r1}] s (tube half-width {:.3e} s)",
                    s.dx
                ));
            }
        }
    }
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
        note,
    }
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
            Grid::Interpolated =>
                "different time grids: NEW interpolated linearly onto the reference's times (tube: evaluated at NEW's times)",
        }
    );
    if let Some(st) = &c.new_status {
        s.push_str(&format!("NEW's run did not complete: {st}\n"));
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
    s.push_str(&format!(
        "{}: {} of {} columns pass\n",
        if c.passed() { "PASS" } else { "FAIL" },
        c.columns.iter().filter(|x| x.passed).count(),
        c.columns.len()
    ));
    s
}
