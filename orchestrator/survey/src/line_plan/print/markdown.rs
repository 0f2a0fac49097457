//! plan.md: what each trajectory gives (clearance, predicted noise), optimal beside constant
//! depth and constant altitude, with every formula used.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::line_plan::{LinePlan, PlanError, Prediction, Provenance};
use crate::survey::files::write_text;

/// A value with `d` decimals, or "—" when absent.
fn opt(v: Option<f64>, d: usize) -> String {
    v.map_or("—".into(), |v| format!("{v:.d$}"))
}

/// One table row of a planner's prediction.
fn row(name: &str, p: &Prediction) -> String {
    format!(
        "| {name} | {:.2} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.4} | {:.4} | {} | {} |",
        p.min_clearance,
        p.mean_clearance,
        p.flown_min_clearance,
        p.inband_jerk_rms,
        p.flown_jerk_rms,
        p.excess_raw_mgal,
        p.std_raw_mgal,
        opt(p.excess_compensated_mgal, 4),
        opt(p.std_compensated_mgal, 4),
    )
}

const TABLE_HEAD: &str = "| planner | min clearance (m) | mean clearance (m) | flown min clearance, predicted (m) | setpoint in-band jerk rms (m/s³) | flown in-band jerk rms, predicted (m/s³) | eq 8 excess, raw (mGal) | predicted std, raw (mGal) | eq 8 excess, compensated (mGal) | predicted std, compensated (mGal) |\n|---|---|---|---|---|---|---|---|---|---|";

/// What the optimal plan gives up or gains against `other`.
fn versus(m: &mut String, plan: &LinePlan, other: &Prediction, name: &str) {
    let o = &plan.optimal.stats;
    let _ = writeln!(
        m,
        "- against {name}: mean clearance {:+.2} m, lowest clearance {:+.2} m, predicted raw std {:+.4} mGal{}",
        o.mean_clearance - other.mean_clearance,
        o.min_clearance - other.min_clearance,
        o.std_raw_mgal - other.std_raw_mgal,
        match (o.std_compensated_mgal, other.std_compensated_mgal) {
            (Some(a), Some(b)) => format!(", compensated {:+.4} mGal", a - b),
            _ => String::new(),
        }
    );
}

/// The formulas, with this plan's values.
fn formulas(m: &mut String, plan: &LinePlan) {
    let p = &plan.params;
    let _ = writeln!(m, "\n## How these numbers are computed\n");
    let _ = writeln!(m, "- **Optimal**: the Planner FMU's QP (`Planner::qp_problem`, `optimal::solve`) over the whole line at once (horizon = line length, map offset 0), from rest at `min(map(0) − altitude_target, map(0) − map_error − map_clearance)`: minimise `jerk_weight · h Σ (f ∗ j)² + jerk_regularization · h Σ j² + mean(z_floor − z)` subject to `z ≤ z_floor = map − map_error − map_clearance`, `|v| ≤ v_max`, `|a| ≤ a_max`, `|j| ≤ j_max` (jerk_weight = {}, map_error = {} m, map_clearance = {} m, plan_dt = {} s).", p.jerk_weight, p.map_error, p.map_clearance, p.plan_dt);
    let _ = writeln!(m, "- **Constant depth**: the Planner's prior rule, shallowest map point − altitude_target = {:.2} m.", plan.constant_depth);
    let _ = writeln!(m, "- **Constant altitude**: map − altitude_target (altitude_target = {} m), its rate the map's slope × speed.", p.altitude_target);
    let _ = writeln!(
        m,
        "- **Clearance** = map depth − depth setpoint, over the whole line; **flown** clearance = map depth − the depth the linearised loop flies for that setpoint (below), noise-free."
    );
    let _ = writeln!(m, "- **In-band jerk**: the depth setpoint at the gravimeter's rate (Δt = {} s) low-passed by the reduction's zero-phase 5th-order Butterworth at f_c = u/{} m = {} Hz, then the central third difference `(z₊₂ − 2z₊₁ + 2z₋₁ − z₋₂)/(2Δt³)`; its rms over the reduction's window (5 cut-off periods dropped at each end).", plan.sample_interval, plan.speed / plan.cutoff_hz, plan.cutoff_hz);
    let c = &plan.closed_loop;
    let _ = writeln!(m, "- **Flown in-band jerk** (predicted): the vehicle flies the closed loop's response, not the setpoint. The loop (eq 9's PD on the estimate of eqs 13–15, driving eq 10's heave) linearised about ż = 0 (β = {}, β′ = {}, C1 = {}, C2 = {}, L1 = {}, L2 = {}) tracks the setpoint held over each sample, from rest; the same in-band jerk of that depth, added in quadrature to the loop's response to the depth sensor's and the DVL's white noise (σ_z = {:.3e} m, σ_v = {} + {} · speed m/s) through the same filter and stencil, computed as a spectral integral = {:.3e} m/s³ on every trajectory.", c.beta, c.beta_p, c.c1, c.c2, c.l1, c.l2, c.depth_sigma, c.dvl_sigma, c.dvl_per_speed, plan.noise_jerk);
    let _ = writeln!(m, "- **Eq 8 excess** = |δ| · rms(flown in-band jerk); raw: δ = the `{}` sampling's documented offset + gravimeter_delay = {} s, uncompensated; compensated: δ = --timing-uncertainty ({}).", plan.sampling, plan.timing_raw, plan.timing_compensated.map_or("not given".into(), |t| format!("{t} s")));
    let _ = writeln!(m, "- **Noise floor** = the reduction's analytic floor for a stationary vehicle (depth, gravimeter σ_g = {} mGal and attitude-rate noise through the 3-point stencil and the same filter) = {:.4} mGal.", plan.gravimeter_sigma_mgal, plan.floor_mgal);
    let _ = writeln!(m, "- **Predicted std** = √(floor² + excess²).");
}

