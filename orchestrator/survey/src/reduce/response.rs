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

use super::{Butterworth, ReduceError};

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
}

impl Default for ResponseOptions {
    fn default() -> Self {
        Self {
            model: ResponseModel::None,
            band_fractions: [0.25, 1.5],
            min_bins: 24,
            level: 0.95,
            warn_half_width: 0.005,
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
    /// Angular frequency (rad/s) and weight of each bin.
    omega: Vec<f64>,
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
/// same bits with or without it; only a [`super::Reducer`] holds one, for one series.
#[derive(Default)]
pub(crate) struct Shared {
    core: RefCell<HashMap<SpanKey, Rc<Core>>>,
    fir: RefCell<HashMap<(SpanKey, usize), RegressorSpectra>>,
    delay: RefCell<HashMap<(SpanKey, [u64; 2]), f64>>,
    regressors: RefCell<HashMap<usize, Rc<Vec<Vec<f64>>>>>,
}

fn detrend_taper(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let nf = n as f64;
    let tm = (nf - 1.0) / 2.0;
    let mean = x.iter().sum::<f64>() / nf;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let t = i as f64 - tm;
        sxy += t * (v - mean);
        sxx += t * t;
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let t = i as f64 - tm;
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (nf - 1.0)).cos();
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
        self.criterion(|w| Complex64::from_polar(1.0, -w * delay))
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

/// Inputs of [`estimate`] on the evaluation window: `d = g_m − free water`, `v` the VIGA,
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
    let fc = filter.cutoff_hz();
    let band = [opt.band_fractions[0] * fc, opt.band_fractions[1] * fc];
    let fs = 1.0 / seg.dt;
    if !(band[0] > 0.0 && band[1] > band[0] && band[1] < fs / 2.0) {
        return Err(ReduceError::InvalidParameter {
            name: "response.band_fractions",
            value: opt.band_fractions[1],
            reason: "the band must satisfy 0 < low < high < Nyquist",
        });
    }
    let delay_only = |d: f64| ResponseEstimate {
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
    };
    match model {
        ResponseModel::None => return Ok(None),
        ResponseModel::FixedDelay(d) => return Ok(Some(delay_only(d))),
        ResponseModel::CalibratedDelay => return Err(ReduceError::UncalibratedResponse),
        _ => {}
    }
    let len = window.len();
    let duration = len as f64 * seg.dt;
    // the band holds duration·(f_high − f_low) bins of the window's spectrum
    let bins = opt.min_bins.max(MIN_BINS);
    let needed = bins as f64 / (band[1] - band[0]);
    if duration < needed {
        return Err(ReduceError::ResponseTooShort {
            duration,
            needed,
            bins,
        });
    }
    let n_fir = match model {
        ResponseModel::Fir(n) => n,
        _ => 0,
    };
    let bits = [band[0].to_bits(), band[1].to_bits()];
    let cached = shared.regressors.borrow().get(&n_fir).cloned();
    let u_all = match cached {
        Some(u) => u,
        None => {
            let u = Rc::new(fir_regressors(seg.zg, seg.dt, n_fir));
            shared.regressors.borrow_mut().insert(n_fir, u.clone());
            u
        }
    };
    let spectra = |r: std::ops::Range<usize>| -> Result<BandSpectra, ReduceError> {
        let key = (r.start, r.len(), bits);
        let cached = shared.core.borrow().get(&key).cloned();
        let c = match cached {
            Some(c) => c,
            None => {
                let c = core_spectra(&seg.d[r.clone()], &seg.v[r.clone()], seg.dt, band, filter)?;
                let c = Rc::new(c);
                shared.core.borrow_mut().insert(key, c.clone());
                c
            }
        };
        let cached = shared.fir.borrow().get(&(key, n_fir)).cloned();
        let u = match cached {
            Some(u) => u,
            None => {
                let x: Vec<Vec<f64>> = u_all.iter().map(|x| x[r.clone()].to_vec()).collect();
                let u = Rc::new(regressor_spectra(&x, c.bins.clone())?);
                shared.fir.borrow_mut().insert((key, n_fir), u.clone());
                u
            }
        };
        Ok(BandSpectra { key, c, u })
    };
    let whole = spectra(window.clone())?;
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
    let max_delay = 0.25 / band[1];
    let step = seg.dt / 10.0;
    // The delay fit on a segment, shared by `delay` and the start of `lag`.
    let fit_delay = |s: &BandSpectra| -> f64 {
        let key = (s.key, [max_delay.to_bits(), step.to_bits()]);
        if let Some(&d) = shared.delay.borrow().get(&key) {
            return d;
        }
        let d = s.fit_delay(max_delay, step);
        shared.delay.borrow_mut().insert(key, d);
        d
    };
    // One fit on a segment: (delay, time constant, FIR corrections).
    let fit = |s: &BandSpectra| -> (f64, f64, Vec<f64>) {
        match model {
            ResponseModel::Delay => (fit_delay(s), f64::NAN, Vec::new()),
            ResponseModel::Lag => {
                let d0 = fit_delay(s);
                let (t, d) = s.fit_lag(d0);
                (d, t, Vec::new())
            }
            _ => {
                let c = s.fit_fir();
                (fir_delay(&c, n_fir, base_stencil, seg.dt), f64::NAN, c)
            }
        }
    };
    let (d_hat, t_hat, c_hat) = fit(&whole);
    // The interval: the sandwich variance over the band's bins, with Student's t.
    let interval = |value: f64, (variance, dof): (f64, f64)| {
        let se = if variance >= 0.0 {
            variance.sqrt()
        } else {
            f64::INFINITY
        };
        let t = crate::survey::student::t_quantile(0.5 + opt.level / 2.0, dof);
        ParamEstimate {
            value,
            low: value - t * se,
            high: value + t * se,
            std_error: se,
        }
    };
    let (residual, mut jacobian) = whole.residual_and_jacobian(model, d_hat, t_hat, &c_hat);
    // A lag at its bound τ = 0 moves the phase as the delay does (∂r/∂τ = ∂r/∂d there): the
    // band does not separate them, and the delay's interval is the one for τ held at 0 (at
    // the bound: a phase lag ωτ under a microradian across the band).
    let lag_at_bound =
        model == ResponseModel::Lag && t_hat * 2.0 * std::f64::consts::PI * band[1] < 1e-6;
    if lag_at_bound {
        jacobian.remove(0);
    }
    let var = |g: &[f64]| sandwich_variance(&whole.c.weight, &jacobian, &residual, g);
    let delay = match model {
        ResponseModel::Delay => interval(d_hat, var(&[1.0])),
        ResponseModel::Lag if lag_at_bound => interval(d_hat, var(&[1.0])),
        ResponseModel::Lag => interval(d_hat, var(&[0.0, 1.0])),
        _ => {
            // the equivalent delay is linear in the corrections
            let d0 = fir_delay(&vec![0.0; c_hat.len()], n_fir, base_stencil, seg.dt);
            let g: Vec<f64> = (0..c_hat.len())
                .map(|m| {
                    let mut e = vec![0.0; c_hat.len()];
                    e[m] = 1.0;
                    fir_delay(&e, n_fir, base_stencil, seg.dt) - d0
                })
                .collect();
            interval(d_hat, var(&g))
        }
    };
    let mut warnings = Vec::new();
    if model == ResponseModel::Delay && (max_delay - d_hat.abs()) < 2.0 * step {
        return Err(ReduceError::ResponseAtBound {
            value: d_hat,
            bound: max_delay,
        });
    }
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
    let (time_constant, criterion_fitted) = match model {
        ResponseModel::Lag => {
            let t = if lag_at_bound {
                warnings.push(
                    "the lag's time constant sits at its bound 0 (the band sees no lag): it is \
                     not determined, and the delay's interval holds for τ = 0"
                        .to_string(),
                );
                ParamEstimate {
                    value: t_hat,
                    low: 0.0,
                    high: f64::INFINITY,
                    std_error: f64::INFINITY,
                }
            } else {
                // τ ≥ 0: the interval is cut at the model's bound
                let mut t = interval(t_hat, var(&[1.0, 0.0]));
                t.low = t.low.max(0.0);
                t
            };
            (Some(t), whole.lag_criterion(t_hat, d_hat))
        }
        ResponseModel::Delay => (None, whole.delay_criterion(d_hat)),
        _ => (None, whole.fir_criterion(&c_hat)),
    };
    let (fir_taps, fir_first_tap) = if n_fir > 0 {
        let (first, taps) = fir_taps(&c_hat, n_fir, base_stencil);
        (Some(taps), first)
    } else {
        (None, 0)
    };
    Ok(Some(ResponseEstimate {
        model,
        band_hz: band,
        delay: Some(delay),
        time_constant,
        fir_taps,
        fir_first_tap,
        fir_corrections: (n_fir > 0).then_some(c_hat),
        criterion_none: whole.delay_criterion(0.0),
        criterion_fitted,
        warnings,
    }))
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
            filter_frequency_domain(viga, dt, |w| lag_response(w, tau, d), d.abs() + 20.0 * tau)
        }
    }
}

