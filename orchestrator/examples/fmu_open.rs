//! Times opening every FMU of `target/fmus` (or `$DRAPE_FMU_DIR`): the unpack cache warm
//! (entries verified), cold (a fresh cache: extraction, hashing, manifest) and off (a
//! private extraction, removed after). Medians with min–max of `REPS` (default 21)
//! repetitions, cold/warm/off alternating. No assertion: a figure to read, as bench section 9.
//!
//! `cargo run --release -p drape --example fmu_open`

use drape::fmu::{Fmu, UnpackCache, UnzipLimits};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<(), String> {
    let dir = std::env::var_os("DRAPE_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmus"));
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(21);
    let mut fmus: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    fmus.sort();
    let open_all = |cache: &UnpackCache| -> Result<f64, String> {
        let t = Instant::now();
        for p in &fmus {
            Fmu::open_in(p, &UnzipLimits::default(), cache).map_err(|e| e.to_string())?;
        }
        Ok(t.elapsed().as_secs_f64() * 1e3)
    };
    let warm_dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let warm = UnpackCache::Dir(warm_dir.path().to_owned());
    open_all(&warm)?;
    let (mut w, mut c, mut o) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let fresh = tempfile::tempdir().map_err(|e| e.to_string())?;
        c.push(open_all(&UnpackCache::Dir(fresh.path().to_owned()))?);
        w.push(open_all(&warm)?);
        o.push(open_all(&UnpackCache::Off)?);
    }
    let show = |name: &str, v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        println!(
            "{name}: {:.2} ms (min {:.2}, max {:.2})",
            v[v.len() / 2],
            v[0],
            v[v.len() - 1]
        );
    };
    println!(
        "opening the {} FMUs of {}, {reps} reps:",
        fmus.len(),
        dir.display()
    );
    show("warm cache", &mut w);
    show("cold cache (extract, hash, manifest)", &mut c);
    show("cache off (private extraction)", &mut o);
    Ok(())
}
