//! Planner scenarios: an ideal follower (the measured depth is the setpoint of the previous
//! communication point) over analytic seafloors, and one closed loop with the vehicle and
//! the estimator-controller.

use planner::model::{Choice, EnvelopeSource, Mode, Params, Planner, PlannerEvent, Selection};
use planner::smooth::Segment;

const H: f64 = 0.1;
const U: f64 = 1.0; // along-track speed, m/s

struct Trace {
    t: Vec<f64>,
    z_goal: Vec<f64>,
    v_goal: Vec<f64>,
    seafloor: Vec<f64>,
    selections: Vec<Selection>,
    events: Vec<PlannerEvent>,
    /// (time, segment before the update, segment after)
    boundaries: Vec<(f64, Segment, Segment)>,
}

/// The paper's planner (§V), which these scenarios exercise; `Params::DEFAULT` starts in
/// constant depth, as the FMU does.
fn smoothed() -> Params {
    Params {
        mode: Mode::Smoothed,
        ..Params::DEFAULT
    }
}

fn follow(params: Params, z0: f64, seafloor: impl Fn(f64) -> f64, ticks: usize) -> Trace {
    let (mut p, out0) = Planner::new(params, 0.0, z0, seafloor(0.0) - z0).unwrap();
    let mut tr = Trace {
        t: vec![0.0],
        z_goal: vec![out0.z_goal],
        v_goal: vec![out0.v_goal],
        seafloor: vec![seafloor(0.0)],
        selections: p.last_selection.into_iter().collect(),
        events: out0.events.clone(),
        boundaries: vec![],
    };
    let mut depth = out0.z_goal;
    for k in 1..=ticks {
        let t = k as f64 * H;
        let d = seafloor(U * t);
        let before = p.segment;
        let last = p.last_selection;
        let out = p.step(t, depth, d - depth).unwrap();
        if p.last_selection != last {
            tr.selections.push(p.last_selection.unwrap());
            tr.boundaries.push((t, before, p.segment));
        }
        tr.events.extend(out.events);
        tr.t.push(t);
        tr.z_goal.push(out.z_goal);
        tr.v_goal.push(out.v_goal);
        tr.seafloor.push(d);
        depth = out.z_goal;
    }
    tr
}

fn hilly(x: f64) -> f64 {
    2000.0 + 8.0 * (x / 150.0).sin() + 3.0 * (x / 41.0).cos()
}

#[test]
fn chained_setpoint_is_c2_across_update_boundaries() {
    let tr = follow(smoothed(), 1975.0, hilly, 6000);
    assert!(tr.events.is_empty(), "{:?}", tr.events);
    assert!(tr.boundaries.len() >= 59, "{} updates", tr.boundaries.len());
    let mut max_dv: f64 = 0.0;
    for (t, a, b) in &tr.boundaries {
        let (l, r) = (a.eval(*t), b.eval(*t));
        assert!((l.z - r.z).abs() < 1e-9, "z jump at {t}: {} {}", l.z, r.z);
        assert!((l.v - r.v).abs() < 1e-9, "v jump at {t}");
        assert!((l.a - r.a).abs() < 1e-9, "a jump at {t}: {} {}", l.a, r.a);
        max_dv = max_dv.max((b.v_f - b.v_i).abs());
    }
    // The test is not vacuous: the planner really changed velocity at the boundaries.
    assert!(max_dv > 0.01, "max |v_f - v_i| = {max_dv}");
    // The sampled setpoint agrees: its second difference has no spike at the boundaries.
    let acc: Vec<f64> = tr
        .z_goal
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]) / (H * H))
        .collect();
    let jerk_max = acc
        .windows(2)
        .map(|w| (w[1] - w[0]).abs() / H)
        .fold(0.0, f64::max);
    let acc_max = acc.iter().map(|a| a.abs()).fold(0.0, f64::max);
    // |Δa| per step is bounded by (max f″)·|Δv|/t_f² · h ≈ 5·0.3/100 · 0.1 — no jumps.
    assert!(
        jerk_max * H < 0.2 * acc_max,
        "jerk {jerk_max}, acc {acc_max}"
    );
}

