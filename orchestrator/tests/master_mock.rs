//! The master against mock slaves: ordering, decimation, Jacobi vs Gauss-Seidel, cycles,
//! every connection error, initialization and failures mid-run.

use drape::graph::ConnectionError;
use drape::master::{BuildError, Clock};
use drape::mock::{Call, MockBuilder, MockSlave};
use drape::observer::{CsvObserver, MemoryObserver, Outcome};
use drape::slave::{Causality, FmiStatus, SlaveError, Value};
use drape::ssp::{ConnectionSpec, Endpoint};
use drape::{Algorithm, ComponentSetup, DiscardPolicy, Master, MasterOptions, SimError};
use std::cell::RefCell;
use std::rc::Rc;

fn conn(from: &str, to: &str, delayed: bool) -> ConnectionSpec {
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
        ..ConnectionSpec::default()
    }
}

fn setup(name: &str, slave: MockSlave) -> ComponentSetup {
    ComponentSetup::new(name, Box::new(slave))
}

fn build(setups: Vec<ComponentSetup>, conns: &[ConnectionSpec], algorithm: Algorithm) -> Master {
    Master::new(
        setups,
        conns,
        MasterOptions {
            algorithm,
            ..MasterOptions::default()
        },
    )
    .unwrap()
}

fn errors(setups: Vec<ComponentSetup>, conns: &[ConnectionSpec]) -> Vec<ConnectionError> {
    match Master::new(setups, conns, MasterOptions::default()) {
        Err(BuildError::Connections(e)) => e,
        other => panic!("expected connection errors, got {other:?}"),
    }
}

/// A pass-through mock that appends its name to `trace` on every step.
fn traced(
    name: &'static str,
    inputs: &[&str],
    outputs: &[&str],
    trace: &Rc<RefCell<Vec<&'static str>>>,
) -> MockSlave {
    let mut b = MockBuilder::new(name);
    for i in inputs {
        b = b.input(i, 0.0);
    }
    for o in outputs {
        b = b.output(o, 0.0);
    }
    let t = Rc::clone(trace);
    b.build(move |_, _, _| {
        t.borrow_mut().push(name);
        Ok(())
    })
}

/// The AUV wiring (docs/architecture.md) with mocks, declared in a scrambled order.
#[test]
fn topological_order_follows_the_connection_graph() {
    let trace = Rc::new(RefCell::new(Vec::new()));
    let setups = vec![
        setup(
            "controller",
            traced(
                "controller",
                &["depth", "dvl_velocity", "z_goal"],
                &["tau"],
                &trace,
            ),
        ),
        setup(
            "planner",
            traced("planner", &["depth", "altitude"], &["z_goal"], &trace),
        ),
        setup(
            "sensors",
            traced(
                "sensors",
                &["z"],
                &["depth", "dvl_velocity", "altitude"],
                &trace,
            ),
        ),
        setup("vehicle", traced("vehicle", &["tau"], &["z"], &trace)),
    ];
    let conns = [
        conn("vehicle.z", "sensors.z", false),
        conn("sensors.depth", "controller.depth", false),
        conn("sensors.dvl_velocity", "controller.dvl_velocity", false),
        conn("sensors.depth", "planner.depth", false),
        conn("sensors.altitude", "planner.altitude", false),
        conn("planner.z_goal", "controller.z_goal", false),
        conn("controller.tau", "vehicle.tau", true),
    ];
    let mut m = build(setups, &conns, Algorithm::GaussSeidel);
    assert_eq!(
        m.order(),
        vec!["vehicle", "sensors", "planner", "controller"]
    );
    m.run(2, &mut []).unwrap();
    assert_eq!(
        *trace.borrow(),
        vec![
            "vehicle",
            "sensors",
            "planner",
            "controller",
            "vehicle",
            "sensors",
            "planner",
            "controller"
        ]
    );
}

