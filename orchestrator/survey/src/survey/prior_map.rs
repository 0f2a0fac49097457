//! The prior bathymetric map a survey really has (docs/case-study.md, "Prior map"): the true
//! seafloor smoothed to a ship multibeam footprint plus a seeded depth error. The Planner
//! gets only this map (constant depth's shallowest point, the optimal planner's map); the
//! truth stays in the SensorSuite.

use drape_world::seafloor::Profile;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Default multibeam footprint at 2000 m depth (full width at half maximum of the Gaussian beam), m:
/// the middle of the 35–70 m a ship multibeam resolves there.
pub const FOOTPRINT_FWHM: f64 = 50.0;
/// Default rms of the map's depth error, m ("a few metres"): an offset of this rms plus a correlated
/// error of this rms.
pub const DEPTH_ERROR_RMS: f64 = 1.5;
/// Default correlation length of the correlated depth error, m (a few footprints).
pub const ERROR_CORRELATION: f64 = 200.0;
/// Map grid step, m.
pub const MAP_DX: f64 = 5.0;
/// Stream offset of the map error's seed (independent of the SensorSuite's noise streams).
const SEED_STREAM: u64 = 0x006d_6170_5f65_7272;

/// How good the prior map is: a scenario's `[prior_map]` table, or `drape survey`'s
/// `--map-footprint`, `--map-error-rms`, `--map-error-correlation`. The defaults are the
/// constants above.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PriorMapQuality {
    /// Full width at half maximum of the Gaussian beam footprint, m (> 0).
    pub footprint_fwhm_m: f64,
    /// rms of the offset and of the correlated depth error, each, m (>= 0).
    pub depth_error_rms_m: f64,
    /// Correlation length of the correlated error, m (> 0).
    pub error_correlation_m: f64,
}

impl Default for PriorMapQuality {
    fn default() -> Self {
        PriorMapQuality {
            footprint_fwhm_m: FOOTPRINT_FWHM,
            depth_error_rms_m: DEPTH_ERROR_RMS,
            error_correlation_m: ERROR_CORRELATION,
        }
    }
}

/// A prior-map quality parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("prior_map.{name} = {value}: must be finite and {need}")]
pub struct PriorMapError {
    /// The parameter's name (`footprint_fwhm_m`, `depth_error_rms_m`, `error_correlation_m`).
    pub name: &'static str,
    pub value: f64,
    pub need: &'static str,
}

impl PriorMapQuality {
    /// Whether this is the default quality (then left out of task lines and summaries, so
    /// that they stay as they were before the quality was a parameter).
    pub fn is_default(&self) -> bool {
        *self == PriorMapQuality::default()
    }

    /// Finite, footprint and correlation length > 0, rms >= 0 (0: an exact but smoothed map).
    pub fn validate(&self) -> Result<(), PriorMapError> {
        let check = |name, value: f64, zero_ok: bool| {
            let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
            let need = if zero_ok { ">= 0" } else { "> 0" };
            if ok {
                Ok(())
            } else {
                Err(PriorMapError { name, value, need })
            }
        };
        check("footprint_fwhm_m", self.footprint_fwhm_m, false)?;
        check("depth_error_rms_m", self.depth_error_rms_m, true)?;
        check("error_correlation_m", self.error_correlation_m, false)
    }

    /// One line for a summary's header.
    pub fn describe(&self) -> String {
        format!(
            "footprint {:?} m FWHM, depth error {:?} m rms (offset) + {:?} m rms (correlated over {:?} m)",
            self.footprint_fwhm_m,
            self.depth_error_rms_m,
            self.depth_error_rms_m,
            self.error_correlation_m
        )
    }
}

/// Command-line overrides of the scenario's prior-map quality (`--map-footprint`,
/// `--map-error-rms`, `--map-error-correlation`); None keeps the scenario's value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PriorMapOverrides {
    pub footprint_fwhm_m: Option<f64>,
    pub depth_error_rms_m: Option<f64>,
    pub error_correlation_m: Option<f64>,
}

