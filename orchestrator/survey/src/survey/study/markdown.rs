//! The study's `summary.md`.

use std::fmt::Write as _;

use super::clearance::{SafeBound, SafeClearance};
use super::rows::{StudyResult, SweepResult};
use crate::reduce::MGAL;
use crate::survey::aggregate::LEVEL;

/// What the summary's header states beside the result.
pub(super) struct Header<'a> {
    pub(super) title: &'a str,
    pub(super) seeds: u32,
    pub(super) elapsed_s: f64,
    /// The survey's warnings and the caller's notes, in order.
    pub(super) warnings: Vec<&'a String>,
}

/// `summary.md`: the header, then each sweep's tables and its `figures` line (one per sweep).
pub(super) fn summary(h: &Header, result: &StudyResult, figures: &[String]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# drape study: {}\n\nSweeps around the case study, {} seeds per point, estimator on, 3-point stencil, {} runs in {:.1} s. Intervals: {:.0} % Student t over seeds. Noise floor {:.4} mGal.\n",
        h.title,
        h.seeds,
        result.runs,
        h.elapsed_s,
        LEVEL * 100.0,
        result.floor / MGAL
    );
    for w in &h.warnings {
        let _ = writeln!(md, "> **Warning:** {w}\n");
    }
    for (s, figure) in result.sweeps.iter().zip(figures) {
        sweep_section(&mut md, s);
        let _ = writeln!(md, "\n{figure}\n");
    }
    md
}

/// A sweep's heading and table (and the delay table of the delay sweep).
fn sweep_section(md: &mut String, s: &SweepResult) {
    let sw = s.sweep;
    let _ = writeln!(
        md,
        "## {} — {}\n\nSampling `{}`.\n",
        sw.name, sw.parameter, sw.sampling
    );
    if sw.kind.crosses_maps() {
        map_table(md, s);
        safe_table(md, &s.safe);
        return;
    }
    let _ = writeln!(md, "| value | planner | std (mGal) | excess (mGal) | in-band jerk (m/s³) | eq 8 prediction (mGal) | min altitude (m) | seafloor rms slope |\n|---|---|---|---|---|---|---|---|");
    for r in &s.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} [{:.3}, {:.3}] | {:.3} | {:.3e} | {} | {:.1} | {:.3} |",
            r.value,
            r.planner,
            r.std_mgal,
            r.std_ci_low,
            r.std_ci_high,
            r.excess_mgal,
            r.inband_jerk_rms,
            if r.predicted_mgal.is_finite() {
                format!("{:.3}", r.predicted_mgal)
            } else {
                "—".into()
            },
            r.min_altitude_m,
            r.seafloor_rms_slope
        );
    }
    if sw.kind.estimates_delay() {
        delay_table(md, s);
    }
    if sw.kind.varies_prior_map() {
        floor_table(md, s);
    }
}

/// The prior-map sweeps' clearance: lowest altitude and runs below the safety floor.
fn floor_table(md: &mut String, s: &SweepResult) {
    let _ = writeln!(md, "\nClearance on the prior map (lowest true altitude over the runs; runs whose lowest altitude went below the safety floor `altitude_min_safe`):\n");
    let _ = writeln!(md, "| value | planner | std (mGal) | min altitude (m) | runs below the floor |\n|---|---|---|---|---|");
    for r in &s.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.1} | {} of {} |",
            r.value,
            r.planner,
            r.std_mgal,
            r.min_altitude_m,
            r.below_floor.unwrap_or(0),
            r.n
        );
    }
}

/// A sweep that crosses maps: each value on each map, with its clearance.
fn map_table(md: &mut String, s: &SweepResult) {
    let _ = writeln!(md, "Each value on each prior map (lowest true altitude over the runs; runs below the safety floor `altitude_min_safe`):\n");
    let _ = writeln!(md, "| map rms (m) | map footprint (m) | value | planner | std (mGal) | min altitude (m) | runs below the floor |\n|---|---|---|---|---|---|---|");
    for r in &s.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3} [{:.3}, {:.3}] | {:.1} | {} of {} |",
            r.map_rms_m.unwrap_or(f64::NAN),
            r.map_footprint_m.unwrap_or(f64::NAN),
            r.value,
            r.planner,
            r.std_mgal,
            r.std_ci_low,
            r.std_ci_high,
            r.min_altitude_m,
            r.below_floor.unwrap_or(0),
            r.n
        );
    }
}

/// The derived table: map by map, the smallest value from which on no run went below the floor.
fn safe_table(md: &mut String, safe: &[SafeClearance]) {
    let _ = writeln!(md, "\nThe smallest value on the grid from which on (it and every larger one) no run went below the floor, map by map (`map_clearance_safe.csv`):\n");
    let _ = writeln!(md, "| map rms (m) | map footprint (m) | planner | smallest safe value (m) | min altitude there (m) | std there (mGal) |\n|---|---|---|---|---|---|");
    for e in safe {
        let value = match (e.bound, e.map_clearance_m) {
            (SafeBound::GridLowest, Some(v)) => format!("≤ {v} (the grid's lowest)"),
            (SafeBound::Above, Some(v)) => format!("{v} (a run below at {})", e.unsafe_below_m),
            _ => format!(
                "none on the grid ({} of {} below at {})",
                e.below_floor_at_grid_high, e.n, e.grid_high_m
            ),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {:.3} |",
            e.map_rms_m, e.map_footprint_m, e.planner, value, e.min_altitude_m, e.std_mgal
        );
    }
}

/// The delay sweep's estimated delays against d + T/2.
fn delay_table(md: &mut String, s: &SweepResult) {
    let _ = writeln!(md, "\nDelay estimated from each run's data (`delay` response), against d + T/2 (the `interval_mean` offset plus the delay):\n");
    let _ = writeln!(md, "| d (s) | planner | expected (ms) | δ̂ (ms) | min … max over seeds (ms) | std raw (mGal) | std compensated (mGal) |\n|---|---|---|---|---|---|---|");
    for r in &s.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.1} | {:.2} [{:.2}, {:.2}] | {:.2} … {:.2} | {:.3} | {:.3} [{:.3}, {:.3}] |",
            r.value,
            r.planner,
            r.expected_delay_ms,
            r.delay_hat_ms,
            r.delay_hat_ci_low_ms,
            r.delay_hat_ci_high_ms,
            r.delay_hat_min_ms,
            r.delay_hat_max_ms,
            r.std_mgal,
            r.compensated_std_mgal,
            r.compensated_ci_low,
            r.compensated_ci_high
        );
    }
}
