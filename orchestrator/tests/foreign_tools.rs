//! FMUs and systems that behave as other tools' do, under `drape run` / `check` / `inspect`:
//! the hand-written C FMUs of `tests/foreign` (built by `cargo xtask fmus` into
//! `target/fmus/foreign`): rollback-dependent stepping, alias sets, missing InitialUnknowns,
//! a feedback loop under Jacobi, and a termination request in the middle of a step.
//! `tests/test_foreign_fmus.py` runs the same FMUs through fmpy with the same results.

mod common;

use common::{drape, path_str as s, stderr, Csv};
use std::path::{Path, PathBuf};

/// A foreign test FMU; panics with instructions if it has not been built.
fn foreign(name: &str) -> PathBuf {
    let p = common::fmu_dir()
        .join("foreign")
        .join(format!("{name}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmus` first",
        p.display()
    );
    p
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let o = drape(args);
    assert!(o.status.success(), "drape {args:?}: {}", stderr(&o));
    o
}

/// fmpy and libcosim pass noSetFMUStatePriorToCurrentPoint = true; an FMU may then drop its
/// history and integrate otherwise. Only `--retry-discard` (state saved before each step)
/// tells it a rollback may follow.
#[test]
fn rollback_is_announced_only_where_the_master_may_roll_back() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = foreign("Rollback");
    let h = 0.1;
    // A halved step needs canHandleVariableCommunicationStepSize: without it the master never
    // retries, so it never saves a state and never announces a rollback.
    let fixed_step = dir.path().join("FixedStep.fmu");
    common::edited_fmu(&fmu, &fixed_step, |x| {
        x.replace(
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canHandleVariableCommunicationStepSize="false""#,
        )
    });
    for (retry, name, path) in [
        (false, "plain.csv", &fmu),
        (true, "retry.csv", &fmu),
        (false, "fixed.csv", &fixed_step),
    ] {
        let out = dir.path().join(name);
        let mut args = vec!["run", s(path), "-o", s(&out), "--step", "0.1"];
        args.extend(["--stop-time", "2", "-q"]);
        if retry || name == "fixed.csv" {
            args.extend(["--retry-discard", "2"]);
        }
        run_ok(&args);
        let csv = Csv::read(&out);
        let (x, kept) = (csv.column("Rollback.x"), csv.column("Rollback.kept"));
        let (mut want, u) = (0.0f64, 1.0f64);
        for k in 0..x.len() {
            assert_eq!(kept[k], if retry { k as f64 } else { 0.0 }, "row {k}");
            let err = (x[k] - want).abs();
            assert!(err <= 1e-15, "retry={retry} row {k}: {} vs {want}", x[k]);
            want = if retry {
                want + h * (u - want)
            } else {
                u + (want - u) * (-h).exp()
            };
        }
    }
}

#[test]
fn aliases_are_reachable_by_every_name() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = foreign("Aliases");
    let o = run_ok(&["check", s(&fmu)]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("OK"));
    let o = run_ok(&["inspect", s(&fmu)]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Real vr 2: y, gain.y"), "{text}");

    // --set through local aliases of the parameter and the input; columns under the names
    // asked for; parameters, calculated parameters and constants once, in the header.
    let out = dir.path().join("a.csv");
    run_ok(&[
        "run",
        s(&fmu),
        "-o",
        s(&out),
        "--stop-time",
        "0.3",
        "--set",
        "Aliases.gain.k=3",
        "--set",
        "Aliases.gain.u=2",
        "--columns",
        "Aliases.gain.y,Aliases.y,Aliases.k,Aliases.gain.k2,Aliases.c_alias,Aliases.n",
        "-q",
    ]);
    let csv = Csv::read(&out);
    assert_eq!(
        csv.names,
        ["time", "Aliases.gain.y", "Aliases.y", "Aliases.n"]
    );
    assert_eq!(csv.column("Aliases.gain.y"), vec![6.0; 4]);
    assert_eq!(csv.column("Aliases.y"), vec![6.0; 4]);
    assert_eq!(csv.column("Aliases.n"), vec![0.0, 1.0, 2.0, 3.0]);
    for line in [
        "# parameter Aliases.k: 3 [--set]",
        "# start Aliases.u: 2 [--set]",
        "# value Aliases.k: 3",
        "# value Aliases.gain.k2: 6",
        "# value Aliases.c_alias: 5",
    ] {
        assert!(
            csv.comments.iter().any(|c| c == line),
            "{line}: {:?}",
            csv.comments
        );
    }

    // A constant and a calculated parameter cannot be set by any of their names.
    for set in ["Aliases.c_alias=1", "Aliases.gain.k2=1"] {
        let o = drape(&["run", s(&fmu), "-o", s(&out), "--set", set, "-q"]);
        assert_eq!(o.status.code(), Some(1), "{set}");
        assert!(
            stderr(&o).contains("cannot be set"),
            "{set}: {}",
            stderr(&o)
        );
    }

    // Two settable members of one alias set are refused, naming the set.
    let bad = dir.path().join("Bad.fmu");
    common::edited_fmu(&fmu, &bad, |x| {
        x.replacen(
            r#"name="gain.k" valueReference="0" causality="local" variability="fixed""#,
            r#"name="gain.k" valueReference="0" causality="parameter" variability="fixed""#,
            1,
        )
    });
    let o = drape(&["check", s(&bad)]);
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("alias set k, gain.k"), "{text}");
}

