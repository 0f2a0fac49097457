//! Student-t confidence intervals over seeds.
//!
//! The t distribution is statrs's (`StudentsT`): its quantile inverts the CDF to 5e-14 in
//! probability over df 1-400, five times closer than the bisection on a hand-written
//! incomplete beta function it replaced (2.4e-13; the quantiles agree to 2.2e-12 relative).
//! Tested against tabulated quantiles (`survey::tests`).

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The standard t distribution with `df` degrees of freedom, or None unless df > 0.
fn standard_t(df: f64) -> Option<StudentsT> {
    StudentsT::new(0.0, 1.0, df).ok()
}

/// CDF of Student's t with `df` degrees of freedom (NaN unless df > 0).
pub fn t_cdf(t: f64, df: f64) -> f64 {
    standard_t(df).map_or(f64::NAN, |d| d.cdf(t))
}

/// Quantile of Student's t: the t with `t_cdf(t, df) = p`, p in (0, 1), df > 0.
/// Returns NaN outside that domain.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    standard_t(df).map_or(f64::NAN, |d| d.inverse_cdf(p))
}

/// Mean of a sample with its two-sided Student-t confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub sd: f64,
    /// Half width of the interval (NaN with fewer than two values).
    pub half_width: f64,
    pub level: f64,
}

impl Interval {
    /// The interval of the mean of `x` at confidence `level` (e.g. 0.95).
    pub fn of(x: &[f64], level: f64) -> Interval {
        let n = x.len();
        let mean = if n == 0 {
            f64::NAN
        } else {
            x.iter().sum::<f64>() / n as f64
        };
        if n < 2 {
            return Interval {
                n,
                mean,
                sd: f64::NAN,
                half_width: f64::NAN,
                level,
            };
        }
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let t = t_quantile(0.5 + 0.5 * level, (n - 1) as f64);
        Interval {
            n,
            mean,
            sd,
            half_width: t * sd / (n as f64).sqrt(),
            level,
        }
    }
    pub fn low(&self) -> f64 {
        self.mean - self.half_width
    }
    pub fn high(&self) -> f64 {
        self.mean + self.half_width
    }
    /// `mean [low, high]` scaled by `scale`, with `digits` decimals.
    pub fn fmt_scaled(&self, scale: f64, digits: usize) -> String {
        if self.half_width.is_finite() {
            format!(
                "{:.d$} [{:.d$}, {:.d$}]",
                self.mean * scale,
                self.low() * scale,
                self.high() * scale,
                d = digits
            )
        } else {
            format!("{:.d$}", self.mean * scale, d = digits)
        }
    }
}
