//! Scenario definitions of the case study (embedded TOML under `systems/scenarios/`).
//!
//! A scenario is a track, a survey envelope, a synthetic seafloor (a new realisation per
//! seed) and one or more anomaly *cases* (the MEF example has two). From it the runner
//! derives the world description (a `drape_world::description::WorldDescription`, which the
//! SensorSuite reads from `sensors.scenario`) and every FMU parameter override. Choices and their reasons: `docs/case-study.md`.

use drape_world::description::{DepthRef, SeafloorSpec, SourceSpec, WorldDescription};
use drape_world::gravity::G;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;

use super::error::SurveyError;
use super::prior_map::PriorMapQuality;
use super::site::Site;

/// 1 mGal in m/s².
pub use crate::reduce::MGAL;

/// The embedded scenarios: (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "magma_chamber",
        include_str!("../../../../systems/scenarios/magma_chamber.toml"),
    ),
    (
        "mef_cylinder",
        include_str!("../../../../systems/scenarios/mef_cylinder.toml"),
    ),
];

/// Names accepted by [`Scenario::builtin`]: the embedded files plus variants.
pub const NAMES: &[&str] = &["magma_chamber", "magma_chamber_700m", "mef_cylinder"];

/// The survey line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// Length of the line, m; it runs from −length/2 to +length/2 (the anomaly is at x = 0).
    pub length: f64,
    /// Along-track speed, m/s (Vehicle `u`).
    pub speed: f64,
}

/// Altitudes of the survey (m above the seafloor).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Survey {
    /// Constant-altitude target, and constant depth's clearance over the shallowest point.
    pub altitude: f64,
    /// Smoothed planner's envelope a₋ and a₊ (eq 20).
    pub altitude_min: f64,
    pub altitude_max: f64,
    /// Hard safety floor of every planner.
    pub altitude_min_safe: f64,
}

/// What the survey needs to know of a planner mode (a `[planner.<mode>]` table; a mode
/// without one has the defaults).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    #[serde(default)]
    pub start: StartDepth,
}

/// Where the vehicle starts on the track's first point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartDepth {
    /// `survey.altitude` over the seafloor there.
    #[default]
    Altitude,
    /// On the one depth the planner holds over the line (the prior map's shallowest point
    /// minus `survey.altitude`), so it does not start with a dive.
    HeldDepth,
}

/// The synthetic von Kármán seafloor (SensorSuite `seafloor` synthetic type).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seafloor {
    pub mean_depth: f64,
    pub rms_height: f64,
    pub length: f64,
    pub hurst: f64,
    #[serde(default)]
    pub slope: f64,
}

/// Shape of an anomaly case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A sphere (the paper's point mass, eqs 4-5).
    Sphere,
    /// A vertical cylinder from the seafloor to infinite depth (§II).
    Cylinder,
}

/// One anomaly case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub label: String,
    #[serde(rename = "type")]
    pub shape: Shape,
    pub radius: f64,
    /// Sphere: the contrast (kg/m³). Cylinder: derived from `peak_mgal` when omitted.
    pub density_contrast: Option<f64>,
    /// Sphere: |GM/d²| at the seafloor above the centre, which sets the centre depth.
    /// Cylinder: the signed on-axis anomaly at the survey altitude, which sets Δρ.
    pub peak_mgal: Option<f64>,
    /// Sphere: centre depth below the seafloor (m), instead of `peak_mgal`.
    pub mbsf: Option<f64>,
}

/// The paper's numbers to print beside ours (absent for scenarios the paper did not tabulate).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paper {
    #[serde(default)]
    pub std_mgal: BTreeMap<String, f64>,
    #[serde(default)]
    pub mean_mgal: BTreeMap<String, f64>,
    pub estimator_noise_reduction_pct: Option<f64>,
}

/// A scenario of the case study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub title: String,
    pub track: Track,
    pub survey: Survey,
    pub seafloor: Seafloor,
    #[serde(rename = "case")]
    pub cases: Vec<Case>,
    #[serde(default)]
    pub paper: Paper,
    /// Planner modes by name, for those that differ from [`PlannerSpec::default`].
    #[serde(default, rename = "planner")]
    pub planners: BTreeMap<String, PlannerSpec>,
    /// The prior map's quality (a `[prior_map]` table; absent: the defaults).
    #[serde(default, skip_serializing_if = "PriorMapQuality::is_default")]
    pub prior_map: PriorMapQuality,
    /// A surveyed line's map instead of the synthetic seafloor (absent: synthetic, as the
    /// built-in scenarios): the line runs from 0 to `track.length`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub site: Option<Site>,
}

/// A case with every derived quantity resolved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResolvedCase {
    pub label: String,
    pub shape: Shape,
    pub radius: f64,
    pub density_contrast: f64,
    /// Sphere: centre depth below the seafloor above it. Cylinder: 0 (top at the seafloor).
    pub depth_below_seafloor: f64,
    /// Expected peak anomaly (m/s², signed): sphere at the seafloor, cylinder at the survey altitude.
    pub peak: f64,
    /// For the smoothed planner's SNR model (eq 21): expected depth below the seafloor and GM.
    pub planner_mbsf: f64,
    pub planner_gm: f64,
}