fn write_ssd(dir: &Path, name: &str, start: &str, elements: &str, connections: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="t"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="t">
    <ssd:Elements>{elements}</ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="{start}" stopTime="{start}"/>
</ssd:SystemStructureDescription>"#
        ),
    )
    .unwrap();
    p
}

fn component(name: &str, fmu: &str, inner: &str) -> String {
    format!(r#"<ssd:Component name="{name}" source="{fmu}.fmu">{inner}</ssd:Component>"#)
}

fn real_binding(name: &str, value: &str) -> String {
    format!(
        r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
    <ssv:Parameter name="{name}"><ssv:Real value="{value}"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#
    )
}

fn connection(from: &str, to: &str) -> String {
    let (a, x) = from.split_once('.').unwrap();
    let (b, y) = to.split_once('.').unwrap();
    format!(
        r#"<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" endConnector="{y}"/>"#
    )
}

/// Connections, connectors and bindings may name aliases too.
#[test]
fn a_system_may_connect_and_bind_aliases() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = common::fmu_dir().join("foreign");
    let _ = foreign("Aliases");
    let connectors = r#"<ssd:Connectors><ssd:Connector name="gain.u" kind="input"><ssc:Real/></ssd:Connector><ssd:Connector name="gain.y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>"#;
    let ssd = write_ssd(
        dir.path(),
        "alias.ssd",
        "1",
        &(component("src", "Source", "")
            + &component(
                "al",
                "Aliases",
                &format!("{connectors}{}", real_binding("gain.k", "4")),
            )),
        &connection("src.y", "al.gain.u"),
    );
    let out = dir.path().join("o.csv");
    run_ok(&[
        "run",
        s(&ssd),
        "--fmu-dir",
        s(&fmus),
        "-o",
        s(&out),
        "--stop-time",
        "2",
        "--columns",
        "src.y,al.gain.y,al.gain.u",
        "-q",
    ]);
    let csv = Csv::read(&out);
    let (src, y, u) = (
        csv.column("src.y"),
        csv.column("al.gain.y"),
        csv.column("al.gain.u"),
    );
    assert_eq!(src[0], 2.0 * 1f64.sin());
    for k in 0..src.len() {
        assert_eq!(u[k], src[k], "row {k}");
        assert_eq!(y[k], 4.0 * src[k], "row {k}");
    }
}

/// An FMU without (or with an empty) InitialUnknowns runs, with a warning; initialization in
/// stepping order already assumes every output depends on every input, so its t_0 row comes
/// from its upstream's initial output.
#[test]
fn missing_initial_unknowns_are_a_warning_and_initialization_stays_right() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = common::fmu_dir().join("foreign");
    for model in ["NoInitialUnknowns", "EmptyInitialUnknowns"] {
        let o = run_ok(&["check", s(&foreign(model))]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("warning: ModelStructure/InitialUnknowns is missing or empty"),
            "{text}"
        );
        assert!(text.contains(": OK"), "{text}");
        let ssd = write_ssd(
            dir.path(),
            &format!("{model}.ssd"),
            "1",
            &(component("src", "Source", "") + &component("m", model, "")),
            &connection("src.y", "m.u"),
        );
        let out = dir.path().join(format!("{model}.csv"));
        let o = drape(&[
            "run",
            s(&ssd),
            "--fmu-dir",
            s(&fmus),
            "-o",
            s(&out),
            "--stop-time",
            "2",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("drape: warning: component \"m\""),
            "{}",
            stderr(&o)
        );
        let csv = Csv::read(&out);
        let (src, y) = (csv.column("src.y"), csv.column("m.y"));
        assert_eq!(src[0], 2.0 * 1f64.sin());
        for k in 0..src.len() {
            assert_eq!(y[k], 3.0 * src[k] + 1.0, "row {k}");
        }
    }
}

