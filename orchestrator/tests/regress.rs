//! `drape regress` end to end through the binary: a passing, a failing and a crashing case
//! (the kit's fault injection) in the console, the JUnit XML and the exit code; `--update`;
//! a changed FMU binary; bad input. Then the hostile cases: relative paths from another
//! working directory and stale outputs, baselines `--update` must not write, FIFOs and
//! devices, signals, and `drape compare` on incomplete or ambiguous files.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use quick_xml::events::Event;

fn drape(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .current_dir(dir)
        .env("DRAPE_FMU_DIR", common::fmu_dir())
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The console line of a case: `<status> <name> …`.
fn status_of(out: &str, case: &str) -> String {
    out.lines()
        .find(|l| l.split_whitespace().nth(1) == Some(case))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no line for {case} in\n{out}"))
        .to_string()
}

/// A suite over a private copy of the Vehicle FMU (so it can be changed).
fn suite(dir: &Path, broken_alpha: &str, crash: &str) -> String {
    std::fs::copy(common::fmu("Vehicle"), dir.join("Vehicle.fmu")).ok();
    format!(
        r#"
name = "demo"
[defaults]
stop_time = 20.0
step = 0.1
rtol = 1e-9
[[case]]
name = "good"
fmu = "Vehicle.fmu"
set = ["Vehicle.tau=0.05"]
columns = ["Vehicle.z", "Vehicle.z_dot", "Vehicle.theta"]
baseline = "baselines/good.csv"
[[case]]
name = "broken"
fmu = "Vehicle.fmu"
set = ["Vehicle.tau=0.05", "Vehicle.alpha={broken_alpha}"]
columns = ["Vehicle.z", "Vehicle.z_dot", "Vehicle.theta"]
baseline = "baselines/broken.csv"
[[case]]
name = "crash"
fmu = "Vehicle.fmu"
set = ["Vehicle.tau=0.05", "Vehicle.fault_injection={crash}"]
columns = ["Vehicle.z", "Vehicle.z_dot", "Vehicle.theta"]
baseline = "baselines/crash.csv"
"#
    )
}

/// Attributes as (key, value).
type Attrs = Vec<(String, String)>;

/// The `<testsuite>`'s attributes, and per `<testcase>` its name and child element names.
fn junit(path: &Path) -> (Attrs, Vec<(String, Vec<String>)>) {
    let xml = std::fs::read_to_string(path).unwrap();
    let mut r = quick_xml::Reader::from_str(&xml);
    let mut suite_attrs = Vec::new();
    let mut cases: Vec<(String, Vec<String>)> = Vec::new();
    let mut depth_case = false;
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let attrs: Attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (
                            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                            a.unescape_value().unwrap().into_owned(),
                        )
                    })
                    .collect();
                match name.as_str() {
                    "testsuite" => suite_attrs = attrs,
                    "testcase" => {
                        let n = attrs.iter().find(|(k, _)| k == "name").unwrap().1.clone();
                        cases.push((n, Vec::new()));
                        depth_case = true;
                    }
                    other if depth_case => cases.last_mut().unwrap().1.push(other.to_string()),
                    _ => {}
                }
            }
            Event::End(e) if e.name().as_ref() == b"testcase" => depth_case = false,
            Event::Eof => break,
            _ => {}
        }
    }
    (suite_attrs, cases)
}

fn attr<'a>(a: &'a [(String, String)], k: &str) -> &'a str {
    &a.iter().find(|(x, _)| x == k).unwrap().1
}

