//! The C boundary: every FMI 2.0 Co-Simulation function, generic over the model, as the
//! implementation of [`Fmi2Api`] (drape-fmi2's one list of the C ABI) for [`Kit`].
//!
//! [`crate::export_fmu!`] expands that list to `#[no_mangle] extern "C"` symbols calling
//! these. Every function converts its C arguments, checks NULL pointers, and runs inside a panic
//! boundary: a panic becomes fmi2Fatal (NULL from fmi2Instantiate) plus a log message.
//!
//! # Safety
//! The functions trust what FMI 2.0 makes the host responsible for: a non-NULL component
//! is one this library returned and has not freed, and array arguments have the stated
//! lengths.
#![allow(clippy::missing_safety_doc)]

use crate::instance::{FmuState, ANY_BUT_FATAL, NONE};
use crate::instance::{Instance, Snapshot, Version, MAGIC, STATUS};
use crate::logger::Logger;
use crate::model::Model;
use crate::table::Space;
use crate::Status;
pub use drape_fmi2::abi::Fmi2Api;
use drape_fmi2::abi::*;
use std::cell::RefCell;
use std::ffi::{c_int, CStr, CString};
use std::marker::PhantomData;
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
pub(crate) fn boundary<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        LAST_PANIC
            .with(|l| l.borrow_mut().take())
            .unwrap_or_else(|| payload_message(&*p))
    })
}

/// What an fmi2Component points to. fmi2FreeInstance drops the instance but keeps this
/// 16-byte header (a deliberate, bounded leak), so a second free or a call after free finds
/// `instance == NULL` and returns fmi2Error instead of touching freed memory.
pub(crate) struct Handle<M: Model> {
    pub(crate) magic: u64,
    pub(crate) instance: *mut Instance<M>,
}

pub(crate) const HANDLE_MAGIC: u64 = 0x4452_4150_455f_484e; // "DRAPE_HN"

pub(crate) unsafe fn handle<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Handle<M>> {
    let h = c as *mut Handle<M>;
    if h.is_null() || (*h).magic != HANDLE_MAGIC {
        return None;
    }
    Some(&mut *h)
}

pub(crate) unsafe fn instance_ptr<M: Model>(c: fmi2Component) -> Option<*mut Instance<M>> {
    let p = handle::<M>(c)?.instance;
    if p.is_null() || (*p).magic != MAGIC {
        return None;
    }
    Some(p)
}

