//! The Vehicle FMU under the master: driven by a mock controller it reproduces the
//! in-process model (`vehicle::model`) to 1e-12; fault injection stops a run with exactly
//! the completed steps on disk; parallel runs are byte-identical whatever the thread count.

mod common;

use drape::fmu::{Fmu, InstanceOptions};
use drape::mock::MockBuilder;
use drape::observer::{MemoryObserver, Outcome};
use drape::slave::{Causality, Value};
use drape::ssp::{ConnectionSpec, Endpoint};
use drape::{Algorithm, ComponentSetup, Master, MasterOptions, RunConfig, System};
use vehicle::model::{Params, State, Vehicle, DEFAULT_SUBSTEP, DEG};

const H: f64 = 0.1;

/// The mock controller's law: PD on depth towards a slowly moving goal, saturated.
fn control(z: f64, z_dot: f64, t: f64) -> f64 {
    let goal = 1900.0 + 20.0 * (2.0 * std::f64::consts::PI * t / 200.0).sin();
    (0.05 * (goal - z) - 0.8 * z_dot).clamp(-0.05, 0.05)
}

fn ep(c: &str, v: &str) -> Endpoint {
    Endpoint {
        component: c.into(),
        variable: v.into(),
    }
}

#[test]
fn vehicle_fmu_with_mock_controller_matches_the_in_process_model() {
    let fmu = Fmu::open(&common::fmu("Vehicle")).unwrap();
    let slave = fmu
        .instantiate("vehicle", &InstanceOptions::default())
        .unwrap();
    let ctrl = MockBuilder::new("Controller")
        .var("z", Causality::Input, Value::Real(0.0), Some("m"))
        .var("z_dot", Causality::Input, Value::Real(0.0), Some("m/s"))
        .var("tau", Causality::Output, Value::Real(0.0), Some("m/s2"))
        .build(|io, t, h| {
            let tau = control(io.real("z"), io.real("z_dot"), t + h);
            io.set_real("tau", tau);
            Ok(())
        })
        .on_init(|io| {
            let tau = control(io.real("z"), io.real("z_dot"), 0.0);
            io.set_real("tau", tau);
        });
    let conns = [
        ConnectionSpec {
            from: ep("vehicle", "z"),
            to: ep("controller", "z"),
            delayed: false,
            ..ConnectionSpec::default()
        },
        ConnectionSpec {
            from: ep("vehicle", "z_dot"),
            to: ep("controller", "z_dot"),
            delayed: false,
            ..ConnectionSpec::default()
        },
        ConnectionSpec {
            from: ep("controller", "tau"),
            to: ep("vehicle", "tau"),
            delayed: true,
            ..ConnectionSpec::default()
        },
    ];
    let mut master = Master::new(
        vec![
            ComponentSetup::new("controller", Box::new(ctrl)),
            ComponentSetup::new("vehicle", Box::new(slave)),
        ],
        &conns,
        MasterOptions::default(),
    )
    .unwrap();
    assert_eq!(master.order(), vec!["vehicle", "controller"]);
    let n = 3000u64;
    let mut obs = MemoryObserver::new();
    let outcome = master.run(n, &mut [&mut obs]).unwrap();
    assert_eq!(outcome, Outcome::Completed { ticks: n });
    let rec = obs.into_recording();
    assert_eq!(rec.len() as u64, n + 1);

    // In-process reference with the documented semantics: the vehicle initializes with its
    // own start value of tau (0; its delayed source comes later in the order), the controller
    // then computes tau_0 from the vehicle's initial state; during tick k the vehicle holds
    // tau_k and the controller computes tau_{k+1} from the state at t_{k+1}.
    let p = Params::default();
    let s0 = State {
        z: 1900.0,
        theta: -6.0 * DEG,
        ..State::default()
    };
    let mut v = Vehicle::new(p, s0, DEFAULT_SUBSTEP);
    let clock = master.clock();
    let mut tau_held = 0.0;
    let mut start_acc = v.accelerations(0.0).z_ddot;
    let mut tau = control(v.state.z, v.state.z_dot, 0.0);
    let mut worst = 0.0f64;
    for k in 0..=n {
        if k > 0 {
            start_acc = v.accelerations(tau).z_ddot;
            v.advance(tau, H);
            tau_held = tau;
            // The mock sees (t_{k-1}, h) and evaluates the goal at t_{k-1} + h.
            tau = control(v.state.z, v.state.z_dot, clock.time(k - 1) + H);
        }
        let d = v.accelerations(tau_held);
        let expect = [
            ("vehicle.x", v.state.x),
            ("vehicle.z", v.state.z),
            ("vehicle.z_dot", v.state.z_dot),
            ("vehicle.z_ddot", d.z_ddot),
            ("vehicle.theta", v.state.theta),
            ("vehicle.theta_dot", v.state.theta_dot),
            ("vehicle.theta_ddot", d.theta_ddot),
            ("vehicle.z_ddot_start", start_acc),
            ("controller.tau", tau),
        ];
        for (name, e) in expect {
            let got = rec.column(name).unwrap()[k as usize];
            let err = (got - e).abs() / e.abs().max(1.0);
            worst = worst.max(err);
            assert!(err <= 1e-12, "{name} at tick {k}: FMU {got} vs model {e}");
        }
        assert_eq!(rec.time[k as usize], clock.time(k));
    }
    // The loop must actually have done something.
    let z = rec.column("vehicle.z").unwrap();
    let span =
        z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 5.0, "depth moved only {span} m");
    eprintln!("worst relative difference FMU vs in-process: {worst:e}");
}

