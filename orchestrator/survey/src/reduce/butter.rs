//! Zero-phase Butterworth low-pass (the paper's "5th order butterworth filtered to a
//! spatial resolution of 10 m", Fig. 7), designed and applied with sci-rs 0.4
//! (`butter_dyn` → second-order sections, `sosfiltfilt_dyn` with scipy's default odd
//! padding, so results equal `scipy.signal.butter(N, fc, fs=fs, output='sos')` +
//! `scipy.signal.sosfiltfilt`).
//!
//! **Cutoff convention.** The spatial resolution is read as a full wavelength λ, so at
//! along-track speed u the cutoff is `fc = u/λ` (10 m at 1 m/s → 0.1 Hz).
//!
//! **−6 dB.** A Butterworth design is −3 dB (|H|² = ½) at fc; forward-backward filtering
//! squares the magnitude, so the applied filter is −6 dB (|H|² = ¼, amplitude ½) at fc,
//! with zero phase and a 20·N dB/decade × 2 roll-off.
//!
//! **Short signals.** sci-rs asserts (panics) when the signal is not longer than its
//! padding (3 × ntaps = 18 samples for order 5); [`Butterworth::filtfilt`] returns
//! [`ReduceError::TooShort`] instead.
//!
//! **Edges.** Near the ends the padded extrapolation differs from the real signal and
//! the filtered output carries a transient. [`Butterworth::edge_samples`] gives the
//! documented discard: `ceil(k·fs/fc)` samples, k cutoff periods (default 5). The
//! transient starts at the size of the end sample's deviation, and before filtering the
//! stencil's depth noise is ~2400 mGal rms at 10 Hz, so the tail must fall by ~10⁻⁴:
//! beyond 5/fc the forward-backward impulse response is < 10⁻⁴ of its peak (tested), and
//! the filtered noise is back at its stationary level (3/fc leaves it ~9× too large there).

use sci_rs::signal::filter::design::{
    butter_dyn, DigitalFilter, FilterBandType, FilterOutputType, Sos,
};
use sci_rs::signal::filter::sosfilt_zi_dyn;

use super::error::ReduceError;

/// Default filter order (the paper's 5th order).
pub const DEFAULT_ORDER: usize = 5;
/// Default number of cutoff periods discarded at each end of the filtered signal.
pub const DEFAULT_EDGE_PERIODS: f64 = 5.0;

/// `fc = u/λ` (Hz) from along-track speed `u` (m/s) and spatial resolution `λ` (m, a full wavelength).
pub fn cutoff_from_resolution(speed: f64, resolution: f64) -> Result<f64, ReduceError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(ReduceError::InvalidParameter {
            name: "speed",
            value: speed,
            reason: "the along-track speed must be finite and positive",
        });
    }
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(ReduceError::InvalidParameter {
            name: "resolution",
            value: resolution,
            reason: "the spatial resolution must be finite and positive",
        });
    }
    Ok(speed / resolution)
}

/// A designed digital Butterworth low-pass in second-order sections.
#[derive(Clone, Debug)]
pub struct Butterworth {
    order: usize,
    cutoff_hz: f64,
    sample_rate_hz: f64,
    sos: Vec<Sos<f64>>,
    /// sci-rs's steady-state initial conditions for a unit step (`sosfilt_zi`), once.
    zi: Vec<[f64; 2]>,
}

