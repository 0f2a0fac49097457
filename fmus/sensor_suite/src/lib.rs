//! SensorSuite FMU: the world (seafloor and gravity sources) and the 10 Hz sensors.
pub mod model;
