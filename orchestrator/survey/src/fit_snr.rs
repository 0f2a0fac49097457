//! `drape fit-snr`: fit the noise model of the smoothed planner's eq 21 from simulation.
//!
//! Eq 21 scores a final velocity v_f by SNR = (GM/d²)² / (n_indep + n_path), n_path =
//! k·(v_f − v_i)². Here each run is one smoothed-planner survey through the FMUs (the
//! survey's runner, [`crate::survey::Survey`]); the runs sweep `planner.v_max` (and seeds) so
//! the velocity changes spread. Per run and per reduction (raw, and each estimated gravimeter
//! response) the fit takes
//!
//! * y = std²(recovered − true anomaly) over the evaluation window, (m/s²)²;
//! * x = mean over the updates inside the window of (v_f − v_i)², (m/s)², with v_i and v_f
//!   the setpoint velocity (backward difference of the recorded `planner.z_goal`) at the
//!   update and at the next one (t_f = update_period, so the transition ends there);
//!
//! and fits y = n_indep + k·x by ordinary least squares ([`fit_line`], Student-t 95 %
//! intervals). Beside it: eq 8's analytic excess δ²·mean(in-band jerk²) regressed on the same x
//! (δ the sampling mode's documented timing offset), the analytic floor, and the paper's
//! constants. Writes `fit_snr.md`, `fit_snr.csv` and `planner_snr.set` (docs/planner.md,
//! "Fitting eq 21").

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::reduce::MGAL;
use crate::reduce::{ResponseModel, Stencil};
use crate::survey::report::{
    collect, create_dir, documented_delay, floor, prepare, progress_bar, write_csv, write_text,
    HEADLINE_SAMPLING, LEVEL,
};
use crate::survey::runner::{default_system_path, RunResult, RunSpec, PLANNER, SENSORS};
use crate::survey::student::t_quantile;
use crate::survey::SurveyError;
use drape_engine::LoadOptions;

/// The paper's constants of eq 21 (no units given; the Planner's defaults).
pub const PAPER_N_INDEP: f64 = 6.5e-6;
pub const PAPER_N_PATH_COEFF: f64 = 1.67e-9;
/// The Planner's default update period and transition length (s).
pub const DEFAULT_UPDATE_PERIOD: f64 = 10.0;
/// Default `planner.v_max` sweep (m/s): the Planner's default 0.3 and three tighter limits.
pub const DEFAULT_V_MAX: &[f64] = &[0.05, 0.1, 0.2, 0.3];

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("{n} finite points, a line with intervals needs at least 3")]
    TooFew { n: usize },
    #[error("the regressor does not vary (all x = {x}): the slope is not determined")]
    ConstantRegressor { x: f64 },
    #[error("x and y differ in length ({x} vs {y})")]
    Length { x: usize, y: usize },
}

/// One fitted coefficient with its interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub se: f64,
    pub low: f64,
    pub high: f64,
}

impl Estimate {
    pub fn contains(&self, v: f64) -> bool {
        self.low <= v && v <= self.high
    }
}

/// y = intercept + slope·x by least squares.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LineFit {
    pub n: usize,
    pub intercept: Estimate,
    pub slope: Estimate,
    pub r2: f64,
    /// Residual standard deviation (n − 2 degrees of freedom).
    pub residual_sd: f64,
}

