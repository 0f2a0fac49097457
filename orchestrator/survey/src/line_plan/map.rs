//! The map along the line: a profile CSV (`x, depth` rows, the Planner's prior-map format,
//! read by drape_world's reader) or a grid / scattered soundings through
//! `drape_world::bathymetry`, resampled every `step` metres from the line's start.

use std::path::Path;

use drape_world::bathymetry::{BathyError, BathymetryMap, Line, VerticalSense};

use super::error::PlanError;
use super::MapProfile;

/// How the map's values are read (`--map-values`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Sense {
    /// Elevation when every value is ≤ 0, depth when every value is ≥ 0, else refused.
    Auto,
    /// Positive down.
    Depth,
    /// Positive up (negated to depth).
    Elevation,
}

/// The map of `path` along `line` (`X0,Y0:X1,Y1`; a profile: its x range when None),
/// sampled every `step` m (None: the map's own resolution). A .csv or .txt of two columns is
/// a profile; anything else goes to `drape_world::bathymetry`.
pub fn load(
    path: &Path,
    sense: Sense,
    line: Option<&str>,
    step: Option<f64>,
) -> Result<MapProfile, PlanError> {
    let map_err = |message: String| PlanError::Map {
        path: path.to_path_buf(),
        message,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if matches!(ext.as_str(), "csv" | "txt") {
        let text = std::fs::read_to_string(path).map_err(|e| map_err(e.to_string()))?;
        match drape_world::seafloor::parse_x_depth_csv(&text) {
            Ok((xs, values)) => return profile(path, xs, values, sense, line, step),
            // Three columns: soundings, for the bathymetry reader.
            Err((_, m)) if m.starts_with("expected 2 columns") => {}
            Err((l, m)) => return Err(map_err(format!("line {l}: {m}"))),
        }
    }
    grid(path, sense, line, step)
}

/// A grid or soundings along `line` through `drape_world::bathymetry`.
fn grid(
    path: &Path,
    sense: Sense,
    line: Option<&str>,
    step: Option<f64>,
) -> Result<MapProfile, PlanError> {
    let bathy = |e: BathyError| PlanError::Map {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let line_text = line.ok_or_else(|| {
        PlanError::Options(format!(
            "{}: a map needs --line X0,Y0:X1,Y1",
            path.display()
        ))
    })?;
    let l: Line = line_text
        .parse()
        .map_err(|e: BathyError| PlanError::Options(format!("--line: {e}")))?;
    let vs = match sense {
        Sense::Auto => VerticalSense::Auto,
        Sense::Depth => VerticalSense::Depth,
        Sense::Elevation => VerticalSense::Elevation,
    };
    let m = BathymetryMap::load(path, vs).map_err(bathy)?;
    let step = step.unwrap_or_else(|| m.resolution());
    let p = m.sample_line(&l, step).map_err(bathy)?;
    Ok(MapProfile {
        distance: p.distance,
        depth: p.depth,
        step: p.step,
        describe: m.describe(),
        line: line_text.to_string(),
    })
}

/// Depth from values read in `sense`.
fn to_depth(path: &Path, values: Vec<f64>, sense: Sense) -> Result<Vec<f64>, PlanError> {
    let elevation = match sense {
        Sense::Depth => false,
        Sense::Elevation => true,
        Sense::Auto if values.iter().all(|v| *v <= 0.0) => true,
        Sense::Auto if values.iter().all(|v| *v >= 0.0) => false,
        Sense::Auto => {
            return Err(PlanError::Map {
                path: path.to_path_buf(),
                message: "values of both signs: say --map-values depth or elevation".into(),
            })
        }
    };
    Ok(if elevation {
        values.into_iter().map(|v| -v).collect()
    } else {
        values
    })
}

/// A profile's x range `[x0, x1]` from `--line X0,Y0:X1,Y1` (the y's must be 0).
fn profile_range(path: &Path, line: &str) -> Result<(f64, f64), PlanError> {
    let bad = || PlanError::Options(format!("--line `{line}`: expected X0,Y0:X1,Y1 in metres"));
    let (a, b) = line.split_once(':').ok_or_else(bad)?;
    let point = |s: &str| -> Result<(f64, f64), PlanError> {
        let (x, y) = s.split_once(',').ok_or_else(bad)?;
        let x: f64 = x.trim().parse().map_err(|_| bad())?;
        let y: f64 = y.trim().parse().map_err(|_| bad())?;
        if x.is_finite() && y.is_finite() {
            Ok((x, y))
        } else {
            Err(bad())
        }
    };
    let (p0, p1) = (point(a)?, point(b)?);
    if p0.1 != 0.0 || p1.1 != 0.0 {
        return Err(PlanError::Map {
            path: path.to_path_buf(),
            message: format!("a profile has no y: the line `{line}` must have Y0 = Y1 = 0"),
        });
    }
    Ok((p0.0, p1.0))
}

/// Resample a profile `(xs, values)` along its x from x0 to x1 every `step`.
fn profile(
    path: &Path,
    xs: Vec<f64>,
    values: Vec<f64>,
    sense: Sense,
    line: Option<&str>,
    step: Option<f64>,
) -> Result<MapProfile, PlanError> {
    let map_err = |message: String| PlanError::Map {
        path: path.to_path_buf(),
        message,
    };
    if xs.len() < 2 {
        return Err(map_err(
            "no valid depth along the line (fewer than 2 rows of x, depth)".into(),
        ));
    }
    if let Some(i) = (1..xs.len()).find(|&i| xs[i] <= xs[i - 1]) {
        return Err(map_err(format!(
            "x must increase strictly (row {}: {} after {})",
            i + 1,
            xs[i],
            xs[i - 1]
        )));
    }
    let depth = to_depth(path, values, sense)?;
    let (lo, hi) = (xs[0], xs[xs.len() - 1]);
    let (x0, x1) = match line {
        Some(l) => profile_range(path, l)?,
        None => (lo, hi),
    };
    if x0.min(x1) < lo || x0.max(x1) > hi {
        return Err(map_err(format!(
            "the line x ∈ [{}, {}] leaves the profile's x ∈ [{lo}, {hi}]",
            x0.min(x1),
            x0.max(x1)
        )));
    }
    let spacing = median_spacing(&xs);
    let step = step.unwrap_or(spacing);
    if !(step.is_finite() && step > 0.0) {
        return Err(PlanError::Options(format!(
            "--step {step}: must be a positive number of metres"
        )));
    }
    let length = (x1 - x0).abs();
    let n = (length / step).floor() as usize;
    let mut distance: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    if length - distance[n] > 1e-9 * length.max(1.0) {
        distance.push(length);
    }
    let sign = if x1 >= x0 { 1.0 } else { -1.0 };
    let sampled = distance
        .iter()
        .map(|d| interp(&xs, &depth, x0 + sign * d))
        .collect();
    Ok(MapProfile {
        distance,
        depth: sampled,
        step,
        describe: format!(
            "profile CSV {}: {} rows (x, depth), x ∈ [{lo}, {hi}] m, median spacing {spacing} m",
            path.display(),
            xs.len()
        ),
        line: line.map_or_else(|| format!("{x0},0:{x1},0"), str::to_string),
    })
}

/// Median spacing of strictly increasing `xs`.
fn median_spacing(xs: &[f64]) -> f64 {
    let mut d: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// Linear interpolation of `(xs, ys)` at `x` inside `[xs[0], xs[n−1]]`.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
    let (x0, x1) = (xs[i - 1], xs[i]);
    ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)
}
