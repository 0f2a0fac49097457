//! The gravimeter's response estimated from the survey data alone (docs/post-processing.md,
//! "Gravimeter response").
//!
//! A real gravimeter does not read the acceleration at its time tag: it lags (a delay, an
//! averaging ADC, a first-order filter). The depth stencil does not, so `g = g_m − VIGA`
//! keeps `z̈(t − δ) − z̈(t) ≈ −δ·z⃛` (eq 8). As in airborne and shipborne gravimetry, the lag
//! is estimated from the data and applied to the kinematic acceleration (the VIGA) before
//! the subtraction, so the gravimeter is compared with equally lagged kinematics.
//!
//! **Criterion.** With `D(f)` the spectrum of `g_m − free water` and `V(f)` that of the
//! VIGA over the evaluation window (linear trend removed, Hann taper), and a response model
//! `H(f; p)`, the recovered signal's spectrum is `D − H·V`. We minimise its power after the
//! reduction's own low-pass, `J(p) = Σ_band |B(f)|⁴ |D − H V|²`, over the band
//! `[fc/4, 1.5 fc]` (`|B|⁴` is the zero-phase filter's power gain, so `J` is the power of
//! the low-passed recovered signal there). The lower edge keeps the anomaly out: a source
//! at distance `h` below the gravimeter has a spectrum falling as `e^{−2π f h/u}`, so at
//! `fc/4` (a 40 m wavelength at the defaults) a source 100 m down is attenuated by 10⁻⁷; the
//! anomaly cannot pull the estimate. No truth channel is read.
//!
//! **Models.** `delay`: `H = e^{−iωδ}` (the gravimeter reads `δ` late, s); `lag`:
//! `H = e^{−iωd}/(1 + iωτ)`; `fir:N`: the gravimeter's kernel on the (gravimeter-)depth
//! samples as an N-tap second-derivative stencil (annihilates constants and ramps, unit
//! second moment), parametrised as the reduction's stencil plus third-difference kernels,
//! fitted by linear least squares (nalgebra SVD). Its equivalent delay is `−Δt·Σ h_j j³/6`.
//!
//! **Interval.** The sandwich (misspecification-robust) variance of the estimate over the
//! band's bins, from the criterion's Gauss–Newton curvature `A` and the residual: each bin's
//! influence on the estimate `ψ_k = w_k Re(conj(∂r_k/∂p) r_k)` (through `A⁻¹`), summed as
//! `Σ κ_l Σ_k ψ_k ψ_{k+l}` over bins up to 2 apart (the Hann taper correlates a white
//! residual's bin with its two neighbours each side, −2/3 and 1/6; Bartlett weights
//! `κ = 1, 2/3, 1/3` keep the sum positive), divided by `1 − H` (`H` the same sum of the bins'
//! shares of the information: what the fit absorbs of its own residual), and the interval is
//! the estimate ± `t_ν·√variance` with `ν = 1/H − p` the information-carrying bins (a line
//! whose motion is a few strong lines has few). The residual holds the noise and whatever
//! the model does not fit, so both widen it; blocks of the window were used before, but
//! their spread measured how differently each stretch of the line is excited (a block
//! without in-band motion gives any delay at all), not the estimate's scatter, and was up
//! to thousands of times wider (docs/post-processing.md, "How good the interval is"). `fir:N`'s equivalent delay is
//! linear in its corrections; a lag at its bound `τ = 0` has the delay's derivative, so
//! `(τ, d)` are not separated there: τ gets `[0, ∞)` and the delay the interval for τ = 0.
//!
//! **Application.** Delay and lag are applied to the VIGA in the frequency domain
//! (realfft, zero-padded so nothing wraps; mean removed and restored): exact for any
//! fractional delay, and the same operator the criterion was evaluated with. The FIR is
//! applied in the time domain.

use std::fmt;
use std::str::FromStr;

use nalgebra::{DMatrix, DVector};
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use super::butter::Butterworth;
use super::error::ReduceError;

/// A planner and the (length, forward?) pairs it holds plans for.
type Plans = (
    RealFftPlanner<f64>,
    std::collections::HashSet<(usize, bool)>,
);

thread_local! {
    /// Each worker thread keeps its FFT plans from run to run: a survey's runs take their
    /// spectra at the same few lengths, and planning (twiddles, Bluestein's inner FFT) was
    /// a quarter of the spectra's time. A plan is a pure function of its length, so a kept
    /// plan gives the same bits as a new one.
    static PLANS: RefCell<Plans> = RefCell::new((RealFftPlanner::new(), Default::default()));
}

/// Lengths (forward and inverse counted apart) a thread keeps plans for before starting over.
const MAX_PLANS: usize = 64;

/// This thread's planner, after counting the plan about to be made (length, forward?).
fn with_planner<R>(plan: (usize, bool), f: impl FnOnce(&mut RealFftPlanner<f64>) -> R) -> R {
    PLANS.with(|cell| {
        let mut guard = cell.borrow_mut();
        let (planner, held) = &mut *guard;
        if held.insert(plan) && held.len() > MAX_PLANS {
            *planner = RealFftPlanner::new();
            held.clear();
            held.insert(plan);
        }
        f(planner)
    })
}

/// The forward real FFT of length `len`, from this thread's kept plans.
fn forward_plan(len: usize) -> Arc<dyn RealToComplex<f64>> {
    with_planner((len, true), |p| p.plan_fft_forward(len))
}

/// The inverse real FFT of length `len`, from this thread's kept plans.
fn inverse_plan(len: usize) -> Arc<dyn ComplexToReal<f64>> {
    with_planner((len, false), |p| p.plan_fft_inverse(len))
}

/// Which response of the gravimeter to estimate and apply to the VIGA.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseModel {
    /// No compensation (the VIGA is compared with the gravimeter as is).
    #[default]
    None,
    /// A pure (fractional) delay, estimated.
    Delay,
    /// A given delay (s, positive = the gravimeter reads late), not estimated.
    FixedDelay(f64),
    /// First-order lag `1/(1 + iωτ)` and a delay, estimated.
    Lag,
    /// An N-tap second-derivative stencil on the depth samples, estimated.
    Fir(usize),
    /// A delay calibrated once on a well-excited line with the same gravimeter and applied as
    /// given (`cal:delay`). Only a survey resolves it (docs/post-processing.md, "Calibrated
    /// delay"); `drape reduce` takes the calibrated value as `delay=SECONDS`.
    CalibratedDelay,
}

