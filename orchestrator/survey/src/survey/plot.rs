//! Figures with plotters (bitmap backend, the embedded DejaVu Sans through `ab_glyph`).
//!
//! * [`fig5`]: trajectories over the seafloor (paper Fig. 5).
//! * [`fig7`]: the seafloor anomaly, the noiseless anomaly on each trajectory (bold) and the
//!   filtered recovered signals (thin) (paper Fig. 7).
//! * [`lines`]: a line plot with optional error bars, one panel per unit (the study's sweeps).
//! * [`pareto`]: the optimal planner's λ sweep against the planners (std vs altitude and signal).
//!
//! Every figure keys a planner to one colour ([`planner_colour`]) and a response model to one
//! stroke ([`response_stroke`]), and draws its legend beside the data, never over it. Any
//! drawing error (including a font that does not load) is a [`SurveyError::Plot`], never a
//! panic.

use std::ops::Range;
use std::path::Path;

pub(crate) use drape_engine::compare::plot::{bounds, thin};
use drape_engine::compare::plot::{mesh, register_font, Chart};
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::runner::Series;
use super::scenario::Scenario;
use super::SurveyError;
use crate::reduce::{ResponseModel, MGAL};

/// The planners' colours, the same in every figure.
pub const PLANNER_COLOURS: [(&str, RGBColor); 4] = [
    ("constant_depth", RGBColor(31, 119, 180)),
    ("constant_altitude", RGBColor(214, 39, 40)),
    ("smoothed", RGBColor(44, 160, 44)),
    ("optimal", RGBColor(148, 103, 189)),
];

/// The colour of a planner that is none of [`PLANNER_COLOURS`]: the λ sweep
/// (`optimal@jerk_weight=…`) and any other mode.
pub const OTHER_COLOUR: RGBColor = RGBColor(140, 86, 75);

/// One planner's colour, keyed by its name (not by its place in a figure).
pub fn planner_colour(planner: &str) -> RGBColor {
    PLANNER_COLOURS
        .iter()
        .find(|(name, _)| *name == planner)
        .map_or(OTHER_COLOUR, |(_, c)| *c)
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    /// Dash and gap lengths (px).
    Dashed(u32, u32),
}

/// A prediction (eq 8) next to a measured curve of the same planner.
pub const PREDICTION: Stroke = Stroke::Dashed(3, 5);

/// The stroke of a series compensated with a response model, the same in every figure (the
/// colour stays the planner's): raw is solid, each model a different dash.
pub fn response_stroke(model: &ResponseModel) -> Stroke {
    match model {
        ResponseModel::None => Stroke::Solid,
        ResponseModel::Delay | ResponseModel::FixedDelay(_) => Stroke::Dashed(12, 6),
        ResponseModel::CalibratedDelay => Stroke::Dashed(7, 4),
        ResponseModel::Lag => Stroke::Dashed(20, 5),
        ResponseModel::Fir(_) => Stroke::Dashed(16, 3),
    }
}

/// The marker a legend entry shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    None,
    Dot { filled: bool },
    Square { filled: bool },
}

/// One legend entry: what the figure drew for one series.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub label: String,
    pub colour: RGBColor,
    /// Line width and stroke; `None`: markers only.
    pub line: Option<(u32, Stroke)>,
    pub marker: Marker,
}

impl Entry {
    fn line(label: impl Into<String>, colour: RGBColor, width: u32, stroke: Stroke) -> Self {
        Entry {
            label: label.into(),
            colour,
            line: Some((width, stroke)),
            marker: Marker::None,
        }
    }
}

/// What a figure drew: its legend and the pixel rectangle (x, y) of each data area.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawn {
    pub legend: Vec<Entry>,
    pub data_areas: Vec<(Range<i32>, Range<i32>)>,
}

/// The x axis of Fig. 5 and Fig. 7.
const ALONG_TRACK: &str = "along-track distance from the anomaly x (m)";

/// Legend text size (px).
const LEGEND_PX: u32 = 16;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn err(path: &Path) -> impl Fn(String) -> SurveyError + '_ {
    move |message| SurveyError::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// Draws into a temporary file beside `path` and renames it into place only when the
/// drawing succeeded, so a failure (full disk) never leaves a truncated figure.
pub fn staged(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), SurveyError>,
) -> Result<(), SurveyError> {
    match drape_engine::output::render_atomic(path, draw) {
        Ok(r) => r,
        Err(e) => Err(SurveyError::Plot {
            path: path.to_path_buf(),
            message: e.to_string(),
        }),
    }
}

/// The width (px) a legend of `labels` needs: the longest label, the key and margins.
fn legend_width(labels: impl Iterator<Item = String>) -> Result<u32, String> {
    register_font()?;
    let font = ("sans-serif", LEGEND_PX).into_font();
    let mut w = 0;
    for l in labels {
        let (tw, _) = font.box_size(&l).map_err(|e| format!("{e:?}"))?;
        w = w.max(tw);
    }
    Ok(w + 90)
}