#[test]
fn flat_seafloor_settles_to_constant_depth() {
    let params = smoothed();
    // Start 50 m above a flat 2000 m seafloor: above the envelope [15, 40] m.
    let tr = follow(params, 1950.0, |_| 2000.0, 6000);
    let n = tr.t.len();
    let tail = (n - 2000)..n; // last 200 s
    let z_tail: Vec<f64> = tail.clone().map(|i| tr.z_goal[i]).collect();
    let spread = z_tail.iter().cloned().fold(f64::MIN, f64::max)
        - z_tail.iter().cloned().fold(f64::MAX, f64::min);
    let v_max = tail.clone().map(|i| tr.v_goal[i].abs()).fold(0.0, f64::max);
    println!(
        "flat: final z {:.4}, spread {spread:.2e} m, |v| max {v_max:.2e}",
        z_tail[0]
    );
    assert!(spread < 0.05 && v_max < 1e-3);
    // It settles inside the envelope, towards the deep edge (strongest signal).
    let alt = 2000.0 - z_tail[z_tail.len() - 1];
    assert!(
        alt >= params.altitude_min - 1e-9 && alt < params.altitude_min + 1.0,
        "altitude {alt}"
    );
    // Never below the envelope on the way.
    assert!(tr
        .z_goal
        .iter()
        .all(|z| 2000.0 - z >= params.altitude_min - 1e-9));
}

fn check_inside(tr: &Trace, params: &Params, from: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for i in from..tr.t.len() {
        let a = tr.seafloor[i] - tr.z_goal[i];
        lo = lo.min(a);
        hi = hi.max(a);
    }
    assert!(
        lo >= params.altitude_min - 1e-6 && hi <= params.altitude_max + 1e-6,
        "altitude range [{lo}, {hi}]"
    );
    (lo, hi)
}

#[test]
fn ramp_stays_inside_the_envelope() {
    let params = smoothed();
    for slope in [0.05, -0.05, 0.15, -0.15] {
        let floor = move |x: f64| 2000.0 + slope * x;
        let tr = follow(params, 2000.0 - 30.0, floor, 6000);
        let (lo, hi) = check_inside(&tr, &params, 0);
        println!("ramp {slope}: altitude in [{lo:.4}, {hi:.4}]");
        assert!(tr.events.is_empty(), "{:?}", tr.events);
        // and it follows the slope at the end
        let v_end = tr.v_goal[tr.v_goal.len() - 1];
        assert!((v_end - slope * U).abs() < 2e-3, "v_end {v_end}");
    }
}

#[test]
fn altitude_literal_envelope_equals_seafloor_source_at_constant_depth() {
    // With the vehicle depth frozen (huge n_path keeps v_f = v_i = 0), eq 20 as printed and
    // the seafloor extrapolation see the same slope.
    let base = Params {
        n_path_coeff: 1e3,
        ..smoothed()
    };
    let floor = |x: f64| 2000.0 + 0.02 * x;
    let a = follow(base, 1970.0, floor, 600);
    let b = follow(
        Params {
            envelope_source: EnvelopeSource::AltitudeLiteral,
            ..base
        },
        1970.0,
        floor,
        600,
    );
    for (sa, sb) in a.selections.iter().zip(&b.selections) {
        assert!((sa.seafloor_rate - sb.seafloor_rate).abs() < 1e-9);
        assert!((sa.z_deep - sb.z_deep).abs() < 1e-6);
    }
    assert!(a
        .selections
        .iter()
        .skip(1)
        .all(|s| (s.seafloor_rate - 0.02).abs() < 1e-9));
}

#[test]
fn huge_path_noise_keeps_the_velocity() {
    let floor = |_: f64| 2000.0;
    let huge = Params {
        n_path_coeff: 1e3,
        ..smoothed()
    };
    // Start at 30 m altitude, inside the envelope: v_f = v_i = 0 stays allowed.
    let tr = follow(huge, 1970.0, floor, 3000);
    assert!(tr.selections.len() >= 30);
    for s in &tr.selections {
        assert_eq!(s.v_f, s.v_i, "at {}", s.time);
        assert_eq!(s.choice, Choice::BestSnr);
    }
    assert!(tr.z_goal.iter().all(|z| *z == 1970.0));
    // Control: with the default n_path the same start dives towards the deep edge.
    let tr = follow(smoothed(), 1970.0, floor, 3000);
    assert!(tr.selections.iter().any(|s| s.v_f != s.v_i));
}

