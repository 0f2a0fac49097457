//! Hostile files and values given to `drape run/check/inspect/reduce`: each is refused with
//! exit 1 and a message naming the problem, quickly, without reading unbounded input.

mod common;

use common::path_str as s;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// `drape` under a 60 s watchdog (a hang fails the test instead of blocking it).
fn drape(dir: &Path, args: &[&str]) -> Output {
    common::drape_watched(dir, &[], args, 60)
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout)
}

#[test]
fn device_files_given_as_inputs_are_refused_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let ss = common::fmu("SensorSuite");
    for var in ["seafloor_csv", "scenario"] {
        let set = format!("SensorSuite.{var}=/dev/zero");
        let o = drape(
            dir.path(),
            &["run", s(&ss), "--set", &set, "-q", "-o", "o.csv"],
        );
        assert_ne!(o.status.code(), Some(0), "{var}");
        assert!(
            text(&o).contains("not a regular file"),
            "{var}: {}",
            text(&o)
        );
    }
    let zero = dir.path().join("zero.ssd");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    for cmd in ["check", "run"] {
        let o = drape(dir.path(), &[cmd, s(&zero)]);
        assert_eq!(o.status.code(), Some(1), "{cmd}");
        assert!(
            text(&o).contains("not a regular file"),
            "{cmd}: {}",
            text(&o)
        );
    }
    let fmu = dir.path().join("zero.fmu");
    std::os::unix::fs::symlink("/dev/zero", &fmu).unwrap();
    for cmd in ["check", "inspect", "run"] {
        let o = drape(dir.path(), &[cmd, s(&fmu)]);
        assert_eq!(o.status.code(), Some(1), "{cmd}");
        assert!(
            text(&o).contains("not a regular file"),
            "{cmd}: {}",
            text(&o)
        );
    }
}

/// `src` with one more entry called `name` (holding `body`), written under a same-length
/// placeholder name and patched, since zip writers refuse duplicates.
fn with_duplicate(src: &Path, dest: &Path, name: &str, body: &[u8]) {
    let mut r = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for i in 0..r.len() {
        w.raw_copy_file(r.by_index(i).unwrap()).unwrap();
    }
    let placeholder: String = name[..name.len() - 1].to_string() + "\u{1}";
    w.start_file(&placeholder, zip::write::SimpleFileOptions::default())
        .unwrap();
    w.write_all(body).unwrap();
    let mut bytes = w.finish().unwrap().into_inner();
    let (p, n) = (placeholder.as_bytes(), name.as_bytes());
    for i in 0..bytes.len() - p.len() {
        if &bytes[i..i + p.len()] == p {
            bytes[i..i + p.len()].copy_from_slice(n);
        }
    }
    std::fs::write(dest, bytes).unwrap();
}

#[test]
fn duplicate_archive_entries_are_refused_by_check_inspect_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = common::fmu("Vehicle");
    let dup = dir.path().join("dup.fmu");
    let md = std::fs::read_to_string(common::fmu_dir().join("Vehicle/modelDescription.xml"))
        .unwrap()
        .replace("modelName=\"Vehicle\"", "modelName=\"Impostor\"");
    with_duplicate(&vehicle, &dup, "modelDescription.xml", md.as_bytes());
    for cmd in ["check", "inspect", "run"] {
        let o = drape(dir.path(), &[cmd, s(&dup)]);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", text(&o));
        assert!(
            text(&o).contains("entry \"modelDescription.xml\" appears more than once"),
            "{cmd}: {}",
            text(&o)
        );
        assert!(!text(&o).contains("Impostor"), "{cmd}");
    }
    // The same for an SSP with two SystemStructure.ssd.
    let ssd = std::fs::read(common::auv_system()).unwrap();
    let ssp = dir.path().join("one.ssp");
    {
        let mut w = zip::ZipWriter::new(std::fs::File::create(&ssp).unwrap());
        w.start_file(
            "SystemStructure.ssd",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        w.write_all(&ssd).unwrap();
        w.finish().unwrap();
    }
    let dup_ssp = dir.path().join("dup.ssp");
    with_duplicate(&ssp, &dup_ssp, "SystemStructure.ssd", &ssd);
    for cmd in ["check", "run"] {
        let o = drape(dir.path(), &[cmd, s(&dup_ssp)]);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {}", text(&o));
        assert!(
            text(&o).contains("entry \"SystemStructure.ssd\" appears more than once"),
            "{cmd}: {}",
            text(&o)
        );
    }
}

