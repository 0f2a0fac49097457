//! Sampling a map along a line: bilinear on grids, linear on Delaunay triangles for soundings.

use super::{BathyError, BathymetryMap, Data, Grid, Line, LineProfile};
use std::path::Path;

/// Relative slack, in cells, for points on the grid's edge (rounding of the line's ends).
const EDGE_SLACK: f64 = 1e-9;

/// See [`BathymetryMap::sample_line`].
pub(crate) fn sample_line(
    map: &BathymetryMap,
    line: &Line,
    step: f64,
) -> Result<LineProfile, BathyError> {
    let length = line.length();
    if !(step > 0.0 && step <= length) {
        return Err(BathyError::BadStep { step, length });
    }
    let intervals = (length / step - 1e-9).ceil().max(1.0) as usize;
    let path = map.path();
    check_ends(map, line)?;
    if let Data::Scattered(s) = map.data() {
        // First: the walk finds holes between samples, and in order along the line.
        s.check_crossing(path, line)?;
    }
    let mut distance = Vec::with_capacity(intervals + 1);
    let mut depth = Vec::with_capacity(intervals + 1);
    for i in 0..=intervals {
        let t = i as f64 / intervals as f64;
        let d = if i == intervals { length } else { length * t };
        let p = line.point_at(t);
        let z = match map.data() {
            Data::Grid(g) => grid_depth(path, g, p, d)?,
            Data::Scattered(s) => s.depth(path, p, d)?,
        };
        distance.push(d);
        depth.push(z);
    }
    Ok(LineProfile {
        distance,
        depth,
        step: length / intervals as f64,
    })
}

/// Refuses a line whose start or end is outside the data, naming which.
fn check_ends(map: &BathymetryMap, line: &Line) -> Result<(), BathyError> {
    for (which, p) in [("start", line.start), ("end", line.end)] {
        let inside = match map.data() {
            Data::Grid(g) => g.fraction(p).is_some(),
            Data::Scattered(s) => s.inside(p),
        };
        if !inside {
            return Err(outside(
                map.path(),
                map.data().extent_words(),
                which.to_string(),
                p,
            ));
        }
    }
    Ok(())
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

impl Data {
    /// The data extent in words, for [`BathyError::OutsideExtent`].
    pub(crate) fn extent_words(&self) -> String {
        match self {
            Data::Grid(g) => {
                let (xa, xb, ya, yb) = g.extent();
                format!("node extent x {xa}..{xb}, y {ya}..{yb} m (cell centres)")
            }
            Data::Scattered(_) => "convex hull of the soundings".to_string(),
        }
    }
}

impl Grid {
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
}

/// Bilinear depth at point `p`, `d` m along the line.
fn grid_depth(path: &Path, g: &Grid, p: [f64; 2], d: f64) -> Result<f64, BathyError> {
    match g.bilinear(p) {
        Ok(z) => Ok(z),
        Err(Some(())) => Err(BathyError::NoData {
            path: path.to_path_buf(),
            distance: d,
            x: p[0],
            y: p[1],
        }),
        Err(None) => {
            let (xa, xb, ya, yb) = g.extent();
            let extent = format!("node extent x {xa}..{xb}, y {ya}..{yb} m (cell centres)");
            Err(outside(
                path,
                extent,
                format!("point {d} m along the line"),
                p,
            ))
        }
    }
}
