//! The closed-loop check of a planned line (`drape plan --check`): the line flown through the
//! four FMUs by the survey's own runner, with the user's map as the Planner's prior map and
//! the map plus seeded von Kármán detail as the SensorSuite's truth ([`crate::survey::site`]).
//!
//! A flight is the survey's magma-chamber scenario (its envelope, safety floor and seafloor
//! statistics; no gravity source) on a [`Site`]: the Vehicle starts at x = 0 on the planned
//! start depth and runs to the line's end at `speed`. Each of [`PLANNERS`] flies every seed
//! with the survey's headline setup (`interval_mean` sampling unless `sensor_sets` say
//! otherwise, estimator on) and each row is the survey's statistics of that run: std of the
//! raw 3-point reduction's error, lowest true altitude, the safety floor, in-band jerk.
//!
//! Measured with `examples/flight_check.rs` (3.5 km over a 150 m seamount at 2000 m, map every
//! 25 m, 20 seeds, defaults): every run's std is eq 8 on its own flown jerk within 1–3 %. On
//! its own map (detail 0) the optimal planner's std is 0.251 mGal against 0.253 predicted from
//! that jerk; with detail (rms 0.5, 1, 2 m) it rises to 0.50, 1.03, 1.45 mGal: the Planner's
//! online offset (seafloor − map, `map_bias_window` 600 s) follows the detail and replans
//! (7 of 20 seeds near 1.9 mGal at 1 m). With the offset frozen (`map_bias_window` = 1e7) it
//! stays 0.251 up to rms 2 m (lowest clearance 7.6 m), 0.60 at 4 m (6.1 m, the safety layer).
//! So a flight flies the map as given ([`AS_PLANNED`]: `map_bias_window` = 0, no offset), as
//! `drape plan` computed the plan; `--set planner.map_bias_window=600` flies the online offset.
//!
//! [`fly`] runs the flight here; [`scaleout`] writes its runs as the survey's scale-out tasks
//! and merges their per-run files into the same [`FlightResult`].

pub mod error;
pub mod scaleout;
#[cfg(test)]
mod tests;

pub use error::FlightError;

use std::path::PathBuf;

use drape_engine::LoadOptions;

use crate::reduce::{Stencil, MGAL};
use crate::survey::aggregate;
use crate::survey::error::SurveyError;
use crate::survey::plan::HEADLINE_SAMPLING;
use crate::survey::runner::{RunResult, RunSpec, Survey, PLANNER, SENSORS};
use crate::survey::scenario::Scenario;
use crate::survey::site::{Site, DETAIL_DX};

/// The planners flown: the optimal one, and the two the plan compares it with.
pub const PLANNERS: [&str; 3] = ["optimal", "constant_depth", "constant_altitude"];
/// The scenario whose envelope, safety floor and seafloor statistics a flight takes.
pub const BASE_SCENARIO: &str = "magma_chamber";
/// Parameters the flight sets itself (the line, the map, the world, the seed, the mode).
const RESERVED: [&str; 8] = [
    "planner.mode",
    "planner.speed",
    "planner.x_start",
    "planner.prior_map_csv",
    "planner.prior_shallowest_seafloor_depth",
    "planner.use_depth_target",
    "sensors.scenario",
    "sensors.seed",
];

/// The Planner flies the map as given, as the plan was computed (no online offset), unless
/// the flight's `planner_sets` say otherwise.
pub const AS_PLANNED: (&str, &str) = ("planner.map_bias_window", "0");

/// What to fly.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightSpec {
    /// (x along the line, map depth), m: the Planner's prior map; x from 0 (the line's start)
    /// to the line's length, strictly increasing.
    pub profile: Vec<(f64, f64)>,
    /// rms of the seeded von Kármán detail added to the map for the truth, m.
    pub detail_rms: f64,
    /// Along-track speed, m/s.
    pub speed: f64,
    /// `planner.*` overrides (name, value), as `drape survey --set` takes them; applied to
    /// every planner flown (`altitude_target`, `altitude_min`, `altitude_max` and
    /// `altitude_min_safe` set the flight's envelope and safety floor).
    pub planner_sets: Vec<(String, String)>,
    /// `sensors.*` overrides (gravimeter sigma, delay, sampling…), as `--set sensors.*`.
    pub sensor_sets: Vec<(String, String)>,
    pub seeds: std::ops::Range<u64>,
    /// The system flown (its FMUs found through `load`).
    pub system: PathBuf,
    pub load: LoadOptions,
}