#[test]
fn non_finite_and_overflowing_set_values_exit_one_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = common::fmu("Vehicle");
    for v in ["NaN", "inf", "-inf", "1e400"] {
        let set = format!("Vehicle.alpha={v}");
        let o = drape(
            dir.path(),
            &["run", s(&vehicle), "--set", &set, "-q", "-o", "o.csv"],
        );
        assert_eq!(o.status.code(), Some(1), "{v}: {}", text(&o));
        assert!(
            text(&o).contains(&format!(
                "Vehicle.alpha: \"{v}\" is not a valid Real (a finite number)"
            )),
            "{v}: {}",
            text(&o)
        );
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{v}: no file"
        );
    }
}

#[test]
fn a_huge_step_is_reported_in_scientific_notation() {
    let dir = tempfile::tempdir().unwrap();
    let o = drape(
        dir.path(),
        &[
            "run",
            s(&common::fmu("Vehicle")),
            "--step",
            "1e300",
            "--stop-time",
            "1e300",
            "-q",
        ],
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("1e300 s needs"), "{t}");
    assert!(!t.contains("0000000000"), "{t}");
}

#[test]
fn reduce_says_when_time_runs_backwards() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let system = drape::System::load(&common::auv_system(), &common::load_options()).unwrap();
    system
        .run_to_csv(&drape::RunConfig::default().stop_time(200.0), &csv)
        .unwrap();
    let all = std::fs::read_to_string(&csv).unwrap();
    let (comments, rest): (Vec<&str>, Vec<&str>) = all.lines().partition(|l| l.starts_with('#'));
    let (status, header) = (
        comments.last().unwrap(),
        comments[..comments.len() - 1].join("\n"),
    );
    let mut rows: Vec<&str> = rest[1..].to_vec();
    rows.reverse();
    let reversed = dir.path().join("reversed.csv");
    std::fs::write(
        &reversed,
        format!("{header}\n{}\n{}\n{status}\n", rest[0], rows.join("\n")),
    )
    .unwrap();
    let o = drape(dir.path(), &["reduce", s(&reversed)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("time does not increase: it runs from 200 s to 0 s"),
        "{}",
        text(&o)
    );
}

/// Vehicle.fmu with entry `name` replaced by `body`.
fn vehicle_with(dest: &Path, name: &str, body: &[u8]) {
    let mut r = zip::ZipArchive::new(std::fs::File::open(common::fmu("Vehicle")).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(dest).unwrap());
    for i in 0..r.len() {
        let e = r.by_index(i).unwrap();
        if e.name() == name {
            continue;
        }
        w.raw_copy_file(e).unwrap();
    }
    w.start_file(name, zip::write::SimpleFileOptions::default())
        .unwrap();
    w.write_all(body).unwrap();
    w.finish().unwrap();
}

