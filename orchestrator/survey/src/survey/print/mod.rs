//! The survey's printers: each output written from one [`SurveyResult`] — the figures
//! ([`figures`]), `summary.csv` ([`csv`]) and `summary.md` ([`markdown`]) — by the one
//! write step [`write()`].

pub mod csv;
pub mod figures;
pub mod markdown;

use std::path::{Path, PathBuf};

use crate::survey::error::SurveyError;
use crate::survey::files::{create_dir, write_text};
use crate::survey::result::SurveyResult;

/// What [`write()`] wrote.
#[derive(Debug)]
pub struct Written {
    pub summary_md: PathBuf,
    pub summary_csv: PathBuf,
    pub figures: Vec<PathBuf>,
    /// The result's warnings, then those of figures that could not be drawn.
    pub warnings: Vec<String>,
}

/// Write `result`'s outputs into `dir`: the figures (when `figures`), `summary.csv` and
/// `summary.md`, which lists the figures drawn and every warning.
pub fn write(result: &SurveyResult, dir: &Path, figures: bool) -> Result<Written, SurveyError> {
    create_dir(dir)?;
    let mut warnings = result.warnings.clone();
    let drawn = if figures {
        figures::draw(result, dir)
    } else {
        figures::Drawn::default()
    };
    warnings.extend(drawn.warnings);
    let summary_csv = dir.join("summary.csv");
    self::csv::write(&summary_csv, &result.summary)?;
    let summary_md = dir.join("summary.md");
    write_text(
        &summary_md,
        &markdown::render(result, &warnings, &drawn.files),
    )?;
    Ok(Written {
        summary_md,
        summary_csv,
        figures: drawn.files,
        warnings,
    })
}
