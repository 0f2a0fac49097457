//! Section 2: the master's overhead per component per step, from PassThrough chains.

use crate::common::{chain_ssd, fmt, pair, spread, Report, Spread};
use drape::{LoadOptions, RunConfig, System};

pub fn overhead(rep: &mut Report, reps: usize, steps: u64) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let small = System::load(&chain_ssd(dir.path(), 1)?, &LoadOptions::from_env())
        .map_err(|e| e.to_string())?;
    let big = System::load(&chain_ssd(dir.path(), 9)?, &LoadOptions::from_env())
        .map_err(|e| e.to_string())?;
    let stop = steps as f64 * 0.1;
    let cfg = RunConfig::default()
        .stop_time(stop)
        .base_step(0.1)
        .columns(vec![]);
    let (t1, t9) = pair(
        reps,
        || {
            let _ = small.run_in_memory(&cfg);
        },
        || {
            let _ = big.run_in_memory(&cfg);
        },
    );
    let per: Vec<f64> = t1
        .iter()
        .zip(&t9)
        .map(|(a, b)| (b - a) / (8.0 * steps as f64))
        .collect();
    let s = spread(&per);
    let s1 = spread(&t1);
    rep.section("2. Master overhead per component per step (PassThrough FMUs)");
    rep.line(&format!(
        "Chains of 1 and 9 PassThrough FMUs (y = u, built with the export kit), {steps} steps, \
         nothing recorded. The marginal cost of one component-step, (t9 − t1)/(8·steps), \
         covers the master (set inputs, doStep, get outputs: three FMI calls) and the kit's \
         shell (state checks, panic boundary, value lookup)."
    ));
    rep.line(&format!(
        "\n**{:.0} ns per component per step** (min {:.0}, max {:.0}); one-component run: {} per step.",
        s.median * 1e9,
        s.min * 1e9,
        s.max * 1e9,
        fmt(
            Spread {
                min: s1.min / steps as f64,
                median: s1.median / steps as f64,
                max: s1.max / steps as f64
            },
            "µs",
            1e6
        )
    ));
    rep.put("overhead_ns_per_component_step", s.scaled(1e9));
    Ok(())
}
