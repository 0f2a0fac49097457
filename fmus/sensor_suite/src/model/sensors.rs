//! The sensors and how they sample the vehicle's motion.
//!
//! The suite keeps a short history of communication intervals. Each interval holds the
//! Vehicle's values at both ends (with the acceleration's right limit at the start, just
//! after the command, and its left limit at the end, before the next command), from which
//! the motion inside is reconstructed ([`Channel`]). Sensors sample at `t_start + n / rate`;
//! the outputs hold the latest sample.
//!
//! Gravimeter reading (relative to normal gravity at the reference depth, SI, positive =
//! stronger downward specific force):
//! `f = normal(z_g) + anomaly(r_g) − z̈_g`, through the sampling kernel of
//! [`Sampling`], taken `gravimeter_delay` seconds late, plus white noise. `z_g` is the depth of
//! the gravimeter: centre of motion plus the lever arm ([`LeverArm`], eq 3). VIGA = −z̈_g
//! (`docs/conventions.md`), so `f = g − VIGA` as in eq 2.

use super::kinematics::{Attitude, Channel, LeverArm, LeverTerms};
use drape_world::rng::NoiseStream;
use drape_world::seafloor::SeafloorError;
use drape_world::world::{Field, World};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use thiserror::Error;

/// How the gravimeter turns the (jumping) acceleration into one sample at nominal time τ.
/// T = 1/sample_rate, d = gravimeter_delay. Timing offsets are documented in
/// `docs/sensor-suite.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sampling {
    /// Instantaneous at τ − d, left limit: at a communication point, the acceleration under
    /// the old command, before the new one is applied. Causal, no latency.
    BeforeCommand = 1,
    /// Instantaneous at τ − d, right limit: just after the new command. At a communication
    /// point this is only known one step later, so the sample tagged τ is output one sample
    /// late (`gravimeter_time` = τ lags the output time by 1/rate).
    AfterCommand = 2,
    /// Mean over the preceding sample interval [τ − d − T, τ − d] (an integrating
    /// instrument): exact from the change in ż_g. Causal, no latency.
    IntervalMean = 3,
    /// First-order instrument lag of time constant `gravimeter_lag` applied to the
    /// instantaneous specific force, read at τ − d. Causal, no latency.
    FirstOrderLag = 4,
    /// Triangular (hat) weighting over [τ − d − T, τ − d + T], the Peano kernel of the
    /// centred 3-point stencil: with d = 0 its acceleration equals the stencil of the true
    /// gravimeter depth exactly (zero timing offset). Needs the next interval: output one
    /// sample late, like `AfterCommand`.
    StencilMatched = 5,
}

impl Sampling {
    /// From the FMI enumeration value (1-based).
    pub fn from_index(i: i32) -> Option<Sampling> {
        match i {
            1 => Some(Sampling::BeforeCommand),
            2 => Some(Sampling::AfterCommand),
            3 => Some(Sampling::IntervalMean),
            4 => Some(Sampling::FirstOrderLag),
            5 => Some(Sampling::StencilMatched),
            _ => None,
        }
    }
}

/// Sensor parameters (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorParams {
    /// Sample rate of every sensor, Hz.
    pub sample_rate: f64,
    /// Gravimeter white noise, 1σ, m/s².
    pub gravimeter_sigma: f64,
    /// Gravimeter lag behind the depth sensor, s (eq 8).
    pub gravimeter_delay: f64,
    pub gravimeter_sampling: Sampling,
    /// Time constant of [`Sampling::FirstOrderLag`], s.
    pub gravimeter_lag: f64,
    pub lever: LeverArm,
    /// Depth noise 1σ, m.
    pub depth_sigma: f64,
    /// DVL velocity noise, fixed part 1σ, m/s.
    pub dvl_sigma: f64,
    /// DVL velocity noise, proportional part (fraction of the velocity).
    pub dvl_fraction: f64,
    /// The proportional part scales with the speed over ground √(u² + ż²) (true) or with |ż|.
    pub dvl_fraction_of_speed: bool,
    /// DVL altitude noise 1σ, m.
    pub altitude_sigma: f64,
    /// PHINS pitch and roll noise 1σ, rad.
    pub attitude_sigma: f64,
    /// PHINS pitch-rate and roll-rate noise 1σ, rad/s.
    pub rate_sigma: f64,
}

/// Depth-sensor noise of §IV-A: 24 parts per billion of a 4000 m full-scale range.
pub const DEFAULT_DEPTH_PPB: f64 = 24.0;
pub const DEFAULT_DEPTH_RANGE: f64 = 4000.0;

const DEG: f64 = std::f64::consts::PI / 180.0;

impl SensorParams {
    /// The sensors of §IV-A at 10 Hz: gravimeter 0.1 mGal, Paroscientific depth 24 ppb of
    /// 4000 m, DVL 0.2 cm/s + 0.4 %, altitude 2 cm, PHINS 0.01° and 0.001°/s; lever arm
    /// 0.5 m forward, 0.2 m down; interval-mean sampling without delay. The FMU's start
    /// values are these.
    pub const DEFAULT: SensorParams = SensorParams {
        sample_rate: 10.0,
        gravimeter_sigma: 1e-6,
        gravimeter_delay: 0.0,
        gravimeter_sampling: Sampling::IntervalMean,
        gravimeter_lag: 1.0,
        lever: LeverArm {
            x: 0.5,
            y: 0.0,
            z: 0.2,
        },
        depth_sigma: DEFAULT_DEPTH_PPB * 1e-9 * DEFAULT_DEPTH_RANGE,
        dvl_sigma: 0.002,
        dvl_fraction: 0.004,
        dvl_fraction_of_speed: true,
        altitude_sigma: 0.02,
        attitude_sigma: 0.01 * DEG,
        rate_sigma: 0.001 * DEG,
    };
}

/// The parameters with the two values every sample needs, derived once: the sample period
/// and the time tolerance. Saved as the bare [`SensorParams`] (the state's format) and
/// derived again when restored, so they cannot disagree with the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "SensorParams", into = "SensorParams")]
struct Timed {
    p: SensorParams,
    /// [`SensorParams::period`], s.
    period: f64,
    /// Times closer than this are the same instant, s.
    eps: f64,
}

