//! SSP 1.0 features a system written by another tool may use: connection transformations
//! and unit conversions (applied by the master at every transfer: Gauss-Seidel, Jacobi,
//! delayed connections and initialization; mock slaves of every type), and end to end
//! through `drape run/check/inspect` with the PassThrough FMU (y = u, Reals only): a linear
//! transformation, km -> m, suppressUnitConversion, an .ssv value with a unit, signal
//! dictionaries refused, and an .ssp with two .ssd files and two parameter sets.

mod common;

use common::{drape, path_str as s, stderr};
use drape::mock::{MockBuilder, MockSlave};
use drape::observer::MemoryObserver;
use drape::slave::{Causality, Value};
use drape::ssp::{ConnectionSpec, Endpoint, Transformation};
use drape::{Algorithm, ComponentSetup, Master, MasterOptions};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- the master, with mocks

/// Source: r (Real), i (Integer), b (Boolean), e (Enumeration Speed: slow=1 fast=2 stop=3).
/// After initialization r = 10, i = 3, b = true, e = stop; the step from t_k sets r = k + 1,
/// i = e = k mod 3 + 1, b = (i == 2).
fn source() -> MockSlave {
    MockBuilder::new("Src")
        .var("r", Causality::Output, Value::Real(0.0), None)
        .var("i", Causality::Output, Value::Integer(0), None)
        .var("b", Causality::Output, Value::Boolean(false), None)
        .enumeration_type("Speed", &[("slow", 1), ("fast", 2), ("stop", 3)])
        .enumeration("e", Causality::Output, "Speed", 1)
        .build(|io, t, h| {
            let k = (t / h).round() as i32;
            let i = k % 3 + 1;
            io.set_real("r", f64::from(k + 1));
            io.set("i", Value::Integer(i.into()));
            io.set("b", Value::Boolean(i == 2));
            io.set("e", Value::Integer(i.into()));
            Ok(())
        })
        .on_init(|io| {
            io.set_real("r", 10.0);
            io.set("i", Value::Integer(3));
            io.set("b", Value::Boolean(true));
            io.set("e", Value::Integer(3));
        })
}

/// Sink: copies its inputs (ur, ui, ub, ue of enumeration type Gear: fast=10 slow=20
/// halt=30) to its outputs at initialization and on every step.
fn sink() -> MockSlave {
    fn copy(io: &mut drape::mock::MockIo) {
        let r = io.real("ur");
        let i = io.integer("ui");
        let b = io.boolean("ub");
        let e = io.integer("ue");
        io.set_real("yr", r);
        io.set("yi", Value::Integer(i));
        io.set("yb", Value::Boolean(b));
        io.set("ye", Value::Integer(e));
    }
    MockBuilder::new("Sink")
        .var("ur", Causality::Input, Value::Real(0.0), None)
        .var("ui", Causality::Input, Value::Integer(0), None)
        .var("ub", Causality::Input, Value::Boolean(false), None)
        .enumeration_type("Gear", &[("fast", 10), ("slow", 20), ("halt", 30)])
        .enumeration("ue", Causality::Input, "Gear", 10)
        .var("yr", Causality::Output, Value::Real(0.0), None)
        .var("yi", Causality::Output, Value::Integer(0), None)
        .var("yb", Causality::Output, Value::Boolean(false), None)
        .enumeration("ye", Causality::Output, "Gear", 10)
        .build(|io, _, _| {
            copy(io);
            Ok(())
        })
        .on_init(copy)
}

fn conn(from: &str, to: &str, delayed: bool, t: Transformation) -> ConnectionSpec {
    let ep = |s: &str| {
        let (c, v) = s.split_once('.').unwrap();
        Endpoint {
            component: c.into(),
            variable: v.into(),
        }
    };
    ConnectionSpec {
        from: ep(from),
        to: ep(to),
        delayed,
        transformation: Some(t),
        ..ConnectionSpec::default()
    }
}

