//! The Vehicle FMU's shared library loaded as a host loads it (dlopen), built by
//! `cargo xtask fmus`. Exercises the export kit's FMI shell end to end.

use drape_testhost::{Fmu, Instance};
use std::ffi::CStr;

const OK: i32 = 0;
const DISCARD: i32 = 2;
const ERROR: i32 = 3;
const FATAL: i32 = 4;

fn fmu() -> Fmu {
    Fmu::load("Vehicle")
}

fn outputs(i: &Instance, f: &Fmu) -> Vec<f64> {
    let names = [
        "x",
        "z",
        "z_dot",
        "z_ddot",
        "theta",
        "theta_dot",
        "theta_ddot",
        "z_ddot_start",
    ];
    let vrs: Vec<u32> = names.iter().map(|n| f.vr(n)).collect();
    let (s, v) = i.get_reals(&vrs);
    assert_eq!(s, OK);
    v
}

/// Run `n` steps from step index `k0` with a varying command; return all outputs.
fn run(i: &Instance, f: &Fmu, k0: usize, n: usize) -> Vec<Vec<f64>> {
    let tau = f.vr("tau");
    (k0..k0 + n)
        .map(|k| {
            assert_eq!(i.set_real(tau, 0.02 * (k as f64 * 0.05).sin()), OK);
            assert_eq!(i.do_step(k as f64 * 0.1, 0.1), OK, "{}", i.log_text());
            outputs(i, f)
        })
        .collect()
}

#[test]
fn platform_and_version() {
    let f = fmu();
    unsafe {
        assert_eq!(
            CStr::from_ptr((f.api.fmi2GetTypesPlatform)()).to_str(),
            Ok("default")
        );
        assert_eq!(CStr::from_ptr((f.api.fmi2GetVersion)()).to_str(), Ok("2.0"));
    }
}

#[test]
fn wrong_guid_gives_null_with_reason() {
    let f = fmu();
    let logs = f
        .instantiate("v", Some("{00000000-0000-0000-0000-000000000000}"))
        .err()
        .expect("instantiate must fail");
    let text: String = logs.iter().map(|l| l.message.clone()).collect();
    assert!(text.contains("GUID mismatch"), "{text}");
    assert!(logs.iter().all(|l| l.status == ERROR));
}

#[test]
fn model_exchange_is_refused() {
    let f = fmu();
    let cb = drape_export::drape_fmi2::abi::fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let g = std::ffi::CString::new(f.guid.clone()).unwrap();
    let c = unsafe {
        (f.api.fmi2Instantiate)(c"v".as_ptr(), 0, g.as_ptr(), std::ptr::null(), &cb, 0, 0)
    };
    assert!(c.is_null());
    // NULL callbacks must not crash either.
    let c = unsafe {
        (f.api.fmi2Instantiate)(
            c"v".as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn calls_out_of_order_are_errors_not_crashes() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.do_step(0.0, 0.1), ERROR);
    assert!(
        i.log_text()
            .contains("fmi2DoStep is not allowed in state Instantiated"),
        "{}",
        i.log_text()
    );
    assert_eq!(i.exit_init(), ERROR);
    assert_eq!(i.terminate(), ERROR);
    assert_eq!(i.get_real(f.vr("z")).0, ERROR);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    // now stepping works; init again does not
    assert_eq!(i.enter_init(), ERROR);
    assert_eq!(i.do_step(0.0, 0.1), OK);
    // wrong communication point, negative and NaN steps
    assert_eq!(i.do_step(5.0, 0.1), ERROR);
    assert_eq!(i.do_step(0.1, -0.1), ERROR);
    assert_eq!(i.do_step(0.1, f64::NAN), ERROR);
    assert_eq!(
        i.do_step(0.1, 0.1),
        OK,
        "rejected calls leave the instance usable"
    );
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.do_step(0.2, 0.1), ERROR);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.init(), OK);
}