#[test]
fn pass_fail_crash_then_update() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Bless both baselines with the right alpha.
    std::fs::write(d.join("suite.toml"), suite(d, "-0.6118", "")).unwrap();
    let o = drape(d, &["regress", "suite.toml", "--update", "--filter", "*o*"]);
    assert!(o.status.success(), "{}", text(&o));
    let base = std::fs::read_to_string(d.join("baselines/broken.csv")).unwrap();
    // The Vehicle's GUID as its committed model description declares it (it changes with the table).
    let xml = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescriptions/Vehicle.xml"),
    )
    .unwrap();
    let guid = xml
        .split("guid=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let want_guid = format!("guid={guid}");
    for want in [
        "# baseline_case: broken",
        "# baseline_git_commit: ",
        "# baseline_made_by: drape ",
        "# drape_version: ",
        want_guid.as_str(),
        "sha256=",
        "# parameter Vehicle.alpha: -0.6118 [--set]",
    ] {
        assert!(base.contains(want), "{want:?} not in\n{base}");
    }

    // Now break alpha in one case and inject a fault in another.
    std::fs::write(d.join("suite.toml"), suite(d, "-0.5", "error@5")).unwrap();
    let o = drape(
        d,
        &[
            "regress",
            "suite.toml",
            "--junit",
            "junit.xml",
            "--report",
            "rep",
            "-j",
            "2",
        ],
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert_eq!(status_of(&out, "good"), "pass", "{out}");
    assert_eq!(status_of(&out, "broken"), "FAIL", "{out}");
    assert_eq!(status_of(&out, "crash"), "ERROR", "{out}");
    assert!(out.contains("fault_injection"), "{out}");
    assert!(out.contains("Vehicle.z_dot"), "{out}");
    assert!(
        out.contains("demo: 3 cases: 1 passed, 1 failed, 1 errors, 0 changed FMU"),
        "{out}"
    );
    let (sa, cases) = junit(&d.join("junit.xml"));
    assert_eq!(
        (
            attr(&sa, "tests"),
            attr(&sa, "failures"),
            attr(&sa, "errors")
        ),
        ("3", "1", "1")
    );
    let find = |n: &str| cases.iter().find(|c| c.0 == n).unwrap().1.clone();
    assert_eq!(find("good"), ["system-out"]);
    assert_eq!(find("broken"), ["failure", "system-out"]);
    assert_eq!(find("crash"), ["error", "system-out"]);
    // The report and the failing plots.
    let md = std::fs::read_to_string(d.join("rep/report.md")).unwrap();
    assert!(md.contains("| broken | FAIL |"), "{md}");
    assert!(d.join("rep/report.html").is_file());
    let png = d.join("rep/plots/broken/Vehicle.z_dot.png");
    assert!(
        png.is_file() && md.contains("plots/broken/Vehicle.z_dot.png"),
        "{md}"
    );

    // --update re-blesses the failing case (not the crashing one), then the rest passes.
    let o = drape(d, &["regress", "suite.toml", "--update"]);
    let out = text(&o);
    assert_eq!(status_of(&out, "broken"), "updated", "{out}");
    assert_eq!(status_of(&out, "crash"), "ERROR", "{out}");
    let base = std::fs::read_to_string(d.join("baselines/broken.csv")).unwrap();
    assert!(base.contains("# parameter Vehicle.alpha: -0.5 [--set]"));
    let o = drape(d, &["regress", "suite.toml", "--filter", "*o*"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_changed_fmu_binary_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("suite.toml"), suite(d, "-0.6118", "")).unwrap();
    let o = drape(
        d,
        &["regress", "suite.toml", "--update", "--filter", "good"],
    );
    assert!(o.status.success(), "{}", text(&o));
    // Same GUID, same model, another binary: add a file to the archive.
    {
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(d.join("Vehicle.fmu"))
            .unwrap();
        let mut z = zip::ZipWriter::new_append(f).unwrap();
        z.start_file(
            "documentation/extra.txt",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        std::io::Write::write_all(&mut z, b"rebuilt").unwrap();
        z.finish().unwrap();
    }
    let o = drape(
        d,
        &[
            "regress",
            "suite.toml",
            "--filter",
            "good",
            "--junit",
            "j.xml",
        ],
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert_eq!(status_of(&out, "good"), "CHANGED-FMU", "{out}");
    assert!(
        out.contains("component Vehicle: FMU SHA-256") && out.contains("values: within tolerance"),
        "{out}"
    );
    let (sa, cases) = junit(&d.join("j.xml"));
    assert_eq!(attr(&sa, "failures"), "1");
    assert_eq!(cases[0].1, ["failure", "system-out"]);

    // binary_change = "warn": compared on values, the change reported.
    let warn = std::fs::read_to_string(d.join("suite.toml"))
        .unwrap()
        .replace("rtol = 1e-9", "rtol = 1e-9\nbinary_change = \"warn\"");
    std::fs::write(d.join("warn.toml"), warn).unwrap();
    let o = drape(d, &["regress", "warn.toml", "--filter", "good"]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert!(
        out.contains("other FMU binaries") && out.contains("SHA-256"),
        "{out}"
    );

    // --update re-blesses with the new hash.
    let o = drape(
        d,
        &["regress", "suite.toml", "--update", "--filter", "good"],
    );
    assert_eq!(status_of(&text(&o), "good"), "updated");
    let o = drape(d, &["regress", "suite.toml", "--filter", "good"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn bad_input_names_the_case_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = suite(d, "-0.6118", "");
    // Missing baseline: the case errors, naming the field; the suite still runs the others.
    std::fs::write(d.join("suite.toml"), &good).unwrap();
    let o = drape(d, &["regress", "suite.toml", "--filter", "good"]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        status_of(&out, "good") == "ERROR"
            && out.contains("field `baseline`")
            && out.contains("good.csv")
            && out.contains("--update"),
        "{out}"
    );
    // Mismatched columns: the baseline lacks a column the case now records.
    assert!(drape(
        d,
        &["regress", "suite.toml", "--update", "--filter", "good"]
    )
    .status
    .success());
    let more = good.replacen(
        "columns = [\"Vehicle.z\", \"Vehicle.z_dot\", \"Vehicle.theta\"]",
        "columns = [\"Vehicle.z\", \"Vehicle.x\"]",
        1,
    );
    std::fs::write(d.join("cols.toml"), more).unwrap();
    let o = drape(d, &["regress", "cols.toml", "--filter", "good"]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("good") && out.contains("\"Vehicle.x\"") && out.contains("good.csv"),
        "{out}"
    );
    // A malformed suite stops before any run, exit 2.
    for (bad, want) in [
        (
            good.replace("jacobi", "x")
                .replace("step = 0.1", "step = 0.1\nsteps = 3"),
            "`steps`",
        ),
        (
            good.replacen("stop_time = 20.0", "stop_time = \"20\"", 1),
            "`stop_time`",
        ),
        (
            good.replace("name = \"crash\"", "name = \"good\""),
            "duplicate",
        ),
    ] {
        std::fs::write(d.join("bad.toml"), bad).unwrap();
        let o = drape(d, &["regress", "bad.toml"]);
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{out}");
        assert!(
            out.contains("bad.toml") && out.contains(want),
            "{want}: {out}"
        );
    }
    // An unknown --set variable is a bad case (the worker's message).
    let unk = good.replacen("Vehicle.tau=0.05", "Vehicle.nope=1", 1);
    std::fs::write(d.join("unk.toml"), unk).unwrap();
    let o = drape(d, &["regress", "unk.toml", "--filter", "good"]);
    let out = text(&o);
    assert!(
        out.contains("bad case") && out.contains("\"nope\""),
        "{out}"
    );
}

#[test]
fn compare_cli_exit_codes_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut a = String::from("# drape_version: x\ntime,v.y\n");
    let mut b = String::from("\"time\",\"v.y\"\n");
    for i in 0..=200 {
        let t = f64::from(i) * 0.1;
        a.push_str(&format!("{t},{}\n", t.sin()));
        b.push_str(&format!(
            "{t},{}\n",
            (t - 0.05).sin() + if i == 150 { 0.3 } else { 0.0 }
        ));
    }
    a.push_str("# status: completed (200 steps)\n");
    std::fs::write(d.join("a.csv"), &a).unwrap();
    std::fs::write(d.join("b.csv"), &b).unwrap();
    let o = drape(d, &["compare", "a.csv", "a.csv"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = drape(
        d,
        &["compare", "a.csv", "b.csv", "--tube", "0.01", "--plot", "p"],
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("v.y") && out.contains("FAIL") && out.contains("t = 15 s"),
        "{out}"
    );
    assert!(d.join("p/v.y.png").is_file());
    let o = drape(d, &["compare", "a.csv", "b.csv", "--columns", "v.q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("\"v.q\""));
}

/// A worker that dies by a signal or hangs costs its case only: the others still run and
/// the outcome says what happened (through the library, with stand-in workers).
#[cfg(unix)]
#[test]
fn a_crashing_or_hanging_worker_costs_one_case() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("suite.toml"), suite(d, "-0.6118", "")).unwrap();
    // Bless `good` with the real binary first.
    assert!(drape(
        d,
        &["regress", "suite.toml", "--update", "--filter", "good"]
    )
    .status
    .success());
    // A stand-in `drape`: segfaults for `broken`, hangs for `crash`, else the real one.
    let script = d.join("worker.sh");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\ncase \"$*\" in\n  *alpha*) kill -SEGV $$ ;;\n  *fault_injection*) exec sleep 30 ;;\n  *) exec {} \"$@\" ;;\nesac\n",
            env!("CARGO_BIN_EXE_drape")
        ),
    )
    .unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let text = std::fs::read_to_string(d.join("suite.toml"))
        .unwrap()
        .replace("step = 0.1", "step = 0.1\ntimeout = 1.0");
    let s = drape::regress::Suite::parse(&d.join("suite.toml"), &text).unwrap();
    let opts = drape::regress::Options::new(script, 3);
    let t0 = std::time::Instant::now();
    let o = drape::regress::run(&s, &opts, &|_| {}).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 20.0);
    let by = |n: &str| o.results.iter().find(|r| r.name == n).unwrap();
    assert_eq!(
        by("good").status,
        drape::regress::Status::Pass,
        "{:?}",
        by("good")
    );
    let b = by("broken");
    assert_eq!(b.status, drape::regress::Status::Error);
    assert!(b.summary.contains("crashed (signal 11)"), "{}", b.summary);
    let c = by("crash");
    assert_eq!(c.status, drape::regress::Status::Error);
    assert!(c.summary.contains("timeout of 1 s"), "{}", c.summary);
    assert!(!o.passed());
}

/// `drape ARGS` in `dir` under a 60 s watchdog (a hang fails the test instead of blocking it).
fn drape_watched(dir: &Path, args: &[&str]) -> Output {
    common::drape_watched(dir, &[], args, 60)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A suite in `d/suite` run from `d/cwd` with a relative `--report`: the worker's output
/// and the file compared are the same, and a stale result from an earlier run (where the
/// workers used to write, and where the parent used to read) is never compared.
#[test]
fn a_relative_report_from_another_directory_compares_this_runs_output() {
    let dir = tempfile::tempdir().unwrap();
    let (sd, cwd) = (dir.path().join("suite"), dir.path().join("cwd"));
    std::fs::create_dir_all(&sd).unwrap();
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::write(sd.join("suite.toml"), suite(&sd, "-0.6118", "")).unwrap();
    let o = drape(
        &cwd,
        &[
            "regress",
            "../suite/suite.toml",
            "--update",
            "--filter",
            "*o*",
            "--report",
            "rep",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(cwd.join("rep/cases/good.csv").is_file() && !sd.join("rep").exists());
    // Stale passing results where either side used to look.
    let good = read(&cwd.join("rep/cases/broken.csv"));
    for stale in [cwd.join("rep/cases"), sd.join("rep/cases")] {
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join("broken.csv"), &good).unwrap();
    }
    // Break `broken`: it must fail, whatever sat in rep/cases before.
    std::fs::write(sd.join("suite.toml"), suite(&sd, "-0.5", "")).unwrap();
    let o = drape(
        &cwd,
        &[
            "regress",
            "../suite/suite.toml",
            "--filter",
            "*o*",
            "--report",
            "rep",
        ],
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert_eq!(status_of(&out, "broken"), "FAIL", "{out}");
    assert_eq!(status_of(&out, "good"), "pass", "{out}");
    assert!(read(&cwd.join("rep/cases/broken.csv")).contains("Vehicle.alpha: -0.5 [--set]"));
    // Hostile relative spellings of the report and JUnit paths, from yet another folder.
    let deep = cwd.join("a b/c");
    std::fs::create_dir_all(&deep).unwrap();
    let o = drape(
        &deep,
        &[
            "regress",
            "./../../../suite/./suite.toml",
            "--filter",
            "good",
            "--report",
            "../../odd dir/../rep2",
            "--junit",
            "../j/../j.xml",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(cwd.join("rep2/cases/good.csv").is_file());
    assert!(cwd.join("a b/j.xml").is_file());
}

/// The README's CI command, from the repository root.
#[test]
fn the_readme_command_passes_from_the_repository_root() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let rep = format!("target/regress-readme-{}", std::process::id());
    let o = drape_watched(
        &root,
        &[
            "regress",
            "tests/regression/suite.toml",
            "--report",
            &rep,
            "-j",
            "2",
        ],
    );
    let out = text(&o);
    let _ = std::fs::remove_dir_all(root.join(&rep));
    assert!(o.status.success(), "{out}");
    assert!(out.contains("0 failed, 0 errors"), "{out}");
}

/// `--update` writes baselines of this suite only: never the suite file, nothing outside
/// its folder, never through a link, never over a file that is not a baseline, never one
/// shared by two cases, and a report folder cannot overlap them.
#[cfg(unix)]
#[test]
fn update_never_writes_a_file_that_is_not_a_baseline_of_this_suite() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("s");
    std::fs::create_dir_all(&d).unwrap();
    let good = suite(&d, "-0.6118", "");
    let outside = dir.path().join("outside.csv");
    std::fs::write(&outside, "precious\n").unwrap();
    // Refused when the suite is loaded (exit 2, nothing runs, nothing written).
    for (baseline, want) in [
        ("suite.toml", "is the suite file itself"),
        ("../outside.csv", "contains `..`"),
        ("/tmp/drape-regress-absolute.csv", "is absolute"),
        (
            "baselines/good.csv",
            "is also the baseline of case \"good\"",
        ),
    ] {
        let bad = good.replacen("baselines/broken.csv", baseline, 1);
        std::fs::write(d.join("suite.toml"), &bad).unwrap();
        let o = drape(&d, &["regress", "suite.toml", "--update"]);
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{baseline}: {out}");
        assert!(
            out.contains(want) && out.contains("field `baseline`"),
            "{baseline}: {out}"
        );
        assert_eq!(read(&d.join("suite.toml")), bad, "{baseline}");
        assert!(!d.join("baselines").exists(), "{baseline}");
    }
    assert_eq!(read(&outside), "precious\n");
    assert!(!Path::new("/tmp/drape-regress-absolute.csv").exists());
    // A link out of the folder: refused at load; a folder link out likewise.
    std::fs::write(d.join("suite.toml"), &good).unwrap();
    std::fs::create_dir_all(d.join("baselines")).unwrap();
    std::os::unix::fs::symlink(&outside, d.join("baselines/broken.csv")).unwrap();
    let o = drape(&d, &["regress", "suite.toml", "--update"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("outside the suite's folder"),
        "{}",
        text(&o)
    );
    std::fs::remove_file(d.join("baselines/broken.csv")).unwrap();
    // A link inside the folder: read, but --update neither writes through nor replaces it.
    let o = drape(
        &d,
        &["regress", "suite.toml", "--update", "--filter", "good"],
    );
    assert!(o.status.success(), "{}", text(&o));
    std::fs::copy(d.join("baselines/good.csv"), d.join("target.csv")).unwrap();
    std::os::unix::fs::symlink(d.join("target.csv"), d.join("baselines/broken.csv")).unwrap();
    let before = read(&d.join("target.csv"));
    std::fs::write(d.join("suite.toml"), suite(&d, "-0.5", "")).unwrap();
    let o = drape(
        &d,
        &["regress", "suite.toml", "--update", "--filter", "broken"],
    );
    let out = text(&o);
    assert_eq!(status_of(&out, "broken"), "ERROR", "{out}");
    assert!(out.contains("is a symbolic link"), "{out}");
    assert_eq!(read(&d.join("target.csv")), before);
    assert!(std::fs::symlink_metadata(d.join("baselines/broken.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    // A file that is not a baseline (no `# baseline_case:` first line) is not overwritten.
    std::fs::remove_file(d.join("baselines/broken.csv")).unwrap();
    let hand = read(&d.join("target.csv")).replacen("# baseline_case: good\n", "", 1);
    std::fs::write(d.join("baselines/broken.csv"), &hand).unwrap();
    let o = drape(
        &d,
        &["regress", "suite.toml", "--update", "--filter", "broken"],
    );
    let out = text(&o);
    assert_eq!(status_of(&out, "broken"), "ERROR", "{out}");
    assert!(
        out.contains("is not a baseline written by drape regress"),
        "{out}"
    );
    assert_eq!(read(&d.join("baselines/broken.csv")), hand);
    // --report equal to the suite folder, with a baseline where the report writes.
    let into_cases = suite(&d, "-0.6118", "").replacen("baselines/good.csv", "cases/good.csv", 1);
    std::fs::write(d.join("cases.toml"), &into_cases).unwrap();
    std::fs::create_dir_all(d.join("cases")).unwrap();
    std::fs::write(d.join("cases/good.csv"), "# baseline_case: good\nkeep\n").unwrap();
    let o = drape(&d, &["regress", "cases.toml", "--update", "--report", "."]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("--report") && out.contains("the baseline of case \"good\""),
        "{out}"
    );
    assert_eq!(
        read(&d.join("cases/good.csv")),
        "# baseline_case: good\nkeep\n"
    );
    // A report folder whose `cases` is a link to the baselines.
    std::fs::create_dir_all(d.join("rep")).unwrap();
    std::os::unix::fs::symlink(d.join("baselines"), d.join("rep/cases")).unwrap();
    let o = drape(
        &d,
        &["regress", "suite.toml", "--update", "--report", "rep"],
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("its cases would overwrite the baseline of case"),
        "{out}"
    );
    // The suite folder as report folder is fine when no baseline is in its way.
    let before = read(&d.join("baselines/good.csv"));
    let o = drape(
        &d,
        &["regress", "suite.toml", "--filter", "good", "--report", "."],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(read(&d.join("baselines/good.csv")), before);
    // The JUnit file cannot be the suite or a baseline either.
    let o = drape(&d, &["regress", "suite.toml", "--junit", "suite.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("would overwrite the suite file"),
        "{}",
        text(&o)
    );
    assert_eq!(read(&d.join("suite.toml")), suite(&d, "-0.5", ""));
}

/// FIFOs and devices as suite, baseline or compare input: refused before they are opened
/// (a FIFO blocked in open(2), where SIGTERM was ignored), quickly.
#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_before_they_are_opened() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mkfifo = |p: &Path| {
        let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
        // SAFETY: a NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    };
    mkfifo(&d.join("fifo.csv"));
    mkfifo(&d.join("fifo.toml"));
    std::fs::write(d.join("a.csv"), "time,y\n0,1\n1,2\n").unwrap();
    let t0 = std::time::Instant::now();
    for args in [
        ["compare", "fifo.csv", "a.csv"],
        ["compare", "a.csv", "fifo.csv"],
        ["compare", "/dev/zero", "a.csv"],
        ["compare", "a.csv", "/dev/zero"],
    ] {
        let o = drape_watched(d, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(
            text(&o).contains("not a regular file"),
            "{args:?}: {}",
            text(&o)
        );
    }
    for suite_file in ["fifo.toml", "/dev/zero"] {
        let o = drape_watched(d, &["regress", suite_file]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("not a regular file"), "{}", text(&o));
    }
    // A FIFO baseline: refused when the suite is loaded, before any worker.
    std::fs::write(d.join("suite.toml"), suite(d, "-0.6118", "")).unwrap();
    std::fs::create_dir_all(d.join("baselines")).unwrap();
    mkfifo(&d.join("baselines/good.csv"));
    let o = drape_watched(d, &["regress", "suite.toml", "--filter", "good"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("case \"good\"") && text(&o).contains("not a regular file"),
        "{}",
        text(&o)
    );
    assert!(t0.elapsed().as_secs() < 30);
}

fn proc_with(marker: &str) -> Vec<String> {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| {
            let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            cmd.contains(marker).then_some(cmd)
        })
        .collect()
}

/// SIGTERM to `drape regress`: the running worker stops, no case starts, the temporary
/// folders go, the reports say so, exit 3. SIGKILL to it: its workers die with it.
#[cfg(target_os = "linux")]
#[test]
fn a_signal_stops_the_workers_and_removes_the_temporary_folders() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("s");
    let tmp = dir.path().join("tmp");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::create_dir_all(&tmp).unwrap();
    // Long cases (1e6 steps each), one worker.
    let long = suite(&d, "-0.6118", "").replace("stop_time = 20.0", "stop_time = 100000.0");
    std::fs::write(d.join("suite.toml"), long).unwrap();
    let start = |report: &str| {
        Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(["regress", "suite.toml", "-j", "1", "--report", report])
            .args(["--junit", &format!("{report}/junit.xml")])
            .current_dir(&d)
            .env("DRAPE_FMU_DIR", common::fmu_dir())
            .env("DRAPE_FMU_CACHE", "off")
            .env("TMPDIR", &tmp)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let wait_for_worker = |marker: &str| {
        let t = std::time::Instant::now();
        while proc_with(marker).iter().all(|c| !c.contains(" run ")) {
            assert!(t.elapsed().as_secs() < 30, "no worker started");
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        // Let it get into its steps (the FMU extracted into its TMPDIR).
        std::thread::sleep(std::time::Duration::from_millis(800));
    };
    let marker = d.join("rep-term").display().to_string();
    let child = start("rep-term");
    wait_for_worker(&marker);
    let t = std::time::Instant::now();
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let o = child.wait_with_output().unwrap();
    let out = text(&o);
    assert!(t.elapsed().as_secs() < 15, "{out}");
    assert_eq!(o.status.code(), Some(3), "{out}");
    assert!(out.contains("interrupted by SIGTERM"), "{out}");
    assert!(proc_with(&marker).is_empty(), "{:?}", proc_with(&marker));
    let left: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(left.is_empty(), "temporary folders left: {left:?}");
    let md = read(&d.join("rep-term/report.md"));
    assert!(
        md.contains("Interrupted by SIGTERM") && md.contains("not run: interrupted"),
        "{md}"
    );
    let (sa, _) = junit(&d.join("rep-term/junit.xml"));
    assert_eq!(attr(&sa, "errors"), "3");

    // SIGKILL: nothing can be cleaned up, but the worker does not outlive its parent.
    let marker = d.join("rep-kill").display().to_string();
    let mut child = start("rep-kill");
    wait_for_worker(&marker);
    child.kill().unwrap();
    child.wait().unwrap();
    let t = std::time::Instant::now();
    while !proc_with(&marker).is_empty() {
        assert!(t.elapsed().as_secs() < 10, "{:?}", proc_with(&marker));
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// Low items: output paths checked before the suite runs; an XML-illegal suite name;
/// negative times in a suite.
#[test]
fn bad_output_paths_and_suite_values_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = suite(d, "-0.6118", "");
    std::fs::write(d.join("suite.toml"), &good).unwrap();
    std::fs::create_dir_all(d.join("jdir")).unwrap();
    std::fs::write(d.join("afile"), "x").unwrap();
    for (args, want) in [
        (vec!["--junit", "jdir"], "--junit"),
        (vec!["--report", "afile"], "is not a folder"),
        (vec!["--junit", "afile/j.xml"], "its parent is not a folder"),
    ] {
        let t = std::time::Instant::now();
        let o = drape(d, &[&["regress", "suite.toml"][..], &args].concat());
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{out}");
        assert!(out.contains(want), "{out}");
        assert!(!out.contains("good "), "no case ran: {out}");
        assert!(t.elapsed().as_secs() < 10);
    }
    for (from, to, want) in [
        (
            "stop_time = 20.0",
            "stop_time = -20.0",
            "field `stop_time` = -20",
        ),
        ("step = 0.1", "step = -0.1", "field `step` = -0.1"),
    ] {
        std::fs::write(d.join("neg.toml"), good.replacen(from, to, 1)).unwrap();
        let o = drape(d, &["regress", "neg.toml"]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(want), "{}", text(&o));
    }
    // U+FFFE (and a control character) in the suite's name: the JUnit XML stays well-formed.
    std::fs::write(
        d.join("odd.toml"),
        good.replacen("name = \"demo\"", "name = \"de\u{FFFE}mo\\u0001\"", 1),
    )
    .unwrap();
    let o = drape(
        d,
        &[
            "regress", "odd.toml", "--filter", "good", "--update", "--junit", "j.xml",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let xml = read(&d.join("j.xml"));
    assert!(!xml.contains('\u{FFFE}') && !xml.contains('\u{1}'), "{xml}");
    assert!(xml.contains("de\u{FFFD}mo\u{FFFD}"), "{xml}");
    junit(&d.join("j.xml"));
}

/// `drape compare` on incomplete, ambiguous or foreign files (exit 1 fails, 2 refuses).
#[test]
fn compare_reads_status_lines_rows_and_refuses_ambiguity() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows = |n: usize, f: &dyn Fn(f64) -> f64| -> String {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.1;
                format!("{t},{}\n", f(t))
            })
            .collect()
    };
    let head = "# drape_version: 0.1.0\ntime,v.y\n";
    let full = format!(
        "{head}{}# status: completed (600 steps)\n",
        rows(601, &f64::sin)
    );
    std::fs::write(d.join("full.csv"), &full).unwrap();
    // A truncated baseline: 100 of 601 rows, no status line.
    std::fs::write(d.join("cut.csv"), format!("{head}{}", rows(100, &f64::sin))).unwrap();
    // The same rows in a plain CSV (no drape header, so no status expected): rows missing.
    std::fs::write(
        d.join("cutplain.csv"),
        format!("time,v.y\n{}", rows(100, &f64::sin)),
    )
    .unwrap();
    std::fs::write(
        d.join("failed.csv"),
        format!(
            "{head}{}# status: failed after 99 completed steps: boom\n",
            rows(100, &f64::sin)
        ),
    )
    .unwrap();
    std::fs::write(d.join("one.csv"), "time,v.y\n0,0\n").unwrap();
    std::fs::write(
        d.join("wild.csv"),
        format!("time,v.y\n{}", rows(601, &|_| 1e6)),
    )
    .unwrap();
    for (r, n, code, want) in [
        ("cut.csv", "cut.csv", 1, "without a `# status:` line"),
        ("cut.csv", "full.csv", 1, "without a `# status:` line"),
        ("failed.csv", "full.csv", 1, "its run did not complete"),
        ("full.csv", "failed.csv", 1, "its run did not complete"),
        ("full.csv", "cut.csv", 1, "without a `# status:` line"),
        ("full.csv", "cutplain.csv", 1, "reference rows 10"),
        ("one.csv", "wild.csv", 1, "a single row checks nothing"),
        ("one.csv", "one.csv", 1, "a single row checks nothing"),
        ("full.csv", "full.csv", 0, "PASS"),
    ] {
        for tube in [false, true] {
            let mut args = vec!["compare", r, n];
            if tube {
                args.push("--tube");
            }
            let o = drape(d, &args);
            let out = text(&o);
            assert_eq!(o.status.code(), Some(code), "{args:?}: {out}");
            assert!(out.contains(want), "{args:?}: {out}");
        }
    }
    let o = drape(d, &["compare", "full.csv", "cutplain.csv"]);
    assert!(
        text(&o).contains("NEW has no row at 501 of the reference's 601 times: reference rows 101–601 (t = 10 … 60 s)"),
        "{}",
        text(&o)
    );
    // --allow-partial compares the range both cover.
    let o = drape(d, &["compare", "full.csv", "failed.csv", "--allow-partial"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("compared up to its last row at t = 9.9 s"),
        "{}",
        text(&o)
    );
    // Refused: two columns of one name, two rows at one time (hiding a 1e6 sample).
    std::fs::write(d.join("dupcol.csv"), "time,a,a\n0,1,1\n1,1,9\n").unwrap();
    std::fs::write(d.join("dupt.csv"), "time,v.y\n0,0\n0.1,0.1\n0.1,1e6\n").unwrap();
    for (f, want) in [
        ("dupcol.csv", "appears twice"),
        ("dupt.csv", "a second row at time 0.1"),
    ] {
        let o = drape(d, &["compare", "full.csv", f]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(want), "{}", text(&o));
    }
}
