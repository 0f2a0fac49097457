//! The fixed-step master algorithm.
//!
//! Time is an integer tick count `k`; `t_k = start + k·h` is computed from `k` (never
//! accumulated), as the double nearest to the exact decimal value when `h` has a short
//! decimal form (0.1 → t_3 = 0.3, not 0.30000000000000004). A component with step
//! multiplier `m` steps at ticks `k ≡ 0 (mod m)` from `t_k` to `t_{k+m}`.
//!
//! **Gauss-Seidel** (default), tick `k`:
//! 1. the values of all delayed connections' sources are snapshot (their values at the end
//!    of tick `k-1`);
//! 2. for each component in topological order that steps at `k`: its inputs are set
//!    (non-delayed: the source's latest output, i.e. from this tick if the source stepped at
//!    `k`, which it did before us since it precedes us in the order; delayed: the snapshot),
//!    it steps, and its outputs are read.
//!
//! **Jacobi**: every component that steps at `k` gets all its inputs from the outputs as
//! they were at the end of tick `k-1`, then all step, then all outputs are read.
//!
//! A decimated component's outputs are held between its steps (the value produced at its
//! last step, which for a step `t_k → t_{k+m}` is the value at `t_{k+m}`).
//!
//! **Initialization** (before tick 0), see [`Master::initialize`].
//!
//! The hot path allocates nothing: value references, buffers and input sources are resolved
//! when the master is built; each component gets one batched set and one batched get per
//! value space it uses per step.

use crate::buffers::Buffers;
use crate::graph::{self, ComponentDecl, ConnectionError, Plan};
use crate::observer::{Column, Observer, ObserverError, Outcome, Sample};
use crate::slave::{Causality, FmiStatus, Slave, SlaveError, Space, Value, ValueRef, Variable};
use crate::ssp::{ConnectionSpec, ConnectorSpec};
use crate::transform::Conversion;

/// Jacobi or Gauss-Seidel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    #[default]
    GaussSeidel,
    Jacobi,
}

impl Algorithm {
    /// How the connection checks treat a loop of undelayed connections: an algebraic loop
    /// under Gauss-Seidel, no loop at all under Jacobi (every input reads the previous tick).
    pub(crate) fn loops(self) -> graph::Loops {
        match self {
            Algorithm::GaussSeidel => graph::Loops::Refuse,
            Algorithm::Jacobi => graph::Loops::Allow,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        }
    }
}

/// The default communication step, s.
pub const DEFAULT_STEP: f64 = 0.1;

/// Maps tick counts to times without drift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub start: f64,
    pub step: f64,
    /// `step = mantissa / 10^exponent` exactly in decimal, when that is short; with
    /// `10f64.powi(exponent)`, computed once (span runs for every component-step).
    decimal: Option<(u64, i32, f64)>,
}

impl Clock {
    pub fn new(start: f64, step: f64) -> Clock {
        // Shortest round-trip decimal of `step`, e.g. "0.1" or "1e-5".
        let text = format!("{step:e}");
        let decimal = (|| {
            let (m, e) = text.split_once('e')?;
            let e: i32 = e.parse().ok()?;
            let (int, frac) = m.split_once('.').unwrap_or((m, ""));
            let digits = format!("{int}{frac}");
            let mant: u64 = digits.parse().ok()?;
            let exp = frac.len() as i32 - e;
            if (0..=22).contains(&exp) && mant < (1 << 20) {
                Some((mant, exp, 10f64.powi(exp)))
            } else {
                None
            }
        })();
        Clock {
            start,
            step,
            decimal,
        }
    }

    /// `t_k`.
    pub fn time(&self, k: u64) -> f64 {
        self.start + self.span(k)
    }

    /// The length of `k` base steps.
    pub fn span(&self, k: u64) -> f64 {
        match self.decimal {
            Some((m, _, pow10)) if k.checked_mul(m).is_some_and(|x| x < (1 << 53)) => {
                (k * m) as f64 / pow10
            }
            _ => k as f64 * self.step,
        }
    }