#[test]
fn bad_arguments_name_the_variable() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.init(), OK);
    assert_eq!(i.set_real(f.vr("tau"), f64::NAN), ERROR);
    assert!(
        i.log_text().contains("`tau`") && i.log_text().contains("not finite"),
        "{}",
        i.log_text()
    );
    assert_eq!(i.set_real(f.vr("tau"), f64::INFINITY), ERROR);
    assert_eq!(i.set_real(f.vr("alpha"), -0.5), ERROR);
    assert!(
        i.log_text().contains("`alpha`: is a fixed parameter"),
        "{}",
        i.log_text()
    );
    assert_eq!(i.set_real(f.vr("z"), 1.0), ERROR);
    assert!(
        i.log_text().contains("`z`: is an output"),
        "{}",
        i.log_text()
    );
    assert_eq!(i.set_real(4242, 1.0), ERROR);
    assert!(i.log_text().contains("unknown Real value reference 4242"));
    assert_eq!(i.get_real(4242).0, ERROR);
    // NULL arrays
    let st = unsafe { (f.api.fmi2GetReal)(i.c, std::ptr::null(), 1, std::ptr::null_mut()) };
    assert_eq!(st, ERROR);
    // a bad value was rejected: the instance still works
    assert_eq!(i.do_step(0.0, 0.1), OK);
}

#[test]
fn invalid_parameter_fails_initialization_with_its_name() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.set_real(f.vr("alpha"), 0.3), OK);
    assert_eq!(
        i.set_real(f.vr("substep"), 0.0),
        ERROR,
        "below declared min"
    );
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), ERROR);
    assert!(
        i.log_text().contains("parameter `alpha`"),
        "{}",
        i.log_text()
    );
}

#[test]
fn forced_panic_is_fatal_and_the_host_survives() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.set_string(f.vr("fault_injection"), "panic@2"), OK);
    assert_eq!(i.init(), OK);
    assert_eq!(i.do_step(0.0, 0.1), OK);
    assert_eq!(i.do_step(0.1, 0.1), OK);
    assert_eq!(i.do_step(0.2, 0.1), FATAL);
    let t = i.log_text();
    assert!(t.contains("panic") && t.contains("fmi2DoStep"), "{t}");
    // Fatal is final.
    assert_eq!(i.do_step(0.3, 0.1), ERROR);
    assert_eq!(i.reset(), ERROR);
    // Other instances are unaffected.
    let j = f.instantiate("w", None).expect("instantiate");
    assert_eq!(j.init(), OK);
    assert_eq!(j.do_step(0.0, 0.1), OK);
}

fn terminated(i: &Instance) -> (i32, i32) {
    let mut v = -1;
    // fmi2Terminated = 3 (fmi2StatusKind)
    let s = unsafe { (i.fmu.api.fmi2GetBooleanStatus)(i.c, 3, &mut v) };
    (s, v)
}

#[test]
fn injected_termination_discards_and_answers_fmi2_terminated_truthfully() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.set_string(f.vr("fault_injection"), "terminate@2"), OK);
    assert_eq!(i.init(), OK);
    for k in 0..2 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), OK);
        assert_eq!(terminated(&i), (OK, 0), "step {k}");
    }
    assert_eq!(i.do_step(0.2, 0.1), DISCARD);
    assert_eq!(terminated(&i), (OK, 1));
    let mut t = f64::NAN;
    // fmi2LastSuccessfulTime = 2: the step that asked to terminate was not taken
    assert_eq!(unsafe { (f.api.fmi2GetRealStatus)(i.c, 2, &mut t) }, OK);
    assert_eq!(t, 0.2);
    assert_eq!(i.terminate(), OK);
    // after an error the question is answered too (false: an error is not a termination)
    let j = f.instantiate("w", None).expect("instantiate");
    assert_eq!(j.set_string(f.vr("fault_injection"), "error@0"), OK);
    assert_eq!(j.init(), OK);
    assert_eq!(j.do_step(0.0, 0.1), ERROR);
    assert_eq!(terminated(&j), (OK, 0));
}