/// Depth of a sphere's centre below a point at which |GM/d²| = `peak` (m/s²), M = 4/3 π R³ Δρ.
pub fn sphere_depth_for_peak(radius: f64, density_contrast: f64, peak: f64) -> f64 {
    let gm = G * 4.0 / 3.0 * PI * radius.powi(3) * density_contrast.abs();
    (gm / peak.abs()).sqrt()
}

/// |GM/d²| of a sphere at distance `d` from its centre (m/s²).
pub fn sphere_peak(radius: f64, density_contrast: f64, d: f64) -> f64 {
    G * 4.0 / 3.0 * PI * radius.powi(3) * density_contrast.abs() / (d * d)
}

/// On-axis anomaly of a vertical cylinder of radius R from depth h below the observer to
/// infinite depth: `2πGΔρ(√(h² + R²) − h)` (§II). Returns the factor multiplying Δρ.
pub fn cylinder_axis_factor(radius: f64, h: f64) -> f64 {
    2.0 * PI * G * (h.hypot(radius) - h)
}

fn positive(name: &str, v: f64) -> Result<(), SurveyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SurveyError::Scenario(format!(
            "{name} = {v}: must be finite and > 0"
        )))
    }
}

impl Scenario {
    /// Parse a scenario from TOML text (`origin` names it in errors).
    pub fn from_toml(text: &str, origin: &str) -> Result<Scenario, SurveyError> {
        let s: Scenario =
            toml::from_str(text).map_err(|e| SurveyError::Scenario(format!("{origin}: {e}")))?;
        s.validate()?;
        Ok(s)
    }