    /// The number of ticks from `start` to `stop`, if `stop` is (within 1e-6 of a tick) on the grid.
    pub fn ticks_until(&self, stop: f64) -> Option<u64> {
        let n = (stop - self.start) / self.step;
        let r = n.round();
        if r >= 0.0 && (n - r).abs() < 1e-6 && r < 9.0e15 {
            Some(r as u64)
        } else {
            None
        }
    }
}

/// One component handed to the master.
pub struct ComponentSetup {
    pub name: String,
    pub slave: Box<dyn Slave>,
    /// Steps every `multiplier` base ticks (≥ 1).
    pub multiplier: u32,
    /// Values set before initialization (parameters, start values), by value reference.
    pub parameters: Vec<(Space, ValueRef, Value)>,
    /// Connectors declared in the system file (checked against the model).
    pub connectors: Vec<ConnectorSpec>,
    /// Variables recorded each step besides the outputs, when asked for by name (aliases,
    /// locals, inputs): extra columns `<component>.<name>`, [`Column::on_request`].
    pub observed: Vec<String>,
    /// Variables read once after initialization (parameters, calculated parameters,
    /// constants): [`Master::fixed_values`], handed to observers before they start.
    pub fixed: Vec<String>,
}

impl ComponentSetup {
    pub fn new(name: &str, slave: Box<dyn Slave>) -> ComponentSetup {
        ComponentSetup {
            name: name.into(),
            slave,
            multiplier: 1,
            parameters: Vec::new(),
            connectors: Vec::new(),
            observed: Vec::new(),
            fixed: Vec::new(),
        }
    }
    pub fn multiplier(mut self, m: u32) -> Self {
        self.multiplier = m;
        self
    }
}

/// Options of the master.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterOptions {
    pub algorithm: Algorithm,
    pub base_step: f64,
    pub start_time: f64,
    /// Passed to fmi2SetupExperiment.
    pub stop_time: Option<f64>,
    /// What to do when a component returns fmi2Discard from fmi2DoStep.
    pub discard: DiscardPolicy,
}

impl Default for MasterOptions {
    fn default() -> Self {
        MasterOptions {
            algorithm: Algorithm::GaussSeidel,
            base_step: DEFAULT_STEP,
            start_time: 0.0,
            stop_time: None,
            discard: DiscardPolicy::Stop,
        }
    }
}

/// Handling of fmi2Discard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DiscardPolicy {
    /// Stop the run (default).
    #[default]
    Stop,
    /// For components that can get and set their state (canGetAndSetFMUstate) and take steps
    /// of any length (canHandleVariableCommunicationStepSize): save the state before every
    /// step; on Discard restore it and redo the step as two halves, each
    /// retried the same way, at most `max_halvings` levels deep (the inputs stay those set
    /// for the whole step). Components without state support stop the run as with `Stop`.
    Retry { max_halvings: u32 },
}

/// Steps one component under a discard policy; returns the number of retries made.
fn step_component(
    slave: &mut dyn Slave,
    t: f64,
    h: f64,
    policy: DiscardPolicy,
) -> Result<u64, SlaveError> {
    match policy {
        // Halving needs both capabilities: restoring the state, and steps of other lengths.
        DiscardPolicy::Retry { max_halvings } if retryable(slave.info()) => {
            attempt(slave, t, h, max_halvings)
        }
        // No rollback will follow: noSetFMUStatePriorToCurrentPoint = true, as fmpy and
        // libcosim pass it.
        _ => slave.do_step(t, h, true).map(|()| 0),
    }
}

/// Can a discarded step of this component be redone as halves? (canGetAndSetFMUstate and
/// canHandleVariableCommunicationStepSize.)
fn retryable(info: &crate::slave::ModelInfo) -> bool {
    info.can_get_and_set_state && info.can_handle_variable_step
}

