//! What `drape run` leaves on disk when it is interrupted, killed, or cannot write: an earlier
//! result is never destroyed, a partial file says so by its name and ends with a true status
//! line, the message says exactly what the file holds, and no temporary directory is left.

mod common;

use common::{path_str as s, stderr};

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// `drape` with a private temporary directory, so leftovers can be counted, and the unpack
/// cache off, so that every FMU is extracted there (and must be removed).
fn drape_cmd(tmp: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_drape"));
    c.env("DRAPE_FMU_DIR", common::fmu_dir())
        .env("TMPDIR", tmp)
        .env("DRAPE_FMU_CACHE", "off");
    c
}

#[test]
fn the_unpack_cache_is_filled_once_and_a_run_leaves_nothing_in_tmpdir() {
    let tmp = tempfile::tempdir().unwrap();
    let work = tempfile::tempdir().unwrap();
    let cache = work.path().join("cache");
    let fmu = common::fmu("Vehicle");
    let run = |out: &str| {
        let o = drape_cmd(tmp.path())
            .env("DRAPE_FMU_CACHE", &cache)
            .args([
                "run",
                common::path_str(&fmu),
                "--stop-time",
                "1",
                "-q",
                "-o",
            ])
            .arg(work.path().join(out))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    };
    run("a.csv");
    let entries = |p: &Path| -> Vec<String> {
        std::fs::read_dir(p)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect()
    };
    let sha = drape::fmu::file_sha256(&fmu).unwrap();
    assert_eq!(entries(&cache), vec![sha.clone()]);
    let so = cache.join(&sha).join("binaries/linux64/Vehicle.so");
    let first = std::fs::metadata(&so).unwrap().modified().unwrap();
    run("b.csv");
    // Reused: one entry, its files not rewritten; nothing was ever written to TMPDIR.
    assert_eq!(entries(&cache), vec![sha]);
    assert_eq!(std::fs::metadata(&so).unwrap().modified().unwrap(), first);
    assert!(entries(tmp.path()).is_empty(), "{:?}", entries(tmp.path()));
    let a = std::fs::read_to_string(work.path().join("a.csv")).unwrap();
    let b = std::fs::read_to_string(work.path().join("b.csv")).unwrap();
    assert_eq!(a, b);
}