/// One planner on one seed.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightRow {
    pub planner: String,
    pub seed: u64,
    /// std(recovered − true anomaly) over the evaluation window, raw 3-point reduction, mGal.
    pub std_mgal: f64,
    /// Lowest true altitude over the whole run, m.
    pub min_clearance_m: f64,
    /// `min_clearance_m` below the safety floor ([`FlightResult::safety_floor_m`]).
    pub below_floor: bool,
    /// rms of the vehicle's in-band jerk over the window, m/s³.
    pub inband_jerk: f64,
}

/// The rows of a flight (planner-major, then seed) and how they were made.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightResult {
    pub rows: Vec<FlightRow>,
    pub seeds: Vec<u64>,
    pub planners: Vec<String>,
    /// The gravimeter sampling mode flown.
    pub sampling: String,
    /// The truth's detail: rms, characteristic length, Hurst number, grid step.
    pub detail: String,
    /// The survey's safety floor (`altitude_min_safe`), m.
    pub safety_floor_m: f64,
    /// The analytic noise floor of a stationary vehicle, 3-point stencil, mGal.
    pub noise_floor_mgal: f64,
    /// Every override each run took besides the line's own (mode, map, world, seed).
    pub overrides: Vec<(String, String)>,
}

/// A flight made ready: its survey and every run in order, nothing flown yet.
pub struct Flight {
    pub survey: Survey,
    /// Planner-major, then seed.
    pub specs: Vec<RunSpec>,
    /// The system file as given (a scale-out task names it).
    pub system: PathBuf,
    sampling: String,
    extra: Vec<(String, String)>,
    seeds: Vec<u64>,
    detail_rms: f64,
    speed: f64,
}

/// Check `spec`, load its survey and make every run of [`PLANNERS`] × seeds.
pub fn prepare(spec: &FlightSpec) -> Result<Flight, SurveyError> {
    check(spec)?;
    let (sv, extra) = survey(spec)?;
    let seeds: Vec<u64> = spec.seeds.clone().collect();
    let sampling = extra
        .iter()
        .rev()
        .find(|(k, _)| k == &format!("{SENSORS}.gravimeter_sampling"))
        .map_or(HEADLINE_SAMPLING.to_string(), |(_, v)| v.clone());
    let mut specs: Vec<RunSpec> = Vec::new();
    for planner in PLANNERS {
        for &seed in &seeds {
            // Seeds were checked to fit the SensorSuite's u32.
            let mut s = sv.spec(0, planner, true, &sampling, seed as u32);
            s.extra = extra.clone();
            specs.push(s);
        }
    }
    Ok(Flight {
        survey: sv,
        specs,
        system: spec.system.clone(),
        sampling,
        extra,
        seeds,
        detail_rms: spec.detail_rms,
        speed: spec.speed,
    })
}

/// Fly `spec`: every planner of [`PLANNERS`] on every seed, in parallel on the rayon pool.
pub fn fly(spec: &FlightSpec) -> Result<FlightResult, SurveyError> {
    let f = prepare(spec)?;
    let runs = crate::survey::batch::collect(f.survey.run_all(&f.specs, &|| {}))?;
    f.result(&runs)
}

impl Flight {
    /// The rows of `runs` (the results of [`Flight::specs`], in their order), however they
    /// were run.
    pub fn result(&self, runs: &[RunResult]) -> Result<FlightResult, SurveyError> {
        let sv = &self.survey;
        let floor_m = sv.scenario.survey.altitude_min_safe;
        let rows = runs
            .iter()
            .map(|r| FlightRow {
                planner: r.spec.planner.clone(),
                seed: u64::from(r.spec.seed),
                std_mgal: r.three_point.std / MGAL,
                min_clearance_m: r.min_altitude,
                below_floor: r.min_altitude < floor_m,
                inband_jerk: r.inband_jerk_rms,
            })
            .collect();
        let sensors = sv.sensor_params(&self.extra)?;
        let sf = &sv.scenario.seafloor;
        Ok(FlightResult {
            rows,
            seeds: self.seeds.clone(),
            planners: PLANNERS.iter().map(|p| p.to_string()).collect(),
            sampling: self.sampling.clone(),
            detail: format!(
                "von Kármán, rms {:?} m, length {:?} m, Hurst {:?}, dx {DETAIL_DX:?} m",
                self.detail_rms, sf.length, sf.hurst
            ),
            safety_floor_m: floor_m,
            noise_floor_mgal: aggregate::floor(&sensors, Stencil::ThreePoint, self.speed)? / MGAL,
            overrides: self.extra.clone(),
        })
    }
}

