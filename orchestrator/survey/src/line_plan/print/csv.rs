//! trajectory.csv (the profile to upload) and pareto.csv (the λ sweep), each after a `#`
//! provenance header.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::line_plan::{LinePlan, PlanError, Prediction, Provenance};
use crate::survey::files::write_text;

/// trajectory.csv's columns, in order.
pub const TRAJECTORY_COLUMNS: [&str; 8] = [
    "distance_m",
    "time_s",
    "depth_setpoint_m",
    "velocity_m_per_s",
    "map_depth_m",
    "clearance_m",
    "inband_jerk_m_per_s3",
    "flown_depth_predicted_m",
];

/// pareto.csv's columns, in order.
pub const PARETO_COLUMNS: [&str; 10] = [
    "jerk_weight",
    "min_clearance_m",
    "mean_clearance_m",
    "flown_min_clearance_m",
    "inband_jerk_rms_m_per_s3",
    "flown_jerk_rms_m_per_s3",
    "excess_raw_mgal",
    "std_raw_mgal",
    "excess_compensated_mgal",
    "std_compensated_mgal",
];

/// The `#` lines every CSV of a plan starts with.
pub fn header(plan: &LinePlan, prov: &Provenance) -> String {
    let mut h = String::new();
    let _ = writeln!(h, "# drape plan: {}", prov.command);
    let _ = writeln!(h, "# drape version: {}", prov.version);
    let _ = writeln!(h, "# map: {}", plan.map.describe);
    let _ = writeln!(
        h,
        "# line: {} (length {} m, sampled every {} m), speed {} m/s",
        plan.map.line, plan.length, plan.map.step, plan.speed
    );
    let sets: Vec<String> = plan
        .planner_sets
        .iter()
        .map(|(n, v)| format!("planner.{n}={v}"))
        .collect();
    let _ = writeln!(
        h,
        "# planner overrides: {}",
        if sets.is_empty() {
            "none".into()
        } else {
            sets.join(" ")
        }
    );
    let _ = writeln!(
        h,
        "# planner parameters (the whole line as horizon): {:?}",
        plan.params
    );
    let _ = writeln!(
        h,
        "# gravimeter: sigma {} mGal, sampling {}, raw timing offset {} s, compensated {}, low-pass cut-off {} Hz, noise floor {} mGal",
        plan.gravimeter_sigma_mgal,
        plan.sampling,
        plan.timing_raw,
        plan.timing_compensated.map_or("not given".into(), |t| format!("{t} s")),
        plan.cutoff_hz,
        plan.floor_mgal
    );
    let c = &plan.closed_loop;
    let _ = writeln!(
        h,
        "# closed loop (linearised): beta {} beta_p {} c1 {} c2 {} l1 {} l2 {}, depth sigma {} m, dvl sigma {} + {} speed m/s, noise in-band jerk {} m/s3",
        c.beta, c.beta_p, c.c1, c.c2, c.l1, c.l2, c.depth_sigma, c.dvl_sigma, c.dvl_per_speed, plan.noise_jerk
    );
    let seeds = prov
        .seeds
        .as_ref()
        .map_or("none".into(), |s| format!("{}..{}", s.start, s.end));
    let _ = writeln!(h, "# seeds: {seeds}");
    h
}

/// A number as CSV writes it: shortest round-trip; NaN as an empty field.
fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

/// The rows of the optimal trajectory, every map step (the trajectory's own grid thinned).
pub fn trajectory_text(plan: &LinePlan, prov: &Provenance) -> String {
    let t = &plan.optimal;
    let mut s = header(plan, prov);
    s.push_str(&TRAJECTORY_COLUMNS.join(","));
    s.push('\n');
    let every = ((plan.map.step / (plan.speed * plan.sample_interval)).round() as usize).max(1);
    let n = t.time.len();
    let rows = (0..n)
        .step_by(every)
        .chain((!(n - 1).is_multiple_of(every)).then_some(n - 1));
    for i in rows {
        let fields = [
            t.distance[i],
            t.time[i],
            t.depth[i],
            t.velocity[i],
            t.map_depth[i],
            t.map_depth[i] - t.depth[i],
            t.inband_jerk[i],
            t.flown_depth[i],
        ];
        let f: Vec<String> = fields.iter().map(|v| num(*v)).collect();
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Write trajectory.csv.
pub fn trajectory(plan: &LinePlan, prov: &Provenance, path: &Path) -> Result<PathBuf, PlanError> {
    write_text(path, &trajectory_text(plan, prov))?;
    Ok(path.to_path_buf())
}

/// One row of pareto.csv's numbers.
fn prediction_fields(lambda: f64, p: &Prediction) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), num);
    [
        num(lambda),
        num(p.min_clearance),
        num(p.mean_clearance),
        num(p.flown_min_clearance),
        num(p.inband_jerk_rms),
        num(p.flown_jerk_rms),
        num(p.excess_raw_mgal),
        num(p.std_raw_mgal),
        opt(p.excess_compensated_mgal),
        opt(p.std_compensated_mgal),
    ]
    .join(",")
}

/// pareto.csv's text: one row per λ of the sweep.
pub fn pareto_text(plan: &LinePlan, prov: &Provenance) -> String {
    let mut s = header(plan, prov);
    s.push_str(&PARETO_COLUMNS.join(","));
    s.push('\n');
    for p in &plan.sweep {
        s.push_str(&prediction_fields(p.lambda, &p.stats));
        s.push('\n');
    }
    s
}

/// Write pareto.csv.
pub fn pareto(plan: &LinePlan, prov: &Provenance, path: &Path) -> Result<PathBuf, PlanError> {
    write_text(path, &pareto_text(plan, prov))?;
    Ok(path.to_path_buf())
}

/// check.csv's columns, in order.
pub const CHECK_COLUMNS: [&str; 10] = [
    "planner",
    "seed",
    "std_mgal",
    "min_clearance_m",
    "below_floor",
    "inband_jerk_m_per_s3",
    "predicted_std_raw_mgal",
    "predicted_min_clearance_m",
    "predicted_flown_jerk_m_per_s3",
    "predicted_flown_min_clearance_m",
];

/// check.csv's text: one row per planner and seed of the closed-loop check, beside the
/// planner's prediction.
pub fn check_text(plan: &LinePlan, prov: &Provenance) -> String {
    let mut s = header(plan, prov);
    if let Some(c) = &plan.check {
        let sets: Vec<String> = c
            .overrides
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let _ = writeln!(s, "# flight overrides: {}", sets.join(" "));
    }
    s.push_str(&CHECK_COLUMNS.join(","));
    s.push('\n');
    let Some(c) = &plan.check else { return s };
    for r in &c.rows {
        let pred = plan
            .trajectories()
            .into_iter()
            .find(|t| t.planner == r.planner);
        let (ps, pc, pj, pf) = pred.map_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN), |t| {
            (
                t.stats.std_raw_mgal,
                t.stats.min_clearance,
                t.stats.flown_jerk_rms,
                t.stats.flown_min_clearance,
            )
        });
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.planner,
            r.seed,
            num(r.std_mgal),
            num(r.min_clearance_m),
            r.below_floor,
            num(r.inband_jerk),
            num(ps),
            num(pc),
            num(pj),
            num(pf)
        );
    }
    s
}

/// Write check.csv.
pub fn check(plan: &LinePlan, prov: &Provenance, path: &Path) -> Result<PathBuf, PlanError> {
    write_text(path, &check_text(plan, prov))?;
    Ok(path.to_path_buf())
}
