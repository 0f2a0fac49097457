//! Section 4a: where one survey run's time goes, simulation against reduction.

use crate::common::{root, spread, Report};
use drape::LoadOptions;

/// From the runner's own timers: the simulation through the FMUs (`RunResult::simulate_s`:
/// world, system run, recording) and the rest of the run (`elapsed_s` − that: the reduction
/// with every response the survey estimates). In process, one thread, default track; each
/// planner's calibration flight is flown by a first, untimed run.
pub fn run_breakdown(rep: &mut Report, quick: bool) -> Result<(), String> {
    use drape::survey::plan::prepare;
    let sv = prepare(
        "magma_chamber",
        None,
        &root().join("systems/auv_survey.ssd"),
        &LoadOptions::from_env(),
    )
    .map_err(|e| e.to_string())?;
    let seeds: u32 = if quick { 1 } else { 4 };
    let track = sv.scenario.track.length;
    let duration = track / sv.scenario.track.speed;
    // The system's 10 Hz communication step.
    rep.put_value("run_steps", serde_json::json!((duration / 0.1).round()));
    rep.section("4a. Where a survey run's time goes: simulation against reduction");
    let mut rows = String::new();
    for planner in ["constant_depth", "constant_altitude", "smoothed", "optimal"] {
        let run = |seed: u32| {
            sv.run(&sv.spec(0, planner, true, "interval_mean", seed))
                .map_err(|e| e.to_string())
        };
        run(seeds + 1)?;
        let (mut sim, mut rest) = (Vec::new(), Vec::new());
        for seed in 1..=seeds {
            let r = run(seed)?;
            sim.push(r.simulate_s * 1e3);
            rest.push((r.elapsed_s - r.simulate_s) * 1e3);
        }
        let (a, b) = (spread(&sim), spread(&rest));
        rows += &format!(
            "| {planner} | {:.1} ({:.1}–{:.1}) | {:.1} ({:.1}–{:.1}) | {:.1} |\n",
            a.median,
            a.min,
            a.max,
            b.median,
            b.min,
            b.max,
            a.median + b.median
        );
        rep.put(&format!("run_simulate_ms_{planner}"), a);
        rep.put(&format!("run_reduce_ms_{planner}"), b);
    }
    rep.line(&format!(
        "One run of the default survey (magma chamber, {track} m track = {duration} s, estimator on, `interval_mean`, every gravimeter response the survey estimates by default), in process on one thread, seeds 1..={seeds} per planner, medians with min–max, timed by the runner itself: the simulation through the four FMUs (world built, system run, every needed column recorded) and the reduction after it (alignment, VIGA, stencils, filters, response estimates).\n\n\
         | planner | simulation, ms | reduction, ms | run, ms |\n|---|---|---|---|\n{rows}"
    ));
    Ok(())
}
