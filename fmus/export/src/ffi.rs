//! The C boundary: every FMI 2.0 Co-Simulation function, generic over the model.
//!
//! [`crate::export_fmu!`] expands to `#[no_mangle] extern "C"` wrappers that call these.
//! Every function converts its C arguments, checks NULL pointers, and runs inside a panic
//! boundary: a panic becomes fmi2Fatal (NULL from fmi2Instantiate) plus a log message.
//!
//! # Safety
//! The functions trust what FMI 2.0 makes the host responsible for: a non-NULL component
//! is one this library returned and has not freed, and array arguments have the stated
//! lengths.
#![allow(clippy::missing_safety_doc)]

use crate::ffi_types::*;
use crate::instance::{FmuState, ANY_BUT_FATAL, NONE};
use crate::instance::{Instance, Snapshot, MAGIC, STATUS};
use crate::logger::Logger;
use crate::model::Model;
use crate::table::Space;
use crate::Status;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Once;

thread_local! {
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

static HOOK: Once = Once::new();

/// Install (once per loaded library) a panic hook that prints nothing and keeps the
/// message and location for the boundary, which reports them through the host's logger.
/// Only the exported `fmi2Instantiate` of a packaged FMU calls this: inside a cdylib every
/// line of Rust runs under an FMI call, so the hook cannot hide anyone else's panic. In-process
/// users (tests, fuzz targets) keep their own hook; the boundary then uses the payload.
pub fn install_panic_hook() {
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let loc = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let msg = payload_message(info.payload());
            LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{msg}{loc}")));
        }));
    });
}

fn payload_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Run `f` inside the panic boundary. `Err` carries the panic message. Cheap on the
/// happy path (a bare `catch_unwind`): it runs around every FMI call.
fn boundary<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        LAST_PANIC
            .with(|l| l.borrow_mut().take())
            .unwrap_or_else(|| payload_message(&*p))
    })
}

/// What an fmi2Component points to. fmi2FreeInstance drops the instance but keeps this
/// 16-byte header (a deliberate, bounded leak), so a second free or a call after free finds
/// `instance == NULL` and returns fmi2Error instead of touching freed memory.
struct Handle<M: Model> {
    magic: u64,
    instance: *mut Instance<M>,
}

const HANDLE_MAGIC: u64 = 0x4452_4150_455f_484e; // "DRAPE_HN"

unsafe fn handle<'a, M: Model>(c: Component) -> Option<&'a mut Handle<M>> {
    let h = c as *mut Handle<M>;
    if h.is_null() || (*h).magic != HANDLE_MAGIC {
        return None;
    }
    Some(&mut *h)
}

unsafe fn instance_ptr<M: Model>(c: Component) -> Option<*mut Instance<M>> {
    let p = handle::<M>(c)?.instance;
    if p.is_null() || (*p).magic != MAGIC {
        return None;
    }
    Some(p)
}

