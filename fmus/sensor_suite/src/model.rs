//! Pure physics of the SensorSuite (no FFI): the world (seafloor, gravity sources, normal
//! gradient, relief) and the sensors that sample the vehicle's motion in it.
//!
//! * [`gravity`]: sphere (eqs 4-5), vertical cylinder (§II), prism, 2-D polygon.
//! * [`seafloor`]: CSV or synthetic von Kármán profile.
//! * [`kinematics`]: lever arm (eq 3: J1, J2) and the motion inside an interval.
//! * [`sensors`]: gravimeter (sampling modes, delay of eq 8), depth, DVL, PHINS.
//! * [`scenario`]: TOML/JSON world description.
//! * [`world`]: the assembled world.
//!
//! Conventions: `docs/conventions.md`; models and defaults: `docs/sensor-suite.md`.

pub mod gravity;
pub mod kinematics;
pub mod rng;
pub mod scenario;
pub mod seafloor;
pub mod sensors;
pub mod world;

#[cfg(test)]
mod tests;

pub use sensors::{
    Outputs, Sampling, SensorError, SensorParams, SensorSuite, StepStart, VehicleSample,
};

use gravity::{Sphere, G, MGAL};
use rng::NoiseStream;
use scenario::{resolve_path, Scenario, ScenarioError};
use seafloor::{Profile, SeafloorError, VonKarman};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use thiserror::Error;
use world::{NormalGradient, Relief, Source, World};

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

/// Errors building the world.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BuildError {
    #[error("{name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Seafloor(#[from] SeafloorError),
}

/// Where the default world's seafloor comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SeafloorChoice {
    Synthetic(VonKarman),
    /// A CSV file (relative paths resolve against the resources folder).
    Csv(String),
}

/// The default world's sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereParams {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    pub density_contrast: f64,
    /// Centre depth below the seafloor (under the track at `x`), m.
    pub mbsf: f64,
}

/// Everything the world is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldParams {
    pub seafloor: SeafloorChoice,
    pub sphere: Option<SphereParams>,
    /// A scenario file (relative: against the resources folder); when set it replaces
    /// `seafloor` and `sphere`. Paths inside it are relative to its own folder.
    pub scenario: Option<String>,
    pub track_y: f64,
    pub normal: Option<NormalGradient>,
    /// Relief gravity contrast, kg/m³, if on.
    pub relief_density: Option<f64>,
    /// Master seed; the synthetic seafloor uses its `seafloor` stream.
    pub seed: u64,
    /// Overrides the seafloor seed (so the terrain can stay fixed while the noise varies).
    pub seafloor_seed: Option<u64>,
}

/// Build the world; `resource_dir` resolves relative file names.
pub fn build_world(p: &WorldParams, resource_dir: Option<&Path>) -> Result<World, BuildError> {
    let finite = |name: &'static str, v: f64| {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(BuildError::Parameter {
                name,
                reason: "must be finite".into(),
            })
        }
    };
    finite("track_y", p.track_y)?;
    let mut sf_stream = NoiseStream::new(p.seafloor_seed.unwrap_or(p.seed), "seafloor");
    let (seafloor, sources): (Profile, Vec<Source>) = match &p.scenario {
        Some(file) => {
            let path: PathBuf = resolve_path(file, resource_dir);
            let sc = Scenario::load(&path)?;
            // Relative paths inside the scenario resolve against the scenario's own folder
            // (for a scenario shipped in resources/, that is the resources folder).
            let r = sc.resolve(&path, path.parent(), &mut sf_stream, p.track_y)?;
            (r.seafloor, r.sources)
        }
        None => {
            let profile = match &p.seafloor {
                SeafloorChoice::Synthetic(vk) => {
                    vk.validate("seafloor_")?;
                    vk.synthesize(&mut sf_stream)?
                }
                SeafloorChoice::Csv(file) => {
                    Profile::from_csv_path(&resolve_path(file, resource_dir))?
                }
            };
            let mut sources = Vec::new();
            if let Some(s) = &p.sphere {
                finite("sphere_x", s.x)?;
                finite("sphere_y", s.y)?;
                finite("sphere_mbsf", s.mbsf)?;
                finite("sphere_density_contrast", s.density_contrast)?;
                if !(s.radius.is_finite() && s.radius > 0.0) {
                    return Err(BuildError::Parameter {
                        name: "sphere_radius",
                        reason: "must be finite and > 0".into(),
                    });
                }
                let floor = profile.depth_at(s.x).map_err(|e| BuildError::Parameter {
                    name: "sphere_x",
                    reason: format!("no seafloor above the sphere: {e}"),
                })?;
                sources.push(Source::Sphere(Sphere {
                    centre: [s.x, s.y, floor + s.mbsf],
                    radius: s.radius,
                    density_contrast: s.density_contrast,
                }));
            }
            (profile, sources)
        }
    };
    if let Some(n) = &p.normal {
        finite("normal_gradient", n.gradient)?;
        finite("reference_depth", n.reference_depth)?;
    }
    let relief = match p.relief_density {
        Some(d) => Some(Relief::new(&seafloor, finite("relief_density", d)?)),
        None => None,
    };
    Ok(World {
        seafloor,
        sources,
        track_y: p.track_y,
        normal: p.normal,
        relief,
    })
}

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
