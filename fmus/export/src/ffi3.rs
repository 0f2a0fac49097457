//! The C boundary of FMI 3.0: every function of fmi3Functions.h, generic over the model, as
//! the implementation of [`Fmi3Api`] (drape-fmi3's one list) for the same [`Kit`] as FMI 2.0.
//!
//! An FMI 3.0 instance is the FMI 2.0 one ([`Instance`], its state machine, values, FMU
//! states, panic boundary), made by fmi3InstantiateCoSimulation and marked as FMI 3.0 so
//! that fmi2 functions refuse it and its messages name the fmi3 functions. FMI 3.0 states map
//! onto it: Instantiated, Initialization Mode, Step Mode = `StepComplete` (a discarded step
//! leaves `StepFailed` until rollback or fmi3Terminate), Terminated. There is no Event Mode
//! (`hasEventMode="false"`). What FMI 3.0 adds:
//! * value references unique across types ([`crate::xml3::vr3`]), translated back to the
//!   table's, and `time` ([`TIME_VR`]), read-only;
//! * Enumerations through fmi3GetInt64/fmi3SetInt64, Integers through Int32;
//! * `nValues` beside `nValueReferences`: equal, except that an FMI 3.0 array parameter
//!   ([`crate::table::Shape::Array`]) counts its current length in fmi3GetFloat64 and
//!   fmi3SetFloat64 (a call's `nValues` is the sum; another count is refused naming the
//!   arrays and their lengths);
//! * Configuration Mode (fmi3EnterConfigurationMode from Instantiated, fmi3ExitConfigurationMode
//!   back) for FMUs with structural parameters: fmi3SetUInt64 sets them there and nowhere
//!   else (at most [`crate::table::MAX_ARRAY_LEN`]), and resizes their arrays (new elements
//!   0); fmi3GetUInt64 reads them in any state. Arrays are fixed parameters: set in
//!   Instantiated or Initialization Mode, every element finite; the model reads them at
//!   fmi3ExitInitializationMode like every parameter, and FMU states carry them. The FMI 2.0
//!   build has neither (fmi2 calls on their value references are unknown ones);
//! * fmi3DoStep's `terminateSimulation` (a model's [`crate::StepOutcome::Terminate`] or the
//!   `terminate` fault) and `lastSuccessfulTime` (the instance time after the call);
//! * every other function of the header returns fmi3Error with a log message: hosts such as
//!   fmpy bind all of them.
//!
//! # Safety
//! As for FMI 2.0 (`ffi`): a non-NULL instance is one this library returned and has not
//! freed, and array arguments have the stated lengths.
#![allow(clippy::missing_safety_doc)]

use crate::ffi::{
    boundary, c_strings, cstr, deserialize_state, free_fmu_state, free_instance, get_fmu_state,
    install_panic_hook, null_arg, serialize_state, serialized_size, set_debug_logging,
    set_fmu_state, slice, slice_mut, with, CheckedTable, Handle, Kit, Linkage, HANDLE_MAGIC,
};
use crate::instance::{Instance, Version, ANY_BUT_FATAL, NONE};
use crate::logger::{Callback, Logger};
use crate::model::Model;
use crate::table::{Space, VarType};
use crate::xml3::{from_vr3, structural_from_vr3, TIME_VR};
use crate::Status;
pub use drape_fmi3::abi::Fmi3Api;
use drape_fmi3::abi::*;
use std::ffi::{c_char, CString};
use std::path::PathBuf;

/// The table's check (FMI 2.0 rules and the FMI 3.0 numbering) and its instantiation token.
fn checked_token<M: Model>(cell: &CheckedTable) -> &Result<String, String> {
    cell.get_or_init(|| {
        M::TABLE
            .validate()
            .map_err(|e| e.to_string())
            .and_then(|()| crate::xml3::check(M::TABLE))
            .map(|()| crate::xml3::instantiation_token(M::TABLE))
    })
}

/// The FMI 3.0 view of a value type: which FMI 2.0 space holds it, and which variables of
/// that space it may address (Int32 and Int64 share the Integer space: Integers, Enumerations).
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Float64,
    Int32,
    Int64,
    Boolean,
    String,
}

