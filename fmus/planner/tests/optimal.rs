//! The optimal planner (receding-horizon QP on a prior map): the QP on synthetic maps with
//! known answers, its constraints at every sample, C2 replans, the infeasible fallback, the
//! FMU against the library, and bad prior maps.

use drape_testhost::Fmu;
use planner::model::{Mode, Params, Planner, PlannerEvent};
use planner::optimal::{self, MapError, Plan, PriorMap, QpError, QpProblem};
use planner::smooth::Kinematics;
use std::path::Path;

const OK: i32 = 0;
const WARNING: i32 = 1;
const ERROR: i32 = 3;

fn params() -> Params {
    Params {
        mode: Mode::Optimal,
        ..Params::default()
    }
}

/// A map sampled every 5 m from x = −100 to 3000 m.
fn map_of(f: impl Fn(f64) -> f64) -> PriorMap {
    let xs: Vec<f64> = (0..=620).map(|i| -100.0 + 5.0 * i as f64).collect();
    let ds = xs.iter().map(|&x| f(x)).collect();
    PriorMap::new(xs, ds, Path::new("synthetic")).unwrap()
}

/// The QP of a fresh planner at t = 0, x = 0, from `start`, with a zero map offset.
fn problem(p: Params, map: &PriorMap, start: Kinematics) -> QpProblem {
    let alt = map.depth_at(0.0) - start.z;
    let (pl, _) = Planner::with_map(p, Some(map.clone()), 0.0, start.z, alt).unwrap();
    let mut q = pl.qp_problem(0.0, start).unwrap();
    // qp_problem used the measured offset (0 here: measured = map).
    assert!(pl.map_offset().abs() < 1e-12);
    q.start = start;
    q
}

/// Every constraint at every sample (tolerance: the solver's accuracy).
fn assert_feasible(q: &QpProblem, plan: &Plan) {
    let tol = 1e-6;
    assert_eq!(plan.states.len(), q.z_floor.len() + 1);
    let s0 = plan.states[0];
    assert_eq!(s0, [q.start.z, q.start.v, q.start.a]);
    for (k, s) in plan.states.iter().enumerate().skip(1) {
        let tk = k as f64 * q.h;
        let v_lim = q.v_max.max(q.start.v.abs() - q.a_max * tk);
        let a_lim = q.a_max.max(q.start.a.abs() - q.j_max * tk);
        assert!(
            s[0] <= q.z_floor[k - 1] + tol,
            "floor at {k}: {} > {}",
            s[0],
            q.z_floor[k - 1]
        );
        assert!(s[1].abs() <= v_lim + tol, "v at {k}: {}", s[1]);
        assert!(s[2].abs() <= a_lim + tol, "a at {k}: {}", s[2]);
    }
    for (k, j) in plan.jerks.iter().enumerate() {
        assert!(j.abs() <= q.j_max + tol, "jerk at {k}: {j}");
    }
}

#[test]
fn flat_seafloor_gives_a_constant_altitude_at_the_floor() {
    let p = params();
    let map = map_of(|_| 2000.0);
    let floor = 2000.0 - p.map_error - p.map_clearance - optimal::FLOOR_BACKOFF;
    let start = Kinematics {
        z: floor,
        v: 0.0,
        a: 0.0,
    };
    let q = problem(p, &map, start);
    assert!(q.z_floor.len() as f64 * q.h >= 300.0);
    let plan = optimal::solve(&q, 0.0).unwrap();
    assert_feasible(&q, &plan);
    for s in &plan.states {
        // On the floor (less the QP's back-off).
        assert!((s[0] - floor).abs() < 1e-4, "{}", s[0]);
    }
    // From 20 m higher it descends to the floor and stays there (the signal term pulls down;
    // light jerk weights so the descent ends well inside the horizon).
    let p = Params {
        jerk_weight: 1e4,
        jerk_regularization: 10.0,
        ..p
    };
    let start = Kinematics {
        z: floor - 20.0,
        v: 0.0,
        a: 0.0,
    };
    let q = problem(p, &map, start);
    let plan = optimal::solve(&q, 0.0).unwrap();
    assert_feasible(&q, &plan);
    let mid = plan.eval(200.0);
    assert!((mid.z - floor).abs() < 1e-3, "{mid:?}");
}

