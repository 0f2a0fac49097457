//! XYZ/CSV soundings (.xyz, .csv, .txt): `x y z` per line, separated by whitespace or commas,
//! an optional header line before the first number, `#` comments and blank lines skipped.
//!
//! Soundings whose x all lie on one lattice and y on another (fully, or at least half filled)
//! are a regular grid, sampled bilinearly like any grid; missing nodes are nodata. Others are
//! scattered: linear interpolation on their Delaunay triangulation, from the `spade` crate (a
//! maintained pure-Rust triangulation with exact geometric predicates, so near-collinear
//! soundings do not corrupt it, and with a line walk that lists every triangle a line
//! crosses). A line outside the convex hull, or crossing a triangle with an edge longer than
//! 3x the median nearest-neighbour spacing (a hole in the coverage), is refused.

use super::error::BathyError;
use super::grid::{Grid, MAX_CELLS};
use super::line::Line;
use super::sample::outside;
use spade::{DelaunayTriangulation, HasPosition, Intersection, LineIntersectionIterator, Point2};
use spade::{PositionInTriangulation, Triangulation};
use std::io::BufRead;
use std::path::Path;

/// A lattice is taken as a grid when at least this fraction of its nodes has a sounding.
const MIN_FILL: f64 = 0.5;
/// Holes: a triangle edge longer than this many median nearest-neighbour spacings.
const HOLE_FACTOR: f64 = 3.0;

/// One sounding: map position and value, and its 1-based line in the file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sounding {
    pos: Point2<f64>,
    z: f64,
    line: usize,
}

impl HasPosition for Sounding {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// Scattered soundings and their triangulation.
#[derive(Debug)]
pub(crate) struct Scattered {
    tri: DelaunayTriangulation<Sounding>,
    /// Median nearest-neighbour spacing, m.
    pub spacing: f64,
    /// The values, in vertex order, for `orient` to negate; copied back by `values_mut`.
    values: Vec<f64>,
}

/// Soundings read: on a lattice (a grid) or scattered.
#[derive(Debug)]
pub(crate) enum Soundings {
    Lattice(Grid),
    Scattered(Scattered),
}

/// Reads soundings: a grid if they sit on a lattice, else scattered.
pub(crate) fn read(path: &Path) -> Result<(String, Soundings), BathyError> {
    let points = parse(path)?;
    check_duplicates(path, &points)?;
    if let Some((grid, filled)) = lattice(path, &points)? {
        let what = format!(
            "XYZ soundings on a regular lattice ({filled} of {} nodes)",
            grid.nx * grid.ny
        );
        return Ok((what, Soundings::Lattice(grid)));
    }
    let s = Scattered::new(path, &points)?;
    Ok((
        "XYZ scattered soundings (Delaunay, linear)".into(),
        Soundings::Scattered(s),
    ))
}

fn malformed(path: &Path, line: usize, what: String) -> BathyError {
    BathyError::Malformed {
        path: path.to_path_buf(),
        line,
        what,
    }
}

/// The soundings of the file; non-finite z is kept (nodata), non-finite x or y refused.
fn parse(path: &Path) -> Result<Vec<Sounding>, BathyError> {
    let io = |source| BathyError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut points = Vec::new();
    let mut header_seen = false;
    for (k, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io)?;
        let text = line.split('#').next().unwrap_or("").trim();
        if text.is_empty() {
            continue;
        }
        let fields: Vec<&str> = text
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let nums: Option<Vec<f64>> = fields
            .iter()
            .take(3)
            .map(|f| f.parse::<f64>().ok())
            .collect();
        match nums {
            Some(v) if v.len() == 3 => {
                if !(v[0].is_finite() && v[1].is_finite()) {
                    return Err(malformed(
                        path,
                        k + 1,
                        format!("position ({}, {}) is not finite", v[0], v[1]),
                    ));
                }
                if points.len() as u64 >= MAX_CELLS {
                    return Err(BathyError::TooLarge {
                        path: path.to_path_buf(),
                        cells: MAX_CELLS + 1,
                        max: MAX_CELLS,
                    });
                }
                let z = if v[2].is_finite() { v[2] } else { f64::NAN };
                points.push(Sounding {
                    pos: Point2::new(v[0], v[1]),
                    z,
                    line: k + 1,
                });
            }
            _ if points.is_empty() && !header_seen => header_seen = true,
            _ => {
                return Err(malformed(
                    path,
                    k + 1,
                    format!("{text:?} is not three numbers x, y, z"),
                ))
            }
        }
    }
    Ok(points)
}

