//! A minimal FMI 2.0 Co-Simulation host for tests: loads an FMU's shared library the way
//! a foreign host does (dlopen + dlsym), collects log messages, and exposes raw calls so
//! tests can also call things out of order or with bad arguments.
// The host deliberately passes whatever pointers a test gives it: the FMU must cope.
#![allow(clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use drape_fmi2::abi::*;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One log message as the host received it.
#[derive(Debug, Clone)]
pub struct LogEntry {
    pub status: i32,
    pub category: String,
    pub message: String,
}

type Logs = Mutex<Vec<LogEntry>>;

unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    cat: *const c_char,
    msg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    let logs = &*(env as *const Logs);
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    // The message is a printf format; drape FMUs escape '%' as "%%".
    let entry = LogEntry {
        status,
        category: s(cat),
        message: s(msg).replace("%%", "%"),
    };
    if let Ok(mut l) = logs.lock() {
        l.push(entry);
    }
}

/// The FMI functions of one loaded library (drape-fmi2's table, generated from its one list).
pub type Api = Fmi2Functions;

/// A loaded FMU (unpacked tree as produced by `cargo xtask fmus` in target/fmus/<Id>/).
pub struct Fmu {
    _lib: Option<libloading::Library>,
    pub api: Api,
    pub dir: PathBuf,
    pub guid: String,
    pub model_description: String,
}

/// Where `cargo xtask fmus` puts the packaged FMUs: $DRAPE_FMU_DIR or <repo>/target/fmus.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("DRAPE_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmus"))
}

impl Fmu {
    /// Load the unpacked FMU `id`. Panics with a hint when it has not been built.
    pub fn load(id: &str) -> Fmu {
        let dir = fmu_dir().join(id);
        let md_path = dir.join("modelDescription.xml");
        let md = std::fs::read_to_string(&md_path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; run `cargo xtask fmus` first (cargo xtask test does)",
                md_path.display()
            )
        });
        let guid = md
            .split("guid=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .expect("guid attribute")
            .to_string();
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        // SAFETY: loading our own FMU library; its initializers are Rust's std only.
        let lib = unsafe { libloading::Library::new(&so) }
            .unwrap_or_else(|e| panic!("{}: {e}", so.display()));
        // SAFETY: an FMU binary; its FMI symbols have the FMI 2.0 signatures.
        let api = unsafe { Fmi2Symbols::load(&lib) }
            .complete()
            .unwrap_or_else(|name| panic!("{}: FMI 2.0 symbol {name} missing", so.display()));
        Fmu {
            _lib: Some(lib),
            api,
            dir,
            guid,
            model_description: md,
        }
    }

    /// An FMU linked into this process (see [`Fmu::of_model`]); used by fuzz targets,
    /// which need the FMU's code instrumented in the same binary.
    pub fn in_process(api: Api, model_description: String) -> Fmu {
        let guid = model_description
            .split("guid=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .unwrap_or_default()
            .to_string();
        Fmu {
            _lib: None,
            api,
            dir: PathBuf::from("."),
            guid,
            model_description,
        }
    }

    /// The FMU of model type `M`, linked into this process, with its generated description.
    pub fn of_model<M: drape_export::Model>() -> Fmu {
        Fmu::in_process(
            Fmi2Functions::of::<drape_export::ffi::Kit<M>>(),
            drape_export::xml::model_description(M::TABLE),
        )
    }

    /// Value reference of variable `name` from the modelDescription.
    pub fn vr(&self, name: &str) -> u32 {
        let key = format!("name=\"{name}\" valueReference=\"");
        self.model_description
            .split(&key)
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no variable `{name}`"))
    }

    /// Instantiate as Co-Simulation with the given GUID (None = the right one).
    pub fn instantiate(
        &self,
        name: &str,
        guid: Option<&str>,
    ) -> Result<Instance<'_>, Vec<LogEntry>> {
        let logs: Box<Logs> = Box::new(Mutex::new(Vec::new()));
        let cb = fmi2CallbackFunctions {
            // SAFETY: on x86_64 SysV (and aarch64) a non-variadic callee is ABI-compatible
            // with a variadic call whose extra arguments it never reads.
            logger: Some(unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(
                        *mut c_void,
                        *const c_char,
                        c_int,
                        *const c_char,
                        *const c_char,
                    ),
                    fmi2CallbackLogger,
                >(logger)
            }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*logs as *const Logs as *mut c_void,
        };
        let n = CString::new(name).expect("name");
        let g = CString::new(guid.unwrap_or(&self.guid)).expect("guid");
        let res = CString::new(format!("file://{}/resources", self.dir.display())).expect("uri");
        let c = unsafe {
            (self.api.fmi2Instantiate)(
                n.as_ptr(),
                FMI2_CO_SIMULATION,
                g.as_ptr(),
                res.as_ptr(),
                &cb,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(logs.lock().map(|l| l.clone()).unwrap_or_default());
        }
        Ok(Instance { fmu: self, c, logs })
    }
}