impl From<SensorParams> for Timed {
    fn from(p: SensorParams) -> Timed {
        let period = p.period();
        Timed {
            p,
            period,
            eps: 1e-6 * period,
        }
    }
}

impl From<Timed> for SensorParams {
    fn from(t: Timed) -> SensorParams {
        t.p
    }
}

impl std::ops::Deref for Timed {
    type Target = SensorParams;
    fn deref(&self) -> &SensorParams {
        &self.p
    }
}

/// Errors of the sensor model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SensorError {
    #[error("{name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    #[error("input {name} = {value} is not finite")]
    Input { name: &'static str, value: f64 },
    #[error("step from t = {got} s does not continue from t = {expected} s")]
    NonContiguous { expected: f64, got: f64 },
    #[error("step end t = {end} s is not after t = {start} s")]
    EmptyStep { start: f64, end: f64 },
    #[error(transparent)]
    Seafloor(#[from] SeafloorError),
}

impl SensorParams {
    /// Check every parameter; the error names it.
    pub fn validate(&self) -> Result<(), SensorError> {
        let bad = |name: &'static str, reason: &str| SensorError::Parameter {
            name,
            reason: reason.to_string(),
        };
        let nonneg = [
            ("gravimeter_sigma", self.gravimeter_sigma),
            ("gravimeter_delay", self.gravimeter_delay),
            ("depth_sigma", self.depth_sigma),
            ("dvl_sigma", self.dvl_sigma),
            ("dvl_fraction", self.dvl_fraction),
            ("altitude_sigma", self.altitude_sigma),
            ("attitude_sigma", self.attitude_sigma),
            ("rate_sigma", self.rate_sigma),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(name, "must be finite and ≥ 0"));
            }
        }
        if !(self.sample_rate.is_finite() && self.sample_rate > 0.0) {
            return Err(bad("sample_rate", "must be finite and > 0"));
        }
        if !(self.gravimeter_lag.is_finite() && self.gravimeter_lag > 0.0) {
            return Err(bad("gravimeter_lag", "must be finite and > 0"));
        }
        for (name, v) in [
            ("lever_x", self.lever.x),
            ("lever_y", self.lever.y),
            ("lever_z", self.lever.z),
        ] {
            if !v.is_finite() {
                return Err(bad(name, "must be finite"));
            }
        }
        Ok(())
    }

    /// Sample period, s.
    pub fn period(&self) -> f64 {
        1.0 / self.sample_rate
    }
}

/// The Vehicle's values at one communication point. Accelerations are the left limits
/// (under the command held in the step that ended here).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleSample {
    pub t: f64,
    pub x: f64,
    pub z: f64,
    pub z_dot: f64,
    pub z_ddot: f64,
    pub theta: f64,
    pub theta_dot: f64,
    pub theta_ddot: f64,
}

/// Right limits at the start of a step, just after the new command was applied.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepStart {
    /// z̈(t_k+), the Vehicle's `z_ddot_start`.
    pub z_ddot: f64,
    /// θ̈(t_k+) if known; `None` fits it from θ, θ̇ at both ends ([`Channel::fit_start`]).
    pub theta_ddot: Option<f64>,
}

/// Every output of the suite (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Outputs {
    pub gravimeter: f64,
    /// Nominal time tag of the sample now in `gravimeter`, s.
    pub gravimeter_time: f64,
    /// The VIGA (−z̈_g through the sampling kernel) contained in `gravimeter`, m/s².
    pub gravimeter_viga: f64,
    pub depth: f64,
    pub dvl_velocity: f64,
    pub altitude: f64,
    pub pitch: f64,
    pub pitch_rate: f64,
    pub roll: f64,
    pub roll_rate: f64,
    /// Anomaly (sources + relief, no normal gradient) at the gravimeter, now.
    pub true_anomaly: f64,
    pub true_seafloor_depth: f64,
    pub true_altitude: f64,
    /// −z̈_g now (left limit, under the command held in the last step).
    pub true_viga: f64,
}

/// Number of sub-intervals of the exact first-order-lag update inside one interval.
const LAG_NODES: usize = 8;

type LagNodes = [[f64; 4]; LAG_NODES + 1];

/// The lag nodes of the last pruned interval, for the next interval to fill: a cache, not
/// state (not saved, and equal whatever it holds).
#[derive(Debug, Clone, Default)]
struct SpareLag(Option<Box<LagNodes>>);

