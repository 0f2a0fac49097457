//! The world description: a seafloor and any number of buried sources, as a typed value
//! ([`WorldDescription`]) and as a file (TOML or JSON, chosen by extension). The SensorSuite
//! FMU reads this file from its `scenario` parameter; the survey builds the value and writes
//! it with [`WorldDescription::write`], so both sides use one format and one parser.
//!
//! Reading: unknown keys, missing fields, non-finite numbers and impossible geometry fail
//! with a message naming the field. Relative paths resolve against a base directory (the
//! FMU's `resources/` folder). Writing then reading gives back an equal value (floats are
//! written in their shortest round-trip form; test `written_descriptions_parse_back_equal`).
//!
//! The file format, every key:
//!
//! ```toml
//! [seafloor]
//! type = "synthetic"          # or "csv" (file = "profile.csv", detail?) or "flat" (depth, x_min, x_max)
//! mean_depth = 2000.0
//! rms_height = 100.0
//! length = 1000.0
//! hurst = 0.8
//! slope = 0.01                # optional, default 0
//! x_min = -1000.0
//! x_max = 5000.0
//! dx = 1.0                    # optional, default 1 m
//! seed = 42                   # optional, default: derived from the FMU's `seed`
//! # csv only, optional: seeded von Kármán detail added to the file's profile (the truth under
//! # a map), drawn from the reader's `seafloor` stream on the grid x_min + i·dx of the file:
//! # detail = { rms_height = 2.0, length = 500.0, hurst = 1.0, dx = 1.0 }   # dx optional, 1 m
//!
//! [[source]]
//! type = "sphere"             # or "cylinder" (radius, top, bottom?) or "prism" (x_min..y_max, top, bottom)
//! x = 1500.0
//! y = 0.0                     # optional, default: the track (track_y)
//! depth = 776.2
//! relative_to = "seafloor"    # optional, "surface" (default) or "seafloor" (under the track at x)
//! radius = 500.0
//! density_contrast = -600.0
//! ```

use crate::gravity::{Prism, Sphere, VerticalCylinder};
use crate::rng::NoiseStream;
use crate::seafloor::{Profile, SeafloorError, VonKarman};
use crate::world::{NormalGradient, Relief, Source, World};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Largest world-description file read: 1 MiB.
pub const MAX_DESCRIPTION: u64 = 1 << 20;

/// Errors reading, validating or writing a world description. Messages start with
/// `scenario <path>` (the SensorSuite parameter that names the file).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DescriptionError {
    /// The file could not be read (missing, not a regular file, too large, not UTF-8).
    #[error("scenario {path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The text is not a valid description (syntax, unknown or missing key, unknown format).
    #[error("scenario {path}: {message}")]
    Parse {
        /// The file (its name decides the format).
        path: PathBuf,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A value is out of range; `field` names it (e.g. `source[0].radius`).
    #[error("scenario {path}: {field}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `source[0].radius`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The seafloor could not be built (CSV unreadable, synthesis refused).
    #[error("scenario {path}: {source}")]
    Seafloor {
        /// The file.
        path: PathBuf,
        /// The seafloor's error.
        #[source]
        source: SeafloorError,
    },
    /// The value could not be written: an unknown extension, or the file cannot be created.
    #[error("scenario {path}: cannot write: {message}")]
    Write {
        /// The file (empty for [`WorldDescription::to_toml`] and `to_json`).
        path: PathBuf,
        /// Why.
        message: String,
    },
}

fn one() -> f64 {
    1.0
}

/// Where a depth is measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthRef {
    /// Depth below the sea surface.
    #[default]
    Surface,
    /// Depth below the seafloor under the track at the source's x.
    Seafloor,
}