/// The four transformed connections: r*1.3+50; 1->100, 2->200 (3 kept); not; Speed ->
/// Gear by name with stop -> halt.
fn connections(delayed: bool) -> Vec<ConnectionSpec> {
    vec![
        conn(
            "a.r",
            "b.ur",
            delayed,
            Transformation::Linear {
                factor: 1.3,
                offset: 50.0,
            },
        ),
        conn(
            "a.i",
            "b.ui",
            delayed,
            Transformation::IntegerMap(vec![(1, 100), (2, 200)]),
        ),
        conn(
            "a.b",
            "b.ub",
            delayed,
            Transformation::BooleanMap(vec![(true, false), (false, true)]),
        ),
        conn(
            "a.e",
            "b.ue",
            delayed,
            Transformation::EnumerationMap(vec![("stop".into(), "halt".into())]),
        ),
    ]
}

/// Runs 6 ticks; returns the recording.
fn run(algorithm: Algorithm, delayed: bool) -> drape::Recording {
    let setups = vec![
        ComponentSetup::new("a", Box::new(source())),
        ComponentSetup::new("b", Box::new(sink())),
    ];
    let mut m = Master::new(
        setups,
        &connections(delayed),
        MasterOptions {
            algorithm,
            ..MasterOptions::default()
        },
    )
    .unwrap();
    let mut obs = MemoryObserver::new();
    m.run(6, &mut [&mut obs]).unwrap();
    obs.into_recording()
}

/// What the sink shows for the source's row values.
fn expected(r: f64, i: f64, b: f64, e: f64) -> [f64; 4] {
    let i = match i as i32 {
        1 => 100.0,
        2 => 200.0,
        x => f64::from(x),
    };
    let e = match e as i32 {
        1 => 20.0, // slow
        2 => 10.0, // fast
        _ => 30.0, // stop -> halt
    };
    [1.3 * r + 50.0, i, 1.0 - b, e]
}

// Rows of four columns compared by index, `lag` rows apart.
#[allow(clippy::needless_range_loop)]
fn check_rows(rec: &drape::Recording, lag: usize) {
    let col = |n: &str| rec.column(n).unwrap().to_vec();
    let (r, i, b, e) = (col("a.r"), col("a.i"), col("a.b"), col("a.e"));
    let got = [col("b.yr"), col("b.yi"), col("b.yb"), col("b.ye")];
    // t_0: initialization transfers through the conversions too
    assert_eq!(
        [got[0][0], got[1][0], got[2][0], got[3][0]],
        expected(r[0], i[0], b[0], e[0]),
        "t_0"
    );
    for row in 1..rec.len() {
        let src = row - lag;
        let want = expected(r[src], i[src], b[src], e[src]);
        let have = [got[0][row], got[1][row], got[2][row], got[3][row]];
        assert_eq!(have[0].to_bits(), want[0].to_bits(), "row {row}");
        assert_eq!(have, want, "row {row}");
    }
    // every value of the maps was seen, the unmapped 3 kept
    assert!(got[1].contains(&3.0) && got[1].contains(&100.0) && got[1].contains(&200.0));
}

#[test]
fn transformations_apply_under_gauss_seidel_jacobi_delay_and_initialization() {
    // Gauss-Seidel: the sink sees the source's values of the same tick.
    check_rows(&run(Algorithm::GaussSeidel, false), 0);
    // Jacobi and delayed connections: those of the previous tick (the delayed snapshot
    // holds the raw value; the conversion is applied when it is copied into the input).
    check_rows(&run(Algorithm::Jacobi, false), 1);
    check_rows(&run(Algorithm::GaussSeidel, true), 1);
    check_rows(&run(Algorithm::Jacobi, true), 1);
}

// ------------------------------------------------------------ end to end, PassThrough FMU

fn pass_through() -> PathBuf {
    common::fmu("PassThrough")
}

