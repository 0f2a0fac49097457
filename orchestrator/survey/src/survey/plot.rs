//! Figures with plotters (bitmap backend, system TrueType fonts through the `ttf` feature).
//!
//! * [`fig5`]: trajectories over the seafloor (paper Fig. 5).
//! * [`fig7`]: the seafloor anomaly, the noiseless anomaly on each trajectory (bold) and the
//!   filtered recovered signals (thin) (paper Fig. 7).
//! * [`lines`]: a line plot with optional error bars (the study's sweeps).
//! * [`pareto`]: the optimal planner's λ sweep against the planners (std vs altitude and signal).
//!
//! Any drawing error (including a missing font) is a [`SurveyError::Plot`], never a panic.

use std::path::Path;

pub(crate) use drape_engine::compare::plot::{bounds, thin};
use drape_engine::compare::plot::{chart, labelled_line, legend, mesh};
use plotters::prelude::*;

use super::runner::Series;
use super::scenario::Scenario;
use super::SurveyError;
use crate::reduce::MGAL;

const SIZE: (u32, u32) = (1200, 800);

pub(crate) fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
    ];
    C[i % C.len()]
}

/// The x axis of Fig. 5 and Fig. 7.
const ALONG_TRACK: &str = "along-track distance from the anomaly x (m)";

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

