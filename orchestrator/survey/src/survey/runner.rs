//! One survey run through the real FMUs, and its reduction.
//!
//! For a [`RunSpec`] (scenario case, planner mode, estimator on/off, gravimeter sampling
//! mode, seed) the runner writes the SensorSuite's world description, derives every parameter
//! override (the same lever arm, free-water gradient and reference depth are given to the
//! SensorSuite and to [`crate::reduce`]), runs `systems/auv_survey.ssd` in memory, reduces
//! the record with both stencils and returns the statistics. Runs are independent (own FMU
//! instances, own world file) and deterministic per seed; [`Survey::run_all`] runs them in
//! parallel on the rayon pool.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use drape_world::description::WorldDescription;
use drape_world::rng::NoiseStream;
use drape_world::world::World;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::SurveyError;
use super::prior_map::PriorMapQuality;
use super::scenario::{ResolvedCase, Scenario, Seafloor, StartDepth};
use super::sensors::SensorParams;
use crate::reduce::stencil::{third_derivative, THIRD_DIFFERENCE_HALF_WIDTH};
use crate::reduce::{
    self, AttitudeSeries, Butterworth, Channels, Cutoff, FreeWater, ReduceOptions, ResponseModel,
    Speed, Stencil,
};
use drape_engine::{LoadOptions, RunConfig, System};

/// Component names in `systems/auv_survey.ssd`.
pub const VEHICLE: &str = "vehicle";
pub const SENSORS: &str = "sensors";
pub const PLANNER: &str = "planner";
pub const CONTROLLER: &str = "controller";

/// Spatial resolution of the low-pass (m, a full wavelength: fc = u/λ, docs/post-processing.md).
pub const RESOLUTION: f64 = 10.0;

/// The calibration line of `cal:delay`: the planner and seed of the run on which a
/// gravimeter's delay is estimated once, then applied to every run with that gravimeter
/// (docs/post-processing.md, "Calibrated delay"). Constant altitude over the rough seafloor
/// moves the vehicle most inside the band, so its delay is the best determined (50.0–50.4 ms
/// over 100 seeds with `interval_mean`, against 49.8–50.6 ms on the smoothed planner's lines
/// and 29–64 ms on the optimal planner's; results/seeds100/magma_chamber/summary.csv). Seed
/// 0 is never a survey seed (they start at 1).
pub const CALIBRATION_PLANNER: &str = "constant_altitude";
pub const CALIBRATION_SEED: u32 = 0;

/// One calibration: the delay and its interval [value, low, high] (s), or why it failed.
type Calibration = Result<[f64; 3], String>;

/// Columns recorded from each run.
pub const COLUMNS: &[&str] = &[
    "vehicle.x",
    "vehicle.z",
    "sensors.gravimeter",
    "sensors.gravimeter_time",
    "sensors.depth",
    "sensors.pitch",
    "sensors.pitch_rate",
    "sensors.roll",
    "sensors.roll_rate",
    "sensors.true_anomaly",
    "sensors.true_seafloor_depth",
    "sensors.true_altitude",
    "planner.z_goal",
    "controller.saturated_commands",
];

/// One configuration of the case study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Index into the scenario's cases.
    pub case: usize,
    /// Planner `mode` item name (e.g. `smoothed`).
    pub planner: String,
    /// EstimatorController `estimator_enabled`.
    pub estimator: bool,
    /// SensorSuite `gravimeter_sampling` item name.
    pub sampling: String,
    /// Master seed of the SensorSuite (noise streams and seafloor realisation).
    pub seed: u32,
    /// The seafloor statistics (the scenario's unless a study varies them).
    pub seafloor: Seafloor,
    /// The prior map's quality (the scenario's unless a study varies it); left out of the
    /// task line when default, so that default plans keep their identity.
    #[serde(default, skip_serializing_if = "PriorMapQuality::is_default")]
    pub prior_map: PriorMapQuality,
    /// Further `component.variable` overrides (studies), applied last.
    pub extra: Vec<(String, String)>,
    /// Keep the series for figures.
    pub keep_series: bool,
}

impl RunSpec {
    /// A short label for messages.
    pub fn label(&self) -> String {
        format!(
            "case {} planner {} estimator {} sampling {} seed {}",
            self.case,
            self.planner,
            if self.estimator { "on" } else { "off" },
            self.sampling,
            self.seed
        )
    }
}

/// Series of one run kept for figures (SI units).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub x: Vec<f64>,
    /// True depth of the centre of motion.
    pub z: Vec<f64>,
    pub seafloor: Vec<f64>,
    pub true_anomaly: Vec<f64>,
    /// Along-track position and recovered anomaly (3-point stencil) over the window.
    pub x_window: Vec<f64>,
    pub recovered: Vec<f64>,
    /// The same with the estimated delay applied to the VIGA (empty if not computed).
    pub recovered_delay: Vec<f64>,
    /// The seafloor anomaly: the field at the seafloor under each `x` (Fig. 7's black curve).
    pub seafloor_anomaly: Vec<f64>,
    /// Time of each row and the planner's depth setpoint `z_goal` (`drape fit-snr` reads the
    /// setpoint velocity at each update from it).
    pub time: Vec<f64>,
    pub z_goal: Vec<f64>,
}

