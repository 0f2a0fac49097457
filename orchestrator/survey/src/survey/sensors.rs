//! The SensorSuite parameters the survey's reduction and noise floor share with the FMU,
//! read as a run sets them: the loaded FMU's model-description start value, replaced by the
//! system file's binding and then by the run's overrides (`--set sensors.<name>=…`). The
//! survey declares none of these values itself.

use drape_engine::{RunConfig, System, Value};

use super::error::SurveyError;
use crate::reduce::{LeverArm, NoiseFloorSpec, Stencil};

/// The SensorSuite parameters the survey reads (SI units, as in the model description).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorParams {
    /// `lever_x`, `lever_y`, `lever_z` (m, body frame).
    pub lever: LeverArm,
    /// `normal_gradient` (s⁻²), the free-water gradient.
    pub free_water_gradient: f64,
    /// `reference_depth` (m).
    pub reference_depth: f64,
    /// `sample_rate` (Hz).
    pub sample_rate: f64,
    /// `gravimeter_sigma` (m/s²).
    pub gravimeter_sigma: f64,
    /// `depth_ppb` × `depth_range` × 1e-9 (m).
    pub depth_sigma: f64,
    /// `rate_sigma` (rad/s).
    pub rate_sigma: f64,
    /// `gravimeter_lag` (s), the time constant of `first_order_lag`.
    pub gravimeter_lag: f64,
}

/// The Real parameters [`SensorParams::read`] needs.
pub const NAMES: [&str; 11] = [
    "lever_x",
    "lever_y",
    "lever_z",
    "normal_gradient",
    "reference_depth",
    "sample_rate",
    "gravimeter_sigma",
    "depth_ppb",
    "depth_range",
    "rate_sigma",
    "gravimeter_lag",
];

/// The Real parameters `names` of component `component` of `system` as a run with overrides
/// `overrides` sets them: the override, else the system file's binding, else the model
/// description's start value.
pub fn real_parameters<const N: usize>(
    system: &System,
    component: &str,
    overrides: &[(String, String)],
    names: [&str; N],
) -> Result<[f64; N], SurveyError> {
    let values = parameters(system, component, overrides, names)?;
    let mut out = [0.0; N];
    for ((o, v), name) in out.iter_mut().zip(values).zip(names) {
        *o = match v {
            Value::Real(x) => x,
            _ => return Err(missing(component, name, "is not a Real")),
        };
    }
    Ok(out)
}

/// The Boolean parameter `name` of `component` as [`real_parameters`] reads Reals.
pub fn boolean_parameter(
    system: &System,
    component: &str,
    overrides: &[(String, String)],
    name: &str,
) -> Result<bool, SurveyError> {
    match parameters(system, component, overrides, [name])? {
        [Value::Boolean(b)] => Ok(b),
        _ => Err(missing(component, name, "is not a Boolean")),
    }
}

fn missing(component: &str, name: &str, why: &str) -> SurveyError {
    SurveyError::MissingParameter {
        component: component.to_string(),
        name: name.to_string(),
        why: why.to_string(),
    }
}

/// The values of parameters `names` of `component`: the override, else the system file's
/// binding, else the model description's start value.
fn parameters<const N: usize>(
    system: &System,
    component: &str,
    overrides: &[(String, String)],
    names: [&str; N],
) -> Result<[Value; N], SurveyError> {
    let ci = system
        .components
        .iter()
        .position(|c| c.name == component)
        .ok_or_else(|| missing(component, "(component)", "is not in the system"))?;
    let config = RunConfig {
        overrides: overrides.to_vec(),
        ..RunConfig::default()
    };
    let bindings = system
        .bindings(&config)
        .map_err(|e| SurveyError::System(e.into()))?;
    let info = system.components[ci].fmu.info();
    let mut out: Vec<Value> = Vec::with_capacity(N);
    for name in names {
        let bound = bindings
            .iter()
            .find(|b| b.0 == ci && b.1.name == name)
            .map(|b| b.2.clone());
        let start = || info.variable(name).and_then(|v| v.start.clone());
        out.push(
            bound
                .or_else(start)
                .ok_or_else(|| missing(component, name, "has no start value"))?,
        );
    }
    out.try_into()
        .map_err(|_| missing(component, "(parameters)", "count mismatch"))
}

impl SensorParams {
    /// The parameters of component `component` of `system` under `overrides`.
    pub fn read(
        system: &System,
        component: &str,
        overrides: &[(String, String)],
    ) -> Result<SensorParams, SurveyError> {
        let [lx, ly, lz, gradient, reference_depth, sample_rate, gravimeter_sigma, ppb, range, rate_sigma, gravimeter_lag] =
            real_parameters(system, component, overrides, NAMES)?;
        Ok(SensorParams {
            lever: LeverArm {
                x: lx,
                y: ly,
                z: lz,
            },
            free_water_gradient: gradient,
            reference_depth,
            sample_rate,
            gravimeter_sigma,
            // ppb · range · 1e-9: the FMU's σ_z (it multiplies ppb · 1e-9 · range, 2 ulp apart)
            depth_sigma: ppb * range * 1e-9,
            rate_sigma,
            gravimeter_lag,
        })
    }

    /// The noise-floor inputs of a stationary vehicle with these sensors, the stencil and the
    /// low-pass cutoff (Hz).
    pub fn noise_floor_spec(&self, stencil: Stencil, cutoff_hz: f64) -> NoiseFloorSpec {
        NoiseFloorSpec {
            stencil,
            sample_rate_hz: self.sample_rate,
            cutoff_hz,
            depth_sigma: self.depth_sigma,
            gravimeter_sigma: self.gravimeter_sigma,
            rate_sigma: self.rate_sigma,
            free_water_gradient: self.free_water_gradient,
            lever: self.lever,
            ..NoiseFloorSpec::default()
        }
    }
}