#[test]
fn ramp_within_limits_gives_a_ramp() {
    for slope in [0.1, -0.1, 0.25] {
        let p = params();
        let map = map_of(|x| 2000.0 - slope * x);
        let floor =
            |x: f64| 2000.0 - slope * x - p.map_error - p.map_clearance - optimal::FLOOR_BACKOFF;
        let start = Kinematics {
            z: floor(0.0),
            v: -slope * p.speed,
            a: 0.0,
        };
        let q = problem(p, &map, start);
        let plan = optimal::solve(&q, 0.0).unwrap();
        assert_feasible(&q, &plan);
        for (k, s) in plan.states.iter().enumerate() {
            let x = k as f64 * q.h * p.speed;
            assert!(
                (s[0] - floor(x)).abs() < 1e-3,
                "slope {slope}, k {k}: {} vs {}",
                s[0],
                floor(x)
            );
            assert!(
                (s[1] + slope).abs() < 1e-4,
                "slope {slope}, k {k}: v {}",
                s[1]
            );
        }
    }
}

#[test]
fn step_is_climbed_in_advance_with_bounded_jerk() {
    let p = params();
    // A 30 m rise at x = 150 m (a step in the map).
    let map = map_of(|x| if x < 150.0 { 2000.0 } else { 1970.0 });
    let floor = 2000.0 - p.map_error - p.map_clearance;
    let start = Kinematics {
        z: floor,
        v: 0.0,
        a: 0.0,
    };
    let q = problem(p, &map, start);
    let plan = optimal::solve(&q, 0.0).unwrap();
    assert_feasible(&q, &plan);
    // Already 30 m up at the first QP sample on the step (the floor binds on samples),
    // started well before it.
    let at_step = plan.eval((150.0 / (q.h * p.speed)).ceil() * q.h);
    assert!(at_step.z <= floor - 30.0 + 1e-4, "{at_step:?}");
    assert!(plan.eval(60.0).z < floor - 0.5, "climb starts early");
    let jmax = plan.jerks.iter().fold(0.0f64, |m, j| m.max(j.abs()));
    assert!(jmax <= p.j_max + 1e-6 && jmax > 0.0, "{jmax}");
}

#[test]
fn larger_lambda_trades_altitude_for_less_in_band_jerk() {
    // A hilly map: the in-band jerk energy falls and the mean altitude rises with λ.
    let map = map_of(|x| 2000.0 + 8.0 * (x / 60.0).sin() + 5.0 * (x / 23.0).sin());
    let fir = optimal::lowpass_fir(0.1, 2.0, 11);
    let energy = |plan: &Plan| {
        let j = &plan.jerks;
        (0..j.len() + fir.len() - 1)
            .map(|k| {
                let y: f64 = (0..fir.len())
                    .filter(|&i| k >= i && k - i < j.len())
                    .map(|i| fir[i] * j[k - i])
                    .sum();
                y * y
            })
            .sum::<f64>()
    };
    let mut last: Option<(f64, f64)> = None;
    for lambda in [1e2, 1e4, 1e6] {
        // A small ε so λ decides.
        let p = Params {
            jerk_weight: lambda,
            jerk_regularization: 10.0,
            ..params()
        };
        let z0 = map.depth_at(0.0) - 40.0;
        let q = problem(
            p,
            &map,
            Kinematics {
                z: z0,
                v: 0.0,
                a: 0.0,
            },
        );
        let plan = optimal::solve(&q, 0.0).unwrap();
        assert_feasible(&q, &plan);
        let n = q.z_floor.len();
        let alt = (1..=n)
            .map(|k| q.z_floor[k - 1] - plan.states[k][0])
            .sum::<f64>()
            / n as f64;
        let e = energy(&plan);
        if let Some((e0, a0)) = last {
            assert!(
                e < e0 && alt > a0,
                "λ {lambda}: energy {e} vs {e0}, altitude {alt} vs {a0}"
            );
        }
        last = Some((e, alt));
    }
}

