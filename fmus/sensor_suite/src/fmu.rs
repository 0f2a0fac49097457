//! The SensorSuite FMU: variable table (single source of truth) and the [`Model`] glue.
//! Physics: [`crate::model`]. Value references: the `const`s below. Docs: docs/sensor-suite.md.

use crate::model::kinematics::LeverArm;
use crate::model::seafloor::{SeafloorError, VonKarman};
use crate::model::world::NormalGradient;
use crate::model::{
    build_world, BuildError, Sampling, SeafloorChoice, SensorError, SensorParams, SensorSuite,
    SphereParams, StepStart, VehicleSample, WorldParams, DEFAULT_DEPTH_PPB, DEFAULT_DEPTH_RANGE,
    NORMAL_GRADIENT, RELIEF_DENSITY,
};
use drape_export::units::*;
use drape_export::{
    Ctx, DefaultExperiment, Dep, FmiEnum, Model, ModelError, StepOutcome, Table, Values, Var,
};
use drape_world::{DEFAULT_SEAFLOOR, DEFAULT_SPHERE};
use serde::{Deserialize, Serialize};

const DEG: f64 = std::f64::consts::PI / 180.0;

// ---- Inputs (the Vehicle's state at the end of the step) ----
pub const X: Var = Var::real(1, "x")
    .input()
    .start(0.0)
    .unit(&M)
    .describe("Along-track position of the centre of motion");
pub const Z: Var = Var::real(2, "z")
    .input()
    .start(1980.0)
    .unit(&M)
    .describe("Depth of the centre of motion, positive down");
pub const Z_DOT: Var = Var::real(3, "z_dot")
    .input()
    .start(0.0)
    .unit(&M_PER_S)
    .describe("Heave velocity, positive down");
pub const Z_DDOT: Var = Var::real(4, "z_ddot")
    .input()
    .start(0.0)
    .unit(&M_PER_S2)
    .describe("Heave acceleration at the end of the step, before the next command (left limit)");
pub const Z_DDOT_START: Var = Var::real(5, "z_ddot_start")
    .input()
    .start(0.0)
    .unit(&M_PER_S2)
    .describe("Heave acceleration at the start of the step, just after its command (right limit); connect to Vehicle.z_ddot_start");
pub const THETA: Var = Var::real(6, "theta")
    .input()
    .start(-6.0 * DEG)
    .unit(&RAD)
    .describe("Pitch, positive nose up");
pub const THETA_DOT: Var = Var::real(7, "theta_dot")
    .input()
    .start(0.0)
    .unit(&RAD_PER_S)
    .describe("Pitch rate");
pub const THETA_DDOT: Var = Var::real(8, "theta_ddot")
    .input()
    .start(0.0)
    .unit(&RAD_PER_S2)
    .describe("Pitch acceleration at the end of the step (left limit)");

// ---- Measured outputs ----
pub const GRAVIMETER: Var = Var::real(20, "gravimeter")
    .output()
    .unit(&M_PER_S2)
    .describe("Gravimeter: vertical specific force relative to normal gravity at reference_depth (normal gradient + anomaly − z̈_g), sampled per gravimeter_sampling, + noise")
    .initial_depends_on(&[Dep::on(&X), Dep::on(&Z), Dep::on(&Z_DDOT), Dep::on(&THETA), Dep::on(&THETA_DOT), Dep::on(&THETA_DDOT)]);
pub const DEPTH: Var = Var::real(21, "depth")
    .output()
    .unit(&M)
    .describe("Paroscientific depth: z + noise (depth_ppb of depth_range)")
    .initial_depends_on(&[Dep::linear(&Z)]);
pub const DVL_VELOCITY: Var = Var::real(22, "dvl_velocity")
    .output()
    .unit(&M_PER_S)
    .describe("DVL vertical velocity: z_dot + noise (dvl_sigma + dvl_fraction of the speed)")
    .initial_depends_on(&[Dep::on(&Z_DOT)]);
pub const ALTITUDE: Var = Var::real(23, "altitude")
    .output()
    .unit(&M)
    .describe("DVL altitude above the seafloor + noise")
    .initial_depends_on(&[Dep::on(&X), Dep::on(&Z)]);
