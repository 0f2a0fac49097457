//! The fit itself: run the smoothed planner over v_max × seeds and fit each reduction's noise
//! model, into a [`FitResult`] the printers write.

use serde::Serialize;

use super::line::{fit_line, LineFit};
use super::options::{check, extra_value, update_period, v_max_used, FitOptions};
use super::rows::{rows_of, FitRow};
use crate::reduce::{ResponseModel, Stencil};
use crate::survey::aggregate::{floor, LEVEL};
use crate::survey::batch::{collect, progress_bar};
use crate::survey::error::SurveyError;
use crate::survey::plan::prepare;
use crate::survey::runner::{RunSpec, Survey, PLANNER, SENSORS};

/// The fit of one reduction.
#[derive(Clone, Debug, Serialize)]
pub struct ReductionFit {
    pub reduction: String,
    pub fit: Option<LineFit>,
    pub error: Option<String>,
    /// Eq 8's excess regressed on the same x (slope = the analytic k).
    pub eq8: Option<LineFit>,
    pub mean_eq8_excess: f64,
    pub runs: usize,
}

/// What the runs came to: every point, each reduction's fit, and what the report states
/// beside them.
pub(super) struct FitResult {
    /// The `planner.v_max` values the runs used (m/s), and why they are not `--v-max`'s.
    pub(super) v_max: Vec<f64>,
    pub(super) v_max_note: Option<String>,
    pub(super) scenario: String,
    pub(super) rows: Vec<FitRow>,
    pub(super) fits: Vec<ReductionFit>,
    /// Analytic noise floor of the 3-point stencil (m/s²).
    pub(super) floor3: f64,
    /// Runs made.
    pub(super) runs: usize,
}

/// Check `opt`, make and run every run, and fit each reduction.
pub(super) fn run(opt: &FitOptions) -> Result<FitResult, SurveyError> {
    check(opt)?;
    let sv = survey(opt)?;
    let (v_max, v_max_note) = v_max_used(opt)?;
    let specs = specs(&sv, opt, &v_max);
    let period = update_period(&opt.extra)?;
    let extra_delay =
        extra_value(&opt.extra, &format!("{SENSORS}.gravimeter_delay")).unwrap_or(0.0);
    let bar = progress_bar(specs.len() as u64, opt.progress, "drape fit-snr");
    let results = collect(sv.run_all(&specs, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let sensors = sv.sensor_params(&opt.extra)?;
    let rows: Vec<FitRow> = results
        .iter()
        .flat_map(|r| {
            rows_of(
                r,
                &opt.responses,
                period,
                extra_delay,
                sensors.gravimeter_lag,
            )
        })
        .collect();
    let fits = opt.responses.iter().map(|m| fit_of(*m, &rows)).collect();
    let floor3 = floor(&sensors, Stencil::ThreePoint, sv.scenario.track.speed)?;
    Ok(FitResult {
        v_max,
        v_max_note,
        scenario: sv.scenario.name.clone(),
        rows,
        fits,
        floor3,
        runs: results.len(),
    })
}

/// Load the system for `opt`'s runs and check that it offers what they need.
fn survey(opt: &FitOptions) -> Result<Survey, SurveyError> {
    let mut sv = prepare(&opt.scenario, opt.track_length, &opt.system, &opt.load)?;
    sv.interrupt = opt.interrupt.clone();
    sv.responses = opt
        .responses
        .iter()
        .copied()
        .filter(|m| *m != ResponseModel::None)
        .collect();
    if !sv.sampling_modes.contains(&opt.sampling) {
        return Err(SurveyError::Options(format!(
            "unknown gravimeter_sampling `{}` (the FMU offers: {})",
            opt.sampling,
            sv.sampling_modes.join(", ")
        )));
    }
    if !sv.planner_modes.iter().any(|m| m == "smoothed") {
        return Err(SurveyError::Options(
            "the Planner FMU has no `smoothed` mode".into(),
        ));
    }
    Ok(sv)
}

/// The smoothed-planner runs: every v_max × seed, with the series kept for the Δv.
fn specs(sv: &Survey, opt: &FitOptions, v_max: &[f64]) -> Vec<RunSpec> {
    let f = |v: f64| format!("{v:?}");
    let mut specs = Vec::new();
    for &v in v_max {
        for seed in 1..=opt.seeds {
            let mut s = sv.spec(0, "smoothed", true, &opt.sampling, seed);
            s.keep_series = true;
            s.extra.push((format!("{PLANNER}.v_max"), f(v)));
            s.extra.extend(opt.extra.iter().cloned());
            specs.push(s);
        }
    }
    specs
}

/// The fit of reduction `m` over its rows, and eq 8's excess regressed on the same x.
fn fit_of(m: ResponseModel, rows: &[FitRow]) -> ReductionFit {
    let these: Vec<&FitRow> = rows.iter().filter(|r| r.reduction == m.label()).collect();
    let x: Vec<f64> = these.iter().map(|r| r.mean_dv2).collect();
    let y: Vec<f64> = these.iter().map(|r| r.noise_var).collect();
    let e8: Vec<f64> = these.iter().map(|r| r.eq8_excess_var).collect();
    let fit = fit_line(&x, &y, LEVEL);
    let finite_e8: Vec<f64> = e8.iter().copied().filter(|v| v.is_finite()).collect();
    ReductionFit {
        reduction: m.label(),
        runs: y.iter().filter(|v| v.is_finite()).count(),
        error: fit.as_ref().err().map(|e| e.to_string()),
        fit: fit.ok(),
        eq8: fit_line(&x, &e8, LEVEL).ok(),
        mean_eq8_excess: if finite_e8.is_empty() {
            f64::NAN
        } else {
            finite_e8.iter().sum::<f64>() / finite_e8.len() as f64
        },
    }
}
