//! The straight-line fit with intervals the noise model is fitted by.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::survey::student::t_quantile;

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