/// Statistics of one reduction (m/s²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StencilStats {
    /// std(recovered − true anomaly at the gravimeter) over the window (Table II "Std. Deviation").
    pub std: f64,
    /// Mean recovered anomaly over the window (Table II "Signal Mean").
    pub mean: f64,
    /// Mean true anomaly over the window.
    pub mean_true: f64,
}

/// One run reduced (3-point stencil) with an estimated gravimeter response.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResponseStats {
    /// The response model's label (`delay`, `lag`, `fir:N`).
    pub model: String,
    pub stats: StencilStats,
    /// Estimated delay (s, positive = late) and its interval [value, low, high].
    pub delay: [f64; 3],
    /// Estimated time constant (s) and its interval (lag only; NaN otherwise; an unbounded
    /// bound is NaN).
    pub time_constant: [f64; 3],
    /// The estimate warned that it is poorly determined (or failed).
    pub poorly_determined: bool,
    /// Why the response could not be estimated on this run (then the stats are NaN).
    pub error: Option<String>,
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub spec: RunSpec,
    pub three_point: StencilStats,
    pub five_point: StencilStats,
    /// The true anomaly's extreme (largest magnitude, signed) in the window, and the recovered
    /// anomaly (3-point) at the same sample (m/s²): the peak signal and how well it is recovered.
    pub peak_true: f64,
    pub recovered_at_peak: f64,
    /// Lowest true altitude over the whole run and over the evaluation window (m).
    pub min_altitude: f64,
    pub min_altitude_window: f64,
    /// Mean true altitude over the window (m).
    pub mean_altitude_window: f64,
    /// rms over the window of the vehicle's jerk in the filter's pass band (m/s³): the true
    /// depth low-passed by the same zero-phase Butterworth, then differentiated three times.
    /// Eq 8 turns it into noise as |δ|·jerk for a timing offset δ.
    pub inband_jerk_rms: f64,
    /// The planner's setpoint `z_goal` over the window: rms of its jerk after the same
    /// low-pass (in band) and of its raw third difference (all frequencies), m/s³.
    pub setpoint_inband_jerk_rms: f64,
    pub setpoint_jerk_rms: f64,
    /// Commands clipped to tau_max during the run.
    pub saturated_commands: f64,
    /// Depth held by constant depth (the prior map's shallowest point minus the clearance).
    pub constant_depth: f64,
    /// The seafloor along the line (1 m steps): rms of its slope and std of its depth (m).
    pub seafloor_rms_slope: f64,
    pub seafloor_std: f64,
    /// The same run reduced with each estimated response (each of [`Survey`]'s `responses`).
    pub responses: Vec<ResponseStats>,
    /// Wall-clock time of the simulation and reduction, s.
    pub elapsed_s: f64,
    /// Of that, the simulation through the FMUs (world, system run, recording), s; the rest
    /// is the reduction (bench section 4a).
    #[serde(default)]
    pub simulate_s: f64,
    pub series: Option<Series>,
}

/// A loaded system plus a scenario: everything needed to run configurations.
pub struct Survey {
    pub system: System,
    pub scenario: Scenario,
    /// Planner `mode` items of the loaded Planner FMU, in order.
    pub planner_modes: Vec<String>,
    /// SensorSuite `gravimeter_sampling` items, in order.
    pub sampling_modes: Vec<String>,
    /// Problems with the system file that affect the results (reported in the summary).
    pub warnings: Vec<String>,
    /// The SensorSuite's lever arm, free-water gradient, σ's… as the system file sets them
    /// (model-description start values and bindings), before a run's overrides.
    pub sensors: SensorParams,
    /// When set, every run's recording is also written to `<dir>/<label>.csv`.
    pub dump_dir: Option<PathBuf>,
    /// Gravimeter responses estimated on every run besides the raw reduction.
    pub responses: Vec<ResponseModel>,
    /// When set, a caught signal makes [`Survey::run`] refuse to start and end a running
    /// simulation at its next step boundary ([`SurveyError::RunInterrupted`]).
    pub interrupt: Option<drape_engine::output::Interrupt>,
    /// `cal:delay` calibrations, by calibration spec (JSON), computed once on first use.
    calibrations: Mutex<HashMap<String, Arc<OnceLock<Calibration>>>>,
    work: tempfile::TempDir,
    counter: AtomicUsize,
}

/// Where the shipped system file is: `systems/auv_survey.ssd` under the current directory,
/// else beside this crate's sources.
pub fn default_system_path() -> PathBuf {
    let local = PathBuf::from("systems/auv_survey.ssd");
    if local.is_file() {
        local
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../systems/auv_survey.ssd")
    }
}

fn enum_items(
    system: &System,
    component: &str,
    variable: &str,
) -> Result<Vec<String>, SurveyError> {
    let none = || SurveyError::NoEnumeration {
        component: component.to_string(),
        variable: variable.to_string(),
    };
    let c = system
        .components
        .iter()
        .find(|c| c.name == component)
        .ok_or_else(none)?;
    let info = c.fmu.info();
    let var = info.variable(variable).ok_or_else(none)?;
    let ty = var.declared_type.as_deref().ok_or_else(none)?;
    let items = info.enumeration(ty).ok_or_else(none)?;
    let mut items: Vec<_> = items.to_vec();
    items.sort_by_key(|i| i.value);
    Ok(items.into_iter().map(|i| i.name).collect())
}

