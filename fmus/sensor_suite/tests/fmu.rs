//! The SensorSuite FMU through the FMI 2.0 C API, linked in-process (the same code
//! `cargo xtask fmus` packages): table, equivalence with the pure model, parameter errors,
//! scenario files from resources/, FMU state, a start time other than 0.

use drape_export::Values;
use drape_testhost::Fmu;
use sensor_suite::fmu::{sensor_params, world_params};
use sensor_suite::model::{build_world, SensorSuite, StepStart, VehicleSample};
use sensor_suite::TABLE;

const OK: i32 = 0;
const ERROR: i32 = 3;

fn fmu() -> Fmu {
    Fmu::of_model::<sensor_suite::SensorSuiteFmu>()
}

const INPUTS: [&str; 8] = [
    "x",
    "z",
    "z_dot",
    "z_ddot",
    "z_ddot_start",
    "theta",
    "theta_dot",
    "theta_ddot",
];
const OUTPUTS: [&str; 15] = [
    "gravimeter",
    "depth",
    "dvl_velocity",
    "altitude",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
    "true_anomaly",
    "true_seafloor_depth",
    "true_altitude",
    "true_viga",
    "gravimeter_time",
    "gravimeter_viga",
    "gravimeter",
];

/// A smooth dive with a pitch response, sampled at tick k (t = k·0.1 s); accelerations jump
/// at every tick like a held command does.
fn inputs(k: usize) -> [f64; 8] {
    let t = k as f64 * 0.1;
    let a_left = 2e-3 * (0.05 * t).sin() + 1e-4 * ((k % 3) as f64);
    let a_start = 2e-3 * (0.05 * (t - 0.1)).sin() + 1e-4 * (((k + 2) % 3) as f64);
    [
        t,
        1950.0 + 5.0 * (0.02 * t).sin(),
        0.1 * (0.02 * t).cos(),
        a_left,
        a_start,
        -0.1 + 0.01 * (0.3 * t).sin(),
        0.003 * (0.3 * t).cos(),
        -0.0009 * (0.3 * t).sin(),
    ]
}

/// The Vehicle state at the end of step k−1, with the time the FMU computes (time + step).
fn sample(k: usize) -> VehicleSample {
    let v = inputs(k);
    VehicleSample {
        t: if k == 0 {
            0.0
        } else {
            (k - 1) as f64 * 0.1 + 0.1
        },
        x: v[0],
        z: v[1],
        z_dot: v[2],
        z_ddot: v[3],
        theta: v[5],
        theta_dot: v[6],
        theta_ddot: v[7],
    }
}

#[test]
fn table_is_valid_and_names_are_the_public_interface() {
    use drape_export::Causality::{Input, Output, Parameter};
    let parameters = [
        "seed",
        "gravimeter_sampling",
        "gravimeter_delay",
        "lever_x",
        "scenario",
        "sphere_mbsf",
    ];
    let vars: Vec<_> = (INPUTS.iter().map(|n| (*n, Input)))
        .chain(OUTPUTS.iter().map(|n| (*n, Output)))
        .chain(parameters.iter().map(|n| (*n, Parameter)))
        .collect();
    let md = drape_testhost::assert_interface(&TABLE, "SensorSuite", &vars);
    // Display units: mGal for gravity, deg for angles.
    let display = |var: &str| {
        let v = md.model_variables.iter().find(|v| v.name == var);
        v.and_then(|v| md.effective(v).display_unit)
    };
    assert_eq!(display("gravimeter").as_deref(), Some("mGal"));
    assert_eq!(display("pitch").as_deref(), Some("deg"));
}

fn set_inputs(i: &drape_testhost::Instance, f: &Fmu, k: usize) {
    for (n, v) in INPUTS.iter().zip(inputs(k).iter()) {
        assert_eq!(i.set_real(f.vr(n), *v), OK);
    }
}

fn run_fmu(f: &Fmu, n: usize, t0: f64) -> Vec<Vec<f64>> {
    let i = f.instantiate("ss", None).unwrap();
    assert_eq!(i.set_integer(f.vr("seed"), 42), OK);
    set_inputs(&i, f, 0);
    assert_eq!(i.setup(t0), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK, "{}", i.log_text());
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| f.vr(n)).collect();
    let mut rec = vec![i.get_reals(&vrs).1];
    for k in 0..n {
        set_inputs(&i, f, k + 1);
        assert_eq!(i.do_step(t0 + k as f64 * 0.1, 0.1), OK, "{}", i.log_text());
        let (s, o) = i.get_reals(&vrs);
        assert_eq!(s, OK);
        rec.push(o);
    }
    rec
}

#[test]
fn fmu_equals_the_pure_model() {
    let f = fmu();
    let rec = run_fmu(&f, 300, 0.0);
    let mut values = Values::from_table(&TABLE);
    values.set_integer(&sensor_suite::fmu::SEED, 42);
    let sp = sensor_params(&values).unwrap();
    let wp = world_params(&values);
    let world = build_world(&wp, None).unwrap();
    let mut suite = SensorSuite::new(sp, world, wp.seed, sample(0)).unwrap();
    let pick = |o: &sensor_suite::model::Outputs| {
        vec![
            o.gravimeter,
            o.depth,
            o.dvl_velocity,
            o.altitude,
            o.pitch,
            o.pitch_rate,
            o.roll,
            o.roll_rate,
            o.true_anomaly,
            o.true_seafloor_depth,
            o.true_altitude,
            o.true_viga,
            o.gravimeter_time,
            o.gravimeter_viga,
            o.gravimeter,
        ]
    };
    assert_eq!(rec[0], pick(suite.outputs()));
    for k in 0..300 {
        suite
            .step(
                sample(k + 1),
                StepStart {
                    z_ddot: inputs(k + 1)[4],
                    theta_ddot: None,
                },
            )
            .unwrap();
        assert_eq!(rec[k + 1], pick(suite.outputs()), "step {k}");
    }
    // The default world's anomaly is negative (Δρ < 0), smaller than the 3.48 mGal peak
    // this far (1.5 km) from the sphere.
    let a = rec[150][8] / 1e-5;
    assert!(a < 0.0 && a > -3.48, "{a} mGal");
}