/// `y = IFFT(H · FFT(x − mean)) + H(0)·mean`, zero-padded by at least `pad_s` seconds (and
/// 64 samples) so that nothing wraps around into the series.
pub fn filter_frequency_domain(
    x: &[f64],
    dt: f64,
    h: impl Fn(f64) -> Complex64,
    pad_s: f64,
) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let pad = ((pad_s / dt).ceil() as usize).max(64);
    let len = (n + pad).next_power_of_two();
    let mean = x.iter().sum::<f64>() / n as f64;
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
    for (k, s) in spec.iter_mut().enumerate() {
        let w = 2.0 * std::f64::consts::PI * k as f64 * df;
        *s *= h(w);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::{self, Channels, Cutoff, FreeWater, ReduceOptions, MGAL};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    const DT: f64 = 0.1;
    const N: usize = 20000;

    /// Smooth heave: a sum of sines from 0.004 to 0.3 Hz, (ω, amplitude, phase).
    fn components() -> Vec<(f64, f64, f64)> {
        (0..40)
            .map(|k| {
                let f = 0.004 * 1.115_f64.powi(k);
                let w = 2.0 * std::f64::consts::PI * f;
                // in-band jerk like constant altitude's (≈ 2e-3 m/s³), falling above 0.1 Hz
                let acc = 3e-3 / (1.0 + (f / 0.1).powi(2));
                (w, acc / (w * w), 0.7 * k as f64)
            })
            .collect()
    }

    /// z(t) and the gravimeter's reading of −z̈ through `h(ω)` (steady state, exact).
    fn synthetic(
        h: impl Fn(f64) -> Complex64,
        anomaly_scale: f64,
        seed: u64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let zn = Normal::new(0.0, 0.096e-3).unwrap();
        let gn = Normal::new(0.0, 0.1 * MGAL).unwrap();
        let comps = components();
        let t: Vec<f64> = (0..N).map(|i| i as f64 * DT).collect();
        let mut depth = vec![2000.0; N];
        let mut grav = vec![0.0; N];
        let mut truth = vec![0.0; N];
        for (i, &ti) in t.iter().enumerate() {
            for &(w, a, p) in &comps {
                depth[i] += a * (w * ti + p).sin();
                // −z̈ = a w² sin(wt + p), through h: Im(h · a w² e^{i(wt+p)})
                let r = h(w) * Complex64::from_polar(a * w * w, w * ti + p);
                grav[i] += r.im;
            }
            // a broad anomaly (5 mGal·scale, 400 s wide), far below the band
            let x = (ti - 1000.0) / 400.0;
            truth[i] = -5.0 * MGAL * anomaly_scale * (-x * x).exp();
            grav[i] += truth[i] + gn.sample(&mut rng);
            depth[i] += zn.sample(&mut rng);
        }
        (t, depth, grav, truth)
    }

    /// The same motion faded in from rest: none before 300 s, a raised-cosine ramp to full
    /// amplitude at 500 s (like a line that starts with a descent at constant sink rate),
    /// read by a gravimeter `delay` late (exact: `−z̈(t − δ)` of the faded motion); without
    /// noise ([`with_noise`] adds it).
    fn quiet_start_line(delay: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let comps = components();
        let (t0, ramp) = (300.0, 200.0);
        // fade and its first two derivatives
        let env = |t: f64| -> [f64; 3] {
            let u = (t - t0) / ramp;
            if u <= 0.0 {
                [0.0; 3]
            } else if u >= 1.0 {
                [1.0, 0.0, 0.0]
            } else {
                let k = std::f64::consts::PI / ramp;
                let a = std::f64::consts::PI * u;
                [
                    0.5 * (1.0 - a.cos()),
                    0.5 * k * a.sin(),
                    0.5 * k * k * a.cos(),
                ]
            }
        };
        // z − 2000 and −z̈ at t
        let motion = |t: f64| -> (f64, f64) {
            let (mut s, mut s1, mut s2) = (0.0, 0.0, 0.0);
            for &(w, a, p) in &comps {
                s += a * (w * t + p).sin();
                s1 += a * w * (w * t + p).cos();
                s2 -= a * w * w * (w * t + p).sin();
            }
            let [e, e1, e2] = env(t);
            (e * s, -(e2 * s + 2.0 * e1 * s1 + e * s2))
        };
        let t: Vec<f64> = (0..N).map(|i| i as f64 * DT).collect();
        let (mut depth, mut grav, mut truth) = (vec![0.0; N], vec![0.0; N], vec![0.0; N]);
        for (i, &ti) in t.iter().enumerate() {
            depth[i] = 2000.0 + motion(ti).0;
            let x = (ti - 1000.0) / 400.0;
            truth[i] = -5.0 * MGAL * (-x * x).exp();
            grav[i] = motion(ti - delay).1 + truth[i];
        }
        (t, depth, grav, truth)
    }

    /// A noise-free line with the sensors' noise of [`synthetic`] added (seeded).
    fn with_noise(
        line: &(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>),
        seed: u64,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let zn = Normal::new(0.0, 0.096e-3).unwrap();
        let gn = Normal::new(0.0, 0.1 * MGAL).unwrap();
        let (t, mut depth, mut grav, truth) = line.clone();
        for (z, g) in depth.iter_mut().zip(grav.iter_mut()) {
            *z += zn.sample(&mut rng);
            *g += gn.sample(&mut rng);
        }
        (t, depth, grav, truth)
    }

    fn options(model: ResponseModel) -> ReduceOptions {
        ReduceOptions {
            free_water: FreeWater::OFF,
            cutoff: Cutoff::Frequency(0.1),
            response: ResponseOptions {
                model,
                ..ResponseOptions::default()
            },
            ..ReduceOptions::default()
        }
    }

    fn run(
        h: impl Fn(f64) -> Complex64,
        model: ResponseModel,
        scale: f64,
        seed: u64,
    ) -> reduce::Reduction {
        run_with(h, &options(model), scale, seed)
    }

    fn run_with(
        h: impl Fn(f64) -> Complex64,
        opt: &ReduceOptions,
        scale: f64,
        seed: u64,
    ) -> reduce::Reduction {
        reduce_series(synthetic(h, scale, seed), opt)
    }

    fn reduce_series(
        (t, depth, grav, truth): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>),
        opt: &ReduceOptions,
    ) -> reduce::Reduction {
        let ch = Channels {
            time: &t,
            gravimeter: &grav,
            gravimeter_time: None,
            depth: &depth,
            attitude: None,
            true_anomaly: Some(&truth),
            x: None,
        };
        reduce::reduce(&ch, opt).unwrap()
    }

    #[test]
    fn criterion_minimum_is_at_the_delay_of_a_single_sine() {
        // d = cos(ω(t − δ0)), v = cos(ωt): J(δ) = c·(2 − 2cos ω(δ − δ0)), zero at δ0.
        let (w, d0) = (2.0 * std::f64::consts::PI * 0.05, 0.0371);
        let v: Vec<f64> = (0..N).map(|i| (w * i as f64 * DT).cos()).collect();
        let d: Vec<f64> = (0..N).map(|i| (w * (i as f64 * DT - d0)).cos()).collect();
        let f = Butterworth::lowpass(5, 0.1, 10.0).unwrap();
        let band = [0.025, 0.15];
        let j0 = delay_criterion(&d, &v, DT, band, &f, d0).unwrap();
        let jn = delay_criterion(&d, &v, DT, band, &f, 0.0).unwrap();
        let j1 = delay_criterion(&d, &v, DT, band, &f, d0 + 0.02).unwrap();
        // not exactly 0: the taper is not shifted with the signal (a finite-window effect)
        assert!(j0 < 1e-4 * jn, "J(δ0) = {j0}, J(0) = {jn}");
        // the analytic shape: J(δ)/J(0) = (1 − cos ω(δ − δ0))/(1 − cos ω δ0)
        let expect = (1.0 - (w * 0.02).cos()) / (1.0 - (w * d0).cos());
        assert!(
            (j1 / jn - expect).abs() < 1e-3 * expect,
            "{} vs {expect}",
            j1 / jn
        );
        let s = BandSpectra::without_fir(&d, &v, DT, band, &f).unwrap();
        let found = s.fit_delay(2.0, 0.01);
        assert!((found - d0).abs() < 1e-5, "{found} vs {d0}");
    }

    #[test]
    fn known_delay_is_recovered_within_its_interval() {
        // A 95 % interval misses one run in twenty (the coverage over seeds is checked
        // below); four runs are each held to their 99.9 % interval.
        let mut opt = options(ResponseModel::Delay);
        opt.response.level = 0.999;
        for (seed, delay) in [(1, 0.05), (2, 0.0237), (3, -0.031), (4, 0.2)] {
            let r = run_with(|w| Complex64::from_polar(1.0, -w * delay), &opt, 1.0, seed);
            let est = r.response.as_ref().unwrap();
            let d = est.delay.as_ref().unwrap();
            assert!(d.contains(delay), "δ = {delay}: {}", est.describe());
            assert!((d.value - delay).abs() < 1e-3, "{}", est.describe());
            assert!(d.half_width() < 1e-3, "{}", est.describe());
            assert!(est.warnings.is_empty(), "{:?}", est.warnings);
        }
    }

    /// Over `seeds` noise realisations of the synthetic line faded in from rest, with the
    /// delay 23.7 ms: the estimate's bias and standard deviation, the coverage of the
    /// interval and its mean half width over `1.96·sd`.
    fn delay_interval_coverage(seeds: std::ops::Range<u64>) -> (f64, f64, f64, f64) {
        let delay = 0.0237;
        let opt = options(ResponseModel::Delay);
        let line = quiet_start_line(delay);
        let (mut errors, mut covered, mut half) = (Vec::new(), 0, 0.0);
        for seed in seeds {
            let r = reduce_series(with_noise(&line, seed), &opt);
            let d = r.response.unwrap().delay.unwrap();
            errors.push(d.value - delay);
            covered += usize::from(d.contains(delay));
            half += d.half_width();
        }
        let n = errors.len() as f64;
        let bias = errors.iter().sum::<f64>() / n;
        let sd = (errors.iter().map(|e| (e - bias).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        (bias, sd, covered as f64 / n, half / n / (1.96 * sd))
    }

    /// The interval measures the noise: over 30 noise realisations of the same motion it
    /// holds the true delay about as often as it says, and its width is the estimate's
    /// scatter. A line that starts at rest is excited unevenly: an interval from the spread
    /// of estimates on stretches of it (the quiet stretch gives any delay) fails the second
    /// check by orders of magnitude.
    #[test]
    fn delay_interval_covers_at_its_level_with_the_width_of_the_scatter() {
        let (bias, sd, coverage, width) = delay_interval_coverage(1..31);
        assert!(bias.abs() < 0.5 * sd, "bias {bias} s, sd {sd} s");
        assert!(coverage >= 0.8, "coverage {coverage}");
        assert!(
            (0.7..1.4).contains(&width),
            "half width / 1.96 sd = {width}"
        );
    }

    /// The same over 300 realisations (docs/post-processing.md, "How good the interval is"):
    /// `cargo test --release -p drape-survey delay_interval_coverage_study -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn delay_interval_coverage_study() {
        let (bias, sd, coverage, width) = delay_interval_coverage(200..500);
        eprintln!(
            "300 seeds: bias {:.4} ms, sd {:.4} ms, coverage {:.1} %, mean half width / 1.96 sd {:.3}",
            bias * 1e3,
            sd * 1e3,
            coverage * 100.0,
            width
        );
        assert!((0.9..0.99).contains(&coverage), "coverage {coverage}");
        assert!(
            (0.8..1.25).contains(&width),
            "half width / 1.96 sd = {width}"
        );
    }

    #[test]
    fn compensating_the_delay_removes_the_jerk_error() {
        let h = |w: f64| Complex64::from_polar(1.0, -w * 0.05);
        let raw = run(h, ResponseModel::None, 1.0, 7);
        let comp = run(h, ResponseModel::Delay, 1.0, 7);
        let fixed = run(h, ResponseModel::FixedDelay(0.05), 1.0, 7);
        let (a, b, c) = (
            raw.stats.std_residual.unwrap() / MGAL,
            comp.stats.std_residual.unwrap() / MGAL,
            fixed.stats.std_residual.unwrap() / MGAL,
        );
        assert!(a > 5.0 * b, "raw {a} mGal, compensated {b} mGal");
        assert!((b - c).abs() < 0.05 * c, "estimated {b} vs true delay {c}");
        assert!(comp.viga_raw.is_some());
    }

    #[test]
    fn the_estimate_does_not_depend_on_the_anomaly() {
        let h = |w: f64| Complex64::from_polar(1.0, -w * 0.05);
        let d: Vec<ParamEstimate> = [0.0, 1.0, 10.0]
            .iter()
            .map(|&s| {
                run(h, ResponseModel::Delay, s, 11)
                    .response
                    .unwrap()
                    .delay
                    .unwrap()
            })
            .collect();
        for x in &d[1..] {
            assert!(d[0].contains(x.value), "{:?} vs {:?}", d[0], x);
            assert!(
                (x.value - d[0].value).abs() < 1e-4,
                "{} vs {}",
                x.value,
                d[0].value
            );
        }
    }

    #[test]
    fn known_lag_is_recovered_within_its_interval() {
        let (tau, delay) = (1.0, 0.05);
        let r = run(|w| lag_response(w, tau, delay), ResponseModel::Lag, 1.0, 5);
        let est = r.response.as_ref().unwrap();
        let t = est.time_constant.as_ref().unwrap();
        let d = est.delay.as_ref().unwrap();
        assert!(t.contains(tau), "{}", est.describe());
        assert!((t.value - tau).abs() < 0.05 * tau, "{}", est.describe());
        assert!(d.contains(delay), "{}", est.describe());
        // and a pure delay cannot fit it as well
        let pure = run(
            |w| lag_response(w, tau, delay),
            ResponseModel::Delay,
            1.0,
            5,
        );
        assert!(
            pure.stats.std_residual.unwrap() > 2.0 * r.stats.std_residual.unwrap(),
            "delay {} vs lag {}",
            pure.stats.std_residual.unwrap() / MGAL,
            r.stats.std_residual.unwrap() / MGAL
        );
    }

    #[test]
    fn known_fir_is_recovered_within_its_interval() {
        // An averaging gravimeter on the samples: the 3-point stencil half a sample late,
        // h = [½, −½, −½, ½] at j = −2 … 1 (equivalent delay T/2 = 50 ms).
        let h_true = [0.5, -0.5, -0.5, 0.5];
        let resp = |w: f64| {
            // the gravimeter reads −Σ h_j z(t + jT)/T² of a sine: relative to −z̈ that is
            // Σ h_j e^{iωjT} / (−ω²T²)
            let mut s = Complex64::new(0.0, 0.0);
            for (k, hj) in h_true.iter().enumerate() {
                s += Complex64::from_polar(*hj, w * (k as f64 - 2.0) * DT);
            }
            s / (-(w * DT).powi(2))
        };
        let r = run(resp, ResponseModel::Fir(4), 1.0, 9);
        let est = r.response.as_ref().unwrap();
        let d = est.delay.as_ref().unwrap();
        assert!(d.contains(0.05), "{}", est.describe());
        assert!((d.value - 0.05).abs() < 1e-3, "{}", est.describe());
        let taps = est.fir_taps.as_ref().unwrap();
        assert_eq!(est.fir_first_tap, -2);
        for (a, b) in taps.iter().zip(h_true) {
            assert!((a - b).abs() < 0.02, "{taps:?}");
        }
        // the constraints hold by construction
        let mom = |p: i32| -> f64 {
            taps.iter()
                .enumerate()
                .map(|(k, v)| v * ((k as i64 + est.fir_first_tap) as f64).powi(p))
                .sum()
        };
        assert!(mom(0).abs() < 1e-12 && mom(1).abs() < 1e-12 && (mom(2) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn fractional_delay_in_the_frequency_domain_is_exact_in_band() {
        let w = 2.0 * std::f64::consts::PI * 0.07;
        let x: Vec<f64> = (0..5000).map(|i| (w * i as f64 * DT).sin()).collect();
        let y = filter_frequency_domain(&x, DT, |om| Complex64::from_polar(1.0, -om * 0.0437), 1.0);
        for (i, yi) in y.iter().enumerate().take(4500).skip(500) {
            let e = (w * (i as f64 * DT - 0.0437)).sin();
            assert!((yi - e).abs() < 1e-3, "{i}: {yi} vs {e}");
        }
    }

    #[test]
    fn short_or_quiet_runs_are_an_error_or_a_warning() {
        let (t, depth, grav, _) = synthetic(|_| Complex64::new(1.0, 0.0), 1.0, 3);
        let m = 1500; // 150 s: the window is 50 s after the edges
        let ch = Channels {
            time: &t[..m],
            gravimeter: &grav[..m],
            gravimeter_time: None,
            depth: &depth[..m],
            attitude: None,
            true_anomaly: None,
            x: None,
        };
        assert!(matches!(
            reduce::reduce(&ch, &options(ResponseModel::Delay)),
            Err(ReduceError::ResponseTooShort { .. })
        ));
        // a vehicle at rest: noise only, the delay is not determined
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let zn = Normal::new(0.0, 0.096e-3).unwrap();
        let gn = Normal::new(0.0, 0.1 * MGAL).unwrap();
        let still: Vec<f64> = (0..N).map(|_| 2000.0 + zn.sample(&mut rng)).collect();
        let g: Vec<f64> = (0..N).map(|_| gn.sample(&mut rng)).collect();
        let ch = Channels {
            time: &t,
            gravimeter: &g,
            gravimeter_time: None,
            depth: &still,
            attitude: None,
            true_anomaly: None,
            x: None,
        };
        match reduce::reduce(&ch, &options(ResponseModel::Delay)) {
            Ok(r) => {
                let est = r.response.unwrap();
                assert!(!est.warnings.is_empty(), "{}", est.describe());
                assert!(est.delay.unwrap().half_width() > 0.005);
            }
            Err(e) => assert!(matches!(e, ReduceError::ResponseAtBound { .. }), "{e}"),
        }
    }

    #[test]
    fn response_models_parse_and_print() {
        for s in ["none", "delay", "lag", "fir:7", "delay=0.05"] {
            let m: ResponseModel = s.parse().unwrap();
            assert_eq!(m.label(), s);
        }
        for s in ["fir:2", "fir:x", "lagg", "delay=nan", ""] {
            assert!(s.parse::<ResponseModel>().is_err(), "{s}");
        }
    }
}
