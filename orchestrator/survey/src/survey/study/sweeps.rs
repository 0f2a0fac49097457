//! The sweeps themselves: their values and how each value changes a run.

use super::kind::{SweepKind, SWEEPS};
use super::options::StudyOptions;
use crate::survey::error::SurveyError;
use crate::survey::plan::{HEADLINE_SAMPLING, ZERO_OFFSET_SAMPLING};
use crate::survey::prior_map::{DEPTH_ERROR_RMS, FOOTPRINT_FWHM};
use crate::survey::runner::{RunSpec, CONTROLLER, PLANNER, SENSORS};

/// The planners that fly on the prior map (constant depth holds its shallowest point, the
/// optimal planner optimises over it); the others follow the measured altitude.
const MAP_PLANNERS: [&str; 2] = ["constant_depth", "optimal"];

/// The prior map's depth-error rms (m) the map sweeps fly, the default first.
const MAP_RMS: [f64; 4] = [DEPTH_ERROR_RMS, 3.0, 5.0, 10.0];

/// The prior map's footprints (m) the map sweeps fly, the default first.
const MAP_FOOTPRINTS: [f64; 3] = [FOOTPRINT_FWHM, 100.0, 200.0];

/// The optimal planner's `map_clearance` grid (m): from 9 m, the lowest whole metre it accepts
/// with its default `safety_margin` (3 m) over the scenario's 5 m floor (map_clearance −
/// safety_margin > altitude_min_safe), past its default 10 m, to 40 m; metre steps up to 15 m,
/// where the worse maps' need lies (a first 5 m grid put it between 10 and 15 m).
const MAP_CLEARANCES: [f64; 12] = [
    9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0,
];

/// A prior map's quality as a sweep sets it (the error correlation stays the scenario's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct MapQuality {
    pub(super) rms_m: f64,
    pub(super) footprint_m: f64,
}

/// The maps the clearance sweep flies on: the rms sweep's at the default footprint, then the
/// footprint sweep's wider ones at the default rms.
fn clearance_maps() -> Vec<MapQuality> {
    let at = |rms_m, footprint_m| MapQuality { rms_m, footprint_m };
    MAP_RMS
        .iter()
        .map(|&r| at(r, FOOTPRINT_FWHM))
        .chain(MAP_FOOTPRINTS[1..].iter().map(|&f| at(DEPTH_ERROR_RMS, f)))
        .collect()
}

/// One point of a sweep: its value and, for a sweep that crosses maps, the map it flies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Point {
    pub(super) map: Option<MapQuality>,
    pub(super) value: f64,
}

pub(super) struct Sweep {
    pub(super) kind: SweepKind,
    pub(super) name: &'static str,
    pub(super) parameter: &'static str,
    pub(super) x_desc: &'static str,
    pub(super) values: Vec<f64>,
    pub(super) sampling: String,
    /// Only these planners (None: all).
    pub(super) planners: Option<Vec<String>>,
    /// The prior maps each value is flown on, map by map (empty: the scenario's own map).
    pub(super) maps: Vec<MapQuality>,
}

impl Sweep {
    /// The planners this sweep runs, out of `all`.
    pub(super) fn planners<'a>(&'a self, all: &'a [String]) -> &'a [String] {
        match &self.planners {
            Some(p) => p,
            None => all,
        }
    }

    /// The sweep's points in order: each value, or each value on each of its maps, map by map.
    pub(super) fn points(&self) -> Vec<Point> {
        let on =
            |map: Option<MapQuality>| self.values.iter().map(move |&value| Point { map, value });
        if self.maps.is_empty() {
            on(None).collect()
        } else {
            self.maps.iter().flat_map(|&m| on(Some(m))).collect()
        }
    }
}

