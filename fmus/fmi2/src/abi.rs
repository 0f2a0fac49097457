//! The FMI 2.0 Co-Simulation C ABI, declared once: the C types of fmi2TypesPlatform.h
//! ("default" platform) and fmi2FunctionTypes.h, and
//! [`fmi2_cs_functions!`](crate::fmi2_cs_functions!), the one list of the Co-Simulation
//! functions (name, arguments, return type).
//!
//! Everything that has to agree with that list is generated from it: the trait [`Fmi2Api`]
//! the export kit implements, the kit's exported `#[no_mangle]` symbols, the function-pointer
//! types in [`fn_type`], and the host-side tables [`Fmi2Functions`] / [`Fmi2Symbols`] that the
//! test host and the master's FMU importer fill by symbol name.
//!
//! Statuses cross the boundary as C `int`s ([`fmi2Status`]), never as a Rust enum: a foreign
//! FMU may return any integer. [`Status`] is the typed view.
#![allow(non_camel_case_types, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::fmt;

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;
/// fmi2Status as it crosses the C boundary (see [`Status`]).
pub type fmi2Status = c_int;
/// fmi2Type (a C enum): [`FMI2_MODEL_EXCHANGE`] or [`FMI2_CO_SIMULATION`].
pub type fmi2Type = c_int;
/// fmi2StatusKind (a C enum): `FMI2_DO_STEP_STATUS` .. `FMI2_TERMINATED`.
pub type fmi2StatusKind = c_int;

pub const FMI2_TRUE: fmi2Boolean = 1;
pub const FMI2_FALSE: fmi2Boolean = 0;

pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

/// fmi2CallbackLogger: the message is a printf format followed by its arguments.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// fmi2CallbackFunctions. `Option<fn>` has the layout of a nullable C function pointer.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocate_memory: Option<fmi2CallbackAllocateMemory>,
    pub free_memory: Option<fmi2CallbackFreeMemory>,
    pub step_finished: Option<fmi2StepFinished>,
    pub component_environment: fmi2ComponentEnvironment,
}

