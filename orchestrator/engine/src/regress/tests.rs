use std::path::Path;

use super::suite::{matches, Suite};
use super::*;

fn parse(text: &str) -> Result<Suite, String> {
    Suite::parse(Path::new("dir/suite.toml"), text).map_err(|e| e.to_string())
}

const GOOD: &str = r#"
name = "s"
[defaults]
stop_time = 10.0
rtol = 1e-9
binary_change = "warn"
[defaults.tolerances]
"a.y" = { tube = 0.002 }
[[case]]
name = "one"
system = "../systems/x.ssd"
set = ["planner.mode=smoothed"]
baseline = "b/one.csv"
atol = 1e-6
[case.tolerances]
"a.y" = { tube_width = 0.5 }
"a.z" = { rtol = 1e-3 }
[[case]]
name = "two"
fmu = "V.fmu"
stop_time = 5.0
jacobi = true
columns = ["V.z"]
baseline = "b/two.csv"
binary_change = "fail"
"#;

#[test]
fn a_suite_resolves_defaults_and_overrides() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.name, "s");
    assert_eq!(s.dir, Path::new("dir"));
    let (one, two) = (&s.cases[0], &s.cases[1]);
    assert_eq!(one.stop_time, Some(10.0));
    assert_eq!(two.stop_time, Some(5.0));
    assert_eq!(one.spec.default.rtol, 1e-9);
    assert_eq!(one.spec.default.atol, 1e-6);
    let y = one.spec.tolerance("a.y");
    assert_eq!(
        (y.tube, y.tube_width, y.atol),
        (Some(0.002), Some(0.5), 1e-6)
    );
    assert_eq!(one.spec.tolerance("a.z").rtol, 1e-3);
    assert_eq!(two.spec.tolerance("a.y").tube_width, None);
    assert_eq!(one.binary_change, BinaryChange::Warn);
    assert_eq!(two.binary_change, BinaryChange::Fail);
    assert_eq!(
        two.run_args(&[]),
        [
            "run",
            "V.fmu",
            "--stop-time",
            "5",
            "--jacobi",
            "--columns",
            "V.z"
        ]
    );
}

#[test]
fn malformed_suites_name_the_case_and_field() {
    let unknown = GOOD.replace("jacobi = true", "jacobi = true\nstop = 3");
    let e = parse(&unknown).unwrap_err();
    assert!(
        e.contains("dir/suite.toml") && e.contains("case \"two\"") && e.contains("`stop`"),
        "{e}"
    );

    let wrong = GOOD.replace("stop_time = 5.0", "stop_time = \"five\"");
    let e = parse(&wrong).unwrap_err();
    assert!(
        e.contains("case \"two\"") && e.contains("`stop_time`") && e.contains("string"),
        "{e}"
    );

    let dup = GOOD.replace("name = \"two\"", "name = \"one\"");
    let e = parse(&dup).unwrap_err();
    assert!(
        e.contains("case \"one\"") && e.contains("duplicate") && e.contains("`name`"),
        "{e}"
    );

    let nobase = GOOD.replace("baseline = \"b/two.csv\"", "");
    let e = parse(&nobase).unwrap_err();
    assert!(
        e.contains("case \"two\"") && e.contains("`baseline`"),
        "{e}"
    );

    let nosys = GOOD.replace("fmu = \"V.fmu\"", "");
    let e = parse(&nosys).unwrap_err();
    assert!(e.contains("case \"two\"") && e.contains("`system`"), "{e}");

    let badtol = GOOD.replace("\"a.z\" = { rtol = 1e-3 }", "\"a.z\" = { rtol = -1.0 }");
    let e = parse(&badtol).unwrap_err();
    assert!(
        e.contains("case \"one\"") && e.contains("rtol") && e.contains("a.z"),
        "{e}"
    );

    let badtolkey = GOOD.replace("\"a.z\" = { rtol = 1e-3 }", "\"a.z\" = { rtl = 1e-3 }");
    let e = parse(&badtolkey).unwrap_err();
    assert!(e.contains("case \"one\"") && e.contains("`rtl`"), "{e}");

    let badset = GOOD.replace("planner.mode=smoothed", "mode");
    let e = parse(&badset).unwrap_err();
    assert!(e.contains("case \"one\"") && e.contains("`set`"), "{e}");

    let defaults = GOOD.replace("rtol = 1e-9", "rtool = 1e-9");
    let e = parse(&defaults).unwrap_err();
    assert!(e.contains("[defaults]") && e.contains("`rtool`"), "{e}");

    let top = format!("colour = 1\n{GOOD}");
    let e = parse(&top).unwrap_err();
    assert!(e.contains("\"colour\""), "{e}");

    let slash = GOOD.replace("name = \"two\"", "name = \"../two\"");
    let e = parse(&slash).unwrap_err();
    assert!(e.contains("case \"../two\"") && e.contains("`name`"), "{e}");

    let e = parse("name = \"x\"\n").unwrap_err();
    assert!(e.contains("[[case]]"), "{e}");

    let e = parse("[[case]\n").unwrap_err();
    assert!(e.contains("dir/suite.toml"), "{e}");
}

#[test]
fn filter_wildcards() {
    assert!(matches("smooth", "smoothed_gs"));
    assert!(matches("*_gs", "smoothed_gs"));
    assert!(!matches("*_gs", "smoothed_jacobi"));
    assert!(matches("s?oothed*", "smoothed_jacobi"));
    assert!(matches("*", ""));
    assert!(!matches("a*b", "acbd"));
    assert!(matches("a*b*", "acbd"));
}

fn stamped(lines: &str) -> Table {
    Table::parse(Path::new("x.csv"), &format!("{lines}time,a\n0,1\n")).unwrap()
}

