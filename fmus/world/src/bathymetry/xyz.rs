//! XYZ/CSV soundings (work in progress).

use super::{BathyError, Data, Line};
use std::path::Path;

/// Scattered soundings.
#[derive(Debug)]
pub(crate) struct Scattered {
    pub spacing: f64,
    values: Vec<f64>,
}

impl Scattered {
    pub fn describe(&self) -> String {
        format!("{} soundings", self.values.len())
    }
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
    pub fn inside(&self, _p: [f64; 2]) -> bool {
        false
    }
    pub fn depth(&self, path: &Path, _p: [f64; 2], _d: f64) -> Result<f64, BathyError> {
        Err(BathyError::NoValidDepth {
            path: path.to_path_buf(),
        })
    }
    pub fn check_crossing(&self, _path: &Path, _line: &Line) -> Result<(), BathyError> {
        Ok(())
    }
}

/// Reads soundings.
pub(crate) fn read(path: &Path) -> Result<(String, Data), BathyError> {
    Err(BathyError::Unsupported {
        path: path.to_path_buf(),
        what: "XYZ reading is not yet implemented".into(),
    })
}
