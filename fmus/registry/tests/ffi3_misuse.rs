//! The FMI 3.0 side of ffi_misuse.rs: a hostile host against every packaged FMI 3.0 FMU
//! (target/fmus/fmi3/<Id>, built by `cargo xtask fmus`): wrong instantiation token and
//! interfaces, calls out of order, NULL pointers, NaN, wrong value references and counts,
//! fmi2 calls on an FMI 3.0 instance, panics, foreign and corrupted FMU states. Each must
//! give fmi3Error (NULL from an instantiate function, fmi3Fatal after a panic) with a log
//! message, never a crash or undefined behaviour. `cargo xtask test` also runs this binary
//! under valgrind memcheck.

use drape_fmi2::abi::Fmi2Symbols;
use drape_testhost::fmi3::{Fmu3, Instance3};
use std::ffi::CString;

const OK: i32 = 0;
const WARNING: i32 = 1;
const DISCARD: i32 = 2;
const ERROR: i32 = 3;
const FATAL: i32 = 4;
const IDS: [&str; 5] = [
    "Vehicle",
    "SensorSuite",
    "EstimatorController",
    "Planner",
    "PassThrough",
];

/// OK or Warning (the Planner warns with default inputs, which is legitimate).
fn fine(st: i32) -> bool {
    st == OK || st == WARNING
}

/// The first Float64 variable of the given causality (name, FMI 3.0 value reference).
fn first_float64(f: &Fmu3, causality: &str) -> (String, u32) {
    let want = format!("causality=\"{causality}\"");
    for v in f.model_description.split("<Float64 ").skip(1) {
        let head = v.split('>').next().unwrap_or("");
        if head.contains(&want) {
            let name = head
                .split("name=\"")
                .nth(1)
                .and_then(|r| r.split('"').next())
                .unwrap_or("");
            return (name.to_string(), f.vr(name));
        }
    }
    panic!("no Float64 {causality}")
}

fn each(mut test: impl FnMut(&str, &Fmu3)) {
    for id in IDS {
        let f = Fmu3::load(id);
        test(id, &f);
    }
}

#[test]
fn wrong_token_event_mode_and_other_interfaces_give_null() {
    each(|id, f| {
        let logs = f
            .instantiate_with("x", Some("{not-the-token}"), false)
            .err()
            .unwrap_or_else(|| panic!("{id}"));
        assert!(
            logs.iter()
                .any(|l| l.message.contains("instantiationToken mismatch")),
            "{id}: {logs:?}"
        );
        let logs = f.instantiate_with("x", None, true).err().expect(id);
        assert!(
            logs.iter().any(|l| l.message.contains("Event Mode")),
            "{id}"
        );
        assert!(f.instantiate_with("", None, false).is_err(), "{id}");
        let (logs, cb) = Fmu3::logger();
        let env = &*logs as *const _ as *mut std::ffi::c_void;
        let n = CString::new("x").unwrap();
        let t = CString::new(f.token.as_str()).unwrap();
        let me = unsafe {
            (f.api.fmi3InstantiateModelExchange)(
                n.as_ptr(),
                t.as_ptr(),
                std::ptr::null(),
                0,
                0,
                env,
                cb,
            )
        };
        assert!(me.is_null(), "{id}");
        let logged = logs.lock().unwrap().clone();
        assert!(
            logged
                .iter()
                .any(|l| l.message.contains("no Model Exchange")),
            "{id}: {logged:?}"
        );
        // Not the FMI 2.0 GUID either: the two descriptions have different identities.
        let guid =
            std::fs::read_to_string(f.dir.join("../../").join(id).join("modelDescription.xml"))
                .ok()
                .and_then(|x| {
                    x.split("guid=\"")
                        .nth(1)
                        .and_then(|r| r.split('"').next())
                        .map(String::from)
                })
                .expect("the FMI 2.0 tree beside");
        assert_ne!(guid, f.token, "{id}");
        assert!(f.instantiate_with("x", Some(&guid), false).is_err(), "{id}");
    });
}