/// An ideal follower of the setpoint over a hilly map: z, v, a continuous at every replan,
/// the plan's floor kept, no warnings.
#[test]
fn replans_are_c2_and_keep_the_floor() {
    let p = params();
    let sea = |x: f64| 2000.0 + 8.0 * (x / 60.0).sin() + 5.0 * (x / 23.0).sin();
    let map = map_of(sea);
    let z0 = sea(0.0) - 30.0;
    let (mut pl, out) = Planner::with_map(p, Some(map), 0.0, z0, 30.0).unwrap();
    assert!(out.events.is_empty(), "{:?}", out.events);
    let mut depth = out.z_goal;
    let h = 0.1;
    let mut min_alt = f64::INFINITY;
    for k in 1..=3000 {
        let t = k as f64 * h;
        let before = pl.plan.as_ref().map(|pl| pl.eval(t));
        let o = pl.step(t, depth, sea(t) - depth).unwrap();
        assert!(o.events.is_empty(), "t {t}: {:?} {:?}", o.events, pl.plan);
        assert!(!pl.recovering);
        if let (Some(b), Some(plan)) = (before, pl.plan.as_ref()) {
            if (plan.t0 - t).abs() < 1e-9 {
                let a = plan.eval(t);
                assert!(
                    (a.z - b.z).abs() < 1e-9
                        && (a.v - b.v).abs() < 1e-12
                        && (a.a - b.a).abs() < 1e-12,
                    "t {t}: {a:?} vs {b:?}"
                );
            }
        }
        depth = o.z_goal;
        min_alt = min_alt.min(sea(t) - depth);
    }
    assert!(
        pl.qp_solves as f64 >= (300.0 / p.replan_period).floor() && pl.qp_failures == 0,
        "{} {}",
        pl.qp_solves,
        pl.qp_failures
    );
    // The floor holds at the QP's samples; between them the sine map bulges (measured 9 mm).
    assert!(min_alt >= p.map_clearance + p.map_error - 0.02, "{min_alt}");
}

#[test]
fn infeasible_horizon_climbs_and_warns() {
    // A 200 m wall 60 m ahead: no plan within v_max / a_max clears it.
    let p = params();
    let map = map_of(|x| if x < 60.0 { 2000.0 } else { 1800.0 });
    let floor = 2000.0 - p.map_error - p.map_clearance;
    let q = problem(
        p,
        &map,
        Kinematics {
            z: floor,
            v: 0.0,
            a: 0.0,
        },
    );
    assert!(matches!(
        optimal::solve(&q, 0.0),
        Err(QpError::Infeasible(_))
    ));

    let (mut pl, out) = Planner::with_map(p, Some(map), 0.0, floor, 20.0).unwrap();
    assert!(
        matches!(
            out.events[..],
            [PlannerEvent::InfeasibleHorizon {
                infeasible: true,
                ..
            }]
        ),
        "{:?}",
        out.events
    );
    assert!(pl.recovering);
    let mut z_prev = out.z_goal;
    for k in 1..=100 {
        let t = k as f64 * 0.1;
        let o = pl.step(t, z_prev, 2000.0 - z_prev).unwrap();
        assert!(
            o.z_goal.is_finite() && o.z_goal <= z_prev + 1e-12,
            "never dives: {}",
            o.z_goal
        );
        assert!(o.v_goal <= 1e-12);
        z_prev = o.z_goal;
    }
    assert!(z_prev < floor - 1.0, "climbed: {z_prev}");
}