impl ResponseModel {
    /// The models estimated from data in the survey. `fir:5`: the band sees only the first
    /// few moments of the kernel, and from 7 taps on the fit is ill-conditioned (taps of
    /// ±300 on a 2000 s line, worse than a delay); 5 taps add the 4th moment to the delay.
    /// `cal:delay`: the same delay for every run of a gravimeter, from its calibration line.
    pub const ESTIMATED: [ResponseModel; 4] = [
        ResponseModel::Delay,
        ResponseModel::Lag,
        ResponseModel::Fir(5),
        ResponseModel::CalibratedDelay,
    ];

    /// Short label (`none`, `delay`, `delay=0.05`, `lag`, `fir:7`, `cal:delay`), the same text
    /// [`FromStr`] reads.
    pub fn label(&self) -> String {
        match self {
            ResponseModel::None => "none".into(),
            ResponseModel::Delay => "delay".into(),
            ResponseModel::FixedDelay(d) => format!("delay={d}"),
            ResponseModel::Lag => "lag".into(),
            ResponseModel::Fir(n) => format!("fir:{n}"),
            ResponseModel::CalibratedDelay => "cal:delay".into(),
        }
    }
}

impl fmt::Display for ResponseModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

impl FromStr for ResponseModel {
    type Err = ReduceError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || ReduceError::InvalidResponseModel {
            text: s.to_string(),
        };
        let t = s.trim();
        match t {
            "none" => Ok(ResponseModel::None),
            "delay" => Ok(ResponseModel::Delay),
            "lag" => Ok(ResponseModel::Lag),
            "cal:delay" => Ok(ResponseModel::CalibratedDelay),
            _ => {
                if let Some(n) = t.strip_prefix("fir:") {
                    let n: usize = n.parse().map_err(|_| bad())?;
                    if !(4..=31).contains(&n) {
                        return Err(bad());
                    }
                    Ok(ResponseModel::Fir(n))
                } else if let Some(d) = t.strip_prefix("delay=") {
                    let d: f64 = d.parse().map_err(|_| bad())?;
                    if !d.is_finite() {
                        return Err(bad());
                    }
                    Ok(ResponseModel::FixedDelay(d))
                } else {
                    Err(bad())
                }
            }
        }
    }
}

/// Options of the response estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ResponseOptions {
    pub model: ResponseModel,
    /// Band edges as fractions of the cutoff (default 0.25, 1.5).
    pub band_fractions: [f64; 2],
    /// Frequency bins the band must hold on the evaluation window (default 24); a shorter
    /// window is [`ReduceError::ResponseTooShort`].
    pub min_bins: usize,
    /// Confidence level of the interval (default 0.95).
    pub level: f64,
    /// Warn when the delay's interval is wider than ± this (s, default 0.005).
    pub warn_half_width: f64,
    /// Trim the evaluation window to the longest even length whose prime factors are 2, 3, 5
    /// and 7 (default true; at most 1 % of the window at survey lengths, taken equally from
    /// both ends), so the spectra are mixed-radix FFTs instead of Bluestein's algorithm for
    /// a large prime factor (18999 = 3²·2111: 16× the instructions). `false`: the whole window.
    pub smooth_window: bool,
}

impl Default for ResponseOptions {
    fn default() -> Self {
        Self {
            model: ResponseModel::None,
            band_fractions: [0.25, 1.5],
            min_bins: 24,
            level: 0.95,
            warn_half_width: 0.005,
            smooth_window: true,
        }
    }
}

/// An estimated scalar with its interval (`value ± t·std_error`, module doc "Interval").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamEstimate {
    pub value: f64,
    pub low: f64,
    pub high: f64,
    /// Standard error (same unit as `value`; 0 for a given value, infinite when the band
    /// does not determine it).
    pub std_error: f64,
}

impl ParamEstimate {
    pub fn half_width(&self) -> f64 {
        0.5 * (self.high - self.low)
    }
    pub fn contains(&self, v: f64) -> bool {
        v >= self.low && v <= self.high
    }
}

/// What the estimate found (units: s; taps dimensionless, on the depth samples / Δt²).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResponseEstimate {
    pub model: ResponseModel,
    /// Criterion band (Hz).
    pub band_hz: [f64; 2],
    /// Delay (s, positive = the gravimeter reads late): the pure delay (`delay`), the delay
    /// beside the lag (`lag`), the FIR's equivalent delay `−Δt·Σ h_j j³/6` (`fir:N`).
    pub delay: Option<ParamEstimate>,
    /// Time constant of the lag (s).
    pub time_constant: Option<ParamEstimate>,
    /// FIR taps `h_j`, `j = fir_first_tap …`: the gravimeter reads `−Σ h_j z_g[i+j]/Δt²`.
    pub fir_taps: Option<Vec<f64>>,
    pub fir_first_tap: i64,
    /// The FIR's third-difference corrections `c_m` (kernel m starts at tap `−⌊N/2⌋ + m`).
    pub fir_corrections: Option<Vec<f64>>,
    /// Criterion before (no compensation) and after (the fitted model), (m/s²)².
    pub criterion_none: f64,
    pub criterion_fitted: f64,
    /// Problems a user must see (a poorly determined estimate).
    pub warnings: Vec<String>,
}

impl ResponseEstimate {
    /// One line for summaries.
    pub fn describe(&self) -> String {
        let ms = |p: &ParamEstimate| {
            format!(
                "{:.2} ms [{:.2}, {:.2}]",
                p.value * 1e3,
                p.low * 1e3,
                p.high * 1e3
            )
        };
        let mut s = format!("response {}", self.model.label());
        if let Some(d) = &self.delay {
            s += &format!(", delay {}", ms(d));
        }
        if let Some(t) = &self.time_constant {
            s += &format!(", time constant {}", ms(t));
        }
        if let Some(h) = &self.fir_taps {
            let taps: Vec<String> = h.iter().map(|v| format!("{v:.4}")).collect();
            s += &format!(
                ", taps from j = {}: [{}]",
                self.fir_first_tap,
                taps.join(", ")
            );
        }
        s += &format!(
            " (band {:.4}–{:.4} Hz; band power {:.3e} → {:.3e} (m/s²)²)",
            self.band_hz[0], self.band_hz[1], self.criterion_none, self.criterion_fitted
        );
        s
    }
}

