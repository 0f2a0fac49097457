//! Statistics over the evaluation window (Table II): the standard deviation of
//! (recovered − true anomaly at the gravimeter) and the mean recovered anomaly.
//!
//! Standard deviations are sample standard deviations (divisor n − 1). Note that the
//! filtered samples are strongly correlated (bandwidth fc ≪ fs/2), so the number of
//! independent values is about `2·fc·T`, not n; confidence intervals belong over runs.

use serde::{Deserialize, Serialize};

use super::error::ReduceError;

/// Half-open sample range `[start, end)` of the evaluation window, as indices into the
/// *input* series (the CSV rows), with the matching times.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    pub start: usize,
    pub end: usize,
    pub t_start: f64,
    /// Time of the last sample in the window (index `end − 1`).
    pub t_end: f64,
}

impl Window {
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// Statistics of a recovered anomaly over the evaluation window (SI, m/s²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Samples in the window.
    pub samples: usize,
    /// Mean recovered (filtered) anomaly.
    pub mean_recovered: f64,
    /// Mean true anomaly at the gravimeter, when the truth is known.
    pub mean_true: Option<f64>,
    /// Std of (recovered − true anomaly at the gravimeter): Table II's "Std. Deviation".
    pub std_residual: Option<f64>,
    /// Mean of (recovered − true anomaly): the bias.
    pub mean_residual: Option<f64>,
    /// Std of (recovered − the true anomaly passed through the same filter): the noise
    /// alone, without the filter's smoothing of the anomaly itself.
    pub std_residual_filtered_truth: Option<f64>,
}

/// `Σ f(x_i)` in four interleaved partial sums, added pairwise at the end. A left-to-right
/// sum waits on each addition's latency; four chains keep the adder busy (4× on a window of
/// 19 000 samples). The rounding differs from the left-to-right sum's by a few ulps.
pub fn sum_of(x: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    sum_of_indexed(x, |_, v| f(v))
}

/// [`sum_of`] with each sample's index: `Σ f(i, x_i)`, the same lanes.
pub fn sum_of_indexed(x: &[f64], f: impl Fn(usize, f64) -> f64) -> f64 {
    let mut s = [0.0; 4];
    let mut chunks = x.chunks_exact(4);
    for (c, q) in (&mut chunks).zip((0..).step_by(4)) {
        s[0] += f(q, c[0]);
        s[1] += f(q + 1, c[1]);
        s[2] += f(q + 2, c[2]);
        s[3] += f(q + 3, c[3]);
    }
    let done = x.len() - chunks.remainder().len();
    for (k, &v) in chunks.remainder().iter().enumerate() {
        s[k] += f(done + k, v);
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Arithmetic mean; error on an empty slice.
pub fn mean(x: &[f64]) -> Result<f64, ReduceError> {
    if x.is_empty() {
        return Err(ReduceError::TooShort {
            what: "mean",
            len: 0,
            min: 1,
        });
    }
    Ok(sum_of(x, |v| v) / x.len() as f64)
}

/// Sample standard deviation (divisor n − 1); error with fewer than two samples.
pub fn std_dev(x: &[f64]) -> Result<f64, ReduceError> {
    if x.len() < 2 {
        return Err(ReduceError::TooShort {
            what: "standard deviation",
            len: x.len(),
            min: 2,
        });
    }
    let m = mean(x)?;
    let ss = sum_of(x, |v| (v - m) * (v - m));
    Ok((ss / (x.len() - 1) as f64).sqrt())
}

/// Statistics of `recovered` against optional `truth` and `filtered_truth`, all already
/// restricted to the evaluation window (equal lengths).
pub fn window_stats(
    recovered: &[f64],
    truth: Option<&[f64]>,
    filtered_truth: Option<&[f64]>,
) -> Result<Stats, ReduceError> {
    let diff = |t: &[f64], name: &str| -> Result<Vec<f64>, ReduceError> {
        if t.len() != recovered.len() {
            return Err(ReduceError::LengthMismatch {
                name: name.to_string(),
                len: t.len(),
                expected: recovered.len(),
            });
        }
        Ok(recovered.iter().zip(t).map(|(r, t)| r - t).collect())
    };
    let mean_recovered = mean(recovered)?;
    let (mean_true, std_residual, mean_residual) = match truth {
        Some(t) => {
            let d = diff(t, "true_anomaly")?;
            (Some(mean(t)?), Some(std_dev(&d)?), Some(mean(&d)?))
        }
        None => (None, None, None),
    };
    let std_residual_filtered_truth = match filtered_truth {
        Some(t) => Some(std_dev(&diff(t, "filtered true_anomaly")?)?),
        None => None,
    };
    Ok(Stats {
        samples: recovered.len(),
        mean_recovered,
        mean_true,
        std_residual,
        mean_residual,
        std_residual_filtered_truth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_lane_sum_is_the_sum_of_every_element_once() {
        // Integers: every partial sum exact, so any lost or doubled element shows.
        for n in 0..=13 {
            let x: Vec<f64> = (1..=n).map(|i| i as f64).collect();
            assert_eq!(sum_of(&x, |v| v), (n * (n + 1) / 2) as f64, "n = {n}");
            assert_eq!(
                sum_of(&x, |v| v * v),
                (n * (n + 1) * (2 * n + 1) / 6) as f64
            );
        }
        // A long series: within a few ulps of the exactly rounded sum.
        let x: Vec<f64> = (0..19_001).map(|i| (0.37 * i as f64).sin()).collect();
        // Neumaier's compensated sum as the reference.
        let (mut total, mut comp) = (0.0f64, 0.0f64);
        for &v in &x {
            let t = total + v;
            comp += if total.abs() >= v.abs() {
                (total - t) + v
            } else {
                (v - t) + total
            };
            total = t;
        }
        assert!((sum_of(&x, |v| v) - (total + comp)).abs() < 1e-12);
    }

    #[test]
    fn mean_and_sample_std() {
        let x = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert!((mean(&x).unwrap() - 5.0).abs() < 1e-15);
        // Σ(x−5)² = 32, n−1 = 7
        assert!((std_dev(&x).unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert!(matches!(std_dev(&[1.0]), Err(ReduceError::TooShort { .. })));
        assert!(matches!(mean(&[]), Err(ReduceError::TooShort { .. })));
    }

    #[test]
    fn residual_stats() {
        let truth: Vec<f64> = (0..100).map(|i| -3.0 + 0.01 * i as f64).collect();
        let rec: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(i, t)| t + 0.5 + if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let s = window_stats(&rec, Some(&truth), None).unwrap();
        assert_eq!(s.samples, 100);
        assert!((s.mean_residual.unwrap() - 0.5).abs() < 1e-12);
        assert!((s.std_residual.unwrap() - 0.1 * (100.0f64 / 99.0).sqrt()).abs() < 1e-12);
        assert!((s.mean_recovered - (mean(&truth).unwrap() + 0.5)).abs() < 1e-12);
        assert!(s.std_residual_filtered_truth.is_none());
        assert!(matches!(
            window_stats(&rec, Some(&truth[..50]), None),
            Err(ReduceError::LengthMismatch {
                len: 50,
                expected: 100,
                ..
            })
        ));
    }
}