#[test]
fn optimal_without_a_map_is_an_error() {
    let err = Planner::new(params(), 0.0, 1950.0, 50.0).unwrap_err();
    assert!(err.to_string().contains("prior_map_csv"), "{err}");
}

#[test]
fn malformed_maps_name_the_file_and_line() {
    let path = Path::new("map.csv");
    let e = PriorMap::from_csv_str("x,depth\n0,2000\n5,abc\n", path).unwrap_err();
    assert!(matches!(e, MapError::Line { line: 3, .. }), "{e:?}");
    assert!(
        e.to_string().contains("map.csv") && e.to_string().contains("line 3"),
        "{e}"
    );
    let e = PriorMap::from_csv_str("0,2000\n5,2001,7\n", path).unwrap_err();
    assert!(e.to_string().contains("line 2"), "{e}");
    let e = PriorMap::from_csv_str("0,2000\n0,2001\n", path).unwrap_err();
    assert!(e.to_string().contains("increase"), "{e}");
    let e = PriorMap::from_csv_str("0,inf\n", path).unwrap_err();
    assert!(e.to_string().contains("line 1"), "{e}");
    let e = PriorMap::from_csv_path(Path::new("/nonexistent/prior.csv")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/prior.csv"), "{e}");
    let m = PriorMap::from_csv_str("# comment\nx,depth\n0,2000\n\n10,1990\n", path).unwrap();
    assert_eq!(m.depth_at(5.0), 1995.0);
    assert_eq!(m.shallowest(), 1990.0);
}

fn write_map(dir: &Path, f: impl Fn(f64) -> f64) -> std::path::PathBuf {
    let path = dir.join("prior.csv");
    let mut s = String::from("x,depth\n");
    for i in 0..=620 {
        let x = -100.0 + 5.0 * i as f64;
        s += &format!("{x},{}\n", f(x));
    }
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn fmu_equals_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let sea = |x: f64| 2000.0 + 8.0 * (x / 60.0).sin() + 5.0 * (x / 23.0).sin();
    let path = write_map(dir.path(), sea);
    let f = Fmu::of_model::<planner::PlannerFmu>();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 4), OK);
    assert_eq!(
        i.set_string(f.vr("prior_map_csv"), path.to_str().unwrap()),
        OK
    );
    let z0 = sea(0.0) - 30.0;
    i.set_real(f.vr("depth"), z0);
    i.set_real(f.vr("altitude"), 30.0);
    assert_eq!(i.init(), OK, "{}", i.log_text());
    let map = PriorMap::from_csv_path(&path).unwrap();
    let (mut m, out0) = Planner::with_map(params(), Some(map), 0.0, z0, 30.0).unwrap();
    let (zg, vg) = (f.vr("z_goal"), f.vr("v_goal"));
    assert_eq!(i.get_real(zg), (OK, out0.z_goal));
    let mut depth = out0.z_goal;
    for k in 0..1500 {
        let t1 = (k + 1) as f64 * 0.1;
        let alt = sea(t1) - depth;
        i.set_real(f.vr("depth"), depth);
        i.set_real(f.vr("altitude"), alt);
        assert!(
            i.do_step(k as f64 * 0.1, 0.1) <= WARNING,
            "{}",
            i.log_text()
        );
        let o = m.step(t1, depth, alt).unwrap();
        let (_, z) = i.get_real(zg);
        let (_, v) = i.get_real(vg);
        // Same model; the FMU's local time (time + step − start) differs in the last bit,
        // which the interior-point solve (tolerance 1e-10) turns into < 1e-6 m.
        assert!(
            (z - o.z_goal).abs() < 1e-6 && (v - o.v_goal).abs() < 1e-7,
            "t {t1}: z {z} vs {}, v {v} vs {}",
            o.z_goal,
            o.v_goal
        );
        depth = z;
    }
}