#[test]
fn a_start_time_other_than_zero_shifts_the_sample_grid_only() {
    let f = fmu();
    let a = run_fmu(&f, 50, 0.0);
    let b = run_fmu(&f, 50, 1000.0);
    for (ra, rb) in a.iter().zip(&b).skip(1) {
        // Same readings; the time tag moves by the start time.
        for (x, y) in ra[..12].iter().zip(&rb[..12]) {
            // Equal up to the rounding of the larger time values in the interval lengths.
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-5), "{x} vs {y}");
        }
        assert!((rb[12] - ra[12] - 1000.0).abs() < 1e-9);
    }
}

#[test]
fn bad_parameters_are_named_in_the_log() {
    let f = fmu();
    for (name, value) in [
        ("sphere_radius", -1.0),
        ("gravimeter_sigma", -0.1),
        ("seafloor_hurst", 3.0),
        ("sample_rate", 0.0),
    ] {
        let i = f.instantiate("ss", None).unwrap();
        // Values below a declared `min` are refused by the kit when set; the others when
        // the model initializes. Either way the log names the parameter.
        if i.set_real(f.vr(name), value) == OK {
            assert!(i.init() >= ERROR, "{name} accepted");
        }
        assert!(i.log_text().contains(name), "{name}: {}", i.log_text());
    }
    let i = f.instantiate("ss", None).unwrap();
    // An enumeration value outside 1..=5 is refused, either when set or at initialization.
    if i.set_integer(f.vr("gravimeter_sampling"), 9) == OK {
        assert!(i.init() >= ERROR);
    }
    assert!(
        i.log_text().contains("gravimeter_sampling"),
        "{}",
        i.log_text()
    );
}

#[test]
fn scenario_file_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let f = fmu();
    for (text, field) in [
        ("[seafloor]\ntype = \"flat\"\ndepth = 2000.0\nx_min = 0.0\nx_max = 10.0\n[[source]]\ntype = \"sphere\"\nx = 1.0\ndepth = 10.0\ndensity_contrast = 1.0\n", "radius"),
        ("[seafloor]\ntype = \"flat\"\ndepth = 2000.0\nx_min = 0.0\nx_max = 10.0\nwobble = 1\n", "wobble"),
        ("[seafloor]\ntype = \"flat\"\ndepth = nan\nx_min = 0.0\nx_max = 10.0\n", "seafloor.depth"),
    ] {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let i = f.instantiate("ss", None).unwrap();
        assert_eq!(i.set_string(f.vr("scenario"), path.to_str().unwrap()), OK);
        assert!(i.init() >= ERROR);
        let log = i.log_text();
        assert!(log.contains(field) && log.contains("scenario"), "{field}: {log}");
    }
}

#[test]
fn example_scenario_in_resources_runs() {
    // The shipped example (packaged into the FMU's resources/); its CSV is found next to it.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/resources/example_scenario.toml"
    );
    let f = fmu();
    let i = f.instantiate("ss", None).unwrap();
    assert_eq!(i.set_string(f.vr("scenario"), path), OK);
    set_inputs(&i, &f, 0);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    for k in 0..20 {
        set_inputs(&i, &f, k + 1);
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), OK, "{}", i.log_text());
    }
    let (_, sea) = i.get_real(f.vr("true_seafloor_depth"));
    // x = 2 m on the example profile: between (0, 2000) and (500, 1990).
    assert!((sea - (2000.0 - 10.0 * 2.0 / 500.0)).abs() < 1e-9, "{sea}");
}

#[test]
fn leaving_the_seafloor_profile_is_an_error_not_an_extrapolation() {
    let f = fmu();
    let i = f.instantiate("ss", None).unwrap();
    assert_eq!(i.set_real(f.vr("seafloor_x_max"), 1.0), OK);
    assert_eq!(i.set_real(f.vr("sphere_x"), 0.0), OK);
    set_inputs(&i, &f, 0);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    let mut status = OK;
    for k in 0..30 {
        set_inputs(&i, &f, k + 1);
        status = i.do_step(k as f64 * 0.1, 0.1);
        if status != OK {
            break;
        }
    }
    assert!(status >= ERROR);
    assert!(
        i.log_text().contains("outside the seafloor profile"),
        "{}",
        i.log_text()
    );
}

#[test]
fn fmu_state_round_trip_reproduces_the_run() {
    let f = fmu();
    let i = f.instantiate("ss", None).unwrap();
    set_inputs(&i, &f, 0);
    assert_eq!(i.init(), OK);
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| f.vr(n)).collect();
    let drive = |k0: usize| {
        (k0..k0 + 100)
            .map(|k| {
                set_inputs(&i, &f, k + 1);
                assert_eq!(i.do_step(k as f64 * 0.1, 0.1), OK);
                i.get_reals(&vrs).1
            })
            .collect::<Vec<_>>()
    };
    drape_testhost::assert_state_round_trip(&i, 100, drive);
}

#[test]
fn start_values_build_sensor_params_default() {
    // The table's start values are SensorParams::DEFAULT: read back through the same
    // conversion the FMU uses, they give it exactly (depth_sigma = ppb · 1e-9 · range).
    let values = Values::from_table(&TABLE);
    let params = sensor_params(&values).unwrap();
    assert_eq!(params, sensor_suite::model::SensorParams::DEFAULT);
}
