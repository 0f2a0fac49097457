//! The EstimatorController FMU: variable table (single source of truth) and the [`Model`]
//! glue. Estimator and controller: [`crate::model`]; gain design: [`crate::design`].

use crate::design::controller_gains;
use crate::model::{
    EcError, EcEvent, EstimatorController, Measurement, Params, DESIGN_OMEGA_N, DESIGN_ZETA,
    TABLE_I_BETA,
};
use drape_export::units::*;
use drape_export::{
    Ctx, DefaultExperiment, Dep, Model, ModelError, StepOutcome, Table, Values, Var,
};
use serde::{Deserialize, Serialize};

// Inputs (sampled at the end of the step, t_{k+1})
pub const DEPTH: Var = Var::real(1, "depth")
    .input()
    .start(1900.0)
    .unit(&M)
    .describe("Measured depth (depth sensor), positive down");
pub const DVL_VELOCITY: Var = Var::real(2, "dvl_velocity")
    .input()
    .start(0.0)
    .unit(&M_PER_S)
    .describe("Measured vertical velocity (DVL), positive down");
pub const Z_GOAL: Var = Var::real(3, "z_goal")
    .input()
    .start(1900.0)
    .unit(&M)
    .describe("Depth setpoint from the planner, positive down");
// Outputs
pub const TAU: Var = Var::real(10, "tau")
    .output()
    .unit(&M_PER_S2)
    .display("mGal")
    .describe(
        "Commanded heave acceleration for the next step (eq 9, clipped to ±tau_max), positive down",
    )
    .initial_depends_on(&[Dep::on(&DEPTH), Dep::on(&DVL_VELOCITY), Dep::on(&Z_GOAL)]);
pub const Z_EST: Var = Var::real(11, "z_est")
    .output()
    .unit(&M)
    .describe("Estimated depth (eq 14); the raw depth when estimator_enabled is false")
    .initial_depends_on(&[Dep::linear(&DEPTH)]);
pub const V_EST: Var = Var::real(12, "v_est")
    .output()
    .unit(&M_PER_S)
    .describe(
        "Estimated vertical velocity (eq 15); the raw DVL velocity when estimator_enabled is false",
    )
    .initial_depends_on(&[Dep::linear(&DVL_VELOCITY)]);
pub const SATURATED_COMMANDS: Var = Var::integer(1, "saturated_commands").output().describe(
    "Number of commands clipped to tau_max so far (the first one is logged under logLimits; saturation returns fmi2OK)",
)
    .initial_depends_on(&[Dep::on(&DEPTH), Dep::on(&DVL_VELOCITY), Dep::on(&Z_GOAL)]);
// Parameters
pub const ALPHA_P: Var = Var::real(100, "alpha_p")
    .parameter()
    .start(Params::DEFAULT.alpha_p)
    .unit(&PER_M)
    .describe("Estimator model quadratic drag α′ (eq 15); default 0.9·α of Table I");
pub const BETA_P: Var = Var::real(101, "beta_p")
    .parameter()
    .start(Params::DEFAULT.beta_p)
    .unit(&PER_S)
    .describe("Estimator model linear drag β′ (eq 15); default 0.9·β of Table I");
pub const GAMMA_P: Var = Var::real(102, "gamma_p")
    .parameter()
    .start(Params::DEFAULT.gamma_p)
    .unit(&M_PER_S2)
    .describe("Estimator model net buoyancy γ′ (eq 15); default 0.9·γ of Table I");
pub const C1: Var = Var::real(103, "c1")
    .parameter()
    .start(Params::DEFAULT.c1)
    .unit(&PER_S2)
    .describe("PD proportional gain C1 (eq 9) = ω_n², ω_n = 0.2 rad/s");
pub const C2: Var = Var::real(104, "c2")
    .parameter()
    .start(Params::DEFAULT.c2)
    .unit(&PER_S)
    .describe("PD derivative gain C2 (eq 9) = −(2ζω_n + β), ζ = 0.7; negative with z down");
pub const L1: Var = Var::real(105, "l1")
    .parameter()
    .start(Params::DEFAULT.l1)
    .min(0.0)
    .unit(&PER_S)
    .describe("Observer depth gain L1 (eq 14), steady-state Kalman design");
