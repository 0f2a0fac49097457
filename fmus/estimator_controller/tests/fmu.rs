//! The EstimatorController FMU through the FMI 2.0 C API, linked in-process (the same code
//! `cargo xtask fmus` packages): table, defaults, equivalence with the pure model, logging.

use drape_testhost::Fmu;
use estimator_controller::model::{EstimatorController, Measurement, Params};
use estimator_controller::TABLE;

const OK: i32 = 0;
const ERROR: i32 = 3;

fn fmu() -> Fmu {
    Fmu::of_model::<estimator_controller::EstimatorControllerFmu>()
}

fn inputs(k: usize) -> (f64, f64, f64) {
    let t = k as f64 * 0.1;
    (
        1900.0 + 0.3 * (t / 7.0).sin(),
        0.01 * (t / 3.0).cos(),
        1900.5,
    )
}

#[test]
fn table_is_valid_and_names_are_the_public_interface() {
    use drape_export::Causality::{Input, Output, Parameter};
    let vars = [
        ("depth", Input),
        ("dvl_velocity", Input),
        ("z_goal", Input),
        ("tau", Output),
        ("z_est", Output),
        ("v_est", Output),
        ("estimator_enabled", Parameter),
    ];
    drape_testhost::assert_interface(&TABLE, "EstimatorController", &vars);
}

fn run_fmu(f: &Fmu, enabled: bool, n: usize) -> (Vec<[f64; 3]>, String) {
    let i = f.instantiate("ec", None).unwrap();
    assert_eq!(i.set_boolean(f.vr("estimator_enabled"), enabled), OK);
    let (d, v, g) = inputs(0);
    assert_eq!(i.set_real(f.vr("depth"), d), OK);
    assert_eq!(i.set_real(f.vr("dvl_velocity"), v), OK);
    assert_eq!(i.set_real(f.vr("z_goal"), g), OK);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    let outs = [f.vr("tau"), f.vr("z_est"), f.vr("v_est")];
    let mut rec = Vec::new();
    for k in 0..n {
        let (d, v, g) = inputs(k + 1);
        i.set_real(f.vr("depth"), d);
        i.set_real(f.vr("dvl_velocity"), v);
        i.set_real(f.vr("z_goal"), g);
        assert!(i.do_step(k as f64 * 0.1, 0.1) == OK, "{}", i.log_text());
        let (s, o) = i.get_reals(&outs);
        assert_eq!(s, OK);
        rec.push([o[0], o[1], o[2]]);
    }
    (rec, i.log_text())
}

#[test]
fn fmu_equals_the_pure_model() {
    let f = fmu();
    for enabled in [true, false] {
        let (rec, _) = run_fmu(&f, enabled, 500);
        let params = Params {
            estimator_enabled: enabled,
            ..Params::default()
        };
        let (d, v, g) = inputs(0);
        let (mut ec, _) = EstimatorController::new(
            params,
            Measurement {
                depth: d,
                dvl_velocity: v,
            },
            g,
        )
        .unwrap();
        for (k, r) in rec.iter().enumerate() {
            let (d, v, g) = inputs(k + 1);
            let o = ec
                .step(
                    Measurement {
                        depth: d,
                        dvl_velocity: v,
                    },
                    g,
                    0.1,
                )
                .unwrap();
            assert_eq!(*r, [o.tau, o.z_est, o.v_est], "step {k}");
            if !enabled {
                assert_eq!((r[1], r[2]), (d, v));
            }
        }
    }
}

#[test]
fn saturation_is_logged_once_and_counted() {
    let f = fmu();
    let i = f.instantiate("ec", None).unwrap();
    i.set_real(f.vr("depth"), 0.0);
    i.set_real(f.vr("z_goal"), 0.0);
    assert_eq!(i.init(), OK);
    for k in 0..50 {
        // a 100 m step: saturates for many steps
        i.set_real(f.vr("z_goal"), 100.0);
        let s = i.do_step(k as f64 * 0.1, 0.1);
        // Saturation is normal control behaviour: fmi2OK (masters stop on fmi2Warning).
        assert_eq!(s, OK, "step {k}");
    }
    let reports: Vec<_> = i
        .logs()
        .into_iter()
        .filter(|e| e.message.contains("saturated"))
        .collect();
    assert_eq!(reports.len(), 1, "{}", i.log_text());
    assert_eq!(
        (reports[0].status, reports[0].category.as_str()),
        (OK, "logLimits")
    );
    // (the in-process host's resource location is not a file: URI; nothing else warns)
    assert!(
        i.logs()
            .iter()
            .all(|e| e.status == OK || e.message.starts_with("fmi2Instantiate")),
        "{}",
        i.log_text()
    );
    assert_eq!(i.get_integer(f.vr("saturated_commands")), (OK, 50));
    assert_eq!(i.get_real(f.vr("tau")), (OK, Params::default().tau_max));
}

#[test]
fn bad_parameter_is_named_in_the_log() {
    let f = fmu();
    let i = f.instantiate("ec", None).unwrap();
    assert_eq!(i.set_real(f.vr("c1"), -0.04), OK);
    assert!(i.init() >= ERROR);
    assert!(i.log_text().contains("c1"), "{}", i.log_text());
}

#[test]
fn fmu_state_round_trip_reproduces_the_run() {
    let f = fmu();
    let i = f.instantiate("ec", None).unwrap();
    assert_eq!(i.init(), OK);
    let outs = [f.vr("tau"), f.vr("z_est"), f.vr("v_est")];
    let drive = |k0: usize| {
        (k0..k0 + 100)
            .map(|k| {
                let (d, v, g) = inputs(k + 1);
                i.set_real(f.vr("depth"), d);
                i.set_real(f.vr("dvl_velocity"), v);
                i.set_real(f.vr("z_goal"), g);
                assert_eq!(i.do_step(k as f64 * 0.1, 0.1), OK);
                i.get_reals(&outs).1
            })
            .collect::<Vec<_>>()
    };
    drape_testhost::assert_state_round_trip(&i, 100, drive);
}