/// The λ sweep's table.
fn sweep(m: &mut String, plan: &LinePlan) {
    if plan.sweep.is_empty() {
        return;
    }
    let _ = writeln!(m, "\n## λ sweep (pareto.csv, pareto.png)\n");
    let _ = writeln!(
        m,
        "{}",
        TABLE_HEAD.replace("| planner |", "| jerk_weight |")
    );
    for s in &plan.sweep {
        let _ = writeln!(m, "{}", row(&format!("{:e}", s.lambda), &s.stats));
    }
}

/// The closed-loop check beside the prediction, per planner.
fn check(m: &mut String, plan: &LinePlan) {
    let Some(c) = &plan.check else { return };
    let _ = writeln!(m, "\n## Closed-loop check (check.csv)\n");
    let sets: Vec<String> = c
        .overrides
        .iter()
        .map(|(k, v)| format!("`{k}={v}`"))
        .collect();
    let _ = writeln!(m, "Each planner flown through the four FMUs on seeds {:?} ({} sampling; truth = map + {}; safety floor {} m; {}); simulated std = std(recovered − true) of the raw 3-point reduction.\n", c.seeds, c.sampling, c.detail, c.safety_floor_m, sets.join(", "));
    let _ = writeln!(m, "| planner | predicted std, raw (mGal) | simulated std, mean (min … max) (mGal) | simulated − predicted | predicted min clearance, setpoint / flown (m) | simulated min clearance, lowest (m) | runs below the safety floor |\n|---|---|---|---|---|---|---|");
    for t in plan.trajectories() {
        let rows: Vec<_> = c.rows.iter().filter(|r| r.planner == t.planner).collect();
        if rows.is_empty() {
            continue;
        }
        let std: Vec<f64> = rows.iter().map(|r| r.std_mgal).collect();
        let mean = std.iter().sum::<f64>() / std.len() as f64;
        let (lo, hi) = std
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let clear = rows
            .iter()
            .map(|r| r.min_clearance_m)
            .fold(f64::INFINITY, f64::min);
        let below = rows.iter().filter(|r| r.below_floor).count();
        let _ = writeln!(
            m,
            "| {} | {:.4} | {mean:.4} ({lo:.4} … {hi:.4}) | {:+.1} % | {:.2} / {:.2} | {clear:.2} | {below} of {} |",
            t.planner,
            t.stats.std_raw_mgal,
            100.0 * (mean / t.stats.std_raw_mgal - 1.0),
            t.stats.min_clearance,
            t.stats.flown_min_clearance,
            rows.len()
        );
    }
}

/// plan.md's text.
pub fn text(plan: &LinePlan, prov: &Provenance) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# drape plan\n");
    let _ = writeln!(m, "`{}` (drape {})\n", prov.command, prov.version);
    let _ = writeln!(m, "- map: {}", plan.map.describe);
    let _ = writeln!(
        m,
        "- line: {}, {:.1} m at {} m/s ({:.1} s)",
        plan.map.line,
        plan.length,
        plan.speed,
        plan.length / plan.speed
    );
    let _ = writeln!(
        m,
        "- noise floor after the reduction: {:.4} mGal (σ_g = {} mGal)\n",
        plan.floor_mgal, plan.gravimeter_sigma_mgal
    );
    let _ = writeln!(m, "{TABLE_HEAD}");
    for t in plan.trajectories() {
        let _ = writeln!(m, "{}", row(&t.planner, &t.stats));
    }
    let _ = writeln!(
        m,
        "\nThe profile to upload is the optimal one (trajectory.csv). What it gives up or gains:\n"
    );
    versus(
        &mut m,
        plan,
        &plan.constant_depth_plan.stats,
        "constant depth",
    );
    versus(
        &mut m,
        plan,
        &plan.constant_altitude.stats,
        "constant altitude",
    );
    sweep(&mut m, plan);
    check(&mut m, plan);
    formulas(&mut m, plan);
    m
}

/// Write plan.md.
pub fn write(plan: &LinePlan, prov: &Provenance, path: &Path) -> Result<PathBuf, PlanError> {
    write_text(path, &text(plan, prov))?;
    Ok(path.to_path_buf())
}