impl PartialEq for SpareLag {
    fn eq(&self, _: &SpareLag) -> bool {
        true
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Interval {
    t0: f64,
    t1: f64,
    x0: f64,
    x1: f64,
    z: Channel,
    th: Channel,
    field0: Field,
    field1: Field,
    /// The gravimeter at the interval's end (s = 1), evaluated once when the interval is
    /// made: every sample at a communication point reads it.
    end: Point,
    /// Lag mode: (input u, lagged u, input VIGA, lagged VIGA) at LAG_NODES + 1 nodes.
    /// Boxed so the interval copied into the history each step is small in the other modes;
    /// the box of a pruned interval is reused ([`SpareLag`]): no allocation per step.
    lag: Option<Box<LagNodes>>,
}

#[derive(Debug, Clone, Copy)]
enum Side {
    Left,
    Right,
}

/// The gravimeter's kinematics and field at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct Point {
    x: f64,
    z: f64,
    z_dot: f64,
    zg: f64,
    zg_dot: f64,
    zg_ddot: f64,
    theta: f64,
    theta_dot: f64,
    field: Field,
    speed: f64,
}

fn lerp(a: f64, b: f64, s: f64) -> f64 {
    a + (b - a) * s
}

fn lerp_field(a: &Field, b: &Field, s: f64) -> Field {
    Field {
        anomaly: lerp(a.anomaly, b.anomaly, s),
        normal: lerp(a.normal, b.normal, s),
    }
}

/// Exact first-order lag T y' = u − y over δ with u linear from u0 to u1.
fn lag_update(y0: f64, u0: f64, u1: f64, delta: f64, tau: f64) -> f64 {
    if delta <= 0.0 {
        return y0;
    }
    let beta = (u1 - u0) / delta;
    let e = (-delta / tau).exp();
    u1 - tau * beta + (y0 - u0 + tau * beta) * e
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Streams {
    gravimeter: NoiseStream,
    depth: NoiseStream,
    dvl_velocity: NoiseStream,
    altitude: NoiseStream,
    pitch: NoiseStream,
    pitch_rate: NoiseStream,
    roll: NoiseStream,
    roll_rate: NoiseStream,
}

impl Streams {
    fn new(seed: u64) -> Streams {
        Streams {
            gravimeter: NoiseStream::new(seed, "gravimeter"),
            depth: NoiseStream::new(seed, "depth"),
            dvl_velocity: NoiseStream::new(seed, "dvl_velocity"),
            altitude: NoiseStream::new(seed, "altitude"),
            pitch: NoiseStream::new(seed, "pitch"),
            pitch_rate: NoiseStream::new(seed, "pitch_rate"),
            roll: NoiseStream::new(seed, "roll"),
            roll_rate: NoiseStream::new(seed, "roll_rate"),
        }
    }
}

/// The sensor suite: world + sensors + history + noise state. `Clone + Serialize` so the
/// whole state (RNG included) can be saved and restored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorSuite {
    params: Timed,
    world: World,
    t_start: f64,
    t_now: f64,
    last: VehicleSample,
    history: VecDeque<Interval>,
    n_grav: u64,
    n_other: u64,
    lag_now: [f64; 2],
    streams: Streams,
    out: Outputs,
    /// The seafloor segment of the last depth query ([`World::seafloor_depth_near`]).
    sea_hint: usize,
    /// The last depth query that succeeded, (x, depth): the depth and the truth outputs ask
    /// for the same x in most steps.
    sea_last: Option<(f64, f64)>,
    #[serde(skip)]
    spare_lag: SpareLag,
}

impl SensorSuite {
    /// Start at `initial.t` with the Vehicle's initial values; computes the initial outputs.
    /// Before `initial.t` the vehicle is taken to have moved with constant acceleration
    /// (and the field to be constant), so every kernel has a defined history.
    pub fn new(
        params: SensorParams,
        world: World,
        seed: u64,
        initial: VehicleSample,
    ) -> Result<SensorSuite, SensorError> {
        params.validate()?;
        check_sample(&initial)?;
        let big_h = params.gravimeter_delay + 3.0 * params.period() + 1.0;
        let s = initial;
        let z = Channel {
            q0: s.z - s.z_dot * big_h + 0.5 * s.z_ddot * big_h * big_h,
            q1: s.z,
            v0: s.z_dot - s.z_ddot * big_h,
            v1: s.z_dot,
            a0: s.z_ddot,
            a1: s.z_ddot,
        };
        let th = Channel {
            q0: s.theta - s.theta_dot * big_h + 0.5 * s.theta_ddot * big_h * big_h,
            q1: s.theta,
            v0: s.theta_dot - s.theta_ddot * big_h,
            v1: s.theta_dot,
            a0: s.theta_ddot,
            a1: s.theta_ddot,
        };
        let lever = params
            .lever
            .terms(&attitude(s.theta, s.theta_dot, s.theta_ddot));
        let field = world.field(gravimeter_position(&world, s.x, s.z, &lever));
        let zg_ddot = s.z_ddot + lever.acc;
        let u = field.total() - zg_ddot;
        let mut iv = Interval {
            t0: s.t - big_h,
            t1: s.t,
            x0: s.x,
            x1: s.x,
            z,
            th,
            field0: field,
            field1: field,
            end: Point::default(),
            lag: None,
        };
        iv.end = end_point(&iv, &lever);
        if params.gravimeter_sampling == Sampling::FirstOrderLag {
            iv.lag = Some(Box::new([[u, u, -zg_ddot, -zg_ddot]; LAG_NODES + 1]));
        }
        let mut suite = SensorSuite {
            params: Timed::from(params),
            world,
            t_start: s.t,
            t_now: s.t,
            last: s,
            history: VecDeque::from([iv]),
            n_grav: 0,
            n_other: 0,
            lag_now: [u, -zg_ddot],
            streams: Streams::new(seed),
            out: Outputs::default(),
            sea_hint: 0,
            sea_last: None,
            spare_lag: SpareLag::default(),
        };
        suite.emit()?;
        if suite.n_grav == 0 {
            // Latency modes: until their first sample exists, show the instantaneous
            // (before-command) reading at t_start.
            let p = suite.point(s.t, Side::Left);
            let noise = suite
                .streams
                .gravimeter
                .normal(suite.params.gravimeter_sigma);
            suite.out.gravimeter = p.field.total() - p.zg_ddot + noise;
            suite.out.gravimeter_viga = -p.zg_ddot;
            suite.out.gravimeter_time = s.t;
        }
        suite.truth(&lever, field)?;
        Ok(suite)
    }

    /// The current outputs.
    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params.p
    }

    /// Sample period of every sensor, s ([`SensorParams::period`], derived once).
    pub fn period(&self) -> f64 {
        self.params.period
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t_now
    }

    /// Shift every stored time by `dt` (used when a host starts at t ≠ 0 after the suite was
    /// built at t = 0); the physics is time-invariant, so nothing else changes.
    pub fn shift_time(&mut self, dt: f64) {
        self.t_start += dt;
        self.t_now += dt;
        self.last.t += dt;
        self.out.gravimeter_time += dt;
        let lever = self.params.lever;
        for iv in self.history.iter_mut() {
            iv.t0 += dt;
            iv.t1 += dt;
            // The end point's speed divides by the shifted t1 − t0: evaluate it again.
            iv.end = point_with(iv, 1.0, |a| lever.terms(a));
        }
    }

    /// Whether any step has been taken.
    pub fn has_stepped(&self) -> bool {
        self.t_now > self.t_start
    }