#[test]
fn injected_error_and_discard() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.set_string(f.vr("fault_injection"), "discard@1"), OK);
    assert_eq!(i.init(), OK);
    let (_, s) = i.get_state();
    assert_eq!(i.do_step(0.0, 0.1), OK);
    assert_eq!(i.do_step(0.1, 0.1), DISCARD);
    // roll back from StepFailed
    assert_eq!(i.set_state(s), OK);
    assert_eq!(i.do_step(0.0, 0.1), OK);
    let j = f.instantiate("w", None).expect("instantiate");
    assert_eq!(j.set_string(f.vr("fault_injection"), "error@0"), OK);
    assert_eq!(j.init(), OK);
    assert_eq!(j.do_step(0.0, 0.1), ERROR);
    let k = f.instantiate("u", None).expect("instantiate");
    assert_eq!(k.set_string(f.vr("fault_injection"), "oops"), OK);
    assert_eq!(k.setup(0.0), OK);
    assert_eq!(k.enter_init(), OK);
    assert_eq!(k.exit_init(), ERROR);
    assert!(k.log_text().contains("fault_injection"), "{}", k.log_text());
}

#[test]
fn fmu_state_round_trips_reproduce_the_continuation() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.init(), OK);
    run(&i, &f, 0, 50);
    let (st, mut s) = i.get_state();
    assert_eq!(st, OK);
    let a = run(&i, &f, 50, 50);
    assert_eq!(i.set_state(s), OK);
    let b = run(&i, &f, 50, 50);
    assert_eq!(a, b, "get/set FMU state");
    // serialize, then continue in a fresh instance
    let (st, bytes) = i.serialize(s);
    assert_eq!(st, OK);
    let j = f.instantiate("w", None).expect("instantiate");
    let (st, mut s2) = j.deserialize(&bytes);
    assert_eq!(st, OK, "{}", j.log_text());
    assert_eq!(j.set_state(s2), OK);
    let c = run(&j, &f, 50, 50);
    assert_eq!(a, c, "serialize/deserialize");
    // corrupted bytes are an error, not a crash
    let mut bad = bytes.clone();
    bad.truncate(bytes.len() / 2);
    assert_eq!(j.deserialize(&bad).0, ERROR);
    assert_eq!(j.deserialize(b"garbage!garbage").0, ERROR);
    assert_eq!(i.free_state(&mut s), OK);
    assert!(s.is_null());
    assert_eq!(j.free_state(&mut s2), OK);
}

#[test]
fn two_instances_on_two_threads_match_one() {
    let f = fmu();
    let serial = {
        let i = f.instantiate("v", None).expect("instantiate");
        assert_eq!(i.init(), OK);
        run(&i, &f, 0, 300)
    };
    let results: Vec<Vec<Vec<f64>>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..2)
            .map(|k| {
                let f = &f;
                sc.spawn(move || {
                    let i = f.instantiate(&format!("t{k}"), None).expect("instantiate");
                    assert_eq!(i.init(), OK);
                    run(&i, f, 0, 300)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    for r in results {
        assert_eq!(r, serial);
    }
}

#[test]
fn percent_in_messages_is_escaped() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.set_string(f.vr("fault_injection"), "100%@x"), OK);
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), ERROR);
    // the host un-escapes "%%": the original text comes back
    assert!(i.log_text().contains("100%"), "{}", i.log_text());
}

#[test]
fn debug_logging_categories() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        unsafe { (f.api.fmi2SetDebugLogging)(i.c, 1, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(i.init(), OK);
    assert!(i.logs().iter().any(|l| l.category == "logEvents"));
    assert!(
        !i.logs().iter().any(|l| l.category == "logCalls"),
        "logCalls not enabled"
    );
    let bad = [c"noSuchCategory".as_ptr()];
    assert_eq!(
        unsafe { (f.api.fmi2SetDebugLogging)(i.c, 1, 1, bad.as_ptr()) },
        ERROR
    );
}

#[test]
fn double_free_and_use_after_free_are_detected() {
    let f = fmu();
    let i = f.instantiate("v", None).expect("instantiate");
    assert_eq!(i.init(), OK);
    unsafe { (f.api.fmi2FreeInstance)(i.c) };
    // the handle is now a tombstone: calls are errors, a second free is a no-op
    assert_eq!(i.do_step(0.0, 0.1), ERROR);
    assert_eq!(i.get_real(f.vr("z")).0, ERROR);
    unsafe { (f.api.fmi2FreeInstance)(i.c) };
    // NULL component
    assert_eq!(
        unsafe { (f.api.fmi2DoStep)(std::ptr::null_mut(), 0.0, 0.1, 0) },
        ERROR
    );
    drop(i); // frees a third time
}
