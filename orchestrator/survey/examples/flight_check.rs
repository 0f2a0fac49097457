//! The closed-loop check against eq 8's prediction on a synthetic site: a line over a seamount
//! at 2000 m, mapped every `--cell` m, flown by `drape_survey::flight::fly` with seeded detail;
//! per planner the mean simulated std, the prediction √(floor² + (δ·jerk)²) from the flown
//! in-band jerk (and from the jerk of the same planner flown on its own map, detail 0: what a
//! plan on the map predicts), the lowest clearance and the runs below the safety floor.
//!
//! ```text
//! DRAPE_FMU_DIR=$PWD/target/fmus cargo run --release -p drape-survey --example flight_check -- \
//!     --detail 2 --seeds 20 --set planner.map_clearance=10
//! ```
//!
//! Options: `--length M` (3500), `--height M` (seamount height, 150), `--width M` (its 1/e
//! half-width, 400), `--cell M` (map step, 25), `--detail M` (detail rms, 2), `--seeds N`
//! (20, seeds 1..=N), `--delta S` (effective timing offset of the sampling, 0.05 for
//! `interval_mean` at 10 Hz), `--set C.V=X` (repeatable; planner.* and sensors.*).

use drape_survey::flight::{fly, FlightResult, FlightSpec};
use drape_survey::reduce::MGAL;

struct Args {
    length: f64,
    height: f64,
    width: f64,
    cell: f64,
    detail: f64,
    seeds: u64,
    delta: f64,
    sets: Vec<(String, String)>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        length: 3500.0,
        height: 150.0,
        width: 400.0,
        cell: 25.0,
        detail: 2.0,
        seeds: 20,
        delta: 0.05,
        sets: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let v = it.next().ok_or(format!("{flag} needs a value"))?;
        let num = || v.parse::<f64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--length" => a.length = num()?,
            "--height" => a.height = num()?,
            "--width" => a.width = num()?,
            "--cell" => a.cell = num()?,
            "--detail" => a.detail = num()?,
            "--seeds" => a.seeds = v.parse().map_err(|e| format!("--seeds {v}: {e}"))?,
            "--delta" => a.delta = num()?,
            "--set" => {
                let (k, x) = v.split_once('=').ok_or(format!("--set {v}: need C.V=X"))?;
                a.sets.push((k.to_string(), x.to_string()));
            }
            other => return Err(format!("unknown option {other}")),
        }
    }
    Ok(a)
}

fn spec(a: &Args, detail: f64) -> FlightSpec {
    let n = (a.length / a.cell).round() as usize;
    let centre = 0.5 * a.length;
    let profile = (0..=n)
        .map(|i| {
            let x = a.length * i as f64 / n as f64;
            let bump = a.height * (-((x - centre) / a.width).powi(2)).exp();
            (x, 2000.0 - bump)
        })
        .collect();
    let (planner_sets, sensor_sets) = a
        .sets
        .iter()
        .cloned()
        .partition(|(k, _)| k.starts_with("planner."));
    FlightSpec {
        profile,
        detail_rms: detail,
        speed: 1.0,
        planner_sets,
        sensor_sets,
        seeds: 1..a.seeds + 1,
        system: drape_survey::survey::runner::default_system_path(),
        load: drape_engine::LoadOptions::from_env(),
    }
}

/// Mean over the rows of `planner` of `f`.
fn mean(
    r: &FlightResult,
    planner: &str,
    f: impl Fn(&drape_survey::flight::FlightRow) -> f64,
) -> f64 {
    let v: Vec<f64> = r
        .rows
        .iter()
        .filter(|w| w.planner == planner)
        .map(f)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn main() -> Result<(), String> {
    let a = parse()?;
    let started = std::time::Instant::now();
    let flown = fly(&spec(&a, a.detail)).map_err(|e| e.to_string())?;
    let on_map = fly(&spec(&a, 0.0)).map_err(|e| e.to_string())?;
    let floor = flown.noise_floor_mgal;
    let predict = |j: f64| (floor * floor + (a.delta * j / MGAL).powi(2)).sqrt();
    println!(
        "line {} m over a {} m seamount, map every {} m, detail {}; {} seeds; floor {floor:.4} mGal; sets {:?}; {:.0} s",
        a.length, a.height, a.cell, flown.detail, a.seeds, a.sets, started.elapsed().as_secs_f64()
    );
    println!("planner            std_sim  pred(flown j)  pred(map j)  sim/pred(map)  std_sd  jerk_flown  jerk_map  min_clear  below_floor");
    for p in &flown.planners {
        let std = mean(&flown, p, |w| w.std_mgal);
        let sd = (mean(&flown, p, |w| (w.std_mgal - std).powi(2))).sqrt();
        let j = mean(&flown, p, |w| w.inband_jerk);
        // eq 8 on each run's own jerk, averaged like the std.
        let pred_flown = mean(&flown, p, |w| predict(w.inband_jerk));
        let j_map = mean(&on_map, p, |w| w.inband_jerk);
        let pred_map = predict(j_map);
        let min_clear = flown
            .rows
            .iter()
            .filter(|w| &w.planner == p)
            .map(|w| w.min_clearance_m)
            .fold(f64::INFINITY, f64::min);
        let below = flown
            .rows
            .iter()
            .filter(|w| &w.planner == p && w.below_floor)
            .count();
        println!(
            "{p:<18} {std:7.4}  {pred_flown:13.4}  {pred_map:11.4}  {:13.3}  {sd:6.4}  {j:10.3e}  {j_map:8.3e}  {min_clear:9.2}  {below}/{}",
            std / pred_map,
            flown.seeds.len()
        );
    }
    // The optimal planner per seed, flown and on its own map (sorted by flown std).
    let mut per: Vec<_> = flown
        .rows
        .iter()
        .zip(&on_map.rows)
        .filter(|(w, _)| w.planner == "optimal")
        .collect();
    per.sort_by(|a, b| a.0.std_mgal.total_cmp(&b.0.std_mgal));
    println!("optimal per seed (sorted): seed std_sim std_map jerk_flown min_clear");
    for (w, m) in per {
        println!(
            "  {:3} {:.4} {:.4} {:.3e} {:.2}",
            w.seed, w.std_mgal, m.std_mgal, w.inband_jerk, w.min_clearance_m
        );
    }
    Ok(())
}
