//! Coverage study of the response estimate's interval (docs/post-processing.md, "Gravimeter
//! response", "How good the interval is"): the shipped system is run once per seed exactly as
//! `drape run` does and each CSV is reduced exactly as `drape reduce --response MODEL` does;
//! then, per model, the scatter and bias of the estimate against the true value, and the
//! coverage and mean width of the reported interval.
//!
//! ```text
//! DRAPE_FMU_DIR=$PWD/target/fmus cargo run --release -p drape-survey \
//!     --example response_interval_study -- --seeds 1-100 --stop 1500 \
//!     --set planner.mode=constant_altitude --responses delay,lag,fir:5 --true-delay 0.05
//! ```
//!
//! Options: `--system PATH` (default systems/auv_survey.ssd), `--seeds A-B`, `--stop S`,
//! `--set C.V=X` (repeatable), `--responses LIST`, `--true-delay S` (the delay the
//! gravimeter applies: T/2 for the default `interval_mean`), `--true-tau S` (the lag's time
//! constant, for `lag`), `--jobs N` (default 2), `--keep DIR` (keep the CSVs there),
//! `--per-seed` (one line per seed and model).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use drape_engine::{LoadOptions, RunConfig, System};
use drape_survey::reduce::{self, cli::ReduceArgs, ParamEstimate};
use rayon::prelude::*;

struct Args {
    system: PathBuf,
    seeds: std::ops::RangeInclusive<u64>,
    stop: f64,
    sets: Vec<(String, String)>,
    responses: Vec<String>,
    true_delay: f64,
    true_tau: Option<f64>,
    jobs: usize,
    keep: Option<PathBuf>,
    per_seed: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        system: PathBuf::from("systems/auv_survey.ssd"),
        seeds: 1..=50,
        stop: 1500.0,
        sets: Vec::new(),
        responses: vec!["delay".into()],
        true_delay: 0.05,
        true_tau: None,
        jobs: 2,
        keep: None,
        per_seed: false,
    };
    let mut it = std::env::args().skip(1);
    let num = |name: &str, v: Option<String>| -> Result<f64, String> {
        let v = v.ok_or(format!("{name} needs a value"))?;
        v.parse().map_err(|_| format!("{name}: not a number: {v}"))
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--system" => a.system = it.next().ok_or("--system needs a path")?.into(),
            "--seeds" => {
                let v = it.next().ok_or("--seeds needs A-B")?;
                let (lo, hi) = v.split_once('-').unwrap_or((&v, &v));
                let p = |s: &str| s.parse::<u64>().map_err(|_| format!("--seeds: {v}"));
                a.seeds = p(lo)?..=p(hi)?;
            }
            "--stop" => a.stop = num("--stop", it.next())?,
            "--set" => {
                let v = it.next().ok_or("--set needs C.V=X")?;
                a.sets
                    .push(RunConfig::parse_set(&v).map_err(|e| format!("--set {v}: {e}"))?);
            }
            "--responses" => {
                let v = it.next().ok_or("--responses needs a list")?;
                a.responses = v.split(',').map(str::to_string).collect();
            }
            "--true-delay" => a.true_delay = num("--true-delay", it.next())?,
            "--true-tau" => a.true_tau = Some(num("--true-tau", it.next())?),
            "--jobs" => a.jobs = num("--jobs", it.next())?.max(1.0) as usize,
            "--keep" => a.keep = Some(it.next().ok_or("--keep needs a directory")?.into()),
            "--per-seed" => a.per_seed = true,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(a)
}

/// One model's estimate on one seed: (delay, time constant, warned?), and the same model's
/// estimate on the run's noise-free kinematics (delay, time constant).
type Found = (
    Option<ParamEstimate>,
    Option<ParamEstimate>,
    bool,
    Option<f64>,
    Option<f64>,
);

fn reduce_args(csv: &Path, response: &str) -> ReduceArgs {
    ReduceArgs {
        csv: csv.to_path_buf(),
        stencil: 3,
        lever: None,
        free_water_gradient: None,
        reference_depth: None,
        speed: None,
        response: response.to_string(),
        response_whole_window: false,
        resolution: 10.0,
        output: None,
        allow_partial: false,
    }
}

