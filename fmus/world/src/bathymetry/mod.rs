//! Bathymetry maps and the depth profile under a straight survey line, for `drape plan`.
//!
//! A [`BathymetryMap`] is read from a GeoTIFF ([`geotiff`]), an ESRI ASCII grid
//! ([`ascii_grid`]) or XYZ/CSV soundings ([`xyz`]); soundings on a regular lattice become a
//! grid, others stay scattered and are interpolated on their Delaunay triangulation.
//! [`BathymetryMap::sample_line`] samples the map along a [`Line`] ([`sample`]): bilinear on
//! grids, linear on triangles for soundings, refusing (never guessing) where the line leaves
//! the data, crosses nodata or a hole.
//!
//! Coordinates are projected metres (x east, y north). Depth is positive down: a map of
//! elevations (positive up) is negated on load, per [`VerticalSense`]. A grid is sampled within
//! its node extent (the outermost cell centres): a line reaching into a raster's outer half
//! cell is refused, not extrapolated.

pub mod ascii_grid;
mod error;
pub mod geotiff;
mod grid;
mod line;
pub mod sample;
pub mod xyz;

pub use error::BathyError;
pub use grid::MAX_CELLS;
pub use line::Line;

use grid::Grid;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// What the map's values are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VerticalSense {
    /// Decide from the values: all valid values <= 0 are elevations, all >= 0 depths, mixed
    /// signs are refused ([`BathyError::MixedSense`]). All zero counts as depth.
    #[default]
    Auto,
    /// Depths, positive down: kept.
    Depth,
    /// Elevations, positive up (sea floor negative): negated.
    Elevation,
}

impl FromStr for VerticalSense {
    type Err = BathyError;

    /// "auto", "depth" or "elevation" (any case).
    fn from_str(text: &str) -> Result<Self, BathyError> {
        match text.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "depth" => Ok(Self::Depth),
            "elevation" => Ok(Self::Elevation),
            _ => Err(BathyError::BadSense(text.to_string())),
        }
    }
}

/// The depth profile under a line.
#[derive(Clone, Debug, PartialEq)]
pub struct LineProfile {
    /// Metres along the line from its start: 0 first, the line length last, evenly spaced.
    pub distance: Vec<f64>,
    /// Depth at each distance, m, positive down.
    pub depth: Vec<f64>,
    /// The spacing used, m: the line length over the number of intervals, at most the step
    /// asked for.
    pub step: f64,
}

/// The map's data.
#[derive(Debug)]
pub(crate) enum Data {
    Grid(Grid),
    Scattered(xyz::Scattered),
}

/// A bathymetry map: a regular grid or scattered soundings, depths positive down.
#[derive(Debug)]
pub struct BathymetryMap {
    path: PathBuf,
    /// Format and layout in words, for [`BathymetryMap::describe`].
    format: String,
    /// Whether the values were negated (elevations).
    negated: bool,
    data: Data,
}