/// Every sweep with all its values, in the study's order.
// house: data table
fn table() -> Vec<Sweep> {
    vec![
        Sweep {
            kind: SweepKind::TimingOffset,
            name: SweepKind::TimingOffset.name(),
            parameter: "sensors.gravimeter_delay (s), sampling stencil_matched",
            x_desc: "gravimeter timing offset d (s)",
            values: vec![0.0, 0.025, 0.05, 0.1, 0.2],
            sampling: ZERO_OFFSET_SAMPLING.into(),
            planners: None,
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::Roughness,
            name: SweepKind::Roughness.name(),
            parameter: "seafloor rms height (m)",
            x_desc: "seafloor rms height (m)",
            values: vec![0.0, 10.0, 30.0, 60.0, 100.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::Bandwidth,
            name: SweepKind::Bandwidth.name(),
            parameter: "controller natural frequency ω_n (rad/s), ζ = 0.7",
            x_desc: "controller ω_n (rad/s)",
            values: vec![0.1, 0.15, 0.2, 0.3, 0.4],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::EstimatorGains,
            name: SweepKind::EstimatorGains.name(),
            parameter: "log10 of the factor on both observer gains L1, L2",
            x_desc: "log10(gain factor on L1, L2)",
            values: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::SmoothingTime,
            name: SweepKind::SmoothingTime.name(),
            parameter: "smoothed planner t_f = update_period (s)",
            x_desc: "transition length t_f = update period (s)",
            values: vec![10.0, 20.0, 40.0, 80.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(vec!["smoothed".into()]),
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::ResponseDelay,
            name: SweepKind::ResponseDelay.name(),
            parameter: "sensors.gravimeter_delay (s), sampling interval_mean, delay estimated",
            x_desc: "gravimeter delay d (s)",
            values: vec![0.025, 0.05, 0.1, 0.2],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::PriorMapRms,
            name: SweepKind::PriorMapRms.name(),
            parameter: "prior map depth error rms (m), offset and correlated each",
            x_desc: "prior map depth error rms (m)",
            values: MAP_RMS.to_vec(),
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(MAP_PLANNERS.iter().map(|p| p.to_string()).collect()),
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::PriorMapFootprint,
            name: SweepKind::PriorMapFootprint.name(),
            parameter: "prior map multibeam footprint FWHM (m)",
            x_desc: "prior map footprint FWHM (m)",
            values: MAP_FOOTPRINTS.to_vec(),
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(MAP_PLANNERS.iter().map(|p| p.to_string()).collect()),
            maps: Vec::new(),
        },
        Sweep {
            kind: SweepKind::MapClearance,
            name: SweepKind::MapClearance.name(),
            parameter: "optimal planner map_clearance (m), on each prior map",
            x_desc: "optimal planner map_clearance (m)",
            values: MAP_CLEARANCES.to_vec(),
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(vec!["optimal".into()]),
            maps: clearance_maps(),
        },
    ]
}

/// The sweeps `opt` selects, each cut to `opt.max_values` values.
pub(super) fn selected(opt: &StudyOptions) -> Result<Vec<Sweep>, SurveyError> {
    let wanted: Vec<String> = match &opt.sweeps {
        None => SWEEPS.iter().map(|s| s.to_string()).collect(),
        Some(w) => w.clone(),
    };
    for w in &wanted {
        if SweepKind::from_name(w).is_none() {
            return Err(SurveyError::Options(format!(
                "unknown sweep `{w}` (known: {})",
                SWEEPS.join(", ")
            )));
        }
    }
    Ok(table()
        .into_iter()
        .filter(|s| wanted.iter().any(|w| w == s.name))
        .map(|mut s| {
            if let Some(n) = opt.max_values {
                s.values.truncate(n.max(1));
                s.maps.truncate(n.max(1));
            }
            s
        })
        .collect())
}

/// The observer gains L1, L2 the estimator-gains sweep scales: the controller's, as the
/// system and the study's overrides set them.
#[derive(Clone, Copy)]
pub(super) struct ObserverGains {
    pub(super) l1: f64,
    pub(super) l2: f64,
}

/// Set `sweep`'s parameter (and map) to `point`'s in `spec`.
pub(super) fn apply(sweep: &Sweep, point: Point, gains: ObserverGains, spec: &mut RunSpec) {
    let f = |v: f64| format!("{v:?}");
    if let Some(m) = point.map {
        spec.prior_map.depth_error_rms_m = m.rms_m;
        spec.prior_map.footprint_fwhm_m = m.footprint_m;
    }
    let value = point.value;
    match sweep.kind {
        SweepKind::TimingOffset | SweepKind::ResponseDelay => {
            spec.extra
                .push((format!("{SENSORS}.gravimeter_delay"), f(value)));
        }
        SweepKind::Roughness => spec.seafloor.rms_height = value,
        SweepKind::Bandwidth => {
            // The controller designs C1, C2 from ω_n (its design_zeta and Table I's β).
            spec.extra
                .push((format!("{CONTROLLER}.gains_from_design"), "true".into()));
            spec.extra
                .push((format!("{CONTROLLER}.design_omega_n"), f(value)));
        }
        SweepKind::SmoothingTime => {
            spec.extra.push((format!("{PLANNER}.t_f"), f(value)));
            spec.extra
                .push((format!("{PLANNER}.update_period"), f(value)));
            spec.extra
                .push((format!("{PLANNER}.t_predict"), f(value.max(60.0))));
        }
        SweepKind::PriorMapRms => spec.prior_map.depth_error_rms_m = value,
        SweepKind::PriorMapFootprint => spec.prior_map.footprint_fwhm_m = value,
        SweepKind::MapClearance => {
            spec.extra
                .push((format!("{PLANNER}.map_clearance"), f(value)));
        }
        SweepKind::EstimatorGains => {
            let k = 10f64.powf(value);
            spec.extra
                .push((format!("{CONTROLLER}.l1"), f(k * gains.l1)));
            spec.extra
                .push((format!("{CONTROLLER}.l2"), f(k * gains.l2)));
        }
    }
}
