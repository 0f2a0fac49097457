//! `drape compare REF.csv NEW.csv`. Exit codes: 0 every column passes, 1 a column fails or a
//! file does not hold a complete run (status line, rows), 2 bad input (unreadable or
//! non-regular file, duplicate column or time, missing column, bad tolerance) or usage.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{compare, plot, render, CompareError, Spec, Table, Tolerance};

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Reference CSV (drape's, with its `#` header, or a plain one such as fmpy's).
    pub reference: PathBuf,
    /// CSV to check against it.
    pub new: PathBuf,
    /// Compare only these columns (comma-separated; default: every numeric reference column).
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Point-wise relative tolerance: |new − ref| ≤ atol + rtol·|ref|.
    #[arg(long, default_value_t = Tolerance::default().rtol)]
    pub rtol: f64,
    /// Absolute tolerance (point-wise; with --tube added to the tube's half-height).
    #[arg(long, default_value_t = Tolerance::default().atol)]
    pub atol: f64,
    /// csv-compare tube of relative size TOL (half-width TOL × time span, half-height
    /// TOL × value range of the reference); `--tube` alone: 0.002.
    #[arg(long, value_name = "TOL", num_args = 0..=1, default_missing_value = "0.002")]
    pub tube: Option<f64>,
    /// Tube half-width in seconds instead of TOL × time span.
    #[arg(long, value_name = "SECONDS", requires = "tube")]
    pub tube_width: Option<f64>,
    /// Write a PNG per failing column (reference, new, allowed band, deviation) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Accept a file whose run did not complete (`# status: failed …`, or a drape CSV
    /// without a status line) and compare the time range both files cover.
    #[arg(long)]
    pub allow_partial: bool,
}

fn go(a: &CompareArgs) -> Result<bool, CompareError> {
    let r = Table::read(&a.reference)?;
    let n = Table::read(&a.new)?;
    let spec = Spec {
        columns: a.columns.clone(),
        default: Tolerance {
            rtol: a.rtol,
            atol: a.atol,
            tube: a.tube,
            tube_width: a.tube_width,
        },
        per_column: Vec::new(),
        allow_partial: a.allow_partial,
    };
    let c = compare(&r, &n, &spec)?;
    print!("{}", render(&c));
    if c.allow_partial_applies {
        println!("hint: --allow-partial compares the time range both files cover");
    }
    if let Some(dir) = &a.plot {
        for col in c.failed_columns() {
            let p = plot::column(dir, &col.name, &r, &n, col)?;
            println!("plot: {}", p.display());
        }
    }
    Ok(c.passed())
}

pub fn main(a: &CompareArgs) -> ExitCode {
    match go(a) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("drape compare: error: {e}");
            ExitCode::from(2)
        }
    }
}