/// Refuse what cannot be flown, naming the field.
fn check(spec: &FlightSpec) -> Result<(), FlightError> {
    let p = &spec.profile;
    let bad = |m: String| Err(FlightError::Profile(m));
    if p.len() < 2 {
        return bad(format!("{} rows, need at least 2", p.len()));
    }
    if p[0].0 != 0.0 {
        return bad(format!(
            "starts at x = {}, a line's distance starts at 0",
            p[0].0
        ));
    }
    for (i, &(x, d)) in p.iter().enumerate() {
        if !(x.is_finite() && d.is_finite()) {
            return bad(format!("row {i} ({x}, {d}) is not finite"));
        }
        if i > 0 && x <= p[i - 1].0 {
            return bad(format!("row {i}: x = {x} does not increase"));
        }
    }
    if !(spec.speed.is_finite() && spec.speed > 0.0) {
        return Err(FlightError::Speed(spec.speed));
    }
    if !(spec.detail_rms.is_finite() && spec.detail_rms >= 0.0) {
        return Err(FlightError::DetailRms(spec.detail_rms));
    }
    let max = u64::from(u32::MAX);
    if spec.seeds.is_empty() || spec.seeds.end - 1 > max {
        return Err(FlightError::Seeds {
            start: spec.seeds.start,
            end: spec.seeds.end,
            max,
        });
    }
    let sets = spec.planner_sets.iter().map(|s| (s, PLANNER));
    for ((name, _), component) in sets.chain(spec.sensor_sets.iter().map(|s| (s, SENSORS))) {
        let reason = if !name.starts_with(&format!("{component}.")) {
            format!("must start with `{component}.`")
        } else if RESERVED.contains(&name.as_str()) {
            "is set by the flight itself".to_string()
        } else {
            continue;
        };
        return Err(FlightError::Setting {
            name: name.clone(),
            reason,
        });
    }
    Ok(())
}

/// The survey of a flight: the base scenario on the spec's site, its envelope from the
/// planner sets, the system loaded; returns it with the overrides every run takes.
fn survey(spec: &FlightSpec) -> Result<(Survey, Vec<(String, String)>), SurveyError> {
    let mut sc = Scenario::builtin(BASE_SCENARIO)?;
    sc.track.length = spec.profile[spec.profile.len() - 1].0;
    sc.track.speed = spec.speed;
    sc.site = Some(Site {
        map: spec.profile.clone(),
        detail_rms: spec.detail_rms,
    });
    let mut extra = Vec::new();
    if !spec.planner_sets.iter().any(|(n, _)| n == AS_PLANNED.0) {
        extra.push((AS_PLANNED.0.to_string(), AS_PLANNED.1.to_string()));
    }
    for (name, value) in &spec.planner_sets {
        let field = match name.strip_prefix("planner.") {
            Some("altitude_target") => &mut sc.survey.altitude,
            Some("altitude_min") => &mut sc.survey.altitude_min,
            Some("altitude_max") => &mut sc.survey.altitude_max,
            Some("altitude_min_safe") => &mut sc.survey.altitude_min_safe,
            _ => {
                extra.push((name.clone(), value.clone()));
                continue;
            }
        };
        *field = value.trim().parse().map_err(|_| FlightError::Setting {
            name: name.clone(),
            reason: format!("`{value}` is not a number"),
        })?;
    }
    sc.validate()?;
    extra.extend(spec.sensor_sets.iter().cloned());
    let mut sv = Survey::new(&spec.system, &spec.load, sc)?;
    // The raw reduction only: no response estimates, no calibration line.
    sv.responses = Vec::new();
    for (name, _) in &extra {
        known(&sv, name)?;
    }
    Ok((sv, extra))
}

/// `component.variable` names a variable of the loaded system.
fn known(sv: &Survey, name: &str) -> Result<(), FlightError> {
    let (component, variable) = name.split_once('.').unwrap_or((name, ""));
    let found = sv
        .system
        .components
        .iter()
        .find(|c| c.name == component)
        .is_some_and(|c| c.fmu.info().variable(variable).is_some());
    if found {
        Ok(())
    } else {
        Err(FlightError::Setting {
            name: name.to_string(),
            reason: format!("the {component} FMU has no such variable"),
        })
    }
}