pub const PITCH: Var = Var::real(24, "pitch")
    .output()
    .unit(&RAD)
    .describe("PHINS pitch + noise")
    .initial_depends_on(&[Dep::linear(&THETA)]);
pub const PITCH_RATE: Var = Var::real(25, "pitch_rate")
    .output()
    .unit(&RAD_PER_S)
    .describe("PHINS pitch rate + noise")
    .initial_depends_on(&[Dep::linear(&THETA_DOT)]);
pub const ROLL: Var = Var::real(26, "roll")
    .output()
    .unit(&RAD)
    .describe("PHINS roll + noise (true roll is 0)");
pub const ROLL_RATE: Var = Var::real(27, "roll_rate")
    .output()
    .unit(&RAD_PER_S)
    .describe("PHINS roll rate + noise (true roll rate is 0)");
pub const GRAVIMETER_TIME: Var = Var::real(28, "gravimeter_time")
    .output()
    .unit(&S)
    .describe("Nominal time tag of the sample now in `gravimeter` (one sample behind for after_command and stencil_matched)");
// ---- Truth outputs ----
pub const TRUE_ANOMALY: Var = Var::real(30, "true_anomaly")
    .output()
    .unit(&M_PER_S2)
    .describe("True anomaly (sources + relief, no normal gradient) at the gravimeter, now")
    .initial_depends_on(&[Dep::on(&X), Dep::on(&Z), Dep::on(&THETA)]);
pub const TRUE_SEAFLOOR_DEPTH: Var = Var::real(31, "true_seafloor_depth")
    .output()
    .unit(&M)
    .describe("True seafloor depth under the vehicle, now")
    .initial_depends_on(&[Dep::on(&X)]);
pub const TRUE_ALTITUDE: Var = Var::real(32, "true_altitude")
    .output()
    .unit(&M)
    .describe("True altitude of the centre of motion above the seafloor, now")
    .initial_depends_on(&[Dep::on(&X), Dep::on(&Z)]);
pub const TRUE_VIGA: Var = Var::real(33, "true_viga")
    .output()
    .unit(&M_PER_S2)
    .describe(
        "True VIGA = −z̈ of the gravimeter (eq 3 incl. lever arm), now, before the next command",
    )
    .initial_depends_on(&[
        Dep::on(&Z_DDOT),
        Dep::on(&THETA),
        Dep::on(&THETA_DOT),
        Dep::on(&THETA_DDOT),
    ]);
pub const GRAVIMETER_VIGA: Var = Var::real(34, "gravimeter_viga")
    .output()
    .unit(&M_PER_S2)
    .describe(
    "The VIGA contained in the current `gravimeter` sample (through its sampling kernel and delay)",
)
    .initial_depends_on(&[Dep::on(&Z_DDOT), Dep::on(&THETA), Dep::on(&THETA_DOT), Dep::on(&THETA_DDOT)]);

// ---- Sensor parameters ----
// The FMI Enumeration: items, index conversion and start value from `enum Sampling`.
drape_export::fmi_enum! {
    Sampling as "GravimeterSampling", "How the gravimeter turns the acceleration, which jumps at each communication point, into a sample", default SensorParams::DEFAULT.gravimeter_sampling, {
        BeforeCommand => ("before_command", "Instantaneous, just before the new command (left limit); vs the centred 3-point stencil: −1/2 of the z̈ jump at each command (δ = −T/2 for held accelerations)"),
        AfterCommand => ("after_command", "Instantaneous, just after the new command (right limit); output one sample late, tag in gravimeter_time; +1/2 of the jump at its tag"),
        IntervalMean => ("interval_mean", "Mean over the preceding sample interval (integrating instrument, exact from Δż); δ = −T/2"),
        FirstOrderLag => ("first_order_lag", "First-order lag (time constant gravimeter_lag) on the instantaneous force; δ = −gravimeter_lag for smooth motion"),
        StencilMatched => ("stencil_matched", "Triangular weight over ±T, the 3-point stencil's own kernel; output one sample late; δ = 0 (reference instrument)"),
    }
}