#[test]
fn decimated_component_steps_exactly_every_tenth_tick() {
    // `slow` integrates a counter once per step; `fast` reads it every tick.
    let slow = MockBuilder::new("slow").output("y", 0.0).build(|io, t, h| {
        io.set_real("y", t + h);
        Ok(())
    });
    let slow_log = slow.call_log();
    let seen = Rc::new(RefCell::new(Vec::new()));
    let s2 = Rc::clone(&seen);
    let fast = MockBuilder::new("fast")
        .input("u", -1.0)
        .build(move |io, t, _| {
            s2.borrow_mut().push((t, io.real("u")));
            Ok(())
        });
    let fast_log = fast.call_log();
    let mut m = build(
        vec![setup("slow", slow).multiplier(10), setup("fast", fast)],
        &[conn("slow.y", "fast.u", false)],
        Algorithm::GaussSeidel,
    );
    m.run(100, &mut []).unwrap();
    let steps = |log: &drape::mock::CallLog| -> Vec<(f64, f64)> {
        log.borrow()
            .iter()
            .filter_map(|c| match c {
                Call::DoStep { time, step, .. } => Some((*time, *step)),
                _ => None,
            })
            .collect()
    };
    let slow_steps = steps(&slow_log);
    assert_eq!(slow_steps.len(), 10);
    let clock = Clock::new(0.0, 0.1);
    for (j, (t, h)) in slow_steps.iter().enumerate() {
        assert_eq!(*t, clock.time(10 * j as u64), "step {j}");
        assert_eq!(*h, 1.0);
    }
    let fast_steps = steps(&fast_log);
    assert_eq!(fast_steps.len(), 100);
    assert!(fast_steps.iter().all(|&(_, h)| h == 0.1));
    // Sample and hold: at ticks 10j..10j+9 the fast component sees slow's output from its
    // step at 10j, i.e. the value at t_{10j+10}.
    for (k, (t, u)) in seen.borrow().iter().enumerate() {
        assert_eq!(*t, clock.time(k as u64));
        let j = k / 10;
        assert_eq!(*u, clock.time(10 * j as u64) + 1.0, "tick {k}");
    }
}

/// A: y ← u + 1; B: w ← 2·v; A.y → B.v, B.w → A.u (delayed); y₀ = w₀ = 0.
fn loop_pair(algorithm: Algorithm) -> (Vec<f64>, Vec<f64>) {
    loop_pair_with(algorithm, true)
}

/// The same loop, its `b.w -> a.u` delayed or not.
fn loop_pair_with(algorithm: Algorithm, delayed: bool) -> (Vec<f64>, Vec<f64>) {
    let a = MockBuilder::new("A")
        .input("u", 0.0)
        .output("y", 0.0)
        .build(|io, _, _| {
            let u = io.real("u");
            io.set_real("y", u + 1.0);
            Ok(())
        });
    let b = MockBuilder::new("B")
        .input("v", 0.0)
        .output("w", 0.0)
        .build(|io, _, _| {
            let v = io.real("v");
            io.set_real("w", 2.0 * v);
            Ok(())
        });
    let mut m = build(
        vec![setup("a", a), setup("b", b)],
        &[conn("a.y", "b.v", false), conn("b.w", "a.u", delayed)],
        algorithm,
    );
    let mut obs = MemoryObserver::new();
    m.run(12, &mut [&mut obs]).unwrap();
    let r = obs.into_recording();
    (
        r.column("a.y").unwrap().to_vec(),
        r.column("b.w").unwrap().to_vec(),
    )
}