fn one_seed(system: &System, a: &Args, dir: &Path, seed: u64) -> Result<Vec<Found>, String> {
    let mut config = RunConfig::default().stop_time(a.stop);
    for (k, v) in &a.sets {
        config = config.set(k, v);
    }
    config = config.set("sensors.seed", &seed.to_string());
    let csv = dir.join(format!("seed{seed}.csv"));
    system
        .run_to_csv(&config, &csv)
        .map_err(|e| format!("seed {seed}: {e}"))?;
    let mut out = Vec::new();
    for m in &a.responses {
        let opt = drape_survey::reduce::cli::reduce_options(&reduce_args(&csv, m))?;
        let r = reduce::reduce_csv(&csv, &opt).map_err(|e| format!("seed {seed}, {m}: {e}"))?;
        let est = r.response.ok_or(format!("seed {seed}, {m}: no estimate"))?;
        // The target of the estimate on this seed's motion: the same reduction of the
        // noise-free channels (the gravimeter's kinematic reading through its kernel, the
        // true depth and pitch, no free water, no anomaly), so what is left between the
        // estimate and it is what the sensors' noise did.
        let mut clean = opt.clone();
        clean.columns.gravimeter = "sensors.gravimeter_viga".into();
        clean.columns.depth = "vehicle.z".into();
        clean.columns.pitch = "vehicle.theta".into();
        clean.columns.pitch_rate = "vehicle.theta_dot".into();
        clean.free_water = reduce::FreeWater::OFF;
        let target = reduce::reduce_csv(&csv, &clean)
            .map_err(|e| format!("seed {seed}, {m}, noise-free: {e}"))?
            .response
            .ok_or(format!("seed {seed}, {m}: no noise-free estimate"))?;
        if a.per_seed {
            eprintln!(
                "seed {seed} {m}: band power after the fit {:.4e}, noise-free {:.4e}",
                est.criterion_fitted, target.criterion_fitted
            );
        }
        out.push((
            est.delay,
            est.time_constant,
            !est.warnings.is_empty(),
            target.delay.map(|p| p.value),
            target.time_constant.map(|p| p.value),
        ));
    }
    if a.keep.is_none() {
        std::fs::remove_file(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    }
    Ok(out)
}

/// Mean, sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, v.sqrt())
}

/// `targets`: each seed's noise-free estimate (the same length as `est`).
fn summarise(name: &str, truth: f64, est: &[&ParamEstimate], targets: &[f64], warned: usize) {
    let values: Vec<f64> = est.iter().map(|p| p.value).collect();
    let (m, sd) = mean_sd(&values);
    let hw: Vec<f64> = est.iter().map(|p| p.half_width()).collect();
    let (mhw, _) = mean_sd(&hw);
    let covered = est.iter().filter(|p| p.contains(truth)).count();
    // z-scores against the truth with each seed's own half width (as a 95 % t/normal half width)
    let within_sd = values
        .iter()
        .filter(|v| (*v - m).abs() <= 1.96 * sd)
        .count();
    let (lo, hi) = hw
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    println!(
        "{name}: N {n}, mean {:.4} ms, sd {:.4} ms, bias {:+.4} ms (± {:.4} s.e.), \
         rmse {:.4} ms; interval: coverage of the truth {covered}/{n} = {:.1} %, \
         half width mean {:.4} ms (min {:.4}, max {:.4}), mean half width / (1.96 sd) = {:.2}; \
         {within_sd}/{n} within 1.96 sd of the mean; warned {warned}/{n}",
        m * 1e3,
        sd * 1e3,
        (m - truth) * 1e3,
        sd / (values.len() as f64).sqrt() * 1e3,
        (values.iter().map(|v| (v - truth).powi(2)).sum::<f64>() / values.len() as f64).sqrt()
            * 1e3,
        100.0 * covered as f64 / est.len() as f64,
        mhw * 1e3,
        lo * 1e3,
        hi * 1e3,
        mhw / (1.96 * sd),
        n = est.len(),
    );
    let err: Vec<f64> = est.iter().zip(targets).map(|(p, t)| p.value - t).collect();
    let (me, se) = mean_sd(&err);
    let (mt, st) = mean_sd(targets);
    let hit = est
        .iter()
        .zip(targets)
        .filter(|(p, t)| p.contains(**t))
        .count();
    let z: Vec<f64> = est
        .iter()
        .zip(targets)
        .map(|(p, t)| (p.value - t) / (p.half_width() / 1.96))
        .collect();
    let (_, zsd) = mean_sd(&z);
    let pop = est.iter().filter(|p| p.contains(mt)).count();
    println!(
        "  against each seed's noise-free estimate (mean {:.4} ms, sd {:.4} ms over seeds): \
         error mean {:+.4} ms, sd {:.4} ms; coverage {hit}/{n} = {:.1} %; \
         mean half width / (1.96 sd of the error) = {:.2}; sd of error/(half width/1.96) = {:.2}; \
         coverage of the mean noise-free estimate {pop}/{n} = {:.1} %",
        mt * 1e3,
        st * 1e3,
        me * 1e3,
        se * 1e3,
        100.0 * hit as f64 / est.len() as f64,
        mhw / (1.96 * se),
        zsd,
        100.0 * pop as f64 / est.len() as f64,
        n = est.len(),
    );
}

