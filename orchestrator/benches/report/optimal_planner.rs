//! Section 6, the optimal planner: time per QP update (in-process, on a survey's own prior
//! map and seafloor, ideal follower) and a whole survey run against the smoothed planner's.

use crate::common::{drape_bin, fmt, ratios, root, spread, timed, Report};
use planner::model::{Mode, Params, Planner};
use planner::optimal::PriorMap;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Read a drape CSV (`#` lines skipped) into its header and columns.
fn read_columns(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(
                v.parse::<f64>()
                    .map_err(|e| format!("{}: {v}: {e}", path.display()))?,
            );
        }
    }
    Ok((names, cols))
}

/// `drape survey` of one planner, estimator on/off × `seeds`, interval_mean, one response,
/// no Pareto sweep or figures, one thread; with `dump`, every run's CSVs written there.
fn survey(drape: &Path, planners: &str, seeds: u32, out: &Path, dump: Option<&Path>) -> Command {
    let mut c = Command::new(drape);
    c.args(["survey", "--seeds", &seeds.to_string()])
        .args(["--sampling", "interval_mean", "--planners", planners])
        .args([
            "--responses",
            "fir:5",
            "--pareto-lambdas",
            "",
            "--no-figures",
            "-q",
            "-o",
        ])
        .arg(out)
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(root());
    if let Some(d) = dump {
        c.arg("--dump-runs").arg(d);
    }
    c
}

/// The planner replayed on a recorded run: its defaults, the seconds of each update that
/// solved a QP, and how long the run was.
struct Replay {
    params: Params,
    solves: Vec<f64>,
    failures: u32,
    duration: f64,
}

/// Replay seed 1's optimal run (dumped into `runs`) through an in-process Planner.
fn replay(runs: &Path) -> Result<Replay, String> {
    let stem = "case_0_planner_optimal_estimator_on_sampling_interval_mean_seed_1";
    let map = PriorMap::from_csv_path(&runs.join(format!("{stem}.prior_map.csv")))
        .map_err(|e| e.to_string())?;
    let (names, cols) = read_columns(&runs.join(format!("{stem}.csv")))?;
    let col = |n: &str| {
        names
            .iter()
            .position(|x| x == n)
            .map(|i| &cols[i])
            .ok_or_else(|| format!("column {n} missing"))
    };
    let (time, x, seafloor) = (
        col("time")?,
        col("vehicle.x")?,
        col("sensors.true_seafloor_depth")?,
    );
    let p = Params {
        mode: Mode::Optimal,
        x_start: x[0],
        ..Params::default()
    };
    let (mut pl, out) = Planner::with_map(
        p,
        Some(map),
        time[0],
        seafloor[0] - p.altitude_target,
        p.altitude_target,
    )
    .map_err(|e| e.to_string())?;
    let mut depth = out.z_goal;
    let mut solves = Vec::new();
    for (i, &t) in time.iter().enumerate().skip(1) {
        let n = pl.qp_solves;
        let t0 = Instant::now();
        let o = pl
            .step(t, depth, seafloor[i] - depth)
            .map_err(|e| e.to_string())?;
        let dt = t0.elapsed().as_secs_f64();
        if pl.qp_solves > n {
            solves.push(dt);
        }
        depth = o.z_goal;
    }
    Ok(Replay {
        params: p,
        solves,
        failures: pl.qp_failures,
        duration: time[time.len() - 1] - time[0],
    })
}

pub fn optimal_planner(rep: &mut Report, quick: bool) -> Result<(), String> {
    let drape = drape_bin()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let runs = dir.path().join("runs");
    timed(&mut survey(
        &drape,
        "optimal",
        1,
        &dir.path().join("d"),
        Some(&runs),
    ))?;
    let r = replay(&runs)?;
    if r.solves.is_empty() {
        return Err("no QP was solved".to_string());
    }
    let sv = spread(&r.solves);
    let p = r.params;
    rep.section(
        "6. Optimal planner: QP solve time per update, and a run against the smoothed planner's",
    );
    rep.line(&format!(
        "In-process Planner (mode optimal, defaults: plan_dt {} s, horizon {} m, replan_period {} s) on seed 1's prior map and seafloor, ideal follower, {} s: {} QP updates ({} without a solution: each a fallback climb, then a retry at its end).\n",
        p.plan_dt,
        p.horizon_distance,
        p.replan_period,
        r.duration,
        r.solves.len(),
        r.failures
    ));
    rep.line(&format!(
        "| solve time per update | {} |\n|---|---|",
        fmt(sv, "ms", 1e3)
    ));
    rep.put("optimal_qp_solve_s", sv);
    let seeds = if quick { 1 } else { 3 };
    let reps = if quick { 1 } else { 5 };
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        ta.push(timed(&mut survey(
            &drape,
            "optimal",
            seeds,
            &dir.path().join("o"),
            None,
        ))?);
        tb.push(timed(&mut survey(
            &drape,
            "smoothed",
            seeds,
            &dir.path().join("s"),
            None,
        ))?);
    }
    let rs = spread(&ratios(&ta, &tb));
    rep.line(&format!(
        "\n`drape survey --planners optimal` vs `--planners smoothed`, {seeds} seed(s) × estimator on/off, interval_mean, one thread, whole processes ({reps} pairs): optimal {}, smoothed {}; **ratio {:.2}×** (min {:.2}, max {:.2}); target ≤ 2×.",
        fmt(spread(&ta), "s", 1.0),
        fmt(spread(&tb), "s", 1.0),
        rs.median,
        rs.min,
        rs.max
    ));
    rep.put("optimal_vs_smoothed_run_ratio", rs);
    Ok(())
}