/// fmi2Status, ordered from best to worst so statuses can be escalated with `max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The C enumerator's name (`fmi2OK`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }

    /// The status a C `int` stands for; `None` for a value FMI 2.0 does not define.
    pub fn from_raw(s: fmi2Status) -> Option<Status> {
        Some(match s {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The one list of the FMI 2.0 Co-Simulation functions (the common functions and the
/// Co-Simulation ones, fmi2FunctionTypes.h), in the header's order.
///
/// Call it with a macro to expand on the list: `fmi2_cs_functions! { [my_macro] extra tokens }`
/// expands to `my_macro! { [extra tokens] fn name(arg: Type, ...) -> Ret; ... }`. The
/// callback may be a path (`$crate::...`); void functions return `()`.
#[macro_export]
macro_rules! fmi2_cs_functions {
    ([$($callback:tt)+] $($extra:tt)*) => {
        $($callback)+! {
            [$($extra)*]
            fn fmi2GetTypesPlatform() -> $crate::abi::fmi2String;
            fn fmi2GetVersion() -> $crate::abi::fmi2String;
            fn fmi2SetDebugLogging(
                c: $crate::abi::fmi2Component,
                logging_on: $crate::abi::fmi2Boolean,
                n_categories: usize,
                categories: *const $crate::abi::fmi2String
            ) -> $crate::abi::fmi2Status;
            fn fmi2Instantiate(
                instance_name: $crate::abi::fmi2String,
                fmu_type: $crate::abi::fmi2Type,
                fmu_guid: $crate::abi::fmi2String,
                fmu_resource_location: $crate::abi::fmi2String,
                functions: *const $crate::abi::fmi2CallbackFunctions,
                visible: $crate::abi::fmi2Boolean,
                logging_on: $crate::abi::fmi2Boolean
            ) -> $crate::abi::fmi2Component;
            fn fmi2FreeInstance(c: $crate::abi::fmi2Component) -> ();
            fn fmi2SetupExperiment(
                c: $crate::abi::fmi2Component,
                tolerance_defined: $crate::abi::fmi2Boolean,
                tolerance: $crate::abi::fmi2Real,
                start_time: $crate::abi::fmi2Real,
                stop_time_defined: $crate::abi::fmi2Boolean,
                stop_time: $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2EnterInitializationMode(c: $crate::abi::fmi2Component) -> $crate::abi::fmi2Status;
            fn fmi2ExitInitializationMode(c: $crate::abi::fmi2Component) -> $crate::abi::fmi2Status;
            fn fmi2Terminate(c: $crate::abi::fmi2Component) -> $crate::abi::fmi2Status;
            fn fmi2Reset(c: $crate::abi::fmi2Component) -> $crate::abi::fmi2Status;
            fn fmi2GetReal(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetInteger(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::abi::fmi2Integer
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetBoolean(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::abi::fmi2Boolean
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetString(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::abi::fmi2String
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetReal(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetInteger(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::abi::fmi2Integer
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetBoolean(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::abi::fmi2Boolean
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetString(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::abi::fmi2String
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetFMUstate(
                c: $crate::abi::fmi2Component,
                state: *mut $crate::abi::fmi2FMUstate
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetFMUstate(
                c: $crate::abi::fmi2Component,
                state: $crate::abi::fmi2FMUstate
            ) -> $crate::abi::fmi2Status;
            fn fmi2FreeFMUstate(
                c: $crate::abi::fmi2Component,
                state: *mut $crate::abi::fmi2FMUstate
            ) -> $crate::abi::fmi2Status;
            fn fmi2SerializedFMUstateSize(
                c: $crate::abi::fmi2Component,
                state: $crate::abi::fmi2FMUstate,
                size: *mut usize
            ) -> $crate::abi::fmi2Status;
            fn fmi2SerializeFMUstate(
                c: $crate::abi::fmi2Component,
                state: $crate::abi::fmi2FMUstate,
                serialized_state: *mut $crate::abi::fmi2Byte,
                size: usize
            ) -> $crate::abi::fmi2Status;
            fn fmi2DeSerializeFMUstate(
                c: $crate::abi::fmi2Component,
                serialized_state: *const $crate::abi::fmi2Byte,
                size: usize,
                state: *mut $crate::abi::fmi2FMUstate
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetDirectionalDerivative(
                c: $crate::abi::fmi2Component,
                v_unknown_ref: *const $crate::abi::fmi2ValueReference,
                n_unknown: usize,
                v_known_ref: *const $crate::abi::fmi2ValueReference,
                n_known: usize,
                dv_known: *const $crate::abi::fmi2Real,
                dv_unknown: *mut $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2SetRealInputDerivatives(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::abi::fmi2Integer,
                value: *const $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetRealOutputDerivatives(
                c: $crate::abi::fmi2Component,
                vr: *const $crate::abi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::abi::fmi2Integer,
                value: *mut $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2DoStep(
                c: $crate::abi::fmi2Component,
                current_communication_point: $crate::abi::fmi2Real,
                communication_step_size: $crate::abi::fmi2Real,
                no_set_fmu_state_prior_to_current_point: $crate::abi::fmi2Boolean
            ) -> $crate::abi::fmi2Status;
            fn fmi2CancelStep(c: $crate::abi::fmi2Component) -> $crate::abi::fmi2Status;
            fn fmi2GetStatus(
                c: $crate::abi::fmi2Component,
                kind: $crate::abi::fmi2StatusKind,
                value: *mut $crate::abi::fmi2Status
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetRealStatus(
                c: $crate::abi::fmi2Component,
                kind: $crate::abi::fmi2StatusKind,
                value: *mut $crate::abi::fmi2Real
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetIntegerStatus(
                c: $crate::abi::fmi2Component,
                kind: $crate::abi::fmi2StatusKind,
                value: *mut $crate::abi::fmi2Integer
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetBooleanStatus(
                c: $crate::abi::fmi2Component,
                kind: $crate::abi::fmi2StatusKind,
                value: *mut $crate::abi::fmi2Boolean
            ) -> $crate::abi::fmi2Status;
            fn fmi2GetStringStatus(
                c: $crate::abi::fmi2Component,
                kind: $crate::abi::fmi2StatusKind,
                value: *mut $crate::abi::fmi2String
            ) -> $crate::abi::fmi2Status;
        }
    };
}

/// Expands the list into the trait, the function-pointer types and the host tables.
macro_rules! declare_from_list {
    ([] $(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {
        /// The FMI 2.0 Co-Simulation functions of one FMU, as `extern "C"` associated
        /// functions: an implementation (the export kit's) is exported symbol by symbol by a
        /// generated forwarding layer, and `<K as Fmi2Api>::fmi2DoStep` is itself a C function
        /// pointer for hosts that link the FMU into their own process ([`Fmi2Functions::of`]).
        ///
        /// # Safety
        /// The C contract of FMI 2.0: a component is one this implementation returned and has
        /// not freed, array arguments have the stated lengths.
        #[allow(clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub trait Fmi2Api {
            $(unsafe extern "C" fn $name($($arg: $ty),*) -> $ret;)*
        }

        /// The C function-pointer type of each FMI 2.0 Co-Simulation function, named as the
        /// function (fmi2FunctionTypes.h calls them `fmi2...TYPE`).
        pub mod fn_type {
            #![allow(non_camel_case_types, non_snake_case)]
            $(pub type $name = unsafe extern "C" fn($($ty),*) -> $ret;)*
        }

        /// Every FMI 2.0 Co-Simulation function of one FMU binary.
        #[derive(Clone, Copy)]
        pub struct Fmi2Functions {
            $(pub $name: fn_type::$name,)*
        }

        /// The FMI 2.0 Co-Simulation functions one binary exports; `None` where the symbol
        /// is missing (hosts decide which they require).
        #[derive(Clone, Copy, Default)]
        pub struct Fmi2Symbols {
            $(pub $name: Option<fn_type::$name>,)*
        }

        impl Fmi2Functions {
            /// The functions of the implementation `K` linked into this process.
            pub fn of<K: Fmi2Api>() -> Fmi2Functions {
                Fmi2Functions { $($name: K::$name,)* }
            }
        }

        impl Fmi2Symbols {
            /// Every function's C name, in the list's order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// Looks up every function of the list by its C name in `lib`.
            ///
            /// # Safety
            /// `lib` is an FMI 2.0 binary: a symbol of an FMI function's name has that
            /// function's signature.
            #[cfg(feature = "host")]
            pub unsafe fn load(lib: &libloading::Library) -> Fmi2Symbols {
                Fmi2Symbols {
                    $($name: unsafe {
                        lib.get::<fn_type::$name>(concat!(stringify!($name), "\0").as_bytes())
                    }
                    .ok()
                    .map(|s| *s),)*
                }
            }

            /// Whether the function called `name` was found (false for a name not in the list).
            pub fn has(&self, name: &str) -> bool {
                match name {
                    $(stringify!($name) => self.$name.is_some(),)*
                    _ => false,
                }
            }

            /// All functions, or the name of the first one missing.
            pub fn complete(&self) -> Result<Fmi2Functions, &'static str> {
                Ok(Fmi2Functions {
                    $($name: self.$name.ok_or(stringify!($name))?,)*
                })
            }
        }
    };
}

fmi2_cs_functions! { [declare_from_list] }

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_round_trips_through_its_c_value() {
        for s in 0..6 {
            assert_eq!(Status::from_raw(s).map(|x| x as c_int), Some(s));
        }
        assert_eq!(Status::from_raw(6), None);
        assert_eq!(Status::from_raw(-1), None);
        assert!(Status::Warning < Status::Error);
    }

    #[test]
    fn the_list_has_every_cs_function_once() {
        let mut names = Fmi2Symbols::NAMES.to_vec();
        assert_eq!(names.len(), 34);
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 34);
        let none = Fmi2Symbols::default();
        assert_eq!(none.complete().err(), Some("fmi2GetTypesPlatform"));
        assert!(!none.has("fmi2DoStep"));
    }
}