#[test]
fn check_and_run_load_each_binary_in_a_child_and_name_what_failed() {
    let dir = tempfile::tempdir().unwrap();
    let so = std::fs::read(common::fmu_dir().join("Vehicle/binaries/linux64/Vehicle.so")).unwrap();
    let md =
        std::fs::read_to_string(common::fmu_dir().join("Vehicle/modelDescription.xml")).unwrap();
    // A shared library without the FMI functions, compiled here.
    let c = dir.path().join("empty.c");
    std::fs::write(&c, "int not_fmi(void) { return 0; }\n").unwrap();
    let nofmi = dir.path().join("nofmi.so");
    let cc = Command::new("cc")
        .args(["-shared", "-fPIC", "-o", s(&nofmi), s(&c)])
        .status()
        .unwrap();
    assert!(cc.success());
    let guid = md
        .split("guid=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let cases: Vec<(&str, &str, Vec<u8>, &str)> = vec![
        (
            "truncated",
            "binaries/linux64/Vehicle.so",
            so[..4096].to_vec(),
            "its binary crashed the process loading it (signal 7 SIGBUS)",
        ),
        (
            "not ELF",
            "binaries/linux64/Vehicle.so",
            b"#!/bin/sh\necho hi\n".to_vec(),
            "cannot be loaded",
        ),
        (
            "empty",
            "binaries/linux64/Vehicle.so",
            Vec::new(),
            "cannot be loaded",
        ),
        (
            "no fmi2",
            "binaries/linux64/Vehicle.so",
            std::fs::read(&nofmi).unwrap(),
            "does not export 34 of the FMI 2.0 functions",
        ),
        (
            "guid",
            "modelDescription.xml",
            md.replace(guid, "{00000000-0000-0000-0000-000000000000}")
                .into_bytes(),
            "fmi2Instantiate with the GUID {00000000-0000-0000-0000-000000000000} failed",
        ),
    ];
    for (what, entry, body, expect) in cases {
        let fmu = dir.path().join(format!("{}.fmu", what.replace(' ', "_")));
        vehicle_with(&fmu, entry, &body);
        let tmp = tempfile::tempdir().unwrap();
        for cmd in ["check", "run"] {
            let o = Command::new(env!("CARGO_BIN_EXE_drape"))
                .args(
                    [cmd, s(&fmu), "-q"]
                        .iter()
                        .filter(|a| cmd == "run" || **a != "-q"),
                )
                .current_dir(dir.path())
                .env("TMPDIR", tmp.path())
                .env("DRAPE_FMU_CACHE", "off")
                .output()
                .unwrap();
            let t = text(&o);
            assert_eq!(o.status.code(), Some(1), "{what} {cmd}: {t}");
            assert!(t.contains(expect), "{what} {cmd}: {t}");
            assert!(!t.contains(": OK"), "{what} {cmd}: {t}");
            let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
            assert!(left.is_empty(), "{what} {cmd}: left {left:?}");
        }
    }
    // The real FMU still passes.
    let o = drape(dir.path(), &["check", s(&common::fmu("Vehicle"))]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn check_refuses_a_nan_start_value_in_the_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let md =
        std::fs::read_to_string(common::fmu_dir().join("Vehicle/modelDescription.xml")).unwrap();
    let (head, tail) = md.split_once("name=\"alpha\"").unwrap();
    let (var, rest) = tail.split_once("/>").unwrap();
    let start = var
        .split("start=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let var = var.replace(&format!("start=\"{start}\""), "start=\"NaN\"");
    let fmu = dir.path().join("nan.fmu");
    vehicle_with(
        &fmu,
        "modelDescription.xml",
        format!("{head}name=\"alpha\"{var}/>{rest}").as_bytes(),
    );
    let o = drape(dir.path(), &["check", s(&fmu)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("variable \"alpha\" has the non-finite start value NaN"),
        "{}",
        text(&o)
    );
}

#[test]
fn many_components_of_one_fmu_share_one_extracted_copy() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        common::fmu("PassThrough"),
        dir.path().join("PassThrough.fmu"),
    )
    .unwrap();
    let comps: String = (0..50)
        .map(|i| format!(r#"<ssd:Component name="p{i}" source="PassThrough.fmu"/>"#))
        .collect();
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="many"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="many"><ssd:Elements>{comps}</ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"#
    );
    let path = dir.path().join("many.ssd");
    std::fs::write(&path, ssd).unwrap();
    let system = drape::System::load(&path, &drape::LoadOptions::default()).unwrap();
    assert_eq!(system.components.len(), 50);
    let first = system.components[0].fmu.unzip_dir().to_owned();
    assert!(system.components.iter().all(|c| c.fmu.unzip_dir() == first));
    let rec = system.run_in_memory(&drape::RunConfig::default()).unwrap();
    assert_eq!(rec.len(), 11);
}

/// Makes a FIFO at `path` (nobody ever writes to it: opening it to read would block).
fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

