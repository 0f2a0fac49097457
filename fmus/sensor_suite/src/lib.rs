//! SensorSuite FMU (modelIdentifier `SensorSuite`): the world (seafloor and gravity sources)
//! and the 10 Hz sensors (gravimeter, depth, DVL, PHINS), with truth channels.
//!
//! * `model` — pure physics, unit-tested against closed forms (no FFI).
//! * `fmu` — the variable table and the export-kit glue (no FFI code of its own).
pub mod fmu;
pub mod model;

pub use fmu::{SensorSuiteFmu, TABLE};