/// The seafloor of a world description (`[seafloor]`, chosen by `type`). All lengths in m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SeafloorSpec {
    /// A seeded von Kármán profile ([`VonKarman`]) on the grid `x_min + i·dx`.
    Synthetic {
        /// Mean depth at the centre of the x-range.
        mean_depth: f64,
        /// rms height H of the relief (≥ 0).
        rms_height: f64,
        /// Characteristic length λ = 1/k₀ (> 0).
        length: f64,
        /// Hurst number ν in (0, 1].
        hurst: f64,
        /// Regional slope, depth gain per metre of x (default 0).
        #[serde(default)]
        slope: f64,
        /// Start of the profile.
        x_min: f64,
        /// End of the profile.
        x_max: f64,
        /// Grid spacing (default 1 m).
        #[serde(default = "one")]
        dx: f64,
        /// Seed of the `seafloor` stream; omitted: the reader's seed (the FMU's `seed`).
        #[serde(skip_serializing_if = "Option::is_none")]
        seed: Option<u64>,
    },
    /// A CSV file of `x, depth` rows ([`Profile::from_csv_path`]); relative to the base
    /// directory given to [`WorldDescription::resolve`].
    Csv {
        /// File name.
        file: String,
        /// Seeded relief added to the file's profile (omitted: the profile as it is).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detail: Option<SeafloorDetail>,
    },
    /// A flat seafloor at `depth` over [`x_min`, `x_max`].
    Flat {
        /// Depth.
        depth: f64,
        /// Start of the profile.
        x_min: f64,
        /// End of the profile (> `x_min`).
        x_max: f64,
    },
}

/// Seeded von Kármán relief added to a CSV profile (`detail = { .. }`): what a map of that
/// profile does not hold. Drawn from the reader's `seafloor` stream (a new realisation per
/// seed) on the grid `x_min + i·dx` over the file's x-range; zero mean over the synthesis
/// period, like [`SeafloorSpec::Synthetic`]'s relief.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeafloorDetail {
    /// rms height of the relief (≥ 0).
    pub rms_height: f64,
    /// Characteristic length λ = 1/k₀ (> 0).
    pub length: f64,
    /// Hurst number ν in (0, 1].
    pub hurst: f64,
    /// Grid spacing of the result (default 1 m).
    #[serde(default = "one")]
    pub dx: f64,
}

impl SeafloorDetail {
    /// `base` plus this relief, drawn from `stream`, on the grid `x_min + i·dx` of `base`'s
    /// range. Errors name the field (`seafloor.detail.<name>`).
    pub fn apply(
        &self,
        base: &Profile,
        stream: &mut NoiseStream,
    ) -> Result<Profile, SeafloorError> {
        let (x_min, x_max) = base.range();
        let vk = VonKarman {
            mean_depth: 0.0,
            rms_height: self.rms_height,
            length: self.length,
            hurst: self.hurst,
            slope: 0.0,
            x_min,
            x_max,
            dx: self.dx,
        };
        vk.validate("seafloor.detail.")?;
        let relief = vk.synthesize(stream)?;
        let mut hint = 0;
        let depths = relief
            .xs()
            .iter()
            .zip(relief.depths())
            .map(|(&x, &h)| Ok(base.depth_near(x, &mut hint)? + h))
            .collect::<Result<Vec<f64>, SeafloorError>>()?;
        Profile::new(relief.xs().to_vec(), depths)
    }
}

/// One buried source of a world description (`[[source]]`, chosen by `type`). Lengths in m,
/// depths positive down, density contrasts in kg/m³; `y` defaults to the track line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SourceSpec {
    /// A homogeneous sphere ([`Sphere`]).
    Sphere {
        /// Centre x.
        x: f64,
        /// Centre y; omitted: the track line.
        #[serde(skip_serializing_if = "Option::is_none")]
        y: Option<f64>,
        /// Centre depth (below `relative_to`).
        depth: f64,
        /// What `depth` is measured from.
        #[serde(default)]
        relative_to: DepthRef,
        /// Radius (> 0).
        radius: f64,
        /// Density contrast Δρ.
        density_contrast: f64,
    },
    /// A vertical circular cylinder ([`VerticalCylinder`]).
    Cylinder {
        /// Axis x.
        x: f64,
        /// Axis y; omitted: the track line.
        #[serde(skip_serializing_if = "Option::is_none")]
        y: Option<f64>,
        /// Radius (> 0).
        radius: f64,
        /// Depth of the top face (below `relative_to`).
        top: f64,
        /// Depth of the bottom face (deeper than `top`); omitted: infinite depth.
        #[serde(skip_serializing_if = "Option::is_none")]
        bottom: Option<f64>,
        /// What `top` and `bottom` are measured from.
        #[serde(default)]
        relative_to: DepthRef,
        /// Density contrast Δρ.
        density_contrast: f64,
    },
    /// A rectangular prism with faces parallel to the axes ([`Prism`]).
    Prism {
        /// West face x.
        x_min: f64,
        /// East face x (> `x_min`).
        x_max: f64,
        /// South face y.
        y_min: f64,
        /// North face y (> `y_min`).
        y_max: f64,
        /// Depth of the top face (below `relative_to`, taken at the prism's centre x).
        top: f64,
        /// Depth of the bottom face (deeper than `top`).
        bottom: f64,
        /// What `top` and `bottom` are measured from.
        #[serde(default)]
        relative_to: DepthRef,
        /// Density contrast Δρ.
        density_contrast: f64,
    },
}

