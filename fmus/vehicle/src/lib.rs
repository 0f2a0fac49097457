//! Vehicle FMU (modelIdentifier `Vehicle`): AUV heave and pitch, paper eqs 10-11, Table I.
//!
//! * `model` — pure physics, unit-tested against closed forms.
//! * `fmu` — the variable table and the export-kit glue (no FFI code of its own).
pub mod fmu;
pub mod model;

pub use fmu::{VehicleFmu, TABLE};