#[test]
fn gauss_seidel_and_jacobi_on_a_two_slave_loop() {
    // Gauss-Seidel: y_k = w_{k-1} + 1, w_k = 2·y_k  ⇒  y_k = 2^k − 1, w_k = 2^{k+1} − 2.
    let (y, w) = loop_pair(Algorithm::GaussSeidel);
    assert_eq!(y.len(), 13);
    for k in 0..=12u32 {
        let (ey, ew) = if k == 0 {
            (0.0, 0.0)
        } else {
            (2f64.powi(k as i32) - 1.0, 2f64.powi(k as i32 + 1) - 2.0)
        };
        assert_eq!((y[k as usize], w[k as usize]), (ey, ew), "GS tick {k}");
    }
    // Jacobi: y_k = w_{k-1} + 1, w_k = 2·y_{k-1}  ⇒  y_k = 2^{⌈k/2⌉} − 1, w_k = 2^{⌊k/2⌋+1} − 2.
    let (y, w) = loop_pair(Algorithm::Jacobi);
    for k in 0..=12u32 {
        let (ey, ew) = if k == 0 {
            (0.0, 0.0)
        } else {
            (
                2f64.powi(k.div_ceil(2) as i32) - 1.0,
                2f64.powi((k / 2) as i32 + 1) - 2.0,
            )
        };
        assert_eq!((y[k as usize], w[k as usize]), (ey, ew), "Jacobi tick {k}");
    }
    // Under Jacobi no loop is algebraic: without the delay annotation the loop runs, and
    // the same way (initialization breaks it at the first-declared component, a).
    assert_eq!(loop_pair_with(Algorithm::Jacobi, false), (y, w));
}

#[test]
fn algebraic_cycles_are_errors_naming_the_connections() {
    let mk = || {
        vec![
            setup(
                "a",
                MockBuilder::new("A")
                    .input("u", 0.0)
                    .output("y", 0.0)
                    .build(|_, _, _| Ok(())),
            ),
            setup(
                "b",
                MockBuilder::new("B")
                    .input("v", 0.0)
                    .output("w", 0.0)
                    .build(|_, _, _| Ok(())),
            ),
            setup(
                "c",
                MockBuilder::new("C")
                    .input("p", 0.0)
                    .output("q", 0.0)
                    .build(|_, _, _| Ok(())),
            ),
        ]
    };
    let e = errors(
        mk(),
        &[conn("a.y", "b.v", false), conn("b.w", "a.u", false)],
    );
    assert_eq!(e.len(), 1, "{e:?}");
    match &e[0] {
        ConnectionError::AlgebraicLoop { cycle, connections } => {
            assert!(cycle == "a -> b -> a" || cycle == "b -> a -> b", "{cycle}");
            let mut c = connections.clone();
            c.sort();
            assert_eq!(c, vec!["a.y -> b.v".to_string(), "b.w -> a.u".to_string()]);
        }
        other => panic!("{other:?}"),
    }
    let msg = e[0].to_string();
    assert!(msg.contains("com.drape.delay"), "{msg}");
    // A three-cycle, with c → a feeding from outside as well.
    let e = errors(
        mk(),
        &[
            conn("a.y", "b.v", false),
            conn("b.w", "c.p", false),
            conn("c.q", "a.u", false),
        ],
    );
    match &e[0] {
        ConnectionError::AlgebraicLoop { connections, .. } => assert_eq!(connections.len(), 3),
        other => panic!("{other:?}"),
    }
    // Broken anywhere: fine.
    for broken in 0..3 {
        let mut cs = vec![
            conn("a.y", "b.v", false),
            conn("b.w", "c.p", false),
            conn("c.q", "a.u", false),
        ];
        cs[broken].delayed = true;
        assert!(Master::new(mk(), &cs, MasterOptions::default()).is_ok());
    }
}

fn typed_pair() -> Vec<ComponentSetup> {
    let a = MockBuilder::new("A")
        .var("y", Causality::Output, Value::Real(0.0), Some("m"))
        .var("n", Causality::Output, Value::Integer(0), None)
        .var("k", Causality::Parameter, Value::Real(1.0), Some("m"))
        .var("u", Causality::Input, Value::Real(0.0), Some("m"))
        .build(|_, _, _| Ok(()));
    let b = MockBuilder::new("B")
        .var("v", Causality::Input, Value::Real(0.0), Some("m"))
        .var("s", Causality::Input, Value::Real(0.0), Some("s"))
        .var("i", Causality::Input, Value::Integer(0), None)
        .var("w", Causality::Output, Value::Real(0.0), Some("m"))
        .build(|_, _, _| Ok(()));
    vec![setup("a", a), setup("b", b)]
}

