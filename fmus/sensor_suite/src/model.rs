//! Pure physics of the SensorSuite (no FFI).
pub mod gravity;
pub mod rng;
pub mod seafloor;