impl PriorMapOverrides {
    /// `q` with these overrides, validated.
    pub fn apply(&self, q: PriorMapQuality) -> Result<PriorMapQuality, PriorMapError> {
        let out = PriorMapQuality {
            footprint_fwhm_m: self.footprint_fwhm_m.unwrap_or(q.footprint_fwhm_m),
            depth_error_rms_m: self.depth_error_rms_m.unwrap_or(q.depth_error_rms_m),
            error_correlation_m: self.error_correlation_m.unwrap_or(q.error_correlation_m),
        };
        out.validate()?;
        Ok(out)
    }
}

/// (x, depth) rows over `[x0 − margin, x1 + margin]` (clamped to the true profile's range), of
/// quality `q` (validated by the caller: [`PriorMapQuality::validate`]).
pub fn make(
    truth: &Profile,
    x0: f64,
    x1: f64,
    margin: f64,
    seed: u32,
    q: &PriorMapQuality,
) -> Vec<(f64, f64)> {
    let (lo, hi) = truth.range();
    let (a, b) = ((x0 - margin).max(lo), (x1 + margin).min(hi));
    let n = ((b - a) / MAP_DX).floor() as usize + 1;
    let xs: Vec<f64> = (0..n).map(|i| a + i as f64 * MAP_DX).collect();
    let at = |x: f64| truth.depth_at(x.clamp(lo, hi)).unwrap_or(f64::NAN);
    // Gaussian footprint: σ = FWHM / 2.355, integrated at 1 m over ±3σ.
    let sigma = q.footprint_fwhm_m / (8.0 * std::f64::consts::LN_2).sqrt();
    let half = (3.0 * sigma).ceil() as i64;
    let kernel: Vec<(f64, f64)> = (-half..=half)
        .map(|k| (k as f64, (-0.5 * (k as f64 / sigma).powi(2)).exp()))
        .collect();
    let wsum: f64 = kernel.iter().map(|(_, w)| w).sum();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(u64::from(seed) ^ SEED_STREAM);
    let normal = Normal::new(0.0, 1.0).expect("unit normal");
    let rms = q.depth_error_rms_m;
    let offset = rms * normal.sample(&mut rng);
    // Correlated error: AR(1) along the grid with the correlation length, stationary rms.
    let rho = (-MAP_DX / q.error_correlation_m).exp();
    let mut e = rms * normal.sample(&mut rng);
    xs.iter()
        .map(|&x| {
            let smooth = kernel.iter().map(|(dx, w)| w * at(x + dx)).sum::<f64>() / wsum;
            let row = (x, smooth + offset + e);
            e = rho * e + rms * (1.0 - rho * rho).sqrt() * normal.sample(&mut rng);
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

    const Q: PriorMapQuality = PriorMapQuality {
        footprint_fwhm_m: FOOTPRINT_FWHM,
        depth_error_rms_m: DEPTH_ERROR_RMS,
        error_correlation_m: ERROR_CORRELATION,
    };

    /// `make` as it was when the quality was fixed at compile time (the constants inlined).
    fn make_with_constants(
        truth: &Profile,
        x0: f64,
        x1: f64,
        margin: f64,
        seed: u32,
    ) -> Vec<(f64, f64)> {
        let (lo, hi) = truth.range();
        let (a, b) = ((x0 - margin).max(lo), (x1 + margin).min(hi));
        let n = ((b - a) / MAP_DX).floor() as usize + 1;
        let xs: Vec<f64> = (0..n).map(|i| a + i as f64 * MAP_DX).collect();
        let at = |x: f64| truth.depth_at(x.clamp(lo, hi)).unwrap_or(f64::NAN);
        let sigma = FOOTPRINT_FWHM / (8.0 * std::f64::consts::LN_2).sqrt();
        let half = (3.0 * sigma).ceil() as i64;
        let kernel: Vec<(f64, f64)> = (-half..=half)
            .map(|k| (k as f64, (-0.5 * (k as f64 / sigma).powi(2)).exp()))
            .collect();
        let wsum: f64 = kernel.iter().map(|(_, w)| w).sum();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(u64::from(seed) ^ SEED_STREAM);
        let normal = Normal::new(0.0, 1.0).expect("unit normal");
        let offset = DEPTH_ERROR_RMS * normal.sample(&mut rng);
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

    #[test]
    fn the_default_quality_makes_the_old_map_bit_for_bit() {
        assert_eq!(PriorMapQuality::default(), Q);
        assert!(Q.is_default());
        let truth = profile(|x| 2000.0 + 20.0 * (x / 40.0).sin() + 0.01 * x);
        for seed in [1, 2, 3, 77] {
            let new = make(&truth, -1500.0, 1200.0, 300.0, seed, &Q);
            let old = make_with_constants(&truth, -1500.0, 1200.0, 300.0, seed);
            assert_eq!(new.len(), old.len());
            for (a, b) in new.iter().zip(&old) {
                assert_eq!(
                    (a.0.to_bits(), a.1.to_bits()),
                    (b.0.to_bits(), b.1.to_bits())
                );
            }
        }
        // Another quality makes another map; rms 0 leaves the smoothed truth only.
        let worse = PriorMapQuality {
            depth_error_rms_m: 5.0,
            ..Q
        };
        assert_ne!(
            make(&truth, -1000.0, 1000.0, 0.0, 1, &worse),
            make(&truth, -1000.0, 1000.0, 0.0, 1, &Q)
        );
        let exact = PriorMapQuality {
            depth_error_rms_m: 0.0,
            ..Q
        };
        let flat = profile(|_| 2000.0);
        for (_, d) in make(&flat, -1000.0, 1000.0, 0.0, 1, &exact) {
            assert!((d - 2000.0).abs() < 1e-9, "{d}");
        }
    }

    #[test]
    fn validation_names_the_parameter_out_of_range() {
        assert_eq!(Q.validate(), Ok(()));
        let rms0 = PriorMapQuality {
            depth_error_rms_m: 0.0,
            ..Q
        };
        assert_eq!(rms0.validate(), Ok(()));
        let bad = [
            (
                "footprint_fwhm_m",
                PriorMapQuality {
                    footprint_fwhm_m: 0.0,
                    ..Q
                },
            ),
            (
                "footprint_fwhm_m",
                PriorMapQuality {
                    footprint_fwhm_m: f64::NAN,
                    ..Q
                },
            ),
            (
                "depth_error_rms_m",
                PriorMapQuality {
                    depth_error_rms_m: -1.0,
                    ..Q
                },
            ),
            (
                "depth_error_rms_m",
                PriorMapQuality {
                    depth_error_rms_m: f64::INFINITY,
                    ..Q
                },
            ),
            (
                "error_correlation_m",
                PriorMapQuality {
                    error_correlation_m: 0.0,
                    ..Q
                },
            ),
            (
                "error_correlation_m",
                PriorMapQuality {
                    error_correlation_m: -5.0,
                    ..Q
                },
            ),
        ];
        for (name, q) in bad {
            let e = q.validate().unwrap_err();
            assert_eq!(e.name, name);
            assert!(e.to_string().contains(&format!("prior_map.{name}")), "{e}");
        }
        // A scenario table: missing fields take the defaults, unknown ones are refused.
        let t: PriorMapQuality = toml::from_str("depth_error_rms_m = 3.0").unwrap();
        assert_eq!(
            t,
            PriorMapQuality {
                depth_error_rms_m: 3.0,
                ..Q
            }
        );
        assert!(toml::from_str::<PriorMapQuality>("depth_error_rms = 3.0").is_err());
    }

    fn profile(f: impl Fn(f64) -> f64) -> Profile {
        let xs: Vec<f64> = (0..=4000).map(|i| -2000.0 + i as f64).collect();
        let ds = xs.iter().map(|&x| f(x)).collect();
        Profile::new(xs, ds).unwrap()
    }

    #[test]
    fn map_is_seeded_smoothed_and_within_a_few_metres() {
        let truth = profile(|x| 2000.0 + 20.0 * (x / 40.0).sin());
        let a = make(&truth, -1000.0, 1000.0, 500.0, 7, &Q);
        assert_eq!(
            a,
            make(&truth, -1000.0, 1000.0, 500.0, 7, &Q),
            "same seed, same map"
        );
        assert_ne!(a, make(&truth, -1000.0, 1000.0, 500.0, 8, &Q));
        assert!(a.first().unwrap().0 <= -1500.0 && a.last().unwrap().0 >= 1500.0);
        // Flat truth: the map is the truth plus the error (rms of offset + AR(1) ≈ 2.1 m).
        let flat = profile(|_| 2000.0);
        let mut sq = 0.0;
        let mut n = 0.0;
        for seed in 1..=50 {
            for (_, d) in make(&flat, -1000.0, 1000.0, 0.0, seed, &Q) {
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
