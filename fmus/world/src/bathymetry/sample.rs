//! The sampling positions along a line and the refusals of a grid sample.

use super::error::BathyError;
use super::grid::{Grid, MAX_CELLS};
use super::line::Line;
use std::path::Path;

/// The number of whole intervals of at most `step` m the line splits into; refuses a
/// non-finite line, a step <= 0 or beyond the line length, or too many samples.
pub(crate) fn intervals(line: &Line, step: f64) -> Result<usize, BathyError> {
    if !line.start.iter().chain(&line.end).all(|v| v.is_finite()) {
        let text = format!(
            "{},{}:{},{}",
            line.start[0], line.start[1], line.end[0], line.end[1]
        );
        return Err(BathyError::BadLine {
            text,
            what: "coordinates must be finite".into(),
        });
    }
    let length = line.length();
    if !(step > 0.0 && step <= length) {
        return Err(BathyError::BadStep { step, length });
    }
    let intervals = (length / step - 1e-9).ceil().max(1.0);
    if intervals >= MAX_CELLS as f64 {
        return Err(BathyError::TooManySamples {
            step,
            length,
            max: MAX_CELLS,
        });
    }
    Ok(intervals as usize)
}

/// The refusal for a point outside the data.
pub(crate) fn outside(path: &Path, extent: String, which: String, p: [f64; 2]) -> BathyError {
    BathyError::OutsideExtent {
        path: path.to_path_buf(),
        which,
        x: p[0],
        y: p[1],
        extent,
    }
}

/// Bilinear depth at point `p`, `d` m along the line.
pub(crate) fn grid_depth(path: &Path, g: &Grid, p: [f64; 2], d: f64) -> Result<f64, BathyError> {
    match g.bilinear(p) {
        Ok(z) => Ok(z),
        Err(Some(())) => Err(BathyError::NoData {
            path: path.to_path_buf(),
            distance: d,
            x: p[0],
            y: p[1],
        }),
        Err(None) => Err(outside(
            path,
            g.extent_words(),
            format!("point {d} m along the line"),
            p,
        )),
    }
}