#[test]
fn fifos_devices_and_oversize_files_named_by_the_user_are_refused_before_opening() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("p.set");
    mkfifo(&fifo);
    let link = dir.path().join("link.set");
    std::os::unix::fs::symlink(&fifo, &link).unwrap();
    let big = dir.path().join("big.set");
    std::fs::write(&big, vec![b'#'; (1 << 20) + 1]).unwrap();
    let vehicle = common::fmu("Vehicle");
    for (set_file, expect) in [
        (s(&fifo), "not a regular file but a FIFO"),
        (s(&link), "not a regular file but a FIFO"),
        ("/dev/zero", "not a regular file but a character device"),
        (
            s(&big),
            "1048577 bytes, more than the 1048576 bytes allowed",
        ),
    ] {
        let started = Instant::now();
        let o = drape(
            dir.path(),
            &[
                "run",
                s(&vehicle),
                "--set-file",
                set_file,
                "-q",
                "-o",
                "o.csv",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{set_file}: {}", text(&o));
        assert!(text(&o).contains(expect), "{set_file}: {}", text(&o));
        assert!(started.elapsed() < Duration::from_secs(30), "{set_file}");
        assert!(!dir.path().join("o.csv").exists());
    }
    // A model description given to inspect, and the system files and parameter sets of an
    // .ssd (already checked by the SSP reader): a FIFO is refused, never opened.
    let xml = dir.path().join("md.xml");
    mkfifo(&xml);
    let o = drape(dir.path(), &["inspect", s(&xml)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("not a regular file but a FIFO"),
        "{}",
        text(&o)
    );
    let ssd_fifo = dir.path().join("fifo.ssd");
    mkfifo(&ssd_fifo);
    let ssv_fifo = dir.path().join("p.ssv");
    mkfifo(&ssv_fifo);
    std::fs::copy(&vehicle, dir.path().join("Vehicle.fmu")).unwrap();
    let ssd = dir.path().join("binds.ssd");
    std::fs::write(
        &ssd,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="s"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="s"><ssd:Elements>
    <ssd:Component name="v" source="Vehicle.fmu">
      <ssd:ParameterBindings><ssd:ParameterBinding source="p.ssv"/></ssd:ParameterBindings>
    </ssd:Component>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>"#,
    )
    .unwrap();
    for path in [&ssd_fifo, &ssd] {
        for cmd in ["check", "run"] {
            let o = drape(dir.path(), &[cmd, s(path)]);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{cmd} {}: {}",
                path.display(),
                text(&o)
            );
            assert!(
                text(&o).contains("not a regular file"),
                "{cmd} {}: {}",
                path.display(),
                text(&o)
            );
        }
    }
}

#[test]
fn check_refuses_a_default_experiment_that_run_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let de = r#"<DefaultExperiment startTime="0" stopTime="100" stepSize="0.1"/>"#;
    for (edited, expect) in [
        (
            r#"<DefaultExperiment startTime="0" stopTime="100" stepSize="NaN"/>"#,
            "DefaultExperiment stepSize=NaN is not a finite number",
        ),
        (
            r#"<DefaultExperiment startTime="0" stopTime="1e400" stepSize="0.1"/>"#,
            "DefaultExperiment stopTime=inf is not a finite number",
        ),
        (
            r#"<DefaultExperiment startTime="0" stopTime="100" stepSize="-0.1"/>"#,
            "DefaultExperiment stepSize=-0.1 is not positive",
        ),
        (
            r#"<DefaultExperiment startTime="5" stopTime="1" stepSize="0.1"/>"#,
            "DefaultExperiment stopTime=1 is before startTime=5",
        ),
    ] {
        let fmu = dir.path().join("de.fmu");
        common::edited_fmu(&common::fmu("Vehicle"), &fmu, |md| {
            assert!(md.contains(de));
            md.replace(de, edited)
        });
        let o = drape(dir.path(), &["check", s(&fmu)]);
        assert_eq!(o.status.code(), Some(1), "{edited}: {}", text(&o));
        assert!(text(&o).contains(expect), "{edited}: {}", text(&o));
        // What check says is what run does: refused before the run, no file.
        let o = drape(dir.path(), &["run", s(&fmu), "-q", "-o", "o.csv"]);
        assert_eq!(o.status.code(), Some(1), "{edited}: run: {}", text(&o));
        assert!(!dir.path().join("o.csv").exists());
    }
}