#[test]
fn zero_path_noise_takes_the_strongest_signal_in_the_envelope() {
    let params = Params {
        n_path_coeff: 0.0,
        ..smoothed()
    };
    let tr = follow(params, 1975.0, hilly, 6000);
    let p = Planner::new(params, 0.0, 1975.0, 25.0).unwrap().0;
    for s in &tr.selections {
        // Brute force: every v_f on a fine grid that ends inside the envelope and keeps the
        // safety floor. The planner's signal must be at least the best of them.
        let mut best_signal = f64::MIN;
        let mut best_z = f64::MIN;
        for i in 0..=6000 {
            let v_f = params.v_max * (i as f64 / 3000.0 - 1.0);
            let seg = Segment {
                t0: s.time,
                z0: s.z0,
                v_i: s.v_i,
                v_f,
                t_f: params.t_f,
            };
            let z = seg.predict(params.t_predict);
            let inside = z >= s.z_shallow - 1e-9 && z <= s.z_deep + 1e-9;
            let safe = p.min_clearance(&seg, s.seafloor, s.seafloor_rate)
                >= params.altitude_min_safe - 1e-9;
            if inside && safe {
                let d_pred = s.seafloor + s.seafloor_rate * params.t_predict;
                best_signal = best_signal.max(params.snr(d_pred - z, v_f, s.v_i));
                best_z = best_z.max(z);
            }
        }
        if best_signal > f64::MIN {
            assert_eq!(s.choice, Choice::BestSnr);
            assert!(
                s.snr >= best_signal * (1.0 - 1e-12),
                "t {}: {} < {best_signal}",
                s.time,
                s.snr
            );
            assert!(s.z_pred >= best_z - 1e-9);
            // strongest signal = deepest allowed: the deep edge whenever it is reachable
            if best_z > s.z_deep - 1e-3 {
                assert!(
                    (s.z_pred - s.z_deep).abs() < 1e-9,
                    "t {}: {} vs {}",
                    s.time,
                    s.z_pred,
                    s.z_deep
                );
            }
        }
    }
}

#[test]
fn no_candidate_in_envelope_takes_the_nearest_and_warns() {
    // 200 m above the seafloor with v_max = 0.3 m/s: within 60 s nothing reaches 40 m.
    let tr = follow(smoothed(), 1800.0, |_| 2000.0, 200);
    let s = tr.selections[0];
    assert_eq!(s.choice, Choice::NearestEnvelope);
    assert!((s.v_f - 0.3).abs() < 1e-12, "v_f {}", s.v_f);
    assert!(
        matches!(tr.events[0], PlannerEvent::OutsideEnvelope { distance, .. } if distance > 100.0)
    );
}

#[test]
fn safety_floor_is_never_planned_through() {
    // A seafloor that starts rising steeply after 100 m: the deep-edge seeking planner has to
    // climb; no chosen path may ever dip below the safety floor of the predicted seafloor.
    let floor = |x: f64| {
        if x < 100.0 {
            2000.0
        } else {
            2000.0 - 0.25 * (x - 100.0)
        }
    };
    let params = smoothed();
    let tr = follow(params, 1984.0, floor, 4000);
    let p = Planner::new(params, 0.0, 1984.0, 16.0).unwrap().0;
    for s in &tr.selections {
        let seg = Segment {
            t0: s.time,
            z0: s.z0,
            v_i: s.v_i,
            v_f: s.v_f,
            t_f: params.t_f,
        };
        if s.choice != Choice::Escape {
            let c = p.min_clearance(&seg, s.seafloor, s.seafloor_rate);
            assert!(
                c >= params.altitude_min_safe - 1e-9,
                "t {}: clearance {c}",
                s.time
            );
        }
    }
    // The true clearance of the setpoint stays above the floor (slope 0.25 > v_max = 0.3? no:
    // 0.25 m/s is within v_max, so the planner can keep up).
    let min_alt = tr
        .seafloor
        .iter()
        .zip(&tr.z_goal)
        .map(|(d, z)| d - z)
        .fold(f64::MAX, f64::min);
    println!("steep rise: min setpoint altitude {min_alt:.3} m");
    assert!(min_alt >= params.altitude_min_safe);
}