    /// Advance to `end.t` with the Vehicle's values there and the right limits `start` at
    /// the beginning of the step.
    pub fn step(&mut self, end: VehicleSample, start: StepStart) -> Result<(), SensorError> {
        check_sample(&end)?;
        if !start.z_ddot.is_finite() {
            return Err(SensorError::Input {
                name: "z_ddot_start",
                value: start.z_ddot,
            });
        }
        let (t0, t1) = (self.t_now, end.t);
        if t1 <= t0 {
            return Err(SensorError::EmptyStep { start: t0, end: t1 });
        }
        let h = t1 - t0;
        let prev = self.last;
        // Stored first (nothing below reads them before `emit`): written after the field's
        // long computation, the wider reloads in `emit` and `truth` would wait for them.
        self.t_now = t1;
        self.last = end;
        let z = Channel {
            q0: prev.z,
            q1: end.z,
            v0: prev.z_dot,
            v1: end.z_dot,
            a0: start.z_ddot,
            a1: end.z_ddot,
        };
        let th = match start.theta_ddot {
            Some(a0) if a0.is_finite() => Channel {
                q0: prev.theta,
                q1: end.theta,
                v0: prev.theta_dot,
                v1: end.theta_dot,
                a0,
                a1: end.theta_ddot,
            },
            _ => Channel::fit_start(
                prev.theta,
                end.theta,
                prev.theta_dot,
                end.theta_dot,
                end.theta_ddot,
                h,
            ),
        };
        let lever = self
            .params
            .lever
            .terms(&attitude(end.theta, end.theta_dot, end.theta_ddot));
        let field1 = self
            .world
            .field(gravimeter_position(&self.world, end.x, end.z, &lever));
        let field0 = self.history.back().map(|iv| iv.field1).unwrap_or(field1);
        let mut iv = Interval {
            t0,
            t1,
            x0: prev.x,
            x1: end.x,
            z,
            th,
            field0,
            field1,
            end: Point::default(),
            lag: None,
        };
        iv.end = end_point(&iv, &lever);
        if self.params.gravimeter_sampling == Sampling::FirstOrderLag {
            iv.lag = Some(self.boxed_lag_nodes(&iv, h));
        }
        self.history.push_back(iv);
        self.emit()?;
        self.prune();
        // `end` is now `self.last`: its lever terms and field are the ones just computed.
        self.truth(&lever, field1)
    }

    /// [`Self::lag_nodes`] in the spare box when there is one.
    fn boxed_lag_nodes(&mut self, iv: &Interval, h: f64) -> Box<LagNodes> {
        let nodes = self.lag_nodes(iv, h);
        match self.spare_lag.0.take() {
            Some(mut b) => {
                *b = nodes;
                b
            }
            None => Box::new(nodes),
        }
    }

    /// Lag mode: the nodes of the new interval `iv` (of length `h`), advancing the lagged
    /// state `lag_now` to its end.
    fn lag_nodes(&mut self, iv: &Interval, h: f64) -> LagNodes {
        let tau = self.params.gravimeter_lag;
        let mut nodes = [[0.0; 4]; LAG_NODES + 1];
        let (mut y, mut yv) = (self.lag_now[0], self.lag_now[1]);
        let mut prev_u: Option<(f64, f64)> = None;
        for (j, node) in nodes.iter_mut().enumerate() {
            let s = j as f64 / LAG_NODES as f64;
            let p = eval_point(&self.params.lever, iv, s);
            let u = p.field.total() - p.zg_ddot;
            let v = -p.zg_ddot;
            if let Some((u0, v0)) = prev_u {
                let delta = h / LAG_NODES as f64;
                y = lag_update(y, u0, u, delta, tau);
                yv = lag_update(yv, v0, v, delta, tau);
            }
            *node = [u, y, v, yv];
            prev_u = Some((u, v));
        }
        self.lag_now = [y, yv];
        nodes
    }

    /// The seafloor depth at `x`: the last answer again for the same x (same bits), else
    /// from the hinted segment.
    fn seafloor_depth(&mut self, x: f64) -> Result<f64, SensorError> {
        if let Some((lx, d)) = self.sea_last {
            if lx.to_bits() == x.to_bits() {
                return Ok(d);
            }
        }
        let d = self.world.seafloor_depth_near(x, &mut self.sea_hint)?;
        self.sea_last = Some((x, d));
        Ok(d)
    }

    fn eps(&self) -> f64 {
        self.params.eps
    }

    /// Find the interval containing `t` (on the given side at an interval boundary) and the
    /// fraction inside it; clamps to the stored history.
    #[inline]
    fn locate(&self, t: f64, side: Side) -> (&Interval, f64) {
        if let Side::Left = side {
            if let Some(iv) = self.end_of_recent(t) {
                return (iv, 1.0);
            }
        }
        self.locate_scan(t, side)
    }

    /// The interval of one of the two newest whose end `t` is (left side), when the scan of
    /// [`Self::locate_scan`] would find it and snap `t` to its end; the samples at
    /// communication points are there. `None`: ask the scan. Same tests, same answer.
    #[inline]
    fn end_of_recent(&self, t: f64) -> Option<&Interval> {
        let eps = self.params.eps;
        let n = self.history.len();
        // The scan's walk from the back passes interval k while t ≤ t1 + eps, and starts
        // at k when the one before ends more than eps before t.
        for k in (n.saturating_sub(2)..n).rev() {
            let iv = &self.history[k];
            if t > iv.t1 + eps {
                return None;
            }
            if k == 0 || t > self.history[k - 1].t1 + eps {
                let inside = t > iv.t0 + eps;
                let snaps_to_end = (t - iv.t0).abs() > eps && (t - iv.t1).abs() <= eps;
                return (inside && snaps_to_end).then_some(iv);
            }
        }
        None
    }