/// A white canvas of `size` plus a legend column for `legend` on the right, titled; returns
/// the area for the data and the legend column.
fn canvas<'a>(
    path: &'a Path,
    size: (u32, u32),
    title: &str,
    title_px: u32,
    legend: &[Entry],
) -> Result<(Area<'a>, Area<'a>, Area<'a>), String> {
    let lw = legend_width(legend.iter().map(|e| e.label.clone()))?;
    let root = BitMapBackend::new(path, (size.0 + lw, size.1)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| x.to_string())?;
    let titled = root
        .titled(title, ("sans-serif", title_px))
        .map_err(|x| x.to_string())?;
    let (data, side) = titled.split_horizontally(size.0);
    Ok((root, data, side))
}

/// The frame of a linear chart: margin 15, x/y label areas 50/80.
fn frame<'a, 'b>(
    area: &'a Area<'b>,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'b>, String> {
    ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)
        .map_err(|x| x.to_string())
}

/// Draws `points` as a line in `colour`, `width` px, with `stroke`, on any x-y chart.
fn polyline<CT>(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, CT>,
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    width: u32,
    stroke: Stroke,
) -> Result<(), String>
where
    CT: CoordTranslate<From = (f64, f64)>,
{
    let style = colour.stroke_width(width);
    let r = match stroke {
        Stroke::Solid => chart
            .draw_series(LineSeries::new(points, style))
            .map(|_| ()),
        Stroke::Dashed(on, off) => chart
            .draw_series(DashedLineSeries::new(points, on as i32, off as i32, style))
            .map(|_| ()),
    };
    r.map_err(|x| x.to_string())
}

