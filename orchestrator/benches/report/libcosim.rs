//! Section 8: libcosim (libcosimpy) and drape stepping the same packed system and FMUs (the
//! default survey, Jacobi as libcosim is), and PassThrough chains of 1 and 9 for the pure
//! master overhead per component-step of each.

use crate::common::{chain_ssd, fmt, ratios, root, spread, timed, venv_python, Report};
use drape::{LoadOptions, RunConfig, System};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Pack `ssd` and its FMUs into an `.ssp` with tests/examples/make_ssp.py.
fn pack_ssp(py: &Path, ssd: &Path, out: &Path) -> Result<(), String> {
    timed(
        Command::new(py)
            .current_dir(root())
            .arg(root().join("tests/examples/make_ssp.py"))
            .arg(ssd)
            .arg(out),
    )
    .map(|_| ())
}

/// Seconds drape's master takes for `steps` steps of `system`, after initialization and one
/// first step (as libcosim_steps.py times libcosim), nothing recorded.
fn drape_steps(system: &System, cfg: &RunConfig, steps: u64) -> Result<f64, String> {
    let (mut m, _) = system.build(cfg).map_err(|e| e.to_string())?;
    m.initialize().map_err(|e| e.to_string())?;
    m.step().map_err(|e| e.to_string())?;
    let t = Instant::now();
    for _ in 0..steps {
        m.step().map_err(|e| e.to_string())?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// Seconds libcosim takes for `steps` steps of the archive `ssp` (libcosim_steps.py).
fn libcosim_steps(py: &Path, ssp: &Path, steps: u64) -> Result<f64, String> {
    let script = root().join("orchestrator/benches/libcosim_steps.py");
    let out = Command::new(py)
        .arg(&script)
        .arg(ssp)
        .arg(steps.to_string())
        .output()
        .map_err(|e| format!("{script:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "libcosim_steps.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .chars()
                .take(2000)
                .collect::<String>()
        ));
    }
    // libcosim logs its warnings to stdout too: the result is the last line.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    let v: serde_json::Value =
        serde_json::from_str(last).map_err(|e| format!("libcosim_steps.py output: {e}"))?;
    v.get("seconds")
        .and_then(|x| x.as_f64())
        .ok_or_else(|| "libcosim_steps.py: no seconds".to_string())
}

/// Per component-step of each master on PassThrough chains of 1 and 9, (t9 − t1)/(8·steps),
/// the same `.ssp` for both: (drape, libcosim) in seconds, one per rep.
fn chains(py: &Path, dir: &Path, reps: usize, steps: u64) -> Result<(Vec<f64>, Vec<f64>), String> {
    let chain = |n: usize| -> Result<(System, PathBuf), String> {
        let ssd = chain_ssd(dir, n)?;
        let ssp = dir.join(format!("chain{n}.ssp"));
        pack_ssp(py, &ssd, &ssp)?;
        let sys = System::load(&ssp, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
        Ok((sys, ssp))
    };
    let (c1, p1) = chain(1)?;
    let (c9, p9) = chain(9)?;
    let cfg = RunConfig::default()
        .stop_time((steps + 2) as f64 * 0.1)
        .base_step(0.1)
        .algorithm(drape::Algorithm::Jacobi)
        .columns(vec![]);
    let (mut od, mut ol) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (d1, d9) = (
            drape_steps(&c1, &cfg, steps)?,
            drape_steps(&c9, &cfg, steps)?,
        );
        let (l1, l9) = (
            libcosim_steps(py, &p1, steps)?,
            libcosim_steps(py, &p9, steps)?,
        );
        od.push((d9 - d1) / (8.0 * steps as f64));
        ol.push((l9 - l1) / (8.0 * steps as f64));
    }
    Ok((od, ol))
}

pub fn libcosim_peer(rep: &mut Report, reps: usize, steps: u64) -> Result<(), String> {
    let py = venv_python()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let ssp = dir.path().join("auv_survey.ssp");
    pack_ssp(&py, &root().join("systems/auv_survey.ssd"), &ssp)?;
    let system = System::load(&ssp, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let cfg = RunConfig::default()
        .stop_time((steps + 2) as f64 * 0.1)
        .algorithm(drape::Algorithm::Jacobi)
        .columns(vec![]);
    let (mut td, mut tl) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        td.push(drape_steps(&system, &cfg, steps)?);
        tl.push(libcosim_steps(&py, &ssp, steps)?);
    }
    let (sd, sl, sr) = (spread(&td), spread(&tl), spread(&ratios(&tl, &td)));
    let (od, ol) = chains(&py, dir.path(), reps, steps)?;
    let (sod, sol) = (spread(&od), spread(&ol));
    rep.section("8. libcosim (libcosimpy) vs drape on the same packed system and FMUs");
    rep.line(&format!(
        "`systems/auv_survey.ssd` packed by `tests/examples/make_ssp.py` into one `.ssp`, loaded by both masters (libcosimpy 0.0.6 = libcosim 0.11.2; drape `--jacobi`, as libcosim's fixed-step algorithm is Jacobi). Each times {steps} steps after initialization and a first step, nothing recorded (`orchestrator/benches/libcosim_steps.py`: `simulate_until` without observers), so start-up is excluded. {reps} reps, alternating.
"
    ));
    rep.line(&format!(
        "| | {steps} steps | per step |
|---|---|---|
| libcosim | {} | {:.2} µs |
| drape | {} | {:.2} µs |",
        fmt(sl, "ms", 1e3),
        sl.median / steps as f64 * 1e6,
        fmt(sd, "ms", 1e3),
        sd.median / steps as f64 * 1e6
    ));
    rep.line(&format!(
        "
**libcosim / drape: {:.1}×** (min {:.1}, max {:.1}).",
        sr.median, sr.min, sr.max
    ));
    rep.line(&format!(
        "
PassThrough chains of 1 and 9 (the section 2 chains, packed), (t9 − t1)/(8·steps) per component-step: **libcosim {:.0} ns** (min {:.0}, max {:.0}), **drape {:.0} ns** (min {:.0}, max {:.0}); target for drape ≤ 100 ns.",
        sol.median * 1e9,
        sol.min * 1e9,
        sol.max * 1e9,
        sod.median * 1e9,
        sod.min * 1e9,
        sod.max * 1e9
    ));
    rep.put("libcosim_s", sl);
    rep.put("libcosim_drape_jacobi_s", sd);
    rep.put("libcosim_over_drape", sr);
    rep.put("libcosim_overhead_ns_per_component_step", sol.scaled(1e9));
    rep.put(
        "drape_jacobi_overhead_ns_per_component_step",
        sod.scaled(1e9),
    );
    Ok(())
}