impl Kind {
    fn space(self) -> Space {
        match self {
            Kind::Float64 => Space::Real,
            Kind::Int32 | Kind::Int64 => Space::Integer,
            Kind::Boolean => Space::Boolean,
            Kind::String => Space::String,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Kind::Float64 => "Float64",
            Kind::Int32 => "Int32",
            Kind::Int64 => "Int64 (Enumeration)",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
    fn accepts(self, ty: VarType) -> bool {
        match self {
            Kind::Int32 => ty == VarType::Integer,
            Kind::Int64 => matches!(ty, VarType::Enumeration(_)),
            _ => true,
        }
    }
}

/// Where an FMI 3.0 value reference points.
#[derive(Clone, Copy)]
enum Target {
    Time,
    /// The slot in the kind's space, and the FMI 2.0 value reference.
    Slot(usize, u32),
    /// An FMI 3.0 array (Float64 only): its slot in `Values::arrays`.
    Array(usize),
}

/// The FMI 3.0 value references of a call, checked against `kind`; the first bad one is
/// logged (`time` is read-only: `settable`).
fn targets<M: Model>(
    inst: &Instance<M>,
    func: &str,
    kind: Kind,
    vrs: &[u32],
    settable: bool,
) -> Option<Vec<Target>> {
    let idx = inst.s.values.index();
    let mut out = Vec::with_capacity(vrs.len());
    for &vr in vrs {
        if vr == TIME_VR && kind == Kind::Float64 {
            if settable {
                inst.log.error(&format!(
                    "{func}: variable `time` (value reference {TIME_VR}) is the independent variable and cannot be set"
                ));
                return None;
            }
            out.push(Target::Time);
            continue;
        }
        let in_space = from_vr3(vr).filter(|(space, _)| *space == kind.space());
        let slot = in_space
            .and_then(|(space, vr2)| idx.slot(space, vr2).map(|s| (s, vr2)))
            .filter(|(s, _)| kind.accepts(idx.var_at(kind.space(), *s).ty));
        let array = in_space
            .filter(|_| kind == Kind::Float64)
            .and_then(|(_, vr2)| idx.array_slot(vr2));
        match (slot, array) {
            (Some((s, vr2)), _) => out.push(Target::Slot(s, vr2)),
            (None, Some(a)) => out.push(Target::Array(a)),
            (None, None) => {
                inst.log.error(&format!(
                    "{func}: value reference {vr} is not a {} variable of this FMU",
                    kind.name()
                ));
                return None;
            }
        }
    }
    Some(out)
}

/// FMI 3.0's `nValues` for a type without arrays (all but Float64): `nValueReferences`.
fn scalar_count<M: Model>(inst: &Instance<M>, func: &str, nvr: usize, nvalues: usize) -> bool {
    if nvr != nvalues {
        inst.log.error(&format!(
            "{func}: nValues = {nvalues} differs from nValueReferences = {nvr} (every variable of this type is a scalar)"
        ));
    }
    nvr == nvalues
}

/// FMI 3.0's `nValues` of a Float64 call: one per scalar, an array's current length; a
/// mismatch is logged naming the arrays of the call and their lengths.
fn float64_count<M: Model>(inst: &Instance<M>, func: &str, ts: &[Target], nvalues: usize) -> bool {
    let len = |t: &Target| match t {
        Target::Array(a) => inst.s.values.arrays[*a].len(),
        _ => 1,
    };
    let n: usize = ts.iter().map(len).sum();
    if n != nvalues {
        let idx = inst.s.values.index();
        let arrays: Vec<String> = ts
            .iter()
            .filter_map(|t| match t {
                Target::Array(a) => Some(format!(
                    "array `{}` has {} elements now",
                    idx.arrays[*a].0.name,
                    len(t)
                )),
                _ => None,
            })
            .collect();
        let detail = if arrays.is_empty() {
            "every variable named is a scalar".to_string()
        } else {
            arrays.join(", ")
        };
        inst.log.error(&format!(
            "{func}: nValues = {nvalues} differs from the {n} values of the {} value reference(s) ({detail})",
            ts.len()
        ));
    }
    n == nvalues
}

/// fmi3GetFloat64: scalars, `time` and arrays (each its current length) in call order.
unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (out, nvalues): (*mut fmi3Float64, usize),
) -> fmi3Status {
    const F: &str = "fmi3GetFloat64";
    with::<M>(c, F, |inst| {
        let st = inst.begin_get(F);
        if st > Status::Warning {
            return st;
        }
        let Some(vrs) = slice(vr, nvr) else {
            return null_arg(inst, F, "valueReferences");
        };
        let Some(ts) = targets(inst, F, Kind::Float64, vrs, false) else {
            return Status::Error;
        };
        if !float64_count(inst, F, &ts, nvalues) {
            return Status::Error;
        }
        let Some(out) = slice_mut(out, nvalues) else {
            return null_arg(inst, F, "values");
        };
        let mut k = 0;
        for t in ts {
            match t {
                Target::Time => out[k] = inst.s.time,
                Target::Slot(s, _) => out[k] = inst.s.values.reals[s],
                Target::Array(a) => {
                    let x = &inst.s.values.arrays[a];
                    out[k..k + x.len()].copy_from_slice(x);
                    k += x.len();
                    continue;
                }
            }
            k += 1;
        }
        st
    })
}

/// fmi3SetFloat64: scalars through the instance's Real setter (its fast path when the call
/// names no array), arrays with them in one all-or-nothing call.
unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (v, nvalues): (*const fmi3Float64, usize),
) -> fmi3Status {
    const F: &str = "fmi3SetFloat64";
    with::<M>(c, F, |inst| {
        let Some(vrs) = slice(vr, nvr) else {
            return null_arg(inst, F, "valueReferences");
        };
        let Some(ts) = targets(inst, F, Kind::Float64, vrs, true) else {
            return Status::Error;
        };
        if !float64_count(inst, F, &ts, nvalues) {
            return Status::Error;
        }
        let Some(vals) = slice(v, nvalues) else {
            return null_arg(inst, F, "values");
        };
        let (mut vr2, mut xs, mut arrays) = (Vec::with_capacity(nvr), Vec::new(), Vec::new());
        let mut k = 0;
        for t in ts {
            match t {
                Target::Slot(_, r) => {
                    vr2.push(r);
                    xs.push(vals[k]);
                    k += 1;
                }
                Target::Array(a) => {
                    let n = inst.s.values.arrays[a].len();
                    arrays.push((a, &vals[k..k + n]));
                    k += n;
                }
                Target::Time => return Status::Error,
            }
        }
        if arrays.is_empty() {
            inst.set_reals(F, &vr2, vals)
        } else {
            inst.set_reals_and_arrays(F, (&vr2, &xs), &arrays)
        }
    })
}