#[test]
fn below_the_safety_floor_it_escapes_and_warns() {
    // Start 3 m above the floor (safety floor 5 m): nothing is safe, climb at v_max.
    let tr = follow(smoothed(), 1997.0, |_| 2000.0, 10);
    assert_eq!(tr.selections[0].choice, Choice::Escape);
    assert_eq!(tr.selections[0].v_f, -0.3);
    assert!(tr
        .events
        .iter()
        .any(|e| matches!(e, PlannerEvent::SafetyRecovery { .. })));
    assert!(tr
        .events
        .iter()
        .any(|e| matches!(e, PlannerEvent::NoSafeCandidate { .. })));
}

#[test]
fn constant_depth_and_constant_altitude_modes() {
    let cd = Params {
        mode: Mode::ConstantDepth,
        ..smoothed()
    };
    // Unset target: prior shallowest seafloor − altitude_target.
    let tr = follow(cd, 1900.0, hilly, 100);
    assert!(tr.z_goal.iter().all(|z| *z == 1950.0 - 20.0));
    assert!(tr.v_goal.iter().all(|v| *v == 0.0));
    let set = Params {
        use_depth_target: true,
        depth_target: 1912.5,
        ..cd
    };
    let tr = follow(set, 1900.0, hilly, 100);
    assert!(tr.z_goal.iter().all(|z| *z == 1912.5));
    // A wrong prior: the safety clamp holds the setpoint 5 m above the real seafloor, once warned.
    let wrong = Params {
        prior_shallowest_seafloor_depth: 2030.0,
        ..cd
    };
    let tr = follow(wrong, 1990.0, |_| 2000.0, 100);
    assert!(tr.z_goal.iter().all(|z| (*z - 1995.0).abs() < 1e-9));
    assert_eq!(tr.events.len(), 1);
    // Constant altitude follows depth + altitude − target.
    let ca = Params {
        mode: Mode::ConstantAltitude,
        ..smoothed()
    };
    let tr = follow(ca, 1980.0, hilly, 500);
    for i in 0..tr.t.len() {
        assert!((tr.seafloor[i] - tr.z_goal[i] - 20.0).abs() < 1e-9);
    }
    // v_goal is the setpoint's rate over the step.
    for i in 1..tr.t.len() {
        assert!((tr.v_goal[i] - (tr.z_goal[i] - tr.z_goal[i - 1]) / H).abs() < 1e-6);
    }
}