fn attempt(slave: &mut dyn Slave, t: f64, h: f64, depth: u32) -> Result<u64, SlaveError> {
    slave.save_state()?;
    // The state saved above may be restored: noSetFMUStatePriorToCurrentPoint = false.
    match slave.do_step(t, h, false) {
        Ok(()) => Ok(0),
        // A component that asks to end the simulation is not retried.
        Err(SlaveError::Status {
            status: FmiStatus::Discard,
            ..
        }) if depth > 0 && !slave.terminated() => {
            slave.restore_state()?;
            let half = h / 2.0;
            let a = attempt(slave, t, half, depth - 1)?;
            let b = attempt(slave, t + half, half, depth - 1)?;
            Ok(1 + a + b)
        }
        Err(e) => Err(e),
    }
}

/// Why a master could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{} connection problem(s):\n  - {}", .0.len(), .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n  - "))]
    Connections(Vec<ConnectionError>),
    #[error("component {component:?}: step multiplier must be at least 1")]
    Multiplier { component: String },
    #[error("base step {0} must be positive and finite")]
    Step(f64),
    #[error("component name {0:?} is used twice")]
    DuplicateName(String),
    #[error("component {component:?} has no variable {variable:?} to record{note}")]
    UnknownVariable {
        component: String,
        variable: String,
        /// Why, when the model has the name but drape cannot record it (an FMI 3.0 array, …).
        note: String,
    },
}

/// A failure during initialization or stepping. Names the component, the call and the time.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(
        "component {component:?} failed at t = {time} s (tick {tick}) during {phase}: {source}"
    )]
    Slave {
        component: String,
        tick: u64,
        time: f64,
        phase: &'static str,
        #[source]
        source: SlaveError,
    },
    /// Not a failure: `component` returned fmi2Discard (or fmi2Error) from the step from
    /// `time` and answered fmi2Terminated = true; the run ends at `time`.
    #[error("component {component:?} ended the simulation at t = {time} s (tick {tick}): fmi2DoStep returned {status} and fmi2Terminated is true")]
    Terminated {
        component: String,
        tick: u64,
        time: f64,
        status: FmiStatus,
    },
    #[error("observer failed at t = {time} s: {source}")]
    Observer {
        time: f64,
        #[source]
        source: ObserverError,
    },
}

