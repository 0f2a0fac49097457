//! The Vehicle FMU: variable table (single source of truth) and the [`Model`] glue.
//! Physics: [`crate::model`]. Value references: the `const`s below.

use crate::model::{Derivatives, Params, State, Vehicle, DEFAULT_SUBSTEP};
use drape_export::units::*;
use drape_export::{
    Ctx, DefaultExperiment, Dep, Model, ModelError, StepOutcome, Table, Values, Var,
};
use serde::{Deserialize, Serialize};

// Input
pub const TAU: Var = Var::real(1, "tau")
    .input()
    .start(0.0)
    .unit(&M_PER_S2)
    .display("mGal")
    .describe("Commanded heave acceleration τ (eq 10), positive down");
// Outputs (state at the end of the last step)
pub const X: Var = Var::real(10, "x")
    .output()
    .unit(&M)
    .describe("Along-track position");
pub const Z: Var = Var::real(11, "z")
    .output()
    .unit(&M)
    .describe("Depth, positive down");
pub const Z_DOT: Var = Var::real(12, "z_dot")
    .output()
    .unit(&M_PER_S)
    .describe("Heave velocity, positive down");
pub const Z_DDOT: Var = Var::real(13, "z_ddot")
    .output()
    .unit(&M_PER_S2)
    .describe("Heave acceleration at the end of the last step under the τ held in it (before the next command)")
    .initial_depends_on(&[Dep::linear(&TAU)]);
pub const THETA: Var = Var::real(14, "theta")
    .output()
    .unit(&RAD)
    .describe("Pitch, positive nose up");
pub const THETA_DOT: Var = Var::real(15, "theta_dot")
    .output()
    .unit(&RAD_PER_S)
    .describe("Pitch rate");
pub const THETA_DDOT: Var = Var::real(16, "theta_ddot")
    .output()
    .unit(&RAD_PER_S2)
    .describe("Pitch acceleration at the end of the last step (eq 11)")
    .initial_depends_on(&[Dep::on(&TAU)]);
pub const Z_DDOT_START: Var = Var::real(17, "z_ddot_start")
    .output()
    .unit(&M_PER_S2)
    .describe("Heave acceleration at the start of the last step, just after its τ was applied")
    .initial_depends_on(&[Dep::linear(&TAU)]);
// Initial state
pub const X0: Var = Var::real(100, "x0")
    .parameter()
    .start(0.0)
    .unit(&M)
    .describe("Initial along-track position");
pub const Z0: Var = Var::real(101, "z0")
    .parameter()
    .start(1900.0)
    .unit(&M)
    .describe("Initial depth");
pub const Z_DOT0: Var = Var::real(102, "z_dot0")
    .parameter()
    .start(0.0)
    .unit(&M_PER_S)
    .describe("Initial heave velocity");
pub const THETA0: Var = Var::real(103, "theta0")
    .parameter()
    .start(Params::DEFAULT.theta_eq)
    .unit(&RAD)
    .describe("Initial pitch (default: θ_eq)");
pub const THETA_DOT0: Var = Var::real(104, "theta_dot0")
    .parameter()
    .start(0.0)
    .unit(&RAD_PER_S)
    .describe("Initial pitch rate");
// Table I
pub const ALPHA: Var = Var::real(110, "alpha")
    .parameter()
    .start(Params::DEFAULT.alpha)
    .unit(&PER_M)
    .describe("Quadratic drag α in α|ż|ż (Table I; eq 10 printed α|ż|, see docs/vehicle.md)");
pub const BETA: Var = Var::real(111, "beta")
    .parameter()
    .start(Params::DEFAULT.beta)
    .unit(&PER_S)
    .describe("Linear drag β (Table I)");
pub const GAMMA: Var = Var::real(112, "gamma")
    .parameter()
    .start(Params::DEFAULT.gamma)
    .unit(&M_PER_S2)
    .describe("Net buoyancy γ (Table I); negative = positively buoyant");
pub const THETA_EQ: Var = Var::real(113, "theta_eq")
    .parameter()
    .start(Params::DEFAULT.theta_eq)
    .unit(&RAD)
    .describe("Equilibrium pitch θ_eq (Table I: 354° = −6°)");
pub const K1: Var = Var::real(114, "k1")
    .parameter()
    .start(Params::DEFAULT.k1)
    .unit(&PER_S2)
    .describe("Righting moment k1 (Table I)");
pub const K2: Var = Var::real(115, "k2")
    .parameter()
    .start(Params::DEFAULT.k2)
    .unit(&PER_S)
    .describe("Damping moment k2 (Table I)");
pub const K3: Var = Var::real(116, "k3")
    .parameter()
    .start(Params::DEFAULT.k3)
    .unit(&RAD_PER_M)
    .describe("Acceleration moment k3 (Table I: −50°/m)");
pub const K4: Var = Var::real(117, "k4")
    .parameter()
    .start(Params::DEFAULT.k4)
    .unit(&RAD_PER_M_S)
    .describe("Velocity moment k4 (Table I: 3°/(m·s))");