/// Draws the legend entries down the column `side`, from the data area's top (`top`, px).
fn draw_legend(side: &Area, top: i32, entries: &[Entry]) -> Result<(), String> {
    let font = ("sans-serif", LEGEND_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let row = LEGEND_PX as i32 * 3 / 2 + 2;
    let e = |x: DrawingAreaErrorKind<_>| x.to_string();
    for (i, en) in entries.iter().enumerate() {
        let y = top + row / 2 + i as i32 * row;
        let (x0, x1) = (10, 50);
        if let Some((w, stroke)) = en.line {
            let style = en.colour.stroke_width(w);
            let path = vec![(x0, y), (x1, y)];
            match stroke {
                Stroke::Solid => side.draw(&PathElement::new(path, style)).map_err(e)?,
                Stroke::Dashed(on, off) => side
                    .draw(&DashedPathElement::new(path, on as i32, off as i32, style))
                    .map_err(e)?,
            }
        }
        let c = (x0 + x1) / 2;
        match en.marker {
            Marker::None => {}
            Marker::Dot { filled } => side
                .draw(&Circle::new((c, y), 5, fill_or_ring(en.colour, filled)))
                .map_err(e)?,
            Marker::Square { filled } => side
                .draw(&Rectangle::new(
                    [(c - 6, y - 6), (c + 6, y + 6)],
                    fill_or_ring(en.colour, filled),
                ))
                .map_err(e)?,
        }
        side.draw(&Text::new(en.label.clone(), (x1 + 10, y), font.clone()))
            .map_err(e)?;
    }
    Ok(())
}

fn fill_or_ring(c: RGBColor, filled: bool) -> ShapeStyle {
    if filled {
        c.filled()
    } else {
        c.stroke_width(2)
    }
}

/// Fig. 5: depth of each trajectory and the seafloor against along-track distance.
pub fn fig5(
    path: &Path,
    title: &str,
    runs: &[(&str, &Series)],
    scenario: &Scenario,
) -> Result<(), SurveyError> {
    draw_fig5(path, title, runs, scenario).map(|_| ())
}

/// [`fig5`], returning what it drew.
pub fn draw_fig5(
    path: &Path,
    title: &str,
    runs: &[(&str, &Series)],
    scenario: &Scenario,
) -> Result<Drawn, SurveyError> {
    let e = err(path);
    let first = runs
        .first()
        .ok_or_else(|| e("no runs with series".to_string()))?
        .1;
    let sv = &scenario.survey;
    let above = |h: f64| -> Vec<f64> { first.seafloor.iter().map(|d| d - h).collect() };
    let (env_top, safe) = (above(sv.altitude_max), above(sv.altitude_min_safe));
    let grey = RGBColor(150, 150, 150);
    let orange = RGBColor(255, 127, 14);
    let mut lines: Vec<(Entry, Vec<(f64, f64)>)> = vec![
        (
            Entry::line("seafloor", BLACK, 2, Stroke::Solid),
            thin(&first.x, &first.seafloor),
        ),
        (
            Entry::line(
                format!("envelope top (altitude {} m)", sv.altitude_max),
                grey,
                1,
                Stroke::Solid,
            ),
            thin(&first.x, &env_top),
        ),
        (
            Entry::line(
                format!("safety floor (altitude {} m)", sv.altitude_min_safe),
                orange,
                1,
                Stroke::Solid,
            ),
            thin(&first.x, &safe),
        ),
    ];
    for (name, s) in runs {
        let c = planner_colour(name);
        lines.push((Entry::line(*name, c, 2, Stroke::Solid), thin(&s.x, &s.z)));
    }
    let (x0, x1) = bounds(first.x.iter());
    // Every curve drawn is inside the frame (the envelope top too).
    let (dlo, dhi) = bounds(lines.iter().flat_map(|(_, p)| p.iter().map(|q| &q.1)));
    let legend: Vec<Entry> = lines.iter().map(|(en, _)| en.clone()).collect();
    let caption = format!("Fig. 5 — trajectories over the seafloor ({title})");
    let (root, data, side) = canvas(path, (1200, 800), &caption, 24, &legend).map_err(&e)?;
    // Depth increases downward: the y range runs from deep to shallow.
    let mut chart = frame(&data, x0..x1, dhi..dlo).map_err(&e)?;
    mesh(&mut chart, ALONG_TRACK, "depth (m)", 16).map_err(&e)?;
    for (en, pts) in lines {
        let (w, s) = en.line.unwrap_or((1, Stroke::Solid));
        polyline(&mut chart, pts, en.colour, w, s).map_err(&e)?;
    }
    let area = chart.plotting_area().get_pixel_range();
    draw_legend(&side, area.1.start - side.get_base_pixel().1, &legend).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(Drawn {
        legend,
        data_areas: vec![area],
    })
}

/// Fig. 7: seafloor anomaly (black), noiseless anomaly on each trajectory (bold) and the
/// filtered recovered anomaly over the evaluation window (thin), in mGal.
pub fn fig7(path: &Path, title: &str, runs: &[(&str, &Series)]) -> Result<(), SurveyError> {
    draw_fig7(path, title, runs).map(|_| ())
}

/// [`fig7`], returning what it drew.
pub fn draw_fig7(path: &Path, title: &str, runs: &[(&str, &Series)]) -> Result<Drawn, SurveyError> {
    let e = err(path);
    let first = runs
        .first()
        .ok_or_else(|| e("no runs with series".to_string()))?
        .1;
    let mg = |v: &[f64]| v.iter().map(|a| a / MGAL).collect::<Vec<f64>>();
    // (entry, points, colour the line is drawn in: the recovered lines are lighter than their key).
    let mut lines = vec![(
        Entry::line("anomaly at the seafloor", BLACK, 3, Stroke::Solid),
        thin(&first.x, &mg(&first.seafloor_anomaly)),
        BLACK,
    )];
    for (name, s) in runs {
        let c = planner_colour(name);
        lines.push((
            Entry::line(
                format!("{name}: noiseless on trajectory"),
                c,
                4,
                Stroke::Solid,
            ),
            thin(&s.x, &mg(&s.true_anomaly)),
            c,
        ));
        let light = RGBColor(blend(c.0, 0.8), blend(c.1, 0.8), blend(c.2, 0.8));
        lines.push((
            Entry::line(format!("{name}: recovered, filtered"), c, 1, Stroke::Solid),
            thin(&s.x_window, &mg(&s.recovered)),
            light,
        ));
    }
    let (x0, x1) = bounds(first.x.iter());
    let (ylo, yhi) = bounds(lines.iter().flat_map(|(_, p, _)| p.iter().map(|q| &q.1)));
    let legend: Vec<Entry> = lines.iter().map(|(en, _, _)| en.clone()).collect();
    let caption = format!("Fig. 7 — signal characteristics ({title})");
    let (root, data, side) = canvas(path, (1200, 800), &caption, 24, &legend).map_err(&e)?;
    let mut chart = frame(&data, x0..x1, ylo..yhi).map_err(&e)?;
    mesh(&mut chart, ALONG_TRACK, "gravity anomaly (mGal)", 16).map_err(&e)?;
    for (en, pts, c) in lines {
        let (w, s) = en.line.unwrap_or((1, Stroke::Solid));
        polyline(&mut chart, pts, c, w, s).map_err(&e)?;
    }
    let area = chart.plotting_area().get_pixel_range();
    draw_legend(&side, area.1.start - side.get_base_pixel().1, &legend).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(Drawn {
        legend,
        data_areas: vec![area],
    })
}

/// A colour channel at opacity `alpha` over white.
fn blend(c: u8, alpha: f64) -> u8 {
    (alpha * f64::from(c) + (1.0 - alpha) * 255.0).round() as u8
}

/// What a [`Curve`] is, which sets how it is drawn in its planner's colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CurveKind {
    /// Solid, filled markers, error bars.
    Measured,
    /// [`PREDICTION`] stroke, no markers (e.g. eq 8).
    Prediction,
    /// Solid, no markers: a densely sampled profile (`drape plan`'s trajectories).
    Profile,
    /// Compensated with a response model: its [`response_stroke`], hollow markers, error bars.
    Compensated(ResponseModel),
    /// The k-th of several measured curves of one planner (e.g. one per prior map): its
    /// [`series_stroke`], filled markers, error bars.
    Series(usize),
}

/// The strokes of [`CurveKind::Series`], in turn: the planner keeps its colour, each series
/// its own dash (none dashed like [`PREDICTION`]).
const SERIES_STROKES: [Stroke; 6] = [
    Stroke::Solid,
    Stroke::Dashed(12, 6),
    Stroke::Dashed(7, 4),
    Stroke::Dashed(20, 5),
    Stroke::Dashed(16, 3),
    Stroke::Dashed(4, 3),
];

/// The stroke of the k-th series of one planner (the strokes repeat after six).
pub fn series_stroke(k: usize) -> Stroke {
    SERIES_STROKES[k % SERIES_STROKES.len()]
}

/// One curve of [`lines`]: label, the planner whose colour it takes, what it is, the panel it
/// goes in (index into the y descriptions) and points (x, y, half width of the error bar or NaN).
pub struct Curve {
    pub label: String,
    pub planner: String,
    pub kind: CurveKind,
    pub panel: usize,
    pub points: Vec<(f64, f64, f64)>,
}