fn vehicle_system() -> System {
    System::load(&common::fmu("Vehicle"), &common::load_options()).unwrap()
}

#[test]
fn injected_failure_at_step_k_stops_with_exactly_k_steps_on_disk() {
    let system = vehicle_system();
    let dir = tempfile::tempdir().unwrap();
    for kind in ["error", "discard", "fatal", "panic"] {
        let k = 5;
        let path = dir.path().join(format!("{kind}.csv"));
        let config = RunConfig::default()
            .set("Vehicle.fault_injection", &format!("{kind}@{k}"))
            .set("Vehicle.tau", "0.01")
            .stop_time(10.0);
        let err = system.run_to_csv(&config, &path).unwrap_err();
        assert!(err.is_mid_run(), "{kind}: {err}");
        let msg = err.to_string();
        assert!(
            msg.contains("\"Vehicle\"") && msg.contains("fmi2DoStep"),
            "{kind}: {msg}"
        );
        // Staged: nothing at `path`, the steps kept as `<path>.partial`.
        assert!(!path.exists(), "{kind}");
        let text = std::fs::read_to_string(dir.path().join(format!("{kind}.csv.partial"))).unwrap();
        let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
        assert!(rows[0].starts_with("time,"));
        assert_eq!(
            rows.len() - 1,
            k + 1,
            "{kind}: t_0 plus {k} completed steps"
        );
        assert!(
            rows.last().unwrap().starts_with("0.5,"),
            "{kind}: {}",
            rows.last().unwrap()
        );
        let status = text.lines().last().unwrap();
        assert!(
            status.starts_with(&format!("# status: failed after {k} completed steps")),
            "{kind}: {status}"
        );
        assert!(
            text.contains("# parameter Vehicle.fault_injection: "),
            "{kind}"
        );
    }
}

