//! Section 9: what `drape run` adds for its CSV (the same run to a CSV file against in
//! memory, every output column, side by side), and the packaged FMUs' sizes and load time.

use crate::common::{fmt, pair, process_cpu_s, root, spread, Report};
use drape::fmu::{Fmu, UnpackCache, UnzipLimits};
use drape::observer::{CsvObserver, MemoryObserver};
use drape::{LoadOptions, RunConfig, System};
use std::path::PathBuf;
use std::time::Instant;

pub fn csv_and_packages(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    csv_output(rep, reps, stop)?;
    packages(rep, reps)
}

fn csv_output(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    let ssd = root().join("systems/auv_survey.ssd");
    let system = System::load(&ssd, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let cfg = RunConfig::default().stop_time(stop);
    let ticks = (stop / 0.1).round();
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join("run.csv");
    let header = system.header(&cfg).map_err(|e| e.to_string())?;
    let mut columns = 0;
    // Wall time from `pair`, and the process's CPU time (all threads: the CSV writer's too).
    let (mut ca, mut cb) = (Vec::new(), Vec::new());
    let (ta, tb) = pair(
        reps,
        || {
            let c = process_cpu_s();
            if let Ok(f) = std::fs::File::create(&path) {
                let mut csv = CsvObserver::from_writer(&path, Box::new(f), header.clone());
                let _ = system.run(&cfg, &mut [&mut csv]);
            }
            ca.push(process_cpu_s() - c);
        },
        || {
            let c = process_cpu_s();
            let mut mem = MemoryObserver::new();
            let _ = system.run(&cfg, &mut [&mut mem]);
            columns = mem.into_recording().names.len();
            cb.push(process_cpu_s() - c);
        },
    );
    // `pair` runs each once more first (a warm-up): its CPU times are left out.
    let (ca, cb) = (&ca[1..], &cb[1..]);
    let extra: Vec<f64> = ta.iter().zip(&tb).map(|(a, b)| (a - b) / ticks).collect();
    let extra_cpu: Vec<f64> = ca.iter().zip(cb).map(|(a, b)| (a - b) / ticks).collect();
    let (sa, sb, se, sc) = (spread(&ta), spread(&tb), spread(&extra), spread(&extra_cpu));
    rep.section("9. Result CSV, packaged FMUs");
    rep.line(&format!(
        "`systems/auv_survey.ssd`, {stop} s = {ticks} steps, every one of the {columns} columns, {reps} pairs side by side: to a CSV file (`CsvObserver`, what `drape run` writes: the master's thread copies each row into a batch, the observer's writer thread formats and writes) {}, in memory {}. \
         **CSV output: {:.0} ns per step** of wall time (min {:.0}, max {:.0}); target ≤ 1 µs. \
         The CPU time it adds, both threads together: {:.0} ns per step (min {:.0}, max {:.0}).",
        fmt(sa, "ms", 1e3),
        fmt(sb, "ms", 1e3),
        se.median * 1e9,
        se.min * 1e9,
        se.max * 1e9,
        sc.median * 1e9,
        sc.min * 1e9,
        sc.max * 1e9
    ));
    rep.put("csv_output_per_step_s", se);
    rep.put("csv_output_cpu_per_step_s", sc);
    Ok(())
}

/// The packaged FMUs in target/fmus, sorted.
fn fmu_packages() -> Result<Vec<PathBuf>, String> {
    let fmus = root().join("target/fmus");
    let mut packages: Vec<PathBuf> = std::fs::read_dir(&fmus)
        .map_err(|e| format!("{}: {e}", fmus.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    packages.sort();
    Ok(packages)
}

/// Side by side: the unpack cache warm (a fresh cache directory, filled by a first open)
/// and off (every open unzips into its own temporary directory). Seconds to open all
/// `packages`: (warm, off), one per rep.
fn open_times(packages: &[PathBuf], reps: usize) -> Result<(Vec<f64>, Vec<f64>), String> {
    let cache_dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let warm = UnpackCache::Dir(cache_dir.path().to_owned());
    let open_all = |cache: &UnpackCache| -> Result<(), String> {
        for p in packages {
            Fmu::open_in(p, &UnzipLimits::default(), cache).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    open_all(&warm)?;
    let (mut loads, mut cold) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let t = Instant::now();
        open_all(&warm)?;
        loads.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        open_all(&UnpackCache::Off)?;
        cold.push(t.elapsed().as_secs_f64());
    }
    Ok((loads, cold))
}

fn packages(rep: &mut Report, reps: usize) -> Result<(), String> {
    let packages = fmu_packages()?;
    let (loads, cold) = open_times(&packages, reps.max(3))?;
    let sc = spread(&cold);
    let sl = spread(&loads);
    rep.line("");
    rep.line("| FMU | packaged size |");
    rep.line("|---|---|");
    let mut largest: u64 = 0;
    for p in &packages {
        let bytes = std::fs::metadata(p).map_err(|e| e.to_string())?.len();
        largest = largest.max(bytes);
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        rep.line(&format!("| {name} | {:.0} kB |", bytes as f64 / 1e3));
    }
    rep.line(&format!(
        "\nLargest {:.0} kB; target ≤ 1 MB each. **Opening all {} (hash, model description, checks) from the warm unpack cache: {:.1} ms** (min {:.1}, max {:.1}, {} reps); target ≤ 5 ms. With the cache off (unzip into a temporary directory, removed after): {:.1} ms (min {:.1}, max {:.1}), {:.1}× the warm open.",
        largest as f64 / 1e3,
        packages.len(),
        sl.median * 1e3,
        sl.min * 1e3,
        sl.max * 1e3,
        loads.len(),
        sc.median * 1e3,
        sc.min * 1e3,
        sc.max * 1e3,
        sc.median / sl.median
    ));
    rep.put("fmu_open_all_s", sl);
    rep.put("fmu_open_all_cache_off_s", sc);
    rep.put_value("fmu_largest_bytes", serde_json::json!(largest));
    Ok(())
}