impl Curve {
    fn entry(&self) -> Entry {
        let colour = planner_colour(&self.planner);
        let (stroke, marker) = match self.kind {
            CurveKind::Measured => (Stroke::Solid, Marker::Dot { filled: true }),
            CurveKind::Prediction => (PREDICTION, Marker::None),
            CurveKind::Profile => (Stroke::Solid, Marker::None),
            CurveKind::Compensated(m) => (response_stroke(&m), Marker::Dot { filled: false }),
            CurveKind::Series(k) => (series_stroke(k), Marker::Dot { filled: true }),
        };
        Entry {
            label: self.label.clone(),
            colour,
            line: Some((2, stroke)),
            marker,
        }
    }
}

/// A line plot with markers and error bars, one panel (stacked, the same x) per y description,
/// so that no axis mixes two units.
pub fn lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_descs: &[&str],
    curves: &[Curve],
) -> Result<(), SurveyError> {
    draw_lines(path, title, x_desc, y_descs, curves).map(|_| ())
}

/// [`lines`], returning what it drew.
pub fn draw_lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_descs: &[&str],
    curves: &[Curve],
) -> Result<Drawn, SurveyError> {
    let e = err(path);
    if y_descs.is_empty() || curves.iter().any(|c| c.panel >= y_descs.len()) {
        return Err(e("a curve has no panel".to_string()));
    }
    let xs: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .collect();
    let (x0, x1) = bounds(xs.iter());
    // A series drawn in several panels (the same label and style) is one legend entry.
    let mut legend: Vec<Entry> = Vec::new();
    for en in curves.iter().map(Curve::entry) {
        if !legend.contains(&en) {
            legend.push(en);
        }
    }
    let height = 700 + 300 * (y_descs.len() as u32 - 1);
    let (root, data, side) = canvas(path, (1000, height), title, 22, &legend).map_err(&e)?;
    let panels = data.split_evenly((y_descs.len(), 1));
    let mut drawn = Drawn {
        legend,
        data_areas: Vec::new(),
    };
    for (k, (area, y_desc)) in panels.iter().zip(y_descs).enumerate() {
        let mine: Vec<&Curve> = curves.iter().filter(|c| c.panel == k).collect();
        let area = panel(area, x0..x1, x_desc, y_desc, &mine).map_err(&e)?;
        drawn.data_areas.push(area);
    }
    let top = drawn.data_areas[0].1.start - side.get_base_pixel().1;
    draw_legend(&side, top, &drawn.legend).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(drawn)
}

/// One panel of [`lines`]; returns its data area's pixel rectangle.
fn panel(
    area: &Area,
    x: Range<f64>,
    x_desc: &str,
    y_desc: &str,
    curves: &[&Curve],
) -> Result<(Range<i32>, Range<i32>), String> {
    let ys: Vec<f64> = curves
        .iter()
        .flat_map(|c| {
            c.points.iter().flat_map(|p| {
                let h = if p.2.is_finite() { p.2 } else { 0.0 };
                [p.1 - h, p.1 + h]
            })
        })
        .collect();
    // The range of the data (not from 0): a compensated std near the floor shows its spread.
    let (y0, y1) = bounds(ys.iter());
    let mut chart = frame(area, x, y0..y1)?;
    mesh(&mut chart, x_desc, y_desc, 16)?;
    let ex = |x: DrawingAreaErrorKind<_>| x.to_string();
    for c in curves {
        let en = c.entry();
        let col = en.colour;
        let (w, stroke) = en.line.unwrap_or((2, Stroke::Solid));
        let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1)).collect();
        polyline(&mut chart, pts.clone(), col, w, stroke)?;
        if let Marker::Dot { filled } = en.marker {
            chart
                .draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, 4, fill_or_ring(col, filled))),
                )
                .map_err(ex)?;
            chart
                .draw_series(
                    c.points
                        .iter()
                        .filter(|p| p.2.is_finite())
                        .map(|p| PathElement::new(vec![(p.0, p.1 - p.2), (p.0, p.1 + p.2)], col)),
                )
                .map_err(ex)?;
        }
    }
    Ok(chart.plotting_area().get_pixel_range())
}

/// One point of [`pareto`]: a planner at its default, or the optimal planner at one λ
/// (`swept`). Each value is [mean, 95 % low, 95 % high] over seeds (NaN bounds: no interval).
#[derive(Clone, Debug, PartialEq)]
pub struct ParetoPoint {
    pub label: String,
    pub swept: bool,
    /// std of recovered − true, raw and compensated (mGal).
    pub std: [f64; 3],
    pub std_compensated: [f64; 3],
    /// Mean altitude over the window (m) and mean true anomaly over the window (mGal).
    pub mean_altitude: [f64; 3],
    pub mean_true: [f64; 3],
}

