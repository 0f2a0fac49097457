//! Tests of the response estimate, through the whole reduction (synthetic lines with a
//! known response).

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
    let y = filter_frequency_domain(&x, DT, 0.0437, |_| Complex64::new(1.0, 0.0), 1.0);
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

/// The trimmed window's length is the longest even 7-smooth one (checked against a brute
/// search), the padded FFT length the shortest 2^k, 3·2^k or 5·2^k above.
#[test]
fn fft_lengths_are_the_smooth_ones() {
    let smooth = |mut m: usize| {
        for p in [2, 3, 5, 7] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        m == 1
    };
    for n in (2..3000).chain([18_999, 20_000, 37_997]) {
        let m = smooth_len_below(n);
        assert!(m <= n && m.is_multiple_of(2) && smooth(m), "{n} -> {m}");
        assert!(
            ((m + 1)..=n).all(|k| k % 2 == 1 || !smooth(k)),
            "{n} -> {m}"
        );
        let p = padded_len(n);
        assert!(p >= n && p * 3 <= n * 4 + 4, "{n} -> {p}");
        let mut q = p;
        while q.is_multiple_of(2) {
            q /= 2;
        }
        assert!([1, 3, 5].contains(&q), "{n} -> {p}");
    }
    assert_eq!(smooth_len_below(18_999), 18_900);
    assert_eq!(smooth_window(100..19_099), 149..19_049);
}

/// The rotated phasor stays within 1e-14 of `e^{−iωδ}` on every bin of a long band.
#[test]
fn phasor_rotation_matches_from_polar() {
    let (dw, delay) = (2.0 * std::f64::consts::PI / 1890.0, 0.0503);
    let mut ph = Phasor::new(dw, delay);
    for k in 47..3000 {
        let w = k as f64 * dw;
        let exact = Complex64::from_polar(1.0, -w * delay);
        let got = ph.next(w);
        assert!((got - exact).norm() < 1e-14, "bin {k}: {got} vs {exact}");
    }
}