#[test]
fn every_call_out_of_order_is_an_error_with_a_message() {
    each(|id, f| {
        let i = f.instantiate("x").expect(id);
        let (_, out) = first_float64(f, "output");
        let n0 = i.logs().len();
        assert_eq!(i.do_step(0.0, 0.1).status, ERROR, "{id}");
        assert_eq!(i.get_float64(out).0, ERROR, "{id}");
        assert_eq!(i.exit_init(), ERROR, "{id}");
        assert_eq!(i.terminate(), ERROR, "{id}");
        assert_eq!(unsafe { (f.api.fmi3EnterStepMode)(i.c) }, ERROR, "{id}");
        assert!(i.logs().len() >= n0 + 5, "{id}: every refusal is logged");
        assert!(i.last_message().contains("not allowed in state"), "{id}");
        assert!(fine(i.init()), "{id}: {:?}", i.logs());
        assert_eq!(i.enter_init(0.0), ERROR, "{id}");
        assert_eq!(unsafe { (f.api.fmi3EnterStepMode)(i.c) }, ERROR, "{id}");
        assert_eq!(unsafe { (f.api.fmi3EnterEventMode)(i.c) }, ERROR, "{id}");
        let r = i.do_step(0.0, 0.1);
        assert!(fine(r.status), "{id}: {:?}", i.logs());
        assert_eq!(
            (
                r.event_handling_needed,
                r.terminate_simulation,
                r.early_return
            ),
            (false, false, false),
            "{id}"
        );
        assert_eq!(r.last_successful_time, 0.1, "{id}");
        // `time` is the independent variable: readable, not settable.
        assert_eq!(i.get_float64(0), (OK, 0.1), "{id}");
        assert_eq!(i.set_float64(0, 1.0), ERROR, "{id}");
        assert!(fine(i.terminate()), "{id}");
        assert_eq!(i.do_step(0.1, 0.1).status, ERROR, "{id}");
        assert!(fine(i.reset()), "{id}");
        assert!(fine(i.init()), "{id}");
        unsafe {
            let mut n = 0usize;
            assert_eq!(
                (f.api.fmi3GetNumberOfContinuousStates)(i.c, &mut n),
                ERROR,
                "{id}"
            );
            assert_eq!((f.api.fmi3GetClock)(i.c, &0, 1, &mut 0u8), ERROR, "{id}");
            assert!(i.last_message().contains("not supported"), "{id}");
            let mut x = 0f32;
            assert_eq!((f.api.fmi3GetFloat32)(i.c, &1, 1, &mut x, 1), ERROR, "{id}");
        }
    });
}

#[test]
fn null_pointers_nan_wrong_references_and_counts() {
    each(|id, f| {
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.init()), "{id}");
        let (name, inp) = first_float64(f, "input");
        let (_, out) = first_float64(f, "output");
        let null_f64: *mut f64 = std::ptr::null_mut();
        unsafe {
            assert_eq!(
                (f.api.fmi3GetFloat64)(i.c, std::ptr::null(), 1, null_f64, 1),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi3SetFloat64)(i.c, &inp, 1, std::ptr::null(), 1),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi3GetFMUState)(i.c, std::ptr::null_mut()),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi3SetFMUState)(i.c, std::ptr::null_mut()),
                ERROR,
                "{id}"
            );
            let (mut e, mut t, mut r, mut l) = (0u8, 0u8, 0u8, 0.0);
            assert_eq!(
                (f.api.fmi3DoStep)(
                    std::ptr::null_mut(),
                    0.0,
                    0.1,
                    1,
                    &mut e,
                    &mut t,
                    &mut r,
                    &mut l
                ),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi3DoStep)(
                    i.c,
                    0.0,
                    0.1,
                    1,
                    std::ptr::null_mut(),
                    &mut t,
                    &mut r,
                    &mut l
                ),
                ERROR,
                "{id}"
            );
            let nul: *const std::ffi::c_char = std::ptr::null();
            let vr = f.vr("fault_injection");
            assert_eq!((f.api.fmi3SetString)(i.c, &vr, 1, &nul, 1), ERROR, "{id}");
            // nValues must equal nValueReferences (no arrays).
            let mut two = [0.0; 2];
            assert_eq!(
                (f.api.fmi3GetFloat64)(i.c, &out, 1, two.as_mut_ptr(), 2),
                ERROR,
                "{id}"
            );
            assert!(i.last_message().contains("nValues"), "{id}");
            // An Int32 getter on a Float64, a value reference no variable has.
            let mut k = 0i32;
            assert_eq!((f.api.fmi3GetInt32)(i.c, &out, 1, &mut k, 1), ERROR, "{id}");
            assert!(i.last_message().contains("not a Int32 variable"), "{id}");
            let mut x = 0.0;
            assert_eq!(
                (f.api.fmi3GetFloat64)(i.c, &999_999, 1, &mut x, 1),
                ERROR,
                "{id}"
            );
            assert_eq!(
                (f.api.fmi3GetFloat64)(i.c, &u32::MAX, 1, &mut x, 1),
                ERROR,
                "{id}"
            );
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(i.set_float64(inp, bad), ERROR, "{id}");
            assert!(
                i.last_message().contains(&format!("`{name}`")),
                "{id}: {}",
                i.last_message()
            );
        }
        assert_eq!(
            i.set_float64(out, 1.0),
            ERROR,
            "{id}: outputs cannot be set"
        );
        for (t, h) in [
            (0.0, -0.1),
            (0.0, 0.0),
            (0.0, f64::NAN),
            (f64::NAN, 0.1),
            (7.0, 0.1),
        ] {
            assert_eq!(i.do_step(t, h).status, ERROR, "{id}: doStep({t}, {h})");
        }
        assert!(
            fine(i.do_step(0.0, 0.1).status),
            "{id}: still usable: {:?}",
            i.logs()
        );
    });
}

