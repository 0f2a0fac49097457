//! Section 7: the default survey through `python -m drape_dask` on a LocalCluster of 1 and 2
//! workers (threads of the runner, its default) against `drape survey`'s own rayon run on 2
//! threads (docs/scale-out.md).

use crate::common::{drape_bin, fmt, load_1min, ratios, root, spread, timed, venv_python, Report};
use std::path::Path;
use std::process::Command;

/// The runner's default chunk: with one `drape task --serve` per worker a chunk costs a
/// Dask round trip, not a drape start, so small chunks keep the tail short.
const CHUNK: &str = "4";

/// The default survey, figures included, by `drape survey` on 2 threads.
fn local(drape: &Path, seeds: &str, out: &Path) -> Command {
    let mut c = Command::new(drape);
    c.args(["survey", "--seeds", seeds, "-q", "-o"])
        .arg(out)
        .env("RAYON_NUM_THREADS", "2")
        .current_dir(root());
    c
}

/// The same survey by the Dask runner on `workers` workers, its work directory `work`.
fn dask(py: &Path, drape: &Path, seeds: &str, workers: &str, out: &Path, work: &Path) -> Command {
    let mut c = Command::new(py);
    c.args(["-m", "drape_dask", "survey", "--drape"])
        .arg(drape)
        .args(["--workers", workers, "--chunk", CHUNK, "--work"])
        .arg(work)
        .args(["--seeds", seeds, "-o"])
        .arg(out)
        .env("PYTHONPATH", root().join("python/drape_dask"))
        .current_dir(root());
    c
}

/// What the first rep's outputs (in `dir/0`) say: summary.csv the same from all three, the
/// PNGs written locally and by the merge, and the runs the Dask side made.
fn outputs(dir: &Path) -> (bool, usize, usize, usize) {
    let csv =
        |name: &str| std::fs::read(dir.join(format!("0/{name}/magma_chamber/summary.csv"))).ok();
    let same = csv("local").is_some() && csv("local") == csv("w1") && csv("local") == csv("w2");
    let pngs = |name: &str| {
        std::fs::read_dir(dir.join(format!("0/{name}/magma_chamber")))
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
                    .count()
            })
            .unwrap_or(0)
    };
    let runs = std::fs::read_dir(dir.join("0/work2/part"))
        .map(|d| d.count())
        .unwrap_or(0);
    (same, pngs("local"), pngs("w2"), runs)
}

pub fn dask_scaleout(rep: &mut Report, quick: bool) -> Result<(), String> {
    let drape = drape_bin()?;
    let py = venv_python()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let seeds = if quick { "1" } else { "8" };
    let reps = if quick { 1 } else { 3 };
    let load_before = load_1min();
    let (mut tl, mut t1, mut t2) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..reps {
        let d = dir.path().join(i.to_string());
        tl.push(timed(&mut local(&drape, seeds, &d.join("local")))?);
        t1.push(timed(&mut dask(
            &py,
            &drape,
            seeds,
            "1",
            &d.join("w1"),
            &d.join("work1"),
        ))?);
        t2.push(timed(&mut dask(
            &py,
            &drape,
            seeds,
            "2",
            &d.join("w2"),
            &d.join("work2"),
        ))?);
    }
    let (same, figs_local, figs_dask, runs) = outputs(dir.path());
    let (sl, s1, s2) = (spread(&tl), spread(&t1), spread(&t2));
    let (s21, s2l) = (spread(&ratios(&t1, &t2)), spread(&ratios(&t2, &tl)));
    rep.section("7. Scale-out: the default survey on a Dask LocalCluster vs drape's own rayon run");
    rep.line(&format!(
        "The default survey ({runs} runs, {seeds} seeds, figures written: {figs_local} PNGs locally, {figs_dask} by the merge) three ways, whole processes, cluster start, plan and merge included: `drape survey` on 2 rayon threads, and `python -m drape_dask survey` (chunks of {CHUNK} runs, one `drape task --serve --threads 1` kept per worker) on a LocalCluster of 1 and of 2 single-threaded workers (the runner's default: worker threads of its own process, Dask's worker profiler off), alternating. summary.csv identical in all three: {}. Load average (1 min) before: {load_before}, after: {}.\n",
        if same { "yes, byte for byte" } else { "NO" },
        load_1min()
    ));
    rep.line(&format!(
        "| how | wall ({reps} reps) |\n|---|---|\n| drape survey, 2 threads | {} |\n| Dask, 1 worker | {} |\n| Dask, 2 workers | {} |",
        fmt(sl, "s", 1.0),
        fmt(s1, "s", 1.0),
        fmt(s2, "s", 1.0)
    ));
    rep.line(&format!(
        "\n**Dask 1 worker / 2 workers: {:.2}×** (min {:.2}, max {:.2}); **Dask 2 workers / drape survey: {:.2}×** (min {:.2}, max {:.2}), the cost of the Dask cluster's start and stop, the plan, a Dask round trip per chunk and the merge.",
        s21.median, s21.min, s21.max, s2l.median, s2l.min, s2l.max
    ));
    rep.put("dask_1_over_2_workers", s21);
    rep.put("dask_2_workers_over_rayon", s2l);
    rep.put("default_survey_2_threads_s", sl);
    rep.put_value("default_survey_runs", serde_json::json!(runs));
    Ok(())
}