impl Butterworth {
    /// Design an `order`-th order low-pass with −3 dB (single pass) at `cutoff_hz`.
    /// Errors instead of sci-rs's panics: order 0 or > 20, `cutoff_hz` outside (0, fs/2),
    /// non-finite or non-positive sample rate.
    pub fn lowpass(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self, ReduceError> {
        if order == 0 || order > 20 {
            return Err(ReduceError::InvalidParameter {
                name: "order",
                value: order as f64,
                reason: "the Butterworth order must be between 1 and 20",
            });
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(ReduceError::InvalidParameter {
                name: "sample_rate_hz",
                value: sample_rate_hz,
                reason: "the sample rate must be finite and positive",
            });
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz) {
            return Err(ReduceError::CutoffOutOfRange {
                cutoff_hz,
                nyquist_hz: 0.5 * sample_rate_hz,
            });
        }
        let filter = butter_dyn(
            order,
            vec![cutoff_hz],
            Some(FilterBandType::Lowpass),
            Some(false),
            Some(FilterOutputType::Sos),
            Some(sample_rate_hz),
        );
        let DigitalFilter::Sos(sos) = filter else {
            return Err(ReduceError::FilterDesign);
        };
        if sos.sos.is_empty()
            || sos
                .sos
                .iter()
                .any(|s| s.b.iter().chain(&s.a).any(|c| !c.is_finite()))
        {
            return Err(ReduceError::FilterDesign);
        }
        let mut init = sos.sos.clone();
        sosfilt_zi_dyn::<_, _, Sos<f64>>(init.iter_mut());
        Ok(Self {
            order,
            cutoff_hz,
            sample_rate_hz,
            sos: sos.sos,
            zi: init.iter().map(|s| [s.zi0, s.zi1]).collect(),
        })
    }

    /// The paper's filter: 5th order, cutoff `u/λ`.
    pub fn for_resolution(
        speed: f64,
        resolution: f64,
        sample_rate_hz: f64,
    ) -> Result<Self, ReduceError> {
        Self::lowpass(
            DEFAULT_ORDER,
            cutoff_from_resolution(speed, resolution)?,
            sample_rate_hz,
        )
    }

    pub fn order(&self) -> usize {
        self.order
    }
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Sections in scipy's layout `[b0, b1, b2, a0, a1, a2]`.
    pub fn sos(&self) -> Vec<[f64; 6]> {
        self.sos
            .iter()
            .map(|s| [s.b[0], s.b[1], s.b[2], s.a[0], s.a[1], s.a[2]])
            .collect()
    }

    /// Padding length used by `sosfiltfilt` (scipy's default `3·ntaps`, where
    /// `ntaps = 2·sections + 1 − min(#b2 = 0, #a2 = 0)`); the signal must be longer.
    pub fn padlen(&self) -> usize {
        let n = self.sos.len();
        let bzeros = self.sos.iter().filter(|s| s.b[2] == 0.0).count();
        let azeros = self.sos.iter().filter(|s| s.a[2] == 0.0).count();
        3 * (2 * n + 1 - bzeros.min(azeros))
    }

    /// Shortest signal [`Butterworth::filtfilt`] accepts (`padlen + 1`).
    pub fn min_len(&self) -> usize {
        self.padlen() + 1
    }

    /// Zero-phase forward-backward filtering (scipy `sosfiltfilt`, odd padding).
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, ReduceError> {
        if x.len() < self.min_len() {
            return Err(ReduceError::TooShort {
                what: "forward-backward Butterworth (sosfiltfilt padding)",
                len: x.len(),
                min: self.min_len(),
            });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ReduceError::NonFinite {
                column: "filter input".to_string(),
                index,
                value,
            });
        }
        Ok(self.forward_backward(x))
    }

    /// sci-rs's `sosfiltfilt_dyn` on a slice, with its arithmetic in its order (the same bits,
    /// tested), in one buffer: the odd extension, the forward pass from the steady state of
    /// the first sample, the backward pass from that of the last output, the extension cut.
    /// sci-rs builds the extension as an nalgebra matrix and collects every pass into a new
    /// vector; with the sections' count a constant this loop takes 0.77× its instructions
    /// (callgrind, a survey run's filters).
    fn forward_backward(&self, x: &[f64]) -> Vec<f64> {
        let (n, edge) = (x.len(), self.padlen());
        let mut y = Vec::with_capacity(n + 2 * edge);
        y.extend((0..edge).map(|i| 2.0 * x[0] - x[edge - i]));
        y.extend_from_slice(x);
        y.extend((0..edge).map(|i| 2.0 * x[n - 1] - x[n - 2 - i]));
        // The sections' count as a constant, so their states stay in registers.
        match self.sos.len() {
            1 => self.passes::<1>(&mut y),
            2 => self.passes::<2>(&mut y),
            3 => self.passes::<3>(&mut y),
            4 => self.passes::<4>(&mut y),
            5 => self.passes::<5>(&mut y),
            6 => self.passes::<6>(&mut y),
            7 => self.passes::<7>(&mut y),
            8 => self.passes::<8>(&mut y),
            9 => self.passes::<9>(&mut y),
            _ => self.passes::<10>(&mut y), // orders ≤ 20: at most 10 sections
        }
        y.drain(..edge);
        y.truncate(n);
        y
    }