impl BathymetryMap {
    /// Reads a map, by extension: .tif/.tiff (GeoTIFF), .asc (ESRI ASCII grid), .xyz/.csv/.txt
    /// (soundings). Values become depths positive down per `sense`.
    pub fn load(path: &Path, sense: VerticalSense) -> Result<Self, BathyError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let (format, mut data) = match ext.as_str() {
            "tif" | "tiff" => geotiff::read(path).map(|(f, g)| (f, Data::Grid(g)))?,
            "asc" => ascii_grid::read(path).map(|(f, g)| (f, Data::Grid(g)))?,
            "xyz" | "csv" | "txt" => match xyz::read(path)? {
                (f, xyz::Soundings::Lattice(g)) => (f, Data::Grid(g)),
                (f, xyz::Soundings::Scattered(s)) => (f, Data::Scattered(s)),
            },
            _ => {
                return Err(BathyError::UnknownFormat {
                    path: path.to_path_buf(),
                    ext,
                })
            }
        };
        let negated = orient(path, &mut data, sense)?;
        Ok(Self {
            path: path.to_path_buf(),
            format,
            negated,
            data,
        })
    }

    /// The map file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Cell size, m (the larger of |dx|, |dy|); for soundings the median nearest-neighbour
    /// spacing.
    pub fn resolution(&self) -> f64 {
        match &self.data {
            Data::Grid(g) => g.dx.abs().max(g.dy.abs()),
            Data::Scattered(s) => s.spacing,
        }
    }

    /// One provenance line: format, size, cell, extent, nodata, vertical sense.
    pub fn describe(&self) -> String {
        let sense = if self.negated {
            "elevations negated to depths"
        } else {
            "depths"
        };
        let body = match &self.data {
            Data::Grid(g) => {
                let nodata = g.values.iter().filter(|v| v.is_nan()).count();
                let (xa, xb, ya, yb) = g.extent();
                format!(
                    "{} x {} nodes, cell {} x {} m, node extent x {xa}..{xb} y {ya}..{yb} m, {nodata} nodata",
                    g.nx,
                    g.ny,
                    g.dx.abs(),
                    g.dy.abs()
                )
            }
            Data::Scattered(s) => s.describe(),
        };
        format!("{}: {}, {body}, {sense}", self.path.display(), self.format)
    }

    /// The depth profile under `line`, sampled every `step` m or a little less (the line
    /// length is split into whole intervals). Refuses a step <= 0 or beyond the line length, a
    /// line leaving the data, crossing nodata or a hole in the soundings.
    pub fn sample_line(&self, line: &Line, step: f64) -> Result<LineProfile, BathyError> {
        let n = sample::intervals(line, step)?;
        let length = line.length();
        self.check_ends(line)?;
        if let Data::Scattered(s) = &self.data {
            // First: the walk finds holes between samples, and in order along the line.
            s.check_crossing(&self.path, line)?;
        }
        let (mut distance, mut depth) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let d = if i == n { length } else { length * t };
            let p = line.point_at(t);
            depth.push(match &self.data {
                Data::Grid(g) => sample::grid_depth(&self.path, g, p, d)?,
                Data::Scattered(s) => s.depth(&self.path, p, d)?,
            });
            distance.push(d);
        }
        Ok(LineProfile {
            distance,
            depth,
            step: length / n as f64,
        })
    }

    /// Refuses a line whose start or end is outside the data, naming which.
    fn check_ends(&self, line: &Line) -> Result<(), BathyError> {
        for (which, p) in [("start", line.start), ("end", line.end)] {
            let (inside, extent) = match &self.data {
                Data::Grid(g) => (g.fraction(p).is_some(), g.extent_words()),
                Data::Scattered(s) => (s.inside(p), "convex hull of the soundings".to_string()),
            };
            if !inside {
                return Err(sample::outside(&self.path, extent, which.to_string(), p));
            }
        }
        Ok(())
    }
}

/// Applies `sense` to the values in place; returns whether they were negated.
fn orient(path: &Path, data: &mut Data, sense: VerticalSense) -> Result<bool, BathyError> {
    let values: &mut [f64] = match data {
        Data::Grid(g) => &mut g.values,
        Data::Scattered(s) => s.values_mut(),
    };
    let (min, max) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if min > max {
        return Err(BathyError::NoValidDepth {
            path: path.to_path_buf(),
        });
    }
    let negate = match sense {
        VerticalSense::Depth => false,
        VerticalSense::Elevation => true,
        VerticalSense::Auto if min >= 0.0 => false,
        VerticalSense::Auto if max <= 0.0 => true,
        VerticalSense::Auto => {
            return Err(BathyError::MixedSense {
                path: path.to_path_buf(),
                min,
                max,
            })
        }
    };
    if negate {
        // `0.0 - v`, not `-v`: a zero elevation is depth +0, not -0.
        values.iter_mut().for_each(|v| *v = 0.0 - *v);
    }
    Ok(negate)
}

#[cfg(test)]
mod tests;