const UNITS: &str = r#"<ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit>
    <ssc:Unit name="s"><ssc:BaseUnit s="1"/></ssc:Unit>
  </ssd:Units>"#;

/// Two PassThroughs a -> b; `a.u` bound to `u` (inline); `a_conn`/`b_conn` the connector
/// types of a.y and b.u, `attrs` and `body` the connection's attributes and content,
/// `extra` more XML in the System.
fn system(u: &str, a_conn: &str, b_conn: &str, attrs: &str, body: &str, extra: &str) -> String {
    let fmu = pass_through();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="pair"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="pair">
    <ssd:Elements>
      <ssd:Component name="a" source="{fmu}">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output">{a_conn}</ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="start"><ssv:Parameters>
            <ssv:Parameter name="u"><ssv:Real value="{u}"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="{fmu}">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input">{b_conn}</ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"{attrs}>{body}</ssd:Connection>
    </ssd:Connections>{extra}
  </ssd:System>
  {UNITS}
  <ssd:DefaultExperiment startTime="0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"#,
        fmu = fmu.display()
    )
}

/// Runs `args` on `file` and returns every b.y value (t_0 included).
fn b_y(dir: &Path, file: &Path, args: &[&str]) -> Vec<f64> {
    let out = dir.join("out.csv");
    let mut all = vec!["run", s(file), "-o", s(&out), "-q", "--columns", "b.y"];
    all.extend_from_slice(args);
    let o = drape(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "time,b.y");
    rows[1..]
        .iter()
        .map(|r| r.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn linear_transformation_gives_factor_times_u_plus_offset_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = write(
        dir.path(),
        "lin.ssd",
        &system(
            "2",
            "<ssc:Real/>",
            "<ssc:Real/>",
            "",
            r#"<ssc:LinearTransformation factor="1.3" offset="50"/>"#,
            "",
        ),
    );
    let y = b_y(dir.path(), &ssd, &[]);
    assert_eq!(y.len(), 6);
    for v in &y {
        assert_eq!(v.to_bits(), (1.3f64 * 2.0 + 50.0).to_bits());
    }
    assert_eq!(y[0], 52.6);
    // Jacobi too (one step late, the same constant)
    assert!(b_y(dir.path(), &ssd, &["--jacobi"])[1..]
        .iter()
        .all(|v| *v == 52.6));
}

#[test]
fn km_to_m_is_converted_and_suppress_unit_conversion_passes_the_number() {
    let dir = tempfile::tempdir().unwrap();
    let km = r#"<ssc:Real unit="km"/>"#;
    let m = r#"<ssc:Real unit="m"/>"#;
    let ssd = write(dir.path(), "u.ssd", &system("2", km, m, "", "", ""));
    assert!(b_y(dir.path(), &ssd, &[]).iter().all(|v| *v == 2000.0));
    let ssd = write(
        dir.path(),
        "s.ssd",
        &system("2", km, m, r#" suppressUnitConversion="true""#, "", ""),
    );
    assert!(b_y(dir.path(), &ssd, &[]).iter().all(|v| *v == 2.0));
    // the unit conversion first, then the linear transformation (SSP 1.0 §4.5.2.1)
    let ssd = write(
        dir.path(),
        "ul.ssd",
        &system(
            "2",
            km,
            m,
            "",
            r#"<ssc:LinearTransformation factor="1.3" offset="50"/>"#,
            "",
        ),
    );
    assert!(b_y(dir.path(), &ssd, &[]).iter().all(|v| *v == 2650.0));
    // units of different quantities: refused naming the connection and both units
    let ssd = write(
        dir.path(),
        "bad.ssd",
        &system("2", km, r#"<ssc:Real unit="s"/>"#, "", "", ""),
    );
    let o = drape(&["check", s(&ssd)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("connection a.y -> b.u: unit mismatch, \"km\" -> \"s\": \"km\" is m and \"s\" is s: different quantities"),
        "{out}"
    );
}

#[test]
fn an_ssv_value_with_a_unit_is_converted_to_the_variable_s_unit() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "a.ssv",
        r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="file">
  <ssv:Parameters><ssv:Parameter name="u"><ssv:Real value="2.5" unit="km"/></ssv:Parameter></ssv:Parameters>
  <ssv:Units><ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit></ssv:Units>
</ssv:ParameterSet>"#,
    );
    // a.u is unitless in the FMU: its connector gives it the unit m.
    let text = system("0", "<ssc:Real/>", "<ssc:Real/>", "", "", "").replace(
        r#"<ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="start"><ssv:Parameters>
            <ssv:Parameter name="u"><ssv:Real value="0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding>"#,
        r#"<ssd:ParameterBinding source="a.ssv"/>"#,
    );
    let with_unit = text.replace(
        r#"<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>"#,
        r#"<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector><ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>"#,
    );
    let ssd = write(dir.path(), "v.ssd", &with_unit);
    assert!(b_y(dir.path(), &ssd, &[]).iter().all(|v| *v == 2500.0));
    let o = drape(&["run", s(&ssd), "-o", s(&dir.path().join("h.csv")), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("h.csv")).unwrap();
    assert!(csv.contains("# start a.u: 2500 ["), "{csv}");
    // without a unit for a.u drape cannot tell what to convert to: refused
    let ssd = write(dir.path(), "n.ssd", &text);
    let o = drape(&["check", s(&ssd)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("a.u: the value is in unit \"km\", but the variable has no unit"),
        "{out}"
    );
}

#[test]
fn signal_dictionaries_and_misfit_transformations_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = write(
        dir.path(),
        "d.ssd",
        &system(
            "1",
            "<ssc:Real/>",
            "<ssc:Real/>",
            "",
            "",
            r#"<ssd:SignalDictionaries><ssd:SignalDictionary name="bus" source="bus.ssb"/></ssd:SignalDictionaries>"#,
        ),
    );
    let out = dir.path().join("x.csv");
    for args in [vec!["check", s(&ssd)], vec!["run", s(&ssd), "-o", s(&out)]] {
        let o = drape(&args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        // run says it on stderr; check lists it among the file's problems.
        let e = stderr(&o) + &String::from_utf8_lossy(&o.stdout);
        assert!(
            e.contains("d.ssd: the <ssd:SignalDictionaries> of system \"pair\"")
                && e.contains("is not supported by drape"),
            "{e}"
        );
    }
    // a bound name that is no variable of the FMU (SSP 1.0 §5.2.3 would ignore it)
    let ssd = write(
        dir.path(),
        "n.ssd",
        &system("1", "<ssc:Real/>", "<ssc:Real/>", "", "", "").replace(
            r#"<ssv:Parameter name="u">"#,
            r#"<ssv:Parameter name="nope">"#,
        ),
    );
    let o = drape(&["check", s(&ssd)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert!(
        out.contains("component \"a\" has no variable \"nope\""),
        "{out}"
    );
    // a Boolean mapping on Reals
    let ssd = write(
        dir.path(),
        "b.ssd",
        &system(
            "1",
            "<ssc:Real/>",
            "<ssc:Real/>",
            "",
            r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation>"#,
            "",
        ),
    );
    let o = drape(&["check", s(&ssd)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("connection a.y -> b.u: the <ssc:BooleanMappingTransformation> is valid between Boolean connectors only; a.y is Real and b.u is Real"),
        "{out}"
    );
}

fn write_ssp(path: &Path, entries: &[(&str, &str)]) {
    use std::io::Write;
    let mut w = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, text) in entries {
        w.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        w.write_all(text.as_bytes()).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn ssd_and_parameter_set_are_chosen_inside_an_ssp() {
    let dir = tempfile::tempdir().unwrap();
    // Two parameter sets, "low" (a.u = 1) and "high" (a.u = 5), in two bindings.
    let two_sets = |factor: &str, name: &str| {
        system(
            "1",
            "<ssc:Real/>",
            "<ssc:Real/>",
            "",
            &format!(r#"<ssc:LinearTransformation factor="{factor}"/>"#),
            "",
        )
        .replace(
            r#"version="1.0" name="pair""#,
            &format!(r#"version="1.0" name="{name}""#),
        )
        .replace(r#"name="start">"#, r#"name="low">"#)
        .replace(
            "</ssd:ParameterBindings>",
            r#"<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="high"><ssv:Parameters><ssv:Parameter name="u"><ssv:Real value="5"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#,
        )
    };
    let ssp = dir.path().join("two.ssp");
    write_ssp(
        &ssp,
        &[
            ("SystemStructure.ssd", &two_sets("1", "default")),
            ("Variant.ssd", &two_sets("3", "tripled")),
        ],
    );
    // Without a choice the two sets bind a.u twice: refused, naming the sets.
    let o = drape(&["check", s(&ssp)]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stdout);
    assert!(
        e.contains("choose one with --parameter-set NAME (sets: low, high)"),
        "{e}"
    );
    let d = dir.path();
    assert!(b_y(d, &ssp, &["--parameter-set", "low"])
        .iter()
        .all(|v| *v == 1.0));
    assert!(b_y(d, &ssp, &["--parameter-set", "high"])
        .iter()
        .all(|v| *v == 5.0));
    for variant in ["Variant", "Variant.ssd", "tripled"] {
        let y = b_y(d, &ssp, &["--ssd", variant, "--parameter-set", "high"]);
        assert!(y.iter().all(|v| *v == 15.0), "{variant}: {y:?}");
    }
    // The CSV header records the choice.
    let out = dir.path().join("h.csv");
    let o = drape(&[
        "run",
        s(&ssp),
        "--ssd",
        "tripled",
        "--parameter-set",
        "high",
        "-o",
        s(&out),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(
        csv.contains("# ssd: Variant.ssd\n# parameter_set: high\n# algorithm:"),
        "{csv}"
    );
    let o = drape(&[
        "check",
        s(&ssp),
        "--ssd",
        "Variant",
        "--parameter-set",
        "low",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Unknown names list what there is.
    let o = drape(&["check", s(&ssp), "--parameter-set", "medium"]);
    assert!(
        stderr(&o).contains("no parameter set is named \"medium\" (parameter sets: low, high)"),
        "{}",
        stderr(&o)
    );
    let o = drape(&["check", s(&ssp), "--ssd", "Other"]);
    assert!(
        stderr(&o).contains(
            "no system structure \"Other\" in the archive (its .ssd files: SystemStructure.ssd, Variant.ssd)"
        ),
        "{}",
        stderr(&o)
    );
    // Refused for a single FMU, where they would mean nothing.
    let o = drape(&["check", s(&pass_through()), "--parameter-set", "low"]);
    assert_eq!(o.status.code(), Some(1));
    // inspect lists the .ssd files, the components and the parameter sets.
    let o = drape(&["inspect", s(&ssp), "--ssd", "Variant"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("2 system structure file(s): SystemStructure.ssd, Variant.ssd"),
        "{out}"
    );
    assert!(out.contains("system \"tripled\" (Variant.ssd):"), "{out}");
    assert!(out.contains("parameter sets: low, high"), "{out}");
    let a = out
        .lines()
        .find(|l| l.trim_start().starts_with("a "))
        .unwrap();
    assert!(
        a.contains("PassThrough.fmu") && a.ends_with("low, high"),
        "{a}"
    );
    let o = drape(&["inspect", "--json", s(&ssp)]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["ssd"], "SystemStructure.ssd");
    assert_eq!(j["parameter_sets"], serde_json::json!(["low", "high"]));
    assert_eq!(j["components"][1]["parameter_sets"], serde_json::json!([]));
}