impl Survey {
    /// The planner modes run when none are named: every mode the Planner FMU offers
    /// (`optimal` included, on the survey's prior map).
    pub fn default_planners(&self) -> Vec<String> {
        self.planner_modes.clone()
    }

    /// Load the system and check that it has what the case study needs.
    pub fn new(
        system_path: &Path,
        load: &LoadOptions,
        scenario: Scenario,
    ) -> Result<Survey, SurveyError> {
        let system = System::load(system_path, load)?;
        let planner_modes = enum_items(&system, PLANNER, "mode")?;
        let sampling_modes = enum_items(&system, SENSORS, "gravimeter_sampling")?;
        // A `[planner.<mode>]` table for a mode the FMU lacks is a typo, not a new planner.
        if let Some(name) = scenario
            .planners
            .keys()
            .find(|p| !planner_modes.contains(p))
        {
            return Err(SurveyError::Scenario(format!(
                "[planner.{name}]: the Planner FMU has no mode `{name}` (it offers: {})",
                planner_modes.join(", ")
            )));
        }
        let warnings = Vec::new();
        let connected = |sc: &str, sv: &str, ec: &str, ev: &str| {
            system.connections.iter().any(|c| {
                c.from.component == sc
                    && c.from.variable == sv
                    && c.to.component == ec
                    && c.to.variable == ev
            })
        };
        if !connected(VEHICLE, "z_ddot_start", SENSORS, "z_ddot_start") {
            // The SensorSuite reconstructs the acceleration inside each step from its right
            // limit at the start (docs/sensor-suite.md); unconnected, it would read 0 there.
            // The system file is the user's: refused, not rewired behind their back.
            return Err(SurveyError::MissingConnection {
                system: system_path.to_path_buf(),
                from: format!("{VEHICLE}.z_ddot_start"),
                to: format!("{SENSORS}.z_ddot_start"),
            });
        }
        Survey::finish(system, scenario, planner_modes, sampling_modes, warnings)
    }