/// Ticks m × 10^k inside `lo..hi`: m = 1, 2, 3, 5, 7 over at most 2.5 decades, 1, 2, 5 over
/// more (at least two ticks: the ends when the range holds fewer).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut t = Vec::new();
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return t;
    }
    let mantissas: &[f64] = if (hi / lo).log10() <= 2.5 {
        &[1.0, 2.0, 3.0, 5.0, 7.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for k in k0..=k1 {
        for &m in mantissas {
            // Divided for k < 0, so that 0.3 is 0.3 (3 × 0.1 is not).
            let v = if k >= 0 {
                m * 10f64.powi(k)
            } else {
                m / 10f64.powi(-k)
            };
            if v >= lo && v <= hi {
                t.push(v);
            }
        }
    }
    if t.len() < 2 {
        t = vec![lo, hi];
    }
    t
}

/// A tick label with the digits its magnitude needs (0.2, 0.05, 1, 20).
pub fn tick_label(v: f64) -> String {
    let digits = (-v.abs().log10().floor()).max(0.0) as usize;
    format!("{v:.digits$}")
}

/// The Pareto figure: std of recovered − true (log x) against mean altitude (left) and the
/// true signal mean (right); the λ sweep as a line, the planners as labelled points; raw
/// filled, compensated with `response` hollow (the sweep's compensated line in the response's
/// stroke); 95 % intervals as bars on both axes.
pub fn pareto(
    path: &Path,
    title: &str,
    response: &ResponseModel,
    points: &[ParetoPoint],
) -> Result<(), SurveyError> {
    draw_pareto(path, title, response, points).map(|_| ())
}

/// The Pareto figure's legend: the planners (filled squares), the λ sweep raw and compensated,
/// and what a hollow square is.
fn pareto_legend(response: &ResponseModel, points: &[ParetoPoint]) -> Vec<Entry> {
    let mut legend: Vec<Entry> = points
        .iter()
        .filter(|p| !p.swept)
        .map(|p| Entry {
            label: p.label.clone(),
            colour: planner_colour(&p.label),
            line: None,
            marker: Marker::Square { filled: true },
        })
        .collect();
    if points.iter().any(|p| p.swept) {
        legend.push(Entry {
            label: "optimal, λ sweep, raw".into(),
            colour: OTHER_COLOUR,
            line: Some((2, Stroke::Solid)),
            marker: Marker::Dot { filled: true },
        });
        legend.push(Entry {
            label: format!("optimal, λ sweep, compensated ({})", response.label()),
            colour: OTHER_COLOUR,
            line: Some((2, response_stroke(response))),
            marker: Marker::Dot { filled: false },
        });
    }
    legend.push(Entry {
        label: format!("hollow: compensated ({})", response.label()),
        colour: BLACK,
        line: None,
        marker: Marker::Square { filled: false },
    });
    legend
}

/// [`pareto`], returning what it drew.
pub fn draw_pareto(
    path: &Path,
    title: &str,
    response: &ResponseModel,
    points: &[ParetoPoint],
) -> Result<Drawn, SurveyError> {
    let e = err(path);
    if points.is_empty() {
        return Err(e("no Pareto points".to_string()));
    }
    let xs: Vec<f64> = points
        .iter()
        .flat_map(|p| p.std.iter().chain(p.std_compensated.iter()).copied())
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &v| (a.min(v), b.max(v)));
    if !(lo.is_finite() && hi > 0.0) {
        return Err(e("no finite std to plot".to_string()));
    }
    let legend = pareto_legend(response, points);
    let caption = format!("Pareto — optimal planner's λ sweep and the planners ({title})");
    let (root, data, side) = canvas(path, (1600, 750), &caption, 24, &legend).map_err(&e)?;
    let mut drawn = Drawn {
        legend,
        data_areas: Vec::new(),
    };
    let panels = data.split_evenly((1, 2));
    type Pick = fn(&ParetoPoint) -> [f64; 3];
    let spec: [(&str, Pick); 2] = [
        ("mean altitude in the window (m)", |p| p.mean_altitude),
        ("true signal mean in the window (mGal)", |p| p.mean_true),
    ];
    for (area, (y_desc, pick)) in panels.iter().zip(spec) {
        let a =
            pareto_panel(area, (lo / 1.3, hi * 1.3), y_desc, pick, response, points).map_err(&e)?;
        drawn.data_areas.push(a);
    }
    let top = drawn.data_areas[0].1.start - side.get_base_pixel().1;
    draw_legend(&side, top, &drawn.legend).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(drawn)
}

/// The chart of a Pareto panel: log x with 1-2-5 ticks, linear y.
type LogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<WithKeyPoints<LogCoord<f64>>, RangedCoordf64>>;

/// A Pareto panel's frame (x `x0..x1`, y `y0..y1`) and what its points need to know of it.
struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    /// Half height of a planner's square (y units).
    half: f64,
}

impl Frame {
    /// The 95 % bars of a point at `(x[0], y[0])` on both axes, clipped at the frame (a lower
    /// bound at or below zero, from few seeds, is drawn to the axis).
    fn bars(&self, c: RGBColor, x: [f64; 3], y: [f64; 3]) -> Vec<PathElement<(f64, f64)>> {
        let mut v = Vec::new();
        if x[1].is_finite() && x[2].is_finite() {
            let (a, b) = (x[1].max(self.x.0), x[2].min(self.x.1));
            v.push(PathElement::new(vec![(a, y[0]), (b, y[0])], c));
        }
        if y[1].is_finite() && y[2].is_finite() {
            let (a, b) = (y[1].max(self.y.0), y[2].min(self.y.1));
            v.push(PathElement::new(vec![(x[0], a), (x[0], b)], c));
        }
        v
    }
}