impl SimError {
    /// The FMI status behind a component failure.
    pub fn slave_error(&self) -> Option<&SlaveError> {
        match self {
            SimError::Slave { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Where one input slot takes its value from.
#[derive(Debug, Clone)]
struct Source {
    space: Space,
    /// Index of the input slot in the target's input buffers.
    slot: usize,
    component: usize,
    /// Index in the source's output buffers.
    from_slot: usize,
    /// Index into the delayed snapshot, for delayed links.
    delayed: Option<usize>,
    /// The link's unit conversion or transformation, applied on every copy.
    conversion: Option<Conversion>,
}

struct Component {
    name: String,
    slave: Box<dyn Slave>,
    multiplier: u64,
    parameters: Vec<(Space, ValueRef, Value)>,
    inputs: Buffers,
    sources: Vec<Source>,
    initialized: bool,
}

/// The master: components, their buffers and the stepping plan.
pub struct Master {
    components: Vec<Component>,
    /// Output buffers, one per component (separate from `components` for borrowing).
    outputs: Vec<Buffers>,
    order: Vec<usize>,
    /// Delayed links: (source component, space, source slot, snapshot slot in that space);
    /// and their snapshot.
    delayed_sources: Vec<(usize, Space, usize, usize)>,
    snapshot: Buffers,
    columns: Vec<Column>,
    /// Values to read once after initialization: (component, column name, variable).
    fixed: Vec<(usize, String, Variable)>,
    fixed_values: Vec<(String, Value)>,
    clock: Clock,
    options: MasterOptions,
    tick: u64,
    initialized: bool,
    retries: u64,
}

impl std::fmt::Debug for Master {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Master")
            .field("components", &self.component_names())
            .field("order", &self.order)
            .field("tick", &self.tick)
            .finish()
    }
}

impl Master {
    /// Checks the connections against the components' model descriptions and resolves every
    /// buffer. Every output of every component is a column (`component.variable`); observers
    /// may select a subset.
    pub fn new(
        setups: Vec<ComponentSetup>,
        connections: &[ConnectionSpec],
        options: MasterOptions,
    ) -> Result<Master, BuildError> {
        if !(options.base_step > 0.0 && options.base_step.is_finite()) {
            return Err(BuildError::Step(options.base_step));
        }
        for (i, s) in setups.iter().enumerate() {
            if s.multiplier == 0 {
                return Err(BuildError::Multiplier {
                    component: s.name.clone(),
                });
            }
            if setups[..i].iter().any(|o| o.name == s.name) {
                return Err(BuildError::DuplicateName(s.name.clone()));
            }
        }
        let plan: Plan = {
            let decls: Vec<ComponentDecl<'_>> = setups
                .iter()
                .map(|s| ComponentDecl {
                    name: &s.name,
                    info: s.slave.info(),
                    connectors: &s.connectors,
                })
                .collect();
            graph::check_with(&decls, connections, options.algorithm.loops())
                .map_err(BuildError::Connections)?
        };

        // Output buffers: every output of every component, in model order.
        let mut outputs: Vec<Buffers> = Vec::with_capacity(setups.len());
        let mut columns = Vec::new();
        for (ci, s) in setups.iter().enumerate() {
            let mut b = Buffers::default();
            for v in s
                .slave
                .info()
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
            {
                let slot = b.push(v.ty.space(), v.vr, v.start.as_ref());
                columns.push(column(ci, &s.name, &v.name, v, slot, false));
            }
            for name in &s.observed {
                let info = s.slave.info();
                let Some(v) = info.variable(name) else {
                    return Err(BuildError::UnknownVariable {
                        component: s.name.clone(),
                        variable: name.clone(),
                        note: info.missing_note(name),
                    });
                };
                let slot = b.push(v.ty.space(), v.vr, v.start.as_ref());
                columns.push(column(ci, &s.name, name, v, slot, true));
            }
            outputs.push(b);
        }
        let mut fixed = Vec::new();
        for (ci, s) in setups.iter().enumerate() {
            for name in &s.fixed {
                let Some(v) = s.slave.info().variable(name) else {
                    return Err(BuildError::UnknownVariable {
                        component: s.name.clone(),
                        variable: name.clone(),
                        note: s.slave.info().missing_note(name),
                    });
                };
                fixed.push((ci, format!("{}.{name}", s.name), v.clone()));
            }
        }

        let mut components: Vec<Component> = setups
            .into_iter()
            .map(|s| Component {
                name: s.name,
                slave: s.slave,
                multiplier: u64::from(s.multiplier),
                parameters: s.parameters,
                inputs: Buffers::default(),
                sources: Vec::new(),
                initialized: false,
            })
            .collect();
        let mut delayed_sources = Vec::new();
        let mut snapshot = Buffers::default();
        for l in &plan.links {
            let from_slot = outputs[l.from_component]
                .slot(l.space, l.from_vr)
                .unwrap_or_default();
            let delayed = if l.delayed {
                let d = snapshot.push(l.space, 0, None);
                delayed_sources.push((l.from_component, l.space, from_slot, d));
                Some(d)
            } else {
                None
            };
            let target = &mut components[l.to_component];
            let start = target
                .slave
                .info()
                .variables
                .iter()
                .find(|v| v.vr == l.to_vr && v.ty.space() == l.space)
                .and_then(|v| v.start.clone());
            let slot = target.inputs.push(l.space, l.to_vr, start.as_ref());
            target.sources.push(Source {
                space: l.space,
                slot,
                component: l.from_component,
                from_slot,
                delayed,
                conversion: l.conversion.clone(),
            });
        }
        Ok(Master {
            components,
            outputs,
            order: plan.order,
            delayed_sources,
            snapshot,
            columns,
            fixed,
            fixed_values: Vec::new(),
            clock: Clock::new(options.start_time, options.base_step),
            options,
            tick: 0,
            initialized: false,
            retries: 0,
        })
    }

    pub fn component_names(&self) -> Vec<&str> {
        self.components.iter().map(|c| c.name.as_str()).collect()
    }

    /// Component names in stepping order.
    pub fn order(&self) -> Vec<&str> {
        self.order
            .iter()
            .map(|&i| self.components[i].name.as_str())
            .collect()
    }

    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The names of the values read once after initialization ([`ComponentSetup::fixed`]).
    pub fn fixed_names(&self) -> impl Iterator<Item = &str> {
        self.fixed.iter().map(|(_, n, _)| n.as_str())
    }

    /// Those values, once [`Master::initialize`] has read them.
    pub fn fixed_values(&self) -> &[(String, Value)] {
        &self.fixed_values
    }

    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// How many discarded steps were redone as halves (with [`DiscardPolicy::Retry`]).
    pub fn discard_retries(&self) -> u64 {
        self.retries
    }

    pub fn time(&self) -> f64 {
        self.clock.time(self.tick)
    }

    pub fn options(&self) -> &MasterOptions {
        &self.options
    }

    /// The current values of all columns.
    pub fn sample(&self) -> Sample<'_> {
        Sample {
            outputs: &self.outputs,
        }
    }

    /// Access to one component's slave (e.g. to read parameters for a header).
    pub fn slave_mut(&mut self, name: &str) -> Option<&mut dyn Slave> {
        self.components
            .iter_mut()
            .find(|c| c.name == name)
            .map(|c| &mut *c.slave as &mut dyn Slave)
    }

    fn fail(&self, ci: usize, phase: &'static str, source: SlaveError) -> SimError {
        SimError::Slave {
            component: self.components[ci].name.clone(),
            tick: self.tick,
            time: self.time(),
            phase,
            source,
        }
    }

    /// A failed step: a termination request if the component says so, else a failure.
    fn step_failed(&mut self, ci: usize, e: SlaveError) -> SimError {
        let status = e.status();
        if matches!(status, FmiStatus::Discard | FmiStatus::Error)
            && self.components[ci].slave.terminated()
        {
            return SimError::Terminated {
                component: self.components[ci].name.clone(),
                tick: self.tick,
                time: self.time(),
                status,
            };
        }
        self.fail(ci, self.step_phase(ci, &e), e)
    }

    fn step_phase(&self, ci: usize, e: &SlaveError) -> &'static str {
        let retried = matches!(self.options.discard, DiscardPolicy::Retry { max_halvings } if max_halvings > 0)
            && retryable(self.components[ci].slave.info())
            && e.status() == FmiStatus::Discard;
        // Named as the component's FMI version names the call (the error's function says).
        match (retried, e.function().starts_with("fmi3")) {
            (true, false) => "fmi2DoStep (still discarded after halving the step)",
            (true, true) => "fmi3DoStep (still discarded after halving the step)",
            (false, false) => "fmi2DoStep",
            (false, true) => "fmi3DoStep",
        }
    }

    fn gather_inputs(&mut self, ci: usize) {
        let c = &mut self.components[ci];
        for s in &c.sources {
            let (buf, idx) = match s.delayed {
                Some(d) => (&self.snapshot, d),
                None => (&self.outputs[s.component], s.from_slot),
            };
            c.inputs
                .copy_slot_converted(s.space, s.slot, buf, idx, s.conversion.as_ref());
        }
    }

    /// Whether component `ci` steps at tick `k` (its multiplier divides `k`).
    fn due(&self, ci: usize, k: u64) -> bool {
        k.is_multiple_of(self.components[ci].multiplier)
    }

    /// Writes `ci`'s input buffer and steps it over its own span from `t`.
    fn set_inputs_and_step(&mut self, ci: usize, t: f64) -> Result<(), SimError> {
        let h = self.clock.span(self.components[ci].multiplier);
        let c = &mut self.components[ci];
        let r = c.inputs.write(&mut *c.slave);
        r.map_err(|e| self.fail(ci, "setting inputs", e))?;
        let c = &mut self.components[ci];
        match step_component(&mut *c.slave, t, h, self.options.discard) {
            Ok(n) => {
                self.retries += n;
                Ok(())
            }
            Err(e) => Err(self.step_failed(ci, e)),
        }
    }

    /// Reads `ci`'s outputs into its output buffer.
    fn read_outputs(&mut self, ci: usize) -> Result<(), SimError> {
        let r = self.outputs[ci].read(&mut *self.components[ci].slave);
        r.map_err(|e| self.fail(ci, "reading outputs", e))
    }

    /// Initializes every component, one at a time in stepping order:
    /// 1. `fmi2SetupExperiment(start, stop)` (all components, declaration order);
    /// 2. then for each component in stepping order: set its parameters and start-value
    ///    overrides; `fmi2EnterInitializationMode`; set its connected inputs from sources that
    ///    are already initialized (every non-delayed source is, since it precedes it in the
    ///    order; a delayed input whose source comes later keeps its own start value);
    ///    `fmi2ExitInitializationMode`; read its outputs.
    ///
    /// After this, the outputs are the values at `t_0` and the first row can be recorded.
    pub fn initialize(&mut self) -> Result<(), SimError> {
        let start = self.options.start_time;
        let stop = self.options.stop_time;
        for ci in 0..self.components.len() {
            let r = self.components[ci].slave.setup_experiment(start, stop);
            r.map_err(|e| self.fail(ci, "fmi2SetupExperiment", e))?;
        }
        for oi in 0..self.order.len() {
            let ci = self.order[oi];
            let params = std::mem::take(&mut self.components[ci].parameters);
            for (_, vr, value) in &params {
                let r = crate::slave::set_value(&mut *self.components[ci].slave, *vr, value);
                r.map_err(|e| self.fail(ci, "setting parameters", e))?;
            }
            self.components[ci].parameters = params;
            let r = self.components[ci].slave.enter_initialization_mode();
            r.map_err(|e| self.fail(ci, "fmi2EnterInitializationMode", e))?;
            // Inputs from already-initialized sources only.
            let mut partial = Buffers::default();
            {
                let c = &self.components[ci];
                for s in &c.sources {
                    if !self.components[s.component].initialized {
                        continue;
                    }
                    let buf = &self.outputs[s.component];
                    let (vr, v) = match s.space {
                        Space::Real => (
                            c.inputs.real_vrs[s.slot],
                            Value::Real(buf.real[s.from_slot]),
                        ),
                        Space::Integer => (
                            c.inputs.int_vrs[s.slot],
                            Value::Integer(buf.int[s.from_slot]),
                        ),
                        Space::Boolean => (
                            c.inputs.bool_vrs[s.slot],
                            Value::Boolean(buf.bool[s.from_slot]),
                        ),
                        Space::String => (
                            c.inputs.str_vrs[s.slot],
                            Value::String(buf.str[s.from_slot].clone()),
                        ),
                    };
                    let v = match &s.conversion {
                        Some(conv) => conv.value(v),
                        None => v,
                    };
                    partial.push(s.space, vr, Some(&v));
                }
            }
            let r = partial.write(&mut *self.components[ci].slave);
            r.map_err(|e| self.fail(ci, "setting inputs during initialization", e))?;
            let r = self.components[ci].slave.exit_initialization_mode();
            r.map_err(|e| self.fail(ci, "fmi2ExitInitializationMode", e))?;
            let r = self.outputs[ci].read(&mut *self.components[ci].slave);
            r.map_err(|e| self.fail(ci, "reading outputs after initialization", e))?;
            self.components[ci].initialized = true;
        }
        let mut values = Vec::with_capacity(self.fixed.len());
        for (ci, name, v) in &self.fixed {
            match crate::slave::get_value(&mut *self.components[*ci].slave, v) {
                Ok(x) => values.push((name.clone(), x)),
                Err(e) => return Err(self.fail(*ci, "reading values after initialization", e)),
            }
        }
        self.fixed_values = values;
        self.initialized = true;
        Ok(())
    }

    /// Advances one base tick. See the module documentation for the exact semantics.
    pub fn step(&mut self) -> Result<(), SimError> {
        let k = self.tick;
        let t = self.clock.time(k);
        match self.options.algorithm {
            Algorithm::GaussSeidel => {
                for &(ci, space, slot, d) in &self.delayed_sources {
                    self.snapshot.copy_slot(space, d, &self.outputs[ci], slot);
                }
                for oi in 0..self.order.len() {
                    let ci = self.order[oi];
                    if self.due(ci, k) {
                        self.gather_inputs(ci);
                        self.set_inputs_and_step(ci, t)?;
                        self.read_outputs(ci)?;
                    }
                }
            }
            Algorithm::Jacobi => {
                // Delayed and non-delayed links alike read the end of tick k-1.
                for oi in 0..self.order.len() {
                    let ci = self.order[oi];
                    if self.due(ci, k) {
                        let c = &mut self.components[ci];
                        for s in &c.sources {
                            c.inputs.copy_slot_converted(
                                s.space,
                                s.slot,
                                &self.outputs[s.component],
                                s.from_slot,
                                s.conversion.as_ref(),
                            );
                        }
                    }
                }
                for oi in 0..self.order.len() {
                    let ci = self.order[oi];
                    if self.due(ci, k) {
                        self.set_inputs_and_step(ci, t)?;
                    }
                }
                for oi in 0..self.order.len() {
                    let ci = self.order[oi];
                    if self.due(ci, k) {
                        self.read_outputs(ci)?;
                    }
                }
            }
        }
        self.tick += 1;
        Ok(())
    }

    /// Calls fmi2Terminate on every component (after a successful run).
    pub fn terminate(&mut self) -> Result<(), SimError> {
        for ci in 0..self.components.len() {
            let r = self.components[ci].slave.terminate();
            r.map_err(|e| self.fail(ci, "fmi2Terminate", e))?;
        }
        Ok(())
    }

    /// fmi2Terminate on every component after `requester` asked to end the simulation. The
    /// requester's own answer is not checked: after fmi2Error it may refuse every call.
    fn terminate_after_request(&mut self, requester: &str) -> Result<(), SimError> {
        for ci in 0..self.components.len() {
            let r = self.components[ci].slave.terminate();
            if self.components[ci].name != requester {
                r.map_err(|e| self.fail(ci, "fmi2Terminate", e))?;
            }
        }
        Ok(())
    }

    /// Initializes (if not yet done), records `t_0`, runs `ticks` ticks recording after each,
    /// and terminates. Observers are always finished with the outcome, also on failure, so
    /// everything recorded up to the last completed tick is kept.
    pub fn run(
        &mut self,
        ticks: u64,
        observers: &mut [&mut dyn Observer],
    ) -> Result<Outcome, SimError> {
        // Initialized first, so the values that cannot change reach the observers' headers.
        let init = if self.initialized {
            Ok(())
        } else {
            self.initialize()
        };
        for o in observers.iter_mut() {
            // t_0 and one row per tick.
            o.expect_rows(ticks.saturating_add(1));
            o.fixed(&self.fixed_values);
            o.start(&self.columns)
                .map_err(|source| SimError::Observer {
                    time: self.time(),
                    source,
                })?;
        }
        let mut result = init.and_then(|()| self.run_inner(ticks, observers));
        // A termination request ends the run cleanly: terminate every component, then
        // report the request (or the failure of fmi2Terminate) as the outcome.
        let mut terminated = None;
        if let Err(SimError::Terminated {
            component,
            time,
            status,
            ..
        }) = &result
        {
            let (component, time, status) = (component.clone(), *time, *status);
            // The requester's last row: where it says it got to (fmi2LastSuccessfulTime).
            let end = match self.final_row(&component, time, status) {
                Some(end) => match self.record_at(end, observers) {
                    Ok(()) => end,
                    Err(e) => {
                        result = Err(e);
                        time
                    }
                },
                None => time,
            };
            terminated = Some((component.clone(), end));
            if !matches!(result, Err(SimError::Observer { .. })) {
                result = self.terminate_after_request(&component);
            }
        }
        let outcome = match (&result, terminated) {
            (Ok(()), Some((component, time))) => Outcome::Terminated {
                ticks: self.tick,
                component,
                time,
            },
            (Ok(()), None) => Outcome::Completed { ticks: self.tick },
            (Err(e), _) => Outcome::Failed {
                ticks: self.tick,
                message: e.to_string(),
            },
        };
        let mut finish_err = None;
        for o in observers.iter_mut() {
            if let Err(source) = o.finish(&outcome) {
                finish_err.get_or_insert(SimError::Observer {
                    time: self.time(),
                    source,
                });
            }
        }
        result?;
        if let Some(e) = finish_err {
            return Err(e);
        }
        Ok(outcome)
    }

    fn run_inner(
        &mut self,
        ticks: u64,
        observers: &mut [&mut dyn Observer],
    ) -> Result<(), SimError> {
        if !self.initialized {
            self.initialize()?;
        }
        self.record(observers)?;
        let end = self.tick + ticks;
        while self.tick < end {
            self.step()?;
            self.record(observers)?;
        }
        self.terminate()
    }

    /// After `requester` asked to end the simulation in the step from `time`: the time it
    /// reached, when it says (fmi2LastSuccessfulTime) and that lies inside the refused step,
    /// with its outputs read there. Not after fmi2Error (only fmi2FreeInstance may follow),
    /// nor when reading fails. The other components keep the outputs of their last step.
    fn final_row(&mut self, requester: &str, time: f64, status: FmiStatus) -> Option<f64> {
        if status != FmiStatus::Discard {
            return None;
        }
        let ci = self.components.iter().position(|c| c.name == requester)?;
        let m = self.components[ci].multiplier;
        let span = self.clock.span(m);
        let end = self.components[ci].slave.last_successful_time()?;
        // FMUs that add up their steps are off the grid by rounding: within a billionth of
        // the step, the step's start means "no progress" and its end is the grid's time.
        let tol = 1e-9 * span;
        let grid_end = self.clock.time(self.tick + m);
        let end = if (end - grid_end).abs() <= tol {
            grid_end
        } else if end > time + tol && end < grid_end {
            end
        } else {
            return None;
        };
        self.read_outputs(ci).ok()?;
        Some(end)
    }

    fn record(&mut self, observers: &mut [&mut dyn Observer]) -> Result<(), SimError> {
        self.record_at(self.time(), observers)
    }

    fn record_at(
        &mut self,
        time: f64,
        observers: &mut [&mut dyn Observer],
    ) -> Result<(), SimError> {
        let sample = Sample {
            outputs: &self.outputs,
        };
        for o in observers.iter_mut() {
            o.record(self.tick, time, &sample)
                .map_err(|source| SimError::Observer { time, source })?;
        }
        Ok(())
    }
}

fn column(
    component: usize,
    component_name: &str,
    name: &str,
    v: &Variable,
    slot: usize,
    on_request: bool,
) -> Column {
    Column {
        name: format!("{component_name}.{name}"),
        component,
        space: v.ty.space(),
        slot,
        unit: v.unit.clone(),
        on_request,
    }
}