#[test]
fn fmu_rejects_missing_and_malformed_maps() {
    let f = Fmu::of_model::<planner::PlannerFmu>();
    let i = f.instantiate("planner", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 4), OK);
    assert!(i.init() >= ERROR);
    assert!(i.log_text().contains("prior_map_csv"), "{}", i.log_text());

    let i = f.instantiate("planner2", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 4), OK);
    assert_eq!(
        i.set_string(f.vr("prior_map_csv"), "/nonexistent/prior.csv"),
        OK
    );
    assert!(i.init() >= ERROR);
    assert!(
        i.log_text().contains("/nonexistent/prior.csv"),
        "{}",
        i.log_text()
    );

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "x,depth\n0,2000\n5,2000\n10,oops\n").unwrap();
    let i = f.instantiate("planner3", None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), 4), OK);
    assert_eq!(
        i.set_string(f.vr("prior_map_csv"), path.to_str().unwrap()),
        OK
    );
    assert!(i.init() >= ERROR);
    let log = i.log_text();
    assert!(log.contains("bad.csv") && log.contains("line 4"), "{log}");
}

#[test]
fn kept_solver_equals_fresh_solver_to_the_bit() {
    // The Planner keeps one clarabel solver and overwrites only the right-hand side per update;
    // that must not change any plan: the same sequence of problems, solved once by a kept
    // solver and once by fresh ones, gives identical jerks. The sequence moves the start
    // state, the floor, and a start faster than the limits (a different `b` each time), then
    // changes λ (a new structure: the kept solver is rebuilt).
    let map = map_of(|x| 2000.0 + 8.0 * (x / 60.0).sin() + 5.0 * (x / 23.0).sin());
    let mut kept = optimal::QpSolver::default();
    let mut checked = 0;
    for (i, lambda) in [1e7, 1e7, 1e7, 1e7, 1e5, 1e5].into_iter().enumerate() {
        let p = Params {
            jerk_weight: lambda,
            ..params()
        };
        let fi = i as f64;
        let start = Kinematics {
            z: map.depth_at(0.0) - 25.0 - 3.0 * fi,
            v: if i == 3 { -0.45 } else { 0.05 * fi - 0.1 },
            a: if i == 3 { p.a_max } else { -0.001 * fi },
        };
        let mut q = problem(p, &map, start);
        q.z_floor.iter_mut().for_each(|z| *z += 0.7 * fi);
        let fresh = optimal::solve(&q, 10.0 * fi).unwrap();
        let reused = kept.solve(&q, 10.0 * fi).unwrap();
        assert_feasible(&q, &fresh);
        let bits = |plan: &Plan| plan.jerks.iter().map(|j| j.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fresh), bits(&reused), "problem {i}");
        assert_eq!(fresh, reused, "problem {i}");
        checked += 1;
    }
    assert_eq!(checked, 6);
}

/// The online offset follows a seafloor 3 m deeper than the map; `map_bias_window = 0` keeps
/// the map as given (offset 0, the plan `drape plan` makes).
#[test]
fn map_bias_window_zero_turns_the_online_offset_off() {
    let map = map_of(|_| 2000.0);
    let offset_after = |window: f64| {
        let p = Params {
            map_bias_window: window,
            ..params()
        };
        let z0 = 1970.0;
        let (mut pl, out) = Planner::with_map(p, Some(map.clone()), 0.0, z0, 33.0).unwrap();
        let mut depth = out.z_goal;
        for k in 1..=600 {
            let o = pl.step(k as f64 * 0.1, depth, 2003.0 - depth).unwrap();
            depth = o.z_goal;
        }
        pl.map_offset()
    };
    assert_eq!(offset_after(0.0), 0.0);
    let on = offset_after(600.0);
    assert!((on - 3.0).abs() < 1e-9, "{on}");
    let bad = Params {
        map_bias_window: -1.0,
        ..params()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("map_bias_window"));
}
