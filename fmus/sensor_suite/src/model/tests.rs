//! Tests of the assembled sensor suite against closed forms.

use super::gravity::MGAL;
use super::kinematics::LeverArm;
use super::seafloor::Profile;
use super::world::{NormalGradient, World};
use super::*;

const H: f64 = 0.1;

fn params(mode: Sampling) -> SensorParams {
    SensorParams {
        sample_rate: 10.0,
        gravimeter_sigma: 0.1 * MGAL,
        gravimeter_delay: 0.0,
        gravimeter_sampling: mode,
        gravimeter_lag: 1.0,
        lever: LeverArm {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        depth_sigma: 24e-9 * 4000.0,
        dvl_sigma: 0.002,
        dvl_fraction: 0.004,
        dvl_fraction_of_speed: true,
        altitude_sigma: 0.02,
        attitude_sigma: 0.01f64.to_radians(),
        rate_sigma: 0.001f64.to_radians(),
    }
}

fn noiseless(mode: Sampling) -> SensorParams {
    SensorParams {
        gravimeter_sigma: 0.0,
        depth_sigma: 0.0,
        dvl_sigma: 0.0,
        dvl_fraction: 0.0,
        altitude_sigma: 0.0,
        attitude_sigma: 0.0,
        rate_sigma: 0.0,
        ..params(mode)
    }
}

fn flat_world(depth: f64) -> World {
    World {
        seafloor: Profile::new(vec![-1e5, 1e6], vec![depth, depth]).unwrap(),
        sources: vec![],
        track_y: 0.0,
        normal: None,
        relief: None,
    }
}

fn at_rest(t: f64, x: f64, z: f64) -> VehicleSample {
    VehicleSample {
        t,
        x,
        z,
        ..VehicleSample::default()
    }
}

/// Exact kinematics of a staircase acceleration a_k on (t_k, t_{k+1}).
struct Stair {
    t: f64,
    z: f64,
    v: f64,
    a_prev: f64,
}

impl Stair {
    fn sample(&self) -> VehicleSample {
        VehicleSample {
            t: self.t,
            x: self.t,
            z: self.z,
            z_dot: self.v,
            z_ddot: self.a_prev,
            ..VehicleSample::default()
        }
    }
    fn advance(&mut self, a: f64) -> (VehicleSample, StepStart) {
        self.z += self.v * H + 0.5 * a * H * H;
        self.v += a * H;
        self.t += H;
        self.a_prev = a;
        (
            self.sample(),
            StepStart {
                z_ddot: a,
                theta_ddot: Some(0.0),
            },
        )
    }
}

fn stair_accels(n: usize) -> Vec<f64> {
    // Deterministic, jumpy, mGal-to-cm/s² scale accelerations.
    (0..n)
        .map(|k| 1e-3 * ((k as f64 * 1.7).sin() + 0.5 * (k as f64 * 0.31).cos()))
        .collect()
}

#[test]
fn noise_std_matches_specification() {
    let n = 100_000;
    let mut suite = SensorSuite::new(
        params(Sampling::BeforeCommand),
        flat_world(2000.0),
        11,
        at_rest(0.0, 0.0, 1980.0),
    )
    .unwrap();
    let mut cols: Vec<Vec<f64>> = (0..8).map(|_| Vec::with_capacity(n)).collect();
    for k in 1..=n {
        let t = k as f64 * H;
        // 1 m/s along track, constant depth: DVL σ = 0.2 cm/s + 0.4 % of 1 m/s.
        suite
            .step(at_rest(t, t, 1980.0), StepStart::default())
            .unwrap();
        let o = suite.outputs();
        for (c, v) in cols.iter_mut().zip([
            o.gravimeter,
            o.depth - 1980.0,
            o.dvl_velocity,
            o.altitude - 20.0,
            o.pitch,
            o.pitch_rate,
            o.roll,
            o.roll_rate,
        ]) {
            c.push(v);
        }
    }
    let spec = [
        0.1 * MGAL,
        9.6e-5,
        0.002 + 0.004,
        0.02,
        0.01f64.to_radians(),
        0.001f64.to_radians(),
        0.01f64.to_radians(),
        0.001f64.to_radians(),
    ];
    let names = [
        "gravimeter",
        "depth",
        "dvl",
        "altitude",
        "pitch",
        "pitch_rate",
        "roll",
        "roll_rate",
    ];
    for ((c, s), name) in cols.iter().zip(spec).zip(names) {
        let mean = c.iter().sum::<f64>() / c.len() as f64;
        let sd = (c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (c.len() - 1) as f64).sqrt();
        eprintln!("noise {name}: std/spec − 1 = {:+.4}", sd / s - 1.0);
        assert!((sd / s - 1.0).abs() < 0.02, "{name}: std {sd} vs {s}");
        assert!(
            mean.abs() < 4.0 * s / (c.len() as f64).sqrt(),
            "{name}: mean {mean}"
        );
    }
}

fn run_outputs(p: SensorParams, seed: u64, steps: usize) -> Vec<Outputs> {
    let mut suite =
        SensorSuite::new(p, flat_world(2000.0), seed, at_rest(0.0, 0.0, 1980.0)).unwrap();
    let mut out = vec![*suite.outputs()];
    for k in 1..=steps {
        let t = k as f64 * H;
        suite
            .step(at_rest(t, t, 1980.0), StepStart::default())
            .unwrap();
        out.push(*suite.outputs());
    }
    out
}

#[test]
fn same_seed_same_output_other_seed_other_output_streams_independent() {
    let a = run_outputs(params(Sampling::IntervalMean), 5, 200);
    let b = run_outputs(params(Sampling::IntervalMean), 5, 200);
    let c = run_outputs(params(Sampling::IntervalMean), 6, 200);
    assert_eq!(a, b);
    assert!(a
        .iter()
        .zip(&c)
        .all(|(x, y)| x.gravimeter != y.gravimeter && x.depth != y.depth));
    // Switching the gravimeter noise off changes no other sensor's noise.
    let mut quiet = params(Sampling::IntervalMean);
    quiet.gravimeter_sigma = 0.0;
    let d = run_outputs(quiet, 5, 200);
    for (x, y) in a.iter().zip(&d) {
        assert_eq!(
            (x.depth, x.dvl_velocity, x.altitude, x.pitch),
            (y.depth, y.dvl_velocity, y.altitude, y.pitch)
        );
        assert_ne!(x.gravimeter, y.gravimeter);
    }
}

#[test]
fn state_round_trips_through_serialization() {
    let mut suite = SensorSuite::new(
        params(Sampling::FirstOrderLag),
        flat_world(2000.0),
        9,
        at_rest(0.0, 0.0, 1980.0),
    )
    .unwrap();
    let mut st = Stair {
        t: 0.0,
        z: 1980.0,
        v: 0.0,
        a_prev: 0.0,
    };
    let acc = stair_accels(60);
    for &a in &acc[..30] {
        let (s, start) = st.advance(a);
        suite.step(s, start).unwrap();
    }
    let bytes = postcard::to_allocvec(&suite).unwrap();
    let mut copy: SensorSuite = postcard::from_bytes(&bytes).unwrap();
    for &a in &acc[30..] {
        let (s, start) = st.advance(a);
        suite.step(s, start).unwrap();
        copy.step(s, start).unwrap();
        assert_eq!(suite.outputs(), copy.outputs());
    }
}

/// Drive a noiseless suite along a staircase; return (output time, outputs) per step.
fn staircase(mode: Sampling, delay: f64, acc: &[f64]) -> Vec<(f64, Outputs)> {
    let mut p = noiseless(mode);
    p.gravimeter_delay = delay;
    p.gravimeter_lag = 0.35;
    let mut st = Stair {
        t: 0.0,
        z: 1900.0,
        v: 0.1,
        a_prev: 0.0,
    };
    let mut suite = SensorSuite::new(p, flat_world(2000.0), 1, st.sample()).unwrap();
    let mut out = vec![(0.0, *suite.outputs())];
    for &a in acc {
        let (s, start) = st.advance(a);
        suite.step(s, start).unwrap();
        out.push((s.t, *suite.outputs()));
    }
    out
}

#[test]
fn sampling_modes_on_piecewise_constant_acceleration() {
    let acc = stair_accels(80);
    // a_k holds on (t_k, t_{k+1}); the output at t_{k+1} is row k+1.
    let before = staircase(Sampling::BeforeCommand, 0.0, &acc);
    let after = staircase(Sampling::AfterCommand, 0.0, &acc);
    let mean = staircase(Sampling::IntervalMean, 0.0, &acc);
    let stencil = staircase(Sampling::StencilMatched, 0.0, &acc);
    let lag = staircase(Sampling::FirstOrderLag, 0.0, &acc);
    // Depth samples for the stencil check.
    let depth: Vec<f64> = before.iter().map(|(_, o)| o.depth).collect();
    let tol = 1e-12;
    let e = (-H / 0.35f64).exp();
    let mut y = lag[2].1.gravimeter; // y(t_2); the recursion then predicts y(t_{k+1})
    for k in 1..acc.len() {
        let (t, b) = before[k + 1];
        // Before the command: a_k (the old command's acceleration) at t_{k+1}.
        assert!((b.gravimeter + acc[k]).abs() < tol, "before k {k}");
        assert!((b.gravimeter_time - t).abs() < 1e-9);
        // After the command: one sample late, tagged t_k, reading a_k (right limit at t_k).
        let a = after[k + 1].1;
        assert!((a.gravimeter_time - (t - H)).abs() < 1e-9, "after tag");
        assert!((a.gravimeter + acc[k]).abs() < tol, "after k {k}");
        // Interval mean: a_k, no latency.
        assert!(
            (mean[k + 1].1.gravimeter + acc[k]).abs() < tol,
            "mean k {k}"
        );
        // Stencil-matched: tagged t_k, (a_{k−1} + a_k)/2 = the 3-point stencil of depth at t_k.
        let s = stencil[k + 1].1;
        assert!((s.gravimeter_time - (t - H)).abs() < 1e-9);
        // Position-based: f64 rounding of ~2000 m depths through /h² limits this to ~1e-10.
        assert!(
            (s.gravimeter + 0.5 * (acc[k - 1] + acc[k])).abs() < 1e-9,
            "stencil k {k}"
        );
        let second_diff = (depth[k + 1] - 2.0 * depth[k] + depth[k - 1]) / (H * H);
        assert!(
            (s.gravimeter + second_diff).abs() < 1e-8,
            "stencil vs depth k {k}"
        );
        // First-order lag: exact discrete recursion with a held input.
        if k >= 2 {
            y = e * y + (1.0 - e) * (-acc[k]);
            assert!((lag[k + 1].1.gravimeter - y).abs() < 1e-12, "lag k {k}");
        }
    }
}

#[test]
fn delay_error_is_jerk_times_delay_eq8() {
    // Constant jerk j: z̈ = a0 + j t (no jumps). Error of each mode against −z̈ at its tag.
    let j = 2e-4;
    let a0 = -1e-3;
    let big_t = H;
    for d in [0.0, 0.05, 0.1, 0.37] {
        for (mode, offset) in [
            (Sampling::BeforeCommand, d),
            (Sampling::AfterCommand, d),
            (Sampling::IntervalMean, d + big_t / 2.0),
            (Sampling::StencilMatched, d),
            (Sampling::FirstOrderLag, d + 0.35),
        ] {
            let mut p = noiseless(mode);
            p.gravimeter_delay = d;
            p.gravimeter_lag = 0.35;
            let z = |t: f64| 1900.0 + 0.1 * t + a0 * t * t / 2.0 + j * t * t * t / 6.0;
            let zd = |t: f64| 0.1 + a0 * t + j * t * t / 2.0;
            let zdd = |t: f64| a0 + j * t;
            let s = |t: f64| VehicleSample {
                t,
                x: t,
                z: z(t),
                z_dot: zd(t),
                z_ddot: zdd(t),
                ..VehicleSample::default()
            };
            let mut suite = SensorSuite::new(p, flat_world(2000.0), 1, s(0.0)).unwrap();
            // The pre-history before t = 0 is constant acceleration, not constant jerk: start
            // checking once every kernel only sees t ≥ 0 and the lag has settled.
            for k in 1..=200 {
                let t = k as f64 * H;
                suite
                    .step(
                        s(t),
                        StepStart {
                            z_ddot: zdd(t - H),
                            theta_ddot: Some(0.0),
                        },
                    )
                    .unwrap();
                if t < 10.0 {
                    continue;
                }
                let o = suite.outputs();
                let err = o.gravimeter - (-zdd(o.gravimeter_time));
                // Position-based stencil: ~1e-10 rounding at 2000 m depth (see above).
                let tol = if mode == Sampling::StencilMatched {
                    1e-9
                } else {
                    1e-12
                };
                assert!(
                    (err - j * offset).abs() < tol,
                    "{mode:?} d {d}: error {err} vs j·offset {}",
                    j * offset
                );
            }
        }
    }
}

#[test]
fn lag_timing_offset_on_a_ramp_staircase_matches_the_documented_formula() {
    // Staircase a_k = j (t_k + h/2): a ramp sampled at mid-interval. Against the stencil
    // (which reads j t_k at t_k), the lag output at t_k reads j (t_k − Δ) with
    // Δ = h/2 + h/(e^{h/T} − 1).
    let j = 1e-4;
    let tl: f64 = 0.35;
    let acc: Vec<f64> = (0..300).map(|k| j * (k as f64 * H + H / 2.0)).collect();
    let rows = staircase(Sampling::FirstOrderLag, 0.0, &acc);
    let delta = H / 2.0 + H / ((H / tl).exp() - 1.0);
    let (t, o) = rows[290];
    let offset = (-o.gravimeter) / j - t; // reads j (t − Δ)
    assert!((offset + delta).abs() < 1e-6, "offset {offset} vs −{delta}");
}

#[test]
fn lever_arm_true_viga_is_second_derivative_of_gravimeter_depth() {
    let lever = LeverArm {
        x: 0.9,
        y: 0.0,
        z: 0.35,
    };
    let mut p = noiseless(Sampling::BeforeCommand);
    p.lever = lever;
    let th = |t: f64| -0.1 + 0.05 * (0.8 * t).sin();
    let thd = |t: f64| 0.04 * (0.8 * t).cos();
    let thdd = |t: f64| -0.032 * (0.8 * t).sin();
    let z = |t: f64| 1900.0 + 0.2 * t + 0.01 * (0.3 * t).sin();
    let zd = |t: f64| 0.2 + 0.003 * (0.3 * t).cos();
    let zdd = |t: f64| -0.0009 * (0.3 * t).sin();
    let s = |t: f64| VehicleSample {
        t,
        x: t,
        z: z(t),
        z_dot: zd(t),
        z_ddot: zdd(t),
        theta: th(t),
        theta_dot: thd(t),
        theta_ddot: thdd(t),
    };
    // Gravimeter depth from the lever geometry (roll 0): z − l_x sin θ + l_z cos θ.
    // Relative to 1900 m so the finite difference is not swamped by rounding.
    let z_rel = |t: f64| 0.2 * t + 0.01 * (0.3 * t).sin();
    let zg = |t: f64| z_rel(t) - lever.x * th(t).sin() + lever.z * th(t).cos();
    let mut suite = SensorSuite::new(p, flat_world(2000.0), 1, s(0.0)).unwrap();
    let mut max_err: f64 = 0.0;
    for k in 1..=100 {
        let t = k as f64 * H;
        suite
            .step(
                s(t),
                StepStart {
                    z_ddot: zdd(t - H),
                    theta_ddot: Some(thdd(t - H)),
                },
            )
            .unwrap();
        let e = 1e-3;
        let numeric = (zg(t + e) - 2.0 * zg(t) + zg(t - e)) / (e * e);
        let viga = suite.outputs().true_viga;
        max_err = max_err.max((viga + numeric).abs());
        // The gravimeter (before-command, noiseless, no field) reads −z̈_g = VIGA.
        assert!((suite.outputs().gravimeter - viga).abs() < 1e-15);
    }
    assert!(
        max_err < 1e-8,
        "max |true_viga − (−z̈_g numeric)| = {max_err}"
    );
}

#[test]
fn sign_conventions() {
    // Free fall reads zero specific force: z̈ = g_ref + Δg ⇒ reading = −g_ref (relative),
    // i.e. reading + g_ref = 0.
    let g_ref = 9.80665;
    let mut w = flat_world(6000.0);
    w.normal = Some(NormalGradient {
        gradient: NORMAL_GRADIENT,
        reference_depth: 0.0,
    });
    w.sources.push(world::Source::Sphere(gravity::Sphere {
        centre: [50.0, 0.0, 3000.0],
        radius: 500.0,
        density_contrast: -600.0,
    }));
    let p = noiseless(Sampling::BeforeCommand);
    let field = |x: f64, z: f64| w.field([x, 0.0, z]).total();
    let mut s = VehicleSample {
        t: 0.0,
        x: 0.0,
        z: 1000.0,
        z_dot: 0.0,
        z_ddot: g_ref + field(0.0, 1000.0),
        ..VehicleSample::default()
    };
    let mut suite = SensorSuite::new(p.clone(), w.clone(), 1, s).unwrap();
    for _ in 0..20 {
        let a = s.z_ddot;
        s.t += H;
        s.x += H;
        s.z += s.z_dot * H + 0.5 * a * H * H;
        s.z_dot += a * H;
        s.z_ddot = g_ref + field(s.x, s.z);
        suite
            .step(
                s,
                StepStart {
                    z_ddot: a,
                    theta_ddot: Some(0.0),
                },
            )
            .unwrap();
        assert!((suite.outputs().gravimeter + g_ref).abs() < 1e-12);
    }
    // An upward acceleration (z̈ < 0) raises the reading.
    let base = SensorSuite::new(p.clone(), w.clone(), 1, at_rest(0.0, 0.0, 1000.0)).unwrap();
    let up = SensorSuite::new(
        p.clone(),
        w.clone(),
        1,
        VehicleSample {
            z_ddot: -0.01,
            ..at_rest(0.0, 0.0, 1000.0)
        },
    )
    .unwrap();
    let rise = up.outputs().gravimeter - base.outputs().gravimeter;
    assert!((rise - 0.01).abs() < 1e-12, "{rise}");
    // Negative Δρ below ⇒ negative anomaly; deeper in the water ⇒ larger normal term.
    assert!(base.outputs().true_anomaly < 0.0);
    let deeper = SensorSuite::new(p, w, 1, at_rest(0.0, 0.0, 1100.0)).unwrap();
    let d_normal = (deeper.outputs().gravimeter - deeper.outputs().true_anomaly)
        - (base.outputs().gravimeter - base.outputs().true_anomaly);
    assert!((d_normal - 100.0 * NORMAL_GRADIENT).abs() < 1e-12);
}

#[test]
fn after_command_with_real_vehicle_pitch_recovers_right_limit() {
    // The Vehicle gives z̈ right after the command but not θ̈; the suite fits θ̈(t_k+) from
    // θ, θ̇ at both ends. Compare with the vehicle model's exact right limit.
    use vehicle::model::{Params as VParams, State, Vehicle};
    let vp = VParams::default();
    let mut veh = Vehicle::new(
        vp,
        State {
            x: 0.0,
            z: 1900.0,
            z_dot: 0.05,
            theta: vp.theta_eq,
            theta_dot: 0.0,
        },
        0.01,
    );
    let mut p = noiseless(Sampling::AfterCommand);
    p.lever = LeverArm {
        x: 0.5,
        y: 0.0,
        z: 0.2,
    };
    let lever = p.lever;
    let sample = |v: &Vehicle, t: f64, tau: f64| {
        let d = v.accelerations(tau);
        VehicleSample {
            t,
            x: v.state.x,
            z: v.state.z,
            z_dot: v.state.z_dot,
            z_ddot: d.z_ddot,
            theta: v.state.theta,
            theta_dot: v.state.theta_dot,
            theta_ddot: d.theta_ddot,
        }
    };
    let mut suite = SensorSuite::new(p, flat_world(2500.0), 1, sample(&veh, 0.0, 0.0)).unwrap();
    let mut max_err: f64 = 0.0;
    let mut max_naive: f64 = 0.0;
    let mut left_theta_ddot = veh.accelerations(0.0).theta_ddot;
    for k in 0..300 {
        let t = k as f64 * H;
        let tau = 0.01 * (k as f64 * 0.9).sin();
        let d = veh.accelerations(tau);
        let att = kinematics::Attitude {
            theta: veh.state.theta,
            theta_dot: veh.state.theta_dot,
            theta_ddot: d.theta_ddot,
            ..Default::default()
        };
        // Exact right limit at t_k: z̈ and θ̈ just after τ_k is applied.
        let exact_right = -(d.z_ddot + lever.terms(&att).acc);
        // What ignoring the jump of θ̈ (using its left limit) would give.
        let naive_att = kinematics::Attitude {
            theta_ddot: left_theta_ddot,
            ..att
        };
        let naive = -(d.z_ddot + lever.terms(&naive_att).acc);
        let start = StepStart {
            z_ddot: d.z_ddot,
            theta_ddot: None,
        };
        veh.advance(tau, H);
        suite.step(sample(&veh, t + H, tau), start).unwrap();
        let o = suite.outputs();
        // The output at t_{k+1} is the sample tagged t_k.
        assert!((o.gravimeter_time - t).abs() < 1e-9);
        max_err = max_err.max((o.gravimeter - exact_right).abs());
        max_naive = max_naive.max((naive - exact_right).abs());
        left_theta_ddot = veh.accelerations(tau).theta_ddot;
    }
    eprintln!(
        "after_command: fitted-θ̈ max error {:.3e} mGal, ignoring the jump {:.3e} mGal",
        max_err / MGAL,
        max_naive / MGAL
    );
    assert!(max_err < 0.1 * MGAL, "max error {} mGal", max_err / MGAL);
    assert!(max_err < 0.01 * max_naive);
}
