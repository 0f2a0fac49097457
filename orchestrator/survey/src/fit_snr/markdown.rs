//! `fit_snr.md`: the fitted constants beside eq 8's, the paper's and the floor.

use std::fmt::Write as _;

use super::fit::{FitResult, ReductionFit};
use super::format::{fmt_e, fmt_est};
use super::options::{FitOptions, PAPER_N_INDEP, PAPER_N_PATH_COEFF};
use super::rows::FitRow;
use crate::reduce::MGAL;
use crate::survey::aggregate::LEVEL;

/// The report of `result`; `set_notes` say which parameter files were not written and why.
pub(super) fn markdown(
    opt: &FitOptions,
    result: &FitResult,
    set_notes: &[String],
    elapsed_s: f64,
) -> String {
    let mut m = String::new();
    header(&mut m, opt, result, elapsed_s);
    let _ = writeln!(
        m,
        "| reduction | n_indep (m²/s⁴) | k = n_path_coeff (1/s²) | R² | runs | √n_indep (mGal) | √(n_indep/k) (m/s) | eq 8: intercept (m²/s⁴) | eq 8: k (1/s²) | eq 8: mean excess (m²/s⁴) | fitted mean path term k·mean(Δv²) (m²/s⁴) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for rf in &result.fits {
        fit_row(&mut m, rf, &result.rows);
    }
    reference_rows(&mut m, result.floor3);
    footer(&mut m, set_notes);
    m
}

/// The title and the paragraph saying what was run and what the model is.
fn header(m: &mut String, opt: &FitOptions, result: &FitResult, elapsed_s: f64) {
    let x: Vec<f64> = result
        .rows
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
    let extra = if opt.extra.is_empty() {
        "none".to_string()
    } else {
        opt.extra
            .iter()
            .map(|(k, v)| format!("`{k}={v}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        m,
        "# drape fit-snr: eq 21's noise model from simulation\n\n\
         Scenario `{}`, smoothed planner, estimator on, gravimeter_sampling `{}`, 3-point stencil; \
         `planner.v_max` ∈ {:?} m/s × seeds 1..={} = {} runs in {elapsed_s:.1} s. Extra overrides: {extra}.{}\n\n\
         Model: noise variance = n_indep + k · mean((v_f − v_i)²), fitted by ordinary least squares over runs, \
         {:.0} % Student-t intervals. Noise variance = std² of (recovered − true anomaly) over the evaluation window \
         of one run, (m/s²)². v_f − v_i = the setpoint velocity (backward difference of `planner.z_goal`) at the \
         next update minus that at this update, for each update inside the window; mean((v_f − v_i)²) over \
         them, (m/s)²: {} to {} over the runs.\n",
        result.scenario,
        opt.sampling,
        result.v_max,
        opt.seeds,
        result.runs,
        result
            .v_max_note
            .as_deref()
            .map_or_else(String::new, |n| format!(" {n}")),
        LEVEL * 100.0,
        fmt_e(xmin),
        fmt_e(xmax),
    );
}

/// One reduction's line of the table.
fn fit_row(m: &mut String, rf: &ReductionFit, rows: &[FitRow]) {
    let Some(f) = &rf.fit else {
        let _ = writeln!(
            m,
            "| {} | not fitted: {} | | | {} | | | | | | |",
            rf.reduction,
            rf.error.clone().unwrap_or_default(),
            rf.runs
        );
        return;
    };
    let mean_x = {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.reduction == rf.reduction && r.noise_var.is_finite())
            .map(|r| r.mean_dv2)
            .filter(|v| v.is_finite())
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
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

/// The paper's constants and the analytic floor (`floor3`, m/s²) as the table's last lines.
fn reference_rows(m: &mut String, floor3: f64) {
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
}

/// What the eq 8 columns and the paper's constants mean, the files not written, and how to
/// use the files that were.
fn footer(m: &mut String, set_notes: &[String]) {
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
}