/// One panel of the Pareto figure (y = `pick`); returns its data area's pixel rectangle.
fn pareto_panel(
    area: &Area,
    (x0, x1): (f64, f64),
    y_desc: &str,
    pick: fn(&ParetoPoint) -> [f64; 3],
    response: &ResponseModel,
    points: &[ParetoPoint],
) -> Result<(Range<i32>, Range<i32>), String> {
    // The y range follows the means (intervals of a few seeds can be far wider; they are
    // clipped at the frame).
    let ys: Vec<f64> = points.iter().map(|p| pick(p)[0]).collect();
    let (y0, y1) = bounds(ys.iter());
    let pad = 0.15 * (y1 - y0);
    let frame = Frame {
        x: (x0, x1),
        y: (y0 - pad, y1 + pad),
        half: 0.012 * (y1 - y0),
    };
    let x_axis = LogCoord::from((x0..x1).log_scale()).with_key_points(log_ticks(x0, x1));
    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_axis, frame.y.0..frame.y.1)
        .map_err(|x| x.to_string())?;
    chart
        .configure_mesh()
        .x_desc("std of recovered − true (mGal, log)")
        .x_label_formatter(&|v| tick_label(*v))
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|x| x.to_string())?;
    let swept: Vec<&ParetoPoint> = points.iter().filter(|p| p.swept).collect();
    pareto_sweep(&mut chart, &frame, pick, response, &swept)?;
    let planners: Vec<&ParetoPoint> = points.iter().filter(|p| !p.swept).collect();
    pareto_planners(&mut chart, &frame, pick, &planners, &swept)?;
    Ok(chart.plotting_area().get_pixel_range())
}

/// The λ sweep, raw (solid, filled, named) and compensated (the response's stroke, hollow),
/// in the sweep's colour.
fn pareto_sweep(
    chart: &mut LogChart,
    frame: &Frame,
    pick: fn(&ParetoPoint) -> [f64; 3],
    response: &ResponseModel,
    swept: &[&ParetoPoint],
) -> Result<(), String> {
    let ex = |x: DrawingAreaErrorKind<_>| x.to_string();
    let c = OTHER_COLOUR;
    for comp in [false, true] {
        let sx = |p: &ParetoPoint| if comp { p.std_compensated } else { p.std };
        let kept: Vec<(&ParetoPoint, (f64, f64))> = swept
            .iter()
            .map(|p| (*p, (sx(p)[0], pick(p)[0])))
            .filter(|(_, (x, y))| x.is_finite() && *x > 0.0 && y.is_finite())
            .collect();
        if kept.is_empty() {
            continue;
        }
        let stroke = if comp {
            response_stroke(response)
        } else {
            Stroke::Solid
        };
        let pts: Vec<(f64, f64)> = kept.iter().map(|(_, q)| *q).collect();
        polyline(chart, pts.clone(), c, 2, stroke)?;
        chart
            .draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 5, fill_or_ring(c, !comp))),
            )
            .map_err(ex)?;
        for (p, _) in &kept {
            chart
                .draw_series(frame.bars(c, sx(p), pick(p)))
                .map_err(ex)?;
        }
        if !comp {
            chart
                .draw_series(kept.iter().map(|(p, q)| {
                    Text::new(
                        p.label.clone(),
                        (q.0 * 1.04, q.1),
                        point_label(BLACK, false),
                    )
                }))
                .map_err(ex)?;
        }
    }
    Ok(())
}

/// The planners at their defaults: filled square raw, hollow square compensated, in their
/// colours, with their bars; raw ones named.
fn pareto_planners(
    chart: &mut LogChart,
    frame: &Frame,
    pick: fn(&ParetoPoint) -> [f64; 3],
    planners: &[&ParetoPoint],
    swept: &[&ParetoPoint],
) -> Result<(), String> {
    let ex = |x: DrawingAreaErrorKind<_>| x.to_string();
    let (x0, x1) = frame.x;
    for p in planners {
        let c = planner_colour(&p.label);
        for comp in [false, true] {
            let x = if comp { p.std_compensated } else { p.std };
            let y = pick(p);
            if !(x[0].is_finite() && x[0] > 0.0 && y[0].is_finite()) {
                continue;
            }
            let (q, h) = ((x[0], y[0]), frame.half);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(q.0 / 1.04, q.1 - h), (q.0 * 1.04, q.1 + h)],
                    fill_or_ring(c, !comp),
                )))
                .map_err(ex)?;
            chart.draw_series(frame.bars(c, x, y)).map_err(ex)?;
            // Raw points are named (unless a swept point is the same run, e.g. optimal at
            // its default λ); the hollow (compensated) twin has the same colour. Right of
            // the plot's middle a name goes left of its point, so it stays inside the frame.
            let twin = swept.iter().any(|s| s.std[0] == p.std[0]);
            if !comp && !twin {
                let right = q.0 > (x0 * x1).sqrt();
                let at = if right { q.0 / 1.06 } else { q.0 * 1.06 };
                chart
                    .draw_series(std::iter::once(Text::new(
                        p.label.clone(),
                        (at, q.1),
                        point_label(c, right),
                    )))
                    .map_err(ex)?;
            }
        }
    }
    Ok(())
}