#[test]
fn provenance_differences() {
    let b = stamped(
        "# component v: fmu=V.fmu model=V guid={1} sha256=aaaa step=0.1\n\
         # component s: fmu=S.fmu model=S guid={2} sha256=bbbb step=0.1\n",
    );
    let same = stamps(&b);
    assert_eq!(same.len(), 2);
    assert_eq!(same[0].guid, "{1}");
    assert_eq!(provenance_diff(&same, &same), (vec![], vec![]));
    let n = stamped(
        "# component v: fmu=V.fmu model=V guid={1} sha256=cccc step=0.1\n\
         # component s: fmu=S.fmu model=S guid={9} sha256=bbbb step=0.1\n",
    );
    let (guid, bin) = provenance_diff(&same, &stamps(&n));
    assert_eq!(bin.len(), 1);
    assert!(bin[0].contains("component v") && bin[0].contains("aaaa") && bin[0].contains("cccc"));
    assert_eq!(guid.len(), 1);
    assert!(guid[0].contains("component s") && guid[0].contains("{9}"));
    let fewer = stamped("# component v: fmu=V.fmu model=V guid={1} sha256=aaaa step=0.1\n");
    let (guid, _) = provenance_diff(&same, &stamps(&fewer));
    assert!(guid[0].contains("component s") && guid[0].contains("not in the run"));
}

#[test]
fn negative_times_and_steps_are_refused_at_load() {
    for (from, to, want) in [
        (
            "stop_time = 5.0",
            "stop_time = -5.0",
            "field `stop_time` = -5 must be a finite time >= 0 s",
        ),
        (
            "stop_time = 10.0",
            "stop_time = 10.0\nstep = -0.1",
            "field `step` = -0.1 must be a finite step > 0 s",
        ),
        (
            "stop_time = 10.0",
            "stop_time = 10.0\nstep = 0.0",
            "field `step` = 0 must be",
        ),
        (
            "stop_time = 10.0",
            "stop_time = inf",
            "field `stop_time` = inf",
        ),
    ] {
        let e = parse(&GOOD.replacen(from, to, 1)).unwrap_err();
        assert!(e.contains(want), "{to}: {e}");
    }
}

#[test]
fn baselines_must_stay_inside_the_suite_folder_and_be_their_own() {
    for (baseline, want) in [
        ("suite.toml", "is the suite file itself"),
        ("./suite.toml", "is the suite file itself"),
        ("../elsewhere.csv", "contains `..`"),
        ("b/../../x.csv", "contains `..`"),
        ("/tmp/x.csv", "is absolute"),
        (".", "names no file"),
        ("b/one.csv", "is also the baseline of case \"one\""),
        ("./b//one.csv", "is also the baseline of case \"one\""),
    ] {
        let text = GOOD.replace("\"b/two.csv\"", &format!("{baseline:?}"));
        let e = parse(&text).unwrap_err();
        assert!(
            e.contains("case \"two\"") && e.contains("field `baseline`") && e.contains(want),
            "{baseline}: {e}"
        );
    }
}

#[cfg(unix)]
#[test]
fn baselines_that_resolve_outside_or_onto_the_suite_are_refused_on_disk() {
    let outside = tempfile::tempdir().unwrap();
    let d = tempfile::tempdir().unwrap();
    let suite = d.path().join("suite.toml");
    std::fs::write(&suite, GOOD).unwrap();
    std::fs::create_dir(d.path().join("b")).unwrap();
    let load = || Suite::load(&suite).map_err(|e| e.to_string());
    assert!(load().is_ok());
    // A baseline that is a link to the suite file.
    std::os::unix::fs::symlink(&suite, d.path().join("b/one.csv")).unwrap();
    let e = load().unwrap_err();
    assert!(
        e.contains("case \"one\"") && e.contains("suite file itself"),
        "{e}"
    );
    std::fs::remove_file(d.path().join("b/one.csv")).unwrap();
    // A folder on the way that is a link out of the suite's folder.
    std::fs::remove_dir(d.path().join("b")).unwrap();
    std::os::unix::fs::symlink(outside.path(), d.path().join("b")).unwrap();
    let e = load().unwrap_err();
    assert!(e.contains("outside the suite's folder"), "{e}");
    std::fs::remove_file(d.path().join("b")).unwrap();
    // Two names for one file.
    std::fs::create_dir(d.path().join("b")).unwrap();
    std::fs::write(d.path().join("b/one.csv"), "x").unwrap();
    std::os::unix::fs::symlink(d.path().join("b/one.csv"), d.path().join("b/two.csv")).unwrap();
    let e = load().unwrap_err();
    assert!(
        e.contains("same file as the baseline of case \"one\""),
        "{e}"
    );
    std::fs::remove_file(d.path().join("b/two.csv")).unwrap();
    // A FIFO as baseline (or a link to /dev/zero, which is outside): refused, not opened.
    let fifo = std::ffi::CString::new(d.path().join("b/two.csv").to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(fifo.as_ptr(), 0o600) }, 0);
    let e = load().unwrap_err();
    assert!(e.contains("not a regular file"), "{e}");
    std::fs::remove_file(d.path().join("b/two.csv")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.path().join("b/two.csv")).unwrap();
    let e = load().unwrap_err();
    assert!(e.contains("resolves to /dev/zero, outside"), "{e}");
    let z = d.path().join("zero.toml");
    std::os::unix::fs::symlink("/dev/zero", &z).unwrap();
    let e = Suite::load(&z).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

#[test]
fn junit_text_is_always_well_formed_xml() {
    let s = junit::clean("a\u{FFFE}b\u{FFFF}c\u{1}d\u{85}e\r\n\tf");
    assert_eq!(s, "a\u{FFFD}b\u{FFFD}c\u{FFFD}d\u{FFFD}e\n\tf");
}
