//! Planning a survey: its options, and every run it does ([`SurveyPlan`]), made once by
//! [`plan`] for the local run ([`super::report::survey`]) and for the scale-out plan
//! ([`super::scaleout`]) alike. Nothing is run here.

use std::path::{Path, PathBuf};

use drape_engine::LoadOptions;

use super::error::SurveyError;
use super::files::create_dir;
use super::prior_map::PriorMapOverrides;
use super::runner::{default_system_path, RunResult, RunSpec, Survey, PLANNER};
use super::scenario::Scenario;
use super::summary::PARETO_PLANNER;

/// Default number of seeds of `drape survey` (about a minute on 2 cores, docs/case-study.md).
pub const DEFAULT_SEEDS: u32 = 8;
/// The gravimeter sampling mode used for the figures and the headline table.
pub const HEADLINE_SAMPLING: &str = "interval_mean";
/// The optimal planner's λ (`planner.jerk_weight`) swept for the Pareto figure: two decades
/// either side of the Planner's default 1e7, from near constant altitude to near constant depth.
pub const DEFAULT_PARETO_LAMBDAS: [f64; 5] = [1e5, 1e6, 1e7, 1e8, 1e9];
/// The sampling mode with zero effective timing offset against the 3-point stencil; its
/// Fig. 7 is drawn as well.
pub const ZERO_OFFSET_SAMPLING: &str = "stencil_matched";

/// Options of [`super::report::survey`].
#[derive(Clone, Debug)]
pub struct SurveyOptions {
    pub scenario: String,
    pub seeds: u32,
    /// First seed (seeds are `first_seed .. first_seed + seeds`).
    pub first_seed: u32,
    /// Results go to `<out_dir>/<scenario>/`.
    pub out_dir: PathBuf,
    pub system: PathBuf,
    pub load: LoadOptions,
    /// Gravimeter sampling modes (default: every item of the SensorSuite's enumeration).
    pub samplings: Option<Vec<String>>,
    /// Planner modes (default: every item of the Planner's enumeration).
    pub planners: Option<Vec<String>>,
    /// Extra parameter overrides (`component.variable`, value) for every run.
    pub extra: Vec<(String, String)>,
    /// Override the scenario's track length (m), e.g. for a quick test.
    pub track_length: Option<f64>,
    /// Show a progress bar on stderr (when it is a terminal).
    pub progress: bool,
    /// Draw the figures.
    pub figures: bool,
    /// Also write every run's recording as CSV into this directory.
    pub dump_runs: Option<PathBuf>,
    /// Gravimeter responses estimated on every run besides the raw reduction (default
    /// `ResponseModel::ESTIMATED`).
    pub responses: Option<Vec<crate::reduce::ResponseModel>>,
    /// λ values of the optimal planner's Pareto sweep (headline sampling, estimator on, same
    /// seeds, separate rows); empty skips it.
    pub pareto_lambdas: Vec<f64>,
    /// When set, a signal it catches stops handing out runs and ends the running ones at
    /// their next step boundary; the survey then returns [`SurveyError::Interrupted`]
    /// without writing its outputs.
    pub interrupt: Option<drape_engine::output::Interrupt>,
    /// Overrides of the scenario's prior-map quality (`--map-*`).
    pub prior_map: PriorMapOverrides,
}

impl Default for SurveyOptions {
    fn default() -> Self {
        SurveyOptions {
            scenario: "magma_chamber".into(),
            seeds: DEFAULT_SEEDS,
            first_seed: 1,
            out_dir: PathBuf::from("results"),
            system: default_system_path(),
            load: LoadOptions::from_env(),
            samplings: None,
            planners: None,
            extra: Vec::new(),
            track_length: None,
            progress: true,
            figures: true,
            dump_runs: None,
            responses: None,
            pareto_lambdas: DEFAULT_PARETO_LAMBDAS.to_vec(),
            interrupt: None,
            prior_map: PriorMapOverrides::default(),
        }
    }
}

/// The runs of a survey and what its report needs to group them.
#[derive(Clone, Debug)]
pub struct SurveyPlan {
    pub samplings: Vec<String>,
    pub planners: Vec<String>,
    pub headline: String,
    pub seeds: Vec<u32>,
    /// Every run of the survey, in the order of `summary.csv`'s aggregation: the runs of the
    /// tables, then those of the Pareto sweep.
    pub specs: Vec<RunSpec>,
    /// The λ values of the Pareto sweep actually run (empty if skipped).
    pub lambdas: Vec<f64>,
    /// For each of `specs`: the index into `lambdas` of a Pareto sweep run, `None` otherwise.
    pub pareto_of: Vec<Option<usize>>,
    /// Warnings of the planning (e.g. a skipped Pareto sweep), for the summary.
    pub warnings: Vec<String>,
}

impl SurveyPlan {
    /// Split `results` (those of `specs` in their order, some possibly missing after a
    /// partial merge) into the tables' runs and the Pareto sweep's runs per λ.
    pub fn split_pareto(
        &self,
        results: Vec<RunResult>,
    ) -> (Vec<RunResult>, Vec<(f64, Vec<RunResult>)>) {
        let mut main = Vec::with_capacity(results.len());
        let mut pareto: Vec<(f64, Vec<RunResult>)> =
            self.lambdas.iter().map(|&l| (l, Vec::new())).collect();
        let mut next = 0;
        for r in results {
            // Results come in plan order; a result is matched to the first planned spec equal
            // to its own from where the previous one matched.
            let at = self.specs[next..]
                .iter()
                .position(|s| *s == r.spec)
                .map(|i| next + i);
            match at.and_then(|i| {
                next = i + 1;
                self.pareto_of[i]
            }) {
                Some(li) => pareto[li].1.push(r),
                None => main.push(r),
            }
        }
        (main, pareto)
    }
}