    /// The forward pass from the steady state of the first sample, then the backward pass
    /// from that of the last output, in place, for `N` sections.
    fn passes<const N: usize>(&self, y: &mut [f64]) {
        let mut b = [[0.0; 3]; N];
        let mut a = [[0.0; 2]; N];
        for (k, s) in self.sos.iter().take(N).enumerate() {
            b[k] = s.b;
            a[k] = [s.a[1], s.a[2]];
        }
        let start = |v: f64| {
            let mut z = [[0.0; 2]; N];
            for (zk, zi) in z.iter_mut().zip(&self.zi) {
                *zk = [zi[0] * v, zi[1] * v];
            }
            z
        };
        // direct form II transposed, as sci-rs's `sosfilt`
        let step = |z: &mut [[f64; 2]; N], x: f64| {
            let mut x_curr = x;
            for k in 0..N {
                let x_new = b[k][0] * x_curr + z[k][0];
                z[k][0] = b[k][1] * x_curr - a[k][0] * x_new + z[k][1];
                z[k][1] = b[k][2] * x_curr - a[k][1] * x_new;
                x_curr = x_new;
            }
            x_curr
        };
        let mut z = start(y[0]);
        for v in y.iter_mut() {
            *v = step(&mut z, *v);
        }
        let mut z = start(y[y.len() - 1]);
        for v in y.iter_mut().rev() {
            *v = step(&mut z, *v);
        }
    }