/// An FMI 3.0 instance refuses the fmi2 functions of the same library, and the reverse.
#[test]
fn fmi2_calls_on_an_fmi3_instance_are_refused() {
    each(|id, f| {
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.init()), "{id}");
        let fmi2 = unsafe { Fmi2Symbols::load(&f.lib) }
            .complete()
            .expect("fmi2 symbols");
        assert_eq!(
            unsafe { (fmi2.fmi2DoStep)(i.c, 0.0, 0.1, 1) },
            ERROR,
            "{id}"
        );
        assert!(
            i.last_message().contains("fmi3InstantiateCoSimulation"),
            "{id}"
        );
        assert!(
            fine(i.do_step(0.0, 0.1).status),
            "{id}: unchanged by the refusal"
        );
    });
}

#[test]
fn panics_and_faults_end_in_the_documented_statuses() {
    each(|id, f| {
        let vr = f.vr("fault_injection");
        // A panic inside the step: fmi3Fatal, logged; the instance then refuses everything.
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.set_string(vr, "panic@0")), "{id}");
        assert!(fine(i.init()), "{id}");
        assert_eq!(i.do_step(0.0, 0.1).status, FATAL, "{id}");
        assert!(i.logs().iter().any(|l| l.message.contains("panic")), "{id}");
        assert_eq!(i.do_step(0.0, 0.1).status, ERROR, "{id}");
        assert_eq!(i.reset(), ERROR, "{id}: Fatal is final");
        drop(i);
        // The model asks to end the simulation: fmi3Discard, terminateSimulation, the time of
        // the last step that was taken.
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.set_string(vr, "terminate@1")), "{id}");
        assert!(fine(i.init()), "{id}");
        assert!(fine(i.do_step(0.0, 0.1).status), "{id}");
        let r = i.do_step(0.1, 0.1);
        assert_eq!((r.status, r.terminate_simulation), (DISCARD, true), "{id}");
        assert_eq!(r.last_successful_time, 0.1, "{id}");
        assert!(fine(i.terminate()), "{id}");
        drop(i);
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.set_string(vr, "error@0")), "{id}");
        assert!(fine(i.init()), "{id}");
        assert_eq!(i.do_step(0.0, 0.1).status, ERROR, "{id}");
    });
}

