//! A regular grid of node values and its bilinear interpolation.

use super::error::BathyError;
use std::path::Path;

/// The largest grid read, cells (400 MB of f64): larger maps are refused, not swapped.
pub const MAX_CELLS: u64 = 50_000_000;

/// Relative slack, in cells, for points on the grid's edge (rounding of the line's ends).
const EDGE_SLACK: f64 = 1e-9;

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

    /// Fractional (column, row) of a map point, None outside the node extent.
    pub(crate) fn fraction(&self, p: [f64; 2]) -> Option<(f64, f64)> {
        let c = (p[0] - self.x0) / self.dx;
        let r = (p[1] - self.y0) / self.dy;
        let within = |f: f64, n: usize| f >= -EDGE_SLACK && f <= (n - 1) as f64 + EDGE_SLACK;
        (within(c, self.nx) && within(r, self.ny)).then(|| {
            (
                c.clamp(0.0, (self.nx - 1) as f64),
                r.clamp(0.0, (self.ny - 1) as f64),
            )
        })
    }

    /// Bilinear value at a point, Err(None) outside, Err(Some(())) on nodata.
    pub(crate) fn bilinear(&self, p: [f64; 2]) -> Result<f64, Option<()>> {
        let (c, r) = self.fraction(p).ok_or(None)?;
        // The cell's lower-left node; on the last column/row use the cell before it.
        let i = (c.floor() as usize).min(self.nx - 2);
        let j = (r.floor() as usize).min(self.ny - 2);
        let (u, v) = (c - i as f64, r - j as f64);
        // A nodata node refuses the sample unless its weight is zero (a point on a node's
        // row or column does not depend on the nodes across).
        let at = |ii: usize, jj: usize, w: f64| match self.values[jj * self.nx + ii] {
            z if z.is_nan() && w > 0.0 => Err(Some(())),
            z if z.is_nan() => Ok(0.0),
            z => Ok(z),
        };
        let z00 = at(i, j, (1.0 - u) * (1.0 - v))?;
        let z10 = at(i + 1, j, u * (1.0 - v))?;
        let z01 = at(i, j + 1, (1.0 - u) * v)?;
        let z11 = at(i + 1, j + 1, u * v)?;
        Ok((z00 * (1.0 - u) + z10 * u) * (1.0 - v) + (z01 * (1.0 - u) + z11 * u) * v)
    }

    /// The node extent in words, for [`BathyError::OutsideExtent`].
    pub fn extent_words(&self) -> String {
        let (xa, xb, ya, yb) = self.extent();
        format!("node extent x {xa}..{xb}, y {ya}..{yb} m (cell centres)")
    }
}