#[test]
fn bad_parameters_are_named() {
    use planner::model::PlannerError;
    let cases: [(Params, &str); 4] = [
        (
            Params {
                update_period: 5.0,
                ..smoothed()
            },
            "update_period",
        ),
        (
            Params {
                altitude_min_safe: 20.0,
                ..smoothed()
            },
            "altitude_min",
        ),
        (
            Params {
                n_indep: 0.0,
                ..smoothed()
            },
            "n_indep",
        ),
        (
            Params {
                t_predict: f64::NAN,
                ..smoothed()
            },
            "t_predict",
        ),
    ];
    for (p, name) in cases {
        match Planner::new(p, 0.0, 1900.0, 100.0) {
            Err(PlannerError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let (mut p, _) = Planner::new(smoothed(), 0.0, 1900.0, 100.0).unwrap();
    assert!(matches!(
        p.step(0.1, f64::NAN, 1.0),
        Err(PlannerError::NonFiniteInput { name: "depth", .. })
    ));
    assert!(matches!(
        p.step(0.0, 1900.0, 1.0),
        Err(PlannerError::InvalidTime { .. })
    ));
}

#[test]
fn vehicle_follows_the_smoothed_plan_over_a_ramp_above_the_safety_floor() {
    use estimator_controller::model::Params as EcParams;
    use vehicle::model::Params as VParams;
    let slope = -0.1; // rising seafloor: the controller lag puts the vehicle deeper
    let params = smoothed();
    let run = safety_layer::fly(params, move |x: f64| 2000.0 + slope * x, 1970.0, 6000);
    // Tick i is t = i·H; the lag after the first 300 s.
    let max_lag = run
        .z
        .iter()
        .zip(&run.z_goal)
        .enumerate()
        .filter(|(i, _)| *i as f64 * H > 300.0)
        .map(|(_, (z, g))| (z - g).abs())
        .fold(0.0, f64::max);
    // Steady ramp: lag ≈ (τ_ss − C2 v)/C1 with τ_ss = −(α|v|v + βv + γ) (eq 9 at z̈ = 0).
    let v = slope * U;
    let vp = VParams::default();
    let ecp = EcParams::default();
    let tau_ss = -(vp.alpha * v.abs() * v + vp.beta * v + vp.gamma);
    let lag = ((tau_ss - ecp.c2 * v) / ecp.c1).abs();
    let min_alt = run.min_alt;
    println!("ramp closed loop: min altitude {min_alt:.3} m, lag {max_lag:.3} m (steady-state formula {lag:.3} m)");
    assert!(min_alt > params.altitude_min_safe);
    assert!(max_lag < 1.1 * lag);
}

#[test]
fn choices_depend_only_on_the_noise_ratio_not_on_units_or_gm() {
    // docs/planner.md: GM and the common unit of n_indep, n_path_coeff only scale every SNR.
    // A non-negligible path term so that the ratio matters at all.
    let base = Params {
        n_path_coeff: 1e-4,
        ..smoothed()
    };
    let reference = follow(base, 1975.0, hilly, 3000).z_goal;
    let in_mgal2 = Params {
        n_indep: base.n_indep * 1e10,
        n_path_coeff: base.n_path_coeff * 1e10,
        anomaly_gm: base.anomaly_gm * 1e5,
        ..base
    };
    let other_gm = Params {
        anomaly_gm: 1.0,
        ..base
    };
    assert_eq!(follow(in_mgal2, 1975.0, hilly, 3000).z_goal, reference);
    assert_eq!(follow(other_gm, 1975.0, hilly, 3000).z_goal, reference);
    // ...but the ratio does matter.
    let other_ratio = Params {
        n_path_coeff: 1e-2,
        ..base
    };
    assert_ne!(follow(other_ratio, 1975.0, hilly, 3000).z_goal, reference);
}

/// A flat floor at 2000 m with a rise of slope `slope` over `len` m starting at x = 400 m.
fn rise(slope: f64, len: f64) -> impl Fn(f64) -> f64 {
    move |x: f64| 2000.0 - slope * (x - 400.0).clamp(0.0, len)
}

mod safety_layer {
    use super::*;
    use estimator_controller::model::{EstimatorController, Measurement, Params as EcParams};
    use vehicle::model::{Params as VParams, State, Vehicle};

    pub struct Run {
        pub min_alt: f64,
        pub events: Vec<PlannerEvent>,
        pub z_goal: Vec<f64>,
        pub v_goal: Vec<f64>,
        pub recovering: Vec<bool>,
        /// Vehicle depth at each tick (tick i is t = i·H, like the other series).
        pub z: Vec<f64>,
    }

    /// The vehicle + estimator-controller closed loop over `floor`, from depth `z0` at x = 0:
    /// the planner sees the true depth and altitude, the controller noiseless sensors.
    pub fn fly(params: Params, floor: impl Fn(f64) -> f64, z0: f64, ticks: usize) -> Run {
        let mut veh = Vehicle::new(
            VParams::default(),
            State {
                z: z0,
                ..State::default()
            },
            0.01,
        );
        let s = veh.state;
        let (mut pl, p0) = Planner::new(params, 0.0, s.z, floor(s.x) - s.z).unwrap();
        let m = Measurement {
            depth: s.z,
            dvl_velocity: s.z_dot,
        };
        let (mut ec, e0) = EstimatorController::new(EcParams::default(), m, p0.z_goal).unwrap();
        let mut tau = e0.tau;
        let mut run = Run {
            min_alt: f64::MAX,
            events: p0.events,
            z_goal: vec![p0.z_goal],
            v_goal: vec![p0.v_goal],
            recovering: vec![pl.recovering],
            z: vec![s.z],
        };
        for k in 0..ticks {
            let t = (k + 1) as f64 * H;
            veh.advance(tau, H);
            let s = veh.state;
            let alt = floor(s.x) - s.z;
            let out = pl.step(t, s.z, alt).unwrap();
            let m = Measurement {
                depth: s.z,
                dvl_velocity: s.z_dot,
            };
            tau = ec.step(m, out.z_goal, H).unwrap().tau;
            run.min_alt = run.min_alt.min(alt);
            run.events.extend(out.events);
            run.z_goal.push(out.z_goal);
            run.v_goal.push(out.v_goal);
            run.recovering.push(pl.recovering);
            run.z.push(s.z);
        }
        run
    }
}

#[test]
fn steep_rise_closed_loop_stays_above_the_safety_floor() {
    // The vehicle + estimator-controller over a rise of slope 0.5 for 100 m (a 50 m step),
    // steeper than v_max = 0.3: the eq 16-21 planner alone cannot climb it.
    let params = smoothed();
    let run = safety_layer::fly(params, rise(0.5, 100.0), 1980.0, 8000);
    let episodes = run
        .events
        .iter()
        .filter(|e| matches!(e, PlannerEvent::SafetyRecovery { .. }))
        .count();
    println!(
        "rise 0.5 x 100 m: min altitude {:.3} m, {episodes} safety episode(s)",
        run.min_alt
    );
    assert!(run.min_alt > params.altitude_min_safe, "{}", run.min_alt);
    assert!(episodes >= 1, "the layer never engaged");
    // Back to the smoothed planner at the end (the layer hands back).
    assert!(!run.recovering[run.recovering.len() - 1]);
    // The setpoint is continuous in position: no step moves it faster than v_recover + v_max.
    let jump = run
        .z_goal
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(jump <= (params.v_recover + params.v_max) * H, "jump {jump}");
    // Control: the same layer reduced to the safety floor itself (trigger at 5.0001 m, no
    // look-ahead to speak of) lets the vehicle through the safety floor: the test can fail.
    let late = Params {
        safety_margin: params.altitude_min - params.altitude_min_safe - 1e-4,
        safety_lookahead: 0.1,
        safety_t_f: 0.1,
        ..params
    };
    let run = safety_layer::fly(late, rise(0.5, 100.0), 1980.0, 8000);
    println!("late layer: min altitude {:.3} m", run.min_alt);
    assert!(run.min_alt < params.altitude_min_safe);
}

#[test]
fn steep_rise_setpoint_keeps_the_safety_floor_and_hands_back_smoothly() {
    // Pure model, ideal follower (no lag) over the same 0.5 x 100 m rise.
    let params = smoothed();
    let floor = rise(0.5, 100.0);
    let tr = follow(params, 1985.0, &floor, 8000);
    let min_alt = tr
        .seafloor
        .iter()
        .zip(&tr.z_goal)
        .map(|(d, z)| d - z)
        .fold(f64::MAX, f64::min);
    let episodes: Vec<_> = tr
        .events
        .iter()
        .filter(|e| matches!(e, PlannerEvent::SafetyRecovery { .. }))
        .collect();
    println!(
        "ideal follower over the rise: min setpoint altitude {min_alt:.3} m, {} episode(s)",
        episodes.len()
    );
    assert!(!episodes.is_empty());
    assert!(min_alt > params.altitude_min_safe, "{min_alt}");
    // Every hand-back (a new eq 16-21 plan after a climb) is C2: the climb transition has
    // ended, so position, velocity and acceleration all match.
    for (t, a, b) in &tr.boundaries {
        let (l, r) = (a.eval(*t), b.eval(*t));
        assert!((l.z - r.z).abs() < 1e-9, "z jump at {t}");
        assert!((l.v - r.v).abs() < 1e-9, "v jump at {t}");
        assert!((l.a - r.a).abs() < 1e-9, "a jump at {t}");
    }
    // Velocity is continuous everywhere (taking over abandons a transition: only the
    // acceleration may jump there): per step it changes by at most max|a|·h.
    let a_max = 2.0 * (params.v_recover + params.v_max) / params.safety_t_f;
    for w in tr.v_goal.windows(2) {
        assert!((w[1] - w[0]).abs() <= a_max * H, "{} -> {}", w[0], w[1]);
    }
    // Control: the layer reduced to the floor itself lets the setpoint through it.
    let late = Params {
        safety_margin: params.altitude_min - params.altitude_min_safe - 1e-4,
        safety_lookahead: 0.1,
        safety_t_f: 0.1,
        ..params
    };
    let tr = follow(late, 1985.0, &floor, 8000);
    let late_min = tr
        .seafloor
        .iter()
        .zip(&tr.z_goal)
        .map(|(d, z)| d - z)
        .fold(f64::MAX, f64::min);
    println!("late layer: min setpoint altitude {late_min:.3} m");
    // (the late layer itself stops the ideal follower at the floor; without the early one
    // the setpoint comes several metres lower)
    assert!(late_min < min_alt - 3.0, "{late_min} vs {min_alt}");
}