/// Rollback: a saved, serialized and restored state continues bit for bit; a corrupted
/// buffer, another FMU's state and an FMI 2.0 instance's state are refused.
#[test]
fn fmu_states_round_trip_and_foreign_states_are_refused() {
    let other = Fmu3::load("PassThrough");
    each(|id, f| {
        let i = f.instantiate("x").expect(id);
        assert!(fine(i.init()), "{id}");
        let (_, out) = first_float64(f, "output");
        let run = |i: &Instance3, from: usize| -> Vec<u64> {
            (from..from + 3)
                .map(|k| {
                    assert!(fine(i.do_step(k as f64 * 0.1, 0.1).status), "{id}");
                    i.get_float64(out).1.to_bits()
                })
                .collect()
        };
        run(&i, 0);
        let (st, mut s) = i.get_state();
        assert_eq!(st, OK, "{id}");
        let (st, bytes) = i.serialize(s);
        assert_eq!(st, OK, "{id}");
        let a = run(&i, 3);
        assert_eq!(i.set_state(s), OK, "{id}");
        let b = run(&i, 3);
        let (st, mut s2) = i.deserialize(&bytes);
        assert_eq!(st, OK, "{id}");
        assert_eq!(i.set_state(s2), OK, "{id}");
        let c = run(&i, 3);
        assert_eq!((&a, &a), (&b, &c), "{id}");
        let mut bad = bytes.clone();
        let last = bad.len() - 1;
        bad[last] ^= 0xff;
        assert_eq!(i.deserialize(&bad).0, ERROR, "{id}");
        assert_eq!(i.deserialize(&bytes[..10]).0, ERROR, "{id}");
        if id != "PassThrough" {
            let j = other.instantiate("o").expect("PassThrough");
            assert!(fine(j.init()));
            let (_, mut foreign) = j.get_state();
            assert_eq!(i.set_state(foreign), ERROR, "{id}: another FMU's state");
            let (_, fb) = j.serialize(foreign);
            assert_eq!(i.deserialize(&fb).0, ERROR, "{id}: another FMU's bytes");
            assert_eq!(j.free_state(&mut foreign), OK);
        }
        assert_eq!(i.free_state(&mut s), OK, "{id}");
        assert!(s.is_null(), "{id}");
        assert_eq!(i.free_state(&mut s), OK, "{id}: freeing NULL is a no-op");
        assert_eq!(i.free_state(&mut s2), OK, "{id}");
    });
}

/// The FMUs with FMI 3.0 array parameters: the structural parameter and its two arrays
/// (x strictly increasing, depth), and a valid profile for each (covering the default
/// world's track and sphere for the SensorSuite).
const ARRAYS: [(&str, &str, [&str; 2]); 2] = [
    ("Planner", "prior_map_n", ["prior_map_x", "prior_map_depth"]),
    (
        "SensorSuite",
        "seafloor_n",
        ["seafloor_x", "seafloor_depth"],
    ),
];
const PROFILE: [f64; 6] = [-1000.0, 1500.0, 6000.0, 1990.0, 2010.0, 1995.0];

fn set_u64(i: &Instance3, vr: u32, n: u64) -> i32 {
    unsafe { (i.fmu.api.fmi3SetUInt64)(i.c, &vr, 1, &n, 1) }
}

fn get_u64(i: &Instance3, vr: u32) -> (i32, u64) {
    let mut n = u64::MAX;
    let st = unsafe { (i.fmu.api.fmi3GetUInt64)(i.c, &vr, 1, &mut n, 1) };
    (st, n)
}

fn set_f64s(i: &Instance3, vrs: &[u32], vals: &[f64]) -> i32 {
    unsafe { (i.fmu.api.fmi3SetFloat64)(i.c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len()) }
}