/// Run `f` on the instance behind `c` inside the panic boundary.
pub(crate) unsafe fn with<M: Model>(
    c: fmi2Component,
    func: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> c_int {
    let Some(p) = instance_ptr::<M>(c) else {
        return Status::Error as c_int;
    };
    if (*p).version != Version::of(func) {
        return wrong_version(&*p, func);
    }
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

#[cold]
fn wrong_version<M: Model>(inst: &Instance<M>, func: &str) -> c_int {
    let made_by = match inst.version {
        Version::Fmi2 => "fmi2Instantiate",
        Version::Fmi3 => "fmi3InstantiateCoSimulation",
    };
    let _ = boundary(|| {
        inst.log.error(&format!(
            "{func}: this instance was made by {made_by}; call the functions of that FMI version"
        ))
    });
    Status::Error as c_int
}

pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

pub(crate) fn null_arg<M: Model>(inst: &Instance<M>, func: &str, arg: &str) -> Status {
    inst.log.error(&format!("{func}: argument `{arg}` is NULL"));
    Status::Error
}

pub(crate) unsafe fn cstr(p: fmi2String) -> Option<String> {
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

/// How the kit is linked: a packaged FMU (one model per binary, see [`crate::export_fmu!`])
/// or a model linked into a host's process (tests, fuzz targets: [`InProcess`]).
pub trait Linkage {
    /// Whether fmi2Instantiate installs the quiet panic hook ([`install_panic_hook`]).
    const PANIC_HOOK: bool;
    /// Runs `f` with the cache of the table's check and GUID: one `static` per binary for a
    /// packaged FMU (Rust has no generic statics, so the export macro declares it).
    fn with_checked<R>(f: impl FnOnce(&CheckedTable) -> R) -> R;
    /// The same for the FMI 3.0 instantiation token.
    fn with_checked3<R>(f: impl FnOnce(&CheckedTable) -> R) -> R;
}

/// A model linked into the host's process: no panic hook (the host keeps its own), the
/// table checked at every fmi2Instantiate.
pub struct InProcess;

impl Linkage for InProcess {
    const PANIC_HOOK: bool = false;
    fn with_checked<R>(f: impl FnOnce(&CheckedTable) -> R) -> R {
        f(&CheckedTable::new())
    }
    fn with_checked3<R>(f: impl FnOnce(&CheckedTable) -> R) -> R {
        f(&CheckedTable::new())
    }
}

/// The FMI 2.0 functions of model `M`: `<Kit<M> as Fmi2Api>::fmi2DoStep` is a C function.
/// [`crate::export_fmu!`] exports them under their FMI names; a host linking several FMU
/// crates into one binary takes their addresses (`Fmi2Functions::of::<Kit<M>>()`), since
/// the unmangled symbols of several FMUs in one binary would collide.
pub struct Kit<M, L = InProcess>(PhantomData<fn() -> (M, L)>);

pub(crate) fn checked_table<M: Model>(cell: &CheckedTable) -> &Result<String, String> {
    cell.get_or_init(|| {
        M::TABLE
            .validate()
            .map(|()| crate::xml::guid(M::TABLE))
            .map_err(|e| e.to_string())
    })
}

macro_rules! getter {
    ($fname:ident, $cname:literal, $space:expr, $t:ty, $field:ident, $conv:expr) => {
        unsafe extern "C" fn $fname(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            out: *mut $t,
        ) -> fmi2Status {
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

macro_rules! setter {
    ($fname:ident, $cname:literal, $t:ty, $method:ident) => {
        unsafe extern "C" fn $fname(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const $t,
        ) -> fmi2Status {
            with::<M>(c, $cname, |inst| {
                let (Some(vrs), Some(vals)) = (slice(vr, n), slice(v, n)) else {
                    return null_arg(inst, $cname, "vr/value");
                };
                inst.$method($cname, vrs, vals)
            })
        }
    };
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

unsafe fn state_ref<'a, M: Model>(s: fmi2FMUstate) -> Option<&'a mut StateBox<M>> {
    let p = s as *mut StateBox<M>;
    if p.is_null() || (*p).magic != STATE_MAGIC || !std::ptr::eq((*p).table, M::TABLE) {
        None
    } else {
        Some(&mut *p)
    }
}

/// Put `snap` into the host's fmi2FMUstate: reuse the state it points to (FMI 2.0 lets hosts
/// pass a previous state to overwrite), or allocate a new one.
unsafe fn store_state<M: Model>(s: *mut fmi2FMUstate, snap: Snapshot<M>) {
    if let Some(existing) = state_ref::<M>(*s) {
        existing.snap = snap;
    } else {
        *s = Box::into_raw(Box::new(StateBox::new(snap))) as fmi2FMUstate;
    }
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
    s: fmi2FMUstate,
) -> Result<Vec<u8>, Status> {
    let Some(b) = state_ref::<M>(s) else {
        inst.log.error(&format!(
            "{func}: fmi2FMUstate is NULL or was not made by this FMU"
        ));
        return Err(Status::Error);
    };
    serialize(&inst.guid, &b.snap).map_err(|e| {
        inst.log.error(&format!("{func}: {e}"));
        Status::Error
    })
}

pub(crate) unsafe fn get_fmu_state<M: Model>(
    func: &'static str,
    c: fmi2Component,
    s: *mut fmi2FMUstate,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if s.is_null() {
            return null_arg(inst, func, "FMUstate");
        }
        let snap = inst.snapshot();
        store_state(s, snap);
        Status::Ok
    })
}

pub(crate) unsafe fn set_fmu_state<M: Model>(
    func: &'static str,
    c: fmi2Component,
    s: fmi2FMUstate,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        match state_ref::<M>(s) {
            Some(b) => {
                inst.restore(&b.snap);
                Status::Ok
            }
            None => {
                inst.log.error(&format!(
                    "{func}: FMUstate is NULL or was not made by this FMU"
                ));
                Status::Error
            }
        }
    })
}

pub(crate) unsafe fn free_fmu_state<M: Model>(
    func: &'static str,
    c: fmi2Component,
    s: *mut fmi2FMUstate,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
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
                    "{func}: FMUstate was not made by this FMU (or freed twice)"
                ));
                Status::Error
            }
        }
    })
}

