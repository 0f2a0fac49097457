//! Seafloor profile along the track: a seeded synthetic von Kármán profile (Goff & Jordan
//! 1988) or a CSV (x, depth) profile, both linearly interpolated. Outside the profile's
//! x-range is an error, never an extrapolation.
//!
//! The synthesis's inverse transform is `realfft` (on `rustfft`), not a hand-written FFT: a
//! maintained, tested library, any length (we keep powers of two so the random draws stay
//! one per coefficient as before), and a real-output transform that needs only the half
//! spectrum. Replacing our radix-2 transform moved the default world's seafloor by rounding
//! only (measured in `docs/sensor-suite.md`).

use crate::rng::NoiseStream;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of the seafloor model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SeafloorError {
    /// A query outside the profile.
    #[error("x = {x} m is outside the seafloor profile [{min}, {max}] m")]
    OutOfRange {
        /// The query, m.
        x: f64,
        /// The profile's first x, m.
        min: f64,
        /// The profile's last x, m.
        max: f64,
    },
    /// A parameter or profile value is invalid; `field` names it.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field, e.g. `seafloor_hurst` or `seafloor point 3 x`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The CSV file could not be read.
    #[error("seafloor CSV {path}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// Why, with the line number where there is one.
        message: String,
    },
}

/// Largest seafloor CSV read (64 MiB, about two million points).
pub const MAX_SEAFLOOR_CSV: u64 = 64 << 20;

/// Reads a user-named text file whole, refusing what is not a regular file (`/dev/zero`, a
/// FIFO) and anything over `limit` bytes, also if it grows while being read.
pub fn read_capped(path: &Path, limit: u64) -> Result<String, String> {
    use std::io::Read;
    let m = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !m.is_file() {
        return Err("not a regular file".into());
    }
    let too_big = |n: u64| format!("{n} bytes, more than the {limit} bytes allowed");
    if m.len() > limit {
        return Err(too_big(m.len()));
    }
    let mut buf = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut buf))
        .map_err(|e| e.to_string())?;
    if buf.len() as u64 > limit {
        return Err(too_big(buf.len() as u64));
    }
    String::from_utf8(buf).map_err(|e| format!("not UTF-8: {e}"))
}