/// A world description: what the SensorSuite's `scenario` file holds. Build it in code, or
/// read it with [`WorldDescription::load`]; write it with [`WorldDescription::write`]; turn
/// it into a seafloor and sources with [`WorldDescription::resolve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldDescription {
    /// The seafloor (`[seafloor]`).
    pub seafloor: SeafloorSpec,
    /// The sources (`[[source]]`), in order; errors name them `source[i]`.
    #[serde(default, rename = "source")]
    pub sources: Vec<SourceSpec>,
}

/// The resolved content of a world description: a seafloor and placed sources.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The seafloor profile along the track.
    pub seafloor: Profile,
    /// The sources, with depths made absolute (below the sea surface).
    pub sources: Vec<Source>,
}

impl Resolved {
    /// The world of this seafloor and these sources, with the track at `track_y`, an
    /// optional normal gradient and, if `relief_density` is given, the relief's gravity.
    pub fn into_world(
        self,
        track_y: f64,
        normal: Option<NormalGradient>,
        relief_density: Option<f64>,
    ) -> World {
        let relief = relief_density.map(|d| Relief::new(&self.seafloor, d));
        World {
            seafloor: self.seafloor,
            sources: self.sources,
            track_y,
            normal,
            relief,
        }
    }
}

/// Resolve `p` against `base` when relative.
pub fn resolve_path(p: &str, base: Option<&Path>) -> PathBuf {
    let path = PathBuf::from(p);
    match base {
        Some(b) if path.is_relative() => b.join(path),
        _ => path,
    }
}

/// The format of a file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Toml,
    Json,
}

fn format_of(path: &Path) -> Option<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("toml") => Some(Format::Toml),
        Some("json") => Some(Format::Json),
        _ => None,
    }
}

const UNKNOWN_FORMAT: &str = "unknown format: the file name must end in .toml or .json";

impl WorldDescription {
    /// The description as TOML text (the format documented in this module).
    pub fn to_toml(&self) -> Result<String, DescriptionError> {
        toml::to_string(self).map_err(|e| DescriptionError::Write {
            path: PathBuf::new(),
            message: e.to_string(),
        })
    }

    /// The description as JSON text (the same keys as the TOML form).
    pub fn to_json(&self) -> Result<String, DescriptionError> {
        serde_json::to_string_pretty(self).map_err(|e| DescriptionError::Write {
            path: PathBuf::new(),
            message: e.to_string(),
        })
    }