pub(crate) unsafe fn serialized_size<M: Model>(
    func: &'static str,
    c: fmi2Component,
    s: fmi2FMUstate,
    size: *mut usize,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if size.is_null() {
            return null_arg(inst, func, "size");
        }
        match serialized_state(inst, func, s) {
            Ok(v) => {
                *size = v.len();
                Status::Ok
            }
            Err(st) => st,
        }
    })
}

pub(crate) unsafe fn serialize_state<M: Model>(
    func: &'static str,
    c: fmi2Component,
    s: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        let v = match serialized_state(inst, func, s) {
            Ok(v) => v,
            Err(st) => return st,
        };
        if v.len() != size {
            inst.log.error(&format!(
                "{func}: buffer size {size} differs from SerializedFMUstateSize = {}",
                v.len()
            ));
            return Status::Error;
        }
        let Some(out) = slice_mut(buf as *mut u8, size) else {
            return null_arg(inst, func, "serializedState");
        };
        out.copy_from_slice(&v);
        Status::Ok
    })
}

pub(crate) unsafe fn deserialize_state<M: Model>(
    func: &'static str,
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    s: *mut fmi2FMUstate,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        if s.is_null() {
            return null_arg(inst, func, "FMUstate");
        }
        let Some(bytes) = slice(buf as *const u8, size) else {
            return null_arg(inst, func, "serializedState");
        };
        if bytes.len() < 40 || &bytes[..8] != SER_MAGIC {
            inst.log
                .error(&format!("{func}: not a drape FMU state (bad header)"));
            return Status::Error;
        }
        {
            use sha2::{Digest, Sha256};
            if Sha256::digest(&bytes[40..]).as_slice() != &bytes[8..40] {
                inst.log.error(&format!(
                    "{func}: corrupt serialized state (checksum mismatch)"
                ));
                return Status::Error;
            }
        }
        let (guid, mut snap): (String, Snapshot<M>) = match postcard::from_bytes(&bytes[40..]) {
            Ok(x) => x,
            Err(e) => {
                inst.log
                    .error(&format!("{func}: corrupt serialized state: {e}"));
                return Status::Error;
            }
        };
        if guid != inst.guid {
            inst.log.error(&format!(
                "{func}: state was serialized by an FMU with GUID {guid}, this one is {}",
                inst.guid
            ));
            return Status::Error;
        }
        if !snap.values.same_layout(&inst.s.values) {
            inst.log.error(&format!(
                "{func}: serialized state has the wrong number of variables"
            ));
            return Status::Error;
        }
        snap.values.set_index(inst.s.values.index_arc());
        store_state(s, snap);
        Status::Ok
    })
}

/// Free the instance behind `c` (a second free finds no instance and does nothing).
pub(crate) unsafe fn free_instance<M: Model>(c: fmi2Component, func: &'static str) {
    let Some(p) = instance_ptr::<M>(c) else {
        return;
    };
    if let Some(h) = handle::<M>(c) {
        h.instance = std::ptr::null_mut();
    }
    let _ = boundary(|| {
        (*p).log.call(func);
        (*p).magic = 0;
        drop(Box::from_raw(p));
    });
}

/// fmi2SetDebugLogging / fmi3SetDebugLogging.
pub(crate) unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    func: &'static str,
    on: bool,
    n: usize,
    cats: *const fmi2String,
) -> c_int {
    with::<M>(c, func, |inst| {
        if !inst.allowed(func, ANY_BUT_FATAL) {
            return Status::Error;
        }
        let Some(cs) = slice(cats, n) else {
            return null_arg(inst, func, "categories");
        };
        let mut names = Vec::with_capacity(n);
        for &p in cs {
            match cstr(p) {
                Some(s) => names.push(s),
                None => return null_arg(inst, func, "categories[i]"),
            }
        }
        let unknown = inst.log.set_debug(on, names);
        if unknown.is_empty() {
            Status::Ok
        } else {
            inst.log.error(&format!(
                "{func}: unknown log categories {unknown:?} (see LogCategories in modelDescription.xml)"
            ));
            Status::Error
        }
    })
}

