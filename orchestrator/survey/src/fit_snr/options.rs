//! The options of `drape fit-snr`, and the values they fix for every run.

use std::path::PathBuf;

use crate::reduce::ResponseModel;
use crate::survey::error::SurveyError;
use crate::survey::plan::HEADLINE_SAMPLING;
use crate::survey::runner::{default_system_path, PLANNER};
use drape_engine::LoadOptions;

/// The paper's constants of eq 21 (no units given; the Planner's defaults).
pub const PAPER_N_INDEP: f64 = 6.5e-6;
pub const PAPER_N_PATH_COEFF: f64 = 1.67e-9;
/// The Planner's default update period and transition length (s).
pub const DEFAULT_UPDATE_PERIOD: f64 = 10.0;
/// Default `planner.v_max` sweep (m/s): the Planner's default 0.3 and three tighter limits.
pub const DEFAULT_V_MAX: &[f64] = &[0.05, 0.1, 0.2, 0.3];

/// Options of `drape fit-snr`.
#[derive(Clone, Debug)]
pub struct FitOptions {
    pub scenario: String,
    pub seeds: u32,
    pub out_dir: PathBuf,
    pub system: PathBuf,
    pub load: LoadOptions,
    pub track_length: Option<f64>,
    /// SensorSuite `gravimeter_sampling` of every run.
    pub sampling: String,
    /// Reductions fitted: `none` (raw) and estimated responses.
    pub responses: Vec<ResponseModel>,
    /// `planner.v_max` values swept (m/s).
    pub v_max: Vec<f64>,
    /// Further overrides for every run (`--set`, `--set-file`), applied last.
    pub extra: Vec<(String, String)>,
    pub progress: bool,
    pub interrupt: Option<drape_engine::output::Interrupt>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            scenario: "magma_chamber".into(),
            seeds: 4,
            out_dir: PathBuf::from("results/fit_snr"),
            system: default_system_path(),
            load: LoadOptions::from_env(),
            track_length: None,
            sampling: HEADLINE_SAMPLING.into(),
            responses: vec![
                ResponseModel::None,
                ResponseModel::Delay,
                ResponseModel::Lag,
                ResponseModel::Fir(5),
            ],
            v_max: DEFAULT_V_MAX.to_vec(),
            extra: Vec::new(),
            progress: false,
            interrupt: None,
        }
    }
}

/// The effective value of `name` among `extra` (last wins), parsed.
pub(super) fn extra_value(extra: &[(String, String)], name: &str) -> Option<f64> {
    extra
        .iter()
        .rev()
        .find(|(k, _)| k == name)
        .and_then(|(_, v)| v.trim().parse().ok())
}

/// The `planner.v_max` values the runs use, and a note when the sweep is not `--v-max`'s: an
/// override of `planner.v_max` (`--set`, `--set-file`) is applied last, so it fixes v_max for
/// every run and the sweep is that one value.
pub(super) fn v_max_used(opt: &FitOptions) -> Result<(Vec<f64>, Option<String>), SurveyError> {
    let key = format!("{PLANNER}.v_max");
    let Some((_, text)) = opt.extra.iter().rev().find(|(k, _)| *k == key) else {
        return Ok((opt.v_max.clone(), None));
    };
    let v = text
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| {
            SurveyError::Options(format!(
                "`{key}={text}`: not a finite positive velocity (m/s)"
            ))
        })?;
    let note = (opt.v_max != [v]).then(|| {
        format!(
            "The override `{key}={text}` fixes v_max for every run, so v_max is {v:?} m/s only (the --v-max sweep {:?} was not run).",
            opt.v_max
        )
    });
    Ok((vec![v], note))
}

/// Refuse options no run can fix: no seeds, no valid v_max, no reduction.
pub(super) fn check(opt: &FitOptions) -> Result<(), SurveyError> {
    if opt.seeds == 0 {
        return Err(SurveyError::Options("--seeds must be at least 1".into()));
    }
    if opt.v_max.is_empty() || opt.v_max.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(SurveyError::Options(
            "--v-max needs one or more finite positive velocities".into(),
        ));
    }
    if opt.responses.is_empty() {
        return Err(SurveyError::Options(
            "--response needs at least one model".into(),
        ));
    }
    Ok(())
}

/// The update period the Δv are read at (s): t_f must equal it (the transition fills it).
pub(super) fn update_period(extra: &[(String, String)]) -> Result<f64, SurveyError> {
    let period =
        extra_value(extra, &format!("{PLANNER}.update_period")).unwrap_or(DEFAULT_UPDATE_PERIOD);
    let t_f = extra_value(extra, &format!("{PLANNER}.t_f")).unwrap_or(DEFAULT_UPDATE_PERIOD);
    if (t_f - period).abs() > 1e-9 {
        return Err(SurveyError::Options(format!(
            "fit-snr reads v_f at the next update, so planner.t_f ({t_f}) must equal planner.update_period ({period})"
        )));
    }
    Ok(period)
}