#[test]
fn check_and_inspect_end_quietly_when_their_reader_has_gone() {
    let vehicle = common::fmu("Vehicle");
    for args in [
        vec!["check", s(&vehicle)],
        vec!["inspect", s(&vehicle)],
        vec!["inspect", "--json", s(&vehicle)],
    ] {
        // As `drape check X | head -1` once head has exited: the pipe's reading end closed.
        let mut child = Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(&args)
            .env("DRAPE_FMU_DIR", common::fmu_dir())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        // Its own exit code (the FMU is fine), nothing on stderr.
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    // A check that finds problems keeps its exit code 1; another write error (a full disk)
    // is reported, exit 1.
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], stdout: std::process::Stdio| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(args)
            .stdout(stdout)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        child.wait_with_output().unwrap()
    };
    let nofmi = dir.path().join("nofmi.fmu");
    vehicle_with(&nofmi, "binaries/linux64/Vehicle.so", b"");
    let o = run(&["check", s(&nofmi)], std::process::Stdio::piped());
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = run(&["inspect", s(&vehicle)], full.into());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot write to standard output: No space left on device"),
        "{err}"
    );
}

#[test]
fn check_refuses_elements_out_of_schema_order_and_duplicate_item_names() {
    let dir = tempfile::tempdir().unwrap();
    let planner = common::fmu("Planner");
    // TypeDefinitions moved before UnitDefinitions: both still read, but against the order
    // of fmiModelDescription's schema.
    let fmu = dir.path().join("order.fmu");
    common::edited_fmu(&planner, &fmu, |md| {
        let (a, rest) = md.split_once("  <UnitDefinitions>").unwrap();
        let (units, rest) = rest.split_once("  <TypeDefinitions>").unwrap();
        let (types, rest) = rest.split_once("</TypeDefinitions>\n").unwrap();
        format!("{a}  <TypeDefinitions>{types}</TypeDefinitions>\n  <UnitDefinitions>{units}{rest}")
    });
    let o = drape(dir.path(), &["check", s(&fmu)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("<UnitDefinitions> (line ")
            && text(&o).contains(") comes after <TypeDefinitions> (line 4)")
            && text(&o).contains("(FMI 2.0 §2.2.1)"),
        "{}",
        text(&o)
    );
    // Two enumeration items named "smoothed": `--set Planner.mode=smoothed` would take one
    // of them silently.
    let fmu = dir.path().join("items.fmu");
    common::edited_fmu(&planner, &fmu, |md| {
        assert!(md.contains(r#"<Item name="optimal" value="4""#));
        md.replace(
            r#"<Item name="optimal" value="4""#,
            r#"<Item name="smoothed" value="4""#,
        )
    });
    let expect =
        r#"enumeration type "PlannerMode": item name "smoothed" is used twice (values 3 and 4)"#;
    let o = drape(dir.path(), &["check", s(&fmu)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains(expect), "{}", text(&o));
    let o = drape(
        dir.path(),
        &[
            "run",
            s(&fmu),
            "--set",
            "Planner.mode=smoothed",
            "-q",
            "-o",
            "o.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains(expect), "{}", text(&o));
}

#[test]
fn check_lists_every_problem_of_a_system_file_not_only_the_first() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(common::fmu("Vehicle"), dir.path().join("Vehicle.fmu")).unwrap();
    let ssd = dir.path().join("many.ssd");
    std::fs::write(
        &ssd,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="many"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="many">
    <ssd:Elements>
      <ssd:Component name="v" source="Vehicle.fmu">
        <ssd:Connectors>
          <ssd:Connector name="tau" kind="input"><ssc:Quaternion/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding source="missing.ssv"/></ssd:ParameterBindings>
        <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">
          <osp:StepSizeHint value="fast"/>
        </ssc:Annotation></ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="v" startConnector="z" endElement="v"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="soon"/>
</ssd:SystemStructureDescription>"#,
    )
    .unwrap();
    let o = drape(dir.path(), &["check", s(&ssd)]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    for expect in [
        "unsupported connector type <Quaternion> for \"tau\"",
        "missing.ssv: cannot read",
        "attribute value=\"fast\" is not a valid number",
        "lacks the required attribute \"endConnector\"",
        "attribute stopTime=\"soon\" is not a valid number",
        ": 5 problem(s)",
    ] {
        assert!(t.contains(expect), "{expect}: {t}");
    }
    // run refuses the file with its first problem, before anything runs.
    let o = drape(dir.path(), &["run", s(&ssd), "-o", "o.csv"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("Quaternion"), "{}", text(&o));
    assert!(!dir.path().join("o.csv").exists());
}