fn get_f64s(i: &Instance3, vrs: &[u32], n: usize) -> (i32, Vec<f64>) {
    let mut out = vec![f64::NAN; n];
    let st =
        unsafe { (i.fmu.api.fmi3GetFloat64)(i.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
    (st, out)
}

/// Configuration Mode, then `n` for the structural parameter `len`.
fn configure(i: &Instance3, len: u32, n: u64) {
    assert_eq!(unsafe { (i.fmu.api.fmi3EnterConfigurationMode)(i.c) }, OK);
    assert_eq!(set_u64(i, len, n), OK, "{:?}", i.logs());
    assert_eq!(unsafe { (i.fmu.api.fmi3ExitConfigurationMode)(i.c) }, OK);
}

#[test]
fn structural_parameters_are_set_in_configuration_mode_only() {
    for (id, n, [xs, ds]) in ARRAYS {
        let f = Fmu3::load(id);
        let i = f.instantiate("x").expect(id);
        let len = f.vr(n);
        assert_eq!(set_u64(&i, len, 3), ERROR, "{id}: in Instantiated");
        let msg = i.last_message();
        assert!(
            msg.contains(&format!("`{n}`")) && msg.contains("Configuration Mode"),
            "{id}: {msg}"
        );
        assert_eq!(get_u64(&i, len), (OK, 0), "{id}: start 0");
        let enter = || unsafe { (f.api.fmi3EnterConfigurationMode)(i.c) };
        let exit = || unsafe { (f.api.fmi3ExitConfigurationMode)(i.c) };
        assert_eq!(exit(), ERROR, "{id}: not in Configuration Mode");
        assert_eq!(enter(), OK, "{id}");
        assert_eq!(
            i.enter_init(0.0),
            ERROR,
            "{id}: exit Configuration Mode first"
        );
        assert_eq!(
            set_u64(&i, len, 1 << 40),
            ERROR,
            "{id}: beyond MAX_ARRAY_LEN"
        );
        assert!(i.last_message().contains("largest array length"), "{id}");
        assert_eq!(set_u64(&i, len + 1, 3), ERROR, "{id}: no such UInt64");
        assert_eq!(set_u64(&i, len, 3), OK, "{id}");
        assert_eq!(get_u64(&i, len), (OK, 3), "{id}");
        assert_eq!(exit(), OK, "{id}");
        assert_eq!(set_u64(&i, len, 4), ERROR, "{id}: back in Instantiated");
        assert_eq!(get_u64(&i, len), (OK, 3), "{id}: unchanged by the refusal");
        // Three elements of 0 are no profile (x not increasing): the model says so.
        assert_eq!(i.init(), ERROR, "{id}");
        assert_eq!(i.reset(), OK, "{id}");
        configure(&i, len, 3);
        assert_eq!(set_f64s(&i, &[f.vr(xs), f.vr(ds)], &PROFILE), OK, "{id}");
        assert!(fine(i.init()), "{id}: {:?}", i.logs());
        assert_eq!(enter(), ERROR, "{id}: only from Instantiated");
        assert_eq!(set_u64(&i, len, 4), ERROR, "{id}: after initialization");
        assert_eq!(i.reset(), OK, "{id}");
        assert_eq!(get_u64(&i, len), (OK, 0), "{id}: reset to the start");
        // The FMI 2.0 build of the same binary has neither variable.
        let f2 = drape_testhost::Fmu::load(id);
        assert!(!f2.model_description.contains(&format!("\"{n}\"")), "{id}");
    }
    let v = Fmu3::load("Vehicle");
    let i = v.instantiate("x").expect("Vehicle");
    assert_eq!(unsafe { (v.api.fmi3EnterConfigurationMode)(i.c) }, ERROR);
    assert!(i.last_message().contains("no structural parameters"));
}

#[test]
fn arrays_take_their_length_in_values_round_trip_and_ride_in_fmu_states() {
    for (id, n, [xs, ds]) in ARRAYS {
        let f = Fmu3::load(id);
        let i = f.instantiate("x").expect(id);
        let (len, xa, da) = (f.vr(n), f.vr(xs), f.vr(ds));
        assert_eq!(set_f64s(&i, &[xa], &[]), OK, "{id}: length 0, no values");
        assert_eq!(
            set_f64s(&i, &[xa], &[1.0]),
            ERROR,
            "{id}: one value for none"
        );
        configure(&i, len, 3);
        // nValues = 3 + 3: one per value reference, or one short, is refused naming the array.
        for bad in [2, 5, 7] {
            let vals = vec![1.0; bad];
            assert_eq!(set_f64s(&i, &[xa, da], &vals), ERROR, "{id}: {bad} values");
            let msg = i.last_message();
            assert!(
                msg.contains("nValues") && msg.contains(&format!("`{xs}` has 3 elements")),
                "{id}: {msg}"
            );
        }
        let mut nan = PROFILE;
        nan[4] = f64::NAN;
        assert_eq!(set_f64s(&i, &[xa, da], &nan), ERROR, "{id}: NaN");
        assert!(i.last_message().contains(&format!("`{ds}`")), "{id}");
        assert_eq!(
            set_f64s(&i, &[xa, da], &PROFILE),
            OK,
            "{id}: {:?}",
            i.logs()
        );
        assert!(fine(i.init()), "{id}: {:?}", i.logs());
        assert_eq!(get_f64s(&i, &[xa, da], 6), (OK, PROFILE.to_vec()), "{id}");
        assert_eq!(get_f64s(&i, &[da], 3).1, PROFILE[3..].to_vec(), "{id}");
        assert_eq!(get_f64s(&i, &[xa, da], 2).0, ERROR, "{id}: nValues = nvr");
        assert_eq!(
            set_f64s(&i, &[xa, da], &PROFILE),
            ERROR,
            "{id}: a fixed parameter after initialization"
        );
        assert!(fine(i.do_step(0.0, 0.1).status), "{id}: {:?}", i.logs());
        let (st, mut s) = i.get_state();
        assert_eq!(st, OK, "{id}");
        let (st, bytes) = i.serialize(s);
        assert_eq!(st, OK, "{id}");
        assert_eq!(i.reset(), OK, "{id}");
        assert_eq!(get_u64(&i, len), (OK, 0), "{id}");
        assert_eq!(i.set_state(s), OK, "{id}");
        assert_eq!(get_u64(&i, len), (OK, 3), "{id}");
        assert_eq!(get_f64s(&i, &[xa, da], 6), (OK, PROFILE.to_vec()), "{id}");
        assert_eq!(i.reset(), OK, "{id}");
        let (st, mut s2) = i.deserialize(&bytes);
        assert_eq!(st, OK, "{id}");
        assert_eq!(i.set_state(s2), OK, "{id}");
        assert_eq!(get_f64s(&i, &[xa, da], 6), (OK, PROFILE.to_vec()), "{id}");
        assert!(fine(i.do_step(0.1, 0.1).status), "{id}: {:?}", i.logs());
        assert_eq!(i.free_state(&mut s), OK, "{id}");
        assert_eq!(i.free_state(&mut s2), OK, "{id}");
        // fmi2 calls on an array's value reference: unknown in the FMI 2.0 build.
        let f2 = drape_testhost::Fmu::load(id);
        let j = f2.instantiate("y", None).expect(id);
        assert_eq!(j.set_real(xa, 1.0), ERROR, "{id}");
        assert!(j.log_text().contains("unknown"), "{id}: {}", j.log_text());
    }
}

#[test]
fn the_model_refuses_an_invalid_profile_and_arrays_beside_a_csv() {
    for (id, n, [xs, ds]) in ARRAYS {
        let f = Fmu3::load(id);
        let (len, xa, da) = (f.vr(n), f.vr(xs), f.vr(ds));
        let i = f.instantiate("x").expect(id);
        configure(&i, len, 3);
        let mut unsorted = PROFILE;
        unsorted.swap(0, 1);
        assert_eq!(set_f64s(&i, &[xa, da], &unsorted), OK, "{id}");
        assert_eq!(i.init(), ERROR, "{id}: x not increasing");
        assert!(
            i.logs()
                .iter()
                .any(|l| l.message.contains(&format!("`{xs}`"))),
            "{id}"
        );
        let i = f.instantiate("y").expect(id);
        configure(&i, len, 1);
        assert_eq!(set_f64s(&i, &[xa, da], &[0.0, 100.0]), OK, "{id}");
        assert_eq!(i.init(), ERROR, "{id}: one node");
        let i = f.instantiate("z").expect(id);
        configure(&i, len, 3);
        assert_eq!(set_f64s(&i, &[xa, da], &PROFILE), OK, "{id}");
        let csv = if id == "Planner" {
            "prior_map_csv"
        } else {
            "seafloor_csv"
        };
        assert_eq!(i.set_string(f.vr(csv), "profile.csv"), OK, "{id}");
        assert_eq!(i.init(), ERROR, "{id}: arrays and a CSV");
        assert!(
            i.logs().iter().any(|l| l.message.contains("not both")),
            "{id}: {:?}",
            i.logs()
        );
    }
}