fn invalid(field: &str, reason: impl Into<String>) -> SeafloorError {
    SeafloorError::Invalid {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// A piecewise-linear profile depth(x), x strictly increasing. Deserialization re-validates,
/// so a restored state cannot hold an invalid profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawProfile")]
pub struct Profile {
    xs: Vec<f64>,
    depths: Vec<f64>,
}

#[derive(Deserialize)]
struct RawProfile {
    xs: Vec<f64>,
    depths: Vec<f64>,
}

impl TryFrom<RawProfile> for Profile {
    type Error = SeafloorError;
    fn try_from(r: RawProfile) -> Result<Self, Self::Error> {
        Profile::new(r.xs, r.depths)
    }
}

impl Profile {
    /// Build and validate (≥ 2 points, finite, x strictly increasing).
    pub fn new(xs: Vec<f64>, depths: Vec<f64>) -> Result<Self, SeafloorError> {
        if xs.len() != depths.len() {
            return Err(invalid("seafloor", "x and depth columns differ in length"));
        }
        if xs.len() < 2 {
            return Err(invalid("seafloor", "a profile needs at least 2 points"));
        }
        for (i, (&x, &d)) in xs.iter().zip(&depths).enumerate() {
            if !x.is_finite() {
                return Err(invalid(&format!("seafloor point {i} x"), "not finite"));
            }
            if !d.is_finite() {
                return Err(invalid(&format!("seafloor point {i} depth"), "not finite"));
            }
            if i > 0 && x <= xs[i - 1] {
                return Err(invalid(
                    &format!("seafloor point {i} x"),
                    format!("x must increase strictly ({x} after {})", xs[i - 1]),
                ));
            }
            // Interpolation takes differences of neighbours: they must be finite too, or
            // depth_at gives NaN/inf between finite points (found by fuzzing: depths 1e308,
            // -1e308).
            if i > 0 && !(x - xs[i - 1]).is_finite() {
                return Err(invalid(
                    &format!("seafloor point {i} x"),
                    format!(
                        "{x} is too far from {} (the difference overflows)",
                        xs[i - 1]
                    ),
                ));
            }
            if i > 0 && !(d - depths[i - 1]).is_finite() {
                return Err(invalid(
                    &format!("seafloor point {i} depth"),
                    format!(
                        "{d} is too far from {} (the difference overflows)",
                        depths[i - 1]
                    ),
                ));
            }
        }
        Ok(Profile { xs, depths })
    }

    /// The x-range `(min, max)`, m.
    pub fn range(&self) -> (f64, f64) {
        (self.xs[0], self.xs[self.xs.len() - 1])
    }

    /// Profile nodes.
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// Depths at the nodes.
    pub fn depths(&self) -> &[f64] {
        &self.depths
    }

    /// `xs.partition_point(|&v| v <= x)` for `x` in range. Profiles are (nearly) uniform
    /// grids, so the node is guessed by proportion and confirmed by its neighbours; a guess
    /// more than two nodes off falls back to the binary search. Same answer either way.
    fn first_above(&self, x: f64) -> usize {
        let xs = &self.xs;
        let n = xs.len();
        let (min, max) = (xs[0], xs[n - 1]);
        let guess = ((x - min) / (max - min) * (n - 1) as f64) as usize;
        // partition_point = i  ⇔  xs[i-1] <= x < xs[i] (with the ends open).
        let is = |i: usize| (i == 0 || xs[i - 1] <= x) && (i == n || x < xs[i]);
        let lo = guess.saturating_sub(2);
        let hi = (guess + 3).min(n);
        (lo..=hi)
            .find(|&i| is(i))
            .unwrap_or_else(|| xs.partition_point(|&v| v <= x))
    }

    /// Seafloor depth at `x` (linear interpolation), error outside the range.
    pub fn depth_at(&self, x: f64) -> Result<f64, SeafloorError> {
        self.check_in_range(x)?;
        Ok(self.interpolate(x, self.first_above(x)))
    }

    /// `x` within the profile's range (NaN is not).
    fn check_in_range(&self, x: f64) -> Result<(), SeafloorError> {
        let (min, max) = self.range();
        if x >= min && x <= max {
            Ok(())
        } else {
            Err(SeafloorError::OutOfRange { x, min, max })
        }
    }

    /// [`Profile::depth_at`] with a hint: `hint` holds the node found for the previous query
    /// and is updated. A track moves little between queries, so the segment is usually the
    /// hinted one or the next; the answer (and its arithmetic) is the same as without it.
    #[inline]
    pub fn depth_near(&self, x: f64, hint: &mut usize) -> Result<f64, SeafloorError> {
        self.check_in_range(x)?;
        let xs = &self.xs;
        let n = xs.len();
        // partition_point = i  ⇔  xs[i-1] <= x < xs[i] (with the ends open).
        let is = |i: usize| i <= n && (i == 0 || xs[i - 1] <= x) && (i == n || x < xs[i]);
        let h = *hint;
        let found = if is(h) {
            h
        } else if h < n && is(h + 1) {
            h + 1
        } else {
            self.first_above(x)
        };
        *hint = found;
        Ok(self.interpolate(x, found))
    }

    /// Linear interpolation at `x` on the segment ending at node `first_above` (the first
    /// node strictly greater than x), clamped so [i-1, i] is a valid segment.
    #[inline]
    fn interpolate(&self, x: f64, first_above: usize) -> f64 {
        let i = first_above.clamp(1, self.xs.len() - 1);
        let (x0, x1) = (self.xs[i - 1], self.xs[i]);
        let (d0, d1) = (self.depths[i - 1], self.depths[i]);
        // The fraction first: (d1 − d0)·(x − x0) overflows for spans near f64::MAX (found by
        // fuzzing).
        d0 + (d1 - d0) * ((x - x0) / (x1 - x0))
    }

    /// Read a CSV of `x, depth` rows (m). An optional header line, blank lines and lines
    /// starting with `#` are skipped; extra columns are an error.
    pub fn from_csv_path(path: &Path) -> Result<Self, SeafloorError> {
        let text = read_capped(path, MAX_SEAFLOOR_CSV).map_err(|message| SeafloorError::Csv {
            path: path.to_path_buf(),
            message,
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parse CSV text (see [`Profile::from_csv_path`]); `path` is only used in messages.
    pub fn from_csv_str(text: &str, path: &Path) -> Result<Self, SeafloorError> {
        let (xs, depths) = parse_x_depth_csv(text).map_err(|(line, m)| SeafloorError::Csv {
            path: path.to_path_buf(),
            message: format!("line {line}: {m}"),
        })?;
        Profile::new(xs, depths).map_err(|e| SeafloorError::Csv {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// The rows of an `x, depth` CSV (m), as a seafloor profile and the Planner's prior map
/// are written: an optional header line, blank lines and lines starting with `#` are
/// skipped; anything else that is not two finite numbers is an error `(line, message)`.
pub fn parse_x_depth_csv(text: &str) -> Result<(Vec<f64>, Vec<f64>), (u64, String)> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let (mut xs, mut depths) = (Vec::new(), Vec::new());
    for (idx, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| (idx as u64 + 1, e.to_string()))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(idx as u64 + 1);
        if rec.iter().all(|f| f.is_empty()) {
            continue;
        }
        if rec.len() != 2 {
            return Err((
                line,
                format!("expected 2 columns (x, depth), got {}", rec.len()),
            ));
        }
        match (rec[0].parse::<f64>(), rec[1].parse::<f64>()) {
            (Ok(x), Ok(d)) if x.is_finite() && d.is_finite() => {
                xs.push(x);
                depths.push(d);
            }
            (Ok(_), Ok(_)) => return Err((line, "non-finite value".to_string())),
            _ if xs.is_empty() && idx == 0 => continue, // header
            _ => {
                return Err((
                    line,
                    format!("cannot parse `{}`, `{}` as numbers", &rec[0], &rec[1]),
                ))
            }
        }
    }
    Ok((xs, depths))
}

/// One-sided shape of the 1-D von Kármán spectrum along a profile through an isotropic
/// Goff & Jordan (1988) surface: `(1 + (kλ)²)^−(ν + 1/2)`, with λ the characteristic length
/// (1/k₀) and ν the Hurst number. Its high-wavenumber slope is −(2ν + 1) in log-log.
pub fn von_karman_shape(k: f64, length: f64, hurst: f64) -> f64 {
    (1.0 + (k * length).powi(2)).powf(-(hurst + 0.5))
}

/// Parameters of a synthetic von Kármán profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VonKarman {
    /// Mean depth at the centre of the x-range, m.
    pub mean_depth: f64,
    /// rms height H of the stochastic relief, m (≥ 0).
    pub rms_height: f64,
    /// Characteristic length λ = 1/k₀, m (> 0).
    pub length: f64,
    /// Hurst number ν, in (0, 1].
    pub hurst: f64,
    /// Regional slope (depth increase per metre of x, dimensionless; > 0 deepens along x).
    pub slope: f64,
    /// Start of the profile, m.
    pub x_min: f64,
    /// End of the profile, m.
    pub x_max: f64,
    /// Grid spacing, m (> 0).
    pub dx: f64,
}

/// Largest synthetic grid, points (guards against a mistyped `dx`).
pub const MAX_GRID_POINTS: usize = 5_000_000;

impl VonKarman {
    /// Check every field; the error names it (prefixed by `prefix`, e.g. `seafloor.`).
    pub fn validate(&self, prefix: &str) -> Result<(), SeafloorError> {
        let f = |name: &str| format!("{prefix}{name}");
        let fields = [
            ("mean_depth", self.mean_depth),
            ("rms_height", self.rms_height),
            ("length", self.length),
            ("hurst", self.hurst),
            ("slope", self.slope),
            ("x_min", self.x_min),
            ("x_max", self.x_max),
            ("dx", self.dx),
        ];
        for (name, v) in fields {
            if !v.is_finite() {
                return Err(invalid(&f(name), "must be finite"));
            }
        }
        if self.rms_height < 0.0 {
            return Err(invalid(&f("rms_height"), "must be ≥ 0"));
        }
        if self.length <= 0.0 {
            return Err(invalid(&f("length"), "must be > 0"));
        }
        if !(self.hurst > 0.0 && self.hurst <= 1.0) {
            return Err(invalid(&f("hurst"), "must be in (0, 1]"));
        }
        if self.dx <= 0.0 {
            return Err(invalid(&f("dx"), "must be > 0"));
        }
        if self.x_max <= self.x_min {
            return Err(invalid(&f("x_max"), "must be greater than x_min"));
        }
        if (self.x_max - self.x_min) / self.dx > MAX_GRID_POINTS as f64 {
            return Err(invalid(
                &f("dx"),
                format!("more than {MAX_GRID_POINTS} grid points"),
            ));
        }
        if 10.0 * self.length / self.dx > 4.0 * MAX_GRID_POINTS as f64 {
            return Err(invalid(
                &f("length"),
                format!(
                    "the synthesis grid (profile + 10 λ) exceeds {} points",
                    4 * MAX_GRID_POINTS
                ),
            ));
        }
        Ok(())
    }

    /// Number of grid points of the profile.
    pub fn grid_points(&self) -> usize {
        ((self.x_max - self.x_min) / self.dx).ceil() as usize + 1
    }

    /// FFT length used for the synthesis: a power of two ≥ twice the profile and ≥ the
    /// profile plus 10 λ, so the periodic realisation's wrap-around is far away.
    pub fn fft_len(&self) -> usize {
        let n = self.grid_points();
        let extra = (10.0 * self.length / self.dx).ceil() as usize;
        (2 * n).max(n + extra).next_power_of_two()
    }

    /// The stochastic relief on the FFT grid (length [`Self::fft_len`], zero mean over the
    /// period, expected variance `rms_height²`), drawn from `stream`.
    ///
    /// Spectral synthesis: Fourier coefficients c_m, m = 1..N/2−1, complex Gaussian with
    /// E|c_m|² ∝ S(k_m) (the von Kármán shape), Hermitian-completed and inverse-transformed.
    /// The m = 0 (mean) and Nyquist terms are zero. The variance is normalised with the
    /// theoretical sum Σ 2 E|c_m|² = H², not with the sample, so the sample rms scatters
    /// around H as a real stationary process does. The transform is `realfft`'s
    /// complex-to-real inverse, `h_j = Σ_m c_m e^{+2πi mj/N}` (no 1/N factor).
    pub fn relief_on_fft_grid(&self, stream: &mut NoiseStream) -> Result<Vec<f64>, SeafloorError> {
        let n = self.fft_len();
        let period = n as f64 * self.dx;
        let shape: Vec<f64> = (0..n / 2)
            .map(|m| {
                if m == 0 {
                    0.0
                } else {
                    von_karman_shape(2.0 * PI * m as f64 / period, self.length, self.hurst)
                }
            })
            .collect();
        let total: f64 = shape.iter().sum::<f64>() * 2.0;
        let inverse = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        // Half spectrum m = 0..=N/2; the other half is the conjugate (a real profile).
        let mut spectrum = inverse.make_input_vec();
        if total > 0.0 {
            let scale = self.rms_height / total.sqrt();
            for m in 1..n / 2 {
                // E|c|² = S·scale²: each of re, im has variance S·scale²/2.
                let amp = (shape[m] / 2.0).sqrt() * scale;
                let a = amp * stream.standard_normal();
                let b = amp * stream.standard_normal();
                spectrum[m] = Complex::new(a, b);
            }
        }
        let mut relief = inverse.make_output_vec();
        inverse
            .process(&mut spectrum, &mut relief)
            .map_err(|e| invalid("seafloor", format!("inverse FFT of {n} points: {e}")))?;
        Ok(relief)
    }

    /// Draw a profile: mean depth + slope·(x − x_centre) + relief, on the grid x_min + i·dx
    /// (the last node clamped to x_max).
    pub fn synthesize(&self, stream: &mut NoiseStream) -> Result<Profile, SeafloorError> {
        self.validate("seafloor_")?;
        let relief = self.relief_on_fft_grid(stream)?;
        let n = self.grid_points();
        let xc = 0.5 * (self.x_min + self.x_max);
        let mut xs = Vec::with_capacity(n);
        let mut depths = Vec::with_capacity(n);
        for (i, h) in relief.iter().take(n).enumerate() {
            let x = (self.x_min + i as f64 * self.dx).min(self.x_max);
            if i > 0 && x <= xs[i - 1] {
                break;
            }
            xs.push(x);
            depths.push(self.mean_depth + self.slope * (x - xc) + h);
        }
        Profile::new(xs, depths)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guessed_segment_is_the_binary_search_one() {
        // Uniform (with rounding in the nodes), clustered and two-node grids; points on and
        // between nodes and at both ends.
        let uniform: Vec<f64> = (0..=2000).map(|i| -500.0 + 0.7 * i as f64).collect();
        let clustered: Vec<f64> = (0..300).map(|i| (i as f64 / 30.0).powi(4)).collect();
        for xs in [uniform, clustered, vec![-1.0, 3.0]] {
            let depths = vec![1000.0; xs.len()];
            let p = Profile::new(xs.clone(), depths).unwrap();
            let (a, b) = (xs[0], xs[xs.len() - 1]);
            let mut probes: Vec<f64> = xs.clone();
            probes.extend((0..5000).map(|k| a + (b - a) * k as f64 / 4999.0));
            probes.extend(xs.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            for x in probes {
                assert_eq!(p.first_above(x), xs.partition_point(|&v| v <= x), "x = {x}");
            }
        }
    }

    #[test]
    fn hinted_depth_is_the_unhinted_one_bit_for_bit() {
        // A varying profile; queries walking forward, backward, jumping, and on nodes, with
        // the hint carried along and with stale or out-of-range hints.
        let xs: Vec<f64> = (0..=600).map(|i| -300.0 + 1.3 * i as f64).collect();
        let depths: Vec<f64> = xs
            .iter()
            .map(|x| 2000.0 + 40.0 * (x / 37.0).sin())
            .collect();
        let p = Profile::new(xs.clone(), depths).unwrap();
        let (a, b) = p.range();
        let mut walk: Vec<f64> = (0..4000).map(|k| a + (b - a) * k as f64 / 3999.0).collect();
        walk.extend(walk.clone().iter().rev());
        walk.extend(xs.iter().step_by(7));
        walk.extend([b, a, 0.5 * (a + b), b]);
        let mut hint = 0;
        for &x in &walk {
            let want = p.depth_at(x).unwrap();
            assert_eq!(
                p.depth_near(x, &mut hint).unwrap().to_bits(),
                want.to_bits(),
                "x = {x}"
            );
            for stale in [0, 5, 599, 600, 601, 10_000, usize::MAX] {
                let mut h = stale;
                assert_eq!(p.depth_near(x, &mut h).unwrap().to_bits(), want.to_bits());
                assert_eq!(h, xs.partition_point(|&v| v <= x));
            }
        }
        let mut h = 3;
        assert!(p.depth_near(b + 1.0, &mut h).is_err());
        assert!(p.depth_near(f64::NAN, &mut h).is_err());
    }

    #[test]
    fn hinted_depth_survives_random_jumps_ends_and_nan() {
        // Random positions: small moves along the track mixed with jumps back and forth,
        // beyond either end and NaN; after every query (refused or not) the carried hint
        // gives the unhinted answer bit for bit, on a uniform and on a clustered grid.
        let uniform: Vec<f64> = (0..=3000).map(|i| -1000.0 + 2.0 * i as f64).collect();
        let clustered: Vec<f64> = (0..400).map(|i| (i as f64 / 40.0).powi(3)).collect();
        for xs in [uniform, clustered] {
            let depths: Vec<f64> = xs
                .iter()
                .map(|x| 2000.0 + 25.0 * (x / 53.0).cos())
                .collect();
            let p = Profile::new(xs.clone(), depths).unwrap();
            let (a, b) = p.range();
            let mut rng = NoiseStream::new(11, "hint");
            let mut hint = 0;
            let mut x = a;
            for k in 0..20_000 {
                let r = rng.standard_normal();
                x = match k % 50 {
                    7 => a - 1.0 - r.abs(),
                    19 => b + 1.0 + r.abs(),
                    23 => f64::NAN,
                    31 => a,
                    37 => b,
                    41 => xs[(r.abs() * 97.0) as usize % xs.len()],
                    0 | 13 | 29 => a + (b - a) * (0.5 + 0.2 * r).clamp(0.0, 1.0),
                    _ if x.is_nan() || x < a || x > b => 0.5 * (a + b),
                    _ => (x + 0.7 * r).clamp(a, b),
                };
                match (p.depth_at(x), p.depth_near(x, &mut hint)) {
                    (Ok(want), Ok(got)) => assert_eq!(got.to_bits(), want.to_bits(), "x = {x}"),
                    (Err(want), Err(got)) => assert_eq!(got.to_string(), want.to_string()),
                    (want, got) => panic!("x = {x}: {got:?}, unhinted {want:?}"),
                }
            }
        }
    }

    /// |X_m|² of the forward DFT X_m = Σ_j x_j e^{−2πi mj/N}, m = 0..=N/2 (`realfft`).
    fn periodogram(x: &[f64]) -> Vec<f64> {
        let fwd = RealFftPlanner::<f64>::new().plan_fft_forward(x.len());
        let mut input = x.to_vec();
        let mut out = fwd.make_output_vec();
        fwd.process(&mut input, &mut out).unwrap();
        out.iter().map(|c| c.norm_sqr()).collect()
    }

    /// The library's inverse against the defining sum on a small grid: the same draws from
    /// the same stream, summed directly as h_j = Σ_{m=1}^{N/2−1} 2 (a_m cos θ − b_m sin θ),
    /// θ = 2π mj/N. Fails on a wrong sign of the exponent, a lost factor 2 or a 1/N.
    #[test]
    fn synthesis_equals_the_direct_inverse_dft_on_a_small_grid() {
        let vk = VonKarman {
            x_max: 15.0,
            length: 2.0,
            ..params(3.0, 2.0, 0.7)
        };
        let n = vk.fft_len();
        assert_eq!(n, 64);
        let fast = vk
            .relief_on_fft_grid(&mut NoiseStream::new(11, "seafloor"))
            .unwrap();
        let period = n as f64 * vk.dx;
        let shape: Vec<f64> = (0..n / 2)
            .map(|m| match m {
                0 => 0.0,
                _ => von_karman_shape(2.0 * PI * m as f64 / period, vk.length, vk.hurst),
            })
            .collect();
        let scale = vk.rms_height / (2.0 * shape.iter().sum::<f64>()).sqrt();
        let mut stream = NoiseStream::new(11, "seafloor");
        let coef: Vec<(f64, f64)> = (1..n / 2)
            .map(|m| {
                let amp = (shape[m] / 2.0).sqrt() * scale;
                (
                    amp * stream.standard_normal(),
                    amp * stream.standard_normal(),
                )
            })
            .collect();
        let peak = fast.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for (j, h) in fast.iter().enumerate() {
            let direct: f64 = coef
                .iter()
                .enumerate()
                .map(|(i, (a, b))| {
                    let t = 2.0 * PI * ((i + 1) * j) as f64 / n as f64;
                    2.0 * (a * t.cos() - b * t.sin())
                })
                .sum();
            assert!((h - direct).abs() < 1e-12 * peak, "j {j}: {h} vs {direct}");
        }
    }

    /// The mean periodogram over seeds against the closed form: E|X_m|² = N²·H²·S(k_m)/Σ 2S,
    /// S the von Kármán shape. Averaged over 20 seeds and over octave bands of k (each band
    /// ≥ 640 exponential variates, so ±4 % one sigma), every band within 15 %.
    #[test]
    fn mean_periodogram_matches_the_von_karman_spectrum() {
        let vk = params(50.0, 200.0, 0.8);
        let n = vk.fft_len();
        let seeds = 20;
        let mut psd = vec![0.0; n / 2 + 1];
        for seed in 0..seeds {
            let h = vk
                .relief_on_fft_grid(&mut NoiseStream::new(seed, "seafloor"))
                .unwrap();
            for (p, v) in psd.iter_mut().zip(periodogram(&h)) {
                *p += v / seeds as f64;
            }
        }
        let period = n as f64 * vk.dx;
        let shape = |m: usize| von_karman_shape(2.0 * PI * m as f64 / period, vk.length, vk.hurst);
        let total: f64 = 2.0 * (1..n / 2).map(shape).sum::<f64>();
        let expect = |m: usize| (n as f64).powi(2) * vk.rms_height.powi(2) * shape(m) / total;
        let (mut lo, mut bands) = (32, 0);
        while 2 * lo < n / 2 {
            let (got, want): (f64, f64) = (lo..2 * lo)
                .map(|m| (psd[m], expect(m)))
                .fold((0.0, 0.0), |(g, w), (a, b)| (g + a, w + b));
            eprintln!("m {lo}..{}: measured/closed form {:.4}", 2 * lo, got / want);
            assert!((got / want - 1.0).abs() < 0.15, "m {lo}: {}", got / want);
            lo *= 2;
            bands += 1;
        }
        assert!(bands >= 8, "{bands} bands");
        // The mean and Nyquist terms are zero by construction.
        assert!(psd[0] < 1e-12 * expect(1) && psd[n / 2] < 1e-12 * expect(1));
    }

    #[test]
    fn profile_interpolates_and_refuses_to_extrapolate() {
        let p = Profile::new(vec![0.0, 10.0, 30.0], vec![2000.0, 2010.0, 1990.0]).unwrap();
        assert_eq!(p.depth_at(0.0).unwrap(), 2000.0);
        assert_eq!(p.depth_at(5.0).unwrap(), 2005.0);
        assert_eq!(p.depth_at(20.0).unwrap(), 2000.0);
        assert_eq!(p.depth_at(30.0).unwrap(), 1990.0);
        assert!(matches!(
            p.depth_at(30.001),
            Err(SeafloorError::OutOfRange { .. })
        ));
        assert!(matches!(
            p.depth_at(-1.0),
            Err(SeafloorError::OutOfRange { .. })
        ));
        assert!(matches!(
            p.depth_at(f64::NAN),
            Err(SeafloorError::OutOfRange { .. })
        ));
    }

    #[test]
    fn deserialization_revalidates_the_profile() {
        let good = Profile::new(vec![0.0, 1.0], vec![5.0, 6.0]).unwrap();
        let json = serde_json::to_string(&good).unwrap();
        assert_eq!(serde_json::from_str::<Profile>(&json).unwrap(), good);
        let bad = r#"{"xs":[1.0,0.0],"depths":[5.0,6.0]}"#;
        assert!(serde_json::from_str::<Profile>(bad).is_err());
        let empty = r#"{"xs":[],"depths":[]}"#;
        assert!(serde_json::from_str::<Profile>(empty).is_err());
    }

    #[test]
    fn csv_profile_parses_header_comments_and_reports_bad_rows() {
        let ok = "# Sentry log\nx,depth\n0, 2000\n\n5,2001.5\n10,2003\n";
        let p = Profile::from_csv_str(ok, Path::new("t.csv")).unwrap();
        assert_eq!(p.xs(), &[0.0, 5.0, 10.0]);
        assert_eq!(p.depth_at(7.5).unwrap(), 2002.25);
        let bad = "x,depth\n0,2000\n5,abc\n";
        let e = Profile::from_csv_str(bad, Path::new("t.csv")).unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let unsorted = "0,2000\n5,2001\n4,2002\n";
        let e = Profile::from_csv_str(unsorted, Path::new("t.csv")).unwrap_err();
        assert!(e.to_string().contains("increase"), "{e}");
        let nan = "0,2000\n5,NaN\n";
        assert!(Profile::from_csv_str(nan, Path::new("t.csv")).is_err());
    }

    fn params(rms: f64, length: f64, hurst: f64) -> VonKarman {
        VonKarman {
            mean_depth: 2000.0,
            rms_height: rms,
            length,
            hurst,
            slope: 0.0,
            x_min: 0.0,
            x_max: 16383.0,
            dx: 1.0,
        }
    }

    #[test]
    fn synthetic_rms_height_matches_over_seeds() {
        // λ much shorter than the profile, so the window mean barely biases the rms.
        let vk = params(40.0, 100.0, 0.8);
        let seeds = 40;
        let mut var_sum = 0.0;
        for seed in 0..seeds {
            let mut s = NoiseStream::new(seed, "seafloor");
            let p = vk.synthesize(&mut s).unwrap();
            let d = p.depths();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            var_sum += d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64;
        }
        let rms = (var_sum / seeds as f64).sqrt();
        eprintln!("synthetic rms over {seeds} seeds: {rms:.3} m (requested 40 m)");
        assert!((rms / 40.0 - 1.0).abs() < 0.03, "rms {rms}");
    }

    #[test]
    fn synthetic_high_wavenumber_slope_is_minus_two_nu_plus_one() {
        for hurst in [0.5, 0.9] {
            let vk = params(50.0, 200.0, hurst);
            let n = vk.fft_len();
            let mut psd = vec![0.0; n / 2];
            let seeds = 20;
            for seed in 0..seeds {
                let mut s = NoiseStream::new(seed, "seafloor");
                let h = vk.relief_on_fft_grid(&mut s).unwrap();
                for (p, v) in psd.iter_mut().zip(periodogram(&h)) {
                    *p += v;
                }
            }
            // Least-squares slope of log PSD vs log k over kλ ∈ [20, 200].
            let period = n as f64 * vk.dx;
            let (mut sx, mut sy, mut sxx, mut sxy, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (m, &p) in psd.iter().enumerate().skip(1) {
                let k = 2.0 * PI * m as f64 / period;
                let kl = k * vk.length;
                if (20.0..=200.0).contains(&kl) {
                    let (x, y) = (k.ln(), p.ln());
                    sx += x;
                    sy += y;
                    sxx += x * x;
                    sxy += x * y;
                    cnt += 1.0;
                }
            }
            let slope = (cnt * sxy - sx * sy) / (cnt * sxx - sx * sx);
            let expect = -(2.0 * hurst + 1.0);
            eprintln!("ν {hurst}: high-k slope {slope:.4} (expected {expect})");
            assert!(
                (slope - expect).abs() < 0.05,
                "ν {hurst}: slope {slope} vs {expect}"
            );
        }
    }

    #[test]
    fn synthesis_is_seeded_and_includes_mean_and_slope() {
        let mut vk = params(30.0, 500.0, 0.8);
        vk.x_max = 4000.0;
        vk.slope = 0.01;
        let a = vk.synthesize(&mut NoiseStream::new(3, "seafloor")).unwrap();
        let b = vk.synthesize(&mut NoiseStream::new(3, "seafloor")).unwrap();
        let c = vk.synthesize(&mut NoiseStream::new(4, "seafloor")).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.range(), (0.0, 4000.0));
        // Flat case recovers mean depth + slope exactly.
        vk.rms_height = 0.0;
        let f = vk.synthesize(&mut NoiseStream::new(3, "seafloor")).unwrap();
        assert!((f.depth_at(2000.0).unwrap() - 2000.0).abs() < 1e-9);
        assert!((f.depth_at(3000.0).unwrap() - 2010.0).abs() < 1e-9);
    }

    #[test]
    fn synthesis_rejects_bad_parameters_by_name() {
        let mut vk = params(30.0, 500.0, 0.8);
        vk.hurst = 1.5;
        let e = vk.synthesize(&mut NoiseStream::new(1, "s")).unwrap_err();
        assert!(e.to_string().contains("seafloor_hurst"), "{e}");
        vk.hurst = 0.8;
        vk.length = f64::NAN;
        let e = vk.synthesize(&mut NoiseStream::new(1, "s")).unwrap_err();
        assert!(e.to_string().contains("seafloor_length"), "{e}");
    }

    /// Found by fuzzing (orchestrator/fuzz, `seafloor_csv`): depths 1e308 and -1e308 are
    /// each finite, but depth_at between them was NaN.
    #[test]
    fn neighbours_whose_difference_overflows_are_refused() {
        let e = Profile::from_csv_str("x,depth\n0,1e308\n1,-1e308\n", Path::new("p.csv"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("seafloor point 1 depth") && e.contains("overflows"),
            "{e}"
        );
        let e = Profile::new(vec![-1e308, 1e308], vec![0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("seafloor point 1 x") && e.contains("overflows"),
            "{e}"
        );
        // A span near f64::MAX: the product (d1 − d0)·(x − x0) overflowed before dividing.
        let p = Profile::new(vec![-1.79, f64::MAX], vec![0.0, 7.0]).unwrap();
        assert_eq!(p.depth_at(f64::MAX).unwrap(), 7.0);
        // Large but representable differences interpolate to finite depths.
        let p = Profile::new(vec![0.0, 1.0], vec![8e307, -8e307]).unwrap();
        for x in [0.0, 0.25, 0.5, 1.0] {
            assert!(p.depth_at(x).unwrap().is_finite());
        }
    }
}