/// Spectra of the data and the VIGA on one segment, in the band.
struct Core {
    /// Indices of the band's bins in the segment's full spectrum.
    bins: std::ops::Range<usize>,
    /// Angular frequency (rad/s) and weight of each bin, and the bins' spacing (rad/s).
    omega: Vec<f64>,
    d_omega: f64,
    weight: Vec<f64>,
    d: Vec<Complex64>,
    v: Vec<Complex64>,
}

/// Spectra of one segment in the band.
struct BandSpectra {
    key: SpanKey,
    c: Rc<Core>,
    /// Spectra of the FIR regressors (third differences of z_g).
    u: RegressorSpectra,
}

/// A segment and a band: (first sample, samples, band edges' bits).
type SpanKey = (usize, usize, [u64; 2]);
/// Band bins of each FIR regressor's spectrum.
type RegressorSpectra = Rc<Vec<Vec<Complex64>>>;

/// What the response models fitted on one series have in common, kept between their
/// estimates: the spectra of the data and the VIGA on the window, the
/// regressors' spectra per FIR length and the delay fit (the `lag` fit starts from the
/// `delay` one). Each entry is what a fresh estimate would compute, so the results are the
/// same bits with or without it; only a `Reducer` holds one, for one series.
#[derive(Default)]
pub(crate) struct Shared {
    core: RefCell<HashMap<SpanKey, Rc<Core>>>,
    fir: RefCell<HashMap<(SpanKey, usize), RegressorSpectra>>,
    delay: RefCell<HashMap<(SpanKey, [u64; 2]), f64>>,
    regressors: RefCell<HashMap<usize, Rc<Vec<Vec<f64>>>>>,
}

thread_local! {
    /// The last Hann taper made on this thread: the spectra of a window (data, VIGA, FIR
    /// regressors) and of the next run's window of the same length all take the same one.
    static HANN: RefCell<Rc<Vec<f64>>> = RefCell::new(Rc::new(Vec::new()));
}

/// The Hann taper `½ − ½·cos(2πi/(n − 1))` of `n` samples.
fn hann(n: usize) -> Rc<Vec<f64>> {
    HANN.with(|cell| {
        let mut w = cell.borrow_mut();
        if w.len() != n {
            let nf = n as f64;
            *w = Rc::new(
                (0..n)
                    .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (nf - 1.0)).cos())
                    .collect(),
            );
        }
        w.clone()
    })
}

fn detrend_taper(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let taper = hann(n);
    let nf = n as f64;
    let tm = (nf - 1.0) / 2.0;
    let mean = super::stats::sum_of(x, |v| v) / nf;
    // Σ t² = n(n² − 1)/12 exactly for t = i − tm
    let sxy = super::stats::sum_of_indexed(x, |i, v| (i as f64 - tm) * (v - mean));
    let sxx = nf * (nf * nf - 1.0) / 12.0;
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    x.iter()
        .zip(taper.iter())
        .enumerate()
        .map(|(i, (&v, &w))| {
            let t = i as f64 - tm;
            (v - mean - slope * t) * w
        })
        .collect()
}

fn forward(x: &[f64]) -> Result<Vec<Complex64>, ReduceError> {
    let fft = forward_plan(x.len());
    let mut input = x.to_vec();
    let mut out = fft.make_output_vec();
    fft.process(&mut input, &mut out)
        .map_err(|_| ReduceError::FilterDesign)?;
    Ok(out)
}

/// The band's bins of the data's and the VIGA's spectra on one segment.
fn core_spectra(
    d: &[f64],
    v: &[f64],
    dt: f64,
    band: [f64; 2],
    filter: &Butterworth,
) -> Result<Core, ReduceError> {
    let n = d.len();
    let df = 1.0 / (n as f64 * dt);
    let dd = forward(&detrend_taper(d))?;
    let vv = forward(&detrend_taper(v))?;
    let bins = band_bins(dd.len(), df, band);
    let mut c = Core {
        bins: bins.clone(),
        omega: Vec::with_capacity(bins.len()),
        d_omega: 2.0 * std::f64::consts::PI * df,
        weight: Vec::with_capacity(bins.len()),
        d: dd[bins.clone()].to_vec(),
        v: vv[bins.clone()].to_vec(),
    };
    for k in bins {
        let f = k as f64 * df;
        c.omega.push(2.0 * std::f64::consts::PI * f);
        c.weight.push(filter.magnitude(f).powi(4));
    }
    Ok(c)
}

/// The bins `k` of a `len`-bin spectrum with `band[0] ≤ k·df ≤ band[1]`.
fn band_bins(len: usize, df: f64, band: [f64; 2]) -> std::ops::Range<usize> {
    let inside = |k: usize| {
        let f = k as f64 * df;
        f >= band[0] && f <= band[1]
    };
    let start = (0..len).find(|&k| inside(k)).unwrap_or(len);
    let end = (start..len).find(|&k| !inside(k)).unwrap_or(len);
    start..end
}

/// The band's bins of the FIR regressors' spectra on one segment.
fn regressor_spectra(
    u: &[Vec<f64>],
    bins: std::ops::Range<usize>,
) -> Result<Vec<Vec<Complex64>>, ReduceError> {
    u.iter()
        .map(|x| Ok(forward(&detrend_taper(x))?[bins.clone()].to_vec()))
        .collect()
}

impl BandSpectra {
    /// The spectra of a whole segment, without FIR regressors and kept nowhere.
    fn without_fir(
        d: &[f64],
        v: &[f64],
        dt: f64,
        band: [f64; 2],
        filter: &Butterworth,
    ) -> Result<Self, ReduceError> {
        Ok(Self {
            key: (0, d.len(), [band[0].to_bits(), band[1].to_bits()]),
            c: Rc::new(core_spectra(d, v, dt, band, filter)?),
            u: Rc::new(Vec::new()),
        })
    }

    fn criterion(&self, h: impl Fn(f64) -> Complex64) -> f64 {
        let mut j = 0.0;
        for k in 0..self.c.omega.len() {
            let r = self.c.d[k] - h(self.c.omega[k]) * self.c.v[k];
            j += self.c.weight[k] * r.norm_sqr();
        }
        j
    }
    fn delay_criterion(&self, delay: f64) -> f64 {
        let c = &*self.c;
        let mut phasor = Phasor::new(c.d_omega, delay);
        let mut j = 0.0;
        for k in 0..c.omega.len() {
            let r = c.d[k] - phasor.next(c.omega[k]) * c.v[k];
            j += c.weight[k] * r.norm_sqr();
        }
        j
    }
    fn lag_criterion(&self, tau: f64, delay: f64) -> f64 {
        self.criterion(|w| lag_response(w, tau, delay))
    }

