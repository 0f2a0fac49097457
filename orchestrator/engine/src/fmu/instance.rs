//! [`FmuSlave`]: one FMI 2.0 Co-Simulation instance called through `libloading`.
//!
//! Safety rules kept here, so no caller can break them:
//! * slice lengths are checked before every batched call (never trusted to `debug_assert`);
//! * the status an FMU returns is read as a C `int` and mapped; unknown values count as Fatal;
//! * the callback struct and the logger environment are boxed and owned by the instance, so
//!   the pointers given to fmi2Instantiate stay valid until fmi2FreeInstance;
//! * after fmi2Error only fmi2FreeInstance is called; after fmi2Fatal nothing is called any
//!   more (FMI 2.0 §2.1.3) and the instance and library are deliberately leaked;
//! * the logger is the C-variadic `drape_fmi2_logger` (csrc/logger.c), which formats the
//!   message as printf does and passes the text to [`log_sink`].

use super::{Fmu, FmuError};
use crate::slave::{check_len, FmiStatus, ModelInfo, Slave, SlaveError, ValueRef};
use drape_fmi2::abi::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Status, Fmi2Symbols,
    FMI2_CO_SIMULATION, FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED,
};
use libloading::Library;
use std::collections::VecDeque;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;
use std::sync::{Arc, Mutex};

#[repr(C)]
struct LogEnv {
    sink: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    data: *const LogState,
}

unsafe extern "C" {
    fn drape_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// How an instance is created and how its log messages are shown.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InstanceOptions {
    /// `loggingOn` passed to fmi2Instantiate (debug logging of the FMU).
    pub logging_on: bool,
    /// Print messages with status Warning or worse to stderr as they arrive.
    pub echo_warnings: bool,
    /// FMI 3.0 structural parameters (value reference, value) set in Configuration Mode
    /// right after instantiation; they size the instance's arrays. Empty: Configuration Mode
    /// is not entered.
    pub structural: Vec<(crate::slave::ValueRef, u64)>,
}

/// The most recent log messages of one instance (bounded), attached to errors.
#[derive(Debug)]
pub(crate) struct LogState {
    instance: String,
    echo: bool,
    /// Statuses are named as FMI 3.0 names them (`fmi3Error`).
    fmi3: bool,
    recent: Mutex<VecDeque<String>>,
}

const RECENT_MESSAGES: usize = 16;

impl LogState {
    pub(super) fn new(instance: &str, echo: bool) -> LogState {
        LogState {
            instance: instance.into(),
            echo,
            fmi3: false,
            recent: Mutex::new(VecDeque::with_capacity(RECENT_MESSAGES)),
        }
    }

    /// The log of an FMI 3.0 instance.
    pub(super) fn new3(instance: &str, echo: bool) -> LogState {
        LogState {
            fmi3: true,
            ..LogState::new(instance, echo)
        }
    }

    pub(super) fn instance(&self) -> &str {
        &self.instance
    }

    pub(super) fn push(&self, status: c_int, category: &str, message: &str) {
        let status = map_status(status);
        let line = format!(
            "[{} {category}] {message}",
            crate::slave::status_name(status, self.fmi3)
        );
        if self.echo && status >= FmiStatus::Warning {
            eprintln!("{}: {line}", self.instance);
        }
        let mut q = self.recent.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() == RECENT_MESSAGES {
            q.pop_front();
        }
        q.push_back(line);
    }

    /// Takes the messages logged since the last call.
    pub(super) fn take(&self) -> Vec<String> {
        let mut q = self.recent.lock().unwrap_or_else(|e| e.into_inner());
        q.drain(..).collect()
    }

    pub(super) fn clear(&self) {
        self.recent
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }
}

/// Receives the formatted text from csrc/logger.c.
unsafe extern "C" fn log_sink(
    data: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the C side passes NUL-terminated strings (or NULL, handled above).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if data.is_null() {
        return;
    }
    // SAFETY: `data` is the `LogState` boxed in the FmuSlave that owns this callback; it lives
    // until after fmi2FreeInstance.
    let state = unsafe { &*(data as *const LogState) };
    state.push(status, &text(category), &text(message));
}

