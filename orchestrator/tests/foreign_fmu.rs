//! A foreign FMU, not built by this project, under our master: a PythonFMU 0.7 FMU built
//! inside the test from a small Python slave (pythonfmu is pinned in tests/requirements.txt).

mod common;

use drape::fmu::{Fmu, InstanceOptions};
use drape::mock::MockBuilder;
use drape::observer::MemoryObserver;
use drape::ssp::{ConnectionSpec, Endpoint};
use drape::{ComponentSetup, Master, MasterOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

const SLAVE: &str = r#"
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real


class Gain(Fmi2Slave):
    """y = k*u over the last step, s integrates u."""

    author = "drape tests"
    description = "Foreign test FMU exported by PythonFMU"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0
        self.u = 0.0
        self.y = 0.0
        self.s = 0.0
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))
        self.register_variable(Real("s", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))

    def do_step(self, current_time, step_size):
        self.s += self.u * step_size
        self.y = self.k * self.u
        return True
"#;

fn venv_python() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        p.is_file(),
        "{} is missing: create it with `python3 -m venv .venv && .venv/bin/pip install -r tests/requirements.txt` (.ci/run does)",
        p.display()
    );
    p
}

/// Builds Gain.fmu with `python -m pythonfmu build` into `dir`.
fn build_gain(dir: &Path) -> PathBuf {
    let script = dir.join("Gain.py");
    std::fs::write(&script, SLAVE).unwrap();
    let out = Command::new(venv_python())
        .args(["-m", "pythonfmu", "build", "-f"])
        .arg(&script)
        .arg("-d")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "pythonfmu build failed (is pythonfmu==0.7.0 from tests/requirements.txt installed?): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir.join("Gain.fmu")
}

fn ep(c: &str, v: &str) -> Endpoint {
    Endpoint {
        component: c.into(),
        variable: v.into(),
    }
}

#[test]
fn pythonfmu_fmu_runs_under_our_master() {
    let dir = tempfile::tempdir().unwrap();
    let path = build_gain(dir.path());
    let fmu = Fmu::open(&path).unwrap();
    assert!(fmu.is_pythonfmu());
    assert_eq!(
        fmu.info().generation_tool.as_deref(),
        Some("PythonFMU 0.7.0")
    );

    // Without libpython: a clear error naming the cause and the way out (in a child
    // process, since this one loads libpython below).
    let o = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["run", path.to_str().unwrap(), "-q", "-o"])
        .arg(dir.path().join("x.csv"))
        .env("DRAPE_LIBPYTHON", "/nonexistent/libpython3.so")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("exported by PythonFMU and needs libpython"),
        "{err}"
    );
    assert!(err.contains("DRAPE_LIBPYTHON"), "{err}");

    // A mock source drives u = 0.5·t_{k+1}; the Python slave sees it during tick k.
    let gain = fmu
        .instantiate("gain", &InstanceOptions::default())
        .unwrap();
    let src = MockBuilder::new("Src").output("u", 0.0).build(|io, t, h| {
        io.set_real("u", 0.5 * (t + h));
        Ok(())
    });
    let mut setup = ComponentSetup::new("gain", Box::new(gain));
    let k_vr = fmu.info().variable("k").unwrap().vr;
    setup
        .parameters
        .push((drape::slave::Space::Real, k_vr, drape::Value::Real(3.0)));
    let mut master = Master::new(
        vec![setup, ComponentSetup::new("src", Box::new(src))],
        &[ConnectionSpec {
            from: ep("src", "u"),
            to: ep("gain", "u"),
            delayed: false,
            ..ConnectionSpec::default()
        }],
        MasterOptions::default(),
    )
    .unwrap();
    assert_eq!(master.order(), vec!["src", "gain"]);
    let n = 50;
    let mut obs = MemoryObserver::new();
    master.run(n, &mut [&mut obs]).unwrap();
    let rec = obs.into_recording();
    let (y, s, u) = (
        rec.column("gain.y").unwrap(),
        rec.column("gain.s").unwrap(),
        rec.column("src.u").unwrap(),
    );
    let clock = *master.clock();
    let mut s_ref = 0.0f64;
    assert_eq!((y[0], s[0]), (0.0, 0.0));
    for k in 1..=n as usize {
        let u_k = 0.5 * (clock.time(k as u64 - 1) + 0.1);
        assert_eq!(u[k], u_k);
        s_ref += u_k * 0.1;
        assert_eq!(y[k], 3.0 * u_k, "y at tick {k}");
        assert_eq!(s[k], s_ref, "s at tick {k}");
    }
}