    /// The delay minimising the criterion in [−max, max]: a grid of `step`, then golden section.
    fn fit_delay(&self, max: f64, step: f64) -> f64 {
        let n = (max / step).ceil() as i64;
        let mut best = (0.0, f64::INFINITY);
        for i in -n..=n {
            let d = i as f64 * step;
            let j = self.delay_criterion(d);
            if j < best.1 {
                best = (d, j);
            }
        }
        golden(|d| self.delay_criterion(d), best.0 - step, best.0 + step)
    }

    /// (τ, d) of the lag by Levenberg–Marquardt from the better of two starts.
    fn fit_lag(&self, delay0: f64) -> (f64, f64) {
        let mut best = (0.0, delay0, self.lag_criterion(0.0, delay0));
        for start in [(0.0, delay0), (delay0.max(0.0), 0.0)] {
            let (t, d) = self.lm_lag(start);
            let j = self.lag_criterion(t, d);
            if j < best.2 {
                best = (t, d, j);
            }
        }
        (best.0, best.1)
    }

    fn lm_lag(&self, start: (f64, f64)) -> (f64, f64) {
        let (mut tau, mut del) = start;
        let mut j = self.lag_criterion(tau, del);
        let mut lambda = 1e-3;
        for _ in 0..100 {
            // Normal equations of the residual r = D − H V in (τ, d).
            let (mut a, mut g) = ([[0.0; 2]; 2], [0.0; 2]);
            for k in 0..self.c.omega.len() {
                let w = self.c.omega[k];
                let m = lag_response(w, tau, del) * self.c.v[k];
                let r = self.c.d[k] - m;
                let iw = Complex64::new(0.0, w);
                let jd = iw * m;
                let jt = iw / Complex64::new(1.0, w * tau) * m;
                let jac = [jt, jd];
                for p in 0..2 {
                    g[p] += self.c.weight[k] * (jac[p].conj() * r).re;
                    for q in 0..2 {
                        a[p][q] += self.c.weight[k] * (jac[p].conj() * jac[q]).re;
                    }
                }
            }
            let mut improved = false;
            for _ in 0..20 {
                let a00 = a[0][0] * (1.0 + lambda);
                let a11 = a[1][1] * (1.0 + lambda);
                let det = a00 * a11 - a[0][1] * a[1][0];
                if det.abs() < 1e-300 {
                    break;
                }
                let s0 = -(a11 * g[0] - a[0][1] * g[1]) / det;
                let s1 = -(-a[1][0] * g[0] + a00 * g[1]) / det;
                let (nt, nd) = ((tau + s0).max(0.0), del + s1);
                let nj = self.lag_criterion(nt, nd);
                if nj < j {
                    let small = (nt - tau).abs() < 1e-9 && (nd - del).abs() < 1e-9;
                    tau = nt;
                    del = nd;
                    j = nj;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = !small;
                    break;
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        (tau, del)
    }

    /// Corrections `c_m` of the FIR (third-difference kernels) by linear least squares.
    fn fit_fir(&self) -> Vec<f64> {
        let m = self.u.len();
        let nb = self.c.omega.len();
        let mut a = DMatrix::<f64>::zeros(2 * nb, m);
        let mut b = DVector::<f64>::zeros(2 * nb);
        for k in 0..nb {
            let s = self.c.weight[k].sqrt();
            let r = self.c.d[k] - self.c.v[k];
            b[2 * k] = s * r.re;
            b[2 * k + 1] = s * r.im;
            for (c, u) in self.u.iter().enumerate() {
                a[(2 * k, c)] = s * u[k].re;
                a[(2 * k + 1, c)] = s * u[k].im;
            }
        }
        let svd = a.svd(true, true);
        let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
        match svd.solve(&b, smax * 1e-10) {
            Ok(x) => x.iter().cloned().collect(),
            Err(_) => vec![0.0; m],
        }
    }

    /// The residual `r = D − H·V` of a fitted model in each bin and its derivatives
    /// `∂r/∂p` (one vector per parameter: `δ`; `τ, d`; the FIR corrections).
    fn residual_and_jacobian(
        &self,
        model: ResponseModel,
        delay: f64,
        tau: f64,
        c: &[f64],
    ) -> (Vec<Complex64>, Vec<Vec<Complex64>>) {
        let c0 = &self.c;
        let nb = c0.omega.len();
        match model {
            ResponseModel::Delay | ResponseModel::Lag => {
                let lag = model == ResponseModel::Lag;
                let mut r = Vec::with_capacity(nb);
                let mut jac = vec![Vec::with_capacity(nb); if lag { 2 } else { 1 }];
                for k in 0..nb {
                    let w = c0.omega[k];
                    let t = if lag { tau } else { 0.0 };
                    let m = lag_response(w, t, delay) * c0.v[k];
                    r.push(c0.d[k] - m);
                    let iw = Complex64::new(0.0, w);
                    if lag {
                        jac[0].push(iw / Complex64::new(1.0, w * t) * m);
                        jac[1].push(iw * m);
                    } else {
                        jac[0].push(iw * m);
                    }
                }
                (r, jac)
            }
            _ => {
                let r = (0..nb)
                    .map(|k| {
                        let mut r = c0.d[k] - c0.v[k];
                        for (cm, u) in c.iter().zip(self.u.iter()) {
                            r -= *cm * u[k];
                        }
                        r
                    })
                    .collect();
                let jac = self
                    .u
                    .iter()
                    .map(|u| u.iter().map(|x| -x).collect())
                    .collect();
                (r, jac)
            }
        }
    }

    fn fir_criterion(&self, c: &[f64]) -> f64 {
        let mut j = 0.0;
        for k in 0..self.c.omega.len() {
            let mut r = self.c.d[k] - self.c.v[k];
            for (cm, u) in c.iter().zip(self.u.iter()) {
                r -= *cm * u[k];
            }
            j += self.c.weight[k] * r.norm_sqr();
        }
        j
    }
}

/// Fewest frequency bins the band may hold for an estimate with an interval, whatever
/// [`ResponseOptions::min_bins`] says.
const MIN_BINS: usize = 8;

/// Bins either side over which the scores are taken as correlated: a Hann taper correlates
/// each bin of a white residual with its two neighbours on each side (−2/3 and 1/6) and
/// with no other.
const SCORE_LAGS: usize = 2;

/// The sandwich (misspecification-robust) variance of `φ = gᵀp` for parameters `p` fitted by
/// minimising `Σ_k w_k |r_k(p)|²`, from the residual `r` at the optimum and its derivatives
/// `jac[p][k] = ∂r_k/∂p` (module doc, "Interval"): with `A = Σ w Re(conj(∂r/∂p) ∂r/∂q)`
/// (Gauss–Newton) and `y = A⁻¹g`, each bin's influence on `φ̂` is
/// `ψ_k = w_k Re(conj(Σ_p y_p ∂r_k/∂p) r_k)`; the variance is `Σ_{|l|≤L} κ_l Σ_k ψ_k ψ_{k+l}`
/// with Bartlett weights `κ_l = 1 − |l|/(L + 1)` up to `L` = [`SCORE_LAGS`] (never negative),
/// divided by `1 − H` with `H = Σ_{|l|≤L} κ_l Σ_k h_k h_{k+l}` and `h_k` the bin's share of
/// the information on `φ`, for the part of the scores the fit itself absorbs. Returns the
/// variance and its degrees of freedom `1/H − (number of parameters)` (the bins that carry
/// the information, counted with the taper's correlation: a few strong lines in the motion
/// give few), at least 1; an infinite variance when the band does not determine `φ`.
fn sandwich_variance(
    weight: &[f64],
    jac: &[Vec<Complex64>],
    r: &[Complex64],
    g: &[f64],
) -> (f64, f64) {
    const UNDETERMINED: (f64, f64) = (f64::INFINITY, 1.0);
    let (np, nb) = (jac.len(), r.len());
    let mut a = DMatrix::<f64>::zeros(np, np);
    for k in 0..nb {
        for p in 0..np {
            for q in 0..np {
                a[(p, q)] += weight[k] * (jac[p][k].conj() * jac[q][k]).re;
            }
        }
    }
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let determined = smax > 0.0 && svd.singular_values.iter().all(|&s| s > smax * 1e-12);
    if !determined {
        return UNDETERMINED;
    }
    let Ok(y) = svd.solve(&DVector::from_column_slice(g), 0.0) else {
        return UNDETERMINED;
    };
    let information = (y.transpose() * &a * &y)[(0, 0)];
    if information.is_nan() || information <= 0.0 {
        return UNDETERMINED;
    }
    let mut psi = Vec::with_capacity(nb);
    let mut share = Vec::with_capacity(nb);
    for k in 0..nb {
        let mut dk = Complex64::new(0.0, 0.0);
        for p in 0..np {
            dk += y[p] * jac[p][k];
        }
        psi.push(weight[k] * (dk.conj() * r[k]).re);
        share.push(weight[k] * dk.norm_sqr() / information);
    }
    let lagged = |x: &[f64]| -> f64 {
        let mut sum: f64 = x.iter().map(|v| v * v).sum();
        for l in 1..=SCORE_LAGS.min(nb.saturating_sub(1)) {
            let kappa = 1.0 - l as f64 / (SCORE_LAGS + 1) as f64;
            sum += 2.0 * kappa * x.iter().zip(&x[l..]).map(|(u, v)| u * v).sum::<f64>();
        }
        sum
    };
    let h = lagged(&share);
    let v = lagged(&psi) / (1.0 - h);
    if h < 1.0 && v.is_finite() {
        (v, (1.0 / h - np as f64).max(1.0))
    } else {
        UNDETERMINED
    }
}

/// `e^{−iω_kδ}` on equally spaced bins `ω_k`, rotated from bin to bin and re-anchored
/// exactly every [`Phasor::ANCHOR`] bins: one sincos per anchor instead of one per bin, the
/// rotation's rounding drift under 1e-14 between anchors.
struct Phasor {
    bin: usize,
    delay: f64,
    step: Complex64,
    value: Complex64,
}

impl Phasor {
    const ANCHOR: usize = 32;

    /// For bins `d_omega` (rad/s) apart and the delay `delay` (s).
    fn new(d_omega: f64, delay: f64) -> Self {
        Self {
            bin: 0,
            delay,
            step: Complex64::from_polar(1.0, -d_omega * delay),
            value: Complex64::new(1.0, 0.0),
        }
    }

    /// `e^{−iωδ}` at the next bin, whose angular frequency is `omega`.
    fn next(&mut self, omega: f64) -> Complex64 {
        self.value = if self.bin.is_multiple_of(Self::ANCHOR) {
            Complex64::from_polar(1.0, -omega * self.delay)
        } else {
            self.value * self.step
        };
        self.bin += 1;
        self.value
    }
}

fn lag_response(w: f64, tau: f64, delay: f64) -> Complex64 {
    Complex64::from_polar(1.0, -w * delay) / Complex64::new(1.0, w * tau)
}

fn golden(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if (b - a).abs() < 1e-9 {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// The criterion `J(δ)` of a pure delay on a segment (for tests and plots): `d` is
/// `g_m − free water`, `v` the VIGA, both on the same samples.
pub fn delay_criterion(
    d: &[f64],
    v: &[f64],
    dt: f64,
    band_hz: [f64; 2],
    filter: &Butterworth,
    delay: f64,
) -> Result<f64, ReduceError> {
    Ok(BandSpectra::without_fir(d, v, dt, band_hz, filter)?.delay_criterion(delay))
}

/// The FIR layout for `n` taps: first tap index `j0 = −⌊n/2⌋` (an even N is centred half a
/// sample late, like an averaging gravimeter), the base stencil's taps placed on it, and
/// the third-difference kernels spanning the constraint's null space.
pub fn fir_layout(n: usize, base: &[f64]) -> (i64, Vec<f64>, Vec<[f64; 4]>) {
    let j0 = -((n / 2) as i64);
    let hb = (base.len() / 2) as i64;
    // widen to hold the base stencil
    let first = j0.min(-hb);
    let last = (j0 + n as i64 - 1).max(hb);
    let mut h0 = vec![0.0; (last - first + 1) as usize];
    for (k, &b) in base.iter().enumerate() {
        h0[(k as i64 - hb - first) as usize] += b;
    }
    let q = vec![[-1.0, 3.0, -3.0, 1.0]; n.saturating_sub(3)];
    (first, h0, q)
}

/// Inputs of `estimate` on the evaluation window: `d = g_m − free water`, `v` the VIGA,
/// `zg` the gravimeter's depth (for `fir:N`), all on the same samples.
pub struct Segment<'a> {
    pub d: &'a [f64],
    pub v: &'a [f64],
    pub zg: &'a [f64],
    pub dt: f64,
}

/// Third-difference regressors `−Δ³ z_g / Δt²` of the FIR, kernel m starting at tap
/// `j0 + m` (indices clamped at the ends, which lie in the discarded edges).
fn fir_regressors(zg: &[f64], dt: f64, n_taps: usize) -> Vec<Vec<f64>> {
    let j0 = -((n_taps / 2) as i64);
    let len = zg.len() as i64;
    let at = |i: i64| zg[i.clamp(0, len - 1) as usize];
    (0..n_taps.saturating_sub(3))
        .map(|m| {
            let s = j0 + m as i64;
            (0..len)
                .map(|i| {
                    let b = i + s;
                    -(-at(b) + 3.0 * at(b + 1) - 3.0 * at(b + 2) + at(b + 3)) / (dt * dt)
                })
                .collect()
        })
        .collect()
}

/// Estimate the response on the evaluation window. `window` is the range of samples of the
/// full series used for the estimate; `filter` the reduction's low-pass.
pub(crate) fn estimate(
    seg: &Segment<'_>,
    window: std::ops::Range<usize>,
    filter: &Butterworth,
    base_stencil: &[f64],
    opt: &ResponseOptions,
    shared: &Shared,
) -> Result<Option<ResponseEstimate>, ReduceError> {
    let model = opt.model;
    let band = response_band(filter, opt, seg.dt)?;
    match model {
        ResponseModel::None => return Ok(None),
        ResponseModel::FixedDelay(d) => return Ok(Some(given_delay(model, band, d))),
        ResponseModel::CalibratedDelay => return Err(ReduceError::UncalibratedResponse),
        _ => {}
    }
    let window = if opt.smooth_window {
        smooth_window(window)
    } else {
        window
    };
    check_duration(window.len() as f64 * seg.dt, band, opt)?;
    let est = Estimator::new(seg, filter, base_stencil, model, band, shared);
    let whole = est.spectra(window)?;
    let v_power: f64 = whole
        .c
        .v
        .iter()
        .zip(&whole.c.weight)
        .map(|(v, w)| w * v.norm_sqr())
        .sum();
    if v_power.is_nan() || v_power <= 0.0 {
        return Err(ReduceError::ResponseNoMotion);
    }
    let (d_hat, t_hat, c_hat) = est.fit(&whole);
    let iv = est.intervals(&whole, (d_hat, t_hat, &c_hat), opt.level);
    if model == ResponseModel::Delay && (est.max_delay - d_hat.abs()) < 2.0 * est.step {
        return Err(ReduceError::ResponseAtBound {
            value: d_hat,
            bound: est.max_delay,
        });
    }
    let warnings = warnings(&iv, d_hat, opt);
    let criterion_fitted = match model {
        ResponseModel::Lag => whole.lag_criterion(t_hat, d_hat),
        ResponseModel::Delay => whole.delay_criterion(d_hat),
        _ => whole.fir_criterion(&c_hat),
    };
    let n_fir = est.n_fir;
    let (fir_taps, fir_first_tap) = if n_fir > 0 {
        let (first, taps) = fir_taps(&c_hat, n_fir, base_stencil);
        (Some(taps), first)
    } else {
        (None, 0)
    };
    Ok(Some(ResponseEstimate {
        model,
        band_hz: band,
        delay: Some(iv.delay),
        time_constant: iv.time_constant,
        fir_taps,
        fir_first_tap,
        fir_corrections: (n_fir > 0).then_some(c_hat),
        criterion_none: whole.delay_criterion(0.0),
        criterion_fitted,
        warnings,
    }))
}

/// Whether `n`'s prime factors are all 2, 3, 5 or 7.
fn is_7_smooth(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5, 7] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

/// The longest even length ≤ `n` with prime factors 2, 3, 5 and 7 only (`n` itself when
/// there is none, below 2).
pub(crate) fn smooth_len_below(n: usize) -> usize {
    (2..=n)
        .rev()
        .find(|&m| m.is_multiple_of(2) && is_7_smooth(m))
        .unwrap_or(n)
}

/// The shortest length ≥ `n` of the form 2^k, 3·2^k or 5·2^k: a coarse set, so runs of
/// about the same length share one kept plan, and at most 4/3 of `n` (a power of two can be 2×).
pub(crate) fn padded_len(n: usize) -> usize {
    [1, 3, 5]
        .iter()
        .map(|&m| {
            let mut len = m;
            while len < n {
                len *= 2;
            }
            len
        })
        .min()
        .unwrap_or(n)
}

/// `window` trimmed equally at both ends to [`smooth_len_below`] its length.
fn smooth_window(window: std::ops::Range<usize>) -> std::ops::Range<usize> {
    let m = smooth_len_below(window.len());
    let start = window.start + (window.len() - m) / 2;
    start..start + m
}

/// The response band (Hz): `opt.band_fractions` of the low-pass cutoff, inside Nyquist.
fn response_band(
    filter: &Butterworth,
    opt: &ResponseOptions,
    dt: f64,
) -> Result<[f64; 2], ReduceError> {
    let fc = filter.cutoff_hz();
    let band = [opt.band_fractions[0] * fc, opt.band_fractions[1] * fc];
    let fs = 1.0 / dt;
    if !(band[0] > 0.0 && band[1] > band[0] && band[1] < fs / 2.0) {
        return Err(ReduceError::InvalidParameter {
            name: "response.band_fractions",
            value: opt.band_fractions[1],
            reason: "the band must satisfy 0 < low < high < Nyquist",
        });
    }
    Ok(band)
}

/// A given delay `d`, applied as it is (no interval, no criterion).
fn given_delay(model: ResponseModel, band: [f64; 2], d: f64) -> ResponseEstimate {
    ResponseEstimate {
        model,
        band_hz: band,
        delay: Some(ParamEstimate {
            value: d,
            low: d,
            high: d,
            std_error: 0.0,
        }),
        time_constant: None,
        fir_taps: None,
        fir_first_tap: 0,
        fir_corrections: None,
        criterion_none: f64::NAN,
        criterion_fitted: f64::NAN,
        warnings: Vec::new(),
    }
}

/// A window of `duration` seconds is long enough when the band holds
/// `duration·(f_high − f_low)` ≥ the bins an interval needs.
fn check_duration(duration: f64, band: [f64; 2], opt: &ResponseOptions) -> Result<(), ReduceError> {
    let bins = opt.min_bins.max(MIN_BINS);
    let needed = bins as f64 / (band[1] - band[0]);
    if duration < needed {
        return Err(ReduceError::ResponseTooShort {
            duration,
            needed,
            bins,
        });
    }
    Ok(())
}

/// One estimate's inputs, with the caches of [`Shared`] it reads and fills.
struct Estimator<'s, 'a> {
    seg: &'s Segment<'a>,
    filter: &'s Butterworth,
    base_stencil: &'s [f64],
    shared: &'s Shared,
    model: ResponseModel,
    band: [f64; 2],
    /// FIR taps (0 for the other models).
    n_fir: usize,
    /// The FIR regressors on the whole series.
    u_all: Rc<Vec<Vec<f64>>>,
    /// The delay fit's search range ±`max_delay` and grid step (s).
    max_delay: f64,
    step: f64,
}

/// The delay's and the lag's time constant's intervals, and whether the lag sits at τ = 0.
struct Intervals {
    delay: ParamEstimate,
    time_constant: Option<ParamEstimate>,
    lag_at_bound: bool,
}

impl<'s, 'a> Estimator<'s, 'a> {
    fn new(
        seg: &'s Segment<'a>,
        filter: &'s Butterworth,
        base_stencil: &'s [f64],
        model: ResponseModel,
        band: [f64; 2],
        shared: &'s Shared,
    ) -> Self {
        let n_fir = match model {
            ResponseModel::Fir(n) => n,
            _ => 0,
        };
        let cached = shared.regressors.borrow().get(&n_fir).cloned();
        let u_all = match cached {
            Some(u) => u,
            None => {
                let u = Rc::new(fir_regressors(seg.zg, seg.dt, n_fir));
                shared.regressors.borrow_mut().insert(n_fir, u.clone());
                u
            }
        };
        Self {
            seg,
            filter,
            base_stencil,
            shared,
            model,
            band,
            n_fir,
            u_all,
            max_delay: 0.25 / band[1],
            step: seg.dt / 10.0,
        }
    }

    /// The spectra of the samples `r`, from the cache when an estimate made them already.
    fn spectra(&self, r: std::ops::Range<usize>) -> Result<BandSpectra, ReduceError> {
        let (seg, shared, n_fir) = (self.seg, self.shared, self.n_fir);
        let key = (
            r.start,
            r.len(),
            [self.band[0].to_bits(), self.band[1].to_bits()],
        );
        let cached = shared.core.borrow().get(&key).cloned();
        let c = match cached {
            Some(c) => c,
            None => {
                let (d, v) = (&seg.d[r.clone()], &seg.v[r.clone()]);
                let c = Rc::new(core_spectra(d, v, seg.dt, self.band, self.filter)?);
                shared.core.borrow_mut().insert(key, c.clone());
                c
            }
        };
        let cached = shared.fir.borrow().get(&(key, n_fir)).cloned();
        let u = match cached {
            Some(u) => u,
            None => {
                let x: Vec<Vec<f64>> = self.u_all.iter().map(|x| x[r.clone()].to_vec()).collect();
                let u = Rc::new(regressor_spectra(&x, c.bins.clone())?);
                shared.fir.borrow_mut().insert((key, n_fir), u.clone());
                u
            }
        };
        Ok(BandSpectra { key, c, u })
    }

    /// The delay fit on a segment, shared by `delay` and the start of `lag`.
    fn fit_delay(&self, s: &BandSpectra) -> f64 {
        let key = (s.key, [self.max_delay.to_bits(), self.step.to_bits()]);
        if let Some(&d) = self.shared.delay.borrow().get(&key) {
            return d;
        }
        let d = s.fit_delay(self.max_delay, self.step);
        self.shared.delay.borrow_mut().insert(key, d);
        d
    }

    /// One fit on a segment: (delay, time constant, FIR corrections).
    fn fit(&self, s: &BandSpectra) -> (f64, f64, Vec<f64>) {
        match self.model {
            ResponseModel::Delay => (self.fit_delay(s), f64::NAN, Vec::new()),
            ResponseModel::Lag => {
                let d0 = self.fit_delay(s);
                let (t, d) = s.fit_lag(d0);
                (d, t, Vec::new())
            }
            _ => {
                let c = s.fit_fir();
                let d = fir_delay(&c, self.n_fir, self.base_stencil, self.seg.dt);
                (d, f64::NAN, c)
            }
        }
    }

    /// The intervals of the fit `(delay, time constant, FIR corrections)` on `whole`: the
    /// sandwich variance over the band's bins, with Student's t at `level`.
    fn intervals(&self, whole: &BandSpectra, fit: (f64, f64, &[f64]), level: f64) -> Intervals {
        let (model, (d_hat, t_hat, c_hat)) = (self.model, fit);
        let (residual, mut jacobian) = whole.residual_and_jacobian(model, d_hat, t_hat, c_hat);
        // A lag at its bound τ = 0 moves the phase as the delay does (∂r/∂τ = ∂r/∂d there): the
        // band does not separate them, and the delay's interval is the one for τ held at 0 (at
        // the bound: a phase lag ωτ under a microradian across the band).
        let lag_at_bound =
            model == ResponseModel::Lag && t_hat * 2.0 * std::f64::consts::PI * self.band[1] < 1e-6;
        if lag_at_bound {
            jacobian.remove(0);
        }
        let var = |g: &[f64]| sandwich_variance(&whole.c.weight, &jacobian, &residual, g);
        let delay = match model {
            ResponseModel::Delay => interval(d_hat, var(&[1.0]), level),
            ResponseModel::Lag if lag_at_bound => interval(d_hat, var(&[1.0]), level),
            ResponseModel::Lag => interval(d_hat, var(&[0.0, 1.0]), level),
            _ => interval(d_hat, var(&self.fir_delay_gradient(c_hat.len())), level),
        };
        let time_constant = match model {
            ResponseModel::Lag if lag_at_bound => Some(ParamEstimate {
                value: t_hat,
                low: 0.0,
                high: f64::INFINITY,
                std_error: f64::INFINITY,
            }),
            ResponseModel::Lag => {
                // τ ≥ 0: the interval is cut at the model's bound
                let mut t = interval(t_hat, var(&[1.0, 0.0]), level);
                t.low = t.low.max(0.0);
                Some(t)
            }
            _ => None,
        };
        Intervals {
            delay,
            time_constant,
            lag_at_bound,
        }
    }

    /// The FIR's equivalent delay is linear in its `m` corrections: its gradient.
    fn fir_delay_gradient(&self, m: usize) -> Vec<f64> {
        let (n_fir, base, dt) = (self.n_fir, self.base_stencil, self.seg.dt);
        let d0 = fir_delay(&vec![0.0; m], n_fir, base, dt);
        (0..m)
            .map(|k| {
                let mut e = vec![0.0; m];
                e[k] = 1.0;
                fir_delay(&e, n_fir, base, dt) - d0
            })
            .collect()
    }
}

/// `value` ± Student's t at `level` times the standard error, from a variance and its
/// degrees of freedom.
fn interval(value: f64, (variance, dof): (f64, f64), level: f64) -> ParamEstimate {
    let se = if variance >= 0.0 {
        variance.sqrt()
    } else {
        f64::INFINITY
    };
    let t = crate::survey::student::t_quantile(0.5 + level / 2.0, dof);
    ParamEstimate {
        value,
        low: value - t * se,
        high: value + t * se,
        std_error: se,
    }
}

/// The estimate's warnings: a delay interval wider than `opt.warn_half_width`, a lag at τ = 0.
fn warnings(iv: &Intervals, d_hat: f64, opt: &ResponseOptions) -> Vec<String> {
    let mut warnings = Vec::new();
    let delay = &iv.delay;
    if delay.half_width() > opt.warn_half_width {
        warnings.push(format!(
            "the response is poorly determined: delay {:.1} ms, {:.0} % interval [{:.1}, {:.1}] ms \
             (in-band motion too weak for the noise); it is applied, but do not read it as the \
             gravimeter's delay",
            d_hat * 1e3,
            opt.level * 100.0,
            delay.low * 1e3,
            delay.high * 1e3
        ));
    }
    if iv.lag_at_bound {
        warnings.push(
            "the lag's time constant sits at its bound 0 (the band sees no lag): it is \
             not determined, and the delay's interval holds for τ = 0"
                .to_string(),
        );
    }
    warnings
}

/// The FIR's taps from the corrections: base stencil + Σ c_m · third difference at j0 + m.
pub fn fir_taps(c: &[f64], n: usize, base: &[f64]) -> (i64, Vec<f64>) {
    let (first, mut h, q) = fir_layout(n, base);
    let j0 = -((n / 2) as i64);
    for (m, (cm, qm)) in c.iter().zip(&q).enumerate() {
        for (l, ql) in qm.iter().enumerate() {
            let j = j0 + m as i64 + l as i64;
            h[(j - first) as usize] += cm * ql;
        }
    }
    (first, h)
}

/// Equivalent delay of a second-derivative stencil: `−Δt·Σ h_j j³/6` (s).
pub fn fir_delay(c: &[f64], n: usize, base: &[f64], dt: f64) -> f64 {
    let (first, h) = fir_taps(c, n, base);
    let m3: f64 = h
        .iter()
        .enumerate()
        .map(|(k, v)| v * ((first + k as i64) as f64).powi(3))
        .sum();
    -dt * m3 / 6.0
}

/// Apply the estimated response to the VIGA (full interior series): delay and lag in the
/// frequency domain, the FIR by adding its third-difference corrections.
pub fn apply(est: &ResponseEstimate, viga: &[f64], zg: &[f64], dt: f64) -> Vec<f64> {
    match est.model {
        ResponseModel::None => viga.to_vec(),
        ResponseModel::Fir(n) => {
            let c = est
                .fir_corrections
                .clone()
                .unwrap_or_else(|| vec![0.0; n.saturating_sub(3)]);
            let u = fir_regressors(zg, dt, n);
            let mut out = viga.to_vec();
            for (cm, um) in c.iter().zip(&u) {
                for (o, x) in out.iter_mut().zip(um) {
                    *o += cm * x;
                }
            }
            out
        }
        _ => {
            let d = est.delay.as_ref().map_or(0.0, |p| p.value);
            let tau = est.time_constant.as_ref().map_or(0.0, |p| p.value);
            let lag = |w: f64| Complex64::new(1.0, w * tau).inv();
            filter_frequency_domain(viga, dt, d, lag, d.abs() + 20.0 * tau)
        }
    }
}

/// `y = IFFT(H · FFT(x − mean)) + H(0)·mean` with `H(ω) = e^{−iωδ}·h(ω)` (`δ = delay`, s),
/// zero-padded by at least `pad_s` seconds (and 64 samples) so that nothing wraps around
/// into the series.
pub fn filter_frequency_domain(
    x: &[f64],
    dt: f64,
    delay: f64,
    h: impl Fn(f64) -> Complex64,
    pad_s: f64,
) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let pad = ((pad_s / dt).ceil() as usize).max(64);
    // any length ≥ n + pad is exact: the shortest with small prime factors is the cheapest
    let len = padded_len(n + pad);
    let mean = super::stats::sum_of(x, |v| v) / n as f64;
    let (fwd, inv) = (forward_plan(len), inverse_plan(len));
    let mut buf = vec![0.0; len];
    for (b, v) in buf.iter_mut().zip(x) {
        *b = v - mean;
    }
    let mut spec = fwd.make_output_vec();
    if fwd.process(&mut buf, &mut spec).is_err() {
        return x.to_vec();
    }
    let df = 1.0 / (len as f64 * dt);
    let last = spec.len() - 1;
    let mut phasor = Phasor::new(2.0 * std::f64::consts::PI * df, delay);
    for (k, s) in spec.iter_mut().enumerate() {
        let w = 2.0 * std::f64::consts::PI * k as f64 * df;
        *s *= phasor.next(w) * h(w);
        if k == 0 || (len.is_multiple_of(2) && k == last) {
            s.im = 0.0; // the inverse real FFT needs real DC and Nyquist bins
        }
    }
    let mut out = inv.make_output_vec();
    if inv.process(&mut spec, &mut out).is_err() {
        return x.to_vec();
    }
    let g0 = h(0.0).re;
    out.truncate(n);
    out.iter().map(|v| v / len as f64 + g0 * mean).collect()
}

// Kept in their own file: they run the whole reduction, which this module is a step of.
#[cfg(test)]
#[path = "response_tests.rs"]
mod tests;