pub const SEED: Var = Var::integer(100, "seed")
    .parameter()
    .start_int(1)
    .describe("Master seed: every noise stream and the synthetic seafloor derive from it by name");
pub const SAMPLE_RATE: Var = Var::real(101, "sample_rate")
    .parameter()
    .start(SensorParams::DEFAULT.sample_rate)
    .min(1e-3)
    .unit(&HZ)
    .describe("Sample rate of every sensor (§IV-A: 10 Hz)");
pub const GRAVIMETER_SIGMA: Var = Var::real(102, "gravimeter_sigma")
    .parameter()
    .start(SensorParams::DEFAULT.gravimeter_sigma)
    .min(0.0)
    .unit(&M_PER_S2)
    .describe("Gravimeter white noise, 1σ (§IV-A: 0.1 mGal)");
pub const GRAVIMETER_DELAY: Var = Var::real(103, "gravimeter_delay")
    .parameter()
    .start(SensorParams::DEFAULT.gravimeter_delay)
    .min(0.0)
    .unit(&S)
    .describe("Gravimeter lag behind the depth sensor (eq 8)");
pub const GRAVIMETER_SAMPLING: Var = Var::enumeration_of::<Sampling>(104, "gravimeter_sampling")
    .parameter()
    .describe("Gravimeter sampling mode (default interval_mean)");
pub const GRAVIMETER_LAG: Var = Var::real(105, "gravimeter_lag")
    .parameter()
    .start(SensorParams::DEFAULT.gravimeter_lag)
    .min(1e-9)
    .unit(&S)
    .describe("Time constant of the first_order_lag mode");
pub const LEVER_X: Var = Var::real(106, "lever_x")
    .parameter()
    .start(SensorParams::DEFAULT.lever.x)
    .unit(&M)
    .describe("Gravimeter offset from the centre of motion, body x (forward)");
pub const LEVER_Y: Var = Var::real(107, "lever_y")
    .parameter()
    .start(SensorParams::DEFAULT.lever.y)
    .unit(&M)
    .describe("Gravimeter offset, body y (starboard)");
pub const LEVER_Z: Var = Var::real(108, "lever_z")
    .parameter()
    .start(SensorParams::DEFAULT.lever.z)
    .unit(&M)
    .describe("Gravimeter offset, body z (down)");
pub const DEPTH_PPB: Var = Var::real(109, "depth_ppb")
    .parameter()
    .start(DEFAULT_DEPTH_PPB)
    .min(0.0)
    .describe("Depth-sensor noise, parts per billion of depth_range (§IV-A: 24)");
pub const DEPTH_RANGE: Var = Var::real(110, "depth_range")
    .parameter()
    .start(DEFAULT_DEPTH_RANGE)
    .min(0.0)
    .unit(&M)
    .describe("Depth-sensor full-scale range (§IV-A: 4000 m)");
pub const DVL_SIGMA: Var = Var::real(111, "dvl_sigma")
    .parameter()
    .start(SensorParams::DEFAULT.dvl_sigma)
    .min(0.0)
    .unit(&M_PER_S)
    .describe("DVL velocity noise, fixed part (§IV-A: 0.2 cm/s)");
pub const DVL_FRACTION: Var = Var::real(112, "dvl_fraction")
    .parameter()
    .start(SensorParams::DEFAULT.dvl_fraction)
    .min(0.0)
    .describe("DVL velocity noise, proportional part (§IV-A: 0.4 %)");
pub const DVL_FRACTION_OF_SPEED: Var = Var::boolean(113, "dvl_fraction_of_speed")
    .parameter()
    .start_bool(SensorParams::DEFAULT.dvl_fraction_of_speed)
    .describe(
        "Proportional DVL error scales with the speed over ground (true) or with |z_dot| (false)",
    );
pub const ALTITUDE_SIGMA: Var = Var::real(114, "altitude_sigma")
    .parameter()
    .start(SensorParams::DEFAULT.altitude_sigma)
    .min(0.0)
    .unit(&M)
    .describe("DVL altitude noise (§IV-A: 2 cm)");
