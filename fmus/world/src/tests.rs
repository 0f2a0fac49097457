//! Tests of the assembled world against closed forms (the default world of the SensorSuite's
//! parameters, the normal gradient, the case-study sphere).

use super::gravity::{self, MGAL};
use super::seafloor::VonKarman;
use super::*;

#[test]
fn default_normal_gradient_is_free_air_minus_water() {
    let g = free_water_gradient(FREE_AIR_GRADIENT, SEAWATER_DENSITY);
    assert!(((g - NORMAL_GRADIENT) / g).abs() < 1e-5, "{g}");
    assert!((g / MGAL - 0.2225).abs() < 1e-4);
}

#[test]
fn default_sphere_depth_gives_paper_peak() {
    let d = depth_for_peak(500.0, -600.0, 3.48 * MGAL);
    assert!((d - SPHERE_MBSF).abs() < 1e-3, "{d}");
    // The other reading of §VI: 700 m below the seafloor gives about 4.28 mGal.
    let s = gravity::Sphere {
        centre: [0.0, 0.0, 700.0],
        radius: 500.0,
        density_contrast: 600.0,
    };
    assert!((s.gz([0.0, 0.0, 0.0]) / MGAL - 4.28).abs() < 5e-3);
}

fn default_world_params() -> WorldParams {
    WorldParams {
        seafloor: SeafloorChoice::Synthetic(VonKarman {
            mean_depth: 2000.0,
            rms_height: 0.0,
            length: 1000.0,
            hurst: 0.8,
            slope: 0.0,
            x_min: -1000.0,
            x_max: 4000.0,
            dx: 1.0,
        }),
        sphere: Some(SphereParams {
            x: 1500.0,
            y: 0.0,
            radius: 500.0,
            density_contrast: -600.0,
            mbsf: SPHERE_MBSF,
        }),
        scenario: None,
        track_y: 0.0,
        normal: None,
        relief_density: None,
        seed: 1,
        seafloor_seed: None,
    }
}

#[test]
fn default_world_peak_on_the_seafloor_is_minus_3_48_mgal() {
    let w = build_world(&default_world_params(), None).unwrap();
    let g = w.field([1500.0, 0.0, 2000.0]).anomaly / MGAL;
    assert!((g + 3.48).abs() < 1e-4, "{g}");
    // The world errors outside its seafloor.
    assert!(w.seafloor_depth(4000.5).is_err());
}

#[test]
fn world_parameters_are_validated_by_name() {
    let mut p = default_world_params();
    if let Some(s) = &mut p.sphere {
        s.radius = -1.0;
    }
    assert!(build_world(&p, None)
        .unwrap_err()
        .to_string()
        .contains("sphere_radius"));
    let mut p = default_world_params();
    if let SeafloorChoice::Synthetic(vk) = &mut p.seafloor {
        vk.hurst = 0.0;
    }
    assert!(build_world(&p, None)
        .unwrap_err()
        .to_string()
        .contains("seafloor_hurst"));
    let mut p = default_world_params();
    p.scenario = Some("does-not-exist.toml".into());
    assert!(build_world(&p, None)
        .unwrap_err()
        .to_string()
        .contains("does-not-exist.toml"));
}

#[test]
fn seafloor_seed_varies_with_seed_unless_pinned() {
    let mut p = default_world_params();
    if let SeafloorChoice::Synthetic(vk) = &mut p.seafloor {
        vk.rms_height = 50.0;
    }
    let a = build_world(&p, None).unwrap();
    p.seed = 2;
    let b = build_world(&p, None).unwrap();
    assert_ne!(a.seafloor, b.seafloor);
    p.seafloor_seed = Some(1);
    let c = build_world(&p, None).unwrap();
    assert_eq!(a.seafloor, c.seafloor);
}

#[test]
fn relief_gravity_is_off_by_default_and_adds_when_on() {
    let mut p = default_world_params();
    if let SeafloorChoice::Synthetic(vk) = &mut p.seafloor {
        vk.rms_height = 50.0;
    }
    p.sphere = None;
    let off = build_world(&p, None).unwrap();
    assert_eq!(off.field([1000.0, 0.0, 1900.0]).anomaly, 0.0);
    p.relief_density = Some(RELIEF_DENSITY);
    let on = build_world(&p, None).unwrap();
    assert!(on.field([1000.0, 0.0, 1800.0]).anomaly > 0.0);
}