/// Under Jacobi every input reads the previous communication point, so a loop of undelayed
/// connections is no algebraic loop; Gauss-Seidel still refuses it with the same message.
#[test]
fn jacobi_runs_a_feedback_loop_that_gauss_seidel_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = common::fmu_dir().join("foreign");
    let _ = foreign("Gain");
    let ssd = write_ssd(
        dir.path(),
        "loop.ssd",
        "0",
        &(component("a", "Gain", &real_binding("k", "0.5"))
            + &component("b", "Gain", &real_binding("k", "-0.8"))),
        &(connection("a.y", "b.u") + &connection("b.y", "a.u")),
    );
    let out = dir.path().join("loop.csv");
    let base = ["run", s(&ssd), "--fmu-dir", s(&fmus), "-o", s(&out)];
    let o = drape(&[&base[..], &["--stop-time", "1", "-q"]].concat());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("algebraic loop"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--jacobi"), "{}", stderr(&o));
    let o = drape(&["check", s(&ssd), "--fmu-dir", s(&fmus)]);
    assert_eq!(o.status.code(), Some(1));
    run_ok(&["check", s(&ssd), "--fmu-dir", s(&fmus), "--jacobi"]);

    run_ok(&[&base[..], &["--stop-time", "1", "--jacobi", "-q"]].concat());
    let csv = Csv::read(&out);
    let (ay, by) = (csv.column("a.y"), csv.column("b.y"));
    // Initialization breaks the loop at the first-declared component: a starts from its
    // input's start value u = 0, b from a's initial output. Both have b = 1 (start value).
    let mut a = 0.5 * 0.0 + 1.0;
    let mut b = -0.8 * a + 1.0;
    for k in 0..ay.len() {
        assert_eq!((ay[k], by[k]), (a, b), "row {k}");
        (a, b) = (0.5 * b + 1.0, -0.8 * a + 1.0);
    }
}

/// An FMU that ends the simulation inside a step (Stair: counter 10 at t = 9): the last row is
/// at its fmi2LastSuccessfulTime with its outputs there, and the message says that time.
#[test]
fn a_termination_request_ends_at_the_last_successful_time() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = foreign("Stair");
    for step in ["0.2", "1", "0.4"] {
        let out = dir.path().join(format!("stair_{step}.csv"));
        let o = drape(&[
            "run",
            s(&fmu),
            "-o",
            s(&out),
            "--step",
            step,
            "--stop-time",
            if step == "0.4" { "12" } else { "10" },
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("at t = 9 s"), "{}", stderr(&o));
        let csv = Csv::read(&out);
        let last = csv.rows.last().unwrap();
        assert_eq!(last, &vec![9.0, 10.0], "step {step}");
        assert_eq!(csv.status(), "# status: terminated by Stair at t = 9");
        let before = &csv.rows[csv.rows.len() - 2];
        assert!(before[0] < 9.0 && before[1] == 9.0, "{before:?}");
    }
}

/// An FMU declaring canBeInstantiatedOnlyOncePerProcess gets an unpacked copy (so a library)
/// of its own per component; others share one.
#[test]
fn once_per_process_fmus_get_a_copy_per_component() {
    let dir = tempfile::tempdir().unwrap();
    let once = dir.path().join("Once.fmu");
    common::edited_fmu(&foreign("Gain"), &once, |x| {
        x.replacen(
            "<CoSimulation",
            r#"<CoSimulation canBeInstantiatedOnlyOncePerProcess="true""#,
            1,
        )
    });
    std::fs::copy(foreign("Gain"), dir.path().join("Gain.fmu")).unwrap();
    for (fmu, shared) in [("Once", false), ("Gain", true)] {
        let ssd = write_ssd(
            dir.path(),
            &format!("{fmu}.ssd"),
            "0",
            &(component("a", fmu, "") + &component("b", fmu, "")),
            &connection("a.y", "b.u"),
        );
        let system = drape::System::load(&ssd, &drape::LoadOptions::default()).unwrap();
        let (a, b) = (&system.components[0].fmu, &system.components[1].fmu);
        assert_eq!(a.unzip_dir() == b.unzip_dir(), shared, "{fmu}");
        let rec = system
            .run_in_memory(&drape::RunConfig::default().stop_time(0.5))
            .unwrap();
        // b.y = 0.5 (0.5 u_a + 1) + 1 with u_a = 0.
        assert_eq!(rec.column("b.y").unwrap()[5], 1.5, "{fmu}");
    }
}