/// Every seed of `a` on `pool`, in seed order; the failed ones are named on stderr (the first
/// three) and left out.
fn run_seeds(
    system: &System,
    a: &Args,
    dir: &Path,
    pool: &rayon::ThreadPool,
) -> Vec<(u64, Vec<Found>)> {
    let seeds: Vec<u64> = a.seeds.clone().collect();
    let failures = Mutex::new(Vec::new());
    let results: Vec<(u64, Vec<Found>)> = pool.install(|| {
        seeds
            .par_iter()
            .filter_map(|&s| match one_seed(system, a, dir, s) {
                Ok(f) => Some((s, f)),
                Err(e) => {
                    failures.lock().unwrap_or_else(|p| p.into_inner()).push(e);
                    None
                }
            })
            .collect()
    });
    let failures = failures.into_inner().unwrap_or_else(|p| p.into_inner());
    for e in failures.iter().take(3) {
        eprintln!("failed: {e}");
    }
    if failures.len() > 3 {
        eprintln!("… and {} more failed runs", failures.len() - 3);
    }
    results
}

/// One line per seed of model `m` (the `i`-th): its estimates with intervals, and the
/// noise-free ones.
fn print_per_seed(m: &str, i: usize, results: &[(u64, Vec<Found>)]) {
    let p = |p: &Option<ParamEstimate>| {
        p.as_ref().map_or(String::new(), |p| {
            format!(
                " {:.4} [{:.4}, {:.4}]",
                p.value * 1e3,
                p.low * 1e3,
                p.high * 1e3,
            )
        })
    };
    let ms = |v: &Option<f64>| v.map_or(String::new(), |v| format!("{:.4}", v * 1e3));
    for (s, f) in results {
        let (d, t, w, dt, tt) = &f[i];
        println!(
            "seed {s} {m}: delay{}{}{}; noise-free {} {}",
            p(d),
            t.as_ref().map_or(String::new(), |_| format!(", τ{}", p(t))),
            if *w { " (warned)" } else { "" },
            ms(dt),
            ms(tt),
        );
    }
}

/// The summaries of model `m` (the `i`-th): its delay and, given a true time constant, its
/// time constant.
fn summarise_model(a: &Args, m: &str, i: usize, results: &[(u64, Vec<Found>)]) {
    let warned = results.iter().filter(|(_, f)| f[i].2).count();
    let pick = |p: fn(&Found) -> (Option<&ParamEstimate>, Option<f64>)| {
        let (e, t): (Vec<&ParamEstimate>, Vec<f64>) = results
            .iter()
            .filter_map(|(_, f)| match p(&f[i]) {
                (Some(e), Some(t)) => Some((e, t)),
                _ => None,
            })
            .unzip();
        (e, t)
    };
    let (delays, targets) = pick(|f| (f.0.as_ref(), f.3));
    summarise(
        &format!("{m} delay"),
        a.true_delay,
        &delays,
        &targets,
        warned,
    );
    if let Some(tau) = a.true_tau {
        let (taus, targets) = pick(|f| (f.1.as_ref(), f.4));
        if !taus.is_empty() {
            summarise(&format!("{m} time constant"), tau, &taus, &targets, warned);
        }
    }
}

fn main() -> Result<(), String> {
    let a = parse_args()?;
    let system = System::load(&a.system, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let tmp = tempfile::tempdir().map_err(|e| e.to_string())?;
    let dir = a.keep.clone().unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs)
        .build()
        .map_err(|e| e.to_string())?;
    let results = run_seeds(&system, &a, &dir, &pool);
    if results.is_empty() {
        return Err("no run completed".into());
    }
    println!(
        "{} seeds ({}–{}) of {}, stop {} s, {:?}; true delay {} ms{}",
        results.len(),
        a.seeds.start(),
        a.seeds.end(),
        a.system.display(),
        a.stop,
        a.sets,
        a.true_delay * 1e3,
        a.true_tau
            .map_or(String::new(), |t| format!(", true time constant {t} s"))
    );
    for (i, m) in a.responses.iter().enumerate() {
        if a.per_seed {
            print_per_seed(m, i, &results);
        }
        summarise_model(&a, m, i, &results);
    }
    Ok(())
}