    fn finish(
        system: System,
        scenario: Scenario,
        planner_modes: Vec<String>,
        sampling_modes: Vec<String>,
        warnings: Vec<String>,
    ) -> Result<Survey, SurveyError> {
        let work = tempfile::Builder::new()
            .prefix("drape-survey-")
            .tempdir()
            .map_err(|source| SurveyError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        let sensors = SensorParams::read(&system, SENSORS, &[])?;
        Ok(Survey {
            sensors,
            system,
            scenario,
            planner_modes,
            sampling_modes,
            warnings,
            dump_dir: None,
            responses: ResponseModel::ESTIMATED.to_vec(),
            interrupt: None,
            calibrations: Mutex::new(HashMap::new()),
            work,
            counter: AtomicUsize::new(0),
        })
    }

    /// A spec with the scenario's seafloor and no extra overrides.
    pub fn spec(
        &self,
        case: usize,
        planner: &str,
        estimator: bool,
        sampling: &str,
        seed: u32,
    ) -> RunSpec {
        RunSpec {
            case,
            planner: planner.to_string(),
            estimator,
            sampling: sampling.to_string(),
            seed,
            seafloor: self.scenario.seafloor.clone(),
            prior_map: self.scenario.prior_map,
            extra: Vec::new(),
            keep_series: false,
        }
    }

    /// Write the world description of a spec into the work directory (one file per call).
    fn write_world(&self, spec: &RunSpec) -> Result<(PathBuf, WorldDescription), SurveyError> {
        let n = self.counter.fetch_add(1, Ordering::Relaxed);
        let path = self.work.path().join(format!("world_{n}.toml"));
        let desc = match &self.scenario.site {
            None => self.scenario.world_description(spec.case, &spec.seafloor)?,
            // A site's truth: its map (written beside the world file) plus seeded detail.
            Some(site) => {
                let truth = path.with_extension("truth.csv");
                let (lo, hi) = self.scenario.seafloor_range();
                let csv = super::prior_map::to_csv(&site.rows(lo, hi));
                std::fs::write(&truth, csv).map_err(|source| SurveyError::Io {
                    path: truth.clone(),
                    source,
                })?;
                site.world(&truth, spec.seafloor.length, spec.seafloor.hurst)
            }
        };
        desc.write(&path).map_err(|e| SurveyError::World {
            file: path.clone(),
            message: e.to_string(),
        })?;
        Ok((path, desc))
    }

    /// The world the SensorSuite builds from `desc` (written to `world_file`, which names it
    /// in errors) with its `seed`, built in-process by the same code (the prior bathymetry
    /// map, and the seafloor anomaly of Fig. 7): the `seafloor` stream of `seed`, the track at
    /// y = 0 (the SensorSuite's `track_y` default), without normal gradient or relief.
    pub fn world(
        &self,
        desc: &WorldDescription,
        world_file: &Path,
        seed: u32,
    ) -> Result<World, SurveyError> {
        let mut stream = NoiseStream::new(u64::from(seed), "seafloor");
        let resolved = desc
            .resolve(world_file, None, &mut stream, 0.0)
            .map_err(|e| SurveyError::World {
                file: world_file.to_path_buf(),
                message: e.to_string(),
            })?;
        Ok(resolved.into_world(0.0, None, None))
    }

    /// The run configuration (every override) of a spec; also returns the constant depth.
    pub fn config(
        &self,
        spec: &RunSpec,
        world_file: &Path,
        world: &World,
    ) -> Result<(RunConfig, f64), SurveyError> {
        let sc = &self.scenario;
        let case: ResolvedCase = sc.resolve_case(spec.case)?;
        let (x0, _) = sc.x_range();
        let (map_file, shallowest) = self.prior_map(spec, world_file, world)?;
        let altitude = sc.survey.altitude;
        let constant_depth = shallowest - altitude;
        // The vehicle starts on the planner's depth, as the scenario declares the mode starts.
        let z0 = match (sc.start_depth(&spec.planner), &sc.site) {
            (StartDepth::HeldDepth, _) => constant_depth,
            // On a site the start is planned on its map (the truth is not known before).
            (StartDepth::Altitude, Some(site)) => site.depth_at(x0) - altitude,
            (StartDepth::Altitude, None) => {
                world.seafloor_depth(x0).map_err(|e| SurveyError::World {
                    file: world_file.to_path_buf(),
                    message: e.to_string(),
                })? - altitude
            }
        };
        let mut c = RunConfig::default()
            .stop_time(sc.duration())
            .columns(COLUMNS.iter().map(|s| s.to_string()).collect());
        let f = |v: f64| format!("{v:?}");
        // Vehicle: start on the track's first point, on the planner's depth.
        c.overrides.extend([
            (format!("{VEHICLE}.x0"), f(x0)),
            (format!("{VEHICLE}.u"), f(sc.track.speed)),
            (format!("{VEHICLE}.z0"), f(z0)),
        ]);
        c.overrides.extend(self.sensor_overrides(spec, world_file));
        c.overrides
            .extend(self.planner_overrides(spec, &case, shallowest, &map_file));
        // EstimatorController.
        c.overrides.push((
            format!("{CONTROLLER}.estimator_enabled"),
            spec.estimator.to_string(),
        ));
        c.overrides.extend(spec.extra.iter().cloned());
        Ok((c, constant_depth))
    }

    /// Write the prior map the Planner is given for `spec` beside its world file; returns the
    /// map's file and its shallowest point over the track.
    fn prior_map(
        &self,
        spec: &RunSpec,
        world_file: &Path,
        world: &World,
    ) -> Result<(PathBuf, f64), SurveyError> {
        let (x0, x1) = self.scenario.x_range();
        // The Planner sees only the prior map (smoothed truth + seeded error, or a site's
        // own map), never the truth.
        spec.prior_map.validate()?;
        let map = match &self.scenario.site {
            Some(site) => site.rows(x0 - PRIOR_MAP_MARGIN, x1 + PRIOR_MAP_MARGIN),
            None => super::prior_map::make(
                &world.seafloor,
                x0,
                x1,
                PRIOR_MAP_MARGIN,
                spec.seed,
                &spec.prior_map,
            ),
        };
        let map_file = world_file.with_extension("prior.csv");
        std::fs::write(&map_file, super::prior_map::to_csv(&map)).map_err(|source| {
            SurveyError::Io {
                path: map_file.clone(),
                source,
            }
        })?;
        // Constant depth holds the prior map's shallowest point over the track minus the
        // survey altitude (the Planner's `use_depth_target = false` rule): what a real survey
        // knows before it dives. The map's error (a few metres rms) and its beam smoothing of
        // the peaks eat into the 20 m clearance; below that, the Planner's safety clamp (the
        // measured altitude against `altitude_min_safe`) is the last margin
        // (docs/case-study.md, "Altitudes").
        let shallowest = super::prior_map::shallowest(&map, x0, x1);
        if !shallowest.is_finite() {
            return Err(SurveyError::World {
                file: map_file,
                message: "the prior map does not cover the track".to_string(),
            });
        }
        Ok((map_file, shallowest))
    }

    /// SensorSuite: world, seed, sampling, and the quantities the reduction must share.
    fn sensor_overrides(&self, spec: &RunSpec, world_file: &Path) -> Vec<(String, String)> {
        let f = |v: f64| format!("{v:?}");
        let sn = &self.sensors;
        [
            ("scenario", world_file.display().to_string()),
            ("seed", spec.seed.to_string()),
            ("gravimeter_sampling", spec.sampling.clone()),
            ("lever_x", f(sn.lever.x)),
            ("lever_y", f(sn.lever.y)),
            ("lever_z", f(sn.lever.z)),
            ("normal_gradient_enabled", "true".into()),
            ("normal_gradient", f(sn.free_water_gradient)),
            ("reference_depth", f(sn.reference_depth)),
        ]
        .into_iter()
        .map(|(name, value)| (format!("{SENSORS}.{name}"), value))
        .collect()
    }

    /// Planner: mode, envelope, and constant depth by the planner's own prior-map rule.
    fn planner_overrides(
        &self,
        spec: &RunSpec,
        case: &ResolvedCase,
        shallowest: f64,
        map_file: &Path,
    ) -> Vec<(String, String)> {
        let f = |v: f64| format!("{v:?}");
        let sc = &self.scenario;
        let sv = &sc.survey;
        let (x0, _) = sc.x_range();
        [
            ("mode", spec.planner.clone()),
            ("altitude_target", f(sv.altitude)),
            ("altitude_min", f(sv.altitude_min)),
            ("altitude_max", f(sv.altitude_max)),
            ("altitude_min_safe", f(sv.altitude_min_safe)),
            ("use_depth_target", "false".into()),
            ("prior_shallowest_seafloor_depth", f(shallowest)),
            ("prior_map_csv", map_file.display().to_string()),
            ("x_start", f(x0)),
            ("speed", f(sc.track.speed)),
            ("mbsf", f(case.planner_mbsf)),
            ("anomaly_gm", f(case.planner_gm)),
        ]
        .into_iter()
        .map(|(name, value)| (format!("{PLANNER}.{name}"), value))
        .collect()
    }

    /// The SensorSuite parameters of a run with overrides `extra` (its `RunSpec::extra`).
    pub fn sensor_params(&self, extra: &[(String, String)]) -> Result<SensorParams, SurveyError> {
        if extra.is_empty() {
            return Ok(self.sensors);
        }
        SensorParams::read(&self.system, SENSORS, extra)
    }

    /// Reduction options matching a run's SensorSuite parameters `sensors`.
    pub fn reduce_options(&self, sensors: &SensorParams, stencil: Stencil) -> ReduceOptions {
        ReduceOptions {
            stencil,
            lever: sensors.lever,
            free_water: FreeWater {
                gradient: sensors.free_water_gradient,
                reference_depth: sensors.reference_depth,
            },
            cutoff: Cutoff::Resolution {
                resolution: RESOLUTION,
                speed: Speed::Fixed(self.scenario.track.speed),
            },
            // the raw reduction; the responses are added per run (`Survey::responses`)
            response: reduce::ResponseOptions::default(),
            ..ReduceOptions::default()
        }
    }

    /// The calibration line of `spec`'s gravimeter: the same case, sampling, seafloor and
    /// overrides (but the planner's), flown at constant altitude with the estimator on, seed
    /// [`CALIBRATION_SEED`].
    pub fn calibration_spec(&self, spec: &RunSpec) -> RunSpec {
        let planner_prefix = format!("{PLANNER}.");
        RunSpec {
            case: spec.case,
            planner: CALIBRATION_PLANNER.to_string(),
            estimator: true,
            sampling: spec.sampling.clone(),
            seed: CALIBRATION_SEED,
            seafloor: spec.seafloor.clone(),
            // Constant altitude does not fly on the map: one calibration for every quality.
            prior_map: PriorMapQuality::default(),
            extra: spec
                .extra
                .iter()
                .filter(|(k, _)| !k.starts_with(&planner_prefix))
                .cloned()
                .collect(),
            keep_series: false,
        }
    }

    /// The cell of calibration line `cal` (a [`Survey::calibration_spec`]).
    fn calibration_cell(&self, cal: &RunSpec) -> Arc<OnceLock<Calibration>> {
        let key = serde_json::to_string(cal).unwrap_or_default();
        let mut map = self
            .calibrations
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        map.entry(key).or_default().clone()
    }

    /// The calibrated delay of `spec`'s gravimeter [value, low, high] (s): estimated (model
    /// `delay`) on its calibration line the first time it is asked for, then reused.
    pub fn calibrated_delay(&self, spec: &RunSpec) -> Calibration {
        let cal = self.calibration_spec(spec);
        self.calibration_cell(&cal)
            .get_or_init(|| {
                let estimate = match self.run_with(&cal, &[ResponseModel::Delay]) {
                    Err(e) => Err(e.to_string()),
                    Ok(r) => match r.responses.into_iter().next() {
                        Some(s) if s.error.is_none() && s.delay[0].is_finite() => Ok(s.delay),
                        Some(s) => Err(s.error.unwrap_or_else(|| "no delay estimate".into())),
                        None => Err("no estimate".into()),
                    },
                };
                estimate.map_err(|e| format!("calibration line ({}): {e}", cal.label()))
            })
            .clone()
    }

    /// Use `delay` as the calibration of `spec`'s gravimeter (a task file carries the
    /// planning process's calibrations, so a worker does not fly the line again). A
    /// calibration already computed is kept.
    pub fn preset_calibration(&self, spec: &RunSpec, delay: [f64; 3]) {
        let _ = self
            .calibration_cell(&self.calibration_spec(spec))
            .set(Ok(delay));
    }

    /// Run one configuration through the FMUs and reduce it.
    pub fn run(&self, spec: &RunSpec) -> Result<RunResult, SurveyError> {
        self.run_with(spec, &self.responses)
    }

    /// Runs `spec` through the FMUs: writes its world, runs the system in memory (stopping
    /// at a signal), keeps the recording (and dumps it when asked), removes the files.
    fn simulate(&self, spec: &RunSpec, label: &str) -> Result<Simulated, SurveyError> {
        let label = label.to_string();
        let signal = || self.interrupt.as_ref().and_then(|i| i.received());
        if let Some(signal) = signal() {
            return Err(SurveyError::RunInterrupted {
                label,
                signal,
                started: false,
            });
        }
        let (world_file, desc) = self.write_world(spec)?;
        let world = self.world(&desc, &world_file, spec.seed)?;
        let (config, constant_depth) = self.config(spec, &world_file, &world)?;
        let (seafloor_rms_slope, seafloor_std) = relief_stats(&world, &self.scenario, spec)?;
        let mut memory =
            drape_engine::observer::MemoryObserver::new().select(config.columns.clone());
        let ran = match &self.interrupt {
            // Checked at every step boundary, as `drape run` does.
            Some(i) => self.system.run(&config, &mut [&mut memory, &mut i.clone()]),
            None => self.system.run(&config, &mut [&mut memory]),
        };
        if let Err(source) = ran {
            return Err(match signal() {
                Some(signal) => SurveyError::RunInterrupted {
                    label,
                    signal,
                    started: true,
                },
                None => SurveyError::Run {
                    label,
                    source: Box::new(source),
                },
            });
        }
        let rec = memory.into_recording();
        let _ = std::fs::remove_file(&world_file);
        let _ = std::fs::remove_file(world_file.with_extension("truth.csv"));
        let map_file = world_file.with_extension("prior.csv");
        if let Some(dir) = &self.dump_dir {
            let name: String = label
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            write_recording(&dir.join(format!("{name}.csv")), &rec)?;
            // The prior map the Planner was given, beside its run (what the planner saw).
            let dest = dir.join(format!("{name}.prior_map.csv"));
            std::fs::copy(&map_file, &dest).map_err(|source| SurveyError::Io {
                path: dest.clone(),
                source,
            })?;
        }
        let _ = std::fs::remove_file(&map_file);
        Ok(Simulated {
            rec,
            world,
            constant_depth,
            seafloor_rms_slope,
            seafloor_std,
        })
    }

    /// Each gravimeter response of `response_models` estimated (or, for `cal:delay`, applied)
    /// on one run: its statistics, and the series recovered with `delay` when kept. A
    /// response that cannot be estimated on this run is recorded, not fatal.
    fn responses(
        &self,
        spec: &RunSpec,
        reducer: &reduce::Reducer<'_>,
        sensors: &SensorParams,
        response_models: &[ResponseModel],
        label: &str,
    ) -> Result<(Vec<ResponseStats>, Vec<f64>), SurveyError> {
        let mut responses = Vec::new();
        let mut recovered_delay = Vec::new();
        for model in response_models {
            let mut opt = self.reduce_options(sensors, Stencil::ThreePoint);
            // `cal:delay` is applied as the fixed delay of its calibration line.
            let calibrated = (*model == ResponseModel::CalibratedDelay)
                .then(|| self.calibrated_delay(spec))
                .transpose();
            // A response that cannot be estimated on this run is recorded, not fatal.
            let reduced = calibrated.clone().and_then(|cal| {
                opt.response.model = cal.map_or(*model, |d| ResponseModel::FixedDelay(d[0]));
                reducer.reduce(&opt).map_err(|e| e.to_string())
            });
            let calibrated = calibrated.ok().flatten();
            let r = match reduced {
                Ok(r) => r,
                Err(e) => {
                    responses.push(ResponseStats {
                        model: model.label(),
                        stats: StencilStats {
                            std: f64::NAN,
                            mean: f64::NAN,
                            mean_true: f64::NAN,
                        },
                        delay: [f64::NAN; 3],
                        time_constant: [f64::NAN; 3],
                        poorly_determined: true,
                        error: Some(e.to_string()),
                    });
                    continue;
                }
            };
            let est = r.response.as_ref();
            // A bound the data do not determine (a lag's τ at 0: [0, ∞)) is kept as NaN, a
            // statistic that could not be computed: per-run files hold finite reals or NaN, and
            // the summary skips both alike.
            let p = |e: Option<&reduce::ParamEstimate>| {
                e.map_or([f64::NAN; 3], |p| {
                    [p.value, p.low, p.high].map(|x| if x.is_finite() { x } else { f64::NAN })
                })
            };
            if spec.keep_series && *model == ResponseModel::Delay {
                recovered_delay = r.recovered_in_window().to_vec();
            }
            responses.push(ResponseStats {
                model: model.label(),
                stats: stencil_stats(&r, label)?,
                delay: calibrated.unwrap_or_else(|| p(est.and_then(|e| e.delay.as_ref()))),
                time_constant: p(est.and_then(|e| e.time_constant.as_ref())),
                poorly_determined: est.is_some_and(|e| !e.warnings.is_empty()),
                error: None,
            });
        }
        Ok((responses, recovered_delay))
    }

    fn run_with(
        &self,
        spec: &RunSpec,
        response_models: &[ResponseModel],
    ) -> Result<RunResult, SurveyError> {
        let started = Instant::now();
        let label = spec.label();
        let sim = self.simulate(spec, &label)?;
        let simulate_s = started.elapsed().as_secs_f64();
        let rec = &sim.rec;
        let col = |name: &str| column(rec, &label, name);
        // The reductions of one record (two stencils, one per response) share their steps.
        let reducer = reduce::Reducer::new(channels(rec, &label)?);
        let reduce_with = |opt: &ReduceOptions| {
            reducer.reduce(opt).map_err(|source| SurveyError::Reduce {
                label: label.clone(),
                source,
            })
        };
        let sensors = self.sensor_params(&spec.extra)?;
        let r3 = reduce_with(&self.reduce_options(&sensors, Stencil::ThreePoint))?;
        let r5 = reduce_with(&self.reduce_options(&sensors, Stencil::FivePoint))?;
        let (responses, recovered_delay) =
            self.responses(spec, &reducer, &sensors, response_models, &label)?;
        let (peak_true, recovered_at_peak) = peak(&r3);
        let altitude = col("sensors.true_altitude")?;
        let w = r3.window;
        let win_alt = &altitude[w.start..w.end];
        let min_of = |s: &[f64]| s.iter().cloned().fold(f64::INFINITY, f64::min);
        let jerk = Jerk::of(col("vehicle.z")?, col("planner.z_goal")?, &r3, &label)?;
        let saturated = col("controller.saturated_commands")?
            .last()
            .copied()
            .unwrap_or(0.0);
        let series = if spec.keep_series {
            Some(series(&sim, &r3, recovered_delay, &label)?)
        } else {
            None
        };
        Ok(RunResult {
            spec: spec.clone(),
            peak_true,
            recovered_at_peak,
            three_point: stencil_stats(&r3, &label)?,
            five_point: stencil_stats(&r5, &label)?,
            min_altitude: min_of(altitude),
            min_altitude_window: min_of(win_alt),
            mean_altitude_window: win_alt.iter().sum::<f64>() / win_alt.len().max(1) as f64,
            inband_jerk_rms: jerk.inband,
            setpoint_inband_jerk_rms: jerk.setpoint_inband,
            setpoint_jerk_rms: jerk.setpoint_raw,
            saturated_commands: saturated,
            constant_depth: sim.constant_depth,
            seafloor_rms_slope: sim.seafloor_rms_slope,
            seafloor_std: sim.seafloor_std,
            responses,
            elapsed_s: started.elapsed().as_secs_f64(),
            simulate_s,
            series,
        })
    }

    /// Run every spec in parallel (results in the order of `specs`); `progress` is called
    /// after each finished run.
    pub fn run_all(
        &self,
        specs: &[RunSpec],
        progress: &(dyn Fn() + Sync),
    ) -> Vec<Result<RunResult, SurveyError>> {
        specs
            .par_iter()
            .map(|s| {
                let r = self.run(s);
                progress();
                r
            })
            .collect()
    }
}

/// rms slope and std of depth of the seafloor along the line, at 1 m steps.
fn relief_stats(world: &World, sc: &Scenario, spec: &RunSpec) -> Result<(f64, f64), SurveyError> {
    let (x0, x1) = sc.x_range();
    let n = (x1 - x0).floor() as usize;
    let mut d = Vec::with_capacity(n + 1);
    for i in 0..=n {
        d.push(
            world
                .seafloor_depth(x0 + i as f64)
                .map_err(|e| SurveyError::World {
                    file: PathBuf::from(spec.label()),
                    message: e.to_string(),
                })?,
        );
    }
    let slope =
        d.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / (d.len() - 1).max(1) as f64;
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let var = d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64;
    Ok((slope.sqrt(), var.sqrt()))
}

/// Prior map beyond the track's ends, m (the optimal planner's horizon looks 360 m ahead).
pub const PRIOR_MAP_MARGIN: f64 = 500.0;

/// rms over rows [start, end) of the raw central third difference of `z` (all frequencies).
pub fn raw_jerk(z: &[f64], dt: f64, start: usize, end: usize) -> f64 {
    rms_jerk(z, dt, start, end)
        .ok()
        .flatten()
        .unwrap_or(f64::NAN)
}

/// rms over input rows [start, end) of the third derivative of `z` low-passed by the
/// zero-phase 5th-order Butterworth at `cutoff_hz` (central third-difference stencil).
pub fn inband_jerk(
    z: &[f64],
    dt: f64,
    cutoff_hz: f64,
    start: usize,
    end: usize,
) -> Result<f64, reduce::ReduceError> {
    let f = Butterworth::lowpass(reduce::butter::DEFAULT_ORDER, cutoff_hz, 1.0 / dt)?;
    let zf = f.filtfilt(z)?;
    rms_jerk(&zf, dt, start, end)?.ok_or(reduce::ReduceError::TooShort {
        what: "in-band jerk window",
        len: 0,
        min: 1,
    })
}

/// rms of [`third_derivative`] of `z` over rows [start, end) that have two samples on each
/// side; `None` when there are none.
fn rms_jerk(
    z: &[f64],
    dt: f64,
    start: usize,
    end: usize,
) -> Result<Option<f64>, reduce::ReduceError> {
    let h = THIRD_DIFFERENCE_HALF_WIDTH;
    let lo = start.max(h);
    let hi = end.min(z.len().saturating_sub(h));
    if hi <= lo {
        return Ok(None);
    }
    let jerk = third_derivative(&z[lo - h..hi + h], dt)?;
    let ss: f64 = jerk.iter().map(|j| j * j).sum();
    Ok(Some((ss / (hi - lo) as f64).sqrt()))
}

/// What [`Survey::simulate`] hands to the reduction.
struct Simulated {
    rec: drape_engine::Recording,
    world: World,
    constant_depth: f64,
    seafloor_rms_slope: f64,
    seafloor_std: f64,
}

/// Column `name` of a run's recording.
fn column<'r>(
    rec: &'r drape_engine::Recording,
    label: &str,
    name: &str,
) -> Result<&'r [f64], SurveyError> {
    rec.column(name).ok_or_else(|| SurveyError::MissingColumn {
        label: label.to_string(),
        column: name.to_string(),
    })
}

