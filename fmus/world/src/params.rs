//! The world built from flat parameters (the SensorSuite's FMI parameters): either the
//! default world (a synthetic or CSV seafloor and an optional sphere placed below the
//! seafloor) or a world-description file, plus the normal gradient and the relief gravity.

use crate::description::{resolve_path, DescriptionError, WorldDescription};
use crate::gravity::Sphere;
use crate::rng::NoiseStream;
use crate::seafloor::{Profile, SeafloorError, VonKarman};
use crate::world::{NormalGradient, Relief, Source, World};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors building the world.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BuildError {
    /// A parameter is out of range; `name` is its SensorSuite parameter name.
    #[error("{name}: {reason}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The world-description file is unreadable or invalid.
    #[error(transparent)]
    Description(#[from] DescriptionError),
    /// The default world's seafloor could not be built.
    #[error(transparent)]
    Seafloor(#[from] SeafloorError),
}

/// Where the default world's seafloor comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SeafloorChoice {
    /// A seeded von Kármán profile.
    Synthetic(VonKarman),
    /// A CSV file (relative paths resolve against the resources folder).
    Csv(String),
    /// The nodes themselves (x, depth, m), as a CSV's rows would give them (the SensorSuite's
    /// FMI 3.0 arrays); validated as a CSV's.
    Nodes(Vec<f64>, Vec<f64>),
}

/// The default world's sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereParams {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m (> 0).
    pub radius: f64,
    /// Density contrast Δρ, kg/m³.
    pub density_contrast: f64,
    /// Centre depth below the seafloor (under the track at `x`), m.
    pub mbsf: f64,
}

/// Everything the world is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldParams {
    /// The default world's seafloor.
    pub seafloor: SeafloorChoice,
    /// The default world's sphere, if any.
    pub sphere: Option<SphereParams>,
    /// A world-description file (relative: against the resources folder); when set it
    /// replaces `seafloor` and `sphere`. Paths inside it are relative to its own folder.
    pub scenario: Option<String>,
    /// Cross-track position of the track line, m.
    pub track_y: f64,
    /// The normal gradient, if on.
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
            let sc = WorldDescription::load(&path)?;
            // Relative paths inside the description resolve against its own folder (for a
            // description shipped in resources/, that is the resources folder).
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
                SeafloorChoice::Nodes(xs, depths) => Profile::new(xs.clone(), depths.clone())?,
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
