//! Closed loop with the in-process vehicle model (eq 10), stepped like the orchestrator:
//! at tick k the vehicle applies τ_k over t_k → t_{k+1}, the sensors sample t_{k+1}, the
//! estimator-controller steps and returns τ_{k+1}.

use estimator_controller::design::{
    predict_velocity_error, second_order_overshoot, second_order_step, SENSOR_PERIOD, SIGMA_DEPTH,
    SIGMA_DVL_0, SIGMA_DVL_FRACTION,
};
use estimator_controller::model::{
    EstimatorController, Measurement, Params, DESIGN_OMEGA_N, DESIGN_ZETA,
};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use vehicle::model::{Params as VParams, State, Vehicle};

const H: f64 = SENSOR_PERIOD;

/// Test-local sensor noise (the SensorSuite crate is not a dependency): white Gaussian,
/// depth 1σ = 24 ppb · 4000 m, DVL 1σ = 0.2 cm/s + 0.4 % of |v|.
struct Noise {
    rng: Xoshiro256PlusPlus,
    on: bool,
}

impl Noise {
    fn new(seed: u64, on: bool) -> Self {
        Noise {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            on,
        }
    }
    fn sample(&mut self, s: &State) -> Measurement {
        if !self.on {
            return Measurement {
                depth: s.z,
                dvl_velocity: s.z_dot,
            };
        }
        let nz: f64 = StandardNormal.sample(&mut self.rng);
        let nv: f64 = StandardNormal.sample(&mut self.rng);
        Measurement {
            depth: s.z + SIGMA_DEPTH * nz,
            dvl_velocity: s.z_dot + (SIGMA_DVL_0 + SIGMA_DVL_FRACTION * s.z_dot.abs()) * nv,
        }
    }
}

struct Record {
    t: f64,
    z: f64,
    v: f64,
    depth: f64,
    dvl: f64,
    z_est: f64,
    v_est: f64,
    tau: f64,
}

fn run(
    params: Params,
    z0: f64,
    goal: impl Fn(f64) -> f64,
    ticks: usize,
    noise: &mut Noise,
) -> Vec<Record> {
    let mut veh = Vehicle::new(
        VParams::default(),
        State {
            z: z0,
            ..State::default()
        },
        0.01,
    );
    let m0 = noise.sample(&veh.state);
    let (mut ec, out0) = EstimatorController::new(params, m0, goal(0.0)).unwrap();
    let mut tau = out0.tau;
    let mut rec = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t1 = (k + 1) as f64 * H;
        veh.advance(tau, H);
        let m = noise.sample(&veh.state);
        let out = ec.step(m, goal(t1), H).unwrap();
        tau = out.tau;
        rec.push(Record {
            t: t1,
            z: veh.state.z,
            v: veh.state.z_dot,
            depth: m.depth,
            dvl: m.dvl_velocity,
            z_est: out.z_est,
            v_est: out.v_est,
            tau,
        });
    }
    rec
}

/// Overshoot (fraction) and 2 % settling time of a normalised response y(t), t from the step.
fn overshoot_and_settling(t: &[f64], y: &[f64]) -> (f64, f64) {
    let over = y.iter().cloned().fold(f64::MIN, f64::max) - 1.0;
    let last_out = t
        .iter()
        .zip(y)
        .filter(|(_, y)| (*y - 1.0).abs() > 0.02)
        .map(|(t, _)| *t)
        .fold(0.0, f64::max);
    (over, last_out)
}

/// Returns (overshoot, settling time, design overshoot, design settling time).
fn step_response(estimator_enabled: bool, amp: f64) -> (f64, f64, f64, f64) {
    let params = Params {
        estimator_enabled,
        ..Params::default()
    };
    // Settle at 100 m, then step the goal by `amp`.
    let t_step = 400.0;
    let ticks = 8000;
    let rec = run(
        params,
        100.0,
        |t| {
            if t >= t_step - 1e-9 {
                100.0 + amp
            } else {
                100.0
            }
        },
        ticks,
        &mut Noise::new(0, false),
    );
    let before = rec.iter().rev().find(|r| r.t < t_step - 1e-9).unwrap().z;
    let after = rec.last().unwrap().z;
    // The command at t_step is computed from the new goal and applied from t_step on.
    let (t, y): (Vec<f64>, Vec<f64>) = rec
        .iter()
        .filter(|r| r.t >= t_step - 1e-9)
        .map(|r| (r.t - t_step, (r.z - before) / (after - before)))
        .unzip();
    let (over, ts) = overshoot_and_settling(&t, &y);
    let yd: Vec<f64> = t
        .iter()
        .map(|&t| second_order_step(DESIGN_OMEGA_N, DESIGN_ZETA, t))
        .collect();
    let (over_d, ts_d) = overshoot_and_settling(&t, &yd);
    assert!(
        ((over_d - second_order_overshoot(DESIGN_ZETA)) / over_d).abs() < 1e-3,
        "design overshoot {over_d}"
    );
    println!(
        "estimator {estimator_enabled}, step {amp} m: overshoot {over:.5} (design {over_d:.5}), settling {ts:.2} s (design {ts_d:.2} s), steady offset {:.5} m",
        after - (100.0 + amp)
    );
    (over, ts, over_d, ts_d)
}

