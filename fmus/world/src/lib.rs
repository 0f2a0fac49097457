//! The world of a drape survey, with no FMI in it: the seafloor along the track, the buried
//! density contrasts and their gravity, the normal (free-water) gradient, and the world
//! description file that names them.
//!
//! The SensorSuite FMU samples this world; the survey builds the same world in-process (for
//! the prior bathymetry map and the seafloor anomaly of its figures) and hands it to the FMU
//! as a world-description file written by this crate, so one format and one parser serve both.
//!
//! * [`bathymetry`]: bathymetry maps (GeoTIFF, ESRI ASCII, XYZ soundings) and the depth
//!   profile under a straight line, for `drape plan`.
//! * [`seafloor`]: a piecewise-linear [`seafloor::Profile`], from CSV or a seeded von Kármán
//!   synthesis ([`seafloor::VonKarman`], Goff & Jordan 1988).
//! * [`gravity`]: the vertical attraction of a sphere (the paper's eqs 4-5), a vertical
//!   cylinder (§II), a rectangular prism and a 2-D polygon, and [`gravity::G`].
//! * [`world`]: the assembled [`world::World`] and its [`world::Field`] at a point (the
//!   anomaly and the normal-gradient term).
//! * [`description`]: the typed, serde-serializable [`description::WorldDescription`] and its
//!   file format (TOML/JSON), with validation that names the bad field.
//! * [`params`]: the world from the SensorSuite's flat parameters ([`params::build_world`]).
//! * [`rng`]: seeded, named random streams (the synthesis uses the `seafloor` stream).
//!
//! Units are SI; depth z is positive down; gravity is m/s², positive down (a positive
//! density contrast below the observer gives a positive anomaly).
//!
//! ```
//! use drape_world::description::{DepthRef, SeafloorSpec, SourceSpec, WorldDescription};
//! use drape_world::gravity::MGAL;
//! use drape_world::rng::NoiseStream;
//! use std::path::Path;
//!
//! // The case study's magma chamber under a flat seafloor at 2000 m.
//! let desc = WorldDescription {
//!     seafloor: SeafloorSpec::Flat { depth: 2000.0, x_min: -1000.0, x_max: 1000.0 },
//!     sources: vec![SourceSpec::Sphere {
//!         x: 0.0,
//!         y: None,
//!         depth: drape_world::SPHERE_MBSF,
//!         relative_to: DepthRef::Seafloor,
//!         radius: 500.0,
//!         density_contrast: -600.0,
//!     }],
//! };
//! // The file the SensorSuite reads from its `scenario` parameter parses back equal.
//! let path = Path::new("world.toml");
//! let text = desc.to_text(path)?;
//! assert_eq!(WorldDescription::parse(&text, path)?, desc);
//! // The world: a sphere 776 m below the seafloor gives -3.48 mGal on the seafloor above it.
//! let world = desc
//!     .resolve(path, None, &mut NoiseStream::new(1, "seafloor"), 0.0)?
//!     .into_world(0.0, None, None);
//! let anomaly = world.field([0.0, 0.0, 2000.0]).anomaly;
//! assert!((anomaly / MGAL + 3.48).abs() < 1e-4);
//! # Ok::<(), drape_world::description::DescriptionError>(())
//! ```

#![warn(missing_docs)]

pub mod bathymetry;
pub mod description;
pub mod gravity;
pub mod params;
pub mod rng;
pub mod seafloor;
pub mod world;

pub use params::{build_world, BuildError, SeafloorChoice, SphereParams, WorldParams};

use gravity::{G, MGAL};
use std::f64::consts::PI;

/// Free-air gradient of normal gravity, 1/s² (0.3086 mGal/m, the conventional mean value).
pub const FREE_AIR_GRADIENT: f64 = 3.086e-6;
/// Seawater density used for the free-water gradient and the relief contrast, kg/m³.
pub const SEAWATER_DENSITY: f64 = 1027.0;
/// Default free-water gradient, 1/s²: FREE_AIR_GRADIENT − 4πG·SEAWATER_DENSITY
/// = 2.22464e-6 1/s² = 0.22246 mGal/m (test `default_normal_gradient_is_free_air_minus_water`).
pub const NORMAL_GRADIENT: f64 = 2.22464e-6;
/// Default relief contrast, kg/m³: 2670 (conventional crustal reduction density) − 1027.
pub const RELIEF_DENSITY: f64 = 1643.0;
/// Default centre depth of the case-study sphere below the seafloor above it, m: the depth
/// at which R = 500 m, Δρ = 600 kg/m³ gives GM/d² = 3.48 mGal (§VI).
pub const SPHERE_MBSF: f64 = 776.226;

/// The default world's synthetic seafloor (the magma-chamber case): 2000 m mean depth, 100 m
/// rms relief at a 1000 m correlation length, Hurst 0.8, slope 0.01, on x ∈ [−1000, 5000] m
/// at 1 m. The SensorSuite's `seafloor_*` start values are these.
pub const DEFAULT_SEAFLOOR: seafloor::VonKarman = seafloor::VonKarman {
    mean_depth: 2000.0,
    rms_height: 100.0,
    length: 1000.0,
    hurst: 0.8,
    slope: 0.01,
    x_min: -1000.0,
    x_max: 5000.0,
    dx: 1.0,
};

/// The default world's sphere (the magma chamber): radius 500 m, Δρ = −600 kg/m³, centred
/// at x = 1500 m on the track, [`SPHERE_MBSF`] below the seafloor. The SensorSuite's
/// `sphere_*` start values are these.
pub const DEFAULT_SPHERE: SphereParams = SphereParams {
    x: 1500.0,
    y: 0.0,
    radius: 500.0,
    density_contrast: -600.0,
    mbsf: SPHERE_MBSF,
};

/// Depth of a sphere's centre below a point for which GM/d² equals `peak` (m/s²).
pub fn depth_for_peak(radius: f64, density_contrast: f64, peak: f64) -> f64 {
    let gm = G * 4.0 / 3.0 * PI * radius.powi(3) * density_contrast.abs();
    (gm / peak.abs()).sqrt()
}

/// The free-water gradient from a free-air gradient and a water density, 1/s².
pub fn free_water_gradient(free_air: f64, water_density: f64) -> f64 {
    free_air - 4.0 * PI * G * water_density
}

/// 1 mGal, re-exported for convenience.
pub const ONE_MGAL: f64 = MGAL;

#[cfg(test)]
mod tests;