/// A status as the FMU returned it; a value FMI 2.0 does not define counts as Fatal.
pub(super) fn map_status(s: fmi2Status) -> FmiStatus {
    FmiStatus::from_raw(s).unwrap_or(FmiStatus::Fatal)
}

/// drape's 64-bit Integers as fmi2Integer cells into `out` (reused, so the step does not
/// allocate): fmi2Integer is 32-bit, a wider value is refused naming the variable, never
/// wrapped.
fn narrow(
    info: &ModelInfo,
    vrs: &[ValueRef],
    values: &[i64],
    out: &mut Vec<i32>,
) -> Result<(), SlaveError> {
    out.clear();
    for (&vr, &x) in vrs.iter().zip(values) {
        let cell = i32::try_from(x)
            .map_err(|_| SlaveError::out_of_range("fmi2SetInteger", info, vr, x, "fmi2Integer"))?;
        out.push(cell);
    }
    Ok(())
}

/// The functions an FMU must export to be run at all. The rest of drape-fmi2's table is
/// optional: the state functions are used only when canGetAndSetFMUstate is true, and an
/// FMU without fmi2GetBooleanStatus only loses termination requests.
const REQUIRED: [&str; 15] = [
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2DoStep",
];

/// The FMU's functions, loaded by name; every [`REQUIRED`] one is present.
fn load_api(lib: &Library, fmu: &Fmu) -> Result<Fmi2Symbols, FmuError> {
    // SAFETY: an FMI 2.0 binary: each symbol of an FMI function's name has its signature.
    let mut api = unsafe { Fmi2Symbols::load(lib) };
    if let Some(missing) = REQUIRED.into_iter().find(|name| !api.has(name)) {
        return Err(FmuError::MissingSymbol {
            path: fmu.path().to_owned(),
            binary: fmu.binary.clone(),
            symbol: missing,
        });
    }
    let state = ["fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate"]
        .into_iter()
        .all(|name| api.has(name));
    if !(fmu.info().can_get_and_set_state && state) {
        api.fmi2GetFMUstate = None;
        api.fmi2SetFMUstate = None;
        api.fmi2FreeFMUstate = None;
    }
    Ok(api)
}

/// Function `f` of the table; `None` is an FMU without it ([`load_api`] checked the required).
// Lazily, against clippy's advice: `ok_or` built (and dropped) the error on every call of the
// hot path; callgrind of the shipped 1000 s system, `Master::step`: 106.7 M instructions with
// it, 101.7 M without.
#[allow(clippy::unnecessary_lazy_evaluations)]
pub(super) fn function<F>(f: Option<F>, function: &'static str) -> Result<F, SlaveError> {
    f.ok_or_else(|| SlaveError::Unsupported { function })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Health {
    Alive,
    /// fmi2Error seen: only fmi2FreeInstance may follow.
    Failed,
    /// fmi2Fatal seen: nothing may follow.
    Dead,
}

/// One FMU instance. Not `Send`: create it on the thread that runs it.
pub struct FmuSlave {
    api: Fmi2Symbols,
    component: fmi2Component,
    saved_state: fmi2FMUstate,
    health: Health,
    /// Reused buffers, so batched Boolean/String calls do not allocate per step.
    bool_buf: Vec<fmi2Boolean>,
    /// fmi2Integer cells: drape's Integers are 64-bit, narrowed (checked) and widened here.
    int_buf: Vec<i32>,
    cstr_buf: Vec<CString>,
    ptr_buf: Vec<*const c_char>,
    // Owned by the instance for its whole life (pointers to them were given to the FMU).
    _callbacks: Box<fmi2CallbackFunctions>,
    _log_env: Box<LogEnv>,
    log: Box<LogState>,
    library: Option<Library>,
    _libpython: Option<libloading::os::unix::Library>,
    fmu: Arc<Fmu>,
}

impl std::fmt::Debug for FmuSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuSlave")
            .field("fmu", &self.fmu.path())
            .field("instance", &self.log.instance)
            .field("health", &self.health)
            .finish()
    }
}

