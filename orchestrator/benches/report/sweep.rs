//! Section 4: the Monte Carlo sweep on 1 and 2 threads, one run's CPU, the full 600-run
//! study and the 100-seed survey.

use crate::common::{drape_bin, fmt, ratios, root, spread, timed, Report, Spread};
use std::path::Path;
use std::process::Command;

/// The case study's planners.
const MIX: &str = "constant_depth,constant_altitude,smoothed";

/// `drape survey` of `planners` × estimator on/off × `seeds`, interval_mean, no figures, on
/// `threads` rayon threads.
fn survey_with(drape: &Path, planners: &str, threads: &str, seeds: u32, out: &Path) -> Command {
    let mut c = Command::new(drape);
    c.args([
        "survey",
        "--seeds",
        &seeds.to_string(),
        "--sampling",
        "interval_mean",
    ])
    .args([
        "--planners",
        planners,
        "--pareto-lambdas",
        "",
        "--no-figures",
        "-q",
        "-o",
    ])
    .arg(out)
    .env("RAYON_NUM_THREADS", threads)
    .current_dir(root());
    c
}

pub fn sweep(rep: &mut Report, quick: bool) -> Result<(), String> {
    let drape = drape_bin()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let seeds = if quick { 2 } else { 8 };
    let survey =
        |threads: &str, seeds: u32, out: &Path| survey_with(&drape, MIX, threads, seeds, out);
    let reps = if quick { 1 } else { 3 };
    let (mut t1, mut t2) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        t1.push(timed(&mut survey("1", seeds, &dir.path().join("a")))?);
        t2.push(timed(&mut survey("2", seeds, &dir.path().join("b")))?);
    }
    let (s1, s2, ss) = (spread(&t1), spread(&t2), spread(&ratios(&t1, &t2)));
    let same = std::fs::read_to_string(dir.path().join("a/magma_chamber/summary.csv")).ok()
        == std::fs::read_to_string(dir.path().join("b/magma_chamber/summary.csv")).ok();
    rep.section(
        "4. Monte Carlo sweep: 1 vs 2 threads, the full 600-run study and the 100-seed survey",
    );
    rep.line(&format!(
        "`drape survey` over 3 planners × 2 estimator settings × {seeds} seeds = {} runs (magma chamber, interval_mean), RAYON_NUM_THREADS = 1 vs 2, whole processes. summary.csv identical for 1 and 2 threads: {}.\n",
        6 * seeds,
        if same { "yes" } else { "NO" }
    ));
    rep.line(&format!(
        "| threads | wall ({reps} reps) |\n|---|---|\n| 1 | {} |\n| 2 | {} |",
        fmt(s1, "s", 1.0),
        fmt(s2, "s", 1.0)
    ));
    rep.line(&format!(
        "\n**Speed-up {:.2}×** (min {:.2}, max {:.2}); target ≥ 1.8×.",
        ss.median, ss.min, ss.max
    ));
    rep.put("sweep_speedup_2_threads", ss);
    // One thread: the whole process (start-up, FMU load, report) divided by the runs.
    let runs = (6 * seeds) as f64;
    rep.line(&format!(
        "\nPer run on one thread (whole process / {runs} runs, so start-up and the report's noise floor included): **{:.0} ms** (min {:.0}, max {:.0}); target ≤ 25 ms CPU per run (smoothed runs ≤ 30 ms).",
        s1.median / runs * 1e3,
        s1.min / runs * 1e3,
        s1.max / runs * 1e3
    ));
    rep.put(
        "sweep_ms_per_run_1_thread",
        Spread {
            min: s1.min / runs * 1e3,
            median: s1.median / runs * 1e3,
            max: s1.max / runs * 1e3,
        },
    );
    if seeds > 2 {
        run_cpu(rep, &drape, dir.path(), &t1, seeds)?;
    }
    if !quick {
        full_study(rep, &drape, dir.path())?;
    }
    Ok(())
}

/// The CPU of one run alone: one thread, (t(seeds) − t(2 seeds)) / the extra runs, so the
/// start-up, the FMU load and the report's noise floor cancel. The mix, and smoothed alone;
/// `mix_runs` are the mix's one-thread runs at `seeds`, one per rep.
fn run_cpu(
    rep: &mut Report,
    drape: &Path,
    dir: &Path,
    mix_runs: &[f64],
    seeds: u32,
) -> Result<(), String> {
    let small = 2;
    let reps = mix_runs.len();
    for (label, planners, per_seed, key) in [
        (
            "default mix (constant depth, constant altitude, smoothed)",
            MIX,
            6.0,
            "run_cpu_ms_mix",
        ),
        ("smoothed alone", "smoothed", 2.0, "run_cpu_ms_smoothed"),
    ] {
        let mut per = Vec::new();
        for &mix in mix_runs {
            // The mix at `seeds` is section 4's one-thread run, timed above.
            let big = if planners.contains(',') {
                mix
            } else {
                timed(&mut survey_with(
                    drape,
                    planners,
                    "1",
                    seeds,
                    &dir.join("c"),
                ))?
            };
            let t = timed(&mut survey_with(
                drape,
                planners,
                "1",
                small,
                &dir.join("d"),
            ))?;
            per.push((big - t) / (per_seed * f64::from(seeds - small)) * 1e3);
        }
        let sp = spread(&per);
        rep.line(&format!(
            "\nOne run alone, {label}, 2000 s track, one thread, start-up cancelled ((t({seeds} seeds) − t({small} seeds)) / {:.0} runs, {reps} reps): **{:.1} ms** (min {:.1}, max {:.1}); target ≤ {} ms.",
            per_seed * f64::from(seeds - small),
            sp.median,
            sp.min,
            sp.max,
            if planners.contains(',') { 25 } else { 30 }
        ));
        rep.put(key, sp);
    }
    Ok(())
}

/// The full 600-run study, and the committed 100-seed study as `results/seeds100` was made.
fn full_study(rep: &mut Report, drape: &Path, dir: &Path) -> Result<(), String> {
    let t = timed(&mut survey_with(drape, MIX, "2", 100, &dir.join("full")))?;
    rep.line(&format!(
        "\nFull study, 3 × 2 × 100 = 600 runs on 2 threads: **{t:.1} s** (one run); target < 60 s."
    ));
    rep.put_value("full_study_600_runs_s", serde_json::json!(t));
    let out = dir.join("s100");
    let mut c = Command::new(drape);
    c.args(["survey", "--seeds", "100", "-q", "-o"])
        .arg(&out)
        .env("RAYON_NUM_THREADS", "2")
        .current_dir(root());
    let t = timed(&mut c)?;
    let file = "magma_chamber/summary.csv";
    let same = std::fs::read(out.join(file)).ok()
        == std::fs::read(root().join("results/seeds100").join(file)).ok();
    rep.line(&format!(
        "\n`drape survey --seeds 100` (every sampling, planner and estimator setting, the Pareto sweep and the figures: the study committed in `results/seeds100`) on 2 threads: **{t:.1} s** (one run); its summary.csv byte-identical to the committed one: {}.",
        if same { "yes" } else { "NO" }
    ));
    rep.put_value("seeds100_survey_s", serde_json::json!(t));
    Ok(())
}
