//! The Planner FMU through the FMI 2.0 C API, linked in-process (the same code
//! `cargo xtask fmus` packages): table, enumeration, equivalence with the pure model, logging.

use drape_testhost::Fmu;
use planner::model::{Mode, Params, Planner};
use planner::TABLE;

const OK: i32 = 0;
const ERROR: i32 = 3;

fn fmu() -> Fmu {
    Fmu::of_model::<planner::PlannerFmu>()
}

fn seafloor(t: f64) -> f64 {
    2000.0 + 6.0 * (t / 90.0).sin()
}

#[test]
fn table_is_valid_and_names_are_the_public_interface() {
    use drape_export::Causality::{Input, Output, Parameter};
    let vars = [
        ("depth", Input),
        ("altitude", Input),
        ("z_goal", Output),
        ("v_goal", Output),
        ("mode", Parameter),
    ];
    let md = drape_testhost::assert_interface(&TABLE, "Planner", &vars);
    let mode = md.model_variables.iter().find(|v| v.name == "mode");
    let items: Vec<&str> = mode
        .map_or(&[][..], |v| md.items(v))
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    assert_eq!(
        items,
        ["constant_depth", "constant_altitude", "smoothed", "optimal"]
    );
}

/// Without `mode` set (an SSP tool that cannot set Enumerations) the FMU runs the safe
/// planner, constant_depth: the prior-map rule, the same as the model in that mode.
#[test]
fn default_mode_is_constant_depth() {
    let md = drape_export::xml::model_description(&TABLE);
    let line = md.lines().find(|l| l.contains("name=\"mode\"")).unwrap();
    let start = md[md.find(line).unwrap()..]
        .split("start=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .unwrap();
    let start: i32 = start.parse().unwrap();
    assert_eq!(
        <Mode as drape_export::FmiEnum>::TYPE.name_of(start),
        Some("constant_depth")
    );
    assert_eq!(
        start,
        <Mode as drape_export::FmiEnum>::index(Params::DEFAULT.mode)
    );

    let f = fmu();
    let i = f.instantiate("planner", None).unwrap();
    let (z0, alt0) = (1975.0, seafloor(0.0) - 1975.0);
    i.set_real(f.vr("depth"), z0);
    i.set_real(f.vr("altitude"), alt0);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    let cd = Params {
        mode: Mode::ConstantDepth,
        ..Params::default()
    };
    let (mut m, out0) = Planner::new(cd, 0.0, z0, alt0).unwrap();
    let expected = cd.prior_shallowest_seafloor_depth - cd.altitude_target;
    assert_eq!(out0.z_goal, expected);
    let zg = f.vr("z_goal");
    assert_eq!(i.get_real(zg), (OK, expected));
    for k in 0..600 {
        let t1 = (k + 1) as f64 * 0.1;
        i.set_real(f.vr("depth"), expected);
        i.set_real(f.vr("altitude"), seafloor(t1) - expected);
        assert!(i.do_step(k as f64 * 0.1, 0.1) == OK);
        let o = m.step(t1, expected, seafloor(t1) - expected).unwrap();
        assert_eq!(i.get_real(zg), (OK, o.z_goal));
    }
}

/// Drive the FMU from `start` with the depth it commands (ideal follower); compare with the model.
fn compare(mode: i32, model_mode: Mode, start: f64) {
    let f = fmu();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), mode), OK);
    let z0 = 1975.0;
    i.set_real(f.vr("depth"), z0);
    i.set_real(f.vr("altitude"), seafloor(0.0) - z0);
    assert_eq!(
        i.setup(start).max(i.enter_init()).max(i.exit_init()),
        OK,
        "{}",
        i.log_text()
    );
    let params = Params {
        mode: model_mode,
        ..Params::default()
    };
    let (mut m, out0) = Planner::new(params, 0.0, z0, seafloor(0.0) - z0).unwrap();
    let (zg, vg) = (f.vr("z_goal"), f.vr("v_goal"));
    assert_eq!(i.get_real(zg), (OK, out0.z_goal));
    let mut depth = out0.z_goal;
    for k in 0..1500 {
        let t1 = (k + 1) as f64 * 0.1;
        let alt = seafloor(t1) - depth;
        i.set_real(f.vr("depth"), depth);
        i.set_real(f.vr("altitude"), alt);
        assert!(
            i.do_step(start + k as f64 * 0.1, 0.1) == OK,
            "{}",
            i.log_text()
        );
        let o = m.step(t1, depth, alt).unwrap();
        let (_, z) = i.get_real(zg);
        let (_, v) = i.get_real(vg);
        // Same model, same local time (the FMU subtracts its start time).
        assert!(
            (z - o.z_goal).abs() < 1e-9 && (v - o.v_goal).abs() < 1e-9,
            "t {t1}: {z} vs {}",
            o.z_goal
        );
        depth = z;
    }
}

#[test]
fn fmu_equals_the_pure_model_in_every_mode() {
    compare(3, Mode::Smoothed, 0.0);
    compare(3, Mode::Smoothed, 1234.5); // start time is irrelevant
    compare(2, Mode::ConstantAltitude, 0.0);
    compare(1, Mode::ConstantDepth, 0.0);
}

#[test]
fn planner_fallbacks_reach_the_log_with_status_ok() {
    let f = fmu();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 3), OK);
    // 200 m above the seafloor: nothing reaches the envelope within t_predict.
    i.set_real(f.vr("depth"), 1800.0);
    i.set_real(f.vr("altitude"), 200.0);
    // Expected planner behaviour: reported under logLimits, and the call returns fmi2OK
    // (masters such as OMSimulator stop on fmi2Warning).
    assert_eq!(i.init(), OK);
    let limits: Vec<_> = i
        .logs()
        .into_iter()
        .filter(|e| e.category == "logLimits")
        .collect();
    assert!(
        limits
            .iter()
            .any(|e| e.status == OK && e.message.contains("envelope")),
        "{}",
        i.log_text()
    );
    // (the in-process host's resource location is not a file: URI; nothing else warns)
    assert!(
        i.logs()
            .iter()
            .all(|e| e.status == OK || e.message.starts_with("fmi2Instantiate")),
        "{}",
        i.log_text()
    );
}

#[test]
fn bad_parameters_are_named() {
    let f = fmu();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_real(f.vr("update_period"), 5.0), OK);
    assert!(i.init() >= ERROR);
    assert!(i.log_text().contains("update_period"), "{}", i.log_text());
    let i = f.instantiate("planner2", None).unwrap();
    assert_eq!(i.set_integer(f.vr("n_candidates"), -3), OK);
    assert!(i.init() >= ERROR);
    assert!(i.log_text().contains("n_candidates"), "{}", i.log_text());
}

#[test]
fn fmu_state_round_trip_reproduces_the_run() {
    let f = fmu();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 3), OK); // smoothed: a state that changes
    i.set_real(f.vr("depth"), 1975.0);
    i.set_real(f.vr("altitude"), 25.0);
    assert_eq!(i.init(), OK);
    let zg = f.vr("z_goal");
    let drive = |k0: usize| {
        (k0..k0 + 300)
            .map(|k| {
                let t1 = (k + 1) as f64 * 0.1;
                i.set_real(f.vr("depth"), 1975.0);
                i.set_real(f.vr("altitude"), seafloor(t1) - 1975.0);
                assert!(i.do_step(k as f64 * 0.1, 0.1) == OK);
                i.get_real(zg).1
            })
            .collect::<Vec<_>>()
    };
    drape_testhost::assert_state_round_trip(&i, 300, drive);
}
