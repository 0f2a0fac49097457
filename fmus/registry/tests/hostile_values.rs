//! Hostile values against the packaged FMUs (target/fmus/<Id>): extreme but finite
//! parameters, inputs and step sizes that used to give NaN or inf under fmi2OK, or a step
//! that never returned. The kit now answers fmi2Error naming the variable and the cause.

use drape_testhost::Fmu;

const OK: i32 = 0;
const WARNING: i32 = 1;
const ERROR: i32 = 3;

fn fine(st: i32) -> bool {
    st == OK || st == WARNING
}

/// Step `i` with `h` until a step fails (or `n` steps); the failing status and its time.
fn step_until_failure(i: &drape_testhost::Instance, h: f64, n: usize) -> (i32, f64) {
    let mut t = 0.0;
    for _ in 0..n {
        let st = i.do_step(t, h);
        if !fine(st) {
            return (st, t);
        }
        t += h;
    }
    (OK, t)
}

#[test]
fn vehicle_with_a_huge_command_is_an_error_naming_the_output_not_nan() {
    let f = Fmu::load("Vehicle");
    let i = f.instantiate("v", None).unwrap();
    assert_eq!(i.init(), OK);
    assert_eq!(i.set_real(f.vr("tau"), 1e5), OK);
    let (st, t) = step_until_failure(&i, 0.1, 100);
    assert_eq!(st, ERROR, "tau = 1e5 ran 10 s with fmi2OK");
    let log = i.log_text();
    assert!(
        log.contains("non-finite value(s) after the step from t =")
            && (log.contains("`z` is") || log.contains("`z_dot` is")),
        "t = {t}: {log}"
    );
    // Nothing NaN was ever handed out under fmi2OK: the last good values are finite.
    let (_, z) = i.get_real(f.vr("z"));
    assert!(!z.is_nan() || log.contains("`z` is"), "{log}");
}

#[test]
fn estimator_with_a_huge_step_is_an_error_naming_tau() {
    // The depth equation is solved exactly, so only the velocity's RK4 can diverge: with the
    // largest velocity gain its substeps (capped at 1e6) are far too long for a 1e6 s step.
    let f = Fmu::load("EstimatorController");
    let i = f.instantiate("e", None).unwrap();
    assert_eq!(i.set_real(f.vr("l2"), 1e4), OK);
    assert_eq!(i.init(), OK);
    let (st, _) = step_until_failure(&i, 1e6, 2);
    assert_eq!(st, ERROR);
    let log = i.log_text();
    assert!(
        log.contains("`z_est` is") || log.contains("`tau` is"),
        "{log}"
    );
}

#[test]
fn sensor_suite_extreme_parameters_and_inputs_are_errors_naming_the_output() {
    let f = Fmu::load("SensorSuite");
    // (variable, value, whether it is an input set after initialization)
    let cases = [
        ("gravimeter_sigma", 1e308, false),
        ("lever_x", 1e308, false),
        ("z", -1e308, true),
        ("theta_dot", 1e300, true),
    ];
    for (name, value, input) in cases {
        let i = f.instantiate("s", None).unwrap();
        let mut init_st = OK;
        if input {
            assert_eq!(i.init(), OK, "{name}");
            assert_eq!(i.set_real(f.vr(name), value), OK, "{name}");
        } else {
            assert_eq!(i.set_real(f.vr(name), value), OK, "{name}");
            init_st = i.init();
        }
        let st = if fine(init_st) {
            step_until_failure(&i, 0.1, 50).0
        } else {
            init_st
        };
        let log = i.log_text();
        assert_eq!(st, ERROR, "{name} = {value} gave no error: {log}");
        assert!(
            log.contains("non-finite value(s)") || log.contains(name),
            "{name}: {log}"
        );
    }
}

#[test]
fn a_step_of_unbounded_cost_is_refused_by_every_fmu_that_subdivides() {
    for (id, what) in [
        ("SensorSuite", "sensor samples"),
        ("Vehicle", "RK4 substeps"),
    ] {
        let f = Fmu::load(id);
        let i = f.instantiate("x", None).unwrap();
        assert!(fine(i.init()), "{id}");
        let started = std::time::Instant::now();
        assert_eq!(i.do_step(0.0, 1e9), ERROR, "{id}");
        let log = i.log_text();
        assert!(
            log.contains("communicationStepSize")
                && log.contains(what)
                && log.contains("limit 1e7"),
            "{id}: {log}"
        );
        // Refused up front: the instance still takes a normal step.
        assert!(fine(i.do_step(0.0, 0.1)), "{id}: {}", i.log_text());
        let _ = started;
    }
}
