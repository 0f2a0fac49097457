//! A sweep's figure, `<sweep>.png`.

use std::path::Path;

use super::rows::{StudyRow, SweepResult};
use crate::reduce::ResponseModel;
use crate::survey::plot::{self, Curve, CurveKind};

/// Draw `s`'s figure into `dir`; returns the summary's line for it (the image, or why it
/// was not drawn: a figure is not worth failing the study for). `safety_floor` (m) is drawn
/// on a sweep that crosses maps.
pub(super) fn draw(dir: &Path, s: &SweepResult, safety_floor: f64) -> String {
    let sw = s.sweep;
    let curves = if sw.kind.crosses_maps() {
        map_curves(s, safety_floor)
    } else {
        curves(s)
    };
    let (title, ylab) = labels(s);
    let png = dir.join(format!("{}.png", sw.name));
    match plot::staged(&png, |t| plot::lines(t, &title, sw.x_desc, ylab, &curves)) {
        Ok(()) => format!("![{0}]({0}.png)", sw.name),
        Err(e) => format!("(figure not drawn: {e})"),
    }
}

/// The title and the y label of each panel of `s`'s figure (one unit per panel).
fn labels(s: &SweepResult) -> (String, &'static [&'static str]) {
    let kind = s.sweep.kind;
    if kind.crosses_maps() {
        (
            format!("Clearance on each prior map vs the {}", s.sweep.x_desc),
            &[
                "lowest true altitude over the runs (m)",
                "runs below the safety floor",
                "std(recovered − true) (mGal)",
            ],
        )
    } else if kind.estimates_delay() {
        (
            "Delay estimated from the data vs the gravimeter's delay".to_string(),
            &[
                "estimated delay − (d + T/2) (ms)",
                "std compensated with the estimated delay (mGal)",
            ],
        )
    } else if kind.predicts_excess() {
        (
            "Excess noise vs gravimeter timing offset (eq 8)".to_string(),
            &["excess noise √(std² − std(0)²) (mGal)"],
        )
    } else {
        (
            format!("Std of the recovered anomaly vs {}", s.sweep.parameter),
            &["std(recovered − true) (mGal)"],
        )
    }
}

/// The curves of `s`'s figure, planner by planner.
fn curves(s: &SweepResult) -> Vec<Curve> {
    let kind = s.sweep.kind;
    let mut curves = Vec::new();
    for p in s.planners {
        let mine: Vec<&StudyRow> = s.rows.iter().filter(|r| &r.planner == p).collect();
        let line =
            |label: String, kind: CurveKind, panel: usize, y: fn(&StudyRow) -> (f64, f64)| Curve {
                label,
                points: mine
                    .iter()
                    .map(|r| {
                        let (v, e) = y(r);
                        (r.value, v, e)
                    })
                    .collect(),
                planner: p.clone(),
                kind,
                panel,
            };
        if kind.estimates_delay() {
            curves.push(line(
                format!("{p}: estimated delay − (d + T/2)"),
                CurveKind::Measured,
                0,
                |r| {
                    (
                        r.delay_hat_ms - r.expected_delay_ms,
                        0.5 * (r.delay_hat_ci_high_ms - r.delay_hat_ci_low_ms),
                    )
                },
            ));
            let compensated = CurveKind::Compensated(ResponseModel::Delay);
            curves.push(line(format!("{p}: compensated std"), compensated, 1, |r| {
                (r.compensated_std_mgal, f64::NAN)
            }));
        } else if kind.predicts_excess() {
            curves.push(line(
                format!("{p}: measured excess"),
                CurveKind::Measured,
                0,
                |r| (r.excess_mgal, f64::NAN),
            ));
            curves.push(line(
                format!("{p}: eq 8, d·rms(in-band jerk)"),
                CurveKind::Prediction,
                0,
                |r| (r.predicted_mgal, f64::NAN),
            ));
        } else {
            curves.push(line(p.clone(), CurveKind::Measured, 0, |r| {
                (r.std_mgal, 0.5 * (r.std_ci_high - r.std_ci_low))
            }));
        }
    }
    curves
}

/// The curves of a sweep that crosses maps: per planner and map (the planner's colour, each
/// map its own stroke) the lowest altitude, the runs below the floor and the std, one panel
/// each; the safety floor dashed in the first.
fn map_curves(s: &SweepResult, safety_floor: f64) -> Vec<Curve> {
    let mut curves = Vec::new();
    let values: Vec<f64> = s.sweep.values.clone();
    for p in s.planners {
        for (k, map) in s.sweep.maps.iter().enumerate() {
            let mine: Vec<&StudyRow> = s
                .rows
                .iter()
                .filter(|r| {
                    &r.planner == p
                        && r.map_rms_m == Some(map.rms_m)
                        && r.map_footprint_m == Some(map.footprint_m)
                })
                .collect();
            let label = format!(
                "{p}: map rms {} m, footprint {} m",
                map.rms_m, map.footprint_m
            );
            let line = |panel: usize, y: fn(&StudyRow) -> (f64, f64)| Curve {
                label: label.clone(),
                points: mine
                    .iter()
                    .map(|r| {
                        let (v, e) = y(r);
                        (r.value, v, e)
                    })
                    .collect(),
                planner: p.clone(),
                kind: CurveKind::Series(k),
                panel,
            };
            curves.push(line(0, |r| (r.min_altitude_m, f64::NAN)));
            curves.push(line(1, |r| {
                (r.below_floor.map_or(f64::NAN, |b| b as f64), f64::NAN)
            }));
            curves.push(line(2, |r| {
                (r.std_mgal, 0.5 * (r.std_ci_high - r.std_ci_low))
            }));
        }
    }
    curves.push(Curve {
        label: format!("safety floor altitude_min_safe ({safety_floor} m)"),
        points: values
            .iter()
            .map(|&v| (v, safety_floor, f64::NAN))
            .collect(),
        planner: "safety floor".into(),
        kind: CurveKind::Prediction,
        panel: 0,
    });
    curves
}