/// The structural-parameter slots of FMI 3.0 value references; the first unknown is logged.
fn structural_targets<M: Model>(inst: &Instance<M>, func: &str, vrs: &[u32]) -> Option<Vec<usize>> {
    let idx = inst.s.values.index();
    vrs.iter()
        .map(|&vr| {
            let s = structural_from_vr3(vr).and_then(|r| idx.structural_slot(r));
            if s.is_none() {
                inst.log.error(&format!(
                    "{func}: value reference {vr} is not a UInt64 (structural parameter) variable of this FMU"
                ));
            }
            s
        })
        .collect()
}

/// A get call of `kind`: state check, arguments, then `read` for each variable.
unsafe fn get<M: Model, T>(
    c: fmi3Instance,
    func: &'static str,
    kind: Kind,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (out, nvalues): (*mut T, usize),
    read: impl Fn(&Instance<M>, Target) -> T,
) -> fmi3Status {
    with::<M>(c, func, |inst| {
        let st = inst.begin_get(func);
        if st > Status::Warning {
            return st;
        }
        if !scalar_count(inst, func, nvr, nvalues) {
            return Status::Error;
        }
        let Some(vrs) = slice(vr, nvr) else {
            return null_arg(inst, func, "valueReferences");
        };
        let Some(out) = slice_mut(out, nvr) else {
            return null_arg(inst, func, "values");
        };
        let Some(ts) = targets(inst, func, kind, vrs, false) else {
            return Status::Error;
        };
        for (o, t) in out.iter_mut().zip(ts) {
            *o = read(inst, t);
        }
        st
    })
}

/// A set call of `kind`: the FMI 2.0 value references and the converted values go to the
/// instance's setter of that space (state, causality, bounds, NaN checks).
unsafe fn set<M: Model, T: Copy, U>(
    c: fmi3Instance,
    func: &'static str,
    kind: Kind,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (vals, nvalues): (*const T, usize),
    convert: impl Fn(&Instance<M>, T) -> Result<U, String>,
    apply: impl FnOnce(&mut Instance<M>, &[u32], &[U]) -> Status,
) -> fmi3Status {
    with::<M>(c, func, |inst| {
        if !scalar_count(inst, func, nvr, nvalues) {
            return Status::Error;
        }
        let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(vals, nvr)) else {
            return null_arg(inst, func, "valueReferences/values");
        };
        let Some(ts) = targets(inst, func, kind, vrs, true) else {
            return Status::Error;
        };
        let mut vr2 = Vec::with_capacity(nvr);
        let mut out = Vec::with_capacity(nvr);
        for (t, &x) in ts.into_iter().zip(vals) {
            let Target::Slot(_, r) = t else {
                return Status::Error;
            };
            match convert(inst, x) {
                Ok(u) => out.push(u),
                Err(why) => {
                    inst.log.error(&format!("{func}: {why}"));
                    return Status::Error;
                }
            }
            vr2.push(r);
        }
        apply(inst, &vr2, &out)
    })
}

fn slot_of(t: Target) -> usize {
    match t {
        Target::Slot(s, _) => s,
        Target::Time | Target::Array(_) => 0,
    }
}

fn not_supported<M: Model>(inst: &Instance<M>, func: &str, why: &str) -> Status {
    let _ = inst.allowed(func, crate::instance::ANY_BUT_FATAL);
    inst.log
        .error(&format!("{func}: not supported by this FMU ({why})"));
    Status::Error
}

