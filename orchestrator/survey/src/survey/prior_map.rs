//! The prior bathymetric map a survey really has (docs/case-study.md, "Prior map"): the true
//! seafloor smoothed to a ship multibeam footprint plus a seeded depth error. The Planner
//! gets only this map (constant depth's shallowest point, the optimal planner's map); the
//! truth stays in the SensorSuite.

use drape_world::seafloor::Profile;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Multibeam footprint at 2000 m depth (full width at half maximum of the Gaussian beam), m:
/// the middle of the 35–70 m a ship multibeam resolves there.
pub const FOOTPRINT_FWHM: f64 = 50.0;
/// rms of the map's depth error, m ("a few metres"): an offset of this rms plus a correlated
/// error of this rms.
pub const DEPTH_ERROR_RMS: f64 = 1.5;
/// Correlation length of the correlated depth error, m (a few footprints).
pub const ERROR_CORRELATION: f64 = 200.0;
/// Map grid step, m.
pub const MAP_DX: f64 = 5.0;
/// Stream offset of the map error's seed (independent of the SensorSuite's noise streams).
const SEED_STREAM: u64 = 0x006d_6170_5f65_7272;

/// (x, depth) rows over `[x0 − margin, x1 + margin]` (clamped to the true profile's range).
pub fn make(truth: &Profile, x0: f64, x1: f64, margin: f64, seed: u32) -> Vec<(f64, f64)> {
    let (lo, hi) = truth.range();
    let (a, b) = ((x0 - margin).max(lo), (x1 + margin).min(hi));
    let n = ((b - a) / MAP_DX).floor() as usize + 1;
    let xs: Vec<f64> = (0..n).map(|i| a + i as f64 * MAP_DX).collect();
    let at = |x: f64| truth.depth_at(x.clamp(lo, hi)).unwrap_or(f64::NAN);
    // Gaussian footprint: σ = FWHM / 2.355, integrated at 1 m over ±3σ.
    let sigma = FOOTPRINT_FWHM / (8.0 * std::f64::consts::LN_2).sqrt();
    let half = (3.0 * sigma).ceil() as i64;
    let kernel: Vec<(f64, f64)> = (-half..=half)
        .map(|k| (k as f64, (-0.5 * (k as f64 / sigma).powi(2)).exp()))
        .collect();
    let wsum: f64 = kernel.iter().map(|(_, w)| w).sum();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(u64::from(seed) ^ SEED_STREAM);
    let normal = Normal::new(0.0, 1.0).expect("unit normal");
    let offset = DEPTH_ERROR_RMS * normal.sample(&mut rng);
    // Correlated error: AR(1) along the grid with the correlation length, stationary rms.
    let rho = (-MAP_DX / ERROR_CORRELATION).exp();
    let mut e = DEPTH_ERROR_RMS * normal.sample(&mut rng);
    xs.iter()
        .map(|&x| {
            let smooth = kernel.iter().map(|(dx, w)| w * at(x + dx)).sum::<f64>() / wsum;
            let row = (x, smooth + offset + e);
            e = rho * e + DEPTH_ERROR_RMS * (1.0 - rho * rho).sqrt() * normal.sample(&mut rng);
            row
        })
        .collect()
}

/// The map as CSV text (`x,depth` header).
pub fn to_csv(rows: &[(f64, f64)]) -> String {
    let mut s = String::from("x,depth\n");
    for (x, d) in rows {
        s += &format!("{x:?},{d:?}\n");
    }
    s
}

/// Shallowest depth of the map over [x0, x1].
pub fn shallowest(rows: &[(f64, f64)], x0: f64, x1: f64) -> f64 {
    rows.iter()
        .filter(|(x, _)| *x >= x0 - MAP_DX && *x <= x1 + MAP_DX)
        .map(|(_, d)| *d)
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(f: impl Fn(f64) -> f64) -> Profile {
        let xs: Vec<f64> = (0..=4000).map(|i| -2000.0 + i as f64).collect();
        let ds = xs.iter().map(|&x| f(x)).collect();
        Profile::new(xs, ds).unwrap()
    }

    #[test]
    fn map_is_seeded_smoothed_and_within_a_few_metres() {
        let truth = profile(|x| 2000.0 + 20.0 * (x / 40.0).sin());
        let a = make(&truth, -1000.0, 1000.0, 500.0, 7);
        assert_eq!(
            a,
            make(&truth, -1000.0, 1000.0, 500.0, 7),
            "same seed, same map"
        );
        assert_ne!(a, make(&truth, -1000.0, 1000.0, 500.0, 8));
        assert!(a.first().unwrap().0 <= -1500.0 && a.last().unwrap().0 >= 1500.0);
        // Flat truth: the map is the truth plus the error (rms of offset + AR(1) ≈ 2.1 m).
        let flat = profile(|_| 2000.0);
        let mut sq = 0.0;
        let mut n = 0.0;
        for seed in 1..=50 {
            for (_, d) in make(&flat, -1000.0, 1000.0, 0.0, seed) {
                sq += (d - 2000.0).powi(2);
                n += 1.0;
            }
        }
        let rms = (sq / n).sqrt();
        let expected = DEPTH_ERROR_RMS * 2f64.sqrt();
        assert!(
            (rms / expected - 1.0).abs() < 0.25,
            "rms {rms} vs {expected}"
        );
        // A 251 m wavelength (2π·40 m) keeps exp(−(kσ)²/2) = 0.868 of its 20 m amplitude under
        // the 50 m beam (σ = 21.2 m): its projection on sin(x/40).
        let inner: Vec<_> = a.iter().filter(|(x, _)| x.abs() <= 1000.0).collect();
        let proj = 2.0
            * inner
                .iter()
                .map(|(x, d)| (d - 2000.0) * (x / 40.0).sin())
                .sum::<f64>()
            / inner.len() as f64;
        let sigma = FOOTPRINT_FWHM / (8.0 * std::f64::consts::LN_2).sqrt();
        let gain = (-0.5 * (sigma / 40.0).powi(2)).exp();
        assert!((gain - 0.868).abs() < 1e-3);
        assert!(
            (proj / (20.0 * gain) - 1.0).abs() < 0.05,
            "{proj} vs {}",
            20.0 * gain
        );
        assert!(shallowest(&a, -1000.0, 1000.0) < 2000.0 - 10.0);
        assert!(to_csv(&a).starts_with("x,depth\n"));
    }
}
