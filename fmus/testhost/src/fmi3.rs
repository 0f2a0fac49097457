//! A minimal FMI 3.0 Co-Simulation host for tests: loads an FMI 3.0 FMU's library
//! (target/fmus/fmi3/<Id>/binaries/x86_64-linux/<Id>.so) by dlopen + dlsym, collects its log
//! messages, and exposes raw calls so tests can call things out of order or with bad
//! arguments.

use crate::{fmu_dir, LogEntry};
use drape_fmi3::abi::*;
use std::ffi::{c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

type Logs = Mutex<Vec<LogEntry>>;

unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    cat: fmi3String,
    msg: fmi3String,
) {
    if env.is_null() {
        return;
    }
    let logs = &*(env as *const Logs);
    let s = |p: fmi3String| {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    if let Ok(mut l) = logs.lock() {
        l.push(LogEntry {
            status,
            category: s(cat),
            message: s(msg),
        });
    }
}

/// A loaded FMI 3.0 FMU (the unpacked tree of `cargo xtask fmus`).
pub struct Fmu3 {
    pub lib: libloading::Library,
    pub api: Fmi3Functions,
    pub dir: PathBuf,
    pub token: String,
    pub model_description: String,
}

impl Fmu3 {
    /// Load the unpacked FMI 3.0 FMU `id`. Panics with a hint when it has not been built.
    pub fn load(id: &str) -> Fmu3 {
        let dir = fmu_dir().join("fmi3").join(id);
        let md_path = dir.join("modelDescription.xml");
        let md = std::fs::read_to_string(&md_path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; run `cargo xtask fmus` first (cargo xtask test does)",
                md_path.display()
            )
        });
        let token = md
            .split("instantiationToken=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .expect("instantiationToken attribute")
            .to_string();
        let so = dir.join("binaries/x86_64-linux").join(format!("{id}.so"));
        // SAFETY: loading our own FMU library; its initializers are Rust's std only.
        let lib = unsafe { libloading::Library::new(&so) }
            .unwrap_or_else(|e| panic!("{}: {e}", so.display()));
        // SAFETY: an FMI 3.0 binary; its fmi3 symbols have the header's signatures.
        let api = unsafe { Fmi3Symbols::load(&lib) }
            .complete()
            .unwrap_or_else(|name| panic!("{}: FMI 3.0 symbol {name} missing", so.display()));
        Fmu3 {
            lib,
            api,
            dir,
            token,
            model_description: md,
        }
    }

    /// FMI 3.0 value reference of variable `name`.
    pub fn vr(&self, name: &str) -> u32 {
        let key = format!("name=\"{name}\" valueReference=\"");
        self.model_description
            .split(&key)
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no variable `{name}`"))
    }

    /// fmi3InstantiateCoSimulation with the given token (None = the right one) and
    /// `eventModeUsed`; the log messages when it returns NULL.
    pub fn instantiate_with(
        &self,
        name: &str,
        token: Option<&str>,
        event_mode_used: bool,
    ) -> Result<Instance3<'_>, Vec<LogEntry>> {
        let logs: Box<Logs> = Box::new(Mutex::new(Vec::new()));
        let n = CString::new(name).expect("name");
        let t = CString::new(token.unwrap_or(&self.token)).expect("token");
        let res = CString::new(format!("{}/resources/", self.dir.display())).expect("path");
        let c = unsafe {
            (self.api.fmi3InstantiateCoSimulation)(
                n.as_ptr(),
                t.as_ptr(),
                res.as_ptr(),
                FMI3_FALSE,
                FMI3_FALSE,
                u8::from(event_mode_used),
                FMI3_FALSE,
                std::ptr::null(),
                0,
                &*logs as *const Logs as *mut c_void,
                Some(log_message),
                None,
            )
        };
        if c.is_null() {
            return Err(logs.lock().map(|l| l.clone()).unwrap_or_default());
        }
        Ok(Instance3 { fmu: self, c, logs })
    }

    pub fn instantiate(&self, name: &str) -> Result<Instance3<'_>, Vec<LogEntry>> {
        self.instantiate_with(name, None, false)
    }

    /// The host's logger and its messages, for calls that make no instance.
    pub fn logger() -> (Box<Mutex<Vec<LogEntry>>>, fmi3LogMessageCallback) {
        (Box::new(Mutex::new(Vec::new())), Some(log_message))
    }
}

