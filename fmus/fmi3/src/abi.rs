//! The FMI 3.0 C ABI, declared once: the C types of fmi3PlatformTypes.h and
//! fmi3FunctionTypes.h, and [`fmi3_functions!`](crate::fmi3_functions!), the one list of the
//! functions of fmi3Functions.h (name, arguments, return type), in the header's order.
//!
//! Everything that has to agree with that list is generated from it: the trait [`Fmi3Api`]
//! the export kit implements, the kit's exported `#[no_mangle]` symbols, the function-pointer
//! types in [`fn_type`], and the host-side tables [`Fmi3Functions`] / [`Fmi3Symbols`].
//!
//! `fmi3Boolean` is C `bool`; it crosses the boundary as a `u8` ([`fmi3Boolean`]), never as a
//! Rust `bool`: a host may pass any byte, and a Rust `bool` other than 0 or 1 is undefined
//! behaviour. Statuses and the C enums cross as `int`s ([`fmi3Status`]); [`Status3`] is
//! the typed view.
#![allow(non_camel_case_types, non_snake_case)]

use std::ffi::{c_char, c_int, c_void};
use std::fmt;

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool` (one byte on every FMI platform): read as `!= 0`, written as 0 or 1.
pub type fmi3Boolean = u8;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
/// C `bool`, like [`fmi3Boolean`].
pub type fmi3Clock = u8;

pub const FMI3_TRUE: fmi3Boolean = 1;
pub const FMI3_FALSE: fmi3Boolean = 0;

/// fmi3Status as it crosses the C boundary (see [`Status3`]).
pub type fmi3Status = c_int;
/// fmi3DependencyKind (a C enum): `fmi3Independent` = 0 .. `fmi3Dependent` = 5.
pub type fmi3DependencyKind = c_int;
/// fmi3IntervalQualifier (a C enum).
pub type fmi3IntervalQualifier = c_int;

/// fmi3LogMessageCallback: unlike FMI 2.0's logger, the message is plain text (no printf
/// format) and the instance name is not passed.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// fmi3Status, ordered from best to worst so statuses can be escalated with `max`.
/// The values 0..=4 are FMI 2.0's (FMI 3.0 drops fmi2Pending).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(i32)]
pub enum Status3 {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

impl Status3 {
    /// The C enumerator's name (`fmi3OK`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Status3::Ok => "fmi3OK",
            Status3::Warning => "fmi3Warning",
            Status3::Discard => "fmi3Discard",
            Status3::Error => "fmi3Error",
            Status3::Fatal => "fmi3Fatal",
        }
    }

    /// The status a C `int` stands for; `None` for a value FMI 3.0 does not define.
    pub fn from_raw(s: fmi3Status) -> Option<Status3> {
        Some(match s {
            0 => Status3::Ok,
            1 => Status3::Warning,
            2 => Status3::Discard,
            3 => Status3::Error,
            4 => Status3::Fatal,
            _ => return None,
        })
    }
}

impl fmt::Display for Status3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The one list of the FMI 3.0 functions (fmi3Functions.h: common, Model Exchange,
/// Co-Simulation and Scheduled Execution), in the header's order. Every one is listed, not
/// only Co-Simulation's: hosts such as fmpy bind every symbol of the header when they load
/// a binary, whatever interface they use.
///
/// Call it with a macro to expand on the list: `fmi3_functions! { [my_macro] extra tokens }`
/// expands to `my_macro! { [extra tokens] fn name(arg: Type, ...) -> Ret; ... }`.
#[macro_export]
macro_rules! fmi3_functions {
    ([$($callback:tt)+] $($extra:tt)*) => {
        $($callback)+! {
            [$($extra)*]
            fn fmi3GetVersion() -> *const std::ffi::c_char;
            fn fmi3SetDebugLogging(
                instance: $crate::abi::fmi3Instance,
                logging_on: $crate::abi::fmi3Boolean,
                n_categories: usize,
                categories: *const $crate::abi::fmi3String
            ) -> $crate::abi::fmi3Status;
            fn fmi3InstantiateModelExchange(
                instance_name: $crate::abi::fmi3String,
                instantiation_token: $crate::abi::fmi3String,
                resource_path: $crate::abi::fmi3String,
                visible: $crate::abi::fmi3Boolean,
                logging_on: $crate::abi::fmi3Boolean,
                instance_environment: $crate::abi::fmi3InstanceEnvironment,
                log_message: $crate::abi::fmi3LogMessageCallback
            ) -> $crate::abi::fmi3Instance;
            fn fmi3InstantiateCoSimulation(
                instance_name: $crate::abi::fmi3String,
                instantiation_token: $crate::abi::fmi3String,
                resource_path: $crate::abi::fmi3String,
                visible: $crate::abi::fmi3Boolean,
                logging_on: $crate::abi::fmi3Boolean,
                event_mode_used: $crate::abi::fmi3Boolean,
                early_return_allowed: $crate::abi::fmi3Boolean,
                required_intermediate_variables: *const $crate::abi::fmi3ValueReference,
                n_required_intermediate_variables: usize,
                instance_environment: $crate::abi::fmi3InstanceEnvironment,
                log_message: $crate::abi::fmi3LogMessageCallback,
                intermediate_update: $crate::abi::fmi3IntermediateUpdateCallback
            ) -> $crate::abi::fmi3Instance;
            fn fmi3InstantiateScheduledExecution(
                instance_name: $crate::abi::fmi3String,
                instantiation_token: $crate::abi::fmi3String,
                resource_path: $crate::abi::fmi3String,
                visible: $crate::abi::fmi3Boolean,
                logging_on: $crate::abi::fmi3Boolean,
                instance_environment: $crate::abi::fmi3InstanceEnvironment,
                log_message: $crate::abi::fmi3LogMessageCallback,
                clock_update: $crate::abi::fmi3ClockUpdateCallback,
                lock_preemption: $crate::abi::fmi3LockPreemptionCallback,
                unlock_preemption: $crate::abi::fmi3UnlockPreemptionCallback
            ) -> $crate::abi::fmi3Instance;
            fn fmi3FreeInstance(
                instance: $crate::abi::fmi3Instance
            ) -> ();
            fn fmi3EnterInitializationMode(
                instance: $crate::abi::fmi3Instance,
                tolerance_defined: $crate::abi::fmi3Boolean,
                tolerance: $crate::abi::fmi3Float64,
                start_time: $crate::abi::fmi3Float64,
                stop_time_defined: $crate::abi::fmi3Boolean,
                stop_time: $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3ExitInitializationMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3EnterEventMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3Terminate(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3Reset(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetFloat32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Float32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetFloat64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Float64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetInt8(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Int8,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetUInt8(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3UInt8,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetInt16(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Int16,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetUInt16(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3UInt16,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetInt32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Int32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetUInt32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3UInt32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetInt64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Int64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetUInt64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3UInt64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetBoolean(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Boolean,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetString(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3String,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetBinary(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                value_sizes: *mut usize,
                values: *mut $crate::abi::fmi3Binary,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetClock(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::abi::fmi3Clock
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetFloat32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Float32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetFloat64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Float64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetInt8(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Int8,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetUInt8(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3UInt8,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetInt16(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Int16,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetUInt16(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3UInt16,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetInt32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Int32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetUInt32(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3UInt32,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetInt64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Int64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetUInt64(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3UInt64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetBoolean(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Boolean,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetString(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3String,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetBinary(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                value_sizes: *const usize,
                values: *const $crate::abi::fmi3Binary,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetClock(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::abi::fmi3Clock
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetNumberOfVariableDependencies(
                instance: $crate::abi::fmi3Instance,
                value_reference: $crate::abi::fmi3ValueReference,
                n_dependencies: *mut usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetVariableDependencies(
                instance: $crate::abi::fmi3Instance,
                dependent: $crate::abi::fmi3ValueReference,
                element_indices_of_dependent: *mut usize,
                independents: *mut $crate::abi::fmi3ValueReference,
                element_indices_of_independents: *mut usize,
                dependency_kinds: *mut $crate::abi::fmi3DependencyKind,
                n_dependencies: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetFMUState(
                instance: $crate::abi::fmi3Instance,
                fmu_state: *mut $crate::abi::fmi3FMUState
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetFMUState(
                instance: $crate::abi::fmi3Instance,
                fmu_state: $crate::abi::fmi3FMUState
            ) -> $crate::abi::fmi3Status;
            fn fmi3FreeFMUState(
                instance: $crate::abi::fmi3Instance,
                fmu_state: *mut $crate::abi::fmi3FMUState
            ) -> $crate::abi::fmi3Status;
            fn fmi3SerializedFMUStateSize(
                instance: $crate::abi::fmi3Instance,
                fmu_state: $crate::abi::fmi3FMUState,
                size: *mut usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3SerializeFMUState(
                instance: $crate::abi::fmi3Instance,
                fmu_state: $crate::abi::fmi3FMUState,
                serialized_state: *mut $crate::abi::fmi3Byte,
                size: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3DeserializeFMUState(
                instance: $crate::abi::fmi3Instance,
                serialized_state: *const $crate::abi::fmi3Byte,
                size: usize,
                fmu_state: *mut $crate::abi::fmi3FMUState
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetDirectionalDerivative(
                instance: $crate::abi::fmi3Instance,
                unknowns: *const $crate::abi::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::abi::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::abi::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::abi::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetAdjointDerivative(
                instance: $crate::abi::fmi3Instance,
                unknowns: *const $crate::abi::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::abi::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::abi::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::abi::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3EnterConfigurationMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3ExitConfigurationMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetIntervalDecimal(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                intervals: *mut $crate::abi::fmi3Float64,
                qualifiers: *mut $crate::abi::fmi3IntervalQualifier
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetIntervalFraction(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                counters: *mut $crate::abi::fmi3UInt64,
                resolutions: *mut $crate::abi::fmi3UInt64,
                qualifiers: *mut $crate::abi::fmi3IntervalQualifier
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetShiftDecimal(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                shifts: *mut $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetShiftFraction(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                counters: *mut $crate::abi::fmi3UInt64,
                resolutions: *mut $crate::abi::fmi3UInt64
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetIntervalDecimal(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                intervals: *const $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetIntervalFraction(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                counters: *const $crate::abi::fmi3UInt64,
                resolutions: *const $crate::abi::fmi3UInt64
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetShiftDecimal(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                shifts: *const $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetShiftFraction(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                counters: *const $crate::abi::fmi3UInt64,
                resolutions: *const $crate::abi::fmi3UInt64
            ) -> $crate::abi::fmi3Status;
            fn fmi3EvaluateDiscreteStates(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3UpdateDiscreteStates(
                instance: $crate::abi::fmi3Instance,
                discrete_states_need_update: *mut $crate::abi::fmi3Boolean,
                terminate_simulation: *mut $crate::abi::fmi3Boolean,
                nominals_of_continuous_states_changed: *mut $crate::abi::fmi3Boolean,
                values_of_continuous_states_changed: *mut $crate::abi::fmi3Boolean,
                next_event_time_defined: *mut $crate::abi::fmi3Boolean,
                next_event_time: *mut $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3EnterContinuousTimeMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3CompletedIntegratorStep(
                instance: $crate::abi::fmi3Instance,
                no_set_fmu_state_prior_to_current_point: $crate::abi::fmi3Boolean,
                enter_event_mode: *mut $crate::abi::fmi3Boolean,
                terminate_simulation: *mut $crate::abi::fmi3Boolean
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetTime(
                instance: $crate::abi::fmi3Instance,
                time: $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3SetContinuousStates(
                instance: $crate::abi::fmi3Instance,
                continuous_states: *const $crate::abi::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetContinuousStateDerivatives(
                instance: $crate::abi::fmi3Instance,
                derivatives: *mut $crate::abi::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetEventIndicators(
                instance: $crate::abi::fmi3Instance,
                event_indicators: *mut $crate::abi::fmi3Float64,
                n_event_indicators: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetContinuousStates(
                instance: $crate::abi::fmi3Instance,
                continuous_states: *mut $crate::abi::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetNominalsOfContinuousStates(
                instance: $crate::abi::fmi3Instance,
                nominals: *mut $crate::abi::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetNumberOfEventIndicators(
                instance: $crate::abi::fmi3Instance,
                n_event_indicators: *mut usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetNumberOfContinuousStates(
                instance: $crate::abi::fmi3Instance,
                n_continuous_states: *mut usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3EnterStepMode(
                instance: $crate::abi::fmi3Instance
            ) -> $crate::abi::fmi3Status;
            fn fmi3GetOutputDerivatives(
                instance: $crate::abi::fmi3Instance,
                value_references: *const $crate::abi::fmi3ValueReference,
                n_value_references: usize,
                orders: *const $crate::abi::fmi3Int32,
                values: *mut $crate::abi::fmi3Float64,
                n_values: usize
            ) -> $crate::abi::fmi3Status;
            fn fmi3DoStep(
                instance: $crate::abi::fmi3Instance,
                current_communication_point: $crate::abi::fmi3Float64,
                communication_step_size: $crate::abi::fmi3Float64,
                no_set_fmu_state_prior_to_current_point: $crate::abi::fmi3Boolean,
                event_handling_needed: *mut $crate::abi::fmi3Boolean,
                terminate_simulation: *mut $crate::abi::fmi3Boolean,
                early_return: *mut $crate::abi::fmi3Boolean,
                last_successful_time: *mut $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
            fn fmi3ActivateModelPartition(
                instance: $crate::abi::fmi3Instance,
                clock_reference: $crate::abi::fmi3ValueReference,
                activation_time: $crate::abi::fmi3Float64
            ) -> $crate::abi::fmi3Status;
        }
    };
}

/// Expands the list into the trait, the function-pointer types and the host tables.
macro_rules! declare_from_list {
    ([] $(fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty;)*) => {
        /// The FMI 3.0 functions of one FMU, as `extern "C"` associated functions: the
        /// export kit's implementation is exported symbol by symbol by a generated forwarding
        /// layer, and `<K as Fmi3Api>::fmi3DoStep` is itself a C function pointer for hosts
        /// that link the FMU into their own process ([`Fmi3Functions::of`]).
        ///
        /// # Safety
        /// The C contract of FMI 3.0: an instance is one this implementation returned and has
        /// not freed, array arguments have the stated lengths.
        #[allow(clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub trait Fmi3Api {
            $(unsafe extern "C" fn $name($($arg: $ty),*) -> $ret;)*
        }

        /// The C function-pointer type of each FMI 3.0 function, named as the function
        /// (fmi3FunctionTypes.h calls them `fmi3...TYPE`).
        pub mod fn_type {
            #![allow(non_camel_case_types, non_snake_case)]
            $(pub type $name = unsafe extern "C" fn($($ty),*) -> $ret;)*
        }

        /// Every FMI 3.0 function of one FMU binary.
        #[derive(Clone, Copy)]
        pub struct Fmi3Functions {
            $(pub $name: fn_type::$name,)*
        }

        /// The FMI 3.0 functions one binary exports; `None` where the symbol is missing.
        #[derive(Clone, Copy, Default)]
        pub struct Fmi3Symbols {
            $(pub $name: Option<fn_type::$name>,)*
        }

        impl Fmi3Functions {
            /// The functions of the implementation `K` linked into this process.
            pub fn of<K: Fmi3Api>() -> Fmi3Functions {
                Fmi3Functions { $($name: K::$name,)* }
            }
        }

        impl Fmi3Symbols {
            /// Every function's C name, in the list's order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// Looks up every function of the list by its C name in `lib`.
            ///
            /// # Safety
            /// `lib` is an FMI 3.0 binary: a symbol of an FMI function's name has that
            /// function's signature.
            #[cfg(feature = "host")]
            pub unsafe fn load(lib: &libloading::Library) -> Fmi3Symbols {
                Fmi3Symbols {
                    $($name: unsafe {
                        lib.get::<fn_type::$name>(concat!(stringify!($name), "\0").as_bytes())
                    }
                    .ok()
                    .map(|s| *s),)*
                }
            }

            /// All functions, or the name of the first one missing.
            pub fn complete(&self) -> Result<Fmi3Functions, &'static str> {
                Ok(Fmi3Functions {
                    $($name: self.$name.ok_or(stringify!($name))?,)*
                })
            }
        }
    };
}

fmi3_functions! { [declare_from_list] }

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_round_trips_through_its_c_value() {
        for s in 0..5 {
            assert_eq!(Status3::from_raw(s).map(|x| x as c_int), Some(s));
        }
        assert_eq!(Status3::from_raw(5), None);
        assert!(Status3::Warning < Status3::Error);
    }

    /// fmi3Functions.h declares 75 functions; each is listed once.
    #[test]
    fn the_list_has_every_function_of_the_header_once() {
        let mut names = Fmi3Symbols::NAMES.to_vec();
        assert_eq!(names.len(), 75);
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 75);
        assert!(names.iter().all(|n| n.starts_with("fmi3")));
        assert_eq!(
            Fmi3Symbols::default().complete().err(),
            Some("fmi3GetVersion")
        );
    }
}