/// The strings of a set call (`vrs` in the String space), or the logged error.
pub(crate) unsafe fn c_strings<M: Model>(
    inst: &Instance<M>,
    func: &str,
    vrs: &[u32],
    vals: &[fmi2String],
) -> Result<Vec<String>, Status> {
    let mut strs = Vec::with_capacity(vals.len());
    for (&p, &r) in vals.iter().zip(vrs) {
        if p.is_null() {
            return Err(null_arg(inst, func, "value[i]"));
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
                inst.log.error(&format!(
                    "{func}: variable `{name}`: value is not valid UTF-8"
                ));
                return Err(Status::Error);
            }
        }
    }
    Ok(strs)
}

pub(crate) fn unsupported<M: Model>(inst: &Instance<M>, func: &str, what: &str) -> Status {
    if !inst.allowed(func, ANY_BUT_FATAL) {
        return Status::Error;
    }
    inst.log.error(&format!(
        "{func}: not supported by this FMU ({what} is false in modelDescription.xml)"
    ));
    Status::Error
}

unsafe fn status_query<M: Model, T>(
    c: fmi2Component,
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

impl<M: Model, L: Linkage> Fmi2Api for Kit<M, L> {
    unsafe extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
        c"default".as_ptr()
    }

    unsafe extern "C" fn fmi2GetVersion() -> fmi2String {
        c"2.0".as_ptr()
    }

    unsafe extern "C" fn fmi2Instantiate(
        instance_name: fmi2String,
        fmu_type: fmi2Type,
        guid: fmi2String,
        resource_location: fmi2String,
        functions: *const fmi2CallbackFunctions,
        _visible: fmi2Boolean,
        logging_on: fmi2Boolean,
    ) -> fmi2Component {
        if L::PANIC_HOOK {
            install_panic_hook();
        }
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let funcs = *functions;
        let r = boundary(|| {
            let name = cstr(instance_name);
            let log = Logger::new(
                crate::logger::Callback::fmi2(funcs.logger),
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
            let expected = match L::with_checked(|cell| checked_table::<M>(cell).clone()) {
                Ok(g) => g,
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
            let inst: Box<Instance<M>> = Box::new(Instance::new(log, expected, res, Version::Fmi2));
            Box::into_raw(Box::new(Handle {
                magic: HANDLE_MAGIC,
                instance: Box::into_raw(inst),
            })) as fmi2Component
        });
        r.unwrap_or(std::ptr::null_mut())
    }

    unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
        free_instance::<M>(c, "fmi2FreeInstance")
    }

    unsafe extern "C" fn fmi2SetDebugLogging(
        c: fmi2Component,
        on: fmi2Boolean,
        n: usize,
        cats: *const fmi2String,
    ) -> fmi2Status {
        set_debug_logging::<M>(c, "fmi2SetDebugLogging", on != FMI2_FALSE, n, cats)
    }

    unsafe extern "C" fn fmi2SetupExperiment(
        c: fmi2Component,
        _tol_defined: fmi2Boolean,
        _tol: fmi2Real,
        start: fmi2Real,
        stop_defined: fmi2Boolean,
        stop: fmi2Real,
    ) -> fmi2Status {
        with::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(start, (stop_defined != FMI2_FALSE).then_some(stop))
        })
    }

    unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
        with::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }

    unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
        with::<M>(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }

    unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
        with::<M>(c, "fmi2Terminate", |i| i.terminate())
    }

    unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
        with::<M>(c, "fmi2Reset", |i| i.reset())
    }

    getter!(
        fmi2GetReal,
        "fmi2GetReal",
        Space::Real,
        fmi2Real,
        reals,
        |x: &f64| *x
    );

    getter!(
        fmi2GetInteger,
        "fmi2GetInteger",
        Space::Integer,
        fmi2Integer,
        integers,
        |x: &i32| *x
    );

    getter!(
        fmi2GetBoolean,
        "fmi2GetBoolean",
        Space::Boolean,
        fmi2Boolean,
        booleans,
        |x: &bool| if *x { FMI2_TRUE } else { FMI2_FALSE }
    );

    unsafe extern "C" fn fmi2GetString(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        n: usize,
        out: *mut fmi2String,
    ) -> fmi2Status {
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
                let cs =
                    CString::new(inst.s.values.strings[s].replace('\0', "")).unwrap_or_default();
                inst.string_out.push(cs);
            }
            for (o, s) in out.iter_mut().zip(&inst.string_out) {
                *o = s.as_ptr();
            }
            st
        })
    }

    setter!(fmi2SetReal, "fmi2SetReal", fmi2Real, set_reals);

    setter!(fmi2SetInteger, "fmi2SetInteger", fmi2Integer, set_integers);

    setter!(fmi2SetBoolean, "fmi2SetBoolean", fmi2Boolean, set_booleans);

    unsafe extern "C" fn fmi2SetString(
        c: fmi2Component,
        vr: *const fmi2ValueReference,
        n: usize,
        v: *const fmi2String,
    ) -> fmi2Status {
        const F: &str = "fmi2SetString";
        with::<M>(c, F, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(v, n)) else {
                return null_arg(inst, F, "vr/value");
            };
            match c_strings(inst, F, vrs, vals) {
                Ok(strs) => inst.set_strings(F, vrs, &strs),
                Err(st) => st,
            }
        })
    }

    unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
        get_fmu_state::<M>("fmi2GetFMUstate", c, s)
    }

    unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
        set_fmu_state::<M>("fmi2SetFMUstate", c, s)
    }

    unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
        free_fmu_state::<M>("fmi2FreeFMUstate", c, s)
    }

    unsafe extern "C" fn fmi2SerializedFMUstateSize(
        c: fmi2Component,
        s: fmi2FMUstate,
        size: *mut usize,
    ) -> fmi2Status {
        serialized_size::<M>("fmi2SerializedFMUstateSize", c, s, size)
    }

    unsafe extern "C" fn fmi2SerializeFMUstate(
        c: fmi2Component,
        s: fmi2FMUstate,
        buf: *mut fmi2Byte,
        size: usize,
    ) -> fmi2Status {
        serialize_state::<M>("fmi2SerializeFMUstate", c, s, buf, size)
    }

    unsafe extern "C" fn fmi2DeSerializeFMUstate(
        c: fmi2Component,
        buf: *const fmi2Byte,
        size: usize,
        s: *mut fmi2FMUstate,
    ) -> fmi2Status {
        deserialize_state::<M>("fmi2DeSerializeFMUstate", c, buf, size, s)
    }

    unsafe extern "C" fn fmi2GetDirectionalDerivative(
        c: fmi2Component,
        _a: *const fmi2ValueReference,
        _na: usize,
        _b: *const fmi2ValueReference,
        _nb: usize,
        _dv: *const fmi2Real,
        _out: *mut fmi2Real,
    ) -> fmi2Status {
        with::<M>(c, "fmi2GetDirectionalDerivative", |i| {
            unsupported(
                i,
                "fmi2GetDirectionalDerivative",
                "providesDirectionalDerivative",
            )
        })
    }

    unsafe extern "C" fn fmi2SetRealInputDerivatives(
        c: fmi2Component,
        _vr: *const fmi2ValueReference,
        _n: usize,
        _order: *const fmi2Integer,
        _v: *const fmi2Real,
    ) -> fmi2Status {
        with::<M>(c, "fmi2SetRealInputDerivatives", |i| {
            unsupported(i, "fmi2SetRealInputDerivatives", "canInterpolateInputs")
        })
    }

    unsafe extern "C" fn fmi2GetRealOutputDerivatives(
        c: fmi2Component,
        _vr: *const fmi2ValueReference,
        _n: usize,
        _order: *const fmi2Integer,
        _v: *mut fmi2Real,
    ) -> fmi2Status {
        with::<M>(c, "fmi2GetRealOutputDerivatives", |i| {
            unsupported(
                i,
                "fmi2GetRealOutputDerivatives",
                "maxOutputDerivativeOrder > 0",
            )
        })
    }

    unsafe extern "C" fn fmi2DoStep(
        c: fmi2Component,
        t: fmi2Real,
        h: fmi2Real,
        _no_prior: fmi2Boolean,
    ) -> fmi2Status {
        with::<M>(c, "fmi2DoStep", |i| i.do_step(t, h))
    }

    unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
        with::<M>(c, "fmi2CancelStep", |i| {
            // Steps run synchronously, so there is never a step in progress to cancel.
            let _ = i.allowed("fmi2CancelStep", NONE);
            Status::Error
        })
    }

    unsafe extern "C" fn fmi2GetStatus(
        c: fmi2Component,
        kind: c_int,
        out: *mut c_int,
    ) -> fmi2Status {
        status_query::<M, c_int>(c, "fmi2GetStatus", kind, out, |_, _| None)
    }

    unsafe extern "C" fn fmi2GetRealStatus(
        c: fmi2Component,
        kind: c_int,
        out: *mut fmi2Real,
    ) -> fmi2Status {
        status_query::<M, fmi2Real>(c, "fmi2GetRealStatus", kind, out, |i, k| {
            (k == FMI2_LAST_SUCCESSFUL_TIME).then_some(i.s.time)
        })
    }

    unsafe extern "C" fn fmi2GetIntegerStatus(
        c: fmi2Component,
        kind: c_int,
        out: *mut fmi2Integer,
    ) -> fmi2Status {
        status_query::<M, fmi2Integer>(c, "fmi2GetIntegerStatus", kind, out, |_, _| None)
    }

    unsafe extern "C" fn fmi2GetBooleanStatus(
        c: fmi2Component,
        kind: c_int,
        out: *mut fmi2Boolean,
    ) -> fmi2Status {
        status_query::<M, fmi2Boolean>(c, "fmi2GetBooleanStatus", kind, out, |i, k| {
            (k == FMI2_TERMINATED).then_some(if i.s.terminated {
                FMI2_TRUE
            } else {
                FMI2_FALSE
            })
        })
    }

    unsafe extern "C" fn fmi2GetStringStatus(
        c: fmi2Component,
        kind: c_int,
        out: *mut fmi2String,
    ) -> fmi2Status {
        status_query::<M, fmi2String>(c, "fmi2GetStringStatus", kind, out, |_, _| None)
    }
}

