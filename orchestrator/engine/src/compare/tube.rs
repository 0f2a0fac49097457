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
//!
//! Non-finite reference values (NaN, ±inf) take no part in the band: they neither widen it
//! nor size it; [`super::compare`] requires NEW to hold the same value at their
//! times. The band's bounds are finite: sizing that would overflow is reported
//! ([`TubeSize::overflow`]) and each bound is kept within ±`f64::MAX`.

/// `y0` to `y1` at fraction `f` ∈ [0, 1], without overflowing between two huge values of
/// opposite signs (1e308 and −1e308).
fn lerp(y0: f64, y1: f64, f: f64) -> f64 {
    let d = y1 - y0;
    if d.is_finite() {
        y0 + d * f
    } else {
        y0 * (1.0 - f) + y1 * f
    }
}

/// Linear interpolation of `(t, y)` at `x` (`t` increasing, `x` within its range;
/// outside, the end value). Next to a non-finite value the result is not finite.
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
    if !(y0.is_finite() && y1.is_finite()) {
        return f64::NAN;
    }
    lerp(y0, y1, (x - t0) / (t1 - t0))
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
    /// Half-height, in the column's unit (finite).
    pub dy: f64,
}

impl TubeSize {
    /// csv-compare's default sizing (see the module documentation), over the finite values.
    pub fn relative(t: &[f64], y: &[f64], tol: f64, atol: f64, width: Option<f64>) -> TubeSize {
        let (lo, hi) = finite_range(y);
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
            dx: width.unwrap_or(tol * base_x).min(f64::MAX),
            dy: (tol * base_y + atol).min(f64::MAX),
        }
    }

    /// When the reference's finite values span more than `f64::MAX` (−1e308 … 1e308), the
    /// relative height `tol · range` has no finite value: the range, for the message.
    pub fn overflow(y: &[f64]) -> Option<(f64, f64)> {
        let (lo, hi) = finite_range(y);
        (hi >= lo && !(hi - lo).is_finite()).then_some((lo, hi))
    }
}

/// The smallest and largest finite value (`(inf, -inf)` if none).
fn finite_range(y: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in y.iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo, hi)
}

/// Lower and upper tube bounds around the reference `(t, y)` at each time of `at`, over
/// the reference's finite values. A time farther than `dx` outside the reference's range,
/// or one whose window holds no finite reference value, has no bounds (NaN).
pub fn bounds(t: &[f64], y: &[f64], size: TubeSize, at: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut lo = Vec::with_capacity(at.len());
    let mut hi = Vec::with_capacity(at.len());
    if t.is_empty() {
        return (vec![f64::NAN; at.len()], vec![f64::NAN; at.len()]);
    }
    // NaN is ignored by f64::min/max, so non-finite values become NaN here.
    let finite: Vec<f64> = y
        .iter()
        .map(|&v| if v.is_finite() { v } else { f64::NAN })
        .collect();
    let table = SparseTable::new(&finite);
    let (t0, t1) = (t[0], t[t.len() - 1]);
    for &x in at {
        let a = (x - size.dx).max(t0);
        let b = (x + size.dx).min(t1);
        if a > b {
            lo.push(f64::NAN);
            hi.push(f64::NAN);
            continue;
        }
        let ya = interp(t, &finite, a);
        let yb = interp(t, &finite, b);
        let (mut mn, mut mx) = (ya.min(yb), ya.max(yb));
        // Vertices strictly inside (a, b).
        let i = t.partition_point(|&v| v <= a);
        let j = t.partition_point(|&v| v < b);
        if i < j {
            let (vmin, vmax) = table.query(i, j - 1);
            mn = mn.min(vmin);
            mx = mx.max(vmax);
        }
        if mn.is_nan() || mx.is_nan() {
            lo.push(f64::NAN);
            hi.push(f64::NAN);
            continue;
        }
        lo.push((mn - size.dy).max(f64::MIN));
        hi.push((mx + size.dy).min(f64::MAX));
    }
    (lo, hi)
}
