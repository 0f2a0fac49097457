//! The `drape` binary: exit codes, messages, outputs.

mod common;

use common::{drape, path_str as s, stderr};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[test]
fn run_writes_a_csv_and_exits_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.csv");
    let fmu = common::fmu("Vehicle");
    let o = drape(&[
        "run",
        s(&fmu),
        "--set",
        "Vehicle.tau=0.01",
        "--stop-time",
        "2",
        "-o",
        s(&out),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        o.stderr.is_empty(),
        "--quiet prints nothing: {}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 1 + 21);
    assert!(rows[0].starts_with("time,Vehicle.x,Vehicle.z,"));
    assert!(
        !text.contains("# parameter Vehicle.tau"),
        "tau is an input, not a parameter"
    );
    assert!(
        text.contains("# start Vehicle.tau: 0.01 [--set]"),
        "overridden start values are recorded"
    );
    assert!(text.contains("# drape_version: "));
    assert!(text.contains("# system_sha256: "));
    assert!(text.contains("guid={"));
    assert_eq!(
        text.lines().last().unwrap(),
        "# status: completed (20 steps)"
    );
    // --step and --columns
    let o = drape(&[
        "run",
        s(&fmu),
        "--stop-time",
        "2",
        "--step",
        "0.5",
        "--columns",
        "Vehicle.z,Vehicle.theta",
        "-o",
        s(&out),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "time,Vehicle.z,Vehicle.theta");
    assert_eq!(rows.len(), 1 + 5);
    assert!(rows[2].starts_with("0.5,"));
}

#[test]
fn bad_input_exits_one_with_a_clear_message() {
    let fmu = common::fmu("Vehicle");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    for (args, needle) in [
        (
            vec!["run", s(&fmu), "--set", "Vehicle.nope=1", "-o", s(&out)],
            "no variable \"nope\"",
        ),
        (
            vec!["run", s(&fmu), "--set", "Vehicle.z=1", "-o", s(&out)],
            "cannot be set",
        ),
        (
            vec!["run", s(&fmu), "--set", "tau", "-o", s(&out)],
            "expected component.variable=value",
        ),
        (
            vec!["run", s(&fmu), "--stop-time", "1.05", "-o", s(&out)],
            "whole number of steps",
        ),
        (
            vec!["run", "/nonexistent/x.fmu", "-o", s(&out)],
            "/nonexistent/x.fmu",
        ),
        (vec!["run", "notes.txt"], "unknown file type"),
    ] {
        let o = drape(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    // Usage errors are clap's (exit 2).
    let o = drape(&["run"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn values_outside_the_declared_bounds_are_refused_before_the_run() {
    let fmu = common::fmu("Vehicle");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.csv");
    // Vehicle.substep declares min="0.000001" max="10".
    // NaN is refused earlier, as no finite number (`non_finite_and_overflowing_set_values_exit_one_before_the_run`).
    for value in ["20", "0", "-1"] {
        let set = format!("Vehicle.substep={value}");
        let o = drape(&["run", s(&fmu), "--set", &set, "-o", s(&out), "-q"]);
        assert_eq!(o.status.code(), Some(1), "{set}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("Vehicle.substep = ")
                && stderr(&o).contains("is outside its declared bounds [0.000001, 10]"),
            "{set}: {}",
            stderr(&o)
        );
        assert!(!out.exists(), "{set}: no CSV is written");
    }
    // The bounds themselves are allowed.
    for value in ["10", "0.000001"] {
        let set = format!("Vehicle.substep={value}");
        let o = drape(&[
            "run",
            s(&fmu),
            "--set",
            &set,
            "--stop-time",
            "0.1",
            "-o",
            s(&out),
            "-q",
        ]);
        assert!(o.status.success(), "{set}: {}", stderr(&o));
    }
    // The same for a parameter binding in a system file.
    std::fs::remove_file(&out).unwrap();
    let ssd = dir.path().join("bound.ssd");
    std::fs::write(
        &ssd,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="bound"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="bound">
    <ssd:Elements>
      <ssd:Component name="vehicle" source="{}" type="application/x-fmu-sharedlibrary">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="substep"><ssv:Real value="11"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"#,
            s(&fmu)
        ),
    )
    .unwrap();
    let o = drape(&["run", s(&ssd), "-o", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("parameter binding")
            && stderr(&o)
                .contains("vehicle.substep = 11 is outside its declared bounds [0.000001, 10]"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "no CSV is written");
}

#[test]
fn failure_mid_run_exits_three_and_keeps_the_steps() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.csv");
    let fmu = common::fmu("Vehicle");
    let o = drape(&[
        "run",
        s(&fmu),
        "--set",
        "Vehicle.fault_injection=error@3",
        "-o",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("component \"Vehicle\" failed at t = 0.3 s (tick 3)"),
        "{err}"
    );
    assert!(err.contains("fmi2Error"), "{err}");
    // Kept under a name that says it is partial; the destination is not created.
    assert!(!out.exists());
    let text = std::fs::read_to_string(dir.path().join("f.csv.partial")).unwrap();
    assert!(
        err.contains("f.csv.partial holds 4 rows (t0 and 3 completed steps)"),
        "{err}"
    );
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 1 + 4);
    assert!(text
        .lines()
        .last()
        .unwrap()
        .starts_with("# status: failed after 3 completed steps"));
}

/// The cells of an aligned table row, cut at the header's column starts.
fn cells(header: &str, row: &str) -> Vec<String> {
    let mut starts = vec![0];
    let b = header.as_bytes();
    for i in 1..b.len() {
        if b[i] != b' ' && b[i - 1] == b' ' && i >= 2 && b[i - 2] == b' ' {
            starts.push(i);
        }
    }
    let chars: Vec<char> = row.chars().collect();
    (0..starts.len())
        .map(|k| {
            let end = starts
                .get(k + 1)
                .copied()
                .unwrap_or(chars.len())
                .min(chars.len());
            chars[starts[k].min(chars.len())..end]
                .iter()
                .collect::<String>()
                .trim()
                .to_string()
        })
        .collect()
}

/// Rows of a drape CSV (lines not starting with '#'), and its last line.
fn rows_and_status(path: &Path) -> (Vec<String>, String) {
    let text = std::fs::read_to_string(path).unwrap();
    let rows = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(String::from)
        .collect();
    (rows, text.lines().last().unwrap_or_default().to_string())
}

/// A component that ends the simulation (fmi2Discard + fmi2Terminated, the kit's
/// `terminate@k`) ends the run cleanly there: exit 0, the last row at the time of the step it
/// refused, the status line naming it, a message naming it.
fn assert_terminated(o: &Output, out: &Path, component: &str, ticks: usize, time: &str) {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    let err = stderr(o);
    assert!(
        err.contains(&format!(
            "component \"{component}\" ended the simulation at t = {time} s (fmi2Terminated)"
        )),
        "{err}"
    );
    let (rows, status) = rows_and_status(out);
    assert_eq!(
        rows.len(),
        2 + ticks,
        "names, the t_0 row and one per completed step"
    );
    assert_eq!(
        status,
        format!("# status: terminated by {component} at t = {time}")
    );
    let last_time = rows.last().unwrap().split(',').next().unwrap();
    assert_eq!(
        last_time.parse::<f64>().unwrap(),
        time.parse::<f64>().unwrap()
    );
}

#[test]
fn termination_request_of_a_single_fmu_ends_the_run_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    let fmu = common::fmu("Vehicle");
    let o = drape(&[
        "run",
        s(&fmu),
        "--set",
        "Vehicle.fault_injection=terminate@3",
        "-o",
        s(&out),
    ]);
    assert_terminated(&o, &out, "Vehicle", 3, "0.3");
    // the same step as a plain discard is a failure: the difference is fmi2Terminated
    let o = drape(&[
        "run",
        s(&fmu),
        "--set",
        "Vehicle.fault_injection=discard@3",
        "-o",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
}

#[test]
fn termination_request_in_a_system_ends_the_run_cleanly() {
    for name in ["Vehicle", "SensorSuite", "EstimatorController", "Planner"] {
        common::fmu(name);
    }
    let ssd: PathBuf = common::auv_system();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    for jacobi in [false, true] {
        let mut args = vec![
            "run",
            s(&ssd),
            "--stop-time",
            "10",
            "--set",
            "controller.fault_injection=terminate@5",
            "-o",
            s(&out),
        ];
        if jacobi {
            args.push("--jacobi");
        }
        let o = drape(&args);
        assert_terminated(&o, &out, "controller", 5, "0.5");
    }
}

#[test]
fn termination_request_is_not_retried_with_retry_discard() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    let fmu = common::fmu("Vehicle");
    let o = drape(&[
        "run",
        s(&fmu),
        "--retry-discard",
        "4",
        "--set",
        "Vehicle.fault_injection=terminate@3",
        "-o",
        s(&out),
    ]);
    assert_terminated(&o, &out, "Vehicle", 3, "0.3");
    // while a plain discard at the same step is retried and the run completes
    let o = drape(&[
        "run",
        s(&fmu),
        "--retry-discard",
        "4",
        "--stop-time",
        "1",
        "--set",
        "Vehicle.fault_injection=discard@3",
        "-o",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (rows, status) = rows_and_status(&out);
    assert_eq!(
        (rows.len(), status.as_str()),
        (12, "# status: completed (10 steps)")
    );
}

#[test]
fn inspect_lists_variables() {
    let o = drape(&["inspect", s(&common::fmu("Vehicle"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("Some(") && !text.contains("None"), "{text}");
    let header = text.lines().find(|l| l.starts_with("name ")).unwrap();
    let cols = cells(header, header);
    assert_eq!(
        cols,
        [
            "name",
            "vr",
            "causality",
            "variability",
            "type",
            "declared type",
            "start",
            "unit",
            "display unit",
            "description"
        ]
    );
    let row = |name: &str| {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("{name} not listed:\n{text}"));
        cells(header, line)
    };
    let tau = row("tau");
    assert_eq!(
        &tau[1..9],
        ["1", "input", "continuous", "Real", "", "0", "m/s2", "mGal"]
    );
    assert!(
        tau[9].starts_with("Commanded heave acceleration"),
        "{tau:?}"
    );
    assert_eq!(row("z")[2], "output");

    // A bare modelDescription: long names, declared types, enumerations, inherited units.
    let xml = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/model_descriptions/many_types.xml"
    );
    let o = drape(&["inspect", xml]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let header = text.lines().find(|l| l.starts_with("name ")).unwrap();
    let row = |name: &str| {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("{name} not listed:\n{text}"));
        cells(header, line)
    };
    assert_eq!(
        &row("mode")[..8],
        [
            "mode",
            "4",
            "input",
            "discrete",
            "Enumeration",
            "Mode",
            "1 (Option 1)",
            ""
        ]
    );
    // unit and display unit only from the declared type
    assert_eq!(
        &row("T")[4..9],
        ["Real", "Temperature", "20", "degC", "degF"]
    );
    assert_eq!(row("a.b[1,2].'q x'")[6], "-0");
    assert_eq!(row("label")[6], r#""a <b> "c"""#);

    let o = drape(&["inspect", "--json", xml]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["modelDescription"]["typeDefinitions"][6]["items"][2]["name"],
        "Option 2"
    );
    assert_eq!(v["effective"][1]["unit"], "degC");
    assert_eq!(v["effective"][12]["max"], "INF");
    assert_eq!(v["problems"].as_array().unwrap().len(), 0);
}

#[test]
fn check_lists_every_problem() {
    let fmu = common::fmu("Vehicle");
    let o = drape(&["check", s(&fmu)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("OK"));

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("Bad.fmu");
    common::edited_fmu(&fmu, &bad, |x| {
        x.replace("valueReference=\"101\"", "valueReference=\"100\"")
            .replace(
                "modelIdentifier=\"Vehicle\"",
                "modelIdentifier=\"Elsewhere\"",
            )
    });
    let o = drape(&["check", s(&bad)]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains(
            "alias set x0, z0 (Real value reference 100) has 2 variables a master may set (x0, z0)"
        ),
        "{out}"
    );
    assert!(
        out.contains(
            "binaries/linux64/Elsewhere.so is missing (found: binaries/linux64/Vehicle.so)"
        ),
        "{out}"
    );

    // A GUID that does not match the binary: loading works, instantiation names the cause.
    let wrong_guid = dir.path().join("WrongGuid.fmu");
    common::edited_fmu(&fmu, &wrong_guid, |x| {
        let start = x.find("guid=\"").unwrap() + 6;
        let end = start + x[start..].find('"').unwrap();
        format!(
            "{}{{00000000-0000-0000-0000-000000000000}}{}",
            &x[..start],
            &x[end..]
        )
    });
    let o = drape(&[
        "run",
        s(&wrong_guid),
        "-o",
        s(&dir.path().join("g.csv")),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("fmi2Instantiate returned NULL"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("guid"), "{}", stderr(&o));

    // A path-traversal entry.
    let evil = dir.path().join("Evil.fmu");
    {
        let mut z = zip::ZipWriter::new(std::fs::File::create(&evil).unwrap());
        z.start_file("../../escape.txt", zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(b"x").unwrap();
        z.finish().unwrap();
    }
    let o = drape(&["check", s(&evil)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("path traversal"), "{}", stderr(&o));
}

#[test]
fn units_and_enumerations_from_any_type_definition_are_seen() {
    // A unit declared only through a declaredType: a connection to an input in another unit
    // is a unit mismatch.
    let dir = tempfile::tempdir().unwrap();
    let vehicle = dir.path().join("Vehicle.fmu");
    common::edited_fmu(&common::fmu("Vehicle"), &vehicle, |x| {
        x.replace(
            "  </UnitDefinitions>",
            "    <Unit name=\"km\"><BaseUnit m=\"1\" factor=\"1000\"/></Unit>\n  </UnitDefinitions>\n  <TypeDefinitions>\n    <SimpleType name=\"Flag\"><Boolean/></SimpleType>\n    <SimpleType name=\"Depth\"><Real unit=\"km\"/></SimpleType>\n  </TypeDefinitions>",
        )
        .replace(
            "causality=\"output\" variability=\"continuous\" initial=\"calculated\">\n      <Real unit=\"m\"/>",
            "causality=\"output\" variability=\"continuous\" initial=\"calculated\">\n      <Real declaredType=\"Depth\"/>",
        )
    });
    let o = drape(&["inspect", s(&vehicle)]);
    let z = String::from_utf8_lossy(&o.stdout)
        .lines()
        .find(|l| l.starts_with("z "))
        .unwrap()
        .to_string();
    assert!(z.contains("Depth") && z.contains("km"), "{z}");
    let ssd = dir.path().join("units.ssd");
    std::fs::write(
        &ssd,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="units"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="units">
    <ssd:Elements>
      <ssd:Component name="vehicle" source="{}" type="application/x-fmu-sharedlibrary"/>
      <ssd:Component name="sensors" source="{}" type="application/x-fmu-sharedlibrary"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="vehicle" startConnector="z" endElement="sensors" endConnector="z"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
            s(&vehicle),
            s(&common::fmu("SensorSuite"))
        ),
    )
    .unwrap();
    let o = drape(&["check", s(&ssd)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("unit mismatch, \"km\" -> \"m\""), "{out}");

    // The items of an enumeration type that is not the first type definition.
    let planner = common::fmu("Planner");
    let out = dir.path().join("p.csv");
    let o = drape(&[
        "run",
        s(&planner),
        "--set",
        "Planner.envelope_source=seafloor_depth",
        "--stop-time",
        "0.1",
        "-o",
        s(&out),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("parameter Planner.envelope_source: 1 (seafloor_depth) [--set]"),
        "{text}"
    );
}

#[test]
fn check_and_run_of_the_shipped_system() {
    for name in ["Vehicle", "SensorSuite", "EstimatorController", "Planner"] {
        common::fmu(name);
    }
    let ssd: PathBuf = common::auv_system();
    let o = drape(&["check", s(&ssd)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auv.csv");
    let o = drape(&[
        "run",
        s(&ssd),
        "--stop-time",
        "10",
        "--set",
        "planner.mode=smoothed",
        "-o",
        s(&out),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("# parameter planner.mode: 3 (smoothed) [--set]"),
        "{}",
        &text[..2000.min(text.len())]
    );
    assert_eq!(
        text.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 101
    );
    // A system whose FMUs cannot be found lists each missing one.
    let o = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["check", s(&ssd)])
        .current_dir(dir.path())
        .env("DRAPE_FMU_DIR", dir.path())
        .output()
        .unwrap();
    // Relative sources still resolve from the .ssd's own directory.
    assert!(o.status.success(), "{}", stderr(&o));
    let moved = dir.path().join("moved.ssd");
    std::fs::copy(&ssd, &moved).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["check", s(&moved)])
        .current_dir(dir.path())
        .env("DRAPE_FMU_DIR", dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.matches("not found (tried").count(), 4, "{out}");
}

#[test]
fn survey_refuses_a_bad_pareto_lambda_before_any_run() {
    for bad in ["-1", "0", "abc", "1e5,inf"] {
        let arg = format!("--pareto-lambdas={bad}");
        let o = drape(&["survey", &arg, "-q", "-o", "/nonexistent/x"]);
        assert_eq!(o.status.code(), Some(1), "{bad}");
        let err = stderr(&o);
        assert!(
            err.contains("--pareto-lambdas") && err.contains("is not a positive number"),
            "{bad}: {err}"
        );
    }
}
