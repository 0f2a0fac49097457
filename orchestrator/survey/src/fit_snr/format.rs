//! How the report and the parameter files print the fitted numbers.

use super::line::Estimate;

/// `v` in 3-digit scientific notation, or — when it is not finite.
pub(super) fn fmt_e(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "—".into()
    }
}

/// `value [low, high]`.
pub(super) fn fmt_est(e: &Estimate) -> String {
    format!("{} [{}, {}]", fmt_e(e.value), fmt_e(e.low), fmt_e(e.high))
}