pub const U: Var = Var::real(118, "u")
    .parameter()
    .start(Params::DEFAULT.u)
    .unit(&M_PER_S)
    .describe("Constant horizontal speed");
pub const SUBSTEP: Var = Var::real(119, "substep")
    .parameter()
    .start(DEFAULT_SUBSTEP)
    .min(1e-6)
    .max(10.0)
    .unit(&S)
    .describe("Maximum RK4 substep inside fmi2DoStep");

pub const TABLE: Table = Table {
    model_identifier: "Vehicle",
    description: "AUV heave (eq 10, quadratic drag) and pitch (eq 11) with Table I parameters; RK4 with τ held over each step",
    variables: &[
        TAU, X, Z, Z_DOT, Z_DDOT, THETA, THETA_DOT, THETA_DDOT, Z_DDOT_START, X0, Z0, Z_DOT0,
        THETA0, THETA_DOT0, ALPHA, BETA, GAMMA, THETA_EQ, K1, K2, K3, K4, U, SUBSTEP,
    ],
    enum_types: &[],
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 100.0,
        step: 0.1,
    },
    documentation: r#"<p>Heave, eq 10 with the quadratic drag of eq 13 (α is in 1/m, so only α|ż|ż is dimensionally consistent):</p>
<pre>z̈ = α|ż|ż + βż + γ + τ</pre>
<p>Pitch, eq 11 (θ − θ_eq wrapped to (−π, π]):</p>
<pre>θ̈ = k1(θ − θ_eq) + k2θ̇ + k3z̈ + k4ż</pre>
<p>Horizontal motion ẋ = u. z is depth (positive down); τ &gt; 0 pushes down; γ &lt; 0 means positively buoyant.
Integration: classical RK4 with ⌈h/substep⌉ equal substeps per communication step, τ held.
Source: fmus/vehicle/src/model.rs; tests: fmus/vehicle/src/model.rs (closed forms), fmus/vehicle/tests/ (FFI).</p>"#,
};

/// The Vehicle FMU's state: the integrator plus the command held in the last step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VehicleFmu {
    vehicle: Vehicle,
    tau_held: f64,
    start_accel: f64,
}

fn params(v: &Values) -> Params {
    Params {
        alpha: v.real(&ALPHA),
        beta: v.real(&BETA),
        gamma: v.real(&GAMMA),
        theta_eq: v.real(&THETA_EQ),
        k1: v.real(&K1),
        k2: v.real(&K2),
        k3: v.real(&K3),
        k4: v.real(&K4),
        u: v.real(&U),
    }
}

impl Model for VehicleFmu {
    const TABLE: &'static Table = &TABLE;

    fn initialize(values: &Values, _ctx: &mut Ctx) -> Result<Self, ModelError> {
        let p = params(values);
        if p.alpha > 0.0 || p.beta > 0.0 {
            return Err(ModelError::parameter(
                if p.alpha > 0.0 { ALPHA.name } else { BETA.name },
                "drag coefficients must be <= 0 (positive values make the heave unstable)",
            ));
        }
        let state = State {
            x: values.real(&X0),
            z: values.real(&Z0),
            z_dot: values.real(&Z_DOT0),
            theta: values.real(&THETA0),
            theta_dot: values.real(&THETA_DOT0),
        };
        let tau = values.real(&TAU);
        let vehicle = Vehicle::new(p, state, values.real(&SUBSTEP));
        let start_accel = vehicle.accelerations(tau).z_ddot;
        Ok(VehicleFmu {
            vehicle,
            tau_held: tau,
            start_accel,
        })
    }

    fn calculate_outputs(&mut self, values: &mut Values) {
        let s = self.vehicle.state;
        let d: Derivatives = self.vehicle.accelerations(self.tau_held);
        values.set_real(&X, s.x);
        values.set_real(&Z, s.z);
        values.set_real(&Z_DOT, s.z_dot);
        values.set_real(&Z_DDOT, d.z_ddot);
        values.set_real(&THETA, s.theta);
        values.set_real(&THETA_DOT, s.theta_dot);
        values.set_real(&THETA_DDOT, d.theta_ddot);
        values.set_real(&Z_DDOT_START, self.start_accel);
    }

    /// The kit refuses steps needing more than `MAX_WORK_PER_STEP` substeps (found by
    /// fuzzing: a host passing h = 1e300 would otherwise spin forever).
    fn step_cost(&self, h: f64) -> Option<(f64, &'static str)> {
        Some((h / self.vehicle.substep, "RK4 substeps"))
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _time: f64,
        step: f64,
        _ctx: &mut Ctx,
    ) -> Result<StepOutcome, ModelError> {
        let tau = values.real(&TAU);
        self.start_accel = self.vehicle.accelerations(tau).z_ddot;
        self.vehicle.advance(tau, step);
        self.tau_held = tau;
        Ok(StepOutcome::Continue)
    }
}

drape_export::export_fmu!(VehicleFmu);