pub const ATTITUDE_SIGMA: Var = Var::real(115, "attitude_sigma")
    .parameter()
    .start(SensorParams::DEFAULT.attitude_sigma)
    .min(0.0)
    .unit(&RAD)
    .describe("PHINS pitch/roll noise (§IV-A: 0.01°)");
pub const RATE_SIGMA: Var = Var::real(116, "rate_sigma")
    .parameter()
    .start(SensorParams::DEFAULT.rate_sigma)
    .min(0.0)
    .unit(&RAD_PER_S)
    .describe("PHINS pitch/roll-rate noise (§IV-A: 0.001°/s)");

// ---- World parameters ----
pub const SCENARIO: Var = Var::string(120, "scenario")
    .parameter()
    .start_str("")
    .describe("Scenario file (TOML/JSON) replacing the default world's seafloor and sphere; relative to resources/");
pub const SEAFLOOR_CSV: Var = Var::string(121, "seafloor_csv")
    .parameter()
    .start_str("")
    .describe(
        "CSV profile (x, depth) for the default world; empty = synthetic; relative to resources/",
    );
// FMI 3.0 only: the profile as arrays, with no file (the FMI 2.0 build has seafloor_csv).
pub const SEAFLOOR_N: Var = Var::structural(1, "seafloor_n").describe(
    "FMI 3.0: number of nodes of seafloor_x and seafloor_depth; 0 = none (seafloor_csv or synthetic); set in Configuration Mode",
);
pub const SEAFLOOR_X: Var = Var::real_array(160, "seafloor_x", &SEAFLOOR_N)
    .unit(&M)
    .describe("FMI 3.0: seafloor profile nodes' x for the default world, strictly increasing, at least 2; the same profile as seafloor_csv's rows; not with seafloor_csv");
pub const SEAFLOOR_DEPTH: Var = Var::real_array(161, "seafloor_depth", &SEAFLOOR_N)
    .unit(&M)
    .describe("FMI 3.0: seafloor depth (positive down) at each seafloor_x");
pub const SEAFLOOR_MEAN_DEPTH: Var = Var::real(122, "seafloor_mean_depth")
    .parameter()
    .start(DEFAULT_SEAFLOOR.mean_depth)
    .unit(&M)
    .describe("Synthetic seafloor: mean depth at the centre of its x-range");
pub const SEAFLOOR_RMS: Var = Var::real(123, "seafloor_rms_height")
    .parameter()
    .start(DEFAULT_SEAFLOOR.rms_height)
    .min(0.0)
    .unit(&M)
    .describe("Synthetic seafloor: rms height H (Goff & Jordan 1988)");
pub const SEAFLOOR_LENGTH: Var = Var::real(124, "seafloor_length")
    .parameter()
    .start(DEFAULT_SEAFLOOR.length)
    .unit(&M)
    .describe("Synthetic seafloor: characteristic length λ = 1/k0");
pub const SEAFLOOR_HURST: Var = Var::real(125, "seafloor_hurst")
    .parameter()
    .start(DEFAULT_SEAFLOOR.hurst)
    .describe("Synthetic seafloor: Hurst number ν in (0, 1]; 1-D spectral slope −(2ν+1)");
pub const SEAFLOOR_SLOPE: Var = Var::real(126, "seafloor_slope")
    .parameter()
    .start(DEFAULT_SEAFLOOR.slope)
    .describe("Synthetic seafloor: regional slope (depth gain per metre of x)");
pub const SEAFLOOR_X_MIN: Var = Var::real(127, "seafloor_x_min")
    .parameter()
    .start(DEFAULT_SEAFLOOR.x_min)
    .unit(&M)
    .describe("Synthetic seafloor: start of the profile");
pub const SEAFLOOR_X_MAX: Var = Var::real(128, "seafloor_x_max")
    .parameter()
    .start(DEFAULT_SEAFLOOR.x_max)
    .unit(&M)
    .describe("Synthetic seafloor: end of the profile");
pub const SEAFLOOR_DX: Var = Var::real(129, "seafloor_dx")
    .parameter()
    .start(DEFAULT_SEAFLOOR.dx)
    .unit(&M)
    .describe("Synthetic seafloor: grid spacing (linear interpolation between nodes)");
