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

pub(super) struct Sweep {
    pub(super) kind: SweepKind,
    pub(super) name: &'static str,
    pub(super) parameter: &'static str,
    pub(super) x_desc: &'static str,
    pub(super) values: Vec<f64>,
    pub(super) sampling: String,
    /// Only these planners (None: all).
    pub(super) planners: Option<Vec<String>>,
}

impl Sweep {
    /// The planners this sweep runs, out of `all`.
    pub(super) fn planners<'a>(&'a self, all: &'a [String]) -> &'a [String] {
        match &self.planners {
            Some(p) => p,
            None => all,
        }
    }
}

/// Every sweep with all its values, in the study's order.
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
        },
        Sweep {
            kind: SweepKind::Roughness,
            name: SweepKind::Roughness.name(),
            parameter: "seafloor rms height (m)",
            x_desc: "seafloor rms height (m)",
            values: vec![0.0, 10.0, 30.0, 60.0, 100.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::Bandwidth,
            name: SweepKind::Bandwidth.name(),
            parameter: "controller natural frequency ω_n (rad/s), ζ = 0.7",
            x_desc: "controller ω_n (rad/s)",
            values: vec![0.1, 0.15, 0.2, 0.3, 0.4],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::EstimatorGains,
            name: SweepKind::EstimatorGains.name(),
            parameter: "log10 of the factor on both observer gains L1, L2",
            x_desc: "log10(gain factor on L1, L2)",
            values: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::SmoothingTime,
            name: SweepKind::SmoothingTime.name(),
            parameter: "smoothed planner t_f = update_period (s)",
            x_desc: "transition length t_f = update period (s)",
            values: vec![10.0, 20.0, 40.0, 80.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(vec!["smoothed".into()]),
        },
        Sweep {
            kind: SweepKind::ResponseDelay,
            name: SweepKind::ResponseDelay.name(),
            parameter: "sensors.gravimeter_delay (s), sampling interval_mean, delay estimated",
            x_desc: "gravimeter delay d (s)",
            values: vec![0.025, 0.05, 0.1, 0.2],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::PriorMapRms,
            name: SweepKind::PriorMapRms.name(),
            parameter: "prior map depth error rms (m), offset and correlated each",
            x_desc: "prior map depth error rms (m)",
            values: vec![DEPTH_ERROR_RMS, 3.0, 5.0, 10.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(MAP_PLANNERS.iter().map(|p| p.to_string()).collect()),
        },
        Sweep {
            kind: SweepKind::PriorMapFootprint,
            name: SweepKind::PriorMapFootprint.name(),
            parameter: "prior map multibeam footprint FWHM (m)",
            x_desc: "prior map footprint FWHM (m)",
            values: vec![FOOTPRINT_FWHM, 100.0, 200.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(MAP_PLANNERS.iter().map(|p| p.to_string()).collect()),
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

/// Set `sweep`'s parameter to `value` in `spec`.
pub(super) fn apply(sweep: &Sweep, value: f64, gains: ObserverGains, spec: &mut RunSpec) {
    let f = |v: f64| format!("{v:?}");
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
        SweepKind::EstimatorGains => {
            let k = 10f64.powf(value);
            spec.extra
                .push((format!("{CONTROLLER}.l1"), f(k * gains.l1)));
            spec.extra
                .push((format!("{CONTROLLER}.l2"), f(k * gains.l2)));
        }
    }
}