#[test]
fn every_connection_error_names_its_connection() {
    type Pred = fn(&ConnectionError) -> bool;
    let cases: Vec<(ConnectionSpec, Pred)> = vec![
        (
            conn("x.y", "b.v", false),
            |e| matches!(e, ConnectionError::UnknownComponent { component, .. } if component == "x"),
        ),
        (
            conn("a.nope", "b.v", false),
            |e| matches!(e, ConnectionError::UnknownVariable { variable, .. } if variable == "nope"),
        ),
        (conn("a.k", "b.v", false), |e| {
            matches!(
                e,
                ConnectionError::StartNotOutput {
                    causality: Causality::Parameter,
                    ..
                }
            )
        }),
        (conn("a.y", "b.w", false), |e| {
            matches!(
                e,
                ConnectionError::EndNotInput {
                    causality: Causality::Output,
                    ..
                }
            )
        }),
        (conn("a.y", "b.i", false), |e| {
            matches!(e, ConnectionError::TypeMismatch { .. })
        }),
        (
            conn("a.y", "b.s", false),
            |e| matches!(e, ConnectionError::UnitMismatch { from, to, .. } if from == "m" && to == "s"),
        ),
    ];
    for (c, pred) in cases {
        let name = c.to_string();
        let e = errors(typed_pair(), std::slice::from_ref(&c));
        assert_eq!(e.len(), 1, "{name}: {e:?}");
        assert!(pred(&e[0]), "{name}: {:?}", e[0]);
        assert!(
            e[0].to_string().contains(&name),
            "message {:?} lacks {name}",
            e[0].to_string()
        );
    }
    // An input connected twice: the second connection is named, and the first one too.
    let e = errors(
        typed_pair(),
        &[conn("a.y", "b.v", false), conn("b.w", "b.v", true)],
    );
    assert_eq!(e.len(), 1, "{e:?}");
    match &e[0] {
        ConnectionError::InputConnectedTwice {
            connection,
            input,
            first,
        } => {
            assert_eq!(connection, "b.w -> b.v (delayed)");
            assert_eq!(input, "b.v");
            assert_eq!(first, "a.y -> b.v");
        }
        other => panic!("{other:?}"),
    }
    // All problems are reported at once.
    let e = errors(
        typed_pair(),
        &[
            conn("a.nope", "b.v", false),
            conn("a.y", "b.s", false),
            conn("a.y", "b.i", false),
        ],
    );
    assert_eq!(e.len(), 3, "{e:?}");
}

#[test]
fn initialization_sequence_and_initial_propagation() {
    // up: y = 10·k computed at init; down: z = u at init. down must see up's initial y.
    let up = MockBuilder::new("Up")
        .parameter("k", 1.0)
        .output("y", 0.0)
        .build(|_, _, _| Ok(()))
        .on_init(|io| {
            let k = io.real("k");
            io.set_real("y", 10.0 * k);
        })
        .log_get_set(true);
    let down = MockBuilder::new("Down")
        .input("u", -1.0)
        .output("z", 0.0)
        .build(|_, _, _| Ok(()))
        .on_init(|io| {
            let u = io.real("u");
            io.set_real("z", u);
        })
        .log_get_set(true);
    let up_log = up.call_log();
    let mut s_up = setup("up", up);
    s_up.parameters
        .push((drape::slave::Space::Real, 0, Value::Real(3.0)));
    let mut m = build(
        vec![setup("down", down), s_up],
        &[conn("up.y", "down.u", false)],
        Algorithm::GaussSeidel,
    );
    let mut obs = MemoryObserver::new();
    m.run(0, &mut [&mut obs]).unwrap();
    let r = obs.into_recording();
    assert_eq!(r.column("up.y").unwrap(), &[30.0]);
    assert_eq!(r.column("down.z").unwrap(), &[30.0]);
    let log = up_log.borrow();
    let pos = |c: &Call| log.iter().position(|x| x == c).unwrap();
    let set_k = pos(&Call::Set {
        name: "k".into(),
        value: Value::Real(3.0),
    });
    assert!(pos(&Call::SetupExperiment { start: 0.0 }) < set_k);
    assert!(set_k < pos(&Call::EnterInit));
    assert!(pos(&Call::EnterInit) < pos(&Call::ExitInit));
    assert!(pos(&Call::ExitInit) < pos(&Call::Get { name: "y".into() }));
    assert_eq!(log.last(), Some(&Call::Terminate));
}

