//! Section 5: peak memory of long surveys streaming to CSV.

use crate::common::{drape_bin, root, Report};
use std::process::Command;
use std::time::Instant;

/// Peak RSS (kB) of a child process, from wait4's rusage, and its wall time.
fn peak_rss_kb(cmd: &mut Command) -> Result<(i64, f64), String> {
    let t = Instant::now();
    let child = cmd.spawn().map_err(|e| format!("{cmd:?}: {e}"))?;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: plain wait4 on our own child; rusage is a POD out-parameter.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    if r != pid {
        return Err("wait4 failed".into());
    }
    if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        return Err(format!("{cmd:?} failed with status {status}"));
    }
    std::mem::forget(child);
    Ok((ru.ru_maxrss, t.elapsed().as_secs_f64()))
}

pub fn memory(rep: &mut Report, hours: &[f64]) -> Result<(), String> {
    let drape = drape_bin()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    rep.section("5. Peak memory of long surveys streaming to CSV");
    rep.line("`drape run systems/auv_survey.ssd` with the seafloor extended to cover the track, every output streamed to CSV; peak RSS from wait4(2).\n");
    rep.line("| duration | steps | peak RSS | CSV size | wall |");
    rep.line("|---|---|---|---|---|");
    let mut rss = Vec::new();
    for &hr in hours {
        let stop = hr * 3600.0;
        let out = dir.path().join(format!("run{hr}.csv"));
        let (kb, wall) = peak_rss_kb(
            Command::new(&drape)
                .arg("run")
                .arg(root().join("systems/auv_survey.ssd"))
                .args(["--stop-time", &format!("{stop}"), "--quiet", "-o"])
                .arg(&out)
                .args([
                    "--set",
                    &format!("sensors.seafloor_x_max={}", stop + 2000.0),
                ]),
        )?;
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        let _ = std::fs::remove_file(&out);
        rep.line(&format!(
            "| {hr} h | {} | {:.1} MB | {:.0} MB | {wall:.1} s |",
            (stop / 0.1) as u64,
            kb as f64 / 1024.0,
            size as f64 / 1e6
        ));
        rss.push((hr, kb));
    }
    if let (Some(a), Some(b)) = (rss.first(), rss.last()) {
        rep.line(&format!(
            "\nGrowth from {} h to {} h: {:+.1} MB; target: under 100 MB and not growing with duration.",
            a.0,
            b.0,
            (b.1 - a.1) as f64 / 1024.0
        ));
        rep.put_value(
            "peak_rss_mb",
            serde_json::json!(rss
                .iter()
                .map(|(h, kb)| serde_json::json!({"hours": h, "mb": *kb as f64 / 1024.0}))
                .collect::<Vec<_>>()),
        );
    }
    Ok(())
}