    /// Single-pass magnitude |H(e^{iω})| at frequency `f_hz`; the forward-backward filter's
    /// gain is its square.
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.magnitude_at(2.0 * std::f64::consts::PI * f_hz / self.sample_rate_hz)
    }

    /// Single-pass magnitude at normalised angular frequency `w` (rad/sample).
    pub fn magnitude_at(&self, w: f64) -> f64 {
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let mut mag = 1.0;
        for s in &self.sos {
            let num = (s.b[0] + s.b[1] * c1 + s.b[2] * c2).hypot(s.b[1] * s1 + s.b[2] * s2);
            let den = (s.a[0] + s.a[1] * c1 + s.a[2] * c2).hypot(s.a[1] * s1 + s.a[2] * s2);
            mag *= num / den;
        }
        mag
    }

    /// Samples to discard at each end of a filtered signal: `ceil(periods · fs/fc)`.
    pub fn edge_samples(&self, periods: f64) -> Result<usize, ReduceError> {
        if !(periods.is_finite() && periods >= 0.0) {
            return Err(ReduceError::InvalidParameter {
                name: "edge_periods",
                value: periods,
                reason: "the edge discard must be a finite, non-negative number of cutoff periods",
            });
        }
        // A cutoff from a measured speed (u = 0.9999999999993 m/s) must not turn 500.00000000003
        // samples into 501: values within 1e-9 (relative) of a whole number are that number.
        let x = periods * self.sample_rate_hz / self.cutoff_hz;
        let r = x.round();
        Ok(if (x - r).abs() <= 1e-9 * x.max(1.0) {
            r
        } else {
            x.ceil()
        } as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    struct Reference {
        order: usize,
        fs: f64,
        fc: f64,
        sos: Vec<[f64; 6]>,
        x: Vec<f64>,
        y: Vec<f64>,
    }

    fn read_reference(name: &str) -> Reference {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/reference")
            .join(format!("butter_{name}.csv"));
        let text = std::fs::read_to_string(&path).unwrap();
        let (mut order, mut fs, mut fc) = (0, 0.0, 0.0);
        let mut sos = Vec::new();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for line in text.lines() {
            if let Some(h) = line.strip_prefix("# ") {
                if let Some(v) = h.strip_prefix("order=") {
                    order = v.parse().unwrap();
                } else if let Some(v) = h.strip_prefix("fs=") {
                    fs = v.parse().unwrap();
                } else if let Some(v) = h.strip_prefix("fc=") {
                    fc = v.parse().unwrap();
                } else if let Some(v) = h.strip_prefix("sos=") {
                    let r: Vec<f64> = v.split(',').map(|c| c.parse().unwrap()).collect();
                    sos.push([r[0], r[1], r[2], r[3], r[4], r[5]]);
                }
            } else if line != "x,y" {
                let (a, b) = line.split_once(',').unwrap();
                x.push(a.parse().unwrap());
                y.push(b.parse().unwrap());
            }
        }
        assert!(order > 0 && fs > 0.0 && fc > 0.0 && !sos.is_empty() && !x.is_empty());
        Reference {
            order,
            fs,
            fc,
            sos,
            x,
            y,
        }
    }

    /// The slice filter is sci-rs's `sosfiltfilt_dyn` bit for bit, for every order and for
    /// the shortest signal accepted; changing its arithmetic order fails this test.
    #[test]
    fn filtfilt_is_sci_rs_sosfiltfilt_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        for order in 1..=20 {
            let f = Butterworth::lowpass(order, 0.1 + 0.01 * order as f64, 10.0).unwrap();
            for len in [f.min_len(), f.min_len() + 1, 1000] {
                let x: Vec<f64> = (0..len)
                    .map(|i| (0.01 * i as f64).sin() + rng.random_range(-1.0..1.0))
                    .collect();
                let ours = f.filtfilt(&x).unwrap();
                let theirs = sci_rs::signal::filter::sosfiltfilt_dyn(x.iter(), &f.sos);
                assert_eq!(ours.len(), theirs.len());
                for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                    assert_eq!(
                        a.to_bits(),
                        b.to_bits(),
                        "order {order}, len {len}, sample {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn equals_scipy_reference() {
        for name in ["fs10_fc0.1", "fs10_fc0.5", "fs10_fc0.1_short"] {
            let r = read_reference(name);
            let f = Butterworth::lowpass(r.order, r.fc, r.fs).unwrap();
            let sos = f.sos();
            assert_eq!(sos.len(), r.sos.len(), "{name}: section count");
            for (a, b) in sos.iter().zip(&r.sos) {
                for (u, v) in a.iter().zip(b) {
                    assert!(
                        (u - v).abs() <= 1e-12 * v.abs().max(1e-6),
                        "{name}: sos {a:?} vs {b:?}"
                    );
                }
            }
            let y = f.filtfilt(&r.x).unwrap();
            assert_eq!(y.len(), r.y.len());
            let worst = y
                .iter()
                .zip(&r.y)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "{name}: max deviation from scipy {worst}");
        }
    }

    #[test]
    fn minus_3db_single_pass_minus_6db_forward_backward_at_cutoff() {
        let f = Butterworth::lowpass(5, 0.1, 10.0).unwrap();
        let m = f.magnitude(0.1);
        assert!(
            (m * m - 0.5).abs() < 1e-9,
            "single-pass |H|² at fc = {}",
            m * m
        );
        // forward-backward gain measured on a long sine at fc, away from the edges
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * 0.1 * i as f64 / 10.0).sin())
            .collect();
        let y = f.filtfilt(&x).unwrap();
        let mid = &y[5000..15000];
        let amp = mid.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(
            (amp - 0.5).abs() < 1e-3,
            "forward-backward amplitude at fc {amp}"
        );
        assert!((20.0 * amp.log10() + 6.02).abs() < 0.02);
        // zero phase: the output peaks where the input does
        let peak_in = (5000..5100).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
        let peak_out = (5000..5100).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        assert_eq!(peak_in, peak_out);
    }

    #[test]
    fn magnitude_follows_bilinear_butterworth_closed_form() {
        // |H|² = 1/(1 + (tan(w/2)/tan(wc/2))^(2N)) for the bilinear-transformed design
        for (order, fc, fs) in [(5, 0.1, 10.0), (5, 0.5, 10.0), (3, 1.0, 4.0)] {
            let f = Butterworth::lowpass(order, fc, fs).unwrap();
            let wc = 2.0 * std::f64::consts::PI * fc / fs;
            for k in 1..200 {
                let w = std::f64::consts::PI * k as f64 / 200.0;
                let r = ((w / 2.0).tan() / (wc / 2.0).tan()).powi(2 * order as i32);
                let expect = 1.0 / (1.0 + r);
                let got = f.magnitude_at(w).powi(2);
                assert!(
                    (got - expect).abs() < 1e-9 * expect.max(1e-12) + 1e-15,
                    "{got} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn stop_band_attenuation() {
        let f = Butterworth::lowpass(5, 0.1, 10.0).unwrap();
        // an octave above fc the forward-backward gain is below the analog 1/(1+2^10) ≈ −60 dB
        let g2 = f.magnitude(0.2).powi(2);
        assert!(g2 < 1.0 / 1025.0 && g2 > 0.5 / 1025.0, "{g2}");
        let g10 = f.magnitude(1.0).powi(2);
        assert!(g10 < 1e-10, "a decade above: {g10}");
        // measured on a sine at 3·fc: the output amplitude is at the design's level
        let x: Vec<f64> = (0..20_000)
            .map(|i| (2.0 * std::f64::consts::PI * 0.3 * i as f64 / 10.0).sin())
            .collect();
        let y = f.filtfilt(&x).unwrap();
        let amp = y[5000..15000].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let design = f.magnitude(0.3).powi(2);
        assert!((amp - design).abs() < 0.02 * design, "{amp} vs {design}");
    }

    #[test]
    fn too_short_signal_is_a_typed_error_not_a_panic() {
        let f = Butterworth::lowpass(5, 0.1, 10.0).unwrap();
        assert_eq!(f.padlen(), 18);
        for len in [0, 1, 10, 18] {
            let x = vec![1.0; len];
            assert!(matches!(
                f.filtfilt(&x),
                Err(ReduceError::TooShort { len: l, min: 19, .. }) if l == len
            ));
        }
        assert_eq!(f.filtfilt(&[1.0; 19]).unwrap().len(), 19);
        assert!(matches!(
            f.filtfilt(&[1.0, f64::NAN].repeat(20)),
            Err(ReduceError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn bad_design_parameters_are_typed_errors() {
        assert!(matches!(
            Butterworth::lowpass(5, 5.0, 10.0),
            Err(ReduceError::CutoffOutOfRange { .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(5, 0.0, 10.0),
            Err(ReduceError::CutoffOutOfRange { .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(5, f64::NAN, 10.0),
            Err(ReduceError::CutoffOutOfRange { .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(0, 0.1, 10.0),
            Err(ReduceError::InvalidParameter { name: "order", .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(5, 0.1, -1.0),
            Err(ReduceError::InvalidParameter {
                name: "sample_rate_hz",
                ..
            })
        ));
        assert!(matches!(
            cutoff_from_resolution(0.0, 10.0),
            Err(ReduceError::InvalidParameter { name: "speed", .. })
        ));
        assert!(matches!(
            cutoff_from_resolution(1.0, -10.0),
            Err(ReduceError::InvalidParameter {
                name: "resolution",
                ..
            })
        ));
        assert!((cutoff_from_resolution(1.0, 10.0).unwrap() - 0.1).abs() < 1e-15);
    }

    #[test]
    fn edge_rule_leaves_a_negligible_impulse_tail() {
        let f = Butterworth::for_resolution(1.0, 10.0, 10.0).unwrap();
        let edge = f.edge_samples(DEFAULT_EDGE_PERIODS).unwrap();
        assert_eq!(edge, 500);
        let n = 4001;
        let mut x = vec![0.0; n];
        x[n / 2] = 1.0;
        let y = f.filtfilt(&x).unwrap();
        let peak = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tail =
            |from: usize| y[n / 2 + from..].iter().fold(0.0f64, |a, v| a.max(v.abs())) / peak;
        assert!(tail(edge) < 1e-4, "tail {}", tail(edge));
        // three periods are not enough for differentiated noise (shows the test can fail)
        assert!(tail(f.edge_samples(3.0).unwrap()) > 5e-4);
        assert!(matches!(
            f.edge_samples(-1.0),
            Err(ReduceError::InvalidParameter { .. })
        ));
    }
}
