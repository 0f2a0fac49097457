//! The survey's one way of writing files: directories, text and CSV, each file staged
//! (drape_engine::output) so a full disk or a kill never leaves a cut file.

use std::path::Path;

use serde::Serialize;

use super::error::SurveyError;

/// Create a directory (and parents).
pub fn create_dir(dir: &Path) -> Result<(), SurveyError> {
    std::fs::create_dir_all(dir).map_err(|source| SurveyError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Write a text file.
pub fn write_text(path: &Path, text: &str) -> Result<(), SurveyError> {
    write_bytes(path, text.as_bytes())
}

/// Write rows as CSV.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), SurveyError> {
    let io = |e: csv::Error| SurveyError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| io(e.into_error().into()))?;
    write_bytes(path, &bytes)
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), SurveyError> {
    drape_engine::output::write_atomic(path, bytes).map_err(|e| SurveyError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })
}