/// Candidates for the libpython a PythonFMU binary needs.
/// `DRAPE_LIBPYTHON`, when set, is the only candidate (an explicit choice never falls back).
fn libpython_candidates() -> Vec<String> {
    let mut c = Vec::new();
    if let Ok(p) = std::env::var("DRAPE_LIBPYTHON") {
        c.push(p);
        return c;
    }
    for minor in (8..=14).rev() {
        c.push(format!("libpython3.{minor}.so.1.0"));
    }
    c.push("libpython3.so".into());
    c
}

fn load_libpython(fmu: &Path) -> Result<libloading::os::unix::Library, FmuError> {
    use libloading::os::unix::{Library as UnixLibrary, RTLD_GLOBAL, RTLD_NOW};
    let tried = libpython_candidates();
    for name in &tried {
        // SAFETY: loading libpython runs no initialisation beyond its constructors.
        if let Ok(lib) = unsafe { UnixLibrary::open(Some(name), RTLD_NOW | RTLD_GLOBAL) } {
            return Ok(lib);
        }
    }
    Err(FmuError::LibPython {
        path: fmu.to_owned(),
        tried,
    })
}

/// `file://` URL of a directory, percent-encoding everything but unreserved characters and `/`.
pub(super) fn file_url(dir: &Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

impl FmuSlave {
    pub(super) fn new(
        fmu: Arc<Fmu>,
        instance_name: &str,
        options: &InstanceOptions,
    ) -> Result<FmuSlave, FmuError> {
        let path = fmu.path().to_owned();
        let libpython = if fmu.is_pythonfmu() {
            Some(load_libpython(&path)?)
        } else {
            None
        };
        // SAFETY: loading an FMU binary runs its constructors; that is what importing means.
        let library = unsafe { Library::new(&fmu.binary) }.map_err(|e| FmuError::Load {
            path: path.clone(),
            binary: fmu.binary.clone(),
            detail: e.to_string(),
        })?;
        // SAFETY: as above; the binary is loaded already, so this only counts a reference.
        fmu.keep_loaded
            .get_or_init(|| unsafe { Library::new(&fmu.binary) }.ok());
        let api = load_api(&library, &fmu)?;
        let c_name = CString::new(instance_name).map_err(|_| FmuError::BadInstanceName {
            path: path.clone(),
            instance: instance_name.into(),
        })?;
        let c_guid =
            CString::new(fmu.info().guid.as_str()).map_err(|_| FmuError::ModelDescription {
                path: path.clone(),
                detail: "guid contains a NUL byte".into(),
            })?;
        let url = if fmu.resources.is_dir() {
            CString::new(file_url(&fmu.resources)).ok()
        } else {
            None
        };
        let log = Box::new(LogState::new(instance_name, options.echo_warnings));
        let log_env = Box::new(LogEnv {
            sink: log_sink,
            data: &*log as *const LogState,
        });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(drape_fmi2_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*log_env as *const LogEnv as *mut c_void,
        });
        let instantiate = function(api.fmi2Instantiate, "fmi2Instantiate").map_err(|_| {
            FmuError::MissingSymbol {
                path: path.clone(),
                binary: fmu.binary.clone(),
                symbol: "fmi2Instantiate",
            }
        })?;
        // SAFETY: all pointers are valid NUL-terminated strings or boxed structs owned by the
        // returned FmuSlave.
        let component = unsafe {
            instantiate(
                c_name.as_ptr(),
                FMI2_CO_SIMULATION,
                c_guid.as_ptr(),
                url.as_ref().map_or(std::ptr::null(), |u| u.as_ptr()),
                &*callbacks,
                0,
                options.logging_on as fmi2Boolean,
            )
        };
        if component.is_null() {
            return Err(FmuError::Instantiate {
                function: "fmi2Instantiate",
                path,
                instance: instance_name.into(),
                messages: log.take(),
            });
        }
        Ok(FmuSlave {
            api,
            component,
            saved_state: std::ptr::null_mut(),
            health: Health::Alive,
            bool_buf: Vec::new(),
            int_buf: Vec::new(),
            cstr_buf: Vec::new(),
            ptr_buf: Vec::new(),
            _callbacks: callbacks,
            _log_env: log_env,
            log,
            library: Some(library),
            _libpython: libpython,
            fmu,
        })
    }

    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    fn alive(&self, function: &'static str) -> Result<(), SlaveError> {
        match self.health {
            Health::Alive => Ok(()),
            Health::Failed => Err(SlaveError::WrongState {
                function,
                state: "failed (after fmi2Error)",
            }),
            Health::Dead => Err(SlaveError::WrongState {
                function,
                state: "dead (after fmi2Fatal)",
            }),
        }
    }

    /// Maps a returned status; Warning is success (its message was logged).
    #[inline]
    fn check(&mut self, function: &'static str, status: fmi2Status) -> Result<(), SlaveError> {
        let status = map_status(status);
        match status {
            FmiStatus::Ok | FmiStatus::Warning => Ok(()),
            _ => {
                match status {
                    FmiStatus::Error => self.health = Health::Failed,
                    FmiStatus::Fatal => self.health = Health::Dead,
                    _ => {}
                }
                Err(SlaveError::Status {
                    function,
                    status,
                    messages: self.log.take(),
                })
            }
        }
    }
}

