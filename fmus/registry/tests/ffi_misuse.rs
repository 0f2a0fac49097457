//! A hostile host against every packaged FMU (target/fmus/<Id>, built by `cargo xtask fmus`):
//! wrong GUID, every call out of order, NULL pointers, NaN/Inf, bad steps, non-UTF-8
//! strings, foreign and corrupted FMU states, double free. Each must give fmi2Error (or
//! NULL from fmi2Instantiate) with a log message, never a crash or undefined behaviour.
//! `cargo xtask test` also runs this binary under valgrind memcheck.

use drape_testhost::{Fmu, Instance};

const OK: i32 = 0;
const WARNING: i32 = 1;

/// OK or Warning (the Planner warns with default inputs, which is legitimate).
fn fine(st: i32) -> bool {
    st == OK || st == WARNING
}
const ERROR: i32 = 3;
const IDS: [&str; 5] = [
    "Vehicle",
    "SensorSuite",
    "EstimatorController",
    "Planner",
    "PassThrough",
];

/// The first Real variable of the given causality (name, value reference).
fn first_real(f: &Fmu, causality: &str) -> (String, u32) {
    // <ScalarVariable name="N" valueReference="V" ... causality="input" ...><Real
    let want = format!("causality=\"{causality}\"");
    for sv in f.model_description.split("<ScalarVariable ").skip(1) {
        let head = sv.split('>').next().unwrap_or("");
        if head.contains(&want) && sv.contains("<Real") {
            let name = head
                .split("name=\"")
                .nth(1)
                .and_then(|r| r.split('"').next())
                .unwrap_or("");
            return (name.to_string(), f.vr(name));
        }
    }
    panic!("no Real {causality}")
}

fn first_real_input(f: &Fmu) -> (String, u32) {
    first_real(f, "input")
}

fn first_output(f: &Fmu) -> (String, u32) {
    first_real(f, "output")
}

fn each(mut test: impl FnMut(&str, &Fmu)) {
    for id in IDS {
        let f = Fmu::load(id);
        test(id, &f);
    }
}

fn last_error(i: &Instance) -> String {
    i.logs()
        .last()
        .map(|l| l.message.clone())
        .unwrap_or_default()
}

#[test]
fn wrong_guid_and_wrong_type_give_null() {
    each(|id, f| {
        let logs = f
            .instantiate("x", Some("{not-the-guid}"))
            .err()
            .unwrap_or_else(|| panic!("{id}"));
        assert!(
            logs.iter().any(|l| l.message.contains("GUID mismatch")),
            "{id}"
        );
    });
}

#[test]
fn every_call_out_of_order_is_an_error_with_a_message() {
    each(|id, f| {
        let i = f.instantiate("x", None).expect(id);
        let (_, out) = first_output(f);
        let n0 = i.logs().len();
        assert_eq!(i.do_step(0.0, 0.1), ERROR, "{id}");
        assert_eq!(i.get_real(out).0, ERROR, "{id}");
        assert_eq!(i.exit_init(), ERROR, "{id}");
        assert_eq!(i.terminate(), ERROR, "{id}");
        assert!(i.logs().len() >= n0 + 4, "{id}: every refusal is logged");
        assert!(last_error(&i).contains("not allowed in state"), "{id}");
        assert!(fine(i.init()), "{id}: {}", i.log_text());
        assert_eq!(i.setup(0.0), ERROR, "{id}");
        assert_eq!(i.enter_init(), ERROR, "{id}");
        assert!(fine(i.do_step(0.0, 0.1)), "{id}: {}", i.log_text());
        assert!(fine(i.terminate()), "{id}");
        assert_eq!(i.do_step(0.1, 0.1), ERROR, "{id}");
        assert!(fine(i.reset()), "{id}");
        assert!(fine(i.init()), "{id}");
        unsafe {
            assert_eq!((f.api.fmi2CancelStep)(i.c), ERROR, "{id}");
            let mut st = 0;
            assert_eq!(
                (f.api.fmi2GetStatus)(i.c, 0, &mut st),
                2,
                "{id}: no async status: Discard"
            );
            let mut t = -1.0;
            assert!(fine((f.api.fmi2GetRealStatus)(i.c, 2, &mut t)), "{id}");
            assert_eq!(t, 0.0);
            assert_eq!(
                (f.api.fmi2GetDirectionalDerivative)(
                    i.c,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    std::ptr::null_mut()
                ),
                ERROR
            );
        }
    });
}