/// Fig. 5: depth of each trajectory and the seafloor against along-track distance.
pub fn fig5(
    path: &Path,
    title: &str,
    runs: &[(&str, &Series)],
    scenario: &Scenario,
) -> Result<(), SurveyError> {
    let e = err(path);
    let first = runs
        .first()
        .ok_or_else(|| e("no runs with series".to_string()))?
        .1;
    let (x0, x1) = bounds(first.x.iter());
    let (dlo, dhi) = bounds(
        runs.iter()
            .flat_map(|(_, s)| s.z.iter().chain(s.seafloor.iter())),
    );
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let caption = format!("Fig. 5 — trajectories over the seafloor ({title})");
    // Depth increases downward: the y range runs from deep to shallow.
    let mut chart = chart(&root, &caption, 24, x0..x1, dhi..dlo).map_err(&e)?;
    mesh(&mut chart, ALONG_TRACK, "depth (m)", 16).map_err(&e)?;
    let black = BLACK.stroke_width(2);
    let seafloor = thin(&first.x, &first.seafloor);
    labelled_line(&mut chart, seafloor, black, black, "seafloor").map_err(&e)?;
    let env_lo: Vec<f64> = first
        .seafloor
        .iter()
        .map(|d| d - scenario.survey.altitude_max)
        .collect();
    let safe: Vec<f64> = first
        .seafloor
        .iter()
        .map(|d| d - scenario.survey.altitude_min_safe)
        .collect();
    let grey = RGBColor(150, 150, 150).stroke_width(1);
    let top = format!("envelope top (altitude {} m)", scenario.survey.altitude_max);
    labelled_line(&mut chart, thin(&first.x, &env_lo), grey, grey, top).map_err(&e)?;
    let orange = RGBColor(255, 127, 14).stroke_width(1);
    let floor = format!(
        "safety floor (altitude {} m)",
        scenario.survey.altitude_min_safe
    );
    labelled_line(&mut chart, thin(&first.x, &safe), orange, orange, floor).map_err(&e)?;
    for (i, (name, s)) in runs.iter().enumerate() {
        let c = colour(i).stroke_width(2);
        labelled_line(&mut chart, thin(&s.x, &s.z), c, c, name.to_string()).map_err(&e)?;
    }
    legend(&mut chart, 16, SeriesLabelPosition::LowerRight).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// Fig. 7: seafloor anomaly (black), noiseless anomaly on each trajectory (bold) and the
/// filtered recovered anomaly over the evaluation window (thin), in mGal.
pub fn fig7(path: &Path, title: &str, runs: &[(&str, &Series)]) -> Result<(), SurveyError> {
    let e = err(path);
    let first = runs
        .first()
        .ok_or_else(|| e("no runs with series".to_string()))?
        .1;
    let mg = |v: &[f64]| v.iter().map(|a| a / MGAL).collect::<Vec<f64>>();
    let (x0, x1) = bounds(first.x.iter());
    let all: Vec<f64> = runs
        .iter()
        .flat_map(|(_, s)| {
            s.true_anomaly
                .iter()
                .chain(s.recovered.iter())
                .chain(s.seafloor_anomaly.iter())
                .map(|a| a / MGAL)
                .collect::<Vec<f64>>()
        })
        .collect();
    let (ylo, yhi) = bounds(all.iter());
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let caption = format!("Fig. 7 — signal characteristics ({title})");
    let mut chart = chart(&root, &caption, 24, x0..x1, ylo..yhi).map_err(&e)?;
    mesh(&mut chart, ALONG_TRACK, "gravity anomaly (mGal)", 16).map_err(&e)?;
    let black = BLACK.stroke_width(3);
    let seafloor = thin(&first.x, &mg(&first.seafloor_anomaly));
    labelled_line(
        &mut chart,
        seafloor,
        black,
        black,
        "anomaly at the seafloor",
    )
    .map_err(&e)?;
    for (i, (name, s)) in runs.iter().enumerate() {
        let c = colour(i);
        let bold = c.stroke_width(4);
        let truth = thin(&s.x, &mg(&s.true_anomaly));
        let label = format!("{name}: noiseless on trajectory");
        labelled_line(&mut chart, truth, bold, bold, label).map_err(&e)?;
        let (thin_line, key) = (c.mix(0.8).stroke_width(1), c.stroke_width(1));
        let recovered = thin(&s.x_window, &mg(&s.recovered));
        let label = format!("{name}: recovered, filtered");
        labelled_line(&mut chart, recovered, thin_line, key, label).map_err(&e)?;
    }
    legend(&mut chart, 16, SeriesLabelPosition::LowerRight).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// One curve of [`lines`]: label and points (x, y, half width of the error bar or NaN).
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
    /// Dashed-looking thin line without markers (e.g. a prediction).
    pub reference: bool,
}

/// A line plot with markers and error bars.
pub fn lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
) -> Result<(), SurveyError> {
    let e = err(path);
    let xs: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .collect();
    let ys: Vec<f64> = curves
        .iter()
        .flat_map(|c| {
            c.points.iter().flat_map(|p| {
                let h = if p.2.is_finite() { p.2 } else { 0.0 };
                [p.1 - h, p.1 + h]
            })
        })
        .collect();
    let (x0, x1) = bounds(xs.iter());
    let (y0, y1) = bounds(ys.iter());
    let y0 = y0.min(0.0);
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = chart(&root, title, 22, x0..x1, y0..y1).map_err(&e)?;
    mesh(&mut chart, x_desc, y_desc, 16).map_err(&e)?;
    for (i, c) in curves.iter().enumerate() {
        let col = if c.reference { BLACK } else { colour(i) };
        let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.0, p.1)).collect();
        let style = col.stroke_width(if c.reference { 1 } else { 2 });
        labelled_line(&mut chart, pts.clone(), style, style, c.label.clone()).map_err(&e)?;
        if !c.reference {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled())))
                .map_err(|x| e(x.to_string()))?;
            chart
                .draw_series(
                    c.points
                        .iter()
                        .filter(|p| p.2.is_finite())
                        .map(|p| PathElement::new(vec![(p.0, p.1 - p.2), (p.0, p.1 + p.2)], col)),
                )
                .map_err(|x| e(x.to_string()))?;
        }
    }
    legend(&mut chart, 16, SeriesLabelPosition::UpperLeft).map_err(&e)?;
    root.present().map_err(|x| e(x.to_string()))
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

