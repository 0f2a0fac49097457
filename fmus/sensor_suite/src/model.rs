//! Pure physics of the SensorSuite (no FFI): the sensors that sample the vehicle's motion in
//! the world. The world itself (seafloor, gravity sources, normal gradient, relief, the
//! world-description file) is the `drape-world` crate (`fmus/world`), re-exported here.
//!
//! * [`kinematics`]: lever arm (eq 3: J1, J2) and the motion inside an interval.
//! * [`sensors`]: gravimeter (sampling modes, delay of eq 8), depth, DVL, PHINS.
//! * [`gravity`], [`seafloor`], [`world`], [`description`], [`rng`]: `drape-world`'s modules.
//!
//! Conventions: `docs/conventions.md`; models and defaults: `docs/sensor-suite.md`.

pub mod kinematics;
pub mod sensors;

pub use drape_world::{
    build_world, depth_for_peak, free_water_gradient, BuildError, SeafloorChoice, SphereParams,
    WorldParams, FREE_AIR_GRADIENT, NORMAL_GRADIENT, ONE_MGAL, RELIEF_DENSITY, SEAWATER_DENSITY,
    SPHERE_MBSF,
};
pub use drape_world::{description, gravity, rng, seafloor, world};

#[cfg(test)]
mod tests;

pub use sensors::{
    Outputs, Sampling, SensorError, SensorParams, SensorSuite, StepStart, VehicleSample,
    DEFAULT_DEPTH_PPB, DEFAULT_DEPTH_RANGE,
};