/// The style of a point's name: 14 px in `c`, vertically centred, left of its anchor when
/// `right_aligned`.
fn point_label(c: RGBColor, right_aligned: bool) -> TextStyle<'static> {
    let h = if right_aligned {
        HPos::Right
    } else {
        HPos::Left
    };
    ("sans-serif", 14)
        .into_font()
        .color(&c)
        .pos(Pos::new(h, VPos::Center))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLANNERS: [&str; 4] = ["constant_depth", "constant_altitude", "smoothed", "optimal"];

    /// A small synthetic run per planner: a bump in depth and anomaly, offset per planner.
    fn series(k: usize) -> Series {
        let x: Vec<f64> = (0..400).map(|i| -1000.0 + 5.0 * i as f64).collect();
        let bump = |x: f64| (-(x / 300.0).powi(2)).exp();
        let seafloor: Vec<f64> = x.iter().map(|&x| 2040.0 - 50.0 * bump(x)).collect();
        let off = 8.0 * (k as f64 + 1.0);
        let anomaly = |x: f64, s: f64| -MGAL * s * bump(x);
        Series {
            z: seafloor.iter().map(|d| d - off).collect(),
            true_anomaly: x
                .iter()
                .map(|&x| anomaly(x, 2.0 + 0.3 * k as f64))
                .collect(),
            x_window: x.clone(),
            recovered: x
                .iter()
                .map(|&x| anomaly(x, 2.1 + 0.3 * k as f64))
                .collect(),
            recovered_delay: Vec::new(),
            seafloor_anomaly: x.iter().map(|&x| anomaly(x, 3.5)).collect(),
            time: Vec::new(),
            z_goal: Vec::new(),
            seafloor,
            x,
        }
    }

    /// Pixels of exactly `c` inside `area` of the PNG at `path`.
    fn count(path: &Path, area: &(Range<i32>, Range<i32>), c: RGBColor) -> usize {
        let img = image::open(path).unwrap().to_rgb8();
        let (xs, ys) = area;
        img.enumerate_pixels()
            .filter(|(x, y, p)| {
                xs.contains(&(*x as i32)) && ys.contains(&(*y as i32)) && p.0 == [c.0, c.1, c.2]
            })
            .count()
    }

    /// Every planner of `planners` is drawn in its palette colour in every data area listed in
    /// `areas` (a series drawn in another colour leaves none of its own), its legend entries
    /// carry that colour, and the legend column is right of every data area.
    fn check(path: &Path, drawn: &Drawn, planners: &[&str], areas: &[usize]) {
        for p in planners {
            let c = planner_colour(p);
            for &a in areas {
                let n = count(path, &drawn.data_areas[a], c);
                assert!(
                    n > 30,
                    "{}: {p} has {n} pixels of {c:?} in area {a}",
                    path.display()
                );
            }
            let mine: Vec<&Entry> = drawn
                .legend
                .iter()
                .filter(|e| e.label == *p || e.label.starts_with(&format!("{p}:")))
                .collect();
            assert!(!mine.is_empty(), "{p} has no legend entry");
            assert!(mine.iter().all(|e| e.colour == c), "{p}: {mine:?}");
        }
        let img = image::open(path).unwrap().to_rgb8();
        let right = drawn.data_areas.iter().map(|a| a.0.end).max().unwrap();
        assert!(
            right < img.width() as i32 - 100,
            "no room right of the data"
        );
        for p in planners {
            let legend = (right + 5..img.width() as i32, 0..img.height() as i32);
            assert!(
                count(path, &legend, planner_colour(p)) > 10,
                "{p}: no legend key"
            );
        }
    }

    #[test]
    fn planners_and_responses_have_distinct_keys() {
        let mut colours: Vec<RGBColor> = PLANNER_COLOURS.iter().map(|(_, c)| *c).collect();
        colours.push(OTHER_COLOUR);
        for (i, a) in colours.iter().enumerate() {
            assert!(colours[i + 1..].iter().all(|b| b != a), "{a:?} twice");
        }
        for p in PLANNERS {
            assert_ne!(planner_colour(p), OTHER_COLOUR);
        }
        assert_eq!(planner_colour("optimal@jerk_weight=1e5"), OTHER_COLOUR);
        let mut strokes: Vec<Stroke> = [
            ResponseModel::None,
            ResponseModel::Delay,
            ResponseModel::Lag,
            ResponseModel::Fir(5),
            ResponseModel::CalibratedDelay,
        ]
        .iter()
        .map(response_stroke)
        .collect();
        strokes.push(PREDICTION);
        for (i, a) in strokes.iter().enumerate() {
            assert!(strokes[i + 1..].iter().all(|b| b != a), "{a:?} twice");
        }
    }

    #[test]
    fn log_ticks_are_one_two_three_five_seven_or_one_two_five() {
        let fine = [0.2, 0.3, 0.5, 0.7, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0];
        assert_eq!(log_ticks(0.16, 14.0), fine);
        let coarse = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0];
        assert_eq!(log_ticks(0.04, 140.0), coarse);
        assert_eq!(log_ticks(0.21, 0.24), vec![0.21, 0.24]);
        let labels: Vec<String> = [0.2, 0.05, 1.0, 20.0].map(tick_label).to_vec();
        assert_eq!(labels, ["0.2", "0.05", "1", "20"]);
    }

    #[test]
    fn fig5_and_fig7_key_each_planner_to_its_colour() {
        let dir = tempfile::tempdir().unwrap();
        let runs: Vec<Series> = (0..4).map(series).collect();
        // Out of the palette's order, so a colour taken by position would be wrong.
        let order = [2, 0, 3, 1];
        let named: Vec<(&str, &Series)> = order.iter().map(|&k| (PLANNERS[k], &runs[k])).collect();
        let sc = Scenario::builtin("magma_chamber").unwrap();
        let p5 = dir.path().join("fig5.png");
        let d5 = draw_fig5(&p5, "test", &named, &sc).unwrap();
        check(&p5, &d5, &PLANNERS, &[0]);
        // Seafloor, envelope top and safety floor come first in the legend, in black, grey, orange.
        assert_eq!(d5.legend.len(), 3 + 4);
        let p7 = dir.path().join("fig7.png");
        let d7 = draw_fig7(&p7, "test", &named).unwrap();
        check(&p7, &d7, &PLANNERS, &[0]);
        assert_eq!(d7.legend.len(), 1 + 2 * 4);
    }

    #[test]
    fn study_lines_put_each_unit_in_its_panel_in_planner_colours() {
        let dir = tempfile::tempdir().unwrap();
        let mut curves = Vec::new();
        for (k, p) in PLANNERS.iter().enumerate() {
            let pts = |a: f64| -> Vec<(f64, f64, f64)> {
                [0.025, 0.05, 0.1, 0.2]
                    .iter()
                    .map(|&d| (d, a + k as f64 * 0.3 + d, 0.1))
                    .collect()
            };
            let curve = |label: &str, kind, panel, a| Curve {
                label: format!("{p}: {label}"),
                planner: p.to_string(),
                kind,
                panel,
                points: pts(a),
            };
            curves.push(curve("delay error", CurveKind::Measured, 0, -1.0));
            curves.push(curve(
                "compensated std",
                CurveKind::Compensated(ResponseModel::Delay),
                1,
                0.2,
            ));
            curves.push(curve("eq 8", CurveKind::Prediction, 1, 0.4));
        }
        let path = dir.path().join("lines.png");
        let d = draw_lines(&path, "test", "d (s)", &["ms", "mGal"], &curves).unwrap();
        assert_eq!(d.data_areas.len(), 2);
        assert!(
            d.data_areas[0].1.end <= d.data_areas[1].1.start,
            "panels overlap"
        );
        check(&path, &d, &PLANNERS, &[0, 1]);
        let strokes: Vec<Option<(u32, Stroke)>> = d.legend.iter().take(3).map(|e| e.line).collect();
        assert_eq!(
            strokes,
            [
                Some((2, Stroke::Solid)),
                Some((2, response_stroke(&ResponseModel::Delay))),
                Some((2, PREDICTION))
            ]
        );
        // The series of one planner take their own strokes; one drawn in two panels is one
        // legend entry.
        let series = |k: usize, panel: usize| Curve {
            label: format!("map {k}"),
            planner: "optimal".into(),
            kind: CurveKind::Series(k),
            panel,
            points: vec![(0.0, 1.0, f64::NAN), (1.0, 2.0, f64::NAN)],
        };
        let two = [series(0, 0), series(1, 0), series(0, 1), series(1, 1)];
        let d = draw_lines(&path, "t", "x", &["m", "runs"], &two).unwrap();
        let strokes: Vec<Option<(u32, Stroke)>> = d.legend.iter().map(|e| e.line).collect();
        assert_eq!(
            strokes,
            [Some((2, series_stroke(0))), Some((2, series_stroke(1)))]
        );
        assert_ne!(series_stroke(0), series_stroke(1));
        // A curve in a panel the figure does not have is an error, not a silent drop.
        let bad = [Curve {
            label: "x".into(),
            planner: "smoothed".into(),
            kind: CurveKind::Measured,
            panel: 1,
            points: vec![(0.0, 1.0, f64::NAN)],
        }];
        assert!(draw_lines(&path, "t", "x", &["y"], &bad).is_err());
    }

    #[test]
    fn pareto_keys_planners_and_the_sweep() {
        let dir = tempfile::tempdir().unwrap();
        let point = |label: &str, swept: bool, std: f64, alt: f64| ParetoPoint {
            label: label.into(),
            swept,
            std: [std, std * 0.9, std * 1.1],
            std_compensated: [0.22, 0.21, 0.23],
            mean_altitude: [alt, alt - 1.0, alt + 1.0],
            mean_true: [-2.0 - 0.01 * alt, f64::NAN, f64::NAN],
        };
        let mut points: Vec<ParetoPoint> = [(0.26, 59.0), (10.5, 20.0), (5.3, 17.0), (0.62, 18.5)]
            .iter()
            .zip(PLANNERS)
            .map(|(&(s, a), p)| point(p, false, s, a))
            .collect();
        for (l, s, a) in [
            ("λ = 1e5", 1.3, 16.4),
            ("λ = 1e7", 0.62, 18.5),
            ("λ = 1e9", 0.4, 32.0),
        ] {
            points.push(point(l, true, s, a));
        }
        let path = dir.path().join("pareto.png");
        let d = draw_pareto(&path, "test", &ResponseModel::CalibratedDelay, &points).unwrap();
        assert_eq!(d.data_areas.len(), 2);
        check(&path, &d, &PLANNERS, &[0, 1]);
        for a in &d.data_areas {
            assert!(count(&path, a, OTHER_COLOUR) > 30, "no sweep");
        }
    }
}