/// One instance; freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: fmi2Component,
    logs: Box<Logs>,
}

// SAFETY: an instance is only used from one thread at a time (FMI 2.0 rule), and the kit
// keeps no thread-affine state.
unsafe impl Send for Instance<'_> {}

impl Instance<'_> {
    pub fn logs(&self) -> Vec<LogEntry> {
        self.logs.lock().map(|l| l.clone()).unwrap_or_default()
    }
    pub fn log_text(&self) -> String {
        self.logs()
            .iter()
            .map(|e| format!("[{}:{}] {}", e.status, e.category, e.message))
            .collect::<Vec<_>>()
            .join("\n")
    }
    pub fn setup(&self, start: f64) -> i32 {
        unsafe { (self.fmu.api.fmi2SetupExperiment)(self.c, 0, 0.0, start, 0, 0.0) }
    }
    pub fn enter_init(&self) -> i32 {
        unsafe { (self.fmu.api.fmi2EnterInitializationMode)(self.c) }
    }
    pub fn exit_init(&self) -> i32 {
        unsafe { (self.fmu.api.fmi2ExitInitializationMode)(self.c) }
    }
    /// setup + enter + exit.
    pub fn init(&self) -> i32 {
        self.setup(0.0).max(self.enter_init()).max(self.exit_init())
    }
    pub fn set_real(&self, vr: u32, v: f64) -> i32 {
        unsafe { (self.fmu.api.fmi2SetReal)(self.c, &vr, 1, &v) }
    }
    pub fn set_integer(&self, vr: u32, v: i32) -> i32 {
        unsafe { (self.fmu.api.fmi2SetInteger)(self.c, &vr, 1, &v) }
    }
    pub fn set_boolean(&self, vr: u32, v: bool) -> i32 {
        let b = v as c_int;
        unsafe { (self.fmu.api.fmi2SetBoolean)(self.c, &vr, 1, &b) }
    }
    pub fn set_string(&self, vr: u32, v: &str) -> i32 {
        let s = CString::new(v).expect("string");
        let p = s.as_ptr();
        unsafe { (self.fmu.api.fmi2SetString)(self.c, &vr, 1, &p) }
    }
    pub fn get_real(&self, vr: u32) -> (i32, f64) {
        let mut v = f64::NAN;
        let s = unsafe { (self.fmu.api.fmi2GetReal)(self.c, &vr, 1, &mut v) };
        (s, v)
    }
    pub fn get_reals(&self, vrs: &[u32]) -> (i32, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let s =
            unsafe { (self.fmu.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn get_integer(&self, vr: u32) -> (i32, i32) {
        let mut v = 0;
        let s = unsafe { (self.fmu.api.fmi2GetInteger)(self.c, &vr, 1, &mut v) };
        (s, v)
    }
    pub fn get_string(&self, vr: u32) -> (i32, String) {
        let mut p: fmi2String = std::ptr::null();
        let s = unsafe { (self.fmu.api.fmi2GetString)(self.c, &vr, 1, &mut p) };
        let v = if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        };
        (s, v)
    }
    pub fn do_step(&self, t: f64, h: f64) -> i32 {
        unsafe { (self.fmu.api.fmi2DoStep)(self.c, t, h, 1) }
    }
    pub fn terminate(&self) -> i32 {
        unsafe { (self.fmu.api.fmi2Terminate)(self.c) }
    }
    pub fn reset(&self) -> i32 {
        unsafe { (self.fmu.api.fmi2Reset)(self.c) }
    }
    pub fn get_state(&self) -> (i32, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe { (self.fmu.api.fmi2GetFMUstate)(self.c, &mut s) };
        (st, s)
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> i32 {
        unsafe { (self.fmu.api.fmi2SetFMUstate)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> i32 {
        unsafe { (self.fmu.api.fmi2FreeFMUstate)(self.c, s) }
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> (i32, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { (self.fmu.api.fmi2SerializedFMUstateSize)(self.c, s, &mut n) };
        if st != 0 {
            return (st, Vec::new());
        }
        let mut buf = vec![0u8; n];
        let st = unsafe {
            (self.fmu.api.fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n)
        };
        (st, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, fmi2FMUstate) {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe {
            (self.fmu.api.fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        (st, s)
    }
}

/// Check that FMU state save/restore and serialize/deserialize reproduce a continuation:
/// `drive(k0)` steps from step index `k0` and returns what it observed. Drives from 0, saves,
/// then compares three continuations from `save_at` (original, restored, deserialized).
pub fn assert_state_round_trip<T: PartialEq + std::fmt::Debug>(
    i: &Instance,
    save_at: usize,
    mut drive: impl FnMut(usize) -> T,
) {
    drive(0);
    let (s, mut st) = i.get_state();
    assert_eq!(s, 0, "fmi2GetFMUstate");
    let (s, bytes) = i.serialize(st);
    assert_eq!(s, 0, "serialize");
    let a = drive(save_at);
    assert_eq!(i.set_state(st), 0, "fmi2SetFMUstate");
    let b = drive(save_at);
    let (s, mut st2) = i.deserialize(&bytes);
    assert_eq!(s, 0, "deserialize");
    assert_eq!(i.set_state(st2), 0, "fmi2SetFMUstate (deserialized)");
    let c = drive(save_at);
    assert_eq!(a, b, "restored state");
    assert_eq!(a, c, "deserialized state");
    i.free_state(&mut st);
    i.free_state(&mut st2);
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.fmi2FreeInstance)(self.c) }
    }
}

pub mod fmi3;
pub mod interface;
pub mod sequence;

pub use interface::assert_interface;

/// A start value for [`observed_dependencies`]' operating points.
#[derive(Debug, Clone, Copy)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// output name -> names of the inputs whose perturbation moved it.
pub type DepMap = std::collections::BTreeMap<String, std::collections::BTreeSet<String>>;

/// What a test observes of an FMU's dependencies: `initial` (an input perturbed in
/// Initialization Mode moves the output read after fmi2ExitInitializationMode) and `step`
/// (an input perturbed after a step, with no further step, moves the output: direct
/// feedthrough), each the union over the operating points given.
#[derive(Debug, Default, PartialEq)]
pub struct Observed {
    pub initial: DepMap,
    pub step: DepMap,
}

fn outputs_of(table: &drape_export::Table) -> Vec<&'static drape_export::Var> {
    table
        .variables
        .iter()
        .filter(|v| v.causality == drape_export::Causality::Output)
        .collect()
}

impl Instance<'_> {
    fn set_value(&self, name: &str, v: Value) -> i32 {
        let vr = self.fmu.vr(name);
        match v {
            Value::Real(x) => self.set_real(vr, x),
            Value::Integer(x) => self.set_integer(vr, x),
            Value::Boolean(x) => self.set_boolean(vr, x),
        }
    }

    /// Every output of `table`, as bit patterns (Reals) or values (Integers, Booleans).
    fn output_bits(&self, table: &drape_export::Table) -> Vec<u64> {
        outputs_of(table)
            .iter()
            .map(|v| match v.space() {
                drape_export::Space::Real => self.get_real(v.vr).1.to_bits(),
                _ => self.get_integer(v.vr).1 as u64,
            })
            .collect()
    }
}

/// Perturb each Real input of `table`'s FMU at each operating point (parameter and input
/// values set before initialization) and record which outputs move, at initialization and
/// between steps. The perturbation is 1e-3 of the value (at least 1e-3): small enough to stay
/// in the model's valid range, large enough that every real dependency moves an output.
pub fn observed_dependencies(
    fmu: &Fmu,
    table: &drape_export::Table,
    points: &[&[(&str, Value)]],
) -> Observed {
    let outs = outputs_of(table);
    let inputs: Vec<&drape_export::Var> = table
        .variables
        .iter()
        .filter(|v| v.causality == drape_export::Causality::Input)
        .collect();
    let mut seen = Observed::default();
    for o in &outs {
        seen.initial.insert(o.name.into(), Default::default());
        seen.step.insert(o.name.into(), Default::default());
    }
    let start_of = |point: &[(&str, Value)], v: &drape_export::Var| -> f64 {
        point
            .iter()
            .find_map(|(n, x)| match x {
                Value::Real(r) if *n == v.name => Some(*r),
                _ => None,
            })
            .or(match v.start {
                drape_export::Start::Real(x) => Some(x),
                _ => None,
            })
            .expect("Real inputs have a start value")
    };
    // Instantiate at `point`, input `perturbed` (if any) moved in Initialization Mode.
    let initialized = |point: &[(&str, Value)], perturbed: Option<&drape_export::Var>| {
        let i = fmu.instantiate("dep", None).expect("instantiate");
        assert_eq!(i.setup(0.0), 0);
        for (n, x) in point {
            assert_eq!(i.set_value(n, *x), 0, "set {n}: {}", i.log_text());
        }
        assert_eq!(i.enter_init(), 0);
        if let Some(u) = perturbed {
            let x = start_of(point, u);
            assert_eq!(i.set_real(u.vr, x + 1e-3 * x.abs().max(1.0)), 0);
        }
        let st = i.exit_init();
        assert_eq!(st, 0, "exitInitializationMode: {}", i.log_text());
        i
    };
    for point in points {
        let base = initialized(point, None);
        let b0 = base.output_bits(table);
        assert_eq!(base.do_step(0.0, 0.1), 0, "{}", base.log_text());
        let b1 = base.output_bits(table);
        for u in &inputs {
            let p = initialized(point, Some(u));
            for (k, o) in outs.iter().enumerate() {
                if p.output_bits(table)[k] != b0[k] {
                    seen.initial
                        .get_mut(o.name)
                        .map(|s| s.insert(u.name.into()));
                }
            }
            // Feedthrough: after the base run's step, move the input and read again.
            let x = start_of(point, u);
            assert_eq!(base.set_real(u.vr, x + 1e-3 * x.abs().max(1.0)), 0);
            let moved = base.output_bits(table);
            assert_eq!(base.set_real(u.vr, x), 0);
            for (k, o) in outs.iter().enumerate() {
                if moved[k] != b1[k] {
                    seen.step.get_mut(o.name).map(|s| s.insert(u.name.into()));
                }
            }
        }
    }
    seen
}

/// The dependencies `table` declares, in the shape of [`Observed`].
pub fn declared_dependencies(table: &drape_export::Table) -> Observed {
    let names = |deps: &[drape_export::Dep]| deps.iter().map(|d| d.on.name.to_string()).collect();
    let outs = outputs_of(table);
    Observed {
        initial: outs
            .iter()
            .map(|o| (o.name.to_string(), names(o.initial_deps)))
            .collect(),
        step: outs
            .iter()
            .map(|o| (o.name.to_string(), names(o.output_deps)))
            .collect(),
    }
}

/// Assert that the declared dependencies equal the observed ones, exactly: a declared one that
/// moves nothing fails as much as an undeclared one that moves an output.
pub fn assert_dependencies_exact<M: drape_export::Model>(points: &[&[(&str, Value)]]) {
    let fmu = Fmu::of_model::<M>();
    let seen = observed_dependencies(&fmu, M::TABLE, points);
    let declared = declared_dependencies(M::TABLE);
    let mut wrong = Vec::new();
    for (what, d, s) in [
        ("initial", &declared.initial, &seen.initial),
        ("step", &declared.step, &seen.step),
    ] {
        for (out, dd) in d {
            let ss = &s[out];
            if dd != ss {
                wrong.push(format!(
                    "{}.{out} ({what}): declared {dd:?}, observed {ss:?}",
                    M::TABLE.model_identifier
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}