/// Refuses two soundings at one position, naming their lines.
fn check_duplicates(path: &Path, points: &[Sounding]) -> Result<(), BathyError> {
    let mut order: Vec<&Sounding> = points.iter().collect();
    order.sort_by(|a, b| {
        a.pos
            .x
            .total_cmp(&b.pos.x)
            .then(a.pos.y.total_cmp(&b.pos.y))
    });
    for w in order.windows(2) {
        if w[0].pos == w[1].pos {
            let what = format!(
                "lines {} and {} give the same position ({}, {})",
                w[0].line, w[1].line, w[0].pos.x, w[0].pos.y
            );
            return Err(BathyError::Degenerate {
                path: path.to_path_buf(),
                what,
            });
        }
    }
    Ok(())
}

/// The lattice of sorted distinct values: (min, spacing, count), None if they are not on one.
fn axis(values: impl Iterator<Item = f64>) -> Option<(f64, f64, u64)> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    let (lo, hi) = (*v.first()?, *v.last()?);
    // Values closer than this are one lattice line (decimal text rounding).
    let merge = 1e-9 * (hi - lo).abs().max(1.0);
    v.dedup_by(|b, a| (*b - *a).abs() <= merge);
    let step = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if v.len() < 2 || !step.is_finite() {
        return None;
    }
    let on = v.iter().all(|x| {
        let k = (x - lo) / step;
        (k - k.round()).abs() <= 1e-6
    });
    let count = ((hi - lo) / step).round() + 1.0;
    (on && count < MAX_CELLS as f64).then_some((lo, step, count as u64))
}

/// The soundings as a grid, with the count filled, if they sit on an at least half-filled
/// lattice.
fn lattice(path: &Path, points: &[Sounding]) -> Result<Option<(Grid, usize)>, BathyError> {
    let (Some((x0, dx, nx)), Some((y0, dy, ny))) = (
        axis(points.iter().map(|p| p.pos.x)),
        axis(points.iter().map(|p| p.pos.y)),
    ) else {
        return Ok(None);
    };
    let cells = nx.saturating_mul(ny);
    if cells > MAX_CELLS || (points.len() as f64) < MIN_FILL * cells as f64 {
        return Ok(None);
    }
    Grid::check_size(path, nx, ny)?;
    let (nx, ny) = (nx as usize, ny as usize);
    let mut values = vec![f64::NAN; nx * ny];
    for p in points {
        let i = (((p.pos.x - x0) / dx).round() as usize).min(nx - 1);
        let j = (((p.pos.y - y0) / dy).round() as usize).min(ny - 1);
        values[j * nx + i] = p.z;
    }
    Ok(Some((
        Grid {
            nx,
            ny,
            x0,
            y0,
            dx,
            dy,
            values,
        },
        points.len(),
    )))
}

