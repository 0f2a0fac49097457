//! Unit tests of the case study's pure parts (the end-to-end run through the FMUs is
//! `orchestrator/tests/survey.rs`).

use super::runner::inband_jerk;
use super::scenario::*;
use super::student::{t_cdf, t_quantile, Interval};

#[test]
fn t_quantiles_match_tables() {
    // Two-sided 95 % critical values from standard t tables.
    for (df, want) in [
        (1.0, 12.7062),
        (2.0, 4.3027),
        (4.0, 2.7764),
        (9.0, 2.2622),
        (29.0, 2.0452),
        (99.0, 1.9842),
    ] {
        let t = t_quantile(0.975, df);
        assert!((t - want).abs() < 1e-4, "df {df}: {t} vs {want}");
        assert!((t_cdf(t, df) - 0.975).abs() < 1e-10);
    }
    assert!(t_quantile(0.5, 3.0).abs() < 1e-9);
    assert!((t_quantile(0.025, 4.0) + 2.7764).abs() < 1e-4);
    assert!(t_quantile(1.0, 3.0).is_nan());
    assert!(t_quantile(0.9, 0.0).is_nan() && t_cdf(1.0, -1.0).is_nan());
}

#[test]
fn interval_covers_the_mean_with_the_t_factor() {
    let x = [1.0, 2.0, 3.0, 4.0, 5.0];
    let iv = Interval::of(&x, 0.95);
    assert_eq!(iv.mean, 3.0);
    let sd = (2.5f64).sqrt();
    assert!((iv.sd - sd).abs() < 1e-12);
    assert!((iv.half_width - 2.7764 * sd / 5f64.sqrt()).abs() < 1e-4);
    assert!(Interval::of(&[1.0], 0.95).half_width.is_nan());
}

#[test]
fn sphere_depth_from_the_paper_numbers() {
    // §VI: R = 500 m, Δρ = 600 kg/m³; 3.48 mGal needs ≈ 776 m, 700 m gives ≈ 4.28 mGal.
    let d = sphere_depth_for_peak(500.0, -600.0, 3.48 * MGAL);
    assert!((d - 776.2).abs() < 0.5, "{d}");
    let p = sphere_peak(500.0, -600.0, 700.0) / MGAL;
    assert!((p - 4.28).abs() < 0.01, "{p}");
    // The scenarios resolve to the point mass's closed form |GM/d²|, M = 4/3 π R³ Δρ: the
    // peak-given case to its depth, the depth-given case to its peak.
    let gm = |c: &ResolvedCase| {
        drape_world::gravity::G * 4.0 / 3.0
            * std::f64::consts::PI
            * c.radius.powi(3)
            * c.density_contrast
    };
    let s = Scenario::builtin("magma_chamber").unwrap();
    let c = s.resolve_case(0).unwrap();
    let d = (gm(&c) / c.peak).sqrt();
    assert!((c.depth_below_seafloor / d - 1.0).abs() < 1e-12, "{d}");
    assert!((c.depth_below_seafloor - 776.2).abs() < 0.05);
    let s7 = Scenario::builtin("magma_chamber_700m").unwrap();
    let c7 = s7.resolve_case(0).unwrap();
    let p7 = gm(&c7) / c7.depth_below_seafloor.powi(2);
    assert!((c7.peak / p7 - 1.0).abs() < 1e-12, "{} vs {p7}", c7.peak);
    assert!((c7.peak / MGAL + 4.28).abs() < 0.01);
}

#[test]
fn cylinder_contrast_gives_the_stated_peak_with_both_signs() {
    let s = Scenario::builtin("mef_cylinder").unwrap();
    let a = s.resolve_case(0).unwrap();
    let b = s.resolve_case(1).unwrap();
    assert!(a.density_contrast < 0.0 && b.density_contrast > 0.0);
    // On axis at 20 m above the top: 2πGΔρ(√(20² + 50²) − 20).
    let g = 2.0
        * std::f64::consts::PI
        * drape_world::gravity::G
        * b.density_contrast
        * ((20f64).hypot(50.0) - 20.0);
    assert!((g / MGAL - 1.0).abs() < 1e-9, "{}", g / MGAL);
    assert!((a.peak / MGAL + 1.0).abs() < 1e-9);
}

/// Each case's world description is written and read back equal, and the world built from it
/// has the case's anomaly: a sphere's peak on the seafloor above it, a cylinder's on its axis
/// at the survey altitude (both at x = 0, on the track).
#[test]
fn generated_world_descriptions_round_trip_and_hold_the_case() {
    use drape_world::description::WorldDescription;
    use drape_world::rng::NoiseStream;
    let dir = tempfile::tempdir().unwrap();
    for name in NAMES {
        let s = Scenario::builtin(name).unwrap();
        for i in 0..s.cases.len() {
            let desc = s.world_description(i, &s.seafloor).unwrap();
            let path = dir.path().join(format!("{name}_{i}.toml"));
            desc.write(&path).unwrap();
            let back = WorldDescription::load(&path).unwrap();
            assert_eq!(back, desc, "{name} case {i}");
            let world = back
                .resolve(&path, None, &mut NoiseStream::new(5, "seafloor"), 0.0)
                .unwrap()
                .into_world(0.0, None, None);
            let c = s.resolve_case(i).unwrap();
            let floor = world.seafloor_depth(0.0).unwrap();
            let z = match c.shape {
                Shape::Sphere => floor,
                Shape::Cylinder => floor - s.survey.altitude,
            };
            let g = world.field([0.0, 0.0, z]).anomaly;
            assert!(
                ((g - c.peak) / c.peak).abs() < 1e-6,
                "{name} case {i}: {} vs {} mGal",
                g / MGAL,
                c.peak / MGAL
            );
        }
    }
}