#[test]
fn a_failure_at_step_k_keeps_exactly_k_steps() {
    let k_fail = 5usize;
    // fmi2Pending too: drape steps synchronously, so an asynchronous step is a failure.
    for status in [
        FmiStatus::Error,
        FmiStatus::Discard,
        FmiStatus::Fatal,
        FmiStatus::Pending,
    ] {
        let mut n = 0usize;
        let bad = MockBuilder::new("Bad")
            .output("y", 0.0)
            .build(move |io, t, h| {
                if n == k_fail {
                    return Err(status);
                }
                n += 1;
                io.set_real("y", t + h);
                Ok(())
            });
        let mut m = build(vec![setup("bad", bad)], &[], Algorithm::GaussSeidel);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        let mut csv = CsvObserver::create(&path, vec![("test".into(), "failure".into())]).unwrap();
        let mut mem = MemoryObserver::new();
        let err = m.run(100, &mut [&mut csv, &mut mem]).unwrap_err();
        match &err {
            SimError::Slave {
                component,
                tick,
                source: SlaveError::Status { status: s, .. },
                ..
            } => {
                assert_eq!(component, "bad");
                assert_eq!(*tick, k_fail as u64);
                assert_eq!(*s, status);
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("\"bad\""), "{err}");
        let rec = mem.into_recording();
        assert_eq!(rec.len(), k_fail + 1, "t_0 plus {k_fail} steps");
        assert!(matches!(
            rec.outcome,
            Some(Outcome::Failed { ticks: 5, .. })
        ));
        let text = std::fs::read_to_string(&path).unwrap();
        let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(rows[0], "time,bad.y");
        assert_eq!(rows.len(), 1 + k_fail + 1);
        assert_eq!(rows.last().unwrap(), &"0.5,0.5");
        let last = text.lines().last().unwrap();
        assert!(
            last.starts_with("# status: failed after 5 completed steps:"),
            "{last}"
        );
        assert!(last.contains(status.name()), "{last}");
    }
}

#[test]
fn clock_has_no_drift() {
    let c = Clock::new(0.0, 0.1);
    assert_eq!(c.time(3), 0.3);
    assert_eq!(c.time(360_000), 36_000.0);
    assert_eq!(c.ticks_until(1000.0), Some(10_000));
    assert_eq!(c.ticks_until(0.35), None);
    let mut acc = 0.0;
    for _ in 0..360_000 {
        acc += 0.1;
    }
    assert_ne!(acc, 36_000.0, "accumulating would drift; ticks do not");
    let c = Clock::new(0.0, 1.0 / 3.0);
    assert_eq!(c.time(3), 1.0);
}

#[test]
fn bad_options_are_errors() {
    let one = || {
        vec![setup(
            "a",
            MockBuilder::new("A")
                .output("y", 0.0)
                .build(|_, _, _| Ok(())),
        )]
    };
    assert!(matches!(
        Master::new(
            one(),
            &[],
            MasterOptions {
                base_step: 0.0,
                ..MasterOptions::default()
            }
        ),
        Err(BuildError::Step(_))
    ));
    assert!(matches!(
        Master::new(
            vec![setup("a", MockBuilder::new("A").build(|_, _, _| Ok(()))).multiplier(0)],
            &[],
            MasterOptions::default()
        ),
        Err(BuildError::Multiplier { .. })
    ));
    let mut two = one();
    two.extend(one());
    assert!(matches!(
        Master::new(two, &[], MasterOptions::default()),
        Err(BuildError::DuplicateName(_))
    ));
}

/// A mock that discards any step longer than 0.03 s that starts in [0.5, 0.8) and otherwise
/// integrates y' = 1.
fn picky() -> MockSlave {
    MockBuilder::new("Picky")
        .output("y", 0.0)
        .build(|io, t, h| {
            if (0.5 - 1e-9..0.8 - 1e-9).contains(&t) && h > 0.03 {
                return Err(FmiStatus::Discard);
            }
            let y = io.real("y");
            io.set_real("y", y + h);
            Ok(())
        })
}

#[test]
fn discard_stops_by_default_and_can_be_retried_with_halved_steps() {
    // Default: stop at tick 5.
    let mut m = build(vec![setup("p", picky())], &[], Algorithm::GaussSeidel);
    let err = m.run(10, &mut []).unwrap_err();
    assert!(matches!(err, SimError::Slave { tick: 5, .. }), "{err}");

    // Retry: each 0.1 s step in [0.5, 0.8) becomes four 0.025 s steps.
    let p = picky();
    let log = p.call_log();
    let mut m = Master::new(
        vec![setup("p", p)],
        &[],
        MasterOptions {
            discard: DiscardPolicy::Retry { max_halvings: 2 },
            ..MasterOptions::default()
        },
    )
    .unwrap();
    let mut obs = MemoryObserver::new();
    m.run(10, &mut [&mut obs]).unwrap();
    let y = obs.into_recording().column("p.y").unwrap().to_vec();
    assert!(
        (y[10] - 1.0).abs() < 1e-12,
        "y integrates to 1.0: {}",
        y[10]
    );
    // 3 discarded 0.1 steps, each: 0.1 fails, 0.05 fails twice → 3 retries per step.
    assert_eq!(m.discard_retries(), 9);
    let short_steps: Vec<(f64, f64)> = log
        .borrow()
        .iter()
        .filter_map(|c| match c {
            Call::DoStep { time, step, .. } if *step < 0.03 => Some((*time, *step)),
            _ => None,
        })
        .collect();
    assert_eq!(short_steps.len(), 12);
    assert!((short_steps[1].0 - 0.525).abs() < 1e-12, "{short_steps:?}");
    assert!(
        log.borrow()
            .iter()
            .filter(|c| **c == Call::RestoreState)
            .count()
            == 9
    );

    // Every step the master may roll back (its state saved before it) says so:
    // noSetFMUStatePriorToCurrentPoint = false; without Retry every step says true.
    assert!(log
        .borrow()
        .iter()
        .all(|c| !matches!(c, Call::DoStep { no_set_prior, .. } if *no_set_prior)));
    let p = picky();
    let plain = p.call_log();
    let mut m = build(vec![setup("p", p)], &[], Algorithm::GaussSeidel);
    m.run(4, &mut []).unwrap();
    let flags: Vec<bool> = plain
        .borrow()
        .iter()
        .filter_map(|c| match c {
            Call::DoStep { no_set_prior, .. } => Some(*no_set_prior),
            _ => None,
        })
        .collect();
    assert_eq!(flags, vec![true; 4]);

    // Not enough halvings: the error says the step was retried.
    let mut m = Master::new(
        vec![setup("p", picky())],
        &[],
        MasterOptions {
            discard: DiscardPolicy::Retry { max_halvings: 1 },
            ..MasterOptions::default()
        },
    )
    .unwrap();
    let err = m.run(10, &mut []).unwrap_err().to_string();
    assert!(err.contains("still discarded after halving"), "{err}");
}