/// The reduction's input channels from a run's recording.
fn channels<'r>(
    rec: &'r drape_engine::Recording,
    label: &str,
) -> Result<Channels<'r>, SurveyError> {
    let col = |name: &str| column(rec, label, name);
    Ok(Channels {
        time: &rec.time,
        gravimeter: col("sensors.gravimeter")?,
        // The gravimeter's own clock: `gravimeter_time` tags the sample in each row; `reduce`
        // realigns late (tags behind) and delayed (tags ahead) gravimeters by whole rows. The
        // delay itself stays for the response estimate (or uncompensated, eq 8).
        gravimeter_time: Some(col("sensors.gravimeter_time")?),
        depth: col("sensors.depth")?,
        attitude: Some(AttitudeSeries {
            pitch: col("sensors.pitch")?,
            pitch_rate: col("sensors.pitch_rate")?,
            roll: col("sensors.roll")?,
            roll_rate: col("sensors.roll_rate")?,
        }),
        true_anomaly: Some(col("sensors.true_anomaly")?),
        x: Some(col("vehicle.x")?),
    })
}

/// The true anomaly's extreme in the window (largest magnitude, signed) and the recovered
/// anomaly at the same sample.
fn peak(r3: &reduce::Reduction) -> (f64, f64) {
    let truth = r3.true_anomaly.as_deref().unwrap_or(&[]);
    let mut best = (0.0_f64, 0.0_f64);
    for j in r3.window_range() {
        if let (Some(&t), Some(&r)) = (truth.get(j), r3.recovered.get(j)) {
            if t.abs() > best.0.abs() {
                best = (t, r);
            }
        }
    }
    best
}