/// The Pareto figure: std of recovered − true (log x) against mean altitude (left) and the
/// true signal mean (right); the λ sweep as a line, the planners as labelled points; raw
/// filled, compensated (`response`) hollow; 95 % intervals as bars on both axes.
pub fn pareto(
    path: &Path,
    title: &str,
    response: &str,
    points: &[ParetoPoint],
) -> Result<(), SurveyError> {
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
    let (x0, x1) = (lo / 1.3, hi * 1.3);
    let root = BitMapBackend::new(path, (1600, 750)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let root = root
        .titled(
            &format!("Pareto — optimal planner's λ sweep and the planners ({title})"),
            ("sans-serif", 24),
        )
        .map_err(|x| e(x.to_string()))?;
    let panels = root.split_evenly((1, 2));
    let sweep_raw = BLACK;
    let sweep_comp = RGBColor(120, 120, 120);
    type Pick = fn(&ParetoPoint) -> [f64; 3];
    let panels_spec: [(&str, Pick); 2] = [
        ("mean altitude in the window (m)", |p| p.mean_altitude),
        ("true signal mean in the window (mGal)", |p| p.mean_true),
    ];
    for (area, (y_desc, pick)) in panels.iter().zip(panels_spec) {
        // The y range follows the means (intervals of a few seeds can be far wider; they are
        // clipped at the frame).
        let ys: Vec<f64> = points.iter().map(|p| pick(p)[0]).collect();
        let (y0, y1) = bounds(ys.iter());
        let pad = 0.15 * (y1 - y0);
        let (ylo, yhi) = (y0 - pad, y1 + pad);
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), ylo..yhi)
            .map_err(|x| e(x.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("std of recovered − true (mGal, log)")
            .x_labels(6)
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_desc(y_desc)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        let bar = |c: RGBColor, x: [f64; 3], y: [f64; 3]| {
            let mut v = Vec::new();
            // A lower bound at or below zero (few seeds) is drawn to the axis.
            if x[1].is_finite() && x[2].is_finite() {
                v.push(PathElement::new(
                    vec![(x[1].max(x0), y[0]), (x[2].min(x1), y[0])],
                    c,
                ));
            }
            if y[1].is_finite() && y[2].is_finite() {
                v.push(PathElement::new(
                    vec![(x[0], y[1].max(ylo)), (x[0], y[2].min(yhi))],
                    c,
                ));
            }
            v
        };
        // The λ sweep, raw and compensated.
        let swept: Vec<&ParetoPoint> = points.iter().filter(|p| p.swept).collect();
        for (c, comp) in [(sweep_raw, false), (sweep_comp, true)] {
            let sx = |p: &ParetoPoint| if comp { p.std_compensated } else { p.std };
            let pts: Vec<(f64, f64)> = swept
                .iter()
                .map(|p| (sx(p)[0], pick(p)[0]))
                .filter(|(x, y)| x.is_finite() && *x > 0.0 && y.is_finite())
                .collect();
            if pts.is_empty() {
                continue;
            }
            let label = if comp {
                format!("optimal, λ sweep, compensated ({response})")
            } else {
                "optimal, λ sweep, raw".to_string()
            };
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| {
                    if comp {
                        Circle::new(p, 5, c.stroke_width(2))
                    } else {
                        Circle::new(p, 5, c.filled())
                    }
                }))
                .map_err(|x| e(x.to_string()))?;
            for p in &swept {
                chart
                    .draw_series(bar(c, sx(p), pick(p)))
                    .map_err(|x| e(x.to_string()))?;
            }
            if !comp {
                chart
                    .draw_series(pts.iter().zip(&swept).map(|(&q, p)| {
                        Text::new(p.label.clone(), q, ("sans-serif", 14).into_font())
                    }))
                    .map_err(|x| e(x.to_string()))?;
            }
        }
        // The planners at their defaults: filled square raw, hollow square compensated.
        for (i, p) in points.iter().filter(|p| !p.swept).enumerate() {
            let c = colour(i);
            for comp in [false, true] {
                let x = if comp { p.std_compensated } else { p.std };
                let y = pick(p);
                if !(x[0].is_finite() && x[0] > 0.0 && y[0].is_finite()) {
                    continue;
                }
                let q = (x[0], y[0]);
                let style = if comp { c.stroke_width(2) } else { c.filled() };
                let s = chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (q.0 / 1.04, q.1 - 0.012 * (y1 - y0)),
                            (q.0 * 1.04, q.1 + 0.012 * (y1 - y0)),
                        ],
                        style,
                    )))
                    .map_err(|x| e(x.to_string()))?;
                if !comp {
                    s.label(format!("{} (hollow: {response})", p.label))
                        .legend(move |(x, y)| {
                            Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], c.filled())
                        });
                }
                chart
                    .draw_series(bar(c, x, y))
                    .map_err(|x| e(x.to_string()))?;
                // Raw points are named (unless a swept point is the same run, e.g. optimal at
                // its default λ); the hollow (compensated) twin has the same colour.
                let twin = swept.iter().any(|s| s.std[0] == p.std[0]);
                if !comp && !twin {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            p.label.clone(),
                            (q.0 * 1.06, q.1),
                            ("sans-serif", 14).into_font().color(&c),
                        )))
                        .map_err(|x| e(x.to_string()))?;
                }
            }
        }
        legend(&mut chart, 14, SeriesLabelPosition::UpperRight).map_err(&e)?;
    }
    root.present().map_err(|x| e(x.to_string()))
}