pub const SEAFLOOR_SEED: Var = Var::integer(130, "seafloor_seed")
    .parameter()
    .start_int(-1)
    .describe("Seed of the synthetic seafloor; −1 = derive from `seed`");
pub const TRACK_Y: Var = Var::real(131, "track_y")
    .parameter()
    .start(0.0)
    .unit(&M)
    .describe("Cross-track position of the track line");
pub const SPHERE_ENABLED: Var = Var::boolean(140, "sphere_enabled")
    .parameter()
    .start_bool(true)
    .describe("Default world: include the sphere (§VI magma chamber)");
pub const SPHERE_X: Var = Var::real(141, "sphere_x")
    .parameter()
    .start(DEFAULT_SPHERE.x)
    .unit(&M)
    .describe("Sphere centre x");
pub const SPHERE_Y: Var = Var::real(142, "sphere_y")
    .parameter()
    .start(DEFAULT_SPHERE.y)
    .unit(&M)
    .describe("Sphere centre y");
pub const SPHERE_RADIUS: Var = Var::real(143, "sphere_radius")
    .parameter()
    .start(DEFAULT_SPHERE.radius)
    .unit(&M)
    .describe("Sphere radius (§VI: 500 m)");
pub const SPHERE_DENSITY_CONTRAST: Var = Var::real(144, "sphere_density_contrast")
    .parameter()
    .start(DEFAULT_SPHERE.density_contrast)
    .unit(&KG_PER_M3)
    .describe("Sphere density contrast (§VI: 600 kg/m³, negative per Fig. 7)");
pub const SPHERE_MBSF_VAR: Var = Var::real(145, "sphere_mbsf")
    .parameter()
    .start(DEFAULT_SPHERE.mbsf)
    .unit(&M)
    .describe("Sphere centre depth below the seafloor at sphere_x (776.226 m: 3.48 mGal peak, §VI; 700 m is the other reading)");
pub const NORMAL_GRADIENT_ENABLED: Var = Var::boolean(150, "normal_gradient_enabled")
    .parameter()
    .start_bool(true)
    .describe("Add the free-water gradient of normal gravity to the gravimeter");
pub const NORMAL_GRADIENT_VAR: Var = Var::real(151, "normal_gradient")
    .parameter()
    .start(NORMAL_GRADIENT)
    .unit(&PER_S2_GRADIENT)
    .describe("Free-water gradient: 0.3086 mGal/m free-air − 4πG·1027 kg/m³ = 0.22246 mGal/m");
pub const REFERENCE_DEPTH: Var = Var::real(152, "reference_depth")
    .parameter()
    .start(0.0)
    .unit(&M)
    .describe("Depth of the gravimeter's reference value (normal gravity there reads 0)");
pub const RELIEF_GRAVITY: Var = Var::boolean(153, "relief_gravity")
    .parameter()
    .start_bool(false)
    .describe("Add the gravity of the seafloor relief (2-D body, off as in the paper)");
pub const RELIEF_DENSITY_CONTRAST: Var = Var::real(154, "relief_density_contrast")
    .parameter()
    .start(RELIEF_DENSITY)
    .unit(&KG_PER_M3)
    .describe("Rock − water density of the relief (2670 − 1027 kg/m³)");

