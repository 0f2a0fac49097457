//! Seeds: a different `sensors.seed` changes the sensor noise and nothing else (the world,
//! the track, the truth channels stay identical); the same seed reproduces a run exactly.

mod common;

use drape::{RunConfig, System};

fn run(seed: &str) -> drape::Recording {
    let system = System::load(&common::auv_system(), &common::load_options()).unwrap();
    let cfg = RunConfig::default()
        .set("sensors.seed", seed)
        .set("sensors.seafloor_seed", "7")
        .stop_time(200.0);
    system.run_in_memory(&cfg).unwrap()
}

#[test]
fn another_seed_changes_the_noise_and_nothing_else() {
    let a = run("1");
    let b = run("2");
    let col = |r: &drape::Recording, n: &str| r.column(n).unwrap().to_vec();
    // the world and the track do not depend on the noise seed
    for n in ["vehicle.x", "sensors.true_seafloor_depth"] {
        assert_eq!(col(&a, n), col(&b, n), "{n}");
    }
    // what the instruments report does
    for n in [
        "sensors.gravimeter",
        "sensors.depth",
        "sensors.dvl_velocity",
        "sensors.altitude",
        "sensors.pitch",
    ] {
        assert_ne!(col(&a, n), col(&b, n), "{n}");
    }
    // and the measurement error is noise of the documented size around the truth:
    // depth error has the Paroscientific sigma (0.096 mm) under both seeds
    for r in [&a, &b] {
        let err: Vec<f64> = col(r, "sensors.depth")
            .iter()
            .zip(col(r, "vehicle.z"))
            .skip(1)
            .map(|(m, z)| m - z)
            .collect();
        let n = err.len() as f64;
        let mean = err.iter().sum::<f64>() / n;
        let sd = (err.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!((sd / 9.6e-5 - 1.0).abs() < 0.05, "depth noise sd {sd}");
    }
}

#[test]
fn the_same_seed_reproduces_the_run_bit_for_bit() {
    let a = run("5");
    let b = run("5");
    assert_eq!(a.values, b.values);
}