    /// An embedded scenario or variant by name (see [`NAMES`]).
    ///
    /// `magma_chamber_700m` is the paper's other reading of §VI: the centre 700 m below the
    /// seafloor (≈ 4.28 mGal peak) instead of the 3.48 mGal peak (≈ 776 m).
    pub fn builtin(name: &str) -> Result<Scenario, SurveyError> {
        let base = match name {
            "magma_chamber_700m" => "magma_chamber",
            other => other,
        };
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == base).ok_or_else(|| {
            SurveyError::UnknownScenario {
                name: name.to_string(),
                known: NAMES.join(", "),
            }
        })?;
        let mut s = Scenario::from_toml(text, &format!("systems/scenarios/{base}.toml"))?;
        if name == "magma_chamber_700m" {
            s.name = name.to_string();
            s.title = "Magma chamber, centre 700 m below the seafloor (§VI's other reading, ≈ 4.28 mGal peak)".into();
            for c in &mut s.cases {
                c.peak_mgal = None;
                c.mbsf = Some(700.0);
            }
        }
        s.validate()?;
        Ok(s)
    }

    /// Check ranges and that each case is fully specified.
    /// Where planner mode `planner` starts the vehicle.
    pub fn start_depth(&self, planner: &str) -> StartDepth {
        self.planners
            .get(planner)
            .map_or_else(StartDepth::default, |p| p.start)
    }

    pub fn validate(&self) -> Result<(), SurveyError> {
        positive("track.length", self.track.length)?;
        positive("track.speed", self.track.speed)?;
        let sv = &self.survey;
        positive("survey.altitude_min_safe", sv.altitude_min_safe)?;
        if !(sv.altitude_min > sv.altitude_min_safe
            && sv.altitude_max > sv.altitude_min
            && sv.altitude >= sv.altitude_min
            && sv.altitude <= sv.altitude_max)
        {
            return Err(SurveyError::Scenario(format!(
                "survey: need altitude_min_safe < altitude_min <= altitude <= altitude_max, got {} < {} <= {} <= {}",
                sv.altitude_min_safe, sv.altitude_min, sv.altitude, sv.altitude_max
            )));
        }
        positive("seafloor.mean_depth", self.seafloor.mean_depth)?;
        positive("seafloor.length", self.seafloor.length)?;
        if !(self.seafloor.rms_height.is_finite() && self.seafloor.rms_height >= 0.0) {
            return Err(SurveyError::Scenario(
                "seafloor.rms_height: must be >= 0".into(),
            ));
        }
        self.prior_map.validate()?;
        if let Some(site) = &self.site {
            site.validate(self.track.length)?;
        }
        if self.cases.is_empty() {
            return Err(SurveyError::Scenario("no [[case]]".into()));
        }
        for i in 0..self.cases.len() {
            self.resolve_case(i)?;
        }
        Ok(())
    }

    /// First and last along-track position of the line: centred on the anomaly, or from 0
    /// on a site's line.
    pub fn x_range(&self) -> (f64, f64) {
        match self.site {
            Some(_) => (0.0, self.track.length),
            None => (-0.5 * self.track.length, 0.5 * self.track.length),
        }
    }

    /// Duration of the line, s.
    pub fn duration(&self) -> f64 {
        self.track.length / self.track.speed
    }

    /// Resolve case `i`: derive the sphere's depth or the cylinder's contrast.
    pub fn resolve_case(&self, i: usize) -> Result<ResolvedCase, SurveyError> {
        let c = self
            .cases
            .get(i)
            .ok_or_else(|| SurveyError::Scenario(format!("no case {i}")))?;
        let err = |m: &str| SurveyError::Scenario(format!("case `{}`: {m}", c.label));
        positive(&format!("case `{}`.radius", c.label), c.radius)?;
        match c.shape {
            Shape::Sphere => {
                let drho = c
                    .density_contrast
                    .filter(|d| d.is_finite() && *d != 0.0)
                    .ok_or_else(|| err("a sphere needs a finite, non-zero density_contrast"))?;
                let depth = match (c.peak_mgal, c.mbsf) {
                    (Some(p), None) if p.is_finite() && p != 0.0 => {
                        sphere_depth_for_peak(c.radius, drho, p * MGAL)
                    }
                    (None, Some(m)) if m.is_finite() => m,
                    _ => return Err(err("give exactly one of peak_mgal (≠ 0) and mbsf")),
                };
                if depth <= c.radius {
                    return Err(err("the sphere's top must lie below the seafloor"));
                }
                let gm = G * 4.0 / 3.0 * PI * c.radius.powi(3) * drho;
                Ok(ResolvedCase {
                    label: c.label.clone(),
                    shape: c.shape,
                    radius: c.radius,
                    density_contrast: drho,
                    depth_below_seafloor: depth,
                    peak: gm / (depth * depth),
                    planner_mbsf: depth,
                    planner_gm: gm.abs(),
                })
            }
            Shape::Cylinder => {
                let a = self.survey.altitude;
                let factor = cylinder_axis_factor(c.radius, a);
                let drho = match (c.density_contrast, c.peak_mgal) {
                    (Some(d), None) if d.is_finite() && d != 0.0 => d,
                    (None, Some(p)) if p.is_finite() && p != 0.0 => p * MGAL / factor,
                    _ => {
                        return Err(err(
                            "give exactly one of density_contrast and peak_mgal (≠ 0)",
                        ))
                    }
                };
                if c.mbsf.is_some() {
                    return Err(err(
                        "mbsf is for spheres; the cylinder's top is the seafloor",
                    ));
                }
                let peak = drho * factor;
                // Eq 21's point-mass model for the planner: put the equivalent point mass at
                // one radius below the seafloor and match the peak at the survey altitude.
                let mbsf = c.radius;
                Ok(ResolvedCase {
                    label: c.label.clone(),
                    shape: c.shape,
                    radius: c.radius,
                    density_contrast: drho,
                    depth_below_seafloor: 0.0,
                    peak,
                    planner_mbsf: mbsf,
                    planner_gm: peak.abs() * (a + mbsf).powi(2),
                })
            }
        }
    }

    /// The x-range of the synthetic seafloor: the line plus `margin` each side (the
    /// planner looks ahead; the SensorSuite needs the seafloor under every position).
    pub fn seafloor_range(&self) -> (f64, f64) {
        let (a, b) = self.x_range();
        let margin = 200.0_f64.max(0.1 * self.track.length);
        (a - margin, b + margin)
    }

    /// The SensorSuite's world for case `i`: a synthetic seafloor at 1 m spacing over
    /// [`Self::seafloor_range`] and the case's source at x = 0 on the track, its depth below
    /// the seafloor there. The seafloor has no `seed`, so the reader derives it from its own
    /// seed (the FMU's `seed` parameter): a new realisation per seed.
    pub fn world_description(
        &self,
        i: usize,
        seafloor: &Seafloor,
    ) -> Result<WorldDescription, SurveyError> {
        let c = self.resolve_case(i)?;
        let (x_min, x_max) = self.seafloor_range();
        let source = match c.shape {
            Shape::Sphere => SourceSpec::Sphere {
                x: 0.0,
                y: None,
                depth: c.depth_below_seafloor,
                relative_to: DepthRef::Seafloor,
                radius: c.radius,
                density_contrast: c.density_contrast,
            },
            Shape::Cylinder => SourceSpec::Cylinder {
                x: 0.0,
                y: None,
                radius: c.radius,
                top: 0.0,
                bottom: None,
                relative_to: DepthRef::Seafloor,
                density_contrast: c.density_contrast,
            },
        };
        Ok(WorldDescription {
            seafloor: SeafloorSpec::Synthetic {
                mean_depth: seafloor.mean_depth,
                rms_height: seafloor.rms_height,
                length: seafloor.length,
                hurst: seafloor.hurst,
                slope: seafloor.slope,
                x_min,
                x_max,
                dx: 1.0,
                seed: None,
            },
            sources: vec![source],
        })
    }
}
