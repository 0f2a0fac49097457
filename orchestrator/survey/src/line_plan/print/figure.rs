//! plan.png (the map, the three trajectories and the QP's floor along the line) and
//! pareto.png (the λ sweep), drawn by the survey's `plot::lines` in its planner colours.

use std::path::{Path, PathBuf};

use crate::line_plan::{LinePlan, PlanError, Prediction};
use crate::survey::plot::{self, Curve, CurveKind};

/// A curve of `−value` against distance (depth drawn downwards).
fn profile(label: &str, planner: &str, kind: CurveKind, x: &[f64], depth: &[f64]) -> Curve {
    Curve {
        label: label.to_string(),
        planner: planner.to_string(),
        kind,
        panel: 0,
        points: x
            .iter()
            .zip(depth)
            .map(|(x, z)| (*x, -z, f64::NAN))
            .collect(),
    }
}

/// Draw plan.png.
pub fn plan(plan: &LinePlan, path: &Path) -> Result<PathBuf, PlanError> {
    let o = &plan.optimal;
    let x = &o.distance;
    let mut curves = vec![
        profile("map", "map", CurveKind::Profile, x, &o.map_depth),
        profile(
            "QP floor (map − map_error − map_clearance)",
            "map",
            CurveKind::Prediction,
            x,
            &plan.safety_floor,
        ),
    ];
    for t in plan.trajectories() {
        curves.push(profile(
            &t.planner,
            &t.planner,
            CurveKind::Profile,
            x,
            &t.depth,
        ));
    }
    let title = format!(
        "drape plan: {} ({:.0} m at {} m/s)",
        plan.map.line, plan.length, plan.speed
    );
    plot::staged(path, |p| {
        plot::lines(
            p,
            &title,
            "distance along the line (m)",
            &["−depth (m)"],
            &curves,
        )
    })?;
    Ok(path.to_path_buf())
}

/// A one-point curve of a planner in both Pareto panels.
fn points(label: &str, planner: &str, s: &Prediction) -> [Curve; 2] {
    let c = |panel, y| Curve {
        label: format!("{label}: {}", ["in-band jerk", "std"][panel]),
        planner: planner.to_string(),
        kind: CurveKind::Measured,
        panel,
        points: vec![(s.mean_clearance, y, f64::NAN)],
    };
    [c(0, s.inband_jerk_rms), c(1, s.std_raw_mgal)]
}

/// Draw pareto.png: in-band jerk and predicted std against mean clearance.
pub fn pareto(plan: &LinePlan, path: &Path) -> Result<PathBuf, PlanError> {
    let pts = |f: fn(&Prediction) -> Option<f64>| -> Vec<(f64, f64, f64)> {
        plan.sweep
            .iter()
            .filter_map(|s| f(&s.stats).map(|y| (s.stats.mean_clearance, y, f64::NAN)))
            .collect()
    };
    let sweep = |label: &str, kind, panel, f| Curve {
        label: label.to_string(),
        planner: "optimal@jerk_weight".to_string(),
        kind,
        panel,
        points: pts(f),
    };
    let mut curves = vec![
        sweep(
            "optimal, λ sweep: in-band jerk",
            CurveKind::Measured,
            0,
            |s| Some(s.inband_jerk_rms),
        ),
        sweep("optimal, λ sweep: std, raw", CurveKind::Measured, 1, |s| {
            Some(s.std_raw_mgal)
        }),
    ];
    if plan.timing_compensated.is_some() {
        curves.push(sweep(
            "optimal, λ sweep: std, compensated",
            CurveKind::Prediction,
            1,
            |s| s.std_compensated_mgal,
        ));
    }
    for t in plan.trajectories() {
        curves.extend(points(&t.planner, &t.planner, &t.stats));
    }
    let title = format!("drape plan: λ sweep, {}", plan.map.line);
    let y = ["in-band jerk rms (m/s³)", "predicted std, raw (mGal)"];
    plot::staged(path, |p| {
        plot::lines(p, &title, "mean clearance over the map (m)", &y, &curves)
    })?;
    Ok(path.to_path_buf())
}