/// Expands drape-fmi2's function list to the exported symbols of kit `$k` (used by
/// [`export_fmu!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_symbols {
    ([$k:ty] $(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
                <$k as $crate::ffi::Fmi2Api>::$name($($arg),*)
            }
        )*
    };
}

/// Expands drape-fmi3's function list to the exported symbols of kit `$k` (used by
/// [`export_fmu!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_symbols3 {
    ([$k:ty] $(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
                <$k as $crate::ffi3::Fmi3Api>::$name($($arg),*)
            }
        )*
    };
}

/// Generate every `extern "C"` FMI 2.0 Co-Simulation and FMI 3.0 function for one model type.
/// Use once per FMU crate: `drape_export::export_fmu!(MyModel);`
///
/// The unmangled symbols exist only with the FMU crate's `export` feature, which
/// `cargo xtask fmus` enables when it builds the cdylib. Without it (tests, benches, the
/// fuzz target, anything linking several FMU crates as rlibs) nothing is exported, so
/// the identical FMI names of several FMUs never collide; in-process hosts use [`Kit`].
#[macro_export]
macro_rules! export_fmu {
    ($m:ty) => {
        /// The exported FMI 2.0 and FMI 3.0 functions (generated by `drape_export::export_fmu!`).
        #[cfg(feature = "export")]
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::unused_unit)]
        #[doc(hidden)]
        pub mod fmi2 {
            use super::*;

            /// This binary: the panic hook on, one cache of the table's check and GUID.
            pub struct Packaged;

            impl $crate::ffi::Linkage for Packaged {
                const PANIC_HOOK: bool = true;
                fn with_checked<R>(f: impl FnOnce(&$crate::ffi::CheckedTable) -> R) -> R {
                    static CHECKED: $crate::ffi::CheckedTable = $crate::ffi::CheckedTable::new();
                    f(&CHECKED)
                }
                fn with_checked3<R>(f: impl FnOnce(&$crate::ffi::CheckedTable) -> R) -> R {
                    static CHECKED3: $crate::ffi::CheckedTable = $crate::ffi::CheckedTable::new();
                    f(&CHECKED3)
                }
            }

            type Exported = $crate::ffi::Kit<$m, Packaged>;

            $crate::drape_fmi2::fmi2_cs_functions! { [$crate::__export_symbols] Exported }
            // FMI 3.0's names do not collide with FMI 2.0's: one binary serves both FMUs.
            $crate::drape_fmi3::fmi3_functions! { [$crate::__export_symbols3] Exported }
        }
    };
}