/// Run `f` on the instance behind `c` inside the panic boundary.
unsafe fn with<M: Model>(
    c: Component,
    func: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> c_int {
    let Some(p) = instance_ptr::<M>(c) else {
        return Status::Error as c_int;
    };
    match boundary(|| f(&mut *p)) {
        Ok(s) => s as c_int,
        Err(msg) => {
            let inst = &mut *p;
            inst.s.state = FmuState::Fatal;
            let _ = boundary(|| inst.log.fatal(&format!("{func}: panic: {msg}")));
            Status::Fatal as c_int
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

fn null_arg<M: Model>(inst: &Instance<M>, func: &str, arg: &str) -> Status {
    inst.log.error(&format!("{func}: argument `{arg}` is NULL"));
    Status::Error
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

unsafe fn cstr(p: FmiString) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

/// Parse a `file:` URI (RFC 8089 forms file:///p, file:/p, file://localhost/p) into a path.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host == "localhost") {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    // Percent-decoding.
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let h = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(h, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// The table's check and GUID, computed once per binary: the table is `'static` and never
/// changes, so `fmi2Instantiate` need not regenerate and hash the XML for every instance.
pub type CheckedTable = std::sync::OnceLock<Result<String, String>>;

fn checked_table<M: Model>(cell: &CheckedTable) -> &Result<String, String> {
    cell.get_or_init(|| {
        M::TABLE
            .validate()
            .map(|()| crate::xml::guid(M::TABLE))
            .map_err(|e| e.to_string())
    })
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    instance_name: FmiString,
    fmu_type: c_int,
    guid: FmiString,
    resource_location: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
    checked: &CheckedTable,
) -> Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    let funcs = *functions;
    let r = boundary(|| {
        let name = cstr(instance_name);
        let log = Logger::new(
            funcs.logger,
            funcs.component_environment,
            name.as_deref().unwrap_or("?"),
            logging_on != FMI2_FALSE,
        );
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            log.error("fmi2Instantiate: instanceName is NULL or empty");
            return std::ptr::null_mut();
        };
        let _ = name;
        if fmu_type != FMI2_CO_SIMULATION {
            log.error(&format!(
                "fmi2Instantiate: fmuType {fmu_type} requested, but {} supports only Co-Simulation (fmi2CoSimulation = 1)",
                M::TABLE.model_identifier
            ));
            return std::ptr::null_mut();
        }
        let expected = match checked_table::<M>(checked) {
            Ok(g) => g.clone(),
            Err(e) => {
                log.error(&format!("fmi2Instantiate: invalid variable table: {e}"));
                return std::ptr::null_mut();
            }
        };
        match cstr(guid) {
            Some(g) if g == expected => {}
            Some(g) => {
                log.error(&format!(
                    "fmi2Instantiate: GUID mismatch: the host passed {g}, but this binary of {} has {expected}; the modelDescription.xml does not belong to this binary",
                    M::TABLE.model_identifier
                ));
                return std::ptr::null_mut();
            }
            None => {
                log.error("fmi2Instantiate: fmuGUID is NULL");
                return std::ptr::null_mut();
            }
        }
        let res = cstr(resource_location).and_then(|u| {
            let p = resource_path(&u);
            if p.is_none() {
                log.log(
                    Status::Warning,
                    "logStatusWarning",
                    &format!("fmi2Instantiate: fmuResourceLocation '{u}' is not a file: URI; resources unavailable"),
                );
            }
            p
        });
        let inst: Box<Instance<M>> = Box::new(Instance::new(log, expected, res));
        Box::into_raw(Box::new(Handle {
            magic: HANDLE_MAGIC,
            instance: Box::into_raw(inst),
        })) as Component
    });
    r.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: Component) {
    let Some(p) = instance_ptr::<M>(c) else {
        return;
    };
    if let Some(h) = handle::<M>(c) {
        h.instance = std::ptr::null_mut();
    }
    let _ = boundary(|| {
        (*p).log.call("fmi2FreeInstance");
        (*p).magic = 0;
        drop(Box::from_raw(p));
    });
}

pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    on: Boolean,
    n: usize,
    cats: *const FmiString,
) -> c_int {
    with::<M>(c, "fmi2SetDebugLogging", |inst| {
        if !inst.allowed("fmi2SetDebugLogging", ANY_BUT_FATAL) {
            return Status::Error;
        }
        let Some(cs) = slice(cats, n) else {
            return null_arg(inst, "fmi2SetDebugLogging", "categories");
        };
        let mut names = Vec::with_capacity(n);
        for &p in cs {
            match cstr(p) {
                Some(s) => names.push(s),
                None => return null_arg(inst, "fmi2SetDebugLogging", "categories[i]"),
            }
        }
        let unknown = inst.log.set_debug(on != FMI2_FALSE, names);
        if unknown.is_empty() {
            Status::Ok
        } else {
            inst.log.error(&format!(
                "fmi2SetDebugLogging: unknown log categories {unknown:?} (see LogCategories in modelDescription.xml)"
            ));
            Status::Error
        }
    })
}

pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    _tol_defined: Boolean,
    _tol: Real,
    start: Real,
    stop_defined: Boolean,
    stop: Real,
) -> c_int {
    with::<M>(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(start, (stop_defined != FMI2_FALSE).then_some(stop))
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: Component) -> c_int {
    with::<M>(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> c_int {
    with::<M>(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

pub unsafe fn terminate<M: Model>(c: Component) -> c_int {
    with::<M>(c, "fmi2Terminate", |i| i.terminate())
}

pub unsafe fn reset<M: Model>(c: Component) -> c_int {
    with::<M>(c, "fmi2Reset", |i| i.reset())
}

macro_rules! getter {
    ($fname:ident, $cname:literal, $space:expr, $t:ty, $field:ident, $conv:expr) => {
        pub unsafe fn $fname<M: Model>(
            c: Component,
            vr: *const ValueReference,
            n: usize,
            out: *mut $t,
        ) -> c_int {
            with::<M>(c, $cname, |inst| {
                let st = inst.begin_get($cname);
                if st > Status::Warning {
                    return st;
                }
                let Some(vrs) = slice(vr, n) else {
                    return null_arg(inst, $cname, "vr");
                };
                let Some(out) = slice_mut(out, n) else {
                    return null_arg(inst, $cname, "value");
                };
                for (o, &r) in out.iter_mut().zip(vrs) {
                    let Some(s) = inst.slot($cname, $space, r) else {
                        return Status::Error;
                    };
                    *o = $conv(&inst.s.values.$field[s]);
                }
                st
            })
        }
    };
}

getter!(
    get_real,
    "fmi2GetReal",
    Space::Real,
    Real,
    reals,
    |x: &f64| *x
);
getter!(
    get_integer,
    "fmi2GetInteger",
    Space::Integer,
    Integer,
    integers,
    |x: &i32| *x
);
getter!(
    get_boolean,
    "fmi2GetBoolean",
    Space::Boolean,
    Boolean,
    booleans,
    |x: &bool| if *x { FMI2_TRUE } else { FMI2_FALSE }
);

pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    out: *mut FmiString,
) -> c_int {
    const F: &str = "fmi2GetString";
    with::<M>(c, F, |inst| {
        let st = inst.begin_get(F);
        if st > Status::Warning {
            return st;
        }
        let Some(vrs) = slice(vr, n) else {
            return null_arg(inst, F, "vr");
        };
        let Some(out) = slice_mut(out, n) else {
            return null_arg(inst, F, "value");
        };
        let mut slots = Vec::with_capacity(n);
        for &r in vrs {
            let Some(s) = inst.slot(F, Space::String, r) else {
                return Status::Error;
            };
            slots.push(s);
        }
        inst.string_out.clear();
        for s in slots {
            let cs = CString::new(inst.s.values.strings[s].replace('\0', "")).unwrap_or_default();
            inst.string_out.push(cs);
        }
        for (o, s) in out.iter_mut().zip(&inst.string_out) {
            *o = s.as_ptr();
        }
        st
    })
}

macro_rules! setter {
    ($fname:ident, $cname:literal, $t:ty, $method:ident) => {
        pub unsafe fn $fname<M: Model>(
            c: Component,
            vr: *const ValueReference,
            n: usize,
            v: *const $t,
        ) -> c_int {
            with::<M>(c, $cname, |inst| {
                let (Some(vrs), Some(vals)) = (slice(vr, n), slice(v, n)) else {
                    return null_arg(inst, $cname, "vr/value");
                };
                inst.$method(vrs, vals)
            })
        }
    };
}

setter!(set_real, "fmi2SetReal", Real, set_reals);
setter!(set_integer, "fmi2SetInteger", Integer, set_integers);
setter!(set_boolean, "fmi2SetBoolean", Boolean, set_booleans);

pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    v: *const FmiString,
) -> c_int {
    const F: &str = "fmi2SetString";
    with::<M>(c, F, |inst| {
        let (Some(vrs), Some(vals)) = (slice(vr, n), slice(v, n)) else {
            return null_arg(inst, F, "vr/value");
        };
        let mut strs = Vec::with_capacity(n);
        for (&p, &r) in vals.iter().zip(vrs) {
            if p.is_null() {
                return null_arg(inst, F, "value[i]");
            }
            match CStr::from_ptr(p).to_str() {
                Ok(s) => strs.push(s.to_string()),
                Err(_) => {
                    let name = inst
                        .s
                        .values
                        .index()
                        .var(Space::String, r)
                        .map(|v| v.name)
                        .unwrap_or("?");
                    inst.log
                        .error(&format!("{F}: variable `{name}`: value is not valid UTF-8"));
                    return Status::Error;
                }
            }
        }
        inst.set_strings(vrs, &strs)
    })
}

const STATE_MAGIC: u64 = 0x4452_4150_455f_5354; // "DRAPE_ST"
const SER_MAGIC: &[u8; 8] = b"DRAPEST1";

/// What an fmi2FMUstate points to. `magic` and `table` come first and have the same layout
/// for every model, so a state made by another FMU (another `M`, another library) is
/// recognised and refused before it is read as this model's state.
#[repr(C)]
struct StateBox<M> {
    magic: u64,
    table: *const crate::table::Table,
    snap: Snapshot<M>,
}

impl<M: Model> StateBox<M> {
    fn new(snap: Snapshot<M>) -> Self {
        StateBox {
            magic: STATE_MAGIC,
            table: M::TABLE,
            snap,
        }
    }
}

unsafe fn state_ref<'a, M: Model>(s: FMUstate) -> Option<&'a mut StateBox<M>> {
    let p = s as *mut StateBox<M>;
    if p.is_null() || (*p).magic != STATE_MAGIC || !std::ptr::eq((*p).table, M::TABLE) {
        None
    } else {
        Some(&mut *p)
    }
}

/// Put `snap` into the host's FMUstate: reuse the state it points to (FMI 2.0 lets hosts
/// pass a previous state to overwrite), or allocate a new one.
unsafe fn store_state<M: Model>(s: *mut FMUstate, snap: Snapshot<M>) {
    if let Some(existing) = state_ref::<M>(*s) {
        existing.snap = snap;
    } else {
        *s = Box::into_raw(Box::new(StateBox::new(snap))) as FMUstate;
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: Component, s: *mut FMUstate) -> c_int {
    const F: &str = "fmi2GetFMUstate";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if s.is_null() {
            return null_arg(inst, F, "FMUstate");
        }
        let snap = inst.snapshot();
        store_state(s, snap);
        Status::Ok
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: Component, s: FMUstate) -> c_int {
    const F: &str = "fmi2SetFMUstate";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        match state_ref::<M>(s) {
            Some(b) => {
                inst.restore(&b.snap);
                Status::Ok
            }
            None => {
                inst.log.error(&format!(
                    "{F}: FMUstate is NULL or was not made by this FMU"
                ));
                Status::Error
            }
        }
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: Component, s: *mut FMUstate) -> c_int {
    const F: &str = "fmi2FreeFMUstate";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if s.is_null() || (*s).is_null() {
            return Status::Ok;
        }
        match state_ref::<M>(*s) {
            Some(b) => {
                b.magic = 0;
                drop(Box::from_raw(b as *mut StateBox<M>));
                *s = std::ptr::null_mut();
                Status::Ok
            }
            None => {
                inst.log.error(&format!(
                    "{F}: FMUstate was not made by this FMU (or freed twice)"
                ));
                Status::Error
            }
        }
    })
}

/// Serialized layout: magic (8 bytes) | SHA-256 of the payload (32) | postcard(guid, snapshot).
/// The digest rejects corrupted buffers before anything is decoded into a model state.
fn serialize<M: Model>(guid: &str, snap: &Snapshot<M>) -> Result<Vec<u8>, postcard::Error> {
    use sha2::{Digest, Sha256};
    let payload = postcard::to_allocvec(&(guid, snap))?;
    let mut out = SER_MAGIC.to_vec();
    out.extend_from_slice(&Sha256::digest(&payload));
    out.extend(payload);
    Ok(out)
}

/// The serialized bytes of the state `s` made by this FMU, or the (logged) error status.
unsafe fn serialized_state<M: Model>(
    inst: &Instance<M>,
    func: &str,
    s: FMUstate,
) -> Result<Vec<u8>, Status> {
    let Some(b) = state_ref::<M>(s) else {
        inst.log.error(&format!(
            "{func}: FMUstate is NULL or was not made by this FMU"
        ));
        return Err(Status::Error);
    };
    serialize(&inst.guid, &b.snap).map_err(|e| {
        inst.log.error(&format!("{func}: {e}"));
        Status::Error
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    s: FMUstate,
    size: *mut usize,
) -> c_int {
    const F: &str = "fmi2SerializedFMUstateSize";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if size.is_null() {
            return null_arg(inst, F, "size");
        }
        match serialized_state(inst, F, s) {
            Ok(v) => {
                *size = v.len();
                Status::Ok
            }
            Err(st) => st,
        }
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    s: FMUstate,
    buf: *mut Byte,
    size: usize,
) -> c_int {
    const F: &str = "fmi2SerializeFMUstate";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        let v = match serialized_state(inst, F, s) {
            Ok(v) => v,
            Err(st) => return st,
        };
        if v.len() != size {
            inst.log.error(&format!(
                "{F}: buffer size {size} differs from fmi2SerializedFMUstateSize = {}",
                v.len()
            ));
            return Status::Error;
        }
        let Some(out) = slice_mut(buf as *mut u8, size) else {
            return null_arg(inst, F, "serializedState");
        };
        out.copy_from_slice(&v);
        Status::Ok
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    buf: *const Byte,
    size: usize,
    s: *mut FMUstate,
) -> c_int {
    const F: &str = "fmi2DeSerializeFMUstate";
    with::<M>(c, F, |inst| {
        if !inst.allowed(F, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if s.is_null() {
            return null_arg(inst, F, "FMUstate");
        }
        let Some(bytes) = slice(buf as *const u8, size) else {
            return null_arg(inst, F, "serializedState");
        };
        if bytes.len() < 40 || &bytes[..8] != SER_MAGIC {
            inst.log
                .error(&format!("{F}: not a drape FMU state (bad header)"));
            return Status::Error;
        }
        {
            use sha2::{Digest, Sha256};
            if Sha256::digest(&bytes[40..]).as_slice() != &bytes[8..40] {
                inst.log.error(&format!(
                    "{F}: corrupt serialized state (checksum mismatch)"
                ));
                return Status::Error;
            }
        }
        let (guid, mut snap): (String, Snapshot<M>) = match postcard::from_bytes(&bytes[40..]) {
            Ok(x) => x,
            Err(e) => {
                inst.log
                    .error(&format!("{F}: corrupt serialized state: {e}"));
                return Status::Error;
            }
        };
        if guid != inst.guid {
            inst.log.error(&format!(
                "{F}: state was serialized by an FMU with GUID {guid}, this one is {}",
                inst.guid
            ));
            return Status::Error;
        }
        if snap.values.reals.len() != inst.s.values.reals.len()
            || snap.values.integers.len() != inst.s.values.integers.len()
            || snap.values.booleans.len() != inst.s.values.booleans.len()
            || snap.values.strings.len() != inst.s.values.strings.len()
        {
            inst.log.error(&format!(
                "{F}: serialized state has the wrong number of variables"
            ));
            return Status::Error;
        }
        snap.values.set_index(inst.s.values.index_arc());
        store_state(s, snap);
        Status::Ok
    })
}

fn unsupported<M: Model>(inst: &Instance<M>, func: &str, what: &str) -> Status {
    if !inst.allowed(func, ANY_BUT_FATAL) {
        return Status::Error;
    }
    inst.log.error(&format!(
        "{func}: not supported by this FMU ({what} is false in modelDescription.xml)"
    ));
    Status::Error
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: Component,
    _a: *const ValueReference,
    _na: usize,
    _b: *const ValueReference,
    _nb: usize,
    _dv: *const Real,
    _out: *mut Real,
) -> c_int {
    with::<M>(c, "fmi2GetDirectionalDerivative", |i| {
        unsupported(
            i,
            "fmi2GetDirectionalDerivative",
            "providesDirectionalDerivative",
        )
    })
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const Integer,
    _v: *const Real,
) -> c_int {
    with::<M>(c, "fmi2SetRealInputDerivatives", |i| {
        unsupported(i, "fmi2SetRealInputDerivatives", "canInterpolateInputs")
    })
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const Integer,
    _v: *mut Real,
) -> c_int {
    with::<M>(c, "fmi2GetRealOutputDerivatives", |i| {
        unsupported(
            i,
            "fmi2GetRealOutputDerivatives",
            "maxOutputDerivativeOrder > 0",
        )
    })
}

pub unsafe fn do_step<M: Model>(c: Component, t: Real, h: Real, _no_prior: Boolean) -> c_int {
    with::<M>(c, "fmi2DoStep", |i| i.do_step(t, h))
}

pub unsafe fn cancel_step<M: Model>(c: Component) -> c_int {
    with::<M>(c, "fmi2CancelStep", |i| {
        // Steps run synchronously, so there is never a step in progress to cancel.
        let _ = i.allowed("fmi2CancelStep", NONE);
        Status::Error
    })
}

unsafe fn status_query<M: Model, T>(
    c: Component,
    func: &'static str,
    kind: c_int,
    out: *mut T,
    f: impl FnOnce(&Instance<M>, c_int) -> Option<T>,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, STATUS) {
            return Status::Error;
        }
        if out.is_null() {
            return null_arg(inst, func, "value");
        }
        match f(inst, kind) {
            Some(v) => {
                *out = v;
                Status::Ok
            }
            None => {
                // FMI 2.0: a status kind that does not apply returns fmi2Discard.
                inst.log.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("{func}: status kind {kind} is not available (no asynchronous steps)"),
                );
                Status::Discard
            }
        }
    })
}

pub unsafe fn get_status<M: Model>(c: Component, kind: c_int, out: *mut c_int) -> c_int {
    status_query::<M, c_int>(c, "fmi2GetStatus", kind, out, |_, _| None)
}

pub unsafe fn get_real_status<M: Model>(c: Component, kind: c_int, out: *mut Real) -> c_int {
    status_query::<M, Real>(c, "fmi2GetRealStatus", kind, out, |i, k| {
        (k == FMI2_LAST_SUCCESSFUL_TIME).then_some(i.s.time)
    })
}

pub unsafe fn get_integer_status<M: Model>(c: Component, kind: c_int, out: *mut Integer) -> c_int {
    status_query::<M, Integer>(c, "fmi2GetIntegerStatus", kind, out, |_, _| None)
}

pub unsafe fn get_boolean_status<M: Model>(c: Component, kind: c_int, out: *mut Boolean) -> c_int {
    status_query::<M, Boolean>(c, "fmi2GetBooleanStatus", kind, out, |i, k| {
        (k == FMI2_TERMINATED).then_some(if i.s.terminated {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        })
    })
}

pub unsafe fn get_string_status<M: Model>(c: Component, kind: c_int, out: *mut FmiString) -> c_int {
    status_query::<M, FmiString>(c, "fmi2GetStringStatus", kind, out, |_, _| None)
}

/// Generate every `extern "C"` FMI 2.0 Co-Simulation function for one model type.
/// Use once per FMU crate: `drape_export::export_fmu!(MyModel);`
/// The FMI functions as generic `extern "C"` functions, one instance per model type.
/// `export_fmu!` exports them under their FMI names; in-process hosts (fuzz targets, tests
/// that link several FMU crates into one binary) take their addresses directly, because
/// the unmangled FMI symbols of several FMUs in one binary would collide.
#[allow(non_snake_case)]
pub mod c {
    use super::*;

    pub unsafe extern "C" fn fmi2GetTypesPlatform<M: Model>() -> *const c_char {
        super::get_types_platform()
    }

    pub unsafe extern "C" fn fmi2GetVersion<M: Model>() -> *const c_char {
        super::get_version()
    }

    pub unsafe extern "C" fn fmi2SetDebugLogging<M: Model>(
        c: Component,
        on: Boolean,
        n: usize,
        cats: *const FmiString,
    ) -> c_int {
        super::set_debug_logging::<M>(c, on, n, cats)
    }

    pub unsafe extern "C" fn fmi2Instantiate<M: Model>(
        name: FmiString,
        ty: c_int,
        guid: FmiString,
        res: FmiString,
        funcs: *const CallbackFunctions,
        visible: Boolean,
        logging: Boolean,
    ) -> Component {
        let checked = super::CheckedTable::new();
        super::instantiate::<M>(name, ty, guid, res, funcs, visible, logging, &checked)
    }

    /// As [`fmi2Instantiate`], with the table's check and GUID cached in `checked` (the
    /// export macro passes one `static` per binary).
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn fmi2Instantiate_cached<M: Model>(
        name: FmiString,
        ty: c_int,
        guid: FmiString,
        res: FmiString,
        funcs: *const CallbackFunctions,
        visible: Boolean,
        logging: Boolean,
        checked: &super::CheckedTable,
    ) -> Component {
        super::instantiate::<M>(name, ty, guid, res, funcs, visible, logging, checked)
    }

    pub unsafe extern "C" fn fmi2FreeInstance<M: Model>(c: Component) {
        super::free_instance::<M>(c)
    }

    pub unsafe extern "C" fn fmi2SetupExperiment<M: Model>(
        c: Component,
        tol_defined: Boolean,
        tol: Real,
        start: Real,
        stop_defined: Boolean,
        stop: Real,
    ) -> c_int {
        super::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
    }

    pub unsafe extern "C" fn fmi2EnterInitializationMode<M: Model>(c: Component) -> c_int {
        super::enter_initialization_mode::<M>(c)
    }

    pub unsafe extern "C" fn fmi2ExitInitializationMode<M: Model>(c: Component) -> c_int {
        super::exit_initialization_mode::<M>(c)
    }

    pub unsafe extern "C" fn fmi2Terminate<M: Model>(c: Component) -> c_int {
        super::terminate::<M>(c)
    }

    pub unsafe extern "C" fn fmi2Reset<M: Model>(c: Component) -> c_int {
        super::reset::<M>(c)
    }

    pub unsafe extern "C" fn fmi2GetReal<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *mut Real,
    ) -> c_int {
        super::get_real::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2GetInteger<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *mut Integer,
    ) -> c_int {
        super::get_integer::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2GetBoolean<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *mut Boolean,
    ) -> c_int {
        super::get_boolean::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2GetString<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *mut FmiString,
    ) -> c_int {
        super::get_string::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2SetReal<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *const Real,
    ) -> c_int {
        super::set_real::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2SetInteger<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *const Integer,
    ) -> c_int {
        super::set_integer::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2SetBoolean<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *const Boolean,
    ) -> c_int {
        super::set_boolean::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2SetString<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        v: *const FmiString,
    ) -> c_int {
        super::set_string::<M>(c, vr, n, v)
    }

    pub unsafe extern "C" fn fmi2GetFMUstate<M: Model>(c: Component, s: *mut FMUstate) -> c_int {
        super::get_fmu_state::<M>(c, s)
    }

    pub unsafe extern "C" fn fmi2SetFMUstate<M: Model>(c: Component, s: FMUstate) -> c_int {
        super::set_fmu_state::<M>(c, s)
    }

    pub unsafe extern "C" fn fmi2FreeFMUstate<M: Model>(c: Component, s: *mut FMUstate) -> c_int {
        super::free_fmu_state::<M>(c, s)
    }

    pub unsafe extern "C" fn fmi2SerializedFMUstateSize<M: Model>(
        c: Component,
        s: FMUstate,
        size: *mut usize,
    ) -> c_int {
        super::serialized_fmu_state_size::<M>(c, s, size)
    }

    pub unsafe extern "C" fn fmi2SerializeFMUstate<M: Model>(
        c: Component,
        s: FMUstate,
        buf: *mut Byte,
        size: usize,
    ) -> c_int {
        super::serialize_fmu_state::<M>(c, s, buf, size)
    }

    pub unsafe extern "C" fn fmi2DeSerializeFMUstate<M: Model>(
        c: Component,
        buf: *const Byte,
        size: usize,
        s: *mut FMUstate,
    ) -> c_int {
        super::deserialize_fmu_state::<M>(c, buf, size, s)
    }

    pub unsafe extern "C" fn fmi2GetDirectionalDerivative<M: Model>(
        c: Component,
        a: *const ValueReference,
        na: usize,
        b: *const ValueReference,
        nb: usize,
        dv: *const Real,
        out: *mut Real,
    ) -> c_int {
        super::get_directional_derivative::<M>(c, a, na, b, nb, dv, out)
    }

    pub unsafe extern "C" fn fmi2SetRealInputDerivatives<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        order: *const Integer,
        v: *const Real,
    ) -> c_int {
        super::set_real_input_derivatives::<M>(c, vr, n, order, v)
    }

    pub unsafe extern "C" fn fmi2GetRealOutputDerivatives<M: Model>(
        c: Component,
        vr: *const ValueReference,
        n: usize,
        order: *const Integer,
        v: *mut Real,
    ) -> c_int {
        super::get_real_output_derivatives::<M>(c, vr, n, order, v)
    }

    pub unsafe extern "C" fn fmi2DoStep<M: Model>(
        c: Component,
        t: Real,
        h: Real,
        no_prior: Boolean,
    ) -> c_int {
        super::do_step::<M>(c, t, h, no_prior)
    }

    pub unsafe extern "C" fn fmi2CancelStep<M: Model>(c: Component) -> c_int {
        super::cancel_step::<M>(c)
    }

    pub unsafe extern "C" fn fmi2GetStatus<M: Model>(
        c: Component,
        k: c_int,
        v: *mut c_int,
    ) -> c_int {
        super::get_status::<M>(c, k, v)
    }

    pub unsafe extern "C" fn fmi2GetRealStatus<M: Model>(
        c: Component,
        k: c_int,
        v: *mut Real,
    ) -> c_int {
        super::get_real_status::<M>(c, k, v)
    }

    pub unsafe extern "C" fn fmi2GetIntegerStatus<M: Model>(
        c: Component,
        k: c_int,
        v: *mut Integer,
    ) -> c_int {
        super::get_integer_status::<M>(c, k, v)
    }

    pub unsafe extern "C" fn fmi2GetBooleanStatus<M: Model>(
        c: Component,
        k: c_int,
        v: *mut Boolean,
    ) -> c_int {
        super::get_boolean_status::<M>(c, k, v)
    }

    pub unsafe extern "C" fn fmi2GetStringStatus<M: Model>(
        c: Component,
        k: c_int,
        v: *mut FmiString,
    ) -> c_int {
        super::get_string_status::<M>(c, k, v)
    }
}

/// Generate every `extern "C"` FMI 2.0 Co-Simulation function for one model type.
/// Use once per FMU crate: `drape_export::export_fmu!(MyModel);`
///
/// The unmangled symbols exist only with the FMU crate's `export` feature, which
/// `cargo xtask fmus` enables when it builds the cdylib. Without it (tests, benches, the
/// fuzz target, anything linking several FMU crates as rlibs) nothing is exported, so
/// the identical FMI names of several FMUs never collide; in-process hosts use [`c`].
#[macro_export]
macro_rules! export_fmu {
    ($m:ty) => {
        /// The exported FMI 2.0 functions (generated by `drape_export::export_fmu!`).
        #[cfg(feature = "export")]
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        #[doc(hidden)]
        pub mod fmi2 {
            use super::*;
            use std::ffi::{c_char, c_int};
            use $crate::ffi_types::*;

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                $crate::ffi::c::fmi2GetTypesPlatform::<$m>()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
                $crate::ffi::c::fmi2GetVersion::<$m>()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Component,
                on: Boolean,
                n: usize,
                cats: *const FmiString,
            ) -> c_int {
                $crate::ffi::c::fmi2SetDebugLogging::<$m>(c, on, n, cats)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: FmiString,
                ty: c_int,
                guid: FmiString,
                res: FmiString,
                funcs: *const CallbackFunctions,
                visible: Boolean,
                logging: Boolean,
            ) -> Component {
                $crate::ffi::install_panic_hook();
                static CHECKED: $crate::ffi::CheckedTable = $crate::ffi::CheckedTable::new();
                $crate::ffi::c::fmi2Instantiate_cached::<$m>(
                    name, ty, guid, res, funcs, visible, logging, &CHECKED,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
                $crate::ffi::c::fmi2FreeInstance::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: Component,
                tol_defined: Boolean,
                tol: Real,
                start: Real,
                stop_defined: Boolean,
                stop: Real,
            ) -> c_int {
                $crate::ffi::c::fmi2SetupExperiment::<$m>(
                    c,
                    tol_defined,
                    tol,
                    start,
                    stop_defined,
                    stop,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> c_int {
                $crate::ffi::c::fmi2EnterInitializationMode::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> c_int {
                $crate::ffi::c::fmi2ExitInitializationMode::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: Component) -> c_int {
                $crate::ffi::c::fmi2Terminate::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: Component) -> c_int {
                $crate::ffi::c::fmi2Reset::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Real,
            ) -> c_int {
                $crate::ffi::c::fmi2GetReal::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Integer,
            ) -> c_int {
                $crate::ffi::c::fmi2GetInteger::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut Boolean,
            ) -> c_int {
                $crate::ffi::c::fmi2GetBoolean::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *mut FmiString,
            ) -> c_int {
                $crate::ffi::c::fmi2GetString::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Real,
            ) -> c_int {
                $crate::ffi::c::fmi2SetReal::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Integer,
            ) -> c_int {
                $crate::ffi::c::fmi2SetInteger::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const Boolean,
            ) -> c_int {
                $crate::ffi::c::fmi2SetBoolean::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                v: *const FmiString,
            ) -> c_int {
                $crate::ffi::c::fmi2SetString::<$m>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, s: *mut FMUstate) -> c_int {
                $crate::ffi::c::fmi2GetFMUstate::<$m>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, s: FMUstate) -> c_int {
                $crate::ffi::c::fmi2SetFMUstate::<$m>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, s: *mut FMUstate) -> c_int {
                $crate::ffi::c::fmi2FreeFMUstate::<$m>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Component,
                s: FMUstate,
                size: *mut usize,
            ) -> c_int {
                $crate::ffi::c::fmi2SerializedFMUstateSize::<$m>(c, s, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Component,
                s: FMUstate,
                buf: *mut Byte,
                size: usize,
            ) -> c_int {
                $crate::ffi::c::fmi2SerializeFMUstate::<$m>(c, s, buf, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Component,
                buf: *const Byte,
                size: usize,
                s: *mut FMUstate,
            ) -> c_int {
                $crate::ffi::c::fmi2DeSerializeFMUstate::<$m>(c, buf, size, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: Component,
                a: *const ValueReference,
                na: usize,
                b: *const ValueReference,
                nb: usize,
                dv: *const Real,
                out: *mut Real,
            ) -> c_int {
                $crate::ffi::c::fmi2GetDirectionalDerivative::<$m>(c, a, na, b, nb, dv, out)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                order: *const Integer,
                v: *const Real,
            ) -> c_int {
                $crate::ffi::c::fmi2SetRealInputDerivatives::<$m>(c, vr, n, order, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: Component,
                vr: *const ValueReference,
                n: usize,
                order: *const Integer,
                v: *mut Real,
            ) -> c_int {
                $crate::ffi::c::fmi2GetRealOutputDerivatives::<$m>(c, vr, n, order, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Component,
                t: Real,
                h: Real,
                no_prior: Boolean,
            ) -> c_int {
                $crate::ffi::c::fmi2DoStep::<$m>(c, t, h, no_prior)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> c_int {
                $crate::ffi::c::fmi2CancelStep::<$m>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: Component, k: c_int, v: *mut c_int) -> c_int {
                $crate::ffi::c::fmi2GetStatus::<$m>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Component,
                k: c_int,
                v: *mut Real,
            ) -> c_int {
                $crate::ffi::c::fmi2GetRealStatus::<$m>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Component,
                k: c_int,
                v: *mut Integer,
            ) -> c_int {
                $crate::ffi::c::fmi2GetIntegerStatus::<$m>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Component,
                k: c_int,
                v: *mut Boolean,
            ) -> c_int {
                $crate::ffi::c::fmi2GetBooleanStatus::<$m>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Component,
                k: c_int,
                v: *mut FmiString,
            ) -> c_int {
                $crate::ffi::c::fmi2GetStringStatus::<$m>(c, k, v)
            }
        }
    };
}