/// A Vehicle run long enough to be interrupted (1e6 steps).
fn long_run(tmp: &Path, out: &Path) -> Child {
    drape_cmd(tmp)
        .args(["run", s(&common::fmu("Vehicle")), "--stop-time", "100000"])
        .args(["-o", s(out), "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The staged (hidden, temporary) file beside `out`, once it holds `rows` lines.
fn wait_for_staged_rows(dir: &Path, rows: usize) -> PathBuf {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with('.') && name.ends_with(".tmp") {
                let n = std::fs::read_to_string(&p)
                    .unwrap_or_default()
                    .lines()
                    .count();
                if n >= rows {
                    return p;
                }
            }
        }
        assert!(
            Instant::now() < deadline,
            "the run never wrote {rows} lines"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn data_rows(text: &str) -> usize {
    text.lines().filter(|l| !l.starts_with('#')).count() - 1
}

fn kill(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

#[test]
fn sigint_sigterm_sighup_end_the_run_at_a_step_boundary_with_a_true_status_line() {
    for (sig, name) in [
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
    ] {
        let work = tempfile::tempdir().unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let out = work.path().join("v.csv");
        let child = long_run(tmp.path(), &out);
        wait_for_staged_rows(work.path(), 60);
        // The FMU is extracted into TMPDIR while the run goes on.
        assert!(std::fs::read_dir(tmp.path()).unwrap().count() > 0);
        kill(&child, sig);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{name}: {err}");
        assert!(!out.exists(), "{name}: no complete file claimed");
        let partial = work.path().join("v.csv.partial");
        let text = std::fs::read_to_string(&partial).unwrap();
        let last = text.lines().last().unwrap();
        let steps = data_rows(&text) - 1;
        assert!(
            last.starts_with(&format!("# status: failed after {steps} completed steps"))
                && last.contains(&format!("interrupted by {name}")),
            "{name}: {last}"
        );
        assert!(
            err.contains(&format!(
                "v.csv.partial holds {} rows (t0 and {steps} completed steps) and ends with \"# status: failed",
                steps + 1
            )),
            "{name}: {err}"
        );
        assert!(err.contains("v.csv was not created"), "{name}: {err}");
        // Nothing else left: no staged file, no extracted FMU directory.
        assert_eq!(std::fs::read_dir(work.path()).unwrap().count(), 1, "{name}");
        let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert!(left.is_empty(), "{name}: left in TMPDIR: {left:?}");
    }
}

#[test]
fn a_rerun_killed_hard_never_destroys_the_earlier_complete_result() {
    let work = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = work.path().join("v.csv");
    let o = drape_cmd(tmp.path())
        .args(["run", s(&common::fmu("Vehicle")), "--stop-time", "5"])
        .args(["-o", s(&out), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let earlier = std::fs::read(&out).unwrap();
    let mut child = long_run(tmp.path(), &out);
    wait_for_staged_rows(work.path(), 60);
    child.kill().unwrap(); // SIGKILL: nothing of drape runs after it
    child.wait().unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), earlier);
}

#[test]
fn a_full_disk_leaves_a_true_partial_and_a_message_saying_what_it_holds() {
    let work = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = work.path().join("v.csv");
    std::fs::write(&out, "earlier\n").unwrap();
    // A file size limit (in 512-byte blocks) just above the FMU's largest file acts like a
    // full disk for the output: writes past it fail with EFBIG (SIGXFSZ ignored).
    let so = common::fmu_dir().join("Vehicle/binaries/linux64/Vehicle.so");
    let blocks = std::fs::metadata(&so).unwrap().len() / 512 + 128;
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f {blocks}; trap '' XFSZ; exec {} run {} --stop-time 100000 -o {} -q",
            env!("CARGO_BIN_EXE_drape"),
            s(&common::fmu("Vehicle")),
            s(&out)
        ))
        .env("DRAPE_FMU_DIR", common::fmu_dir())
        .env("TMPDIR", tmp.path())
        .env("DRAPE_FMU_CACHE", "off")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "earlier\n");
    let text = std::fs::read_to_string(work.path().join("v.csv.partial")).unwrap();
    assert!(text.ends_with('\n'), "no half row at the end");
    let rows = data_rows(&text);
    let last = text.lines().last().unwrap();
    if last.starts_with("# status:") {
        assert!(
            last.starts_with(&format!(
                "# status: failed after {} completed steps",
                rows - 1
            )),
            "{last}"
        );
        assert!(err.contains(&format!("holds {rows} rows")), "{err}");
    } else {
        assert!(
            err.contains(&format!("holds {rows} rows")) && err.contains("NO status line"),
            "{err}"
        );
    }
    assert!(
        err.contains("v.csv is unchanged (still the earlier file)"),
        "{err}"
    );
    assert!(!err.contains("says how the run ended"), "{err}");
}

#[test]
fn unknown_columns_and_device_outputs_are_refused_before_the_run() {
    let work = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = work.path().join("v.csv");
    let fmu = common::fmu("Vehicle");
    let o = drape_cmd(tmp.path())
        .args(["run", s(&fmu), "--columns", "nope.x", "-o", s(&out), "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("unknown column \"nope.x\""),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_dir(work.path()).unwrap().count(), 0);
    let o = drape_cmd(tmp.path())
        .args(["run", s(&fmu), "-o", "/dev/full", "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("/dev/full: not a regular file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn default_output_names_stay_in_the_working_directory() {
    let fmu_bytes = std::fs::read(common::fmu("Vehicle")).unwrap();
    for (name, expected) in [
        ("../escaped", "_escaped_out.csv"),
        ("/x/absname", "_x_absname_out.csv"),
    ] {
        let ssd = format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="{name}"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="{name}">
    <ssd:Elements><ssd:Component name="vehicle" source="Vehicle.fmu"/></ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"#
        );
        let root = tempfile::tempdir().unwrap();
        let work = root.path().join("work");
        std::fs::create_dir(&work).unwrap();
        std::fs::write(work.join("Vehicle.fmu"), &fmu_bytes).unwrap();
        std::fs::write(work.join("sys.ssd"), ssd).unwrap();
        let o = drape_cmd(root.path())
            .current_dir(&work)
            .args(["run", "sys.ssd", "-q"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(work.join(expected).is_file(), "{name}");
        let outside: Vec<_> = std::fs::read_dir(root.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n != "work")
            .collect();
        assert!(outside.is_empty(), "{name}: written outside: {outside:?}");
        assert!(!Path::new("/x/absname_out.csv").exists());
    }
}

/// A one-Vehicle system file whose component is called `component`.
fn one_vehicle_ssd(dir: &Path, component: &str) -> PathBuf {
    std::fs::copy(common::fmu("Vehicle"), dir.join("Vehicle.fmu")).unwrap();
    let esc = component
        .replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('\n', "&#10;");
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="q"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="q">
    <ssd:Elements><ssd:Component name="{esc}" source="Vehicle.fmu"/></ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"#
    );
    let p = dir.join("q.ssd");
    std::fs::write(&p, ssd).unwrap();
    p
}

#[test]
fn commas_quotes_and_newlines_in_names_are_quoted_in_the_csv_header() {
    let work = tempfile::tempdir().unwrap();
    let name = "a,b \"c\"\nd";
    let ssd = one_vehicle_ssd(work.path(), name);
    let out = work.path().join("q.csv");
    let o = drape_cmd(work.path())
        .args(["run", s(&ssd), "-o", s(&out), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // The csv crate (drape reduce's reader) reads the header back field for field.
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(&out)
        .unwrap();
    let headers = rdr.headers().unwrap().clone();
    assert_eq!(headers.get(1), Some(format!("{name}.x").as_str()));
    for r in rdr.records() {
        assert_eq!(r.unwrap().len(), headers.len());
    }
}

/// A completed result CSV of the shipped system, made once.
fn completed_csv(dir: &Path) -> PathBuf {
    let csv = dir.join("run.csv");
    let system = drape::System::load(&common::auv_system(), &common::load_options()).unwrap();
    system
        .run_to_csv(&drape::RunConfig::default().stop_time(200.0), &csv)
        .unwrap();
    csv
}

/// `drape reduce` without response estimation: the 200 s runs here are too short for it, and
/// what these tests check (the status line, the file kind) does not depend on it.
fn reduce(csv: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drape"))
        .arg("reduce")
        .arg(csv)
        .args(["--response", "none"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn reduce_refuses_partial_or_unmarked_csvs_and_non_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = completed_csv(dir.path());
    let text = std::fs::read_to_string(&csv).unwrap();
    let o = reduce(&csv, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let body = text.trim_end().rsplit_once('\n').unwrap().0.to_string() + "\n";
    let unmarked = dir.path().join("unmarked.csv");
    std::fs::write(&unmarked, &body).unwrap();
    let failed = dir.path().join("failed.csv");
    std::fs::write(
        &failed,
        format!("{body}# status: failed after 600 completed steps: boom\n"),
    )
    .unwrap();
    let o = reduce(&unmarked, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no \"# status:\" line"),
        "{}",
        stderr(&o)
    );
    let o = reduce(&failed, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("the run did not complete") && stderr(&o).contains("--allow-partial"),
        "{}",
        stderr(&o)
    );
    assert!(reduce(&failed, &["--allow-partial"]).status.success());
    let zero = dir.path().join("zero.csv");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let o = reduce(&zero, &["--allow-partial"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

/// Waits until a survey's work directory (`drape-survey-*` in `tmp`) holds a world file,
/// i.e. a run has begun.
fn wait_for_a_survey_run(tmp: &Path) {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let begun = std::fs::read_dir(tmp).unwrap().any(|e| {
            let p = e.unwrap().path();
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("drape-survey-")
                && std::fs::read_dir(&p).is_ok_and(|mut d| d.next().is_some())
        });
        if begun {
            return;
        }
        assert!(Instant::now() < deadline, "no survey run ever began");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every file under `dir` (recursively).
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd {
            let p = e.unwrap().path();
            if p.is_dir() {
                out.extend(files_under(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// `drape survey` (or `study`) on long tracks (a run simulates for seconds), two threads.
fn long_survey(tmp: &Path, args: &[&str]) -> Child {
    drape_cmd(tmp)
        .args(args)
        .args(["--system", s(&common::auv_system())])
        .args(["--track-length", "40000", "-q"])
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn an_interrupted_survey_stops_its_runs_writes_nothing_and_leaves_no_temporary_directory() {
    for (sig, name) in [
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
    ] {
        let work = tempfile::tempdir().unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let results = work.path().join("results");
        let dumps = work.path().join("dumps");
        // 4 runs (2 seeds, estimator on/off) on 2 threads: 2 running, 2 waiting.
        let child = long_survey(
            tmp.path(),
            &[
                "survey",
                "--seeds",
                "2",
                "--sampling",
                "stencil_matched",
                "--planners",
                "smoothed",
                // No Pareto sweep: its optimal runs would change the counts below.
                "--pareto-lambdas",
                "",
                "-o",
                s(&results),
                "--dump-runs",
                s(&dumps),
            ],
        );
        wait_for_a_survey_run(tmp.path());
        std::thread::sleep(Duration::from_millis(300));
        kill(&child, sig);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{name}: {err}");
        assert!(
            err.contains(&format!("drape: survey interrupted by {name}: 0 of 4 runs completed, 2 stopped at a step boundary, 2 not started")),
            "{name}: {err}"
        );
        assert!(
            err.contains(&format!(
                "nothing was written to {} (no summary",
                results.join("magma_chamber").display()
            )),
            "{name}: {err}"
        );
        assert!(err.contains("holds the recordings of the 0 completed runs only"));
        // No summary, figure, dump or staged file: nothing at all.
        let written = files_under(work.path());
        assert!(written.is_empty(), "{name}: written: {written:?}");
        // The survey's work directory and every extracted FMU are gone.
        let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert!(left.is_empty(), "{name}: left in TMPDIR: {left:?}");
    }
}

#[test]
fn an_interrupted_study_writes_nothing_and_leaves_no_temporary_directory() {
    let work = tempfile::tempdir().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let results = work.path().join("results");
    let child = long_survey(
        tmp.path(),
        &[
            "study",
            "--seeds",
            "1",
            "--sweeps",
            "roughness",
            "--max-values",
            "2",
            "-o",
            s(&results),
        ],
    );
    wait_for_a_survey_run(tmp.path());
    std::thread::sleep(Duration::from_millis(300));
    kill(&child, libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("drape: study interrupted by SIGTERM: 0 of")
            && err.contains("stopped at a step boundary"),
        "{err}"
    );
    assert!(err.contains("nothing was written to"), "{err}");
    let written = files_under(work.path());
    assert!(written.is_empty(), "written: {written:?}");
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert!(left.is_empty(), "left in TMPDIR: {left:?}");
}

#[test]
fn the_library_run_to_csv_is_staged_like_the_cli() {
    let system = drape::System::load(&common::fmu("Vehicle"), &common::load_options()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.csv");
    let ok = drape::RunConfig::default().stop_time(1.0);
    system.run_to_csv(&ok, &out).unwrap();
    let earlier = std::fs::read(&out).unwrap();
    assert!(String::from_utf8_lossy(&earlier)
        .lines()
        .last()
        .unwrap()
        .starts_with("# status: completed"));

    // A failed re-run to the same path: the earlier file is untouched, the steps are kept as
    // `.partial` with a true status line, and the error says what that file holds.
    let k = 5;
    let failing = drape::RunConfig::default()
        .set("Vehicle.fault_injection", &format!("error@{k}"))
        .stop_time(1.0);
    let err = system.run_to_csv(&failing, &out).unwrap_err();
    assert!(err.is_mid_run(), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), earlier);
    let partial = dir.path().join("v.csv.partial");
    let text = std::fs::read_to_string(&partial).unwrap();
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with(&format!("# status: failed after {k} completed steps")),
        "{last}"
    );
    assert_eq!(data_rows(&text), k + 1);
    let msg = err.to_string();
    assert!(
        msg.contains(&format!(
            "v.csv.partial holds {} rows (t0 and {k} completed steps) and ends with \"# status: failed",
            k + 1
        )),
        "{msg}"
    );
    match &err {
        drape::Error::Partial { partial: p, .. } => {
            assert_eq!(p.path.as_deref(), Some(partial.as_path()));
            assert_eq!(p.rows, k as u64 + 1);
        }
        e => panic!("not Error::Partial: {e:?}"),
    }

    // Bad input is refused before any file exists; a device is never written.
    std::fs::remove_file(&partial).unwrap();
    let bad = drape::RunConfig::default()
        .stop_time(1.0)
        .columns(vec!["Vehicle.nope".into()]);
    assert!(system.run_to_csv(&bad, &out).is_err());
    assert!(system
        .run_to_csv(&ok, Path::new("/dev/full"))
        .unwrap_err()
        .to_string()
        .contains("not a regular file"));
    // Success replaces the file whole; no staged file is left beside it.
    system.run_to_csv(&ok.clone().stop_time(2.0), &out).unwrap();
    assert_ne!(std::fs::read(&out).unwrap(), earlier);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("v.csv")]);
}
