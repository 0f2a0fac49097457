//! Pure physics of the SensorSuite (no FFI).
pub mod gravity;
pub mod kinematics;
pub mod rng;
pub mod scenario;
pub mod seafloor;
pub mod world;