/// What fmi3DoStep returned through its pointers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    pub status: i32,
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// One FMI 3.0 instance; freed on drop.
pub struct Instance3<'a> {
    pub fmu: &'a Fmu3,
    pub c: fmi3Instance,
    logs: Box<Logs>,
}

impl Instance3<'_> {
    pub fn logs(&self) -> Vec<LogEntry> {
        self.logs.lock().map(|l| l.clone()).unwrap_or_default()
    }
    pub fn last_message(&self) -> String {
        self.logs()
            .last()
            .map(|l| l.message.clone())
            .unwrap_or_default()
    }
    pub fn enter_init(&self, start: f64) -> i32 {
        unsafe { (self.fmu.api.fmi3EnterInitializationMode)(self.c, 0, 0.0, start, 0, 0.0) }
    }
    pub fn exit_init(&self) -> i32 {
        unsafe { (self.fmu.api.fmi3ExitInitializationMode)(self.c) }
    }
    /// Enter and exit Initialization Mode at t = 0.
    pub fn init(&self) -> i32 {
        self.enter_init(0.0).max(self.exit_init())
    }
    pub fn set_float64(&self, vr: u32, v: f64) -> i32 {
        unsafe { (self.fmu.api.fmi3SetFloat64)(self.c, &vr, 1, &v, 1) }
    }
    pub fn get_float64(&self, vr: u32) -> (i32, f64) {
        let mut v = f64::NAN;
        let s = unsafe { (self.fmu.api.fmi3GetFloat64)(self.c, &vr, 1, &mut v, 1) };
        (s, v)
    }
    pub fn set_string(&self, vr: u32, v: &str) -> i32 {
        let s = CString::new(v).expect("string");
        let p = s.as_ptr();
        unsafe { (self.fmu.api.fmi3SetString)(self.c, &vr, 1, &p, 1) }
    }
    pub fn do_step(&self, t: f64, h: f64) -> StepResult {
        let (mut e, mut term, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let status = unsafe {
            (self.fmu.api.fmi3DoStep)(
                self.c, t, h, FMI3_TRUE, &mut e, &mut term, &mut early, &mut last,
            )
        };
        StepResult {
            status,
            event_handling_needed: e != 0,
            terminate_simulation: term != 0,
            early_return: early != 0,
            last_successful_time: last,
        }
    }
    pub fn terminate(&self) -> i32 {
        unsafe { (self.fmu.api.fmi3Terminate)(self.c) }
    }
    pub fn reset(&self) -> i32 {
        unsafe { (self.fmu.api.fmi3Reset)(self.c) }
    }
    pub fn get_state(&self) -> (i32, fmi3FMUState) {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        let st = unsafe { (self.fmu.api.fmi3GetFMUState)(self.c, &mut s) };
        (st, s)
    }
    pub fn set_state(&self, s: fmi3FMUState) -> i32 {
        unsafe { (self.fmu.api.fmi3SetFMUState)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi3FMUState) -> i32 {
        unsafe { (self.fmu.api.fmi3FreeFMUState)(self.c, s) }
    }
    pub fn serialize(&self, s: fmi3FMUState) -> (i32, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { (self.fmu.api.fmi3SerializedFMUStateSize)(self.c, s, &mut n) };
        if st != 0 {
            return (st, Vec::new());
        }
        let mut buf = vec![0u8; n];
        let st = unsafe { (self.fmu.api.fmi3SerializeFMUState)(self.c, s, buf.as_mut_ptr(), n) };
        (st, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, fmi3FMUState) {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        let st = unsafe {
            (self.fmu.api.fmi3DeserializeFMUState)(self.c, bytes.as_ptr(), bytes.len(), &mut s)
        };
        (st, s)
    }
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.fmi3FreeInstance)(self.c) }
    }
}
