//! The points of the fit: per run and reduction, the noise variance and the mean squared
//! velocity change.

use serde::Serialize;

use super::options::extra_value;
use crate::reduce::ResponseModel;
use crate::survey::result::documented_delay;
use crate::survey::runner::{RunResult, PLANNER};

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

/// The fit's rows of run `r`, one per reduction of `responses`: `period` is the Planner's
/// update period (s), `extra_delay` the gravimeter delay the overrides add (s), `lag` the
/// gravimeter's lag time constant (s).
pub(super) fn rows_of(
    r: &RunResult,
    responses: &[ResponseModel],
    period: f64,
    extra_delay: f64,
    lag: f64,
) -> Vec<FitRow> {
    let v_max = extra_value(&r.spec.extra, &format!("{PLANNER}.v_max")).unwrap_or(f64::NAN);
    let (dv, dt) = window_changes(r, period);
    let mean_dv2 = if dv.is_empty() {
        f64::NAN
    } else {
        dv.iter().map(|d| d * d).sum::<f64>() / dv.len() as f64
    };
    let max_abs_dv = dv.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let delay = documented_delay(&r.spec.sampling, dt, lag) + extra_delay;
    let jerk2 = r.inband_jerk_rms.powi(2);
    responses
        .iter()
        .map(|m| {
            let (var, offset, error) = reduction_noise(r, *m, delay);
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

/// The velocity changes of the updates inside run `r`'s evaluation window, and its recording's
/// time step (s; NaN without a series).
fn window_changes(r: &RunResult, period: f64) -> (Vec<f64>, f64) {
    let Some(s) = &r.series else {
        return (Vec::new(), f64::NAN);
    };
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

/// Reduction `m` of run `r`: its noise variance ((m/s²)²), the timing offset eq 8 charges it
/// (s; `delay` is the documented one) and why it failed (empty if it did not).
fn reduction_noise(r: &RunResult, m: ResponseModel, delay: f64) -> (f64, f64, String) {
    if m == ResponseModel::None {
        return (r.three_point.std.powi(2), delay, String::new());
    }
    match r.responses.iter().find(|x| x.model == m.label()) {
        Some(x) => (
            x.stats.std.powi(2),
            if m == ResponseModel::Delay {
                delay - x.delay[0]
            } else {
                f64::NAN
            },
            x.error.clone().unwrap_or_default(),
        ),
        None => (f64::NAN, f64::NAN, "not computed".into()),
    }
}
