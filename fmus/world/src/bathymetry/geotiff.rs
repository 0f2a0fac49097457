//! GeoTIFF grids (work in progress).

use super::{BathyError, Data};
use std::path::Path;

/// Reads a single-band GeoTIFF grid.
pub(crate) fn read(path: &Path) -> Result<(String, Data), BathyError> {
    Err(BathyError::Unsupported {
        path: path.to_path_buf(),
        what: "GeoTIFF reading is not yet implemented".into(),
    })
}