#[test]
fn scenario_validation_names_the_problem() {
    let s = Scenario::builtin("magma_chamber").unwrap();
    let mut bad = s.clone();
    bad.survey.altitude_min_safe = 30.0;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("altitude_min_safe"));
    let mut bad = s.clone();
    bad.cases[0].mbsf = Some(700.0); // both peak and mbsf
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("exactly one"));
    let mut bad = s;
    bad.track.length = -1.0;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("track.length"));
    assert!(Scenario::builtin("nope").is_err());
    assert!(Scenario::from_toml("name = 1", "x").is_err());
}

#[test]
fn inband_jerk_of_a_cubic_and_of_a_sine() {
    // z = A sin(ωt) well inside the pass band: rms jerk = A ω³/√2 (filter gain ≈ 1).
    let dt = 0.1;
    let (a, w) = (2.0, 2.0 * std::f64::consts::PI * 0.01);
    let z: Vec<f64> = (0..20000).map(|i| a * (w * i as f64 * dt).sin()).collect();
    let j = inband_jerk(&z, dt, 0.1, 2000, 18000).unwrap();
    let want = a * w.powi(3) / 2f64.sqrt();
    assert!((j / want - 1.0).abs() < 1e-3, "{j} vs {want}");
    // Far above the cutoff it is removed.
    let w2 = 2.0 * std::f64::consts::PI * 0.5;
    let z2: Vec<f64> = (0..20000).map(|i| a * (w2 * i as f64 * dt).sin()).collect();
    let j2 = inband_jerk(&z2, dt, 0.1, 2000, 18000).unwrap();
    assert!(j2 < 1e-6 * a * w2.powi(3), "{j2}");
}

#[test]
fn gravimeter_tags_ahead_of_the_rows_are_detected() {
    // One alignment rule, in `reduce`, used by the survey runner too.
    use crate::reduce::gravimeter_shift;
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
    let ahead: Vec<f64> = t.iter().map(|v| v + 0.1).collect();
    let behind: Vec<f64> = t.iter().map(|v| v - 0.1).collect();
    assert_eq!(gravimeter_shift(&t, &ahead, 0.1, 1e-6).unwrap(), -1);
    assert_eq!(gravimeter_shift(&t, &behind, 0.1, 1e-6).unwrap(), 1);
    assert_eq!(gravimeter_shift(&t, &t, 0.1, 1e-6).unwrap(), 0);
    let mut bad = ahead.clone();
    bad[10] += 0.1;
    assert!(gravimeter_shift(&t, &bad, 0.1, 1e-6).is_err());
}

#[test]
fn planners_start_as_their_scenario_declares() {
    for name in NAMES {
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(
            s.start_depth("constant_depth"),
            StartDepth::HeldDepth,
            "{name}"
        );
        for p in ["constant_altitude", "smoothed", "optimal", "not_a_mode"] {
            assert_eq!(s.start_depth(p), StartDepth::Altitude, "{name} {p}");
        }
    }
    // A misspelt start is refused, not read as the default.
    let text = BUILTIN[0]
        .1
        .replace("start = \"held_depth\"", "start = \"held\"");
    assert!(Scenario::from_toml(&text, "test.toml").is_err());
}

#[test]
fn a_scenario_prior_map_table_sets_the_quality_and_is_checked() {
    use super::error::SurveyError;
    use super::prior_map::PriorMapQuality;
    // The shipped scenarios have no table: the default quality, left out of their JSON.
    for name in NAMES {
        let s = Scenario::builtin(name).unwrap();
        assert!(s.prior_map.is_default(), "{name}");
        assert!(!serde_json::to_string(&s).unwrap().contains("prior_map"));
    }
    let text = format!(
        "{}\n[prior_map]\ndepth_error_rms_m = 5.0\nerror_correlation_m = 400.0\n",
        BUILTIN[0].1
    );
    let s = Scenario::from_toml(&text, "test.toml").unwrap();
    assert_eq!(
        s.prior_map,
        PriorMapQuality {
            depth_error_rms_m: 5.0,
            error_correlation_m: 400.0,
            ..PriorMapQuality::default()
        }
    );
    let bad = format!("{}\n[prior_map]\nfootprint_fwhm_m = -50.0\n", BUILTIN[0].1);
    match Scenario::from_toml(&bad, "test.toml") {
        Err(SurveyError::PriorMap(e)) => assert_eq!(e.name, "footprint_fwhm_m"),
        other => panic!("expected a prior-map error, got {other:?}"),
    }
    let typo = format!("{}\n[prior_map]\nfootprint = 50.0\n", BUILTIN[0].1);
    assert!(Scenario::from_toml(&typo, "test.toml").is_err());
}