fn bool3(b: bool) -> fmi3Boolean {
    if b {
        FMI3_TRUE
    } else {
        FMI3_FALSE
    }
}

/// fmi3InstantiateCoSimulation's checks; the instance or the logged reason it is NULL.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate_cs<M: Model, L: Linkage>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    let r = boundary(|| {
        let name = cstr(instance_name);
        let log = Logger::new(
            Callback::fmi3(log_message),
            env,
            name.as_deref().unwrap_or("?"),
            logging_on != FMI3_FALSE,
        );
        if name.as_deref().is_none_or(str::is_empty) {
            log.error(&format!("{F}: instanceName is NULL or empty"));
            return std::ptr::null_mut();
        }
        if event_mode_used != FMI3_FALSE {
            log.error(&format!(
                "{F}: eventModeUsed = true, but {} has no Event Mode (hasEventMode=\"false\")",
                M::TABLE.model_identifier
            ));
            return std::ptr::null_mut();
        }
        let expected = match L::with_checked3(|cell| checked_token::<M>(cell).clone()) {
            Ok(t) => t,
            Err(e) => {
                log.error(&format!("{F}: invalid variable table: {e}"));
                return std::ptr::null_mut();
            }
        };
        match cstr(token) {
            Some(t) if t == expected => {}
            Some(t) => {
                log.error(&format!(
                    "{F}: instantiationToken mismatch: the host passed {t}, but this binary of {} has {expected}; the modelDescription.xml does not belong to this binary",
                    M::TABLE.model_identifier
                ));
                return std::ptr::null_mut();
            }
            None => {
                log.error(&format!("{F}: instantiationToken is NULL"));
                return std::ptr::null_mut();
            }
        }
        // FMI 3.0 passes a path (with a trailing separator), not a URI; NULL = no resources.
        let res = cstr(resource_path)
            .filter(|p| !p.is_empty())
            .map(PathBuf::from);
        let inst: Box<Instance<M>> = Box::new(Instance::new(log, expected, res, Version::Fmi3));
        Box::into_raw(Box::new(Handle {
            magic: HANDLE_MAGIC,
            instance: Box::into_raw(inst),
        })) as fmi3Instance
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// An interface this FMU does not implement (Model Exchange, Scheduled Execution): NULL,
/// and the reason through the host's logger.
unsafe fn refuse_interface<M: Model>(
    func: &str,
    instance_name: fmi3String,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    interface: &str,
) -> fmi3Instance {
    let _ = boundary(|| {
        let name = cstr(instance_name).unwrap_or_else(|| "?".into());
        Logger::new(Callback::fmi3(log_message), env, &name, false).error(&format!(
            "{func}: {} is a Co-Simulation FMU only; it has no {interface} interface",
            M::TABLE.model_identifier
        ));
    });
    std::ptr::null_mut()
}

/// A getter or setter of a type this FMU has no variable of: only an empty call succeeds.
macro_rules! no_such_type {
    ($fname:ident, $t:ty, $ptr:ty, $tyname:literal) => {
        unsafe extern "C" fn $fname(
            c: fmi3Instance,
            _vr: *const fmi3ValueReference,
            nvr: usize,
            _v: $ptr,
            _nvalues: usize,
        ) -> fmi3Status {
            with::<M>(c, stringify!($fname), |inst| {
                if !inst.allowed(stringify!($fname), crate::instance::ANY_BUT_FATAL) {
                    return Status::Error;
                }
                if nvr == 0 {
                    return Status::Ok;
                }
                inst.log.error(&format!(concat!(
                    stringify!($fname),
                    ": this FMU has no ",
                    $tyname,
                    " variables"
                )));
                Status::Error
            })
        }
    };
}

/// A function this FMU does not provide: fmi3Error with the reason logged.
macro_rules! unsupported3 {
    ($fname:ident($($arg:ident: $ty:ty),*), $why:literal) => {
        unsafe extern "C" fn $fname(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            $(let _ = $arg;)*
            with::<M>(c, stringify!($fname), |inst| not_supported(inst, stringify!($fname), $why))
        }
    };
}

