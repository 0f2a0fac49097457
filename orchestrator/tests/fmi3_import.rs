//! FMI 3.0 import with a real binary: `tests/foreign3/counter3.c` (our own small FMI 3.0
//! Co-Simulation FMU) is compiled with `cc` (or `$CC`) and packed here, then inspected,
//! checked and run alone, stepped by the master beside a mock under both algorithms, and
//! run in an SSP system with drape's FMI 2.0 PassThrough.

mod common;

use drape::fmu::{Fmu, InstanceOptions};
use drape::mock::MockBuilder;
use drape::observer::MemoryObserver;
use drape::ssp::{ConnectionSpec, Endpoint};
use drape::{Algorithm, ComponentSetup, Master, MasterOptions};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const TOKEN: &str = "{c0a7e3-counter3-1}";

fn source_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/foreign3")
}

/// Builds Counter3.fmu once per test binary (in a directory kept until the process ends).
fn counter3() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let so = dir.join("Counter3.so");
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        let ok = std::process::Command::new(cc)
            .args(["-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Werror"])
            .args(["-fvisibility=hidden", &format!("-DMODEL_TOKEN=\"{TOKEN}\"")])
            .arg(source_dir().join("counter3.c"))
            .arg("-o")
            .arg(&so)
            .status()
            .unwrap();
        assert!(ok.success(), "compiling counter3.c failed");
        let fmu = dir.join("Counter3.fmu");
        let mut z = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        let files = [
            (
                "modelDescription.xml",
                source_dir().join("Counter3/modelDescription.xml"),
            ),
            ("binaries/x86_64-linux/Counter3.so", so),
        ];
        for (name, path) in files {
            z.start_file(name, opts).unwrap();
            std::io::Write::write_all(&mut z, &std::fs::read(path).unwrap()).unwrap();
        }
        z.finish().unwrap();
        fmu
    })
}

fn ep(c: &str, v: &str) -> Endpoint {
    Endpoint {
        component: c.into(),
        variable: v.into(),
    }
}

