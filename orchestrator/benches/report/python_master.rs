//! Section 3: the same four FMUs stepped by a Python master (fmpy FMU2Slave) against ours.

use crate::common::{drape_bin, fmt, ratios, root, spread, timed, Report};
use std::path::Path;
use std::process::Command;

/// The numbers of a CSV's rows (`#` lines and the header skipped; unparsable cells NaN).
fn values(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// The same numbers, bit for bit, in both CSVs (their formats may differ).
fn same_values(a: &Path, b: &Path) -> bool {
    let (a, b) = (values(a), values(b));
    !a.is_empty()
        && a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
        })
}

/// Runs of drape per timing, the best kept.
const DRAPE_BEST_OF: usize = 7;

/// Per-step cost from two run lengths: (t(long) − t(short)) / (steps(long) − steps(short)),
/// so process start-up (Python importing fmpy, drape unzipping and hashing) cancels.
pub fn python_master(rep: &mut Report, reps: usize, stops: (f64, f64)) -> Result<(), String> {
    let py = root().join(".venv/bin/python");
    let script = root().join("tests/examples/fmpy_master.py");
    if !py.exists() || !script.exists() {
        return Err(format!("{} or {} missing", py.display(), script.display()));
    }
    let drape = drape_bin()?;
    let ssd = root().join("systems/auv_survey.ssd");
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let py_run = |stop: f64| {
        timed(
            Command::new(&py)
                .arg(&script)
                .arg(&ssd)
                .arg(dir.path().join(format!("py{stop}.csv")))
                .args(["--stop-time", &format!("{stop}")]),
        )
    };
    // drape's whole process is ~10 ms longer at the long stop, while its start-up varies by
    // tens of ms on a busy host: each drape time is the best of `DRAPE_BEST_OF` runs.
    let rs_run = |stop: f64| -> Result<f64, String> {
        let mut best = f64::INFINITY;
        for _ in 0..DRAPE_BEST_OF {
            best = best.min(timed(
                Command::new(&drape)
                    .arg("run")
                    .arg(&ssd)
                    .args(["--stop-time", &format!("{stop}"), "--quiet", "-o"])
                    .arg(dir.path().join(format!("rs{stop}.csv"))),
            )?);
        }
        Ok(best)
    };
    let steps = (stops.1 - stops.0) / 0.1;
    let (mut pa, mut pb, mut whole) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let (p0, p1) = (py_run(stops.0)?, py_run(stops.1)?);
        let (r0, r1) = (rs_run(stops.0)?, rs_run(stops.1)?);
        pa.push((p1 - p0) / steps);
        pb.push((r1 - r0) / steps);
        whole.push(p1 / r1);
    }
    let same = same_values(
        &dir.path().join(format!("py{}.csv", stops.1)),
        &dir.path().join(format!("rs{}.csv", stops.1)),
    );
    let (sa, sb) = (spread(&pa), spread(&pb));
    let (sr, sw) = (spread(&ratios(&pa, &pb)), spread(&whole));
    rep.section("3. The same four FMUs stepped by a Python master (fmpy FMU2Slave) vs ours");
    rep.line(&format!(
        "Default survey through `tests/examples/fmpy_master.py` (fmpy's FMU2Slave, same order and semantics) and `drape run` (each drape time the best of {DRAPE_BEST_OF} runs), whole processes writing CSV, at {} s and {} s; per-step cost = difference / {steps} steps, so start-up cancels. Values identical in both CSVs: {}.\n",
        stops.0,
        stops.1,
        if same { "yes, bit for bit" } else { "NO" }
    ));
    rep.line(&format!(
        "| | per step ({reps} reps) |\n|---|---|\n| fmpy master | {} |\n| drape | {} |",
        fmt(sa, "µs", 1e6),
        fmt(sb, "µs", 1e6)
    ));
    rep.line(&format!(
        "\n**Per step, drape is {:.0}× faster** (min {:.0}, max {:.0}); target ≥ 100×. Whole {} s runs including start-up: {:.1}×.",
        sr.median, sr.min, sr.max, stops.1, sw.median
    ));
    rep.put("python_over_drape_per_step", sr);
    rep.put("python_over_drape_whole_run", sw);
    Ok(())
}