pub const TABLE: Table = Table {
    model_identifier: "SensorSuite",
    description: "World (seafloor, gravity sources, normal gradient) and the 10 Hz sensors: gravimeter, depth, DVL, PHINS, with truth channels",
    variables: &[
        X, Z, Z_DOT, Z_DDOT, Z_DDOT_START, THETA, THETA_DOT, THETA_DDOT,
        GRAVIMETER, DEPTH, DVL_VELOCITY, ALTITUDE, PITCH, PITCH_RATE, ROLL, ROLL_RATE, GRAVIMETER_TIME,
        TRUE_ANOMALY, TRUE_SEAFLOOR_DEPTH, TRUE_ALTITUDE, TRUE_VIGA, GRAVIMETER_VIGA,
        SEED, SAMPLE_RATE, GRAVIMETER_SIGMA, GRAVIMETER_DELAY, GRAVIMETER_SAMPLING, GRAVIMETER_LAG,
        LEVER_X, LEVER_Y, LEVER_Z, DEPTH_PPB, DEPTH_RANGE, DVL_SIGMA, DVL_FRACTION, DVL_FRACTION_OF_SPEED,
        ALTITUDE_SIGMA, ATTITUDE_SIGMA, RATE_SIGMA,
        SCENARIO, SEAFLOOR_CSV, SEAFLOOR_MEAN_DEPTH, SEAFLOOR_RMS, SEAFLOOR_LENGTH, SEAFLOOR_HURST,
        SEAFLOOR_SLOPE, SEAFLOOR_X_MIN, SEAFLOOR_X_MAX, SEAFLOOR_DX, SEAFLOOR_SEED, TRACK_Y,
        SPHERE_ENABLED, SPHERE_X, SPHERE_Y, SPHERE_RADIUS, SPHERE_DENSITY_CONTRAST, SPHERE_MBSF_VAR,
        NORMAL_GRADIENT_ENABLED, NORMAL_GRADIENT_VAR, REFERENCE_DEPTH, RELIEF_GRAVITY, RELIEF_DENSITY_CONTRAST,
        SEAFLOOR_N, SEAFLOOR_X, SEAFLOOR_DEPTH,
    ],
    enum_types: &[Sampling::TYPE],
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 100.0,
        step: 0.1,
    },
    documentation: r#"<p>Gravimeter (relative to normal gravity at <code>reference_depth</code>; z positive down; VIGA = −z̈_g, so g = g_measured − VIGA, eq 2):</p>
<pre>gravimeter = Γ·(z_g − z_ref) + Δg(r_g) − z̈_g   (through the sampling kernel, delayed by gravimeter_delay) + N(0, σ²)
z̈_g = z̈ + J1 θ̈ + J̇1 θ̇ (+ J2 φ̈ + J̇2 φ̇, roll = 0)          eq 3, J1 = −l_x cos θ − l_z sin θ (roll 0)</pre>
<p>Δg: sphere (eqs 4-5), vertical cylinder (§II, off axis by quadrature), prism (Nagy et al. 2000), optional 2-D seafloor relief.
Sampling modes against the centred 3-point stencil (eq 6), T = 1/sample_rate, d = delay, δ = effective timing offset:
before_command reads z̈ just before each command (−1/2 jump; δ = −T/2 − d for held accelerations, −d for smooth motion);
after_command just after it (one sample late, tag in gravimeter_time; +1/2 jump at its tag);
interval_mean δ = −T/2 − d; first_order_lag δ = −(T/2 + T/(e^{T/τ} − 1)) − d held, −τ − d smooth; stencil_matched δ = −d (one sample late).</p>
<p>Depth z + N(0, (ppb·range)²); DVL ż + N(0, (0.002 + 0.004·speed)²), altitude + N(0, 0.02²); PHINS pitch/roll 0.01°, rates 0.001°/s.
Each sensor has its own noise stream derived from <code>seed</code>. Source: fmus/sensor_suite/src/model/; docs/sensor-suite.md.</p>"#,
};

/// The SensorSuite FMU's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensorSuiteFmu {
    suite: SensorSuite,
}

pub fn sensor_params(v: &Values) -> Result<SensorParams, ModelError> {
    let sampling = <Sampling as FmiEnum>::read(v, &GRAVIMETER_SAMPLING)?;
    Ok(SensorParams {
        sample_rate: v.real(&SAMPLE_RATE),
        gravimeter_sigma: v.real(&GRAVIMETER_SIGMA),
        gravimeter_delay: v.real(&GRAVIMETER_DELAY),
        gravimeter_sampling: sampling,
        gravimeter_lag: v.real(&GRAVIMETER_LAG),
        lever: LeverArm {
            x: v.real(&LEVER_X),
            y: v.real(&LEVER_Y),
            z: v.real(&LEVER_Z),
        },
        depth_sigma: v.real(&DEPTH_PPB) * 1e-9 * v.real(&DEPTH_RANGE),
        dvl_sigma: v.real(&DVL_SIGMA),
        dvl_fraction: v.real(&DVL_FRACTION),
        dvl_fraction_of_speed: v.boolean(&DVL_FRACTION_OF_SPEED),
        altitude_sigma: v.real(&ALTITUDE_SIGMA),
        attitude_sigma: v.real(&ATTITUDE_SIGMA),
        rate_sigma: v.real(&RATE_SIGMA),
    })
}

