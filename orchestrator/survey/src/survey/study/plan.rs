//! The runs of a study, made before anything runs.

use super::options::StudyOptions;
use super::sweeps::{self, apply, ObserverGains, Sweep};
use crate::survey::error::SurveyError;
use crate::survey::plan::prepare;
use crate::survey::runner::{RunSpec, Survey, CONTROLLER};

/// The runs of a study and how they map onto its sweeps: made once by [`plan`], for the
/// local run (`study`) and the scale-out plan (`survey::scaleout`) alike.
pub struct StudyPlan {
    pub(super) list: Vec<Sweep>,
    pub(super) planners: Vec<String>,
    /// The scenario's safety floor `altitude_min_safe` (m), which the prior-map sweeps count
    /// the runs below.
    pub(super) safety_floor: f64,
    /// (sweep index, point index into the sweep's `points()`, run) of every run.
    pub(super) specs: Vec<(usize, usize, RunSpec)>,
}

impl StudyPlan {
    /// Every run of the study, in order.
    pub fn specs(&self) -> Vec<RunSpec> {
        self.specs.iter().map(|s| s.2.clone()).collect()
    }
}

/// Load the system and make every run of the study (nothing is run); `drape study --plan`
/// lists these.
pub fn plan(opt: &StudyOptions) -> Result<(Survey, StudyPlan), SurveyError> {
    if opt.seeds == 0 {
        return Err(SurveyError::Options("--seeds must be at least 1".into()));
    }
    let mut sv = prepare(&opt.scenario, opt.track_length, &opt.system, &opt.load)?;
    sv.scenario.prior_map = opt.prior_map.apply(sv.scenario.prior_map)?;
    sv.interrupt = opt.interrupt.clone();
    let list = sweeps::selected(opt)?;
    let planners = sv.default_planners();
    let [l1, l2] =
        crate::survey::sensors::real_parameters(&sv.system, CONTROLLER, &opt.extra, ["l1", "l2"])?;
    let gains = ObserverGains { l1, l2 };
    let mut specs: Vec<(usize, usize, RunSpec)> = Vec::new();
    for (si, sw) in list.iter().enumerate() {
        if !sv.sampling_modes.contains(&sw.sampling) {
            return Err(SurveyError::Options(format!(
                "sweep {} needs gravimeter_sampling `{}`, which the SensorSuite does not offer",
                sw.name, sw.sampling
            )));
        }
        for (vi, &pt) in sw.points().iter().enumerate() {
            for p in sw.planners(&planners) {
                for seed in 1..=opt.seeds {
                    let mut s = sv.spec(0, p, true, &sw.sampling, seed);
                    s.extra.extend(opt.extra.iter().cloned());
                    apply(sw, pt, gains, &mut s);
                    specs.push((si, vi, s));
                }
            }
        }
    }
    let safety_floor = sv.scenario.survey.altitude_min_safe;
    Ok((
        sv,
        StudyPlan {
            list,
            planners,
            safety_floor,
            specs,
        },
    ))
}