    /// The description as text in the format `path`'s extension names (`.toml` or `.json`).
    pub fn to_text(&self, path: &Path) -> Result<String, DescriptionError> {
        let named = |e: DescriptionError| match e {
            DescriptionError::Write { message, .. } => DescriptionError::Write {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        };
        match format_of(path) {
            Some(Format::Toml) => self.to_toml().map_err(named),
            Some(Format::Json) => self.to_json().map_err(named),
            None => Err(DescriptionError::Write {
                path: path.to_path_buf(),
                message: UNKNOWN_FORMAT.into(),
            }),
        }
    }

    /// Write the description to `path` (format by extension); [`WorldDescription::load`]
    /// reads back an equal value.
    pub fn write(&self, path: &Path) -> Result<(), DescriptionError> {
        let text = self.to_text(path)?;
        std::fs::write(path, text).map_err(|e| DescriptionError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Parse text; `path` decides the format (`.toml` or `.json`) and names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<WorldDescription, DescriptionError> {
        let parse_err = |message: String| DescriptionError::Parse {
            path: path.to_path_buf(),
            message,
        };
        match format_of(path) {
            Some(Format::Toml) => toml::from_str(text).map_err(|e| parse_err(e.to_string())),
            Some(Format::Json) => serde_json::from_str(text).map_err(|e| parse_err(e.to_string())),
            None => Err(parse_err(UNKNOWN_FORMAT.into())),
        }
    }

    /// Read and parse a file (at most [`MAX_DESCRIPTION`] bytes, a regular file).
    pub fn load(path: &Path) -> Result<WorldDescription, DescriptionError> {
        let text = crate::seafloor::read_capped(path, MAX_DESCRIPTION).map_err(|message| {
            DescriptionError::Read {
                path: path.to_path_buf(),
                message,
            }
        })?;
        WorldDescription::parse(&text, path)
    }

    /// Validate and resolve: build the seafloor (CSV relative to `base`; synthetic seeded by
    /// its own `seed` or else by `seafloor_stream`) and place the sources. `path` names the
    /// description in errors; `track_y` is the default y of sources.
    pub fn resolve(
        &self,
        path: &Path,
        base: Option<&Path>,
        seafloor_stream: &mut NoiseStream,
        track_y: f64,
    ) -> Result<Resolved, DescriptionError> {
        let invalid = |field: String, reason: &str| DescriptionError::Invalid {
            path: path.to_path_buf(),
            field,
            reason: reason.to_string(),
        };
        let finite = |field: String, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(invalid(field, "must be a finite number"))
            }
        };
        let sf_err = |source: SeafloorError| DescriptionError::Seafloor {
            path: path.to_path_buf(),
            source,
        };
        let seafloor = match &self.seafloor {
            SeafloorSpec::Synthetic {
                mean_depth,
                rms_height,
                length,
                hurst,
                slope,
                x_min,
                x_max,
                dx,
                seed,
            } => {
                let vk = VonKarman {
                    mean_depth: *mean_depth,
                    rms_height: *rms_height,
                    length: *length,
                    hurst: *hurst,
                    slope: *slope,
                    x_min: *x_min,
                    x_max: *x_max,
                    dx: *dx,
                };
                vk.validate("seafloor.").map_err(|e| match e {
                    SeafloorError::Invalid { field, reason } => invalid(field, &reason),
                    other => sf_err(other),
                })?;
                let mut own;
                let stream = match seed {
                    Some(s) => {
                        own = NoiseStream::new(*s, "seafloor");
                        &mut own
                    }
                    None => seafloor_stream,
                };
                vk.synthesize(stream).map_err(sf_err)?
            }
            SeafloorSpec::Csv { file, detail } => {
                let profile = Profile::from_csv_path(&resolve_path(file, base)).map_err(sf_err)?;
                match detail {
                    None => profile,
                    Some(d) => d.apply(&profile, seafloor_stream).map_err(|e| match e {
                        SeafloorError::Invalid { field, reason }
                            if field.starts_with("seafloor.detail.") =>
                        {
                            invalid(field, &reason)
                        }
                        other => sf_err(other),
                    })?,
                }
            }
            SeafloorSpec::Flat {
                depth,
                x_min,
                x_max,
            } => {
                let d = finite("seafloor.depth".into(), *depth)?;
                let a = finite("seafloor.x_min".into(), *x_min)?;
                let b = finite("seafloor.x_max".into(), *x_max)?;
                if b <= a {
                    return Err(invalid(
                        "seafloor.x_max".into(),
                        "must be greater than x_min",
                    ));
                }
                Profile::new(vec![a, b], vec![d, d]).map_err(sf_err)?
            }
        };
        let mut sources = Vec::with_capacity(self.sources.len());
        for (i, s) in self.sources.iter().enumerate() {
            let f = |name: &str| format!("source[{i}].{name}");
            let offset = |rel: DepthRef, x: f64| -> Result<f64, DescriptionError> {
                match rel {
                    DepthRef::Surface => Ok(0.0),
                    DepthRef::Seafloor => seafloor.depth_at(x).map_err(|e| {
                        invalid(f("relative_to"), &format!("seafloor under the source: {e}"))
                    }),
                }
            };
            // A depth given relative to the seafloor, made absolute: finite inputs can still
            // overflow (found by fuzzing: depth 1e308 below a seafloor at 1e308 gave z = inf).
            let placed = |name: &str, v: f64, off: f64| -> Result<f64, DescriptionError> {
                let z = v + off;
                if z.is_finite() {
                    Ok(z)
                } else {
                    Err(invalid(
                        f(name),
                        &format!("{v} below the seafloor at {off} m overflows"),
                    ))
                }
            };
            let src = match s {
                SourceSpec::Sphere {
                    x,
                    y,
                    depth,
                    relative_to,
                    radius,
                    density_contrast,
                } => {
                    let x = finite(f("x"), *x)?;
                    let y = finite(f("y"), y.unwrap_or(track_y))?;
                    let depth = finite(f("depth"), *depth)?;
                    let radius = finite(f("radius"), *radius)?;
                    let drho = finite(f("density_contrast"), *density_contrast)?;
                    if radius <= 0.0 {
                        return Err(invalid(f("radius"), "must be positive"));
                    }
                    Source::Sphere(Sphere {
                        centre: [x, y, placed("depth", depth, offset(*relative_to, x)?)?],
                        radius,
                        density_contrast: drho,
                    })
                }
                SourceSpec::Cylinder {
                    x,
                    y,
                    radius,
                    top,
                    bottom,
                    relative_to,
                    density_contrast,
                } => {
                    let x = finite(f("x"), *x)?;
                    let y = finite(f("y"), y.unwrap_or(track_y))?;
                    let radius = finite(f("radius"), *radius)?;
                    let top = finite(f("top"), *top)?;
                    let bottom = match bottom {
                        Some(b) => Some(finite(f("bottom"), *b)?),
                        None => None,
                    };
                    let drho = finite(f("density_contrast"), *density_contrast)?;
                    if radius <= 0.0 {
                        return Err(invalid(f("radius"), "must be positive"));
                    }
                    if let Some(b) = bottom {
                        if b <= top {
                            return Err(invalid(f("bottom"), "must be deeper than top"));
                        }
                    }
                    let off = offset(*relative_to, x)?;
                    Source::Cylinder(VerticalCylinder {
                        x,
                        y,
                        radius,
                        top: placed("top", top, off)?,
                        bottom: bottom.map(|b| placed("bottom", b, off)).transpose()?,
                        density_contrast: drho,
                    })
                }
                SourceSpec::Prism {
                    x_min,
                    x_max,
                    y_min,
                    y_max,
                    top,
                    bottom,
                    relative_to,
                    density_contrast,
                } => {
                    let x0 = finite(f("x_min"), *x_min)?;
                    let x1 = finite(f("x_max"), *x_max)?;
                    let y0 = finite(f("y_min"), *y_min)?;
                    let y1 = finite(f("y_max"), *y_max)?;
                    let top = finite(f("top"), *top)?;
                    let bottom = finite(f("bottom"), *bottom)?;
                    let drho = finite(f("density_contrast"), *density_contrast)?;
                    if x1 <= x0 {
                        return Err(invalid(f("x_max"), "must be greater than x_min"));
                    }
                    if y1 <= y0 {
                        return Err(invalid(f("y_max"), "must be greater than y_min"));
                    }
                    if bottom <= top {
                        return Err(invalid(f("bottom"), "must be deeper than top"));
                    }
                    let off = offset(*relative_to, 0.5 * (x0 + x1))?;
                    Source::Prism(Prism {
                        x: [x0, x1],
                        y: [y0, y1],
                        z: [placed("top", top, off)?, placed("bottom", bottom, off)?],
                        density_contrast: drho,
                    })
                }
            };
            sources.push(src);
        }
        Ok(Resolved { seafloor, sources })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[seafloor]
type = "flat"
depth = 2000.0
x_min = -100.0
x_max = 100.0

[[source]]
type = "sphere"
x = 10.0
depth = 700.0
relative_to = "seafloor"
radius = 500.0
density_contrast = -600.0

[[source]]
type = "cylinder"
x = 0.0
y = 5.0
radius = 50.0
top = 2020.0
density_contrast = 600.0

[[source]]
type = "prism"
x_min = -10.0
x_max = 10.0
y_min = -5.0
y_max = 5.0
top = 2100.0
bottom = 2200.0
density_contrast = 300.0
"#;

    fn resolve(text: &str, name: &str) -> Result<Resolved, DescriptionError> {
        let p = Path::new(name);
        WorldDescription::parse(text, p)?.resolve(
            p,
            None,
            &mut NoiseStream::new(1, "seafloor"),
            3.0,
        )
    }

    #[test]
    fn good_toml_resolves_sources_and_relative_depths() {
        let r = resolve(GOOD, "s.toml").unwrap();
        assert_eq!(r.sources.len(), 3);
        match &r.sources[0] {
            Source::Sphere(s) => assert_eq!(s.centre, [10.0, 3.0, 2700.0]),
            other => panic!("{other:?}"),
        }
        match &r.sources[1] {
            Source::Cylinder(c) => assert_eq!((c.y, c.bottom), (5.0, None)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn json_is_accepted() {
        let json = r#"{"seafloor": {"type": "flat", "depth": 1000, "x_min": 0, "x_max": 10},
                       "source": [{"type": "sphere", "x": 1, "depth": 1500, "radius": 10, "density_contrast": 5}]}"#;
        let r = resolve(json, "s.json").unwrap();
        assert_eq!(r.sources.len(), 1);
    }

    #[test]
    fn errors_name_the_field() {
        // Missing field.
        let missing = GOOD.replace("radius = 500.0\n", "");
        let e = resolve(&missing, "s.toml").unwrap_err().to_string();
        assert!(e.contains("radius"), "{e}");
        // Negative radius.
        let neg = GOOD.replace("radius = 500.0", "radius = -5.0");
        let e = resolve(&neg, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("source[0].radius") && e.contains("positive"),
            "{e}"
        );
        // NaN.
        let nan = GOOD.replace("density_contrast = 600.0", "density_contrast = nan");
        let e = resolve(&nan, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("source[1].density_contrast") && e.contains("finite"),
            "{e}"
        );
        // Unknown key, in a source and at the top level.
        let unknown = GOOD.replace("radius = 50.0", "radius = 50.0\nradiuss = 3.0");
        let e = resolve(&unknown, "s.toml").unwrap_err().to_string();
        assert!(e.contains("radiuss"), "{e}");
        let unknown_top = format!("colour = 1\n{GOOD}");
        let e = resolve(&unknown_top, "s.toml").unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
        // Bad geometry and a bad format.
        let flipped = GOOD.replace("bottom = 2200.0", "bottom = 2000.0");
        let e = resolve(&flipped, "s.toml").unwrap_err().to_string();
        assert!(e.contains("source[2].bottom"), "{e}");
        assert!(resolve(GOOD, "s.yaml").is_err());
        let bad_sf = GOOD.replace("type = \"flat\"", "type = \"synthetic\"");
        let e = resolve(&bad_sf, "s.toml").unwrap_err().to_string();
        assert!(e.contains("mean_depth") || e.contains("depth"), "{e}");
    }

    #[test]
    fn synthetic_seafloor_validation_names_the_field() {
        let text = r#"
[seafloor]
type = "synthetic"
mean_depth = 2000.0
rms_height = 100.0
length = -1.0
hurst = 0.8
x_min = 0.0
x_max = 100.0
"#;
        let e = resolve(text, "s.toml").unwrap_err().to_string();
        assert!(e.contains("seafloor.length"), "{e}");
    }

    #[test]
    fn csv_path_resolves_against_base_dir() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("prof.csv"), "x,depth\n0,2000\n100,2010\n").unwrap();
        let text = "[seafloor]\ntype = \"csv\"\nfile = \"prof.csv\"\n";
        let p = Path::new("s.toml");
        let r = WorldDescription::parse(text, p)
            .unwrap()
            .resolve(p, Some(dir.path()), &mut NoiseStream::new(1, "s"), 0.0)
            .unwrap();
        assert_eq!(r.seafloor.depth_at(50.0).unwrap(), 2005.0);
        let e = WorldDescription::parse(text, p)
            .unwrap()
            .resolve(p, None, &mut NoiseStream::new(1, "s"), 0.0)
            .unwrap_err();
        assert!(e.to_string().contains("prof.csv"), "{e}");
    }

    /// A CSV profile with `detail`: resolved from `dir`, seafloor stream of `seed`.
    fn with_detail(dir: &Path, detail: &str, seed: u64) -> Result<Resolved, DescriptionError> {
        let text = format!("[seafloor]\ntype = \"csv\"\nfile = \"prof.csv\"\n{detail}");
        let p = Path::new("s.toml");
        WorldDescription::parse(&text, p)?.resolve(
            p,
            Some(dir),
            &mut NoiseStream::new(seed, "seafloor"),
            0.0,
        )
    }

    #[test]
    fn csv_detail_adds_seeded_relief_to_the_profile() {
        let dir = tempfile::tempdir().unwrap();
        // A slope from 2000 m to 2100 m over 4 km, every 50 m.
        let rows: String = (0..=80)
            .map(|i| format!("{},{}\n", 50 * i, 2000.0 + 1.25 * i as f64))
            .collect();
        std::fs::write(dir.path().join("prof.csv"), format!("x,depth\n{rows}")).unwrap();
        let detail = "detail = { rms_height = 3.0, length = 500.0, hurst = 1.0 }\n";
        let a = with_detail(dir.path(), detail, 7).unwrap().seafloor;
        // Same seed, same truth bit for bit; another seed, another one.
        assert_eq!(a, with_detail(dir.path(), detail, 7).unwrap().seafloor);
        assert_ne!(a, with_detail(dir.path(), detail, 8).unwrap().seafloor);
        // On the 1 m default grid over the file's range, the relief around the profile.
        assert_eq!(a.range(), (0.0, 4000.0));
        assert_eq!(a.xs().len(), 4001);
        let resid: Vec<f64> = a
            .xs()
            .iter()
            .zip(a.depths())
            .map(|(x, d)| d - (2000.0 + 0.025 * x))
            .collect();
        let rms = (resid.iter().map(|r| r * r).sum::<f64>() / resid.len() as f64).sqrt();
        assert!(rms > 0.5 && rms < 8.0, "rms {rms}");
        // rms 0: the profile itself at the grid nodes; no detail: the file's own nodes.
        let zero = "detail = { rms_height = 0.0, length = 500.0, hurst = 1.0, dx = 10.0 }\n";
        let z = with_detail(dir.path(), zero, 7).unwrap().seafloor;
        assert_eq!(z.xs().len(), 401);
        for (x, d) in z.xs().iter().zip(z.depths()) {
            assert!((d - (2000.0 + 0.025 * x)).abs() < 1e-9, "{x} {d}");
        }
        assert_eq!(
            with_detail(dir.path(), "", 7).unwrap().seafloor.xs().len(),
            81
        );
        // Bad detail: the field is named; unknown keys are refused.
        for (bad, field) in [
            (
                "rms_height = -1.0, length = 500.0, hurst = 1.0",
                "seafloor.detail.rms_height",
            ),
            (
                "rms_height = 1.0, length = 0.0, hurst = 1.0",
                "seafloor.detail.length",
            ),
            (
                "rms_height = 1.0, length = 500.0, hurst = 1.5",
                "seafloor.detail.hurst",
            ),
            (
                "rms_height = 1.0, length = 500.0, hurst = 1.0, dx = 0.0",
                "seafloor.detail.dx",
            ),
        ] {
            let e = with_detail(dir.path(), &format!("detail = {{ {bad} }}\n"), 1)
                .unwrap_err()
                .to_string();
            assert!(e.contains(field), "{e}");
        }
        let typo = "detail = { rms = 1.0, length = 500.0, hurst = 1.0 }\n";
        let e = with_detail(dir.path(), typo, 1).unwrap_err().to_string();
        assert!(e.contains("rms"), "{e}");
    }

    /// Every variant, optional keys present and absent, and floats whose shortest decimal
    /// form is long (0.1 + 0.2, 776.226…, subnormals, −0.0, 1e300).
    fn awkward() -> Vec<WorldDescription> {
        let synthetic = |seed| SeafloorSpec::Synthetic {
            mean_depth: 2000.0 + 1e-9,
            rms_height: 0.1 + 0.2,
            length: 1.0 / 3.0,
            hurst: 0.8,
            slope: -0.0,
            x_min: -1_234.567_890_123_4,
            x_max: 1e300,
            dx: 5e-324,
            seed,
        };
        let sources = vec![
            SourceSpec::Sphere {
                x: 0.0,
                y: None,
                depth: crate::SPHERE_MBSF + f64::EPSILON * 1000.0,
                relative_to: DepthRef::Seafloor,
                radius: 500.0,
                density_contrast: -600.0,
            },
            SourceSpec::Cylinder {
                x: 1.0e-310,
                y: Some(-2.5),
                radius: 50.0,
                top: 0.0,
                bottom: None,
                relative_to: DepthRef::Seafloor,
                density_contrast: 1.0 / 7.0,
            },
            SourceSpec::Cylinder {
                x: 3.0,
                y: None,
                radius: 2.0,
                top: 10.0,
                bottom: Some(20.000_000_000_000_004),
                relative_to: DepthRef::Surface,
                density_contrast: 600.0,
            },
            SourceSpec::Prism {
                x_min: -10.0,
                x_max: 10.0,
                y_min: -5.0,
                y_max: 5.0,
                top: 2100.0,
                bottom: 2200.0,
                relative_to: DepthRef::Surface,
                density_contrast: 300.0,
            },
        ];
        vec![
            WorldDescription {
                seafloor: synthetic(None),
                sources: sources.clone(),
            },
            WorldDescription {
                seafloor: synthetic(Some(u64::MAX)),
                sources: vec![],
            },
            WorldDescription {
                seafloor: SeafloorSpec::Csv {
                    file: "dir/prof \"1\".csv".into(),
                    detail: None,
                },
                sources: sources[..1].to_vec(),
            },
            WorldDescription {
                seafloor: SeafloorSpec::Csv {
                    file: "p.csv".into(),
                    detail: Some(SeafloorDetail {
                        rms_height: 0.1 + 0.2,
                        length: 1.0 / 3.0,
                        hurst: 1.0,
                        dx: 5e-324,
                    }),
                },
                sources: sources[..1].to_vec(),
            },
            WorldDescription {
                seafloor: SeafloorSpec::Flat {
                    depth: 2000.0,
                    x_min: -100.0,
                    x_max: 100.0,
                },
                sources,
            },
        ]
    }

    #[test]
    fn written_descriptions_parse_back_equal() {
        let dir = tempfile::tempdir().unwrap();
        for (i, d) in awkward().into_iter().enumerate() {
            for ext in ["toml", "json"] {
                let path = dir.path().join(format!("w{i}.{ext}"));
                d.write(&path).unwrap();
                let back = WorldDescription::load(&path).unwrap();
                assert_eq!(back, d, "{}", std::fs::read_to_string(&path).unwrap());
                // Bit for bit, not only ==: −0.0 stays −0.0.
                assert_eq!(format!("{back:?}"), format!("{d:?}"));
            }
        }
    }

    #[test]
    fn an_unknown_extension_is_refused_on_writing() {
        let e = awkward()[0].to_text(Path::new("w.yaml")).unwrap_err();
        assert!(
            e.to_string().contains("w.yaml") && e.to_string().contains("unknown format"),
            "{e}"
        );
    }

    #[test]
    fn a_description_in_the_documented_format_parses() {
        // The example in this module's documentation, verbatim.
        let doc = include_str!("description.rs");
        let start = doc.find("//! ```toml\n").unwrap() + "//! ```toml\n".len();
        let end = start + doc[start..].find("//! ```\n").unwrap();
        let text: String = doc[start..end]
            .lines()
            .map(|l| {
                l.strip_prefix("//! ")
                    .unwrap_or(l.trim_start_matches("//!"))
            })
            .map(|l| format!("{l}\n"))
            .collect();
        let d = WorldDescription::parse(&text, Path::new("doc.toml")).unwrap();
        assert!(matches!(
            d.seafloor,
            SeafloorSpec::Synthetic { seed: Some(42), .. }
        ));
        assert_eq!(d.sources.len(), 1);
    }

    /// Found by fuzzing (orchestrator/fuzz, `scenario_extremes`): finite depths relative to
    /// the seafloor overflowed to inf when made absolute.
    #[test]
    fn depths_relative_to_the_seafloor_that_overflow_are_refused() {
        let flat = "[seafloor]\ntype = \"flat\"\ndepth = 1e308\nx_min = -10.0\nx_max = 10.0\n";
        for (src, field) in [
            ("type = \"sphere\"\nx = 0.0\ndepth = 1e308\nradius = 1.0", "source[0].depth"),
            ("type = \"cylinder\"\nx = 0.0\nradius = 1.0\ntop = 1e308", "source[0].top"),
            (
                "type = \"prism\"\nx_min = -1.0\nx_max = 1.0\ny_min = -1.0\ny_max = 1.0\ntop = 0.0\nbottom = 1e308",
                "source[0].bottom",
            ),
        ] {
            let text = format!(
                "{flat}[[source]]\n{src}\nrelative_to = \"seafloor\"\ndensity_contrast = 1.0\n"
            );
            let e = resolve(&text, "s.toml").unwrap_err().to_string();
            assert!(e.contains(field) && e.contains("overflows"), "{e}");
            // The same depths below the surface are fine.
            let surface = text.replace("relative_to = \"seafloor\"", "relative_to = \"surface\"");
            assert!(resolve(&surface, "s.toml").is_ok(), "{surface}");
        }
    }
}
