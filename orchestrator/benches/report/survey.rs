//! Sections 1 and 1a: the default survey through our master and the FMUs against the same
//! models in the plain in-process loop, and where a plain-loop step goes.

use crate::closed_loop::Plain;
use crate::common::{fmt, pair, ratios, root, spread, Report};
use drape::{LoadOptions, Recording, RunConfig, System};
use std::time::Instant;

/// The stepping order of `systems/auv_survey.ssd`.
const ORDER: [&str; 4] = ["vehicle", "sensors", "planner", "controller"];
/// The system's communication step.
const H: f64 = 0.1;

fn load_survey() -> Result<(std::path::PathBuf, System), String> {
    let ssd = root().join("systems/auv_survey.ssd");
    let system = System::load(&ssd, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    Ok((ssd, system))
}

/// Max |master − plain| over the output columns both have, and how many they are.
fn max_difference(rec: &Recording, plain: &Plain, cols: &[Vec<f64>]) -> (f64, usize) {
    let mut max_diff = 0.0f64;
    let mut compared = 0;
    // `cols` holds every component's outputs in stepping order, as `Plain::run` records.
    let names = plain
        .comps
        .iter()
        .flat_map(|c| c.outputs().map(move |v| format!("{}.{}", c.name, v.name)));
    for (name, plain_col) in names.zip(cols) {
        if let Some(col) = rec.column(&name) {
            for (a, b) in col.iter().zip(plain_col) {
                if a.is_finite() && b.is_finite() {
                    max_diff = max_diff.max((a - b).abs());
                }
            }
            compared += 1;
        }
    }
    (max_diff, compared)
}

/// Section 1. With `reps` 0 only the correctness half: the plain loop against the master's
/// recording (`survey_plain_max_abs_diff`).
pub fn survey_vs_in_process(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    let (ssd, system) = load_survey()?;
    let cfg = RunConfig::default().stop_time(stop);
    let ticks = (stop / H).round() as u64;
    // Correctness first: the plain loop must reproduce the master's recording.
    let rec: Recording = system.run_in_memory(&cfg).map_err(|e| e.to_string())?;
    let mut plain = Plain::new(&ssd, &system, &cfg, &ORDER, H, ticks)?;
    let cols = plain.run()?;
    let (max_diff, compared) = max_difference(&rec, &plain, &cols);
    rep.section(
        "1. Default survey: our master through the FMUs vs the same models in a plain loop",
    );
    rep.line(&format!(
        "System `systems/auv_survey.ssd`, {stop} s = {ticks} steps, all outputs recorded in memory. \
         The plain loop links the four model crates as rlibs and calls `Model::do_step` directly \
         with the master's stepping order and delayed connection (no FMI, no dlopen). \
         It reproduces the master's {compared} output columns with max |difference| = {max_diff:e}."
    ));
    rep.put_value("survey_plain_max_abs_diff", serde_json::json!(max_diff));
    rep.put_value("survey_steps", serde_json::json!(ticks));
    if reps == 0 {
        return Ok(());
    }
    let (ta, tb) = pair(
        reps,
        || {
            let _ = system.run_in_memory(&cfg);
        },
        || {
            if let Ok(mut p) = Plain::new(&ssd, &system, &cfg, &ORDER, H, ticks) {
                let _ = p.run();
            }
        },
    );
    let (sa, sb, sr) = (spread(&ta), spread(&tb), spread(&ratios(&ta, &tb)));
    rep.line("");
    rep.line(&format!("| | wall time ({reps} reps) | per step |"));
    rep.line("|---|---|---|");
    rep.line(&format!(
        "| master + FMUs | {} | {:.2} µs |",
        fmt(sa, "ms", 1e3),
        sa.median / ticks as f64 * 1e6
    ));
    rep.line(&format!(
        "| plain loop | {} | {:.2} µs |",
        fmt(sb, "ms", 1e3),
        sb.median / ticks as f64 * 1e6
    ));
    rep.line(&format!(
        "\n**Ratio master/plain: {:.3}** (min {:.3}, max {:.3}); target ≤ 1.15.",
        sr.median, sr.min, sr.max
    ));
    rep.put("survey_master_s", sa);
    rep.put("survey_plain_s", sb);
    rep.put("survey_ratio_master_over_plain", sr);
    Ok(())
}

/// What one `Instant` measurement itself costs: the mean of empty timed intervals, seconds.
fn empty_interval_s() -> f64 {
    let n = 100_000;
    let mut acc = 0.0;
    for _ in 0..n {
        let t = Instant::now();
        acc += t.elapsed().as_secs_f64();
    }
    acc / n as f64
}

/// Section 1a. Per-model cost of one closed-loop step in the plain loop: each component's
/// step timed with `Instant` (inputs, `do_step`, `calculate_outputs`), the cost of an empty
/// timed interval subtracted. Best of `reps` runs per model.
pub fn plain_profile(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    let (ssd, system) = load_survey()?;
    let ticks = (stop / H).round() as u64;
    let empty = empty_interval_s();
    rep.section("1a. Where a plain-loop step goes, per model");
    rep.line(&format!(
        "The plain loop of section 1 with each component's step timed (set its inputs, `do_step`, `calculate_outputs`), {} s = {ticks} steps, best of {reps} runs per model; the cost of a timed empty interval ({:.0} ns) subtracted. Planner modes: the SSD's default and `smoothed`.\n",
        stop,
        empty * 1e9
    ));
    rep.line("| model | ns/step, default system | ns/step, planner smoothed |");
    rep.line("|---|---|---|");
    let mut rows = vec![[f64::INFINITY; 2]; ORDER.len()];
    for (k, mode) in [None, Some("smoothed")].into_iter().enumerate() {
        let mut cfg = RunConfig::default().stop_time(stop);
        if let Some(m) = mode {
            cfg = cfg.set("planner.mode", m);
        }
        for _ in 0..reps {
            let mut p = Plain::new(&ssd, &system, &cfg, &ORDER, H, ticks)?;
            p.profile = Some(vec![0.0; ORDER.len()]);
            p.run()?;
            for (i, s) in p.profile.unwrap_or_default().iter().enumerate() {
                let ns = (s / ticks as f64 - empty) * 1e9;
                rows[i][k] = rows[i][k].min(ns);
            }
        }
    }
    let mut json = serde_json::Map::new();
    for (name, r) in ORDER.iter().zip(&rows) {
        rep.line(&format!("| {name} | {:.0} | {:.0} |", r[0], r[1]));
        json.insert(
            name.to_string(),
            serde_json::json!({"default": r[0], "smoothed": r[1]}),
        );
    }
    rep.put_value("plain_profile_ns_per_step", serde_json::Value::Object(json));
    Ok(())
}