    /// [`Self::locate`]'s general case: a scan of the history.
    fn locate_scan(&self, t: f64, side: Side) -> (&Interval, f64) {
        let eps = self.eps();
        let n = self.history.len();
        // An interval that ends more than eps before t holds neither side of t and starts
        // before it: the scan below passes it. Ends increase along the history, so those are
        // a prefix, found from the back (samples are read near the newest intervals).
        let mut first = n;
        while first > 0 && t <= self.history[first - 1].t1 + eps {
            first -= 1;
        }
        let mut idx = n - 1;
        for i in first..n {
            let iv = &self.history[i];
            let inside = match side {
                Side::Left => t > iv.t0 + eps && t <= iv.t1 + eps,
                Side::Right => t >= iv.t0 - eps && t < iv.t1 - eps,
            };
            if inside || t <= iv.t0 {
                idx = i;
                break;
            }
        }
        let iv = &self.history[idx];
        // Snap to the ends so boundary values are exact (the fraction only when not snapped).
        let s = if (t - iv.t0).abs() <= eps {
            0.0
        } else if (t - iv.t1).abs() <= eps {
            1.0
        } else {
            ((t - iv.t0) / (iv.t1 - iv.t0)).clamp(0.0, 1.0)
        };
        (iv, s)
    }

    fn point(&self, t: f64, side: Side) -> Point {
        let (iv, s) = self.locate(t, side);
        eval_point(&self.params.lever, iv, s)
    }

    /// [`Self::point`], or `known` when it is the left-side point at this very `t` (the
    /// history has not changed since it was evaluated).
    fn point_or(&self, t: f64, side: Side, known: Option<(f64, Point)>) -> Point {
        match (side, known) {
            (Side::Left, Some((kt, p))) if kt.to_bits() == t.to_bits() => p,
            _ => self.point(t, side),
        }
    }

    /// ∫ w(t)·field(t) dt over [a, b], field linear inside each interval (8-point
    /// Gauss-Legendre per piece: exact for the linear weights used here).
    /// (Generic over `w`, not `&dyn Fn`: the weight inlines, and a constant one is
    /// computed once, with the same bits.)
    fn field_integral(&self, a: f64, b: f64, w: impl Fn(f64) -> f64) -> Field {
        let mut acc = Field::default();
        use drape_world::gravity::{GL8_W as W, GL8_X as X};
        // Intervals ending by `a` add nothing (hi ≤ lo below); ends increase along the
        // history, so they are a prefix, passed from the back.
        let mut first = self.history.len();
        while first > 0 && self.history[first - 1].t1 > a {
            first -= 1;
        }
        for iv in self.history.range(first..) {
            let lo = a.max(iv.t0);
            let hi = b.min(iv.t1);
            if hi <= lo {
                continue;
            }
            let mid = 0.5 * (lo + hi);
            let half = 0.5 * (hi - lo);
            for i in 0..4 {
                for t in [mid - half * X[i], mid + half * X[i]] {
                    let s = (t - iv.t0) / (iv.t1 - iv.t0);
                    let f = lerp_field(&iv.field0, &iv.field1, s);
                    let k = W[i] * half * w(t);
                    acc.anomaly += k * f.anomaly;
                    acc.normal += k * f.normal;
                }
            }
        }
        acc
    }

    /// Lagged (total, VIGA) at time t (lag mode only).
    fn lag_at(&self, t: f64) -> (f64, f64) {
        let (iv, s) = self.locate(t, Side::Left);
        let Some(lag) = &iv.lag else {
            return (self.lag_now[0], self.lag_now[1]);
        };
        let pos = s * LAG_NODES as f64;
        let j = (pos.floor() as usize).min(LAG_NODES - 1);
        let delta = (iv.t1 - iv.t0) / LAG_NODES as f64;
        let part = (pos - j as f64) * delta;
        let [u0, y0, v0, yv0] = lag[j];
        let [u1, _, v1, _] = lag[j + 1];
        let frac = part / delta;
        let tau = self.params.gravimeter_lag;
        (
            lag_update(y0, u0, lerp(u0, u1, frac), part, tau),
            lag_update(yv0, v0, lerp(v0, v1, frac), part, tau),
        )
    }

    fn grav_available(&self, tau: f64) -> bool {
        let tp = tau - self.params.gravimeter_delay;
        let eps = self.eps();
        match self.params.gravimeter_sampling {
            Sampling::BeforeCommand | Sampling::IntervalMean | Sampling::FirstOrderLag => {
                tp <= self.t_now + eps
            }
            Sampling::AfterCommand => tp < self.t_now - eps,
            Sampling::StencilMatched => tp + self.params.period <= self.t_now + eps,
        }
    }

    /// Noise-free gravimeter sample tagged `tau`: (reading, VIGA). `known`: a left-side
    /// point already evaluated in this emission (time, point).
    fn grav_sample(&self, tau: f64, known: Option<(f64, Point)>) -> (f64, f64) {
        let tp = tau - self.params.gravimeter_delay;
        let big_t = self.params.period;
        match self.params.gravimeter_sampling {
            Sampling::BeforeCommand | Sampling::AfterCommand => {
                let side = if self.params.gravimeter_sampling == Sampling::BeforeCommand {
                    Side::Left
                } else {
                    Side::Right
                };
                let p = self.point_or(tp, side, known);
                (p.field.total() - p.zg_ddot, -p.zg_ddot)
            }
            Sampling::IntervalMean => {
                let a = self.point_or(tp - big_t, Side::Left, known);
                let b = self.point_or(tp, Side::Left, known);
                let acc = (b.zg_dot - a.zg_dot) / big_t;
                let f = self.field_integral(tp - big_t, tp, |_| 1.0 / big_t);
                (f.total() - acc, -acc)
            }
            Sampling::StencilMatched => {
                let a = self.point_or(tp - big_t, Side::Left, known);
                let b = self.point_or(tp, Side::Left, known);
                let c = self.point_or(tp + big_t, Side::Left, known);
                let acc = (c.zg - 2.0 * b.zg + a.zg) / (big_t * big_t);
                let hat = |t: f64| (1.0 - ((t - tp) / big_t).abs()).max(0.0) / big_t;
                let f1 = self.field_integral(tp - big_t, tp, hat);
                let f2 = self.field_integral(tp, tp + big_t, hat);
                ((f1.total() + f2.total()) - acc, -acc)
            }
            Sampling::FirstOrderLag => self.lag_at(tp),
        }
    }