/// Load the scenario (applying a track-length override) and the system.
pub fn prepare(
    scenario: &str,
    track_length: Option<f64>,
    system: &Path,
    load: &LoadOptions,
) -> Result<Survey, SurveyError> {
    let mut sc = Scenario::builtin(scenario)?;
    if let Some(l) = track_length {
        sc.track.length = l;
        sc.validate()?;
    }
    Survey::new(system, load, sc)
}

/// Load the system and make every run of the survey (nothing is run). Every run the survey
/// does is made here (and aggregated in [`super::report::write_outputs`]): `drape survey
/// --plan` lists these.
pub fn plan(opt: &SurveyOptions) -> Result<(Survey, SurveyPlan), SurveyError> {
    if opt.seeds == 0 {
        return Err(SurveyError::Options("--seeds must be at least 1".into()));
    }
    let sv = load(opt)?;
    let samplings = select(
        &sv.sampling_modes,
        &opt.samplings,
        "gravimeter_sampling mode",
    )?;
    let planners = match &opt.planners {
        None => sv.default_planners(),
        named => select(&sv.planner_modes, named, "planner mode")?,
    };
    let headline = if samplings.iter().any(|s| s == HEADLINE_SAMPLING) {
        HEADLINE_SAMPLING.to_string()
    } else {
        samplings[0].clone()
    };
    let seeds: Vec<u32> = (0..opt.seeds)
        .map(|i| opt.first_seed.saturating_add(i))
        .collect();
    let mut plan = SurveyPlan {
        samplings,
        planners,
        headline,
        seeds,
        specs: Vec::new(),
        lambdas: Vec::new(),
        pareto_of: Vec::new(),
        warnings: Vec::new(),
    };
    plan.specs = table_specs(opt, &sv, &plan);
    plan.pareto_of = vec![None; plan.specs.len()];
    plan_pareto(opt, &sv, &mut plan)?;
    Ok((sv, plan))
}

/// The survey's system with the options that apply to every run (dumps, responses, signals).
fn load(opt: &SurveyOptions) -> Result<Survey, SurveyError> {
    let mut sv = prepare(&opt.scenario, opt.track_length, &opt.system, &opt.load)?;
    sv.scenario.prior_map = opt.prior_map.apply(sv.scenario.prior_map)?;
    if let Some(d) = &opt.dump_runs {
        create_dir(d)?;
        sv.dump_dir = Some(d.clone());
    }
    if let Some(r) = &opt.responses {
        sv.responses = r.clone();
    }
    sv.interrupt = opt.interrupt.clone();
    Ok(sv)
}

/// `wanted` (every item of `all` when `None`), refused if it names an item `all` lacks.
fn select(
    all: &[String],
    wanted: &Option<Vec<String>>,
    what: &str,
) -> Result<Vec<String>, SurveyError> {
    match wanted {
        None => Ok(all.to_vec()),
        Some(w) => {
            for x in w {
                if !all.contains(x) {
                    return Err(SurveyError::Options(format!(
                        "unknown {what} `{x}` (the FMU offers: {})",
                        all.join(", ")
                    )));
                }
            }
            Ok(w.clone())
        }
    }
}

/// The runs of the tables: every case × sampling × planner × estimator on/off × seed; the
/// first seed's series are kept for the figures (headline and zero-offset sampling).
fn table_specs(opt: &SurveyOptions, sv: &Survey, plan: &SurveyPlan) -> Vec<RunSpec> {
    let seeds = &plan.seeds;
    let mut specs = Vec::new();
    for case in 0..sv.scenario.cases.len() {
        for sampling in &plan.samplings {
            for planner in &plan.planners {
                for estimator in [true, false] {
                    for &seed in seeds {
                        let mut s = sv.spec(case, planner, estimator, sampling, seed);
                        s.extra.extend(opt.extra.iter().cloned());
                        s.keep_series = estimator
                            && (*sampling == plan.headline || sampling == ZERO_OFFSET_SAMPLING)
                            && seed == seeds[0];
                        specs.push(s);
                    }
                }
            }
        }
    }
    specs
}

/// The Pareto sweep: the optimal planner at each λ, headline sampling, estimator on, the
/// same seeds; run in the same pool after the tables' runs, kept apart so no other row
/// changes. Skipped (with a warning) when the Planner FMU has no such mode.
fn plan_pareto(opt: &SurveyOptions, sv: &Survey, plan: &mut SurveyPlan) -> Result<(), SurveyError> {
    if opt.pareto_lambdas.is_empty() {
        return Ok(());
    }
    if let Some(bad) = opt
        .pareto_lambdas
        .iter()
        .find(|l| !(l.is_finite() && **l > 0.0))
    {
        return Err(SurveyError::Options(format!(
            "--pareto-lambdas: {bad} is not a positive jerk_weight"
        )));
    }
    if !sv.planner_modes.iter().any(|p| p == PARETO_PLANNER) {
        plan.warnings.push(format!(
            "no Pareto sweep: the Planner FMU has no `{PARETO_PLANNER}` mode"
        ));
        return Ok(());
    }
    plan.lambdas = opt.pareto_lambdas.clone();
    for case in 0..sv.scenario.cases.len() {
        for (li, &lambda) in plan.lambdas.iter().enumerate() {
            for &seed in &plan.seeds {
                let mut s = sv.spec(case, PARETO_PLANNER, true, &plan.headline, seed);
                s.extra.extend(opt.extra.iter().cloned());
                s.extra
                    .push((format!("{PLANNER}.jerk_weight"), format!("{lambda:?}")));
                plan.specs.push(s);
                plan.pareto_of.push(Some(li));
            }
        }
    }
    Ok(())
}