/// The jerks of one run over the reduction's window (m/s³, rms).
struct Jerk {
    /// The vehicle's depth, in the filter's pass band.
    inband: f64,
    /// The planner's setpoint `z_goal`, in band and at all frequencies.
    setpoint_inband: f64,
    setpoint_raw: f64,
}

impl Jerk {
    fn of(
        z: &[f64],
        z_goal: &[f64],
        r3: &reduce::Reduction,
        label: &str,
    ) -> Result<Jerk, SurveyError> {
        let (dt, w) = (r3.sample_interval, r3.window);
        let inband = |z: &[f64]| {
            inband_jerk(z, dt, r3.cutoff_hz, w.start, w.end).map_err(|source| SurveyError::Reduce {
                label: label.to_string(),
                source,
            })
        };
        Ok(Jerk {
            inband: inband(z)?,
            setpoint_inband: inband(z_goal)?,
            setpoint_raw: raw_jerk(z_goal, dt, w.start, w.end),
        })
    }
}

/// The series of one run kept for the figures.
fn series(
    sim: &Simulated,
    r3: &reduce::Reduction,
    recovered_delay: Vec<f64>,
    label: &str,
) -> Result<Series, SurveyError> {
    let (rec, world) = (&sim.rec, &sim.world);
    let col = |name: &str| column(rec, label, name);
    let x = col("vehicle.x")?;
    let seafloor = col("sensors.true_seafloor_depth")?;
    let seafloor_anomaly = x
        .iter()
        .zip(seafloor)
        .map(|(&xi, &d)| world.field([xi, world.track_y, d]).anomaly)
        .collect();
    let range = r3.window_range();
    Ok(Series {
        x: x.to_vec(),
        z: col("vehicle.z")?.to_vec(),
        seafloor: seafloor.to_vec(),
        true_anomaly: col("sensors.true_anomaly")?.to_vec(),
        x_window: r3
            .x
            .as_ref()
            .map(|v| v[range.clone()].to_vec())
            .unwrap_or_default(),
        recovered: r3.recovered[range].to_vec(),
        recovered_delay,
        seafloor_anomaly,
        time: rec.time.clone(),
        z_goal: col("planner.z_goal")?.to_vec(),
    })
}