/// Ordinary least squares of y on [1, x] (non-finite pairs dropped), with Student-t intervals
/// at `level` from the residual variance (n − 2 dof).
pub fn fit_line(x: &[f64], y: &[f64], level: f64) -> Result<LineFit, FitError> {
    if x.len() != y.len() {
        return Err(FitError::Length {
            x: x.len(),
            y: y.len(),
        });
    }
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pts.len();
    if n < 3 {
        return Err(FitError::TooFew { n });
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let scale = pts.iter().fold(0.0_f64, |m, p| m.max(p.0.abs()));
    if scale == 0.0 || sxx <= n as f64 * (1e-12 * scale).powi(2) {
        return Err(FitError::ConstantRegressor { x: mx });
    }
    // Design matrix scaled so both columns are O(1): x spans ~1e-3 and y ~1e-11 in SI.
    let xs = sxx.sqrt() / (n as f64).sqrt();
    let a = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { (pts[i].0 - mx) / xs });
    let b = DVector::from_iterator(n, pts.iter().map(|p| p.1));
    let svd = a.clone().svd(true, true);
    let beta = svd
        .solve(&b, 1e-12)
        .map_err(|_| FitError::ConstantRegressor { x: mx })?;
    let resid = &b - &a * &beta;
    let rss = resid.norm_squared();
    let tss: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let dof = (n - 2) as f64;
    let s2 = rss / dof;
    let cov = (a.transpose() * &a)
        .try_inverse()
        .ok_or(FitError::ConstantRegressor { x: mx })?
        * s2;
    // Back to y = c + k·x: k = β1/xs, c = β0 − k·mx.
    let k = beta[1] / xs;
    let se_k = cov[(1, 1)].sqrt() / xs;
    let c = beta[0] - k * mx;
    // var(c) = var(β0) + mx²·var(k) (β0 and β1 are uncorrelated: the x column is centred).
    let se_c = (cov[(0, 0)] + mx * mx * se_k * se_k).sqrt();
    let t = t_quantile(0.5 + 0.5 * level, dof);
    let est = |v: f64, se: f64| Estimate {
        value: v,
        se,
        low: v - t * se,
        high: v + t * se,
    };
    Ok(LineFit {
        n,
        intercept: est(c, se_c),
        slope: est(k, se_k),
        r2: if tss > 0.0 { 1.0 - rss / tss } else { f64::NAN },
        residual_sd: s2.sqrt(),
    })
}

/// The velocity changes v_f − v_i (m/s) of the updates at n·`period` whose transition lies in
/// [`t_lo`, `t_hi`]: the setpoint velocity is the backward difference of `z_goal` at the row
/// nearest each update time (the old segment's end velocity, i.e. v_i; at the next update it is
/// that transition's v_f, as t_f = period).
pub fn velocity_changes(
    time: &[f64],
    z_goal: &[f64],
    period: f64,
    t_lo: f64,
    t_hi: f64,
) -> Vec<f64> {
    let n = time.len().min(z_goal.len());
    if n < 2 || period <= 0.0 || !period.is_finite() {
        return Vec::new();
    }
    let velocity_at = |t: f64| -> Option<f64> {
        let k = time[..n].partition_point(|&ti| ti < t - 1e-9);
        if k == 0 || k >= n || (time[k] - t).abs() > 1e-6 {
            return None;
        }
        let dt = time[k] - time[k - 1];
        (dt > 0.0).then(|| (z_goal[k] - z_goal[k - 1]) / dt)
    };
    let first = (t_lo / period).ceil().max(1.0) as u64;
    let mut out = Vec::new();
    let mut m = first;
    loop {
        let (t0, t1) = (m as f64 * period, (m + 1) as f64 * period);
        if t1 > t_hi + 1e-9 {
            break;
        }
        if let (Some(vi), Some(vf)) = (velocity_at(t0), velocity_at(t1)) {
            out.push(vf - vi);
        }
        m += 1;
    }
    out
}

/// Options of [`fit_snr`].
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

/// One run and one reduction: a point of the fit (`fit_snr.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct FitRow {
    pub reduction: String,
    pub seed: u32,
    pub sampling: String,
    pub v_max: f64,
    /// std²(recovered − true) over the window, (m/s²)².
    pub noise_var: f64,
    /// mean (v_f − v_i)² over the updates in the window, (m/s)².
    pub mean_dv2: f64,
    pub max_abs_dv: f64,
    pub updates: usize,
    /// rms in-band jerk of the vehicle over the window, m/s³.
    pub inband_jerk_rms: f64,
    /// Timing offset eq 8 charges (s): the mode's documented delay, minus δ̂ for `delay`;
    /// NaN for `lag`/`fir` (not a pure offset).
    pub offset_s: f64,
    /// Eq 8's excess variance offset²·jerk², (m/s²)².
    pub eq8_excess_var: f64,
    /// Why this reduction failed on this run (then noise_var is NaN and the row is not fitted).
    pub error: String,
}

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