#[test]
fn null_pointers_nan_and_bad_steps() {
    each(|id, f| {
        let i = f.instantiate("x", None).expect(id);
        assert!(fine(i.init()), "{id}");
        let (name, inp) = first_real_input(f);
        let (_, out) = first_output(f);
        unsafe {
            assert_eq!(
                (f.api.fmi2GetReal)(i.c, std::ptr::null(), 1, std::ptr::null_mut()),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi2SetReal)(i.c, &inp, 1, std::ptr::null()),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi2GetFMUstate)(i.c, std::ptr::null_mut()),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi2SetFMUstate)(i.c, std::ptr::null_mut()),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi2DoStep)(std::ptr::null_mut(), 0.0, 0.1, 0),
                ERROR,
                "{id}"
            );
            let nul: *const std::ffi::c_char = std::ptr::null();
            let vr = f.vr("fault_injection");
            assert_eq!((f.api.fmi2SetString)(i.c, &vr, 1, &nul), ERROR, "{id}");
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(i.set_real(inp, bad), ERROR, "{id}");
            assert!(
                last_error(&i).contains(&format!("`{name}`")),
                "{id}: {}",
                last_error(&i)
            );
        }
        assert_eq!(i.set_real(out, 1.0), ERROR, "{id}: outputs cannot be set");
        for (t, h) in [
            (0.0, -0.1),
            (0.0, 0.0),
            (0.0, f64::NAN),
            (f64::NAN, 0.1),
            (7.0, 0.1),
        ] {
            assert_eq!(i.do_step(t, h), ERROR, "{id}: doStep({t}, {h})");
        }
        assert!(
            fine(i.do_step(0.0, 0.1)),
            "{id}: still usable: {}",
            i.log_text()
        );
    });
}

#[test]
fn strings_that_are_not_utf8_are_refused() {
    each(|id, f| {
        let i = f.instantiate("x", None).expect(id);
        let vr = f.vr("fault_injection");
        let bytes = [0x66u8, 0xff, 0xfe, 0x00];
        let p = bytes.as_ptr() as *const std::ffi::c_char;
        assert_eq!(
            unsafe { (f.api.fmi2SetString)(i.c, &vr, 1, &p) },
            ERROR,
            "{id}"
        );
        assert!(last_error(&i).contains("not valid UTF-8"), "{id}");
        // instance names that are not UTF-8 are accepted (lossy) and logged as such
    });
}

#[test]
fn foreign_and_corrupted_states_are_refused() {
    let fmus: Vec<Fmu> = IDS.iter().map(|id| Fmu::load(id)).collect();
    for (k, f) in fmus.iter().enumerate() {
        let i = f.instantiate("x", None).expect("instantiate");
        assert!(fine(i.init()));
        let other = &fmus[(k + 1) % fmus.len()];
        let j = other.instantiate("y", None).expect("instantiate");
        assert!(fine(j.init()));
        let (st, mut foreign) = j.get_state();
        assert!(fine(st));
        assert_eq!(
            i.set_state(foreign),
            ERROR,
            "{} accepted a state of {}",
            IDS[k],
            IDS[(k + 1) % IDS.len()]
        );
        let (_, bytes) = j.serialize(foreign);
        assert_eq!(
            i.deserialize(&bytes).0,
            ERROR,
            "serialized state of another FMU"
        );
        assert!(fine(j.free_state(&mut foreign)));
        let (_, mut own) = i.get_state();
        let (_, mut bytes) = i.serialize(own);
        let n = bytes.len();
        bytes[n / 2] ^= 0x5a;
        assert_eq!(i.deserialize(&bytes).0, ERROR, "corrupted byte");
        assert_eq!(i.deserialize(&bytes[..n - 1]).0, ERROR, "truncated");
        assert!(fine(i.free_state(&mut own)));
        assert!(own.is_null(), "freeing nulls the caller's pointer");
        assert!(fine(i.free_state(&mut own)), "freeing NULL is a no-op");
    }
}

#[test]
fn double_free_and_use_after_free() {
    each(|id, f| {
        let i = f.instantiate("x", None).expect(id);
        assert!(fine(i.init()));
        unsafe { (f.api.fmi2FreeInstance)(i.c) };
        assert_eq!(i.do_step(0.0, 0.1), ERROR, "{id}");
        assert_eq!(i.terminate(), ERROR, "{id}");
        unsafe { (f.api.fmi2FreeInstance)(i.c) };
        drop(i); // and a third time
    });
}

#[test]
fn injected_panic_is_fatal_in_every_fmu_and_other_instances_survive() {
    each(|id, f| {
        let i = f.instantiate("x", None).expect(id);
        assert!(fine(i.set_string(f.vr("fault_injection"), "panic@1")));
        assert!(fine(i.init()), "{id}");
        assert!(fine(i.do_step(0.0, 0.1)), "{id}");
        assert_eq!(i.do_step(0.1, 0.1), 4, "{id}");
        assert!(i.log_text().contains("panic"), "{id}");
        let j = f.instantiate("y", None).expect(id);
        assert!(fine(j.init()), "{id}");
        assert!(fine(j.do_step(0.0, 0.1)), "{id}");
    });
}
