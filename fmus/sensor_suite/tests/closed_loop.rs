//! The suite in a closed loop with the real Vehicle model and a held PD command: how each
//! gravimeter sampling mode interacts with the 3-point depth stencil (eq 6) when the
//! acceleration jumps at every communication point. Noiseless, lever arm 0.

use sensor_suite::model::kinematics::LeverArm;
use sensor_suite::model::seafloor::Profile;
use sensor_suite::model::world::{NormalGradient, World};
use sensor_suite::model::{
    Sampling, SensorParams, SensorSuite, StepStart, VehicleSample, NORMAL_GRADIENT,
};
use vehicle::model::{Params, State, Vehicle};

const H: f64 = 0.1;
const MGAL: f64 = 1e-5;

/// Per tick k (t_k = k·H): true depth, truth g (normal term; no sources), the jump of z̈ at
/// t_k; per output after step k−1: the gravimeter and its tag.
struct Run {
    depth: Vec<f64>,
    truth: Vec<f64>,
    jump: Vec<f64>,
    grav: Vec<f64>,
    tag: Vec<f64>,
}

fn run(mode: Sampling, n: usize) -> Run {
    let params = SensorParams {
        sample_rate: 10.0,
        gravimeter_sigma: 0.0,
        gravimeter_delay: 0.0,
        gravimeter_sampling: mode,
        gravimeter_lag: 0.5,
        lever: LeverArm {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        depth_sigma: 0.0,
        dvl_sigma: 0.0,
        dvl_fraction: 0.0,
        dvl_fraction_of_speed: true,
        altitude_sigma: 0.0,
        attitude_sigma: 0.0,
        rate_sigma: 0.0,
    };
    let world = World {
        seafloor: Profile::new(vec![-1e4, 1e5], vec![2000.0, 2000.0]).unwrap(),
        sources: vec![],
        track_y: 0.0,
        normal: Some(NormalGradient {
            gradient: NORMAL_GRADIENT,
            reference_depth: 0.0,
        }),
        relief: None,
    };
    let vp = Params::default();
    let mut veh = Vehicle::new(
        vp,
        State {
            z: 1900.0,
            theta: vp.theta_eq,
            ..State::default()
        },
        0.01,
    );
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
    let mut suite = SensorSuite::new(params, world, 3, sample(&veh, 0.0, 0.0)).unwrap();
    let mut r = Run {
        depth: vec![],
        truth: vec![],
        jump: vec![],
        grav: vec![suite.outputs().gravimeter],
        tag: vec![suite.outputs().gravimeter_time],
    };
    let mut tau_prev = 0.0;
    for k in 0..n {
        let t = k as f64 * H;
        // PD on the true state towards a slowly varying goal, held over the step.
        let goal = 1900.0 + 10.0 * (2.0 * std::f64::consts::PI * t / 100.0).sin();
        let tau = 0.05 * (goal - veh.state.z) - 0.5 * veh.state.z_dot - vp.gamma;
        let left = veh.accelerations(tau_prev).z_ddot;
        let right = veh.accelerations(tau).z_ddot;
        r.depth.push(veh.state.z);
        r.truth.push(NORMAL_GRADIENT * veh.state.z);
        r.jump.push(right - left);
        veh.advance(tau, H);
        tau_prev = tau;
        let start = StepStart {
            z_ddot: right,
            theta_ddot: None,
        };
        suite.step(sample(&veh, t + H, tau), start).unwrap();
        r.grav.push(suite.outputs().gravimeter);
        r.tag.push(suite.outputs().gravimeter_time);
    }
    r
}

/// g recovered at each tag with the centred 3-point stencil of the (noiseless) depth, minus
/// the truth at the tag: (rms error, rms of the half jump at the tag) in mGal.
fn recovery_error(r: &Run) -> (f64, f64) {
    let (mut se, mut sj, mut n) = (0.0, 0.0, 0.0);
    for (g_meas, tag) in r.grav.iter().zip(&r.tag) {
        let j = (tag / H).round() as usize;
        assert!((j as f64 * H - tag).abs() < 1e-9);
        // Skip the start-up and the last tick (no stencil).
        if !(1000..r.depth.len() - 1).contains(&j) {
            continue;
        }
        let stencil = (r.depth[j + 1] - 2.0 * r.depth[j] + r.depth[j - 1]) / (H * H);
        // g = g_measured − VIGA with VIGA = −z̈ from the stencil.
        let g = g_meas + stencil;
        se += (g - r.truth[j]).powi(2);
        sj += (0.5 * r.jump[j]).powi(2);
        n += 1.0;
    }
    ((se / n).sqrt() / MGAL, (sj / n).sqrt() / MGAL)
}

#[test]
fn sampling_mode_decides_how_the_stencil_cancels_the_acceleration() {
    let n = 4000;
    let mut report = Vec::new();
    for mode in [
        Sampling::BeforeCommand,
        Sampling::AfterCommand,
        Sampling::IntervalMean,
        Sampling::FirstOrderLag,
        Sampling::StencilMatched,
    ] {
        let (err, half_jump) = recovery_error(&run(mode, n));
        eprintln!("{mode:?}: rms recovery error {err:.5} mGal (rms half jump {half_jump:.5} mGal)");
        report.push((mode, err, half_jump));
    }
    let get = |m: Sampling| {
        report
            .iter()
            .find(|r| r.0 == m)
            .map(|r| (r.1, r.2))
            .unwrap()
    };
    // The stencil-matched kernel cancels the real acceleration: only field-averaging and
    // rounding remain.
    let (stencil, half_jump) = get(Sampling::StencilMatched);
    assert!(stencil < 1e-3, "stencil_matched error {stencil} mGal");
    assert!(half_jump > 100.0 * stencil);
    // The instantaneous modes read one edge of the sawtooth that a held command and the
    // drag make of z̈: they are off by half the jump at each command.
    for m in [Sampling::BeforeCommand, Sampling::AfterCommand] {
        let (e, hj) = get(m);
        assert!((e / hj - 1.0).abs() < 0.05, "{m:?}: {e} vs half jump {hj}");
    }
    // The interval mean averages the tooth: only its −T/2 offset on the trend remains,
    // far below the half jump but far above the matched kernel.
    let (mean, hj) = get(Sampling::IntervalMean);
    assert!(
        mean < 0.3 * hj && mean > 100.0 * stencil,
        "interval_mean {mean}"
    );
    // A lag of 0.5 s adds its delay to that offset.
    let (lag, _) = get(Sampling::FirstOrderLag);
    assert!(lag > mean, "lag {lag} vs mean {mean}");
}