/// What [`fit_snr`] wrote.
#[derive(Debug)]
pub struct FitOutput {
    pub rows: Vec<FitRow>,
    pub fits: Vec<ReductionFit>,
    pub markdown: PathBuf,
    pub csv: PathBuf,
    pub set_files: Vec<PathBuf>,
    pub elapsed_s: f64,
}

fn fmt_e(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "—".into()
    }
}

fn fmt_est(e: &Estimate) -> String {
    format!("{} [{}, {}]", fmt_e(e.value), fmt_e(e.low), fmt_e(e.high))
}

/// The effective value of `name` among `extra` (last wins), parsed.
fn extra_value(extra: &[(String, String)], name: &str) -> Option<f64> {
    extra
        .iter()
        .rev()
        .find(|(k, _)| k == name)
        .and_then(|(_, v)| v.trim().parse().ok())
}

/// The `planner.v_max` values the runs use, and a note when the sweep is not `--v-max`'s: an
/// override of `planner.v_max` (`--set`, `--set-file`) is applied last, so it fixes v_max for
/// every run and the sweep is that one value.
fn v_max_used(opt: &FitOptions) -> Result<(Vec<f64>, Option<String>), SurveyError> {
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

fn rows_of(
    r: &RunResult,
    opt: &FitOptions,
    period: f64,
    extra_delay: f64,
    lag: f64,
) -> Vec<FitRow> {
    let v_max = extra_value(&r.spec.extra, &format!("{PLANNER}.v_max")).unwrap_or(f64::NAN);
    let (dv, dt) = match &r.series {
        Some(s) => {
            let dt = if s.time.len() > 1 {
                s.time[1] - s.time[0]
            } else {
                f64::NAN
            };
            // The window in time: the rows whose x lies within the reduction's window.
            let (xl, xh) = (
                s.x_window.first().copied().unwrap_or(f64::NAN),
                s.x_window.last().copied().unwrap_or(f64::NAN),
            );
            let lo = s.x.iter().position(|&x| x >= xl).unwrap_or(0);
            let hi = s.x.iter().rposition(|&x| x <= xh).unwrap_or(0);
            let (tl, th) = (
                s.time.get(lo).copied().unwrap_or(f64::NAN),
                s.time.get(hi).copied().unwrap_or(f64::NAN),
            );
            (velocity_changes(&s.time, &s.z_goal, period, tl, th), dt)
        }
        None => (Vec::new(), f64::NAN),
    };
    let mean_dv2 = if dv.is_empty() {
        f64::NAN
    } else {
        dv.iter().map(|d| d * d).sum::<f64>() / dv.len() as f64
    };
    let max_abs_dv = dv.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let delay = documented_delay(&r.spec.sampling, dt, lag) + extra_delay;
    let jerk2 = r.inband_jerk_rms.powi(2);
    opt.responses
        .iter()
        .map(|m| {
            let (var, offset, error) = if *m == ResponseModel::None {
                (r.three_point.std.powi(2), delay, String::new())
            } else {
                match r.responses.iter().find(|x| x.model == m.label()) {
                    Some(x) => (
                        x.stats.std.powi(2),
                        if *m == ResponseModel::Delay {
                            delay - x.delay[0]
                        } else {
                            f64::NAN
                        },
                        x.error.clone().unwrap_or_default(),
                    ),
                    None => (f64::NAN, f64::NAN, "not computed".into()),
                }
            };
            FitRow {
                reduction: m.label(),
                seed: r.spec.seed,
                sampling: r.spec.sampling.clone(),
                v_max,
                noise_var: var,
                mean_dv2,
                max_abs_dv,
                updates: dv.len(),
                inband_jerk_rms: r.inband_jerk_rms,
                offset_s: offset,
                eq8_excess_var: offset * offset * jerk2,
                error,
            }
        })
        .collect()
}

/// Run the smoothed planner over `v_max` × seeds, fit eq 21's noise model for each reduction
/// and write `fit_snr.md`, `fit_snr.csv` and the Planner parameter files into `out_dir`.
pub fn fit_snr(opt: &FitOptions) -> Result<FitOutput, SurveyError> {
    let started = Instant::now();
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
    let (v_max, v_max_note) = v_max_used(opt)?;
    let f = |v: f64| format!("{v:?}");
    let mut specs: Vec<RunSpec> = Vec::new();
    for &v in &v_max {
        for seed in 1..=opt.seeds {
            let mut s = sv.spec(0, "smoothed", true, &opt.sampling, seed);
            s.keep_series = true;
            s.extra.push((format!("{PLANNER}.v_max"), f(v)));
            s.extra.extend(opt.extra.iter().cloned());
            specs.push(s);
        }
    }
    // The update period the Δv are read at: t_f must equal it (the transition fills it).
    let period = extra_value(&opt.extra, &format!("{PLANNER}.update_period"))
        .unwrap_or(DEFAULT_UPDATE_PERIOD);
    let t_f = extra_value(&opt.extra, &format!("{PLANNER}.t_f")).unwrap_or(DEFAULT_UPDATE_PERIOD);
    if (t_f - period).abs() > 1e-9 {
        return Err(SurveyError::Options(format!(
            "fit-snr reads v_f at the next update, so planner.t_f ({t_f}) must equal planner.update_period ({period})"
        )));
    }
    let extra_delay =
        extra_value(&opt.extra, &format!("{SENSORS}.gravimeter_delay")).unwrap_or(0.0);
    let bar = progress_bar(specs.len() as u64, opt.progress, "drape fit-snr");
    let results = collect(sv.run_all(&specs, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let sensors = sv.sensor_params(&opt.extra)?;

    let rows: Vec<FitRow> = results
        .iter()
        .flat_map(|r| rows_of(r, opt, period, extra_delay, sensors.gravimeter_lag))
        .collect();
    let fits: Vec<ReductionFit> = opt
        .responses
        .iter()
        .map(|m| {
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
        })
        .collect();

    let dir = opt.out_dir.clone();
    create_dir(&dir)?;
    let csv = dir.join("fit_snr.csv");
    write_csv(&csv, &rows)?;
    let floor3 = floor(&sensors, Stencil::ThreePoint, sv.scenario.track.speed)?;
    let mut set_files = Vec::new();
    let mut set_notes = Vec::new();
    for rf in &fits {
        let name = if rf.reduction == "none" {
            "planner_snr.set".to_string()
        } else {
            format!("planner_snr_{}.set", rf.reduction.replace([':', '='], "_"))
        };
        let Some(fit) = &rf.fit else {
            set_notes.push(format!(
                "`{name}` not written: {}",
                rf.error.clone().unwrap_or_default()
            ));
            continue;
        };
        if fit.intercept.value.is_nan() || fit.intercept.value <= 0.0 {
            set_notes.push(format!(
                "`{name}` not written: fitted n_indep {} is not positive (the Planner needs n_indep > 0)",
                fmt_e(fit.intercept.value)
            ));
            continue;
        }
        let mut text = format!(
            "# drape fit-snr: eq 21 noise model fitted to the `{}` reduction, scenario {}, sampling {}, seeds 1..={}, planner.v_max {:?}\n# noise variance = n_indep + n_path_coeff * mean((v_f - v_i)^2); SI units (m^2/s^4, 1/s^2)\n",
            rf.reduction, sv.scenario.name, opt.sampling, opt.seeds, v_max
        );
        let k = if fit.slope.value < 0.0 {
            let _ = writeln!(
                text,
                "# fitted k = {:e} < 0 (the Planner needs n_path_coeff >= 0): written as 0",
                fit.slope.value
            );
            0.0
        } else {
            fit.slope.value
        };
        let _ = writeln!(text, "planner.n_indep={:e}", fit.intercept.value);
        let _ = writeln!(text, "planner.n_path_coeff={k:e}");
        let p = dir.join(&name);
        write_text(&p, &text)?;
        set_files.push(p);
    }

    let elapsed_s = started.elapsed().as_secs_f64();
    let md = markdown(
        opt,
        &v_max,
        v_max_note.as_deref(),
        &sv.scenario.name,
        &rows,
        &fits,
        floor3,
        &set_notes,
        results.len(),
        elapsed_s,
    );
    let markdown_path = dir.join("fit_snr.md");
    write_text(&markdown_path, &md)?;
    Ok(FitOutput {
        rows,
        fits,
        markdown: markdown_path,
        csv,
        set_files,
        elapsed_s,
    })
}

#[allow(clippy::too_many_arguments)]
fn markdown(
    opt: &FitOptions,
    v_max: &[f64],
    v_max_note: Option<&str>,
    scenario: &str,
    rows: &[FitRow],
    fits: &[ReductionFit],
    floor3: f64,
    set_notes: &[String],
    runs: usize,
    elapsed_s: f64,
) -> String {
    let mut m = String::new();
    let x: Vec<f64> = rows
        .iter()
        .filter(|r| r.reduction == "none")
        .map(|r| r.mean_dv2)
        .filter(|v| v.is_finite())
        .collect();
    let (xmin, xmax) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let _ = writeln!(
        m,
        "# drape fit-snr: eq 21's noise model from simulation\n\n\
         Scenario `{scenario}`, smoothed planner, estimator on, gravimeter_sampling `{}`, 3-point stencil; \
         `planner.v_max` ∈ {:?} m/s × seeds 1..={} = {runs} runs in {elapsed_s:.1} s. Extra overrides: {}.{}\n\n\
         Model: noise variance = n_indep + k · mean((v_f − v_i)²), fitted by ordinary least squares over runs, \
         {:.0} % Student-t intervals. Noise variance = std² of (recovered − true anomaly) over the evaluation window \
         of one run, (m/s²)². v_f − v_i = the setpoint velocity (backward difference of `planner.z_goal`) at the \
         next update minus that at this update, for each update inside the window; mean((v_f − v_i)²) over \
         them, (m/s)²: {} to {} over the runs.\n",
        opt.sampling,
        v_max,
        opt.seeds,
        if opt.extra.is_empty() {
            "none".to_string()
        } else {
            opt.extra
                .iter()
                .map(|(k, v)| format!("`{k}={v}`"))
                .collect::<Vec<_>>()
                .join(", ")
        },
        v_max_note.map_or_else(String::new, |n| format!(" {n}")),
        LEVEL * 100.0,
        fmt_e(xmin),
        fmt_e(xmax),
    );
    let _ = writeln!(
        m,
        "| reduction | n_indep (m²/s⁴) | k = n_path_coeff (1/s²) | R² | runs | √n_indep (mGal) | √(n_indep/k) (m/s) | eq 8: intercept (m²/s⁴) | eq 8: k (1/s²) | eq 8: mean excess (m²/s⁴) | fitted mean path term k·mean(Δv²) (m²/s⁴) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for rf in fits {
        let mean_x = {
            let v: Vec<f64> = rows
                .iter()
                .filter(|r| r.reduction == rf.reduction && r.noise_var.is_finite())
                .map(|r| r.mean_dv2)
                .filter(|v| v.is_finite())
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        match &rf.fit {
            Some(f) => {
                let _ = writeln!(
                    m,
                    "| {} | {} | {} | {:.3} | {} | {:.4} | {} | {} | {} | {} | {} |",
                    rf.reduction,
                    fmt_est(&f.intercept),
                    fmt_est(&f.slope),
                    f.r2,
                    rf.runs,
                    f.intercept.value.max(0.0).sqrt() / MGAL,
                    if f.slope.value > 0.0 && f.intercept.value > 0.0 {
                        format!("{:.3}", (f.intercept.value / f.slope.value).sqrt())
                    } else {
                        "—".into()
                    },
                    rf.eq8
                        .as_ref()
                        .map_or("—".into(), |e| fmt_est(&e.intercept)),
                    rf.eq8.as_ref().map_or("—".into(), |e| fmt_est(&e.slope)),
                    fmt_e(rf.mean_eq8_excess),
                    fmt_e(f.slope.value * mean_x),
                );
            }
            None => {
                let _ = writeln!(
                    m,
                    "| {} | not fitted: {} | | | {} | | | | | | |",
                    rf.reduction,
                    rf.error.clone().unwrap_or_default(),
                    rf.runs
                );
            }
        }
    }
    let _ = writeln!(
        m,
        "| paper (units not given) | {} | {} | | | | {:.1} | | | | |",
        fmt_e(PAPER_N_INDEP),
        fmt_e(PAPER_N_PATH_COEFF),
        (PAPER_N_INDEP / PAPER_N_PATH_COEFF).sqrt()
    );
    let _ = writeln!(
        m,
        "| analytic floor (zero offset, no path noise) | {} | 0 | | | {:.4} | | | | | |\n",
        fmt_e(floor3 * floor3),
        floor3 / MGAL
    );
    let _ = writeln!(
        m,
        "Eq 8 columns: the excess variance eq 8 predicts per run, δ² · (rms in-band jerk of the vehicle)², with δ \
         the timing offset left in the reduction (raw: the sampling mode's documented delay; `delay`: that minus the \
         run's estimated δ̂; `lag`, `fir:N`: not a pure offset, —), regressed on the same mean((v_f − v_i)²): its \
         slope is the analytic k, its intercept the part of eq 8's excess that is not proportional to it (add the floor \
         for the analytic n_indep).\n\n\
         The paper's constants in the Planner's SI units: n_indep = 6.5e-6 m²/s⁴ would be a noise std of {:.0} mGal \
         (Table II: 0.22 mGal); read as mGal², 6.5e-6 mGal² would be {:.4} mGal, far below the floor. Neither reading \
         matches, so the paper's unit (or normalisation) is unknown; only the ratio n_indep/k, which is what the \
         planner's choice depends on, compares: √(n_indep/k) is the |v_f − v_i| at which the path term equals n_indep.\n",
        PAPER_N_INDEP.sqrt() / MGAL,
        PAPER_N_INDEP.sqrt(),
    );
    if !set_notes.is_empty() {
        for n in set_notes {
            let _ = writeln!(m, "* {n}");
        }
        m.push('\n');
    }
    let _ = writeln!(
        m,
        "Planner parameters: `planner_snr.set` (raw reduction) and `planner_snr_<response>.set`; \
         use them with `drape survey --set-file planner_snr.set` (or `drape run`/`drape study`). \
         Per-run data: `fit_snr.csv` (seed, v_max, reduction, noise_var, mean_dv2, …)."
    );
    m
}

/// `drape fit-snr`.
#[derive(Args, Debug, Clone)]
pub struct FitSnrArgs {
    /// Seeds per planner.v_max value.
    #[arg(long, default_value_t = 4)]
    pub seeds: u32,
    #[arg(long, default_value = "magma_chamber")]
    pub scenario: String,
    /// gravimeter_sampling of every run.
    #[arg(long, default_value = HEADLINE_SAMPLING)]
    pub sampling: String,
    /// Reductions to fit (comma-separated): none (raw), delay, lag, fir:N.
    #[arg(long, value_delimiter = ',', default_value = "none,delay,lag,fir:5")]
    pub response: Vec<String>,
    /// planner.v_max values swept (m/s, comma-separated): they spread v_f − v_i.
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_V_MAX.to_vec())]
    pub v_max: Vec<f64>,
    #[command(flatten)]
    pub run: crate::survey::cli::RunArgs,
    /// Output directory.
    #[arg(short, long, default_value = "results/fit_snr")]
    pub output: PathBuf,
    #[arg(short, long)]
    pub quiet: bool,
}

/// Handle `drape fit-snr`.
pub fn main(a: &FitSnrArgs) -> ExitCode {
    let fail = |msg: String| {
        eprintln!("drape: error: {msg}");
        ExitCode::from(1)
    };
    let extra = match a.run.overrides() {
        Ok(e) => e,
        Err(e) => return fail(e),
    };
    let responses: Result<Vec<ResponseModel>, _> = a.response.iter().map(|r| r.parse()).collect();
    let responses = match responses {
        Ok(r) => r,
        Err(e) => return fail(format!("--response: {e}")),
    };
    let interrupt = match drape_engine::output::Interrupt::install() {
        Ok(i) => i,
        Err(e) => return fail(format!("cannot install the signal handlers: {e}")),
    };
    let mut opt = FitOptions {
        scenario: a.scenario.clone(),
        seeds: a.seeds,
        out_dir: a.output.clone(),
        load: a.run.load(),
        track_length: a.run.track_length,
        sampling: a.sampling.clone(),
        responses,
        v_max: a.v_max.clone(),
        extra,
        progress: !a.quiet,
        interrupt: Some(interrupt),
        ..FitOptions::default()
    };
    if let Some(s) = &a.run.system {
        opt.system = s.clone();
    }
    match fit_snr(&opt) {
        Ok(out) => {
            eprintln!(
                "drape: fit-snr: {} rows in {:.1} s -> {}",
                out.rows.len(),
                out.elapsed_s,
                out.markdown.display()
            );
            ExitCode::SUCCESS
        }
        Err(SurveyError::Interrupted { .. }) => {
            eprintln!(
                "drape: fit-snr interrupted; nothing was written to {}",
                opt.out_dir.display()
            );
            ExitCode::from(3)
        }
        Err(e) => fail(e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// Synthetic runs with known n_indep and k (SI magnitudes of the case study) plus seeded
    /// Gaussian noise: both are recovered within their 95 % intervals, and a wrong k is not.
    #[test]
    fn fit_recovers_known_constants_within_their_intervals() {
        let (n_indep, k) = (4.7e-12, 2.0e-9);
        let mut covered = [0usize; 2];
        let trials = 200;
        for seed in 0..trials {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let noise = Normal::new(0.0, 3e-13).unwrap();
            let x: Vec<f64> = (0..40).map(|_| rng.random_range(0.0..2e-3)).collect();
            let y: Vec<f64> = x
                .iter()
                .map(|&xi| n_indep + k * xi + noise.sample(&mut rng))
                .collect();
            let f = fit_line(&x, &y, 0.95).unwrap();
            covered[0] += usize::from(f.intercept.contains(n_indep));
            covered[1] += usize::from(f.slope.contains(k));
            if seed == 0 {
                assert!(f.intercept.contains(n_indep), "{f:?}");
                assert!(f.slope.contains(k), "{f:?}");
                assert!(
                    !f.slope.contains(2.0 * k) && !f.slope.contains(0.0),
                    "{f:?}"
                );
                assert!(f.r2 > 0.5, "{f:?}");
            }
        }
        // 95 % intervals cover in ~95 % of trials (binomial: 200 trials, > 88 % by far).
        for c in covered {
            assert!((176..=200).contains(&c), "coverage {c}/{trials}");
        }
    }

    #[test]
    fn an_exact_line_is_recovered_and_degenerate_inputs_are_refused() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 3.0, 5.0, 7.0];
        let f = fit_line(&x, &y, 0.95).unwrap();
        assert!((f.intercept.value - 1.0).abs() < 1e-12 && (f.slope.value - 2.0).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        assert_eq!(
            fit_line(&[1.0, 2.0], &[1.0, 2.0], 0.95),
            Err(FitError::TooFew { n: 2 })
        );
        assert!(matches!(
            fit_line(&[1.0; 5], &[1.0, 2.0, 3.0, 4.0, 5.0], 0.95),
            Err(FitError::ConstantRegressor { .. })
        ));
        // NaN points are dropped, not propagated.
        let f = fit_line(
            &[0.0, 1.0, f64::NAN, 2.0, 3.0],
            &[1.0, 3.0, 4.0, 5.0, 7.0],
            0.95,
        )
        .unwrap();
        assert_eq!(f.n, 4);
    }

    #[test]
    fn velocity_changes_of_a_piecewise_linear_setpoint() {
        // 0.1 s rows; velocity 0 until 10 s, then 0.2 m/s, then −0.1 m/s from 20 s on.
        let time: Vec<f64> = (0..=400).map(|i| i as f64 * 0.1).collect();
        let v = |t: f64| {
            if t <= 10.0 {
                0.0
            } else if t <= 20.0 {
                0.2
            } else {
                -0.1
            }
        };
        let mut z = vec![0.0];
        for i in 1..time.len() {
            z.push(z[i - 1] + v(time[i]) * 0.1);
        }
        let dv = velocity_changes(&time, &z, 10.0, 0.0, 40.0);
        assert_eq!(dv.len(), 3, "{dv:?}");
        assert!((dv[0] - 0.2).abs() < 1e-9 && (dv[1] + 0.3).abs() < 1e-9 && dv[2].abs() < 1e-9);
        // Only the updates whose transition lies inside the window.
        assert_eq!(velocity_changes(&time, &z, 10.0, 15.0, 40.0).len(), 2);
        assert_eq!(velocity_changes(&time, &z, 10.0, 15.0, 39.0).len(), 1);
    }
}
