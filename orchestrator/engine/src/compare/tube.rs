//! The tolerance tube of the Modelica Association's csv-compare ("rectangle algorithm"):
//! a rectangle of half-width `dx` (time) and half-height `dy` (value) is swept along the
//! reference polyline; the tube is the area it covers. At time `t` the tube spans
//! `[min r(s) − dy, max r(s) + dy]` over `s ∈ [t − dx, t + dx]`, where `r` is the reference
//! interpolated linearly. A value inside passes, so an event shifted by less than `dx` is not
//! a failure at every point around it, while a spike or a drift that leaves the band is.
//!
//! Tube size as csv-compare's default: `dx = tol·(t_end − t_start)`,
//! `dy = tol·(max r − min r)` (if the reference is constant: `tol·|r|`, and at least
//! `1e-16`), plus an absolute floor `atol` on `dy`; `dx` may be given in seconds instead.

/// Linear interpolation of `(t, y)` at `x` (`t` non-decreasing, `x` within its range;
/// outside, the end value). At a repeated time the first of the equal points is used.
pub fn interp(t: &[f64], y: &[f64], x: f64) -> f64 {
    let n = t.len();
    if n == 0 {
        return f64::NAN;
    }
    if x <= t[0] {
        return y[0];
    }
    if x >= t[n - 1] {
        return y[n - 1];
    }
    // First index with t[i] >= x (i >= 1 here).
    let i = t.partition_point(|&v| v < x);
    if t[i] == x {
        return y[i];
    }
    let (t0, t1, y0, y1) = (t[i - 1], t[i], y[i - 1], y[i]);
    y0 + (y1 - y0) * (x - t0) / (t1 - t0)
}

/// Range minimum and maximum over index intervals in O(1) after O(n log n) set-up.
struct SparseTable {
    min: Vec<Vec<f64>>,
    max: Vec<Vec<f64>>,
}

impl SparseTable {
    fn new(y: &[f64]) -> SparseTable {
        let mut min = vec![y.to_vec()];
        let mut max = vec![y.to_vec()];
        let mut w = 1;
        while 2 * w <= y.len() {
            let (pmin, pmax) = (&min[min.len() - 1], &max[max.len() - 1]);
            let n = pmin.len() - w;
            let nmin: Vec<f64> = (0..n).map(|i| pmin[i].min(pmin[i + w])).collect();
            let nmax: Vec<f64> = (0..n).map(|i| pmax[i].max(pmax[i + w])).collect();
            min.push(nmin);
            max.push(nmax);
            w *= 2;
        }
        SparseTable { min, max }
    }

    /// Min and max of `y[a..=b]` (a <= b).
    fn query(&self, a: usize, b: usize) -> (f64, f64) {
        let k = (usize::BITS - 1 - (b - a + 1).leading_zeros()) as usize;
        let j = b + 1 - (1 << k);
        (
            self.min[k][a].min(self.min[k][j]),
            self.max[k][a].max(self.max[k][j]),
        )
    }
}

/// The size of the tube around a reference column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeSize {
    /// Half-width in time, s.
    pub dx: f64,
    /// Half-height, in the column's unit.
    pub dy: f64,
}

impl TubeSize {
    /// csv-compare's default sizing (see the module documentation).
    pub fn relative(t: &[f64], y: &[f64], tol: f64, atol: f64, width: Option<f64>) -> TubeSize {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in y.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let mut base_y = if hi >= lo { hi - lo } else { 0.0 };
        if base_y == 0.0 && hi.is_finite() {
            base_y = hi.abs();
        }
        if base_y == 0.0 {
            base_y = 1e-16;
        }
        let base_x = match (t.first(), t.last()) {
            (Some(a), Some(b)) if b > a => b - a,
            (_, Some(b)) if *b != 0.0 => b.abs(),
            _ => 1.0,
        };
        TubeSize {
            dx: width.unwrap_or(tol * base_x),
            dy: tol * base_y + atol,
        }
    }
}

/// Lower and upper tube bounds around the reference `(t, y)` at each time of `at`.
/// A time farther than `dx` outside the reference's range has no bounds (NaN).
pub fn bounds(t: &[f64], y: &[f64], size: TubeSize, at: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut lo = Vec::with_capacity(at.len());
    let mut hi = Vec::with_capacity(at.len());
    if t.is_empty() {
        return (vec![f64::NAN; at.len()], vec![f64::NAN; at.len()]);
    }
    let table = SparseTable::new(y);
    let (t0, t1) = (t[0], t[t.len() - 1]);
    for &x in at {
        let a = (x - size.dx).max(t0);
        let b = (x + size.dx).min(t1);
        if a > b {
            lo.push(f64::NAN);
            hi.push(f64::NAN);
            continue;
        }
        let ya = interp(t, y, a);
        let yb = interp(t, y, b);
        let (mut mn, mut mx) = (ya.min(yb), ya.max(yb));
        // Vertices strictly inside (a, b).
        let i = t.partition_point(|&v| v <= a);
        let j = t.partition_point(|&v| v < b);
        if i < j {
            let (vmin, vmax) = table.query(i, j - 1);
            mn = mn.min(vmin);
            mx = mx.max(vmax);
        }
        lo.push(mn - size.dy);
        hi.push(mx + size.dy);
    }
    (lo, hi)
}
