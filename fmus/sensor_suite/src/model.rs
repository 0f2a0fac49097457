//! Pure physics of the SensorSuite (no FFI).
pub mod gravity;