#[test]
fn inspect_and_check_read_an_fmi3_fmu() {
    let fmu = common::path_str(counter3());
    let o = common::drape(&["inspect", fmu]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        out.contains(&format!("token:      {TOKEN} (FMI 3.0)")),
        "{out}"
    );
    for row in ["y32 ", "Float32", "UInt8", "Int64", "mode ", "1 (slow)"] {
        assert!(out.contains(row), "{row}: {out}");
    }
    let o = common::drape(&["check", fmu]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let o = common::drape(&["inspect", "--json", fmu]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["modelDescription"]["instantiationToken"], TOKEN);
    assert_eq!(
        doc["modelDescription"]["modelVariables"][5]["type"],
        "Float32"
    );
}

/// Every type crosses: y = Σ k·u·h, counts in Int32, Int64, UInt8, Boolean, the String and
/// Enumeration echoed; a String parameter and an Enumeration input set by name.
#[test]
fn run_of_an_fmi3_fmu_sets_and_reads_every_scalar_type() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.csv");
    let o = common::drape(&[
        "run", common::path_str(counter3()), "-q", "-o", common::path_str(&out),
        "--set", "Counter3.u=2", "--set", "Counter3.k=0.5", "--set", "Counter3.name=hello",
        "--set", "Counter3.mode=fast", "--columns",
        "Counter3.y,Counter3.y32,Counter3.count,Counter3.big,Counter3.small,Counter3.odd,Counter3.mode_out",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let csv = common::Csv::read(&out);
    assert_eq!(csv.rows.len(), 11);
    let mut y = 0.0f64;
    for (k, row) in csv.rows.iter().enumerate().skip(1) {
        y += 0.5 * 2.0 * 0.1;
        let n = k as f64;
        let want = [y, f64::from(y as f32), n, 3e6 * n, n, (k % 2) as f64, 2.0];
        assert_eq!(row[1..], want, "row {k}");
    }
    // Not selected as a column, the String output is in the full run's header-free CSV.
    let all = dir.path().join("all.csv");
    let o = common::drape(&[
        "run",
        common::path_str(counter3()),
        "-q",
        "-o",
        common::path_str(&all),
        "--set",
        "Counter3.name=hello",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = std::fs::read_to_string(&all).unwrap();
    assert!(text.contains("\"hello\""), "{text}");
}

#[test]
fn terminate_simulation_ends_the_run_cleanly_at_the_last_successful_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    let o = common::drape(&[
        "run",
        common::path_str(counter3()),
        "-q",
        "-o",
        common::path_str(&out),
        "--set",
        "Counter3.u=1",
        "--set",
        "Counter3.stop_at=0.45",
        "--columns",
        "Counter3.count",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let csv = common::Csv::read(&out);
    assert_eq!(csv.status(), "# status: terminated by Counter3 at t = 0.45");
    let err = common::stderr(&o);
    assert!(
        err.contains("ended the simulation at t = 0.45 s (terminateSimulation)"),
        "{err}"
    );
    let last = csv.rows.last().unwrap();
    assert_eq!(last[..], [0.45, 5.0]);
    assert_eq!(csv.rows.len(), 6, "t = 0 … 0.4, then the row at 0.45");
}

/// The integer columns of a result CSV, read from their text (exact at any width).
fn int_columns(path: &Path, names: &[&str]) -> Vec<Vec<i64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    at.iter()
        .map(|&j| rows.iter().map(|r| r[j].parse().unwrap()).collect())
        .collect()
}

/// Int64 values beyond 32 bits are carried at full width: big = 3e6 · count passes 2^31 at
/// step 716 and is recorded exactly, as is an Int64 input and a UInt64 one set beyond 32 bits.
#[test]
fn an_int64_beyond_32_bits_is_recorded_exactly_and_bad_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.csv");
    let o = common::drape(&[
        "run",
        common::path_str(counter3()),
        "-q",
        "-o",
        common::path_str(&out),
        "--stop-time",
        "100",
        "--set",
        "Counter3.offset=5000000000",
        "--set",
        "Counter3.wide=9000000000000000000",
        "--set",
        "Counter3.tiny=255",
        "--columns",
        "Counter3.count,Counter3.big,Counter3.wide,Counter3.tiny",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let cols = int_columns(
        &out,
        &[
            "Counter3.count",
            "Counter3.big",
            "Counter3.wide",
            "Counter3.tiny",
        ],
    );
    let (count, big) = (&cols[0], &cols[1]);
    assert_eq!(count.len(), 1001);
    assert_eq!(*count.last().unwrap(), 1000);
    for (c, b) in count.iter().zip(big) {
        assert_eq!(*b, 3_000_000 * c + 5_000_000_000, "count {c}");
    }
    assert!(cols[2].iter().all(|&w| w == 9_000_000_000_000_000_000));
    assert!(cols[3].iter().all(|&t| t == 255));
    // Without the offset, the last value is 3e9, beyond i32::MAX.
    let o = common::drape(&[
        "run",
        common::path_str(counter3()),
        "-q",
        "-o",
        common::path_str(&out),
        "--stop-time",
        "100",
        "--columns",
        "Counter3.big",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\n100,3000000000\n"), "{text}");
    let o = common::drape(&[
        "run",
        common::path_str(counter3()),
        "--set",
        "Counter3.nope=1",
    ]);
    assert_eq!(o.status.code(), Some(1));
}

/// A UInt8 input set beyond its type, or a UInt64 beyond drape's 64-bit signed Integers, is
/// refused before the run naming it (never wrapped).
#[test]
fn integers_set_beyond_their_fmi3_type_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    for (set, why) in [
        (
            "Counter3.tiny=256",
            "Counter3.tiny = 256 is outside its declared bounds [0, 255]",
        ),
        (
            "Counter3.tiny=-1",
            "Counter3.tiny = -1 is outside its declared bounds [0, 255]",
        ),
        ("Counter3.wide=9223372036854775808", "Counter3.wide"),
    ] {
        let o = common::drape(&[
            "run",
            common::path_str(counter3()),
            "-q",
            "-o",
            common::path_str(&out),
            "--set",
            set,
        ]);
        let err = common::stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{set}: {err}");
        assert!(err.contains(why), "{set}: {err}");
    }
}

/// fmi2Integer is 32-bit: a value beyond it set into an FMI 2.0 FMU is refused naming the
/// variable and the value; the widest 32-bit value still runs.
#[test]
fn an_fmi2_integer_set_beyond_32_bits_is_refused_naming_it() {
    let fmu = common::fmu("SensorSuite");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let o = common::drape(&[
        "run",
        common::path_str(&fmu),
        "-q",
        "--stop-time",
        "0.1",
        "-o",
        common::path_str(&out),
        "--set",
        "SensorSuite.seed=4294967297",
    ]);
    let err = common::stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("fmi2SetInteger: seed (value reference 100) cannot hold 4294967297, beyond its type fmi2Integer"),
        "{err}"
    );
    let o = common::drape(&[
        "run",
        common::path_str(&fmu),
        "-q",
        "--stop-time",
        "0.1",
        "-o",
        common::path_str(&out),
        "--set",
        "SensorSuite.seed=2147483647",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// An Int64 connection between two FMI 3.0 components keeps full width: a's big (offset by
/// 2^62) feeds b's offset, so b's big is 3e6 · count + a's big of this tick (Gauss-Seidel)
/// or of the tick before (Jacobi), exactly.
#[test]
fn an_int64_connection_between_fmi3_components_keeps_full_width() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(counter3(), dir.path().join("Counter3.fmu")).unwrap();
    let ssd = dir.path().join("pair.ssd");
    std::fs::write(&ssd, PAIR).unwrap();
    for jacobi in [false, true] {
        let out = dir.path().join(format!("p{jacobi}.csv"));
        let mut args = vec![
            "run",
            common::path_str(&ssd),
            "-q",
            "-o",
            common::path_str(&out),
        ];
        args.extend([
            "--set",
            "a.offset=4611686018427387904",
            "--columns",
            "a.big,b.count,b.big",
        ]);
        if jacobi {
            args.push("--jacobi");
        }
        let o = common::drape(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let cols = int_columns(&out, &["a.big", "b.count", "b.big"]);
        let (a, count, b) = (&cols[0], &cols[1], &cols[2]);
        assert_eq!(a.len(), 11);
        for k in 1..a.len() {
            let seen = if jacobi { a[k - 1] } else { a[k] };
            assert_eq!(
                b[k],
                3_000_000 * count[k] + seen,
                "jacobi={jacobi} tick {k}"
            );
            assert!(b[k] > 1 << 62, "jacobi={jacobi} tick {k}");
        }
    }
}

const PAIR: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="pair">
  <ssd:System name="pair">
    <ssd:Elements>
      <ssd:Component name="a" source="Counter3.fmu"/>
      <ssd:Component name="b" source="Counter3.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="big" endElement="b" endConnector="offset"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:FixedStepAlgorithm xmlns:osp="https://opensimulationplatform.com/SSP/OSPAnnotations" baseStepSize="0.1"/></ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;

fn counter_and_source(algorithm: Algorithm) -> Vec<(f64, f64)> {
    let fmu = Fmu::open(counter3()).unwrap();
    let c = fmu
        .instantiate_slave("c", &InstanceOptions::default())
        .unwrap();
    let src = MockBuilder::new("Src").output("u", 0.0).build(|io, t, h| {
        io.set_real("u", 0.5 * (t + h));
        Ok(())
    });
    let mut master = Master::new(
        vec![
            ComponentSetup::new("c", c),
            ComponentSetup::new("src", Box::new(src)),
        ],
        &[ConnectionSpec {
            from: ep("src", "u"),
            to: ep("c", "u"),
            delayed: false,
            ..ConnectionSpec::default()
        }],
        MasterOptions {
            algorithm,
            ..MasterOptions::default()
        },
    )
    .unwrap();
    let mut obs = MemoryObserver::new();
    master.run(30, &mut [&mut obs]).unwrap();
    let rec = obs.into_recording();
    let (y, u) = (rec.column("c.y").unwrap(), rec.column("src.u").unwrap());
    y.iter().copied().zip(u.iter().copied()).collect()
}

/// The master steps an FMI 3.0 slave as any other: under Gauss-Seidel it sees the source's
/// output of the same tick, under Jacobi the one before.
#[test]
fn the_master_steps_an_fmi3_slave_under_both_algorithms() {
    for (algorithm, lag) in [(Algorithm::GaussSeidel, 0), (Algorithm::Jacobi, 1)] {
        let rows = counter_and_source(algorithm);
        let mut y = 0.0f64;
        for k in 1..rows.len() {
            let seen = if k > lag { rows[k - lag].1 } else { 0.0 };
            y += seen * 0.1;
            assert_eq!(rows[k].0, y, "{algorithm:?} tick {k}");
        }
    }
}

/// An SSP system of an FMI 2.0 and an FMI 3.0 component: PassThrough (FMI 2.0) feeds the
/// counter (FMI 3.0); the counter's output feeds PassThrough back through a delayed
/// connection. Under Gauss-Seidel u_c at tick k is PassThrough's y of tick k, which is the
/// counter's y at the end of tick k−1.
#[test]
fn a_system_of_fmi2_and_fmi3_components_runs_with_both_algorithms() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(counter3(), dir.path().join("Counter3.fmu")).unwrap();
    std::fs::copy(
        common::fmu("PassThrough"),
        dir.path().join("PassThrough.fmu"),
    )
    .unwrap();
    let ssd = dir.path().join("mixed.ssd");
    std::fs::write(&ssd, MIXED).unwrap();
    for jacobi in [false, true] {
        let out = dir.path().join(format!("m{jacobi}.csv"));
        let mut args = vec![
            "run",
            common::path_str(&ssd),
            "-q",
            "-o",
            common::path_str(&out),
        ];
        args.extend(["--set", "c.k=1", "--set", "p.u=1", "--columns", "c.y,p.y"]);
        if jacobi {
            args.push("--jacobi");
        }
        let o = common::drape(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let csv = common::Csv::read(&out);
        let (cy, py) = (csv.column("c.y"), csv.column("p.y"));
        assert_eq!(csv.rows.len(), 11);
        for k in 1..csv.rows.len() {
            // The counter integrates what PassThrough passed on in this tick (GS) or the
            // tick before (Jacobi); PassThrough's y is its input of its last step.
            let u = if jacobi { py[k - 1] } else { py[k] };
            assert_eq!(cy[k], cy[k - 1] + u * 0.1, "jacobi={jacobi} tick {k}");
        }
        // The loop closes: PassThrough passes the counter's delayed output on.
        assert_eq!(py[3], cy[2], "jacobi={jacobi}");
    }
}

const MIXED: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="mixed">
  <ssd:System name="mixed">
    <ssd:Elements>
      <ssd:Component name="p" source="PassThrough.fmu"/>
      <ssd:Component name="c" source="Counter3.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="p" startConnector="y" endElement="c" endConnector="u"/>
      <ssd:Connection startElement="c" startConnector="y" endElement="p" endConnector="u">
        <ssd:Annotations><ssc:Annotation type="com.drape.delay"/></ssd:Annotations>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:FixedStepAlgorithm xmlns:osp="https://opensimulationplatform.com/SSP/OSPAnnotations" baseStepSize="0.1"/></ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;

/// The instantiationToken of the XML is what fmi3InstantiateCoSimulation gets: a binary that
/// refuses it is refused by `drape check`, with the FMU's (plain-text) log message.
#[test]
fn a_wrong_instantiation_token_is_refused_with_the_fmu_s_log() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("Counter3.fmu");
    common::edited_fmu(counter3(), &bad, |md| md.replace(TOKEN, "{another}"));
    let o = common::drape(&["check", common::path_str(&bad)]);
    assert_eq!(o.status.code(), Some(1));
    let out = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        common::stderr(&o)
    );
    assert!(
        out.contains("fmi3InstantiateCoSimulation returned NULL"),
        "{out}"
    );
    assert!(out.contains("instantiationToken"), "{out}");
    assert!(
        out.contains("wrong instantiationToken, or event mode"),
        "{out}"
    );
}

/// drape's own Vehicle built as FMI 3.0 (`target/fmus/fmi3/Vehicle.fmu`, which `cargo xtask
/// fmus` packages from the same cdylib) in the shipped system beside the three FMI 2.0 FMUs gives the FMI 2.0
/// system's CSV bit for bit: every row and every parameter line; only the Vehicle's FMU
/// line (path, token, hash) and the system's path and hash differ.
#[test]
fn the_auv_system_with_an_fmi3_vehicle_equals_the_fmi2_system_bit_for_bit() {
    common::fmu("fmi3/Vehicle");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::auv_system()).unwrap();
    let moved = text.replace(
        "../target/fmus/",
        &format!("{}/", common::fmu_dir().display()),
    );
    let ssd2 = dir.path().join("auv.ssd");
    std::fs::write(&ssd2, &moved).unwrap();
    let ssd3 = dir.path().join("auv_fmi3_vehicle.ssd");
    std::fs::write(&ssd3, moved.replace("/Vehicle.fmu", "/fmi3/Vehicle.fmu")).unwrap();
    let run = |ssd: &Path, out: &Path| {
        let o = common::drape(&[
            "run",
            common::path_str(ssd),
            "-q",
            "--stop-time",
            "200",
            "-o",
            common::path_str(out),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        std::fs::read_to_string(out).unwrap()
    };
    let a = run(&ssd2, &dir.path().join("fmi2.csv"));
    let b = run(&ssd3, &dir.path().join("fmi3.csv"));
    let kept = |csv: &str| -> Vec<String> {
        csv.lines()
            .filter(|l| {
                !l.starts_with("# system")
                    && !l.starts_with("# component vehicle:")
                    && !l.starts_with("# drape_version")
            })
            .map(str::to_string)
            .collect()
    };
    let (a, b) = (kept(&a), kept(&b));
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "line {i}");
    }
}

/// The committed FMI 3.0 system (`systems/auv_survey_fmi3.ssd`, all four FMUs in FMI 3.0) and
/// the mixed one (`systems/auv_survey_mixed.ssd`, an FMI 3.0 Vehicle beside three FMI 2.0
/// FMUs) are `auv_survey.ssd` with only their `source` paths and header comment changed, and
/// `drape run` of each, at the system's own stop time, gives the FMI 2.0 system's CSV bit for
/// bit under Gauss–Seidel and Jacobi: every row and every parameter line (only the system and
/// component lines, which name the files, differ).
#[test]
fn the_committed_fmi3_and_mixed_systems_reproduce_the_fmi2_csv_bit_for_bit() {
    common::fmu("fmi3/Vehicle");
    let base = common::auv_system();
    let systems = base.parent().unwrap();
    let fmi2 = std::fs::read_to_string(&base).unwrap();
    let without_comment = |text: &str| -> String {
        let (head, rest) = text.split_once('\n').unwrap();
        let rest = rest.strip_prefix("<!--").expect("a header comment");
        let (_, body) = rest.split_once("-->\n").unwrap();
        format!("{head}\n{body}")
    };
    let fmi3_text = std::fs::read_to_string(systems.join("auv_survey_fmi3.ssd")).unwrap();
    let mixed_text = std::fs::read_to_string(systems.join("auv_survey_mixed.ssd")).unwrap();
    assert_eq!(
        without_comment(&fmi3_text),
        fmi2.replace("source=\"../target/fmus/", "source=\"../target/fmus/fmi3/")
    );
    assert_eq!(
        without_comment(&mixed_text),
        fmi2.replace(
            "source=\"../target/fmus/Vehicle.fmu\"",
            "source=\"../target/fmus/fmi3/Vehicle.fmu\""
        )
    );
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, jacobi: bool| -> Vec<String> {
        let ssd = systems.join(name);
        let out = dir.path().join(format!("{name}-{jacobi}.csv"));
        let mut args = vec![
            "run",
            common::path_str(&ssd),
            "-q",
            "-o",
            common::path_str(&out),
        ];
        if jacobi {
            args.push("--jacobi");
        }
        let o = common::drape(&args);
        assert!(o.status.success(), "{name}: {}", common::stderr(&o));
        let csv = std::fs::read_to_string(&out).unwrap();
        assert!(
            name == "auv_survey.ssd" || csv.contains("/fmi3/Vehicle.fmu"),
            "{name} must run the FMI 3.0 Vehicle"
        );
        // The FMI 3.0 Planner and SensorSuite have a structural parameter each (their array
        // parameters' length, start 0) that FMI 2.0 has not: its provenance line is the only
        // other difference.
        let fmi3_only = ["planner.prior_map_n:", "sensors.seafloor_n:"];
        csv.lines()
            .filter(|l| !l.starts_with("# system") && !l.starts_with("# component "))
            .filter(|l| {
                !fmi3_only
                    .iter()
                    .any(|p| l.starts_with(&format!("# parameter {p} 0 ")))
            })
            .map(str::to_string)
            .collect()
    };
    for jacobi in [false, true] {
        let a = run("auv_survey.ssd", jacobi);
        assert!(a.len() > 10_000, "the whole default run: {} lines", a.len());
        for name in ["auv_survey_fmi3.ssd", "auv_survey_mixed.ssd"] {
            let b = run(name, jacobi);
            assert_eq!(a.len(), b.len(), "{name}");
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x, y, "{name} (jacobi: {jacobi}) line {i}");
            }
        }
    }
}

/// `drape run Counter3.fmu -q -o <out> ARGS` (exit status and stderr returned).
fn run_counter(out: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["run", common::path_str(counter3()), "-q"];
    all.extend(["-o", common::path_str(out)]);
    all.extend(args);
    common::drape(&all)
}

/// `--set Counter3.w="…"` sets the whole array (n, which nothing else sets, follows its
/// length, in Configuration Mode: the FMU refuses n anywhere else), `--columns Counter3.yv`
/// records every element, 1-based, and each is w[i]·y as the FMU computes it.
#[test]
fn an_fmi3_array_is_set_whole_and_recorded_element_by_element() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.csv");
    let w = [0.5, -1.0, 2.0, 4.0];
    let o = run_counter(
        &out,
        &[
            "--set",
            "Counter3.u=1",
            "--set",
            "Counter3.w=0.5 -1 2 4",
            "--columns",
            "Counter3.y,Counter3.yv,Counter3.n,Counter3.w,Counter3.configured",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let csv = common::Csv::read(&out);
    let names: Vec<String> = (1..=4).map(|i| format!("Counter3.yv[{i}]")).collect();
    assert_eq!(csv.names[2..6], names[..]);
    let y = csv.column("Counter3.y");
    assert_eq!(y.len(), 11);
    assert!((y[10] - 1.0).abs() < 1e-12, "{}", y[10]);
    for (i, wi) in w.iter().enumerate() {
        let yv = csv.column(&names[i]);
        for k in 0..y.len() {
            assert_eq!(yv[k], wi * y[k], "yv[{}] row {k}", i + 1);
        }
    }
    // n as inferred, and as the FMU reads it back after initialization; w likewise.
    for line in [
        "# parameter Counter3.n: 4 [inferred from --set Counter3.w]",
        "# value Counter3.n: 4",
        "# parameter Counter3.w[4]: 4 [--set]",
        "# value Counter3.w[2]: -1",
        "# value Counter3.w[4]: 4",
    ] {
        assert!(
            csv.comments.iter().any(|c| c == line),
            "{line}: {:?}",
            csv.comments
        );
    }
    // A new length is set in Configuration Mode, once; the start length needs none.
    assert_eq!(csv.column("Counter3.configured")[10], 1.0);
    let same = dir.path().join("same.csv");
    let o = run_counter(
        &same,
        &[
            "--set",
            "Counter3.w=7 8 9",
            "--columns",
            "Counter3.yv,Counter3.configured",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let same = common::Csv::read(&same);
    assert_eq!(same.column("Counter3.configured")[10], 0.0);
    assert!(
        same.comments
            .iter()
            .any(|c| c == "# parameter Counter3.n: 3 [start value]"),
        "{:?}",
        same.comments
    );
    assert!(
        same.comments
            .iter()
            .any(|c| c == "# parameter Counter3.w[3]: 9 [--set]"),
        "{:?}",
        same.comments
    );
    // A set file takes the array comma-separated; the default columns hold every element.
    let set = dir.path().join("w.set");
    std::fs::write(&set, "Counter3.n=2\nCounter3.w=3,5\nCounter3.u=2\n").unwrap();
    let all = dir.path().join("all.csv");
    let o = run_counter(&all, &["--set-file", common::path_str(&set)]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = std::fs::read_to_string(&all).unwrap();
    let header = text.lines().find(|l| l.starts_with("time,")).unwrap();
    assert!(
        header.ends_with(",Counter3.yv[1],Counter3.yv[2]"),
        "{header}"
    );
    let last = text.lines().rfind(|l| !l.starts_with('#')).unwrap();
    let last: Vec<&str> = last.split(',').collect();
    let y: f64 = last[1].parse().unwrap();
    let yv: Vec<f64> = last[last.len() - 2..]
        .iter()
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(yv, [3.0 * y, 5.0 * y]);
}

/// A structural parameter the run sets sizes the array: a `--set` of another length is
/// refused naming both, one element may be set and recorded alone, and an element beyond
/// the size is refused with it.
#[test]
fn an_fmi3_array_s_structural_parameter_is_honoured_and_conflicts_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.csv");
    let o = run_counter(
        &out,
        &["--set", "Counter3.n=3", "--set", "Counter3.w=1 2 3 4"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    let err = common::stderr(&o);
    for part in [
        "Counter3.w takes 3 value(s)",
        "Counter3.n = 3",
        "4 were given",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    // Without n the start (3) sizes a fixed-length --set just as well: 2 values are refused.
    let o = run_counter(&out, &["--set", "Counter3.w=1 2", "--set", "Counter3.n=3"]);
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    // n = 5: the fifth element exists, w[2] alone is set, both are columns.
    let o = run_counter(
        &out,
        &[
            "--set",
            "Counter3.n=5",
            "--set",
            "Counter3.w[2]=7",
            "--set",
            "Counter3.u=1",
            "--columns",
            "Counter3.y,Counter3.yv[2],Counter3.yv[5],Counter3.w[2]",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let csv = common::Csv::read(&out);
    assert_eq!(
        csv.names,
        ["time", "Counter3.y", "Counter3.yv[2]", "Counter3.yv[5]"]
    );
    let (y, yv2, yv5) = (
        csv.column("Counter3.y"),
        csv.column("Counter3.yv[2]"),
        csv.column("Counter3.yv[5]"),
    );
    for k in 0..y.len() {
        // w starts 1 2 … n in the FMU; w[2] was set to 7.
        assert_eq!((yv2[k], yv5[k]), (7.0 * y[k], 5.0 * y[k]), "row {k}");
    }
    assert!(csv.comments.iter().any(|c| c == "# value Counter3.w[2]: 7"));
    let o = run_counter(&out, &["--set", "Counter3.w[4]=1"]);
    assert_eq!(o.status.code(), Some(1));
    let err = common::stderr(&o);
    assert!(err.contains("has 3 element(s) in this run"), "{err}");
}

#[test]
fn inspect_and_check_show_fmi3_arrays_with_their_dimensions() {
    let fmu = common::path_str(counter3());
    let o = common::drape(&["inspect", fmu]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let w = out.lines().find(|l| l.starts_with("w ")).unwrap();
    assert!(w.contains("Float64[n=3]") && w.ends_with("1 2 3"), "{w}");
    assert!(
        !out.contains("unsupported") && !out.contains("not usable"),
        "{out}"
    );
    let o = common::drape(&["inspect", "--json", fmu]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let effective = doc["effective"].as_array().unwrap();
    let yv = effective.iter().find(|v| v["name"] == "yv").unwrap();
    assert_eq!(
        yv["dimensions"],
        serde_json::json!([{ "size": 3, "valueReference": 14, "variable": "n" }])
    );
    assert_eq!(
        yv["elements"],
        serde_json::json!(["yv[1]", "yv[2]", "yv[3]"])
    );
    assert!(effective.iter().all(|v| v.get("unsupported").is_none()));
    let o = common::drape(&["check", fmu]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// Connections carry scalars: an array, or one of its elements, at either end is refused.
#[test]
fn connections_to_fmi3_arrays_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(counter3(), dir.path().join("Counter3.fmu")).unwrap();
    std::fs::copy(
        common::fmu("PassThrough"),
        dir.path().join("PassThrough.fmu"),
    )
    .unwrap();
    for end in ["yv", "yv[1]"] {
        let ssd = dir.path().join("arr.ssd");
        let text = MIXED.replace(
            r#"startElement="c" startConnector="y""#,
            &format!(r#"startElement="c" startConnector="{end}""#),
        );
        std::fs::write(&ssd, text).unwrap();
        let o = common::drape(&["check", common::path_str(&ssd)]);
        assert_eq!(o.status.code(), Some(1), "{end}");
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            common::stderr(&o)
        );
        assert!(
            all.contains(&format!("c.{end} is an"))
                && all.contains("drape does not connect FMI 3.0 arrays"),
            "{end}: {all}"
        );
    }
}

/// fmi3Error and fmi3Fatal mid-run end the run as FMI 2.0's do: exit 3, a message naming
/// the component, the time and the FMI 3.0 status, the rows before kept in `.partial`.
#[test]
fn fmi3_error_and_fatal_mid_run_fail_naming_them_and_keep_the_rows() {
    for (kind, status) in [("error", "fmi3Error"), ("fatal", "fmi3Fatal")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("f.csv");
        let o = run_counter(
            &out,
            &[
                "--set",
                "Counter3.u=1",
                "--set",
                "Counter3.fail_at=0.35",
                "--set",
                &format!("Counter3.fail_kind={kind}"),
                "--columns",
                "Counter3.count",
            ],
        );
        assert_eq!(o.status.code(), Some(3), "{}", common::stderr(&o));
        let err = common::stderr(&o);
        for part in [
            "component \"Counter3\" failed at t = 0.3 s (tick 3) during fmi3DoStep",
            &format!("fmi3DoStep returned {status}"),
            &format!("fail_at passed (fail_kind = {kind})"),
            "f.csv.partial holds 4 rows (t0 and 3 completed steps)",
        ] {
            assert!(err.contains(part), "{kind}: {part}: {err}");
        }
        assert!(!out.exists());
        let csv = common::Csv::read(&dir.path().join("f.csv.partial"));
        assert_eq!(csv.column("Counter3.count"), [0.0, 1.0, 2.0, 3.0], "{kind}");
        assert!(
            csv.status()
                .starts_with("# status: failed after 3 completed steps"),
            "{kind}: {}",
            csv.status()
        );
    }
}

/// fmi3Discard: without `--retry-discard` the run fails naming it; with it the master
/// restores the FMU state (fmi3GetFMUState / fmi3SetFMUState) and redoes the step as two
/// halves, which pass (the FMU counts both); when halves are still too long, it fails.
#[test]
fn an_fmi3_discard_is_retried_with_retry_discard_and_fails_without() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.csv");
    let base = [
        "--set",
        "Counter3.u=1",
        "--set",
        "Counter3.fail_at=0.35",
        "--columns",
        "Counter3.count,Counter3.y",
    ];
    let o = run_counter(&out, &base);
    assert_eq!(o.status.code(), Some(3), "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.contains(
            "failed at t = 0.3 s (tick 3) during fmi3DoStep: fmi3DoStep returned fmi3Discard"
        ),
        "{err}"
    );
    let mut retry = base.to_vec();
    retry.extend(["--retry-discard", "1"]);
    let o = run_counter(&out, &retry);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let csv = common::Csv::read(&out);
    assert_eq!(csv.status(), "# status: completed (10 steps)");
    let count = csv.column("Counter3.count");
    assert_eq!(
        count,
        [0.0, 1.0, 2.0, 3.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0]
    );
    let y = csv.column("Counter3.y");
    for (k, yk) in y.iter().enumerate() {
        assert!((yk - 0.1 * k as f64).abs() < 1e-12, "row {k}: {yk}");
    }
    retry.extend(["--set", "Counter3.fail_h=0.01"]);
    let o = run_counter(&out, &retry);
    assert_eq!(o.status.code(), Some(3), "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.contains(
            "fmi3DoStep (still discarded after halving the step): fmi3DoStep returned fmi3Discard"
        ),
        "{err}"
    );
}

const TWO_COUNTERS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="two">
  <ssd:System name="two">
    <ssd:Elements>
      <ssd:Component name="a" source="FMU.fmu"/>
      <ssd:Component name="b" source="FMU.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"#;

/// Two components of one FMI 3.0 FMU size their arrays each for itself (one unpacked copy,
/// two instances, two sizes), and `canBeInstantiatedOnlyOncePerProcess` gives each
/// component its own copy, as for FMI 2.0.
#[test]
fn components_of_one_fmi3_fmu_size_their_arrays_apart_and_once_per_process_is_honoured() {
    let dir = tempfile::tempdir().unwrap();
    let once = dir.path().join("once");
    let shared = dir.path().join("shared");
    for d in [&once, &shared] {
        std::fs::create_dir(d).unwrap();
        std::fs::write(d.join("two.ssd"), TWO_COUNTERS).unwrap();
    }
    std::fs::copy(counter3(), shared.join("FMU.fmu")).unwrap();
    common::edited_fmu(counter3(), &once.join("FMU.fmu"), |x| {
        x.replacen(
            "<CoSimulation",
            r#"<CoSimulation canBeInstantiatedOnlyOncePerProcess="true""#,
            1,
        )
    });
    for (d, is_shared) in [(&shared, true), (&once, false)] {
        let ssd = d.join("two.ssd");
        let system = drape::System::load(&ssd, &drape::LoadOptions::default()).unwrap();
        let (a, b) = (&system.components[0].fmu, &system.components[1].fmu);
        assert_eq!(a.unzip_dir() == b.unzip_dir(), is_shared, "{}", d.display());
        let config = drape::RunConfig::default()
            .set("a.u", "1")
            .set("a.w", "1 2")
            .set("b.w", "1,2,3,4");
        let rec = system.run_in_memory(&config).unwrap();
        let (ay, by) = (rec.column("a.y").unwrap(), rec.column("b.y").unwrap());
        assert!(rec.column("a.yv[3]").is_none() && rec.column("b.yv[5]").is_none());
        for k in 0..ay.len() {
            // b integrates a's y of the same tick (Gauss-Seidel).
            if k > 0 {
                assert_eq!(by[k], by[k - 1] + ay[k] * 0.1, "row {k}");
            }
            assert_eq!(rec.column("a.yv[2]").unwrap()[k], 2.0 * ay[k]);
            assert_eq!(rec.column("b.yv[4]").unwrap()[k], 4.0 * by[k]);
        }
        assert!(by[5] > 0.0);
    }
}

/// Our own FMI 3.0 Planner and SensorSuite take their profiles as Float64 arrays through the
/// master: the FMI 3.0 system in mode optimal, its prior map given as `prior_map_x` /
/// `prior_map_depth` (the structural `prior_map_n` inferred) and the SensorSuite's seafloor as
/// `seafloor_x` / `seafloor_depth`, flies every sample exactly as with the same profiles as
/// CSV files; another map flies differently.
#[test]
fn our_fmi3_fmus_fly_their_profiles_given_as_arrays_as_from_csv_files() {
    common::fmu("fmi3/Planner");
    let ssd = common::auv_system()
        .parent()
        .unwrap()
        .join("auv_survey_fmi3.ssd");
    let map = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/regression/prior_map.csv");
    let text = std::fs::read_to_string(&map).unwrap();
    let rows: Vec<(String, String)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('x'))
        .map(|l| {
            let (x, d) = l.split_once(',').unwrap();
            (x.to_string(), d.to_string())
        })
        .collect();
    let join =
        |f: &dyn Fn(&(String, String)) -> String| rows.iter().map(f).collect::<Vec<_>>().join(" ");
    let xs = join(&|r| r.0.clone());
    let ds = join(&|r| r.1.clone());
    let deeper = join(&|r| format!("{}", r.1.parse::<f64>().unwrap() + 3.0));
    // The SensorSuite's truth: the same profile 2 m deeper, then flat on to the gravity
    // source's x (1500 m), as a CSV file and as arrays.
    let dir = tempfile::tempdir().unwrap();
    let sea_csv = dir.path().join("seafloor.csv");
    let mut sea: Vec<(String, String)> = rows
        .iter()
        .map(|(x, d)| (x.clone(), format!("{}", d.parse::<f64>().unwrap() + 2.0)))
        .collect();
    let last = sea[sea.len() - 1].1.clone();
    sea.extend((10..=40).map(|k| (format!("{}", 50 * k), last.clone())));
    let mut body = String::from("x,depth\n");
    for (x, d) in &sea {
        body += &format!("{x},{d}\n");
    }
    std::fs::write(&sea_csv, body).unwrap();
    let sea_xs = sea
        .iter()
        .map(|r| r.0.clone())
        .collect::<Vec<_>>()
        .join(",");
    let sea_ds = sea
        .iter()
        .map(|r| r.1.clone())
        .collect::<Vec<_>>()
        .join(",");
    let run = |name: &str, sets: &[String]| -> (Vec<String>, String) {
        let out = dir.path().join(format!("{name}.csv"));
        let mut args: Vec<String> = vec![
            "run".into(),
            common::path_str(&ssd).into(),
            "--stop-time".into(),
            "120".into(),
            "-q".into(),
            "--set".into(),
            "planner.mode=optimal".into(),
            "-o".into(),
            common::path_str(&out).into(),
        ];
        for s in sets {
            args.push("--set".into());
            args.push(s.clone());
        }
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let o = common::drape(&a);
        assert!(o.status.success(), "{name}: {}", common::stderr(&o));
        let csv = std::fs::read_to_string(&out).unwrap();
        let data = csv
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        (data, csv)
    };
    let csv_sets = [
        format!("planner.prior_map_csv={}", common::path_str(&map)),
        format!("sensors.seafloor_csv={}", common::path_str(&sea_csv)),
    ];
    let (from_csv, _) = run("csv", &csv_sets);
    let array_sets = [
        format!("planner.prior_map_x={xs}"),
        format!("planner.prior_map_depth={ds}"),
        format!("sensors.seafloor_x={sea_xs}"),
        format!("sensors.seafloor_depth={sea_ds}"),
    ];
    let (from_arrays, header) = run("arrays", &array_sets);
    assert_eq!(from_csv.len(), 1202, "header + 1201 rows");
    assert_eq!(from_arrays, from_csv);
    let n = rows.len();
    assert!(
        header.contains(&format!("# parameter planner.prior_map_n: {n} [inferred")),
        "{header}"
    );
    let m = sea.len();
    assert!(header.contains(&format!("# parameter sensors.seafloor_n: {m} [inferred")));
    let mut other = array_sets.clone();
    other[1] = format!("planner.prior_map_depth={deeper}");
    let (from_other, _) = run("other", &other);
    assert_ne!(from_other, from_csv, "the array map must be the one flown");
    let mut other_sea = array_sets.clone();
    let sea_deeper: Vec<String> = sea
        .iter()
        .map(|r| format!("{}", r.1.parse::<f64>().unwrap() + 1.0))
        .collect();
    other_sea[3] = format!("sensors.seafloor_depth={}", sea_deeper.join(","));
    let (from_other_sea, _) = run("other-sea", &other_sea);
    assert_ne!(
        from_other_sea, from_csv,
        "the array seafloor must be the truth"
    );
}