fn check_design(estimator_enabled: bool) {
    // 1 cm: small enough that the quadratic drag (zero slope at ż = 0) is negligible, so the
    // linearised design applies.
    let (over, ts, over_d, ts_d) = step_response(estimator_enabled, 0.01);
    assert!(
        ((over - over_d) / over_d).abs() < 0.10,
        "overshoot {over} vs {over_d}"
    );
    assert!(((ts - ts_d) / ts_d).abs() < 0.10, "settling {ts} vs {ts_d}");
    // Larger steps: the quadratic drag adds damping, so the overshoot falls with amplitude.
    let (over_10cm, ..) = step_response(estimator_enabled, 0.1);
    let (over_1m, ..) = step_response(estimator_enabled, 1.0);
    assert!(
        over_1m < over_10cm && over_10cm < over,
        "{over_1m} {over_10cm} {over}"
    );
}

#[test]
fn step_response_matches_second_order_design_with_estimator() {
    check_design(true);
}

#[test]
fn step_response_matches_second_order_design_raw_measurements() {
    check_design(false);
}

#[test]
fn steady_state_offset_is_buoyancy_over_c1() {
    // PD without integral action: at rest C1 (z_goal − z) + C2·v_est = −γ (true buoyancy).
    let params = Params {
        estimator_enabled: false,
        ..Params::default()
    };
    let rec = run(params, 100.0, |_| 100.0, 4000, &mut Noise::new(0, false));
    let z = rec.last().unwrap().z;
    let expected = 100.0 + VParams::default().gamma / params.c1;
    assert!((z - expected).abs() < 1e-9, "{z} vs {expected}");
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (s / n as f64).sqrt()
}

#[test]
fn estimator_reduces_velocity_error_by_the_predicted_factor() {
    let params = Params::default();
    let pred = predict_velocity_error(&params, SIGMA_DVL_0, H);
    let rec = run(
        params,
        100.0,
        |_| 100.0,
        32_000,
        &mut Noise::new(0x5eed, true),
    );
    let tail = &rec[2000..]; // 200 s settling, then 3000 s of statistics
    let e_est = rms(tail.iter().map(|r| r.v_est - r.v));
    let e_raw = rms(tail.iter().map(|r| r.dvl - r.v));
    let factor = e_raw / e_est;
    let mean_err = tail.iter().map(|r| r.v_est - r.v).sum::<f64>() / tail.len() as f64;
    println!(
        "raw {e_raw:.4e} m/s, estimated {e_est:.4e} m/s, factor {factor:.3} (predicted {:.3}); bias {mean_err:.3e} (predicted {:.3e})",
        pred.improvement, pred.bias
    );
    assert!(((factor - pred.improvement) / pred.improvement).abs() < 0.10);
    assert!(((mean_err - pred.bias) / pred.bias).abs() < 0.10);
    // The controller's command noise falls with it (the paper's point about navigation noise).
    let raw_params = Params {
        estimator_enabled: false,
        ..params
    };
    let rec_raw = run(
        raw_params,
        100.0,
        |_| 100.0,
        32_000,
        &mut Noise::new(0x5eed, true),
    );
    let tau_mean = |r: &[Record]| r.iter().map(|r| r.tau).sum::<f64>() / r.len() as f64;
    let (m1, m2) = (tau_mean(tail), tau_mean(&rec_raw[2000..]));
    let sd_est = rms(tail.iter().map(|r| r.tau - m1));
    let sd_raw = rms(rec_raw[2000..].iter().map(|r| r.tau - m2));
    println!("tau sd: estimator {sd_est:.3e}, raw {sd_raw:.3e} m/s^2");
    assert!(sd_est < sd_raw / 2.0);
}

#[test]
fn disabled_estimator_outputs_equal_raw_measurements_in_the_loop() {
    let params = Params {
        estimator_enabled: false,
        ..Params::default()
    };
    let goal = |t: f64| 100.0 + (t / 50.0).sin();
    let rec = run(params, 100.0, goal, 3000, &mut Noise::new(7, true));
    for r in &rec {
        assert_eq!((r.z_est, r.v_est), (r.depth, r.dvl));
        let tau = params.pd(goal(r.t), r.depth, r.dvl);
        assert_eq!(r.tau, tau.clamp(-params.tau_max, params.tau_max));
        // the noise is really there
        assert!(r.dvl != r.v && r.depth != r.z);
    }
}

#[test]
fn tau_max_leaves_room_for_the_planner_speeds() {
    // docs: terminal heave speed at tau_max ≈ 0.52 m/s; |v| = 0.3 m/s (planner v_max) needs ≈ 0.10 m/s².
    let vp = VParams::default();
    let tau_max = Params::default().tau_max;
    let v_term = vp.terminal_velocity(tau_max);
    assert!((v_term - 0.52).abs() < 0.01, "{v_term}");
    let tau_03 = -(vp.alpha * 0.3 * 0.3 + vp.beta * 0.3 + vp.gamma);
    assert!(
        tau_03 < 0.5 * tau_max && (tau_03 - 0.10).abs() < 0.01,
        "{tau_03}"
    );
}
