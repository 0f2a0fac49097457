//! `summary.csv`: one line per [`Row`] of the summary, long format.

use std::path::Path;

use serde::Serialize;

use crate::reduce::Stencil;
use crate::survey::error::SurveyError;
use crate::survey::files::write_csv;
use crate::survey::summary::{Row, Summary};

/// One line of `summary.csv` (long format; values in mGal, m, m/s³ or % as the metric says).
#[derive(Serialize)]
struct CsvRecord {
    table: String,
    case: String,
    sampling: String,
    planner: String,
    estimator: &'static str,
    stencil: &'static str,
    metric: String,
    n: usize,
    value: f64,
    ci_low: f64,
    ci_high: f64,
    paper: f64,
}

impl CsvRecord {
    /// The line of `r`: the key's fields as text (empty where absent).
    fn of(r: &Row) -> CsvRecord {
        let g = r.key.group.as_ref();
        CsvRecord {
            table: r.key.table.to_string(),
            case: g.map(|g| g.case.clone()).unwrap_or_default(),
            sampling: g.map(|g| g.sampling.clone()).unwrap_or_default(),
            planner: g.map(|g| g.planner.to_string()).unwrap_or_default(),
            estimator: match g {
                Some(g) if g.estimator => "on",
                Some(_) => "off",
                None => "",
            },
            stencil: r.key.stencil.map_or("", Stencil::label),
            metric: r.key.metric.to_string(),
            n: r.n,
            value: r.value,
            ci_low: r.ci_low,
            ci_high: r.ci_high,
            paper: r.paper,
        }
    }
}

/// Write `summary` to `path` as `summary.csv`.
pub fn write(path: &Path, summary: &Summary) -> Result<(), SurveyError> {
    let records: Vec<CsvRecord> = summary.rows.iter().map(CsvRecord::of).collect();
    write_csv(path, &records)
}