pub const L2: Var = Var::real(106, "l2")
    .parameter()
    .start(Params::DEFAULT.l2)
    .min(0.0)
    .unit(&PER_S)
    .describe("Observer velocity gain L2 (eq 15), steady-state Kalman design");
pub const TAU_MAX: Var = Var::real(107, "tau_max")
    .parameter()
    .start(Params::DEFAULT.tau_max)
    .unit(&M_PER_S2)
    .describe("Thrust limit |τ| ≤ tau_max (terminal heave speed ≈ 0.52 m/s at the default)");
pub const SUBSTEP: Var = Var::real(108, "substep")
    .parameter()
    .start(Params::DEFAULT.substep)
    .min(1e-6)
    .max(10.0)
    .unit(&S)
    .describe("Maximum observer substep: RK4 for the velocity (reduced further so that its rate·substep ≤ 0.5), the depth solved exactly");
pub const DESIGN_OMEGA_N_VAR: Var = Var::real(109, "design_omega_n")
    .parameter()
    .start(DESIGN_OMEGA_N)
    .min(0.0)
    .unit(&PER_S)
    .describe("Closed-loop natural frequency ω_n (rad/s) of C1, C2 when gains_from_design");
pub const DESIGN_ZETA_VAR: Var = Var::real(110, "design_zeta")
    .parameter()
    .start(DESIGN_ZETA)
    .min(0.0)
    .describe("Closed-loop damping ratio ζ of C1, C2 when gains_from_design");
pub const GAINS_FROM_DESIGN: Var = Var::boolean(2, "gains_from_design")
    .parameter()
    .start_bool(false)
    .describe("true: C1 = ω_n², C2 = −(2ζω_n + β) from design_omega_n, design_zeta and Table I's β, replacing c1, c2");
pub const ESTIMATOR_ENABLED: Var = Var::boolean(1, "estimator_enabled")
    .parameter()
    .start_bool(true)
    .describe("false: the controller uses the raw depth and DVL, and z_est/v_est echo them");

pub const TABLE: Table = Table {
    model_identifier: "EstimatorController",
    description: "State estimator (eqs 12-15, model parameters 10 % off Table I) and PD depth controller (eq 9) at the sensor rate",
    variables: &[
        DEPTH,
        DVL_VELOCITY,
        Z_GOAL,
        TAU,
        Z_EST,
        V_EST,
        SATURATED_COMMANDS,
        ALPHA_P,
        BETA_P,
        GAMMA_P,
        C1,
        C2,
        L1,
        L2,
        TAU_MAX,
        SUBSTEP,
        DESIGN_OMEGA_N_VAR,
        DESIGN_ZETA_VAR,
        GAINS_FROM_DESIGN,
        ESTIMATOR_ENABLED,
    ],
    enum_types: &[],
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 100.0,
        step: 0.1,
    },
    documentation: r#"<p>Observer, eqs 14-15 (the drag uses the estimated velocity v_est), integrated over each step with RK4,
the command τ of the step and the newest measurements held:</p>
<pre>ż_est = v_est + L1 (z_meas − z_est)
v̇_est = α′|v_est|v_est + β′v_est + γ′ + τ + L2 (v_meas − v_est)</pre>
<p>Controller, eq 9, clipped to ±tau_max (first clip logged once per run):</p>
<pre>τ = C1 (z_goal − z_est) + C2 v_est</pre>
<p>z is depth (positive down): C1 &gt; 0, C2 &lt; 0. At step k→k+1 the inputs are the measurements and setpoint at
t_{k+1}; the output τ is applied by the vehicle during the next step. With estimator_enabled = false the raw
measurements replace z_est, v_est. Design of C1, C2, L1, L2: docs/estimator-controller.md.
Source: fmus/estimator_controller/src/model.rs.</p>"#,
};

/// The FMU's state: the model (estimates, held command, saturation bookkeeping).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EstimatorControllerFmu {
    ec: EstimatorController,
}