    /// Emit every sample that has become available.
    fn emit(&mut self) -> Result<(), SensorError> {
        let period = self.params.period;
        let eps = self.eps();
        // The last point read here, for the gravimeter's samples below (the same instant
        // when the gravimeter has no delay).
        let mut known = None;
        loop {
            let tau = self.t_start + self.n_other as f64 * period;
            if tau > self.t_now + eps {
                break;
            }
            let p = self.point(tau, Side::Left);
            known = Some((tau, p));
            let sea = self.seafloor_depth(p.x)?;
            let sp = &self.params;
            let st = &mut self.streams;
            self.out.depth = p.z + st.depth.normal(sp.depth_sigma);
            let basis = if sp.dvl_fraction_of_speed {
                p.speed.hypot(p.z_dot)
            } else {
                p.z_dot.abs()
            };
            self.out.dvl_velocity = p.z_dot
                + st.dvl_velocity
                    .normal(sp.dvl_sigma + sp.dvl_fraction * basis);
            self.out.altitude = sea - p.z + st.altitude.normal(sp.altitude_sigma);
            self.out.pitch = p.theta + st.pitch.normal(sp.attitude_sigma);
            self.out.pitch_rate = p.theta_dot + st.pitch_rate.normal(sp.rate_sigma);
            self.out.roll = st.roll.normal(sp.attitude_sigma);
            self.out.roll_rate = st.roll_rate.normal(sp.rate_sigma);
            self.n_other += 1;
        }
        loop {
            let tau = self.t_start + self.n_grav as f64 * period;
            if !self.grav_available(tau) {
                break;
            }
            let (f, viga) = self.grav_sample(tau, known);
            let noise = self.streams.gravimeter.normal(self.params.gravimeter_sigma);
            self.out.gravimeter = f + noise;
            self.out.gravimeter_viga = viga;
            self.out.gravimeter_time = tau;
            self.n_grav += 1;
        }
        Ok(())
    }

    fn prune(&mut self) {
        let keep_from = self.t_now - self.params.gravimeter_delay - 3.0 * self.params.period;
        while self.history.len() > 1 && self.history[0].t1 < keep_from {
            if let Some(Interval { lag: Some(b), .. }) = self.history.pop_front() {
                self.spare_lag.0 = Some(b);
            }
        }
    }

    /// True values at `self.last`, from its lever terms and field (computed by the caller
    /// for the same sample, so they are not evaluated twice).
    fn truth(&mut self, lever: &LeverTerms, f: Field) -> Result<(), SensorError> {
        let s = self.last;
        let sea = self.seafloor_depth(s.x)?;
        self.out.true_anomaly = f.anomaly;
        self.out.true_seafloor_depth = sea;
        self.out.true_altitude = sea - s.z;
        self.out.true_viga = -(s.z_ddot + lever.acc);
        Ok(())
    }
}

fn check_sample(s: &VehicleSample) -> Result<(), SensorError> {
    // One test on the common path, on the bits (±inf and NaN have every exponent bit set),
    // no early exit; the names only for a bad value. (Scalar loads: the sample was just
    // written field by field, and a wider load of it would wait for those stores.)
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let bad = |v: f64| v.to_bits() & EXP == EXP;
    if !(bad(s.t)
        | bad(s.x)
        | bad(s.z)
        | bad(s.z_dot)
        | bad(s.z_ddot)
        | bad(s.theta)
        | bad(s.theta_dot)
        | bad(s.theta_ddot))
    {
        return Ok(());
    }
    for (name, value) in [
        ("time", s.t),
        ("x", s.x),
        ("z", s.z),
        ("z_dot", s.z_dot),
        ("z_ddot", s.z_ddot),
        ("theta", s.theta),
        ("theta_dot", s.theta_dot),
        ("theta_ddot", s.theta_ddot),
    ] {
        if !value.is_finite() {
            return Err(SensorError::Input { name, value });
        }
    }
    Ok(())
}

fn attitude(theta: f64, theta_dot: f64, theta_ddot: f64) -> Attitude {
    Attitude {
        theta,
        theta_dot,
        theta_ddot,
        ..Attitude::default()
    }
}

fn gravimeter_position(world: &World, x: f64, z: f64, lever: &LeverTerms) -> [f64; 3] {
    [
        x + lever.offset[0],
        world.track_y + lever.offset[1],
        z + lever.offset[2],
    ]
}

/// The gravimeter at fraction `s` of `iv`: the stored end point at s = 1 (the same bits as
/// evaluating it, [`end_point`]).
#[inline]
fn eval_point(lever: &LeverArm, iv: &Interval, s: f64) -> Point {
    if s >= 1.0 {
        return iv.end;
    }
    point_with(iv, s, |a| lever.terms(a))
}

/// The end point of `iv` (s = 1) from the lever terms of its end attitude, already known to
/// the caller: at s = 1 the channels return their stored end values, whose lever terms
/// these are.
fn end_point(iv: &Interval, lever: &LeverTerms) -> Point {
    point_with(iv, 1.0, |_| *lever)
}