/// The residual statistics of one reduction (the truth column is required).
fn stencil_stats(r: &reduce::Reduction, label: &str) -> Result<StencilStats, SurveyError> {
    let missing = || SurveyError::MissingColumn {
        label: label.to_string(),
        column: "sensors.true_anomaly".into(),
    };
    Ok(StencilStats {
        std: r.stats.std_residual.ok_or_else(missing)?,
        mean: r.stats.mean_recovered,
        mean_true: r.stats.mean_true.ok_or_else(missing)?,
    })
}

/// Write a recording as CSV (`time` and its columns).
pub fn write_recording(path: &Path, rec: &drape_engine::Recording) -> Result<(), SurveyError> {
    use std::io::Write;
    let io = |source| SurveyError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Staged: the dump appears whole, with its status line, or not at all.
    let (staged, f) = drape_engine::output::Staged::create(path)
        .map_err(|e| io(std::io::Error::other(e.to_string())))?;
    let mut w = std::io::BufWriter::new(f);
    let written = (|| -> std::io::Result<()> {
        writeln!(w, "time,{}", rec.names.join(","))?;
        let mut real = drape_engine::observer::RealFormat::default();
        for (i, t) in rec.time.iter().enumerate() {
            w.write_all(real.format(*t).as_bytes())?;
            for c in &rec.values {
                let x = c.get(i).copied().unwrap_or(f64::NAN);
                write!(w, ",{}", real.format(x))?;
            }
            writeln!(w)?;
        }
        if let Some(outcome) = &rec.outcome {
            writeln!(w, "{}", outcome.status_line())?;
        }
        w.flush()
    })();
    drop(w);
    match written {
        Ok(()) => staged
            .commit()
            .map_err(|e| io(std::io::Error::other(e.to_string()))),
        Err(e) => {
            staged.discard();
            Err(io(e))
        }
    }
}