fn params(v: &Values) -> Params {
    let (c1, c2) = if v.boolean(&GAINS_FROM_DESIGN) {
        controller_gains(
            v.real(&DESIGN_OMEGA_N_VAR),
            v.real(&DESIGN_ZETA_VAR),
            TABLE_I_BETA,
        )
    } else {
        (v.real(&C1), v.real(&C2))
    };
    Params {
        alpha_p: v.real(&ALPHA_P),
        beta_p: v.real(&BETA_P),
        gamma_p: v.real(&GAMMA_P),
        c1,
        c2,
        l1: v.real(&L1),
        l2: v.real(&L2),
        tau_max: v.real(&TAU_MAX),
        estimator_enabled: v.boolean(&ESTIMATOR_ENABLED),
        substep: v.real(&SUBSTEP),
    }
}

fn measurement(v: &Values) -> Measurement {
    Measurement {
        depth: v.real(&DEPTH),
        dvl_velocity: v.real(&DVL_VELOCITY),
    }
}

fn to_model_error(e: EcError) -> ModelError {
    match e {
        EcError::InvalidParameter { name, .. } => ModelError::parameter(name, e.to_string()),
        EcError::NonFiniteInput { name, .. } => ModelError::input(name, e.to_string()),
        EcError::InvalidStep(_) => ModelError::other(e),
    }
}

fn log_event(ctx: &mut Ctx, time: f64, event: Option<EcEvent>) {
    if let Some(EcEvent::FirstSaturation {
        tau_unsaturated,
        tau,
    }) = event
    {
        ctx.limit(&format!(
            "t = {time} s: thrust saturated (τ = {tau_unsaturated:.6} m/s² clipped to {tau:.6}); \
             reported once per run, see the saturated_commands output"
        ));
    }
}

impl Model for EstimatorControllerFmu {
    const TABLE: &'static Table = &TABLE;

    fn initialize(values: &Values, ctx: &mut Ctx) -> Result<Self, ModelError> {
        let (ec, out) =
            EstimatorController::new(params(values), measurement(values), values.real(&Z_GOAL))
                .map_err(to_model_error)?;
        log_event(ctx, 0.0, out.event);
        Ok(EstimatorControllerFmu { ec })
    }

    fn calculate_outputs(&mut self, values: &mut Values) {
        values.set_real(&TAU, self.ec.tau);
        values.set_real(&Z_EST, self.ec.z_est);
        values.set_real(&V_EST, self.ec.v_est);
        values.set_integer(
            &SATURATED_COMMANDS,
            self.ec.saturated_commands.min(i32::MAX as u64) as i32,
        );
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        ctx: &mut Ctx,
    ) -> Result<StepOutcome, ModelError> {
        let out = self
            .ec
            .step(measurement(values), values.real(&Z_GOAL), step)
            .map_err(to_model_error)?;
        log_event(ctx, time + step, out.event);
        Ok(StepOutcome::Continue)
    }
}

drape_export::export_fmu!(EstimatorControllerFmu);

#[cfg(test)]
mod design_tests {
    use crate::design::controller_gains;
    use crate::model::{Params, TABLE_I_BETA};

    #[test]
    fn the_fmus_design_parameters_reproduce_the_default_gains_bit_for_bit() {
        // `gains_from_design` with the start values of design_omega_n, design_zeta must fly the
        // same loop as the default c1, c2 (the study's bandwidth sweep relies on it).
        let (s, d) = (&super::DESIGN_OMEGA_N_VAR, &super::DESIGN_ZETA_VAR);
        let real = |v: &drape_export::Var| match v.start {
            drape_export::table::Start::Real(x) => x,
            _ => panic!("{} has no Real start", v.name),
        };
        let (c1, c2) = controller_gains(real(s), real(d), TABLE_I_BETA);
        assert_eq!(c1.to_bits(), Params::DEFAULT.c1.to_bits());
        assert_eq!(c2.to_bits(), Params::DEFAULT.c2.to_bits());
        // and another ω_n moves both gains
        let (c1b, c2b) = controller_gains(0.3, real(d), TABLE_I_BETA);
        assert!((c1b - 0.09).abs() < 1e-15 && c2b < c2);
    }
}