impl Slave for FmuSlave {
    fn info(&self) -> &ModelInfo {
        self.fmu.info()
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), SlaveError> {
        self.alive("fmi2SetupExperiment")?;
        let call = function(self.api.fmi2SetupExperiment, "fmi2SetupExperiment")?;
        // SAFETY: component is a live instance.
        let s = unsafe {
            call(
                self.component,
                0,
                0.0,
                start_time,
                stop_time.is_some() as fmi2Boolean,
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi2EnterInitializationMode")?;
        let call = function(
            self.api.fmi2EnterInitializationMode,
            "fmi2EnterInitializationMode",
        )?;
        // SAFETY: component is a live instance.
        let s = unsafe { call(self.component) };
        self.check("fmi2EnterInitializationMode", s)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi2ExitInitializationMode")?;
        let call = function(
            self.api.fmi2ExitInitializationMode,
            "fmi2ExitInitializationMode",
        )?;
        // SAFETY: component is a live instance.
        let s = unsafe { call(self.component) };
        self.check("fmi2ExitInitializationMode", s)
    }

    fn set_real(&mut self, vrs: &[ValueRef], values: &[f64]) -> Result<(), SlaveError> {
        check_len("fmi2SetReal", vrs.len(), values.len())?;
        self.alive("fmi2SetReal")?;
        let call = function(self.api.fmi2SetReal, "fmi2SetReal")?;
        // SAFETY: equal lengths checked above.
        let s = unsafe { call(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    fn set_integer(&mut self, vrs: &[ValueRef], values: &[i64]) -> Result<(), SlaveError> {
        check_len("fmi2SetInteger", vrs.len(), values.len())?;
        self.alive("fmi2SetInteger")?;
        let call = function(self.api.fmi2SetInteger, "fmi2SetInteger")?;
        narrow(self.fmu.info(), vrs, values, &mut self.int_buf)?;
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.int_buf.as_ptr(),
            )
        };
        self.check("fmi2SetInteger", s)
    }

    fn set_boolean(&mut self, vrs: &[ValueRef], values: &[bool]) -> Result<(), SlaveError> {
        check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        self.alive("fmi2SetBoolean")?;
        let call = function(self.api.fmi2SetBoolean, "fmi2SetBoolean")?;
        self.bool_buf.clear();
        self.bool_buf
            .extend(values.iter().map(|&b| b as fmi2Boolean));
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.bool_buf.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", s)
    }

    fn set_string(&mut self, vrs: &[ValueRef], values: &[String]) -> Result<(), SlaveError> {
        check_len("fmi2SetString", vrs.len(), values.len())?;
        self.alive("fmi2SetString")?;
        let call = function(self.api.fmi2SetString, "fmi2SetString")?;
        self.cstr_buf.clear();
        for v in values {
            self.cstr_buf.push(
                CString::new(v.as_str()).map_err(|_| SlaveError::NulInString {
                    function: "fmi2SetString",
                })?,
            );
        }
        self.ptr_buf.clear();
        self.ptr_buf
            .extend(self.cstr_buf.iter().map(|c| c.as_ptr()));
        // SAFETY: equal lengths checked above; the CStrings live until after the call.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.ptr_buf.as_ptr(),
            )
        };
        self.check("fmi2SetString", s)
    }

    fn get_real(&mut self, vrs: &[ValueRef], out: &mut [f64]) -> Result<(), SlaveError> {
        check_len("fmi2GetReal", vrs.len(), out.len())?;
        self.alive("fmi2GetReal")?;
        let call = function(self.api.fmi2GetReal, "fmi2GetReal")?;
        // SAFETY: equal lengths checked above.
        let s = unsafe { call(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    fn get_integer(&mut self, vrs: &[ValueRef], out: &mut [i64]) -> Result<(), SlaveError> {
        check_len("fmi2GetInteger", vrs.len(), out.len())?;
        self.alive("fmi2GetInteger")?;
        let call = function(self.api.fmi2GetInteger, "fmi2GetInteger")?;
        self.int_buf.clear();
        self.int_buf.resize(vrs.len(), 0);
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.int_buf.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", s)?;
        for (o, &x) in out.iter_mut().zip(&self.int_buf) {
            *o = x.into();
        }
        Ok(())
    }

    fn get_boolean(&mut self, vrs: &[ValueRef], out: &mut [bool]) -> Result<(), SlaveError> {
        check_len("fmi2GetBoolean", vrs.len(), out.len())?;
        self.alive("fmi2GetBoolean")?;
        let call = function(self.api.fmi2GetBoolean, "fmi2GetBoolean")?;
        self.bool_buf.clear();
        self.bool_buf.resize(vrs.len(), 0);
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.bool_buf.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", s)?;
        for (o, b) in out.iter_mut().zip(&self.bool_buf) {
            *o = *b != 0;
        }
        Ok(())
    }

    fn get_string(&mut self, vrs: &[ValueRef], out: &mut [String]) -> Result<(), SlaveError> {
        check_len("fmi2GetString", vrs.len(), out.len())?;
        self.alive("fmi2GetString")?;
        let call = function(self.api.fmi2GetString, "fmi2GetString")?;
        self.ptr_buf.clear();
        self.ptr_buf.resize(vrs.len(), std::ptr::null());
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                self.ptr_buf.as_mut_ptr(),
            )
        };
        self.check("fmi2GetString", s)?;
        for (o, p) in out.iter_mut().zip(&self.ptr_buf) {
            o.clear();
            if !p.is_null() {
                // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                o.push_str(&unsafe { CStr::from_ptr(*p) }.to_string_lossy());
            }
        }
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, no_set_prior: bool) -> Result<(), SlaveError> {
        self.alive("fmi2DoStep")?;
        let call = function(self.api.fmi2DoStep, "fmi2DoStep")?;
        // SAFETY: component is a live instance.
        let s = unsafe { call(self.component, time, step, fmi2Boolean::from(no_set_prior)) };
        self.check("fmi2DoStep", s)
    }

    fn save_state(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi2GetFMUstate")?;
        let get = function(self.api.fmi2GetFMUstate, "fmi2GetFMUstate")?;
        // SAFETY: passing our previous state pointer (or NULL) lets the FMU reuse it.
        let s = unsafe { get(self.component, &mut self.saved_state) };
        self.check("fmi2GetFMUstate", s)
    }

    fn restore_state(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi2SetFMUstate")?;
        let set = function(self.api.fmi2SetFMUstate, "fmi2SetFMUstate")?;
        if self.saved_state.is_null() {
            return Err(SlaveError::WrongState {
                function: "fmi2SetFMUstate",
                state: "no saved state",
            });
        }
        // SAFETY: saved_state came from fmi2GetFMUstate of this instance.
        let s = unsafe { set(self.component, self.saved_state) };
        self.check("fmi2SetFMUstate", s)
    }

    /// fmi2GetBooleanStatus(fmi2Terminated), asked after a failed step. Also after fmi2Error,
    /// the one call besides fmi2FreeInstance made then: an FMU may end its simulation that
    /// way. Not after fmi2Fatal. Any answer but (fmi2OK, true) is "no".
    fn terminated(&mut self) -> bool {
        let Some(f) = self.api.fmi2GetBooleanStatus else {
            return false;
        };
        if self.health == Health::Dead {
            return false;
        }
        let mut v: fmi2Boolean = 0;
        // SAFETY: component is an instance that has not returned fmi2Fatal; v outlives the call.
        let s = unsafe { f(self.component, FMI2_TERMINATED, &mut v) };
        map_status(s) == FmiStatus::Ok && v != 0
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime), asked after a termination request; `None`
    /// without the function, on any status but fmi2OK, or on a non-finite answer.
    fn last_successful_time(&mut self) -> Option<f64> {
        let f = self.api.fmi2GetRealStatus?;
        if self.health == Health::Dead {
            return None;
        }
        let mut t = f64::NAN;
        // SAFETY: component is an instance that has not returned fmi2Fatal; t outlives the call.
        let s = unsafe { f(self.component, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        (map_status(s) == FmiStatus::Ok && t.is_finite()).then_some(t)
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi2Terminate")?;
        let call = function(self.api.fmi2Terminate, "fmi2Terminate")?;
        // SAFETY: component is a live instance.
        let s = unsafe { call(self.component) };
        self.check("fmi2Terminate", s)
    }
}

impl Drop for FmuSlave {
    fn drop(&mut self) {
        if self.health == Health::Dead {
            // FMI 2.0: after fmi2Fatal no function may be called, not even fmi2FreeInstance;
            // unloading the code of a live instance would be worse than leaking it.
            std::mem::forget(self.library.take());
            return;
        }
        if !self.saved_state.is_null() {
            if let Some(free_state) = self.api.fmi2FreeFMUstate {
                // SAFETY: state from this instance, freed once.
                unsafe { free_state(self.component, &mut self.saved_state) };
            }
        }
        if let Some(free_instance) = self.api.fmi2FreeInstance {
            // SAFETY: the instance is freed exactly once, before its library is unloaded.
            unsafe { free_instance(self.component) };
        }
        self.log.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    unsafe extern "C" {
        fn drape_test_call_logger(env: *mut c_void, fmt: *const c_char, d: c_int, s: *const c_char);
    }

    #[test]
    fn integers_beyond_32_bits_are_refused_for_fmi2_naming_the_variable() {
        use crate::slave::{Causality, Value};
        let m = crate::mock::MockBuilder::new("m")
            .var("seed", Causality::Parameter, Value::Integer(1), None)
            .var("n", Causality::Parameter, Value::Integer(2), None)
            .build(|_, _, _| Ok(()));
        let info = m.info();
        let (seed, n) = (info.variables[0].vr, info.variables[1].vr);
        let mut cells = vec![7; 5];
        let ends = [i64::from(i32::MIN), i64::from(i32::MAX)];
        narrow(info, &[seed, n], &ends, &mut cells).unwrap();
        assert_eq!(cells, [i32::MIN, i32::MAX]);
        for x in [i64::from(i32::MAX) + 1, i64::from(i32::MIN) - 1, i64::MAX] {
            let e = narrow(info, &[seed, n], &[0, x], &mut cells).unwrap_err();
            let text = e.to_string();
            assert!(
                text.starts_with("fmi2SetInteger: n (value reference")
                    && text.contains(&format!("cannot hold {x}, beyond its type fmi2Integer")),
                "{text}"
            );
        }
    }

    #[test]
    fn logger_formats_printf_messages() {
        let state = LogState {
            instance: "t".into(),
            echo: false,
            fmi3: false,
            recent: Mutex::new(VecDeque::new()),
        };
        let env = LogEnv {
            sink: log_sink,
            data: &state,
        };
        let fmt = CString::new("value %d of %s, 100%% sure").unwrap();
        let s = CString::new("tau").unwrap();
        // SAFETY: env and strings outlive the call.
        unsafe {
            drape_test_call_logger(
                &env as *const LogEnv as *mut c_void,
                fmt.as_ptr(),
                42,
                s.as_ptr(),
            )
        };
        let msgs = state.take();
        assert_eq!(
            msgs,
            vec!["[fmi2Error logStatusError] value 42 of tau, 100% sure".to_string()]
        );
    }

    #[test]
    fn unknown_status_codes_are_fatal() {
        assert_eq!(map_status(7), FmiStatus::Fatal);
        assert_eq!(map_status(-1), FmiStatus::Fatal);
        assert_eq!(map_status(2), FmiStatus::Discard);
    }

    #[test]
    fn file_urls_are_percent_encoded() {
        assert_eq!(file_url(Path::new("/tmp/a b/res")), "file:///tmp/a%20b/res");
    }
}