impl<M: Model, L: Linkage> Fmi3Api for Kit<M, L> {
    unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
        c"3.0".as_ptr()
    }

    unsafe extern "C" fn fmi3SetDebugLogging(
        c: fmi3Instance,
        on: fmi3Boolean,
        n: usize,
        cats: *const fmi3String,
    ) -> fmi3Status {
        set_debug_logging::<M>(c, "fmi3SetDebugLogging", on != FMI3_FALSE, n, cats)
    }

    unsafe extern "C" fn fmi3InstantiateModelExchange(
        instance_name: fmi3String,
        _token: fmi3String,
        _resource_path: fmi3String,
        _visible: fmi3Boolean,
        _logging_on: fmi3Boolean,
        env: fmi3InstanceEnvironment,
        log_message: fmi3LogMessageCallback,
    ) -> fmi3Instance {
        refuse_interface::<M>(
            "fmi3InstantiateModelExchange",
            instance_name,
            env,
            log_message,
            "Model Exchange",
        )
    }

    unsafe extern "C" fn fmi3InstantiateCoSimulation(
        instance_name: fmi3String,
        token: fmi3String,
        resource_path: fmi3String,
        _visible: fmi3Boolean,
        logging_on: fmi3Boolean,
        event_mode_used: fmi3Boolean,
        _early_return_allowed: fmi3Boolean,
        _required_intermediate_variables: *const fmi3ValueReference,
        _n_required_intermediate_variables: usize,
        env: fmi3InstanceEnvironment,
        log_message: fmi3LogMessageCallback,
        _intermediate_update: fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance {
        if L::PANIC_HOOK {
            install_panic_hook();
        }
        instantiate_cs::<M, L>(
            instance_name,
            token,
            resource_path,
            logging_on,
            event_mode_used,
            env,
            log_message,
        )
    }

    unsafe extern "C" fn fmi3InstantiateScheduledExecution(
        instance_name: fmi3String,
        _token: fmi3String,
        _resource_path: fmi3String,
        _visible: fmi3Boolean,
        _logging_on: fmi3Boolean,
        env: fmi3InstanceEnvironment,
        log_message: fmi3LogMessageCallback,
        _clock_update: fmi3ClockUpdateCallback,
        _lock: fmi3LockPreemptionCallback,
        _unlock: fmi3UnlockPreemptionCallback,
    ) -> fmi3Instance {
        refuse_interface::<M>(
            "fmi3InstantiateScheduledExecution",
            instance_name,
            env,
            log_message,
            "Scheduled Execution",
        )
    }

    unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
        free_instance::<M>(c, "fmi3FreeInstance")
    }

    unsafe extern "C" fn fmi3EnterInitializationMode(
        c: fmi3Instance,
        _tolerance_defined: fmi3Boolean,
        _tolerance: fmi3Float64,
        start: fmi3Float64,
        stop_defined: fmi3Boolean,
        stop: fmi3Float64,
    ) -> fmi3Status {
        with::<M>(c, "fmi3EnterInitializationMode", |inst| {
            // FMI 3.0 folds fmi2SetupExperiment into this call; both checks, one state change.
            let st = inst.setup_experiment(start, (stop_defined != FMI3_FALSE).then_some(stop));
            if st != Status::Ok {
                return st;
            }
            inst.enter_initialization_mode()
        })
    }

    unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
        with::<M>(c, "fmi3ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }

    unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
        with::<M>(c, "fmi3EnterEventMode", |i| {
            // hasEventMode = false: no state of this FMU allows it.
            let _ = i.allowed("fmi3EnterEventMode", NONE);
            Status::Error
        })
    }

    unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
        with::<M>(c, "fmi3Terminate", |i| i.terminate())
    }

    unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
        with::<M>(c, "fmi3Reset", |i| i.reset())
    }

    no_such_type!(fmi3GetFloat32, fmi3Float32, *mut fmi3Float32, "Float32");

    unsafe extern "C" fn fmi3GetFloat64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3Float64,
        nvalues: usize,
    ) -> fmi3Status {
        get_float64::<M>(c, (vr, nvr), (out, nvalues))
    }

    no_such_type!(fmi3GetInt8, fmi3Int8, *mut fmi3Int8, "Int8");
    no_such_type!(fmi3GetUInt8, fmi3UInt8, *mut fmi3UInt8, "UInt8");
    no_such_type!(fmi3GetInt16, fmi3Int16, *mut fmi3Int16, "Int16");
    no_such_type!(fmi3GetUInt16, fmi3UInt16, *mut fmi3UInt16, "UInt16");

    unsafe extern "C" fn fmi3GetInt32(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3Int32,
        nvalues: usize,
    ) -> fmi3Status {
        get::<M, i32>(
            c,
            "fmi3GetInt32",
            Kind::Int32,
            (vr, nvr),
            (out, nvalues),
            |i, t| i.s.values.integers[slot_of(t)],
        )
    }

    no_such_type!(fmi3GetUInt32, fmi3UInt32, *mut fmi3UInt32, "UInt32");

    unsafe extern "C" fn fmi3GetInt64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3Int64,
        nvalues: usize,
    ) -> fmi3Status {
        get::<M, i64>(
            c,
            "fmi3GetInt64",
            Kind::Int64,
            (vr, nvr),
            (out, nvalues),
            |i, t| i64::from(i.s.values.integers[slot_of(t)]),
        )
    }

    unsafe extern "C" fn fmi3GetUInt64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3UInt64,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3GetUInt64";
        with::<M>(c, F, |inst| {
            // A structural parameter is a stored value: readable in every state.
            if !inst.allowed(F, ANY_BUT_FATAL) || !scalar_count(inst, F, nvr, nvalues) {
                return Status::Error;
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(out, nvr)) else {
                return null_arg(inst, F, "valueReferences/values");
            };
            let Some(slots) = structural_targets(inst, F, vrs) else {
                return Status::Error;
            };
            for (o, k) in out.iter_mut().zip(slots) {
                *o = inst.s.values.structurals[k];
            }
            Status::Ok
        })
    }

    unsafe extern "C" fn fmi3GetBoolean(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3Boolean,
        nvalues: usize,
    ) -> fmi3Status {
        get::<M, u8>(
            c,
            "fmi3GetBoolean",
            Kind::Boolean,
            (vr, nvr),
            (out, nvalues),
            |i, t| bool3(i.s.values.booleans[slot_of(t)]),
        )
    }

    unsafe extern "C" fn fmi3GetString(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        out: *mut fmi3String,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3GetString";
        with::<M>(c, F, |inst| {
            let st = inst.begin_get(F);
            if st > Status::Warning {
                return st;
            }
            if !scalar_count(inst, F, nvr, nvalues) {
                return Status::Error;
            }
            let Some(vrs) = slice(vr, nvr) else {
                return null_arg(inst, F, "valueReferences");
            };
            let Some(out) = slice_mut(out, nvr) else {
                return null_arg(inst, F, "values");
            };
            let Some(ts) = targets(inst, F, Kind::String, vrs, false) else {
                return Status::Error;
            };
            // Kept alive until the next call, as FMI 3.0 asks.
            inst.string_out = ts
                .into_iter()
                .map(|t| {
                    let s = &inst.s.values.strings[slot_of(t)];
                    CString::new(s.replace('\0', "")).unwrap_or_default()
                })
                .collect();
            for (o, s) in out.iter_mut().zip(&inst.string_out) {
                *o = s.as_ptr();
            }
            st
        })
    }

    unsafe extern "C" fn fmi3GetBinary(
        c: fmi3Instance,
        _vr: *const fmi3ValueReference,
        nvr: usize,
        _sizes: *mut usize,
        _v: *mut fmi3Binary,
        _nvalues: usize,
    ) -> fmi3Status {
        let _ = nvr;
        with::<M>(c, "fmi3GetBinary", |i| {
            not_supported(i, "fmi3GetBinary", "it has no Binary variables")
        })
    }

    unsafe extern "C" fn fmi3GetClock(
        c: fmi3Instance,
        _vr: *const fmi3ValueReference,
        _nvr: usize,
        _v: *mut fmi3Clock,
    ) -> fmi3Status {
        with::<M>(c, "fmi3GetClock", |i| {
            not_supported(i, "fmi3GetClock", "it has no Clocks")
        })
    }

    no_such_type!(fmi3SetFloat32, fmi3Float32, *const fmi3Float32, "Float32");

    unsafe extern "C" fn fmi3SetFloat64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3Float64,
        nvalues: usize,
    ) -> fmi3Status {
        set_float64::<M>(c, (vr, nvr), (v, nvalues))
    }

    no_such_type!(fmi3SetInt8, fmi3Int8, *const fmi3Int8, "Int8");
    no_such_type!(fmi3SetUInt8, fmi3UInt8, *const fmi3UInt8, "UInt8");
    no_such_type!(fmi3SetInt16, fmi3Int16, *const fmi3Int16, "Int16");
    no_such_type!(fmi3SetUInt16, fmi3UInt16, *const fmi3UInt16, "UInt16");

    unsafe extern "C" fn fmi3SetInt32(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3Int32,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3SetInt32";
        set::<M, i32, i32>(
            c,
            F,
            Kind::Int32,
            (vr, nvr),
            (v, nvalues),
            |_, x| Ok(x),
            |i, vrs, xs| i.set_integers(F, vrs, xs),
        )
    }

    no_such_type!(fmi3SetUInt32, fmi3UInt32, *const fmi3UInt32, "UInt32");

    unsafe extern "C" fn fmi3SetInt64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3Int64,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3SetInt64";
        set::<M, i64, i32>(
            c,
            F,
            Kind::Int64,
            (vr, nvr),
            (v, nvalues),
            |_, x| {
                i32::try_from(x)
                    .map_err(|_| format!("{x} is not an item of the variable's enumeration"))
            },
            |i, vrs, xs| i.set_integers(F, vrs, xs),
        )
    }

    unsafe extern "C" fn fmi3SetUInt64(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3UInt64,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3SetUInt64";
        with::<M>(c, F, |inst| {
            if !scalar_count(inst, F, nvr, nvalues) {
                return Status::Error;
            }
            let (Some(vrs), Some(vals)) = (slice(vr, nvr), slice(v, nvr)) else {
                return null_arg(inst, F, "valueReferences/values");
            };
            let Some(slots) = structural_targets(inst, F, vrs) else {
                return Status::Error;
            };
            inst.set_structurals(F, &slots, vals)
        })
    }

    unsafe extern "C" fn fmi3SetBoolean(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3Boolean,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3SetBoolean";
        set::<M, u8, i32>(
            c,
            F,
            Kind::Boolean,
            (vr, nvr),
            (v, nvalues),
            |_, x| Ok(i32::from(x != FMI3_FALSE)),
            |i, vrs, xs| i.set_booleans(F, vrs, xs),
        )
    }

    unsafe extern "C" fn fmi3SetString(
        c: fmi3Instance,
        vr: *const fmi3ValueReference,
        nvr: usize,
        v: *const fmi3String,
        nvalues: usize,
    ) -> fmi3Status {
        const F: &str = "fmi3SetString";
        set::<M, fmi3String, fmi3String>(
            c,
            F,
            Kind::String,
            (vr, nvr),
            (v, nvalues),
            |_, p| Ok(p),
            |i, vrs, ps| match c_strings(i, F, vrs, ps) {
                Ok(strs) => i.set_strings(F, vrs, &strs),
                Err(st) => st,
            },
        )
    }

    unsafe extern "C" fn fmi3SetBinary(
        c: fmi3Instance,
        _vr: *const fmi3ValueReference,
        _nvr: usize,
        _sizes: *const usize,
        _v: *const fmi3Binary,
        _nvalues: usize,
    ) -> fmi3Status {
        with::<M>(c, "fmi3SetBinary", |i| {
            not_supported(i, "fmi3SetBinary", "it has no Binary variables")
        })
    }

    unsafe extern "C" fn fmi3SetClock(
        c: fmi3Instance,
        _vr: *const fmi3ValueReference,
        _nvr: usize,
        _v: *const fmi3Clock,
    ) -> fmi3Status {
        with::<M>(c, "fmi3SetClock", |i| {
            not_supported(i, "fmi3SetClock", "it has no Clocks")
        })
    }

    unsupported3!(
        fmi3GetNumberOfVariableDependencies(_vr: fmi3ValueReference, _n: *mut usize),
        "the dependencies are in modelDescription.xml's ModelStructure"
    );

    unsupported3!(
        fmi3GetVariableDependencies(
            _dependent: fmi3ValueReference,
            _ei: *mut usize,
            _independents: *mut fmi3ValueReference,
            _eii: *mut usize,
            _kinds: *mut fmi3DependencyKind,
            _n: usize
        ),
        "the dependencies are in modelDescription.xml's ModelStructure"
    );

    unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
        get_fmu_state::<M>("fmi3GetFMUState", c, s)
    }

    unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
        set_fmu_state::<M>("fmi3SetFMUState", c, s)
    }

    unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
        free_fmu_state::<M>("fmi3FreeFMUState", c, s)
    }

    unsafe extern "C" fn fmi3SerializedFMUStateSize(
        c: fmi3Instance,
        s: fmi3FMUState,
        size: *mut usize,
    ) -> fmi3Status {
        serialized_size::<M>("fmi3SerializedFMUStateSize", c, s, size)
    }

    unsafe extern "C" fn fmi3SerializeFMUState(
        c: fmi3Instance,
        s: fmi3FMUState,
        buf: *mut fmi3Byte,
        size: usize,
    ) -> fmi3Status {
        serialize_state::<M>("fmi3SerializeFMUState", c, s, buf as *mut c_char, size)
    }

    unsafe extern "C" fn fmi3DeserializeFMUState(
        c: fmi3Instance,
        buf: *const fmi3Byte,
        size: usize,
        s: *mut fmi3FMUState,
    ) -> fmi3Status {
        deserialize_state::<M>("fmi3DeserializeFMUState", c, buf as *const c_char, size, s)
    }

    unsupported3!(
        fmi3GetDirectionalDerivative(
            _u: *const fmi3ValueReference,
            _nu: usize,
            _k: *const fmi3ValueReference,
            _nk: usize,
            _seed: *const fmi3Float64,
            _ns: usize,
            _sens: *mut fmi3Float64,
            _nsens: usize
        ),
        "providesDirectionalDerivatives is false in modelDescription.xml"
    );

    unsupported3!(
        fmi3GetAdjointDerivative(
            _u: *const fmi3ValueReference,
            _nu: usize,
            _k: *const fmi3ValueReference,
            _nk: usize,
            _seed: *const fmi3Float64,
            _ns: usize,
            _sens: *mut fmi3Float64,
            _nsens: usize
        ),
        "providesAdjointDerivatives is false in modelDescription.xml"
    );

    unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
        const F: &str = "fmi3EnterConfigurationMode";
        with::<M>(c, F, |inst| {
            if !M::TABLE.has_arrays() {
                return not_supported(inst, F, "it has no structural parameters");
            }
            inst.enter_configuration_mode(F)
        })
    }

    unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
        const F: &str = "fmi3ExitConfigurationMode";
        with::<M>(c, F, |inst| {
            if !M::TABLE.has_arrays() {
                return not_supported(inst, F, "it has no structural parameters");
            }
            inst.exit_configuration_mode(F)
        })
    }

    unsupported3!(
        fmi3GetIntervalDecimal(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _i: *mut fmi3Float64,
            _q: *mut fmi3IntervalQualifier
        ),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3GetIntervalFraction(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _counters: *mut fmi3UInt64,
            _r: *mut fmi3UInt64,
            _q: *mut fmi3IntervalQualifier
        ),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3GetShiftDecimal(_vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3GetShiftFraction(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _counters: *mut fmi3UInt64,
            _r: *mut fmi3UInt64
        ),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3SetIntervalDecimal(_vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3SetIntervalFraction(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _counters: *const fmi3UInt64,
            _r: *const fmi3UInt64
        ),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3SetShiftDecimal(_vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64),
        "it has no Clocks"
    );
    unsupported3!(
        fmi3SetShiftFraction(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _counters: *const fmi3UInt64,
            _r: *const fmi3UInt64
        ),
        "it has no Clocks"
    );

    unsupported3!(fmi3EvaluateDiscreteStates(), "it has no Event Mode");
    unsupported3!(
        fmi3UpdateDiscreteStates(
            _a: *mut fmi3Boolean,
            _b: *mut fmi3Boolean,
            _cs: *mut fmi3Boolean,
            _d: *mut fmi3Boolean,
            _e: *mut fmi3Boolean,
            _t: *mut fmi3Float64
        ),
        "it has no Event Mode"
    );

    unsupported3!(
        fmi3EnterContinuousTimeMode(),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3CompletedIntegratorStep(_no: fmi3Boolean, _e: *mut fmi3Boolean, _t: *mut fmi3Boolean),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(fmi3SetTime(_t: fmi3Float64), "it is not a Model Exchange FMU");
    unsupported3!(
        fmi3SetContinuousStates(_x: *const fmi3Float64, _n: usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetContinuousStateDerivatives(_x: *mut fmi3Float64, _n: usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetEventIndicators(_x: *mut fmi3Float64, _n: usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetContinuousStates(_x: *mut fmi3Float64, _n: usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetNominalsOfContinuousStates(_x: *mut fmi3Float64, _n: usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetNumberOfEventIndicators(_n: *mut usize),
        "it is not a Model Exchange FMU"
    );
    unsupported3!(
        fmi3GetNumberOfContinuousStates(_n: *mut usize),
        "it is not a Model Exchange FMU"
    );

    unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
        with::<M>(c, "fmi3EnterStepMode", |i| {
            // Only Event Mode leads to Step Mode; without Event Mode (hasEventMode = false)
            // fmi3ExitInitializationMode enters Step Mode itself.
            let _ = i.allowed("fmi3EnterStepMode", NONE);
            Status::Error
        })
    }

    unsupported3!(
        fmi3GetOutputDerivatives(
            _vr: *const fmi3ValueReference,
            _n: usize,
            _o: *const fmi3Int32,
            _v: *mut fmi3Float64,
            _nv: usize
        ),
        "maxOutputDerivativeOrder is 0 in modelDescription.xml"
    );

    unsafe extern "C" fn fmi3DoStep(
        c: fmi3Instance,
        t: fmi3Float64,
        h: fmi3Float64,
        _no_prior: fmi3Boolean,
        event_handling_needed: *mut fmi3Boolean,
        terminate_simulation: *mut fmi3Boolean,
        early_return: *mut fmi3Boolean,
        last_successful_time: *mut fmi3Float64,
    ) -> fmi3Status {
        const F: &str = "fmi3DoStep";
        with::<M>(c, F, |inst| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return null_arg(
                    inst,
                    F,
                    "eventHandlingNeeded/terminateSimulation/earlyReturn/lastSuccessfulTime",
                );
            }
            let st = inst.do_step(t, h);
            *event_handling_needed = FMI3_FALSE;
            *early_return = FMI3_FALSE;
            // The model's end (StepOutcome::Terminate, the `terminate` fault) is FMI 2.0's
            // fmi2Terminated status; the time is t + h after a taken step, t otherwise.
            *terminate_simulation = bool3(inst.s.terminated);
            *last_successful_time = inst.s.time;
            st
        })
    }

    unsupported3!(
        fmi3ActivateModelPartition(_clock: fmi3ValueReference, _t: fmi3Float64),
        "it is not a Scheduled Execution FMU"
    );
}