fn point_with(iv: &Interval, s: f64, terms: impl FnOnce(&Attitude) -> LeverTerms) -> Point {
    let h = iv.t1 - iv.t0;
    let (z, z_dot, z_ddot) = iv.z.eval(h, s);
    let (th, th_dot, th_ddot) = iv.th.eval(h, s);
    let lt = terms(&attitude(th, th_dot, th_ddot));
    let x = lerp(iv.x0, iv.x1, s);
    Point {
        x,
        z,
        z_dot,
        zg: z + lt.offset[2],
        zg_dot: z_dot + lt.vel,
        zg_ddot: z_ddot + lt.acc,
        theta: th,
        theta_dot: th_dot,
        field: lerp_field(&iv.field0, &iv.field1, s),
        speed: (iv.x1 - iv.x0) / h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_world::seafloor::Profile;

    /// The scan `locate` replaced: from the first interval, no skipped prefix.
    fn locate_by_full_scan(suite: &SensorSuite, t: f64, side: Side) -> usize {
        let eps = suite.eps();
        let mut idx = suite.history.len() - 1;
        for (i, iv) in suite.history.iter().enumerate() {
            let inside = match side {
                Side::Left => t > iv.t0 + eps && t <= iv.t1 + eps,
                Side::Right => t >= iv.t0 - eps && t < iv.t1 - eps,
            };
            if inside || t <= iv.t0 {
                idx = i;
                break;
            }
        }
        idx
    }

    #[test]
    fn locate_finds_the_interval_of_a_full_scan() {
        let world = World {
            seafloor: Profile::new(vec![-1e4, 1e4], vec![2000.0, 2000.0]).unwrap(),
            sources: vec![],
            track_y: 0.0,
            normal: None,
            relief: None,
        };
        let mut params = SensorParams::DEFAULT;
        params.gravimeter_delay = 0.23;
        let mut suite = SensorSuite::new(params, world, 1, VehicleSample::default()).unwrap();
        for k in 1..30 {
            let end = VehicleSample {
                t: 0.1 * k as f64,
                x: 0.1 * k as f64,
                ..VehicleSample::default()
            };
            suite.step(end, StepStart::default()).unwrap();
            let (lo, hi) = (suite.history[0].t0 - 0.05, suite.t_now + 0.05);
            let mut probes: Vec<f64> = (0..=400)
                .map(|j| lo + (hi - lo) * j as f64 / 400.0)
                .collect();
            for iv in &suite.history {
                let e = suite.eps();
                probes.extend([
                    iv.t0,
                    iv.t1,
                    iv.t1 + e,
                    iv.t1 - e,
                    iv.t1 + 2.0 * e,
                    iv.t1 - 2.0 * e,
                ]);
            }
            for &t in &probes {
                for side in [Side::Left, Side::Right] {
                    let want = locate_by_full_scan(&suite, t, side);
                    let (iv, s) = suite.locate(t, side);
                    assert!(std::ptr::eq(iv, &suite.history[want]), "t = {t}");
                    // The fraction of the first version: computed, clamped, then snapped.
                    let e = suite.eps();
                    let frac = ((t - iv.t0) / (iv.t1 - iv.t0)).clamp(0.0, 1.0);
                    let snapped = if (t - iv.t0).abs() <= e {
                        0.0
                    } else if (t - iv.t1).abs() <= e {
                        1.0
                    } else {
                        frac
                    };
                    assert_eq!(s.to_bits(), snapped.to_bits(), "t = {t}");
                }
            }
        }
    }

    #[test]
    fn remembered_seafloor_depths_are_the_world_ones() {
        let xs: Vec<f64> = (0..200).map(|i| -50.0 + 0.7 * i as f64).collect();
        let depths: Vec<f64> = xs.iter().map(|x| 2000.0 + 3.0 * (x / 5.0).sin()).collect();
        let world = World {
            seafloor: Profile::new(xs, depths).unwrap(),
            sources: vec![],
            track_y: 0.0,
            normal: None,
            relief: None,
        };
        let mut suite = SensorSuite::new(
            SensorParams::DEFAULT,
            world.clone(),
            2,
            VehicleSample::default(),
        )
        .unwrap();
        for x in [0.0, 0.0, 3.3, 3.3, -7.1, 60.0, 60.0, 0.0, 1e6, 1e6, 60.0] {
            let want = world.seafloor_depth(x).map_err(SensorError::from);
            assert_eq!(suite.seafloor_depth(x), want, "x = {x}");
        }
    }

    /// The premise of [`eval_point`]'s shortcut: every interval's stored end point has the
    /// bits of evaluating the interval at s = 1, also after `shift_time`, in every mode.
    #[test]
    fn stored_end_points_are_the_evaluated_ones() {
        let world = World {
            seafloor: Profile::new(vec![-1e4, 1e4], vec![2000.0, 2100.0]).unwrap(),
            sources: vec![],
            track_y: 0.0,
            normal: None,
            relief: None,
        };
        let sample = |k: u32| {
            let t = 0.1 * k as f64;
            VehicleSample {
                t,
                x: 1.3 * t,
                z: 1900.0 + (0.3 * t).sin(),
                z_dot: 0.3 * (0.3 * t).cos(),
                z_ddot: -0.09 * (0.3 * t).sin(),
                theta: -0.1 + 0.02 * (0.7 * t).sin(),
                theta_dot: 0.014 * (0.7 * t).cos(),
                theta_ddot: -0.0098 * (0.7 * t).sin(),
            }
        };
        for i in 1..=5 {
            let mut params = SensorParams::DEFAULT;
            params.gravimeter_sampling = Sampling::from_index(i).unwrap();
            params.lever = LeverArm {
                x: 0.5,
                y: 0.1,
                z: 0.2,
            };
            let lever = params.lever;
            let mut suite = SensorSuite::new(params, world.clone(), 4, sample(0)).unwrap();
            let check = |s: &SensorSuite| {
                for iv in &s.history {
                    assert_eq!(iv.end, point_with(iv, 1.0, |a| lever.terms(a)));
                }
            };
            check(&suite);
            suite.shift_time(3.7);
            check(&suite);
            for k in 1..40 {
                let mut end = sample(k);
                end.t += 3.7;
                let start = StepStart {
                    z_ddot: end.z_ddot + 0.01,
                    theta_ddot: (k % 2 == 0).then_some(end.theta_ddot),
                };
                suite.step(end, start).unwrap();
                check(&suite);
            }
        }
    }

    /// The loop `field_integral` had before it skipped the intervals ending by `a`.
    fn field_integral_full(suite: &SensorSuite, a: f64, b: f64, w: impl Fn(f64) -> f64) -> Field {
        let mut acc = Field::default();
        use drape_world::gravity::{GL8_W as W, GL8_X as X};
        for iv in &suite.history {
            let lo = a.max(iv.t0);
            let hi = b.min(iv.t1);
            if hi <= lo {
                continue;
            }
            let mid = 0.5 * (lo + hi);
            let half = 0.5 * (hi - lo);
            for i in 0..4 {
                for t in [mid - half * X[i], mid + half * X[i]] {
                    let s = (t - iv.t0) / (iv.t1 - iv.t0);
                    let f = lerp_field(&iv.field0, &iv.field1, s);
                    let k = W[i] * half * w(t);
                    acc.anomaly += k * f.anomaly;
                    acc.normal += k * f.normal;
                }
            }
        }
        acc
    }

    fn sloped_world() -> World {
        World {
            seafloor: Profile::new(vec![-1e4, 1e4], vec![2000.0, 2100.0]).unwrap(),
            sources: vec![drape_world::world::Source::Sphere(
                drape_world::gravity::Sphere {
                    centre: [3.0, 0.0, 2500.0],
                    radius: 300.0,
                    density_contrast: -600.0,
                },
            )],
            track_y: 0.0,
            normal: Some(drape_world::world::NormalGradient {
                gradient: 2.2e-6,
                reference_depth: 0.0,
            }),
            relief: None,
        }
    }

    #[test]
    fn field_integral_skips_only_intervals_that_add_nothing() {
        let mut params = SensorParams::DEFAULT;
        params.gravimeter_delay = 0.23;
        let mut suite =
            SensorSuite::new(params, sloped_world(), 3, VehicleSample::default()).unwrap();
        // Uneven steps, so windows straddle several intervals and end on their boundaries.
        let mut t = 0.0;
        for k in 1..60 {
            t += [0.1, 0.03, 0.07, 0.1, 0.25][k % 5];
            let end = VehicleSample {
                t,
                x: 1.2 * t,
                z: 1900.0 + 0.3 * t,
                z_dot: 0.3,
                ..VehicleSample::default()
            };
            suite.step(end, StepStart::default()).unwrap();
            let (lo, hi) = (suite.history[0].t0 - 0.05, suite.t_now + 0.05);
            let mut ends: Vec<f64> = (0..=40).map(|j| lo + (hi - lo) * j as f64 / 40.0).collect();
            ends.extend(suite.history.iter().flat_map(|iv| [iv.t0, iv.t1]));
            for &a in &ends {
                for &b in &ends {
                    let hat = |x: f64| (1.0 - ((x - b) / 0.1).abs()).max(0.0) / 0.1;
                    let (want, got) = (
                        field_integral_full(&suite, a, b, hat),
                        suite.field_integral(a, b, hat),
                    );
                    assert_eq!(want.anomaly.to_bits(), got.anomaly.to_bits(), "[{a}, {b}]");
                    assert_eq!(want.normal.to_bits(), got.normal.to_bits(), "[{a}, {b}]");
                }
            }
        }
    }

    #[test]
    fn saved_parameters_are_the_bare_sensor_params() {
        let mut p = SensorParams::DEFAULT;
        p.sample_rate = 7.0;
        let timed = Timed::from(p.clone());
        assert_eq!(timed.period.to_bits(), p.period().to_bits());
        assert_eq!(timed.eps.to_bits(), (1e-6 * p.period()).to_bits());
        // The state's format is unchanged, and restoring derives the two values again.
        let bytes = postcard::to_allocvec(&timed).unwrap();
        assert_eq!(bytes, postcard::to_allocvec(&p).unwrap());
        let back: Timed = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back, timed);
    }

    #[test]
    fn every_non_finite_input_is_named() {
        let names = [
            "time",
            "x",
            "z",
            "z_dot",
            "z_ddot",
            "theta",
            "theta_dot",
            "theta_ddot",
        ];
        let with = |i: usize, v: f64| {
            let mut a = [1.0, -2.0, 1900.0, 0.1, -0.01, -0.1, 0.02, 0.003];
            a[i] = v;
            VehicleSample {
                t: a[0],
                x: a[1],
                z: a[2],
                z_dot: a[3],
                z_ddot: a[4],
                theta: a[5],
                theta_dot: a[6],
                theta_ddot: a[7],
            }
        };
        for (i, name) in names.iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                match check_sample(&with(i, bad)) {
                    Err(SensorError::Input { name: n, value }) => {
                        assert_eq!((n, value.to_bits()), (*name, bad.to_bits()))
                    }
                    other => panic!("{name} = {bad}: {other:?}"),
                }
            }
            for fine in [f64::MAX, -f64::MAX, f64::MIN_POSITIVE, 0.0, -0.0, 5e-324] {
                assert_eq!(check_sample(&with(i, fine)), Ok(()), "{name} = {fine}");
            }
        }
    }

    #[test]
    fn reused_lag_boxes_change_nothing() {
        let mut params = SensorParams::DEFAULT;
        params.gravimeter_sampling = Sampling::FirstOrderLag;
        params.gravimeter_delay = 0.13;
        let start = VehicleSample {
            z: 1900.0,
            ..VehicleSample::default()
        };
        let mut a = SensorSuite::new(params.clone(), sloped_world(), 5, start).unwrap();
        let mut b = SensorSuite::new(params, sloped_world(), 5, start).unwrap();
        for k in 1..80 {
            let t = 0.1 * k as f64;
            let end = VehicleSample {
                t,
                x: 1.1 * t,
                z: 1900.0 + (0.4 * t).sin(),
                z_dot: 0.4 * (0.4 * t).cos(),
                z_ddot: -0.16 * (0.4 * t).sin(),
                ..VehicleSample::default()
            };
            let st = StepStart {
                z_ddot: end.z_ddot + 0.02,
                theta_ddot: None,
            };
            // `b` allocates every interval's nodes afresh.
            b.spare_lag = SpareLag::default();
            a.step(end, st).unwrap();
            b.step(end, st).unwrap();
            assert_eq!(a.outputs(), b.outputs());
            assert_eq!(a.history, b.history);
            if k > 10 {
                assert!(a.spare_lag.0.is_some(), "a pruned interval's box is kept");
            }
        }
    }
}
