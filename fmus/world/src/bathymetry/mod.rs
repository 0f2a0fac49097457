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
//! elevations (positive up) is negated on load, per [`VerticalSense`].

pub mod ascii_grid;
mod error;
pub mod geotiff;
pub mod sample;
pub mod xyz;

pub use error::BathyError;

use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The largest grid read, cells (400 MB of f64): larger maps are refused, not swapped.
pub const MAX_CELLS: u64 = 50_000_000;

/// A straight survey line from `start` to `end`, projected metres (x east, y north).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Start point [x, y], m.
    pub start: [f64; 2],
    /// End point [x, y], m.
    pub end: [f64; 2],
}

impl Line {
    /// Length of the line, m.
    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }

    /// The map point at fraction `t` (0 = start, 1 = end) of the line.
    pub fn point_at(&self, t: f64) -> [f64; 2] {
        [
            self.start[0] + (self.end[0] - self.start[0]) * t,
            self.start[1] + (self.end[1] - self.start[1]) * t,
        ]
    }
}

impl FromStr for Line {
    type Err = BathyError;

    /// "X0,Y0:X1,Y1" (spaces allowed around the numbers).
    fn from_str(text: &str) -> Result<Self, BathyError> {
        let bad = |what: &str| BathyError::BadLine {
            text: text.to_string(),
            what: what.to_string(),
        };
        let (a, b) = text
            .split_once(':')
            .ok_or_else(|| bad("no ':' between the two points"))?;
        let point = |p: &str| -> Result<[f64; 2], BathyError> {
            let (x, y) = p
                .split_once(',')
                .ok_or_else(|| bad("a point without ','"))?;
            let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            match (num(x), num(y)) {
                (Some(x), Some(y)) => Ok([x, y]),
                _ => Err(bad(&format!("{:?} is not two finite numbers", p.trim()))),
            }
        };
        let line = Line {
            start: point(a)?,
            end: point(b)?,
        };
        if line.length() > 0.0 {
            Ok(line)
        } else {
            Err(bad("start and end are the same point"))
        }
    }
}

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

/// A regular grid of node values: node (col, row) is at (x0 + col·dx, y0 + row·dy); values are
/// row-major, NaN where there is no data. dx and dy are signed (a north-up raster has dy < 0).
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    pub nx: usize,
    pub ny: usize,
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub dy: f64,
    pub values: Vec<f64>,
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
            "tif" | "tiff" => geotiff::read(path)?,
            "asc" => ascii_grid::read(path)?,
            "xyz" | "csv" | "txt" => xyz::read(path)?,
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
        sample::sample_line(self, line, step)
    }

    pub(crate) fn data(&self) -> &Data {
        &self.data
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

impl Grid {
    /// Node extent (x min, x max, y min, y max), m.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let xa = self.x0;
        let xb = self.x0 + (self.nx - 1) as f64 * self.dx;
        let ya = self.y0;
        let yb = self.y0 + (self.ny - 1) as f64 * self.dy;
        (xa.min(xb), xa.max(xb), ya.min(yb), ya.max(yb))
    }

    /// Checks the size against [`MAX_CELLS`] and that bilinear sampling has 2 x 2 nodes.
    pub fn check_size(path: &Path, nx: u64, ny: u64) -> Result<(), BathyError> {
        let cells = nx.saturating_mul(ny);
        if cells > MAX_CELLS {
            return Err(BathyError::TooLarge {
                path: path.to_path_buf(),
                cells,
                max: MAX_CELLS,
            });
        }
        if nx < 2 || ny < 2 {
            return Err(BathyError::TooSmall {
                path: path.to_path_buf(),
                nx,
                ny,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
