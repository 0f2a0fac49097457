//! One PNG per failing column: reference, NEW and the allowed band (tube or point-wise
//! tolerance) on top, the deviation below (the survey's plotters set-up and helpers).
//!
//! Text is drawn with the embedded DejaVu Sans (`fonts/`, plotters' `ab_glyph` feature), so no
//! figure needs a system font library or font file.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{tube, ColumnReport, CompareError, Table};

/// DejaVu Sans, embedded (licence in `fonts/LICENSE`).
const SANS: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");

/// Registers the embedded font as plotters' `sans-serif` (the only family drape's figures
/// ask for), once per process; every figure calls it before drawing text.
pub fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded DejaVu Sans font did not parse".to_string())
    }
}

/// A file name for a column (`vehicle.z` → `vehicle.z.png`; unsafe characters become `_`).
pub fn file_name(column: &str) -> String {
    let safe: String = column
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{safe}.png")
}

/// Draws `col` into `dir/<column>.png` and returns the path.
pub fn column(
    dir: &Path,
    title: &str,
    reference: &Table,
    new: &Table,
    col: &ColumnReport,
) -> Result<PathBuf, CompareError> {
    let path = dir.join(file_name(&col.name));
    let e = |message: String| CompareError::Plot {
        path: path.clone(),
        message,
    };
    std::fs::create_dir_all(dir).map_err(|source| CompareError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let (rt, ry) = (&reference.time[..], reference.column(&col.name)?);
    let (nt, ny) = (&new.time[..], new.column(&col.name)?);
    // The band at the reference's times: the tube, or ref ± (atol + rtol·|ref|).
    let (lo, hi) = match col.tube {
        Some(size) => tube::bounds(rt, ry, size, rt),
        None => ry
            .iter()
            .map(|&r| {
                let a = col.tolerance.atol + col.tolerance.rtol * r.abs();
                (r - a, r + a)
            })
            .unzip(),
    };
    let dev: Vec<f64> = nt
        .iter()
        .zip(ny)
        .map(|(&t, &v)| v - tube::interp(rt, ry, t))
        .collect();
    let (x0, x1) = bounds(rt.iter().chain(nt.iter()));
    let (y0, y1) = bounds(ry.iter().chain(ny.iter()));
    let (d0, d1) = bounds(dev.iter().chain([0.0].iter()));

    register_font().map_err(e)?;
    let target = path.clone();
    let root = BitMapBackend::new(&target, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let (top, bottom) = root.split_vertically(520);
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(35)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(x.to_string()))?;
    mesh(&mut chart, "", col.name.as_str(), 14).map_err(e)?;
    let band = RGBColor(150, 150, 150);
    for (label, ys) in [("allowed band", &lo), ("", &hi)] {
        let s = chart
            .draw_series(LineSeries::new(thin(rt, ys), band.stroke_width(1)))
            .map_err(|x| e(x.to_string()))?;
        if !label.is_empty() {
            s.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], band.stroke_width(1))
            });
        }
    }
    let (cr, cn) = (BLACK, RGBColor(214, 39, 40));
    let (r, n) = (cr.stroke_width(2), cn.stroke_width(1));
    labelled_line(&mut chart, thin(rt, ry), r, r, "reference").map_err(e)?;
    labelled_line(&mut chart, thin(nt, ny), n, n, "new").map_err(e)?;
    legend(&mut chart, 14, SeriesLabelPosition::UpperRight).map_err(e)?;

    let mut dchart = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, d0..d1)
        .map_err(|x| e(x.to_string()))?;
    dchart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("new − reference")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    dchart
        .draw_series(LineSeries::new(thin(nt, &dev), cn.stroke_width(1)))
        .map_err(|x| e(x.to_string()))?;
    if let Some(t) = col.worst_at {
        dchart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, d0), (t, d1)],
                BLUE.stroke_width(1),
            )))
            .map_err(|x| e(x.to_string()))?;
    }
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(path)
}

/// The finite range of a series, padded by 5 % (a unit range when flat or empty).
pub fn bounds<'a>(it: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in it {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Decimate to at most ~2000 points per curve (figures only).
pub fn thin(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let step = (x.len() / 2000).max(1);
    x.iter()
        .zip(y)
        .step_by(step)
        .map(|(&a, &b)| (a, b))
        .collect()
}

/// A linear x-y chart on a PNG: what every drape figure draws on.
pub type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The house frame: `caption` in `caption_px` sans-serif, margin 15, x/y label areas 50/80.
pub fn chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
    caption_px: u32,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<Chart<'a, 'b>, String> {
    ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_px))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)
        .map_err(|x| x.to_string())
}

/// The grid with axis descriptions (an empty `x_desc` draws none) and `px` tick labels.
pub fn mesh(chart: &mut Chart, x_desc: &str, y_desc: &str, px: u32) -> Result<(), String> {
    let mut m = chart.configure_mesh();
    if !x_desc.is_empty() {
        m.x_desc(x_desc);
    }
    m.y_desc(y_desc)
        .label_style(("sans-serif", px))
        .draw()
        .map_err(|x| x.to_string())
}

/// A line with its legend entry, drawn in `key` (a stroke the legend can show when the line's
/// own style is faint).
pub fn labelled_line(
    chart: &mut Chart,
    points: Vec<(f64, f64)>,
    line: ShapeStyle,
    key: ShapeStyle,
    label: impl Into<String>,
) -> Result<(), String> {
    chart
        .draw_series(LineSeries::new(points, line))
        .map_err(|x| x.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], key));
    Ok(())
}

/// The legend box of every drape figure: white at 85 %, black border, `px` labels at `at`.
pub fn legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, CT>,
    px: u32,
    at: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", px))
        .position(at)
        .draw()
        .map_err(|x| x.to_string())
}