pub fn world_params(v: &Values) -> WorldParams {
    let nonempty = |s: &str| {
        if s.trim().is_empty() {
            None
        } else {
            Some(s.to_string())
        }
    };
    let seafloor = match nonempty(v.string(&SEAFLOOR_CSV)) {
        Some(file) => SeafloorChoice::Csv(file),
        None if v.uint64(&SEAFLOOR_N) > 0 => SeafloorChoice::Nodes(
            v.real_array(&SEAFLOOR_X).to_vec(),
            v.real_array(&SEAFLOOR_DEPTH).to_vec(),
        ),
        None => SeafloorChoice::Synthetic(VonKarman {
            mean_depth: v.real(&SEAFLOOR_MEAN_DEPTH),
            rms_height: v.real(&SEAFLOOR_RMS),
            length: v.real(&SEAFLOOR_LENGTH),
            hurst: v.real(&SEAFLOOR_HURST),
            slope: v.real(&SEAFLOOR_SLOPE),
            x_min: v.real(&SEAFLOOR_X_MIN),
            x_max: v.real(&SEAFLOOR_X_MAX),
            dx: v.real(&SEAFLOOR_DX),
        }),
    };
    let sphere = v.boolean(&SPHERE_ENABLED).then(|| SphereParams {
        x: v.real(&SPHERE_X),
        y: v.real(&SPHERE_Y),
        radius: v.real(&SPHERE_RADIUS),
        density_contrast: v.real(&SPHERE_DENSITY_CONTRAST),
        mbsf: v.real(&SPHERE_MBSF_VAR),
    });
    let seafloor_seed = v.integer(&SEAFLOOR_SEED);
    WorldParams {
        seafloor,
        sphere,
        scenario: nonempty(v.string(&SCENARIO)),
        track_y: v.real(&TRACK_Y),
        normal: v.boolean(&NORMAL_GRADIENT_ENABLED).then(|| NormalGradient {
            gradient: v.real(&NORMAL_GRADIENT_VAR),
            reference_depth: v.real(&REFERENCE_DEPTH),
        }),
        relief_density: v
            .boolean(&RELIEF_GRAVITY)
            .then(|| v.real(&RELIEF_DENSITY_CONTRAST)),
        // FMI Integers are i32: the seed's bit pattern is used as an unsigned value.
        seed: v.integer(&SEED) as u32 as u64,
        seafloor_seed: (seafloor_seed >= 0).then_some(seafloor_seed as u64),
    }
}

/// Map a world-building error onto the FMI parameter it comes from.
fn build_error(e: BuildError) -> ModelError {
    let msg = e.to_string();
    match e {
        BuildError::Parameter { name, .. } => ModelError::parameter(name, msg),
        BuildError::Description(_) => ModelError::parameter(SCENARIO.name, msg),
        BuildError::Seafloor(SeafloorError::Csv { .. }) => {
            ModelError::parameter(SEAFLOOR_CSV.name, msg)
        }
        BuildError::Seafloor(SeafloorError::Invalid { field, .. }) => {
            // `field` is the FMI name (seafloor_<x>), except `seafloor_length` etc. which match.
            let name = TABLE
                .by_name(&field)
                .map(|v| v.name)
                .unwrap_or(SEAFLOOR_CSV.name);
            ModelError::parameter(name, msg)
        }
        BuildError::Seafloor(SeafloorError::OutOfRange { .. }) => {
            ModelError::parameter(SPHERE_X.name, msg)
        }
    }
}

fn sensor_error(e: SensorError) -> ModelError {
    let msg = e.to_string();
    match e {
        SensorError::Parameter { name, .. } => {
            let fmi = match name {
                "depth_sigma" => DEPTH_PPB.name,
                other => TABLE.by_name(other).map(|v| v.name).unwrap_or(other),
            };
            ModelError::parameter(fmi, msg)
        }
        SensorError::Input { name, .. } => ModelError::input(name, msg),
        other => ModelError::other(other),
    }
}

