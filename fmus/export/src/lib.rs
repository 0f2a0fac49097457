//! # drape-export: the FMI 2.0 and FMI 3.0 Co-Simulation shell shared by every drape FMU
//!
//! An FMU crate provides a variable [`Table`] and a [`Model`] (pure physics behind
//! three methods) and calls [`export_fmu!`] once. The kit supplies the rest:
//!
//! * every FMI 2.0 common and Co-Simulation function (`ffi`), each inside a panic
//!   boundary that turns a panic into fmi2Fatal plus a log message. The signatures are
//!   drape-fmi2's (`drape_fmi2::abi`, one list): the kit implements its `Fmi2Api` trait and
//!   [`export_fmu!`] generates the exported symbols from the same list;
//! * the FMI 2.0.4 instance state machine (`instance`), typed checks of every argument,
//!   FMU state get/set/serialize for rollback;
//! * modelDescription.xml and the GUID generated from the table (`xml`), and
//!   documentation/index.html (`docs`);
//! * the same model as FMI 3.0 from the same table and binary: the fmi3 functions (`ffi3`,
//!   drape-fmi3's list) on the same instances, and the FMI 3.0 modelDescription.xml and
//!   instantiation token (`xml3`).
//!
//! There is no global mutable state besides a once-installed panic hook that keeps
//! panic messages off stderr; instances are independent and may run on any thread.
//! See `docs/architecture.md`.

pub mod docs;
pub mod enums;
pub mod ffi;
pub mod ffi3;
pub mod instance;
pub mod logger;
pub mod model;
pub mod table;
pub mod units;
pub mod values;
pub mod xml;
pub mod xml3;

pub use enums::FmiEnum;
pub use instance::{parse_fault, Fault, FaultKind, FmuState};
pub use logger::Logger;
pub use model::{Ctx, Model, ModelError, StepOutcome, MAX_WORK_PER_STEP};
pub use table::{
    Causality, DefaultExperiment, Dep, DepKind, EnumType, Initial, Shape, Space, Start, Table,
    TableError, Var, VarType, Variability, FAULT_INJECTION, MAX_ARRAY_LEN,
};
pub use values::Values;

/// fmi2Status, ordered from best to worst so statuses can be escalated with `max`.
pub use drape_fmi2::Status;

/// The FMI 2.0 data model and C ABI, for the code [`export_fmu!`] generates in FMU crates.
#[doc(hidden)]
pub use drape_fmi2;

/// The FMI 3.0 C ABI, for the code [`export_fmu!`] generates in FMU crates.
#[doc(hidden)]
pub use drape_fmi3;