impl Scattered {
    /// Triangulates the soundings with a value (NaN ones leave holes).
    fn new(path: &Path, points: &[Sounding]) -> Result<Self, BathyError> {
        let degenerate = |what: String| BathyError::Degenerate {
            path: path.to_path_buf(),
            what,
        };
        let mut tri = DelaunayTriangulation::<Sounding>::new();
        for p in points.iter().filter(|p| p.z.is_finite()) {
            tri.insert(*p)
                .map_err(|e| degenerate(format!("line {}: {e:?}", p.line)))?;
        }
        if tri.num_inner_faces() == 0 {
            let n = tri.num_vertices();
            return Err(degenerate(format!(
                "{n} soundings with values span no area (fewer than 3, or all on one line)"
            )));
        }
        // The nearest neighbour of a vertex is one of its Delaunay neighbours.
        let mut nearest: Vec<f64> = tri
            .vertices()
            .map(|v| {
                v.out_edges()
                    .map(|e| e.length_2())
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .collect();
        nearest.sort_by(f64::total_cmp);
        let spacing = nearest[nearest.len() / 2];
        let values = tri.vertices().map(|v| v.data().z).collect();
        Ok(Self {
            tri,
            spacing,
            values,
        })
    }

    pub fn describe(&self) -> String {
        let (mut xa, mut xb, mut ya, mut yb) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for v in self.tri.vertices() {
            let p = v.position();
            (xa, xb, ya, yb) = (xa.min(p.x), xb.max(p.x), ya.min(p.y), yb.max(p.y));
        }
        format!(
            "{} soundings, median nearest spacing {} m (holes: edges over {} m), x {xa}..{xb} y {ya}..{yb} m",
            self.values.len(),
            self.spacing,
            self.limit()
        )
    }

    fn limit(&self) -> f64 {
        HOLE_FACTOR * self.spacing
    }

    /// The values in vertex order (the triangulation's own copies are not read).
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    pub fn inside(&self, p: [f64; 2]) -> bool {
        !matches!(
            self.tri.locate(Point2::new(p[0], p[1])),
            PositionInTriangulation::OutsideOfConvexHull(_)
                | PositionInTriangulation::NoTriangulation
        )
    }

    fn z(&self, v: spade::handles::VertexHandle<'_, Sounding>) -> f64 {
        self.values[v.fix().index()]
    }

    /// Linear depth at `p`, `d` m along the line; refuses outside the hull or in a hole.
    pub fn depth(&self, path: &Path, p: [f64; 2], d: f64) -> Result<f64, BathyError> {
        let q = Point2::new(p[0], p[1]);
        match self.tri.locate(q) {
            PositionInTriangulation::OnVertex(v) => Ok(self.z(self.tri.vertex(v))),
            PositionInTriangulation::OnEdge(e) => {
                let e = self.tri.directed_edge(e);
                self.check_edge(path, e.length_2().sqrt(), p, d)?;
                let [a, b] = e.positions();
                let t = ((q.x - a.x) * (b.x - a.x) + (q.y - a.y) * (b.y - a.y)) / e.length_2();
                Ok(self.z(e.from()) * (1.0 - t) + self.z(e.to()) * t)
            }
            PositionInTriangulation::OnFace(f) => {
                let face = self.tri.face(f);
                let longest = face
                    .adjacent_edges()
                    .iter()
                    .map(|e| e.length_2())
                    .fold(0.0, f64::max)
                    .sqrt();
                self.check_edge(path, longest, p, d)?;
                let w = face.barycentric_interpolation(q);
                let [a, b, c] = face.vertices();
                Ok(w[0] * self.z(a) + w[1] * self.z(b) + w[2] * self.z(c))
            }
            _ => Err(outside(
                path,
                "convex hull of the soundings".into(),
                format!("point {d} m along the line"),
                p,
            )),
        }
    }

    fn check_edge(&self, path: &Path, edge: f64, p: [f64; 2], d: f64) -> Result<(), BathyError> {
        if edge <= self.limit() {
            return Ok(());
        }
        Err(BathyError::Hole {
            path: path.to_path_buf(),
            distance: d,
            x: p[0],
            y: p[1],
            edge,
            limit: self.limit(),
        })
    }

    /// Walks every triangle the line crosses (samples may step over a small hole); refuses
    /// the first with an edge over the limit, at the point where the line meets it.
    pub fn check_crossing(&self, path: &Path, line: &Line) -> Result<(), BathyError> {
        let (a, b) = (
            Point2::new(line.start[0], line.start[1]),
            Point2::new(line.end[0], line.end[1]),
        );
        for hit in LineIntersectionIterator::new(&self.tri, a, b) {
            let (edge, faces) = match hit {
                Intersection::EdgeIntersection(e) => {
                    (e, [e.face().as_inner(), e.rev().face().as_inner()])
                }
                Intersection::EdgeOverlap(e) => (e, [None, None]),
                Intersection::VertexIntersection(_) => continue,
            };
            let mut longest = edge.length_2();
            for f in faces.into_iter().flatten() {
                longest = f
                    .adjacent_edges()
                    .iter()
                    .map(|e| e.length_2())
                    .fold(longest, f64::max);
            }
            let [p, q] = edge.positions();
            let t = crossing(line, [p.x, p.y], [q.x, q.y]);
            self.check_edge(path, longest.sqrt(), line.point_at(t), t * line.length())?;
        }
        Ok(())
    }
}

/// Fraction along `line` where it meets segment p-q (clamped to [0, 1]; the start if parallel).
fn crossing(line: &Line, p: [f64; 2], q: [f64; 2]) -> f64 {
    let (rx, ry) = (line.end[0] - line.start[0], line.end[1] - line.start[1]);
    let (sx, sy) = (q[0] - p[0], q[1] - p[1]);
    let den = rx * sy - ry * sx;
    if den == 0.0 {
        // Along the edge: the edge's first point, projected on the line.
        let t = ((p[0] - line.start[0]) * rx + (p[1] - line.start[1]) * ry) / (rx * rx + ry * ry);
        return t.clamp(0.0, 1.0);
    }
    let t = ((p[0] - line.start[0]) * sy - (p[1] - line.start[1]) * sx) / den;
    t.clamp(0.0, 1.0)
}