fn vehicle_sample(v: &Values, t: f64) -> VehicleSample {
    VehicleSample {
        t,
        x: v.real(&X),
        z: v.real(&Z),
        z_dot: v.real(&Z_DOT),
        z_ddot: v.real(&Z_DDOT),
        theta: v.real(&THETA),
        theta_dot: v.real(&THETA_DOT),
        theta_ddot: v.real(&THETA_DDOT),
    }
}

impl Model for SensorSuiteFmu {
    const TABLE: &'static Table = &TABLE;

    fn initialize(values: &Values, ctx: &mut Ctx) -> Result<Self, ModelError> {
        let sp = sensor_params(values)?;
        let wp = world_params(values);
        let arrays = values.uint64(&SEAFLOOR_N) > 0;
        if arrays && !values.string(&SEAFLOOR_CSV).trim().is_empty() {
            return Err(ModelError::parameter(
                SEAFLOOR_N.name,
                "set either the arrays seafloor_x/seafloor_depth or seafloor_csv, not both",
            ));
        }
        let world = build_world(&wp, ctx.resource_dir()).map_err(|e| match e {
            // The profile's own rules, broken by the arrays: name them, not seafloor_csv.
            BuildError::Seafloor(SeafloorError::Invalid { .. })
                if arrays && wp.scenario.is_none() =>
            {
                ModelError::parameter(SEAFLOOR_X.name, e.to_string())
            }
            e => build_error(e),
        })?;
        // The start time is not known here; the suite starts at 0 and is shifted on the
        // first step if the host starts elsewhere.
        let suite = SensorSuite::new(sp, world, wp.seed, vehicle_sample(values, 0.0))
            .map_err(sensor_error)?;
        Ok(SensorSuiteFmu { suite })
    }

    fn calculate_outputs(&mut self, values: &mut Values) {
        let o = self.suite.outputs();
        values.set_real(&GRAVIMETER, o.gravimeter);
        values.set_real(&GRAVIMETER_TIME, o.gravimeter_time);
        values.set_real(&GRAVIMETER_VIGA, o.gravimeter_viga);
        values.set_real(&DEPTH, o.depth);
        values.set_real(&DVL_VELOCITY, o.dvl_velocity);
        values.set_real(&ALTITUDE, o.altitude);
        values.set_real(&PITCH, o.pitch);
        values.set_real(&PITCH_RATE, o.pitch_rate);
        values.set_real(&ROLL, o.roll);
        values.set_real(&ROLL_RATE, o.roll_rate);
        values.set_real(&TRUE_ANOMALY, o.true_anomaly);
        values.set_real(&TRUE_SEAFLOOR_DEPTH, o.true_seafloor_depth);
        values.set_real(&TRUE_ALTITUDE, o.true_altitude);
        values.set_real(&TRUE_VIGA, o.true_viga);
    }

    /// Every sample period in the step is evaluated: a step of 1e9 s at 10 Hz would run for
    /// hours, so the kit refuses steps with more than `MAX_WORK_PER_STEP` samples.
    fn step_cost(&self, h: f64) -> Option<(f64, &'static str)> {
        Some((h / self.suite.period(), "sensor samples"))
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        _ctx: &mut Ctx,
    ) -> Result<StepOutcome, ModelError> {
        if !self.suite.has_stepped() && time != self.suite.time() {
            self.suite.shift_time(time - self.suite.time());
        }
        let now = self.suite.time();
        if (time - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(ModelError::other(SensorError::NonContiguous {
                expected: now,
                got: time,
            }));
        }
        let start = StepStart {
            z_ddot: values.real(&Z_DDOT_START),
            theta_ddot: None,
        };
        // The host's clock (time + step) keeps the sample grid aligned with its ticks.
        let end = vehicle_sample(values, time + step);
        self.suite.step(end, start).map_err(sensor_error)?;
        Ok(StepOutcome::Continue)
    }
}

drape_export::export_fmu!(SensorSuiteFmu);