#[test]
fn parallel_runs_are_byte_identical_whatever_the_thread_count() {
    let system = vehicle_system();
    let configs: Vec<RunConfig> = (0..6)
        .map(|i| {
            RunConfig::default()
                .set("Vehicle.tau", &format!("{}", 0.01 * i as f64))
                .stop_time(50.0)
        })
        .collect();
    let run_all = |threads: usize| -> Vec<Vec<u8>> {
        let dir = tempfile::tempdir().unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            use rayon::prelude::*;
            configs
                .par_iter()
                .enumerate()
                .map(|(i, c)| {
                    let p = dir.path().join(format!("{i}.csv"));
                    system.run_to_csv(c, &p).unwrap();
                    std::fs::read(&p).unwrap()
                })
                .collect()
        })
    };
    let one = run_all(1);
    let two = run_all(2);
    assert_eq!(one, two);
    // Different inputs give different results (the comparison above is not vacuous).
    assert_ne!(one[0], one[1]);
    // run_many agrees with single runs.
    let many = system.run_many(&configs);
    let single = system.run_in_memory(&configs[3]).unwrap();
    assert_eq!(many[3].as_ref().unwrap(), &single);
}

#[test]
fn bad_overrides_name_the_culprit() {
    let system = vehicle_system();
    let e = system
        .run_in_memory(&RunConfig::default().set("Vehicle.nope", "1"))
        .unwrap_err();
    assert!(e.to_string().contains("no variable \"nope\""), "{e}");
    let e = system
        .run_in_memory(&RunConfig::default().set("Vehicle.z", "1"))
        .unwrap_err();
    assert!(e.to_string().contains("cannot be set"), "{e}");
    let e = system
        .run_in_memory(&RunConfig::default().set("Vehicle.alpha", "abc"))
        .unwrap_err();
    assert!(e.to_string().contains("not a valid Real"), "{e}");
    let e = system
        .run_in_memory(&RunConfig::default().set("Vehicle.alpha", "1.0"))
        .unwrap_err();
    // The FMU itself rejects positive drag; the error names the component.
    assert!(e.to_string().contains("\"Vehicle\""), "{e}");
    let e = system
        .run_in_memory(&RunConfig::default().stop_time(1.05))
        .unwrap_err();
    assert!(e.to_string().contains("whole number of steps"), "{e}");
}

#[test]
fn jacobi_runs_the_vehicle_too() {
    let system = vehicle_system();
    let c = RunConfig::default()
        .set("Vehicle.tau", "0.02")
        .stop_time(5.0);
    let gs = system.run_in_memory(&c).unwrap();
    let j = system
        .run_in_memory(&c.clone().algorithm(Algorithm::Jacobi))
        .unwrap();
    // One component, no connections: both algorithms agree exactly.
    assert_eq!(gs.values, j.values);
}

#[test]
fn discard_retry_saves_and_restores_fmu_state() {
    let system = vehicle_system();
    let base = RunConfig::default()
        .set("Vehicle.tau", "0.02")
        .stop_time(5.0);
    let retry = RunConfig {
        discard: drape::DiscardPolicy::Retry { max_halvings: 2 },
        ..base.clone()
    };
    // Saving the state before every step changes nothing.
    assert_eq!(
        system.run_in_memory(&base).unwrap(),
        system.run_in_memory(&retry).unwrap()
    );
    // The injected Discard is transient (the kit counts doStep calls across rollbacks):
    // the master rolls back, redoes step 5 as two halves, and the run completes. Halving
    // keeps the RK4 substep sequence, so the state equals the undisturbed run (all but
    // `z_ddot_start`, which after halving is taken at the start of the second half-step).
    let faulty = retry.clone().set("Vehicle.fault_injection", "discard@5");
    let rec = system.run_in_memory(&faulty).unwrap();
    let clean = system.run_in_memory(&retry).unwrap();
    assert_eq!(rec.time, clean.time);
    let keep = |n: &String| !n.ends_with("z_ddot_start");
    let cols = |r: &drape::Recording| -> Vec<Vec<f64>> {
        r.names
            .iter()
            .zip(&r.values)
            .filter(|(n, _)| keep(n))
            .map(|(_, v)| v.clone())
            .collect()
    };
    for (a, b) in cols(&rec).iter().zip(&cols(&clean)) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{x} vs {y}");
        }
    }
    // Without the retry policy the same Discard stops the run at step 5.
    let err = system
        .run_in_memory(&base.set("Vehicle.fault_injection", "discard@5"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("tick 5"), "{err}");
}
