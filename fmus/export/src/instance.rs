//! One FMU instance: the FMI 2.0.4 Co-Simulation state machine around a [`Model`].
//!
//! Everything here is safe Rust; `ffi` converts C arguments and catches panics.
//! Rules (FMI 2.0.4 §4.2.4 state table):
//! * a call not allowed in the current state returns fmi2Error, logs the function and the
//!   state, and leaves the instance unchanged;
//! * a rejected argument (unknown value reference, NaN, a fixed parameter after
//!   initialization, …) returns fmi2Error naming the variable and leaves the instance unchanged;
//! * a failure of the model itself moves the instance to `Error` (or `Fatal`).

use crate::logger::Logger;
use crate::model::{Ctx, Model, ModelError, StepOutcome, MAX_WORK_PER_STEP};
use crate::table::{Causality, Space, Var, VarType, Variability, FAULT_INJECTION, MAX_ARRAY_LEN};
use crate::values::Values;
use crate::Status;
use serde::{Deserialize, Serialize};
use std::ffi::CString;
use std::path::PathBuf;

/// The instance states of FMI 2.0.4 Co-Simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmuState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
    /// FMI 3.0 only (fmi3EnterConfigurationMode from Instantiated, fmi3ExitConfigurationMode
    /// back): the structural parameters may be set.
    ConfigurationMode,
}

/// Which states a function may be called in.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Allowed(u8);

const fn mask(states: &[FmuState]) -> u8 {
    let mut m = 0u8;
    let mut i = 0;
    while i < states.len() {
        m |= 1 << states[i] as u8;
        i += 1;
    }
    m
}

macro_rules! allowed {
    ($($s:expr),* $(,)?) => {
        Allowed(mask(&[$($s),*]))
    };
}

use FmuState::*;
pub(crate) const ANY_BUT_FATAL: Allowed = allowed!(
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
);
pub(crate) const ONLY_CONFIGURATION: Allowed = allowed!(ConfigurationMode);
pub(crate) const GETTERS: Allowed = allowed!(
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
);
pub(crate) const SETTERS: Allowed = allowed!(Instantiated, InitializationMode, StepComplete);
pub(crate) const ONLY_INSTANTIATED: Allowed = allowed!(Instantiated);
pub(crate) const ONLY_INIT: Allowed = allowed!(InitializationMode);
pub(crate) const ONLY_STEP_COMPLETE: Allowed = allowed!(StepComplete);
pub(crate) const TERMINATE: Allowed = allowed!(StepComplete, StepFailed);
// Also in Error: a master asks fmi2Terminated after any failed step, and an answer costs
// nothing (FMI 2.0 requires the status functions only in the other three states).
pub(crate) const STATUS: Allowed = allowed!(StepComplete, StepFailed, Terminated, Error);
pub(crate) const NONE: Allowed = allowed!();

/// A test-only fault armed by the `fault_injection` parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultKind {
    Error,
    Discard,
    Fatal,
    Panic,
    /// fmi2Discard, and fmi2GetBooleanStatus(fmi2Terminated) answers true: the FMU asks the
    /// master to end the simulation (as FMUs that reach their own end do).
    Terminate,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fault {
    pub kind: FaultKind,
    pub at_step: u64,
}

/// Parse `"<error|discard|fatal|panic|terminate>@<n>"`; empty = no fault.
pub fn parse_fault(s: &str) -> Result<Option<Fault>, String> {
    let s = s.trim();
    if s.is_empty() {
        return Ok(None);
    }
    let (k, n) = s
        .split_once('@')
        .ok_or_else(|| format!("expected '<kind>@<step>', got '{s}'"))?;
    let kind = match k {
        "error" => FaultKind::Error,
        "discard" => FaultKind::Discard,
        "fatal" => FaultKind::Fatal,
        "panic" => FaultKind::Panic,
        "terminate" => FaultKind::Terminate,
        _ => {
            return Err(format!(
                "unknown fault kind '{k}' (error, discard, fatal, panic, terminate)"
            ))
        }
    };
    let at_step = n
        .parse::<u64>()
        .map_err(|_| format!("step '{n}' is not a non-negative integer"))?;
    Ok(Some(Fault { kind, at_step }))
}

/// A saved FMU state (fmi2GetFMUstate / serialization).
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct Snapshot<M> {
    pub state: FmuState,
    pub values: Values,
    pub model: Option<M>,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub steps_done: u64,
    pub terminated: bool,
    pub outputs_stale: bool,
    pub fault: Option<Fault>,
}

pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) log: Logger,
    pub(crate) guid: String,
    pub(crate) resource_dir: Option<PathBuf>,
    pub(crate) s: Snapshot<M>,
    /// Keeps the strings returned by fmi2GetString alive until the next call.
    pub(crate) string_out: Vec<CString>,
    /// fmi2DoStep calls since initialization, rolled-back ones included (not part of the
    /// FMU state), so an injected fault is transient: a retry after rollback passes.
    pub(crate) do_step_calls: u64,
    pub(crate) version: Version,
}

pub(crate) const MAGIC: u64 = 0x4452_4150_455f_464d; // "DRAPE_FM"

/// The FMI version an instance was made with: its functions are that version's only (an
/// FMI 3.0 instance passed to an fmi2 function is refused), and its messages name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// The version of the C function `func` (by its prefix).
    #[inline]
    pub(crate) fn of(func: &str) -> Version {
        if func.as_bytes().get(3) == Some(&b'3') {
            Version::Fmi3
        } else {
            Version::Fmi2
        }
    }
}

/// The error for Real variables the model left NaN or infinite (`None` when all are finite):
/// names each one and what it means, so no host receives a non-finite value under fmi2OK.
#[inline]
fn non_finite_error(values: &Values, when: &str, step: Option<(f64, f64)>) -> Option<ModelError> {
    if values.reals_finite() {
        return None;
    }
    non_finite_report(values, when, step)
}

#[cold]
#[inline(never)]
fn non_finite_report(values: &Values, when: &str, step: Option<(f64, f64)>) -> Option<ModelError> {
    let bad = values.non_finite_reals();
    if bad.is_empty() {
        return None;
    }
    let names: Vec<String> = bad
        .iter()
        .map(|(v, x)| {
            let what = if x.is_nan() {
                "NaN (undefined arithmetic such as inf - inf or 0 * inf)"
            } else {
                "infinite (overflow)"
            };
            format!("`{}` is {what}", v.name)
        })
        .collect();
    let at = match step {
        Some((t, h)) => format!("after the step from t = {} s of {} s", num(t), num(h)),
        None => format!("after {when}"),
    };
    Some(ModelError::Other(
        format!(
            "{} non-finite value(s) {at}: {}; a parameter, input or step size is beyond what \
             the model's arithmetic can represent",
            bad.len(),
            names.join(", ")
        )
        .into(),
    ))
}

/// A number for a message: scientific notation when plain notation would be long
/// (`1e300`, not 301 digits).
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn bad_value(name: &str, why: &str) -> String {
    format!("variable `{name}`: {why}")
}

impl<M: Model> Instance<M> {
    pub(crate) fn new(
        log: Logger,
        guid: String,
        resource_dir: Option<PathBuf>,
        version: Version,
    ) -> Self {
        Instance {
            version,
            magic: MAGIC,
            log,
            guid,
            resource_dir,
            s: Self::fresh(),
            string_out: Vec::new(),
            do_step_calls: 0,
        }
    }

    fn fresh() -> Snapshot<M> {
        Snapshot {
            state: Instantiated,
            values: Values::from_table(M::TABLE),
            model: None,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            steps_done: 0,
            terminated: false,
            outputs_stale: true,
            fault: None,
        }
    }

    pub fn state(&self) -> FmuState {
        self.s.state
    }

    /// The name, in this instance's FMI version, of the FMI 2.0 function `f2`.
    pub(crate) fn fname(&self, f2: &'static str) -> &'static str {
        if self.version == Version::Fmi2 {
            return f2;
        }
        match f2 {
            "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => "fmi3EnterInitializationMode",
            "fmi2ExitInitializationMode" => "fmi3ExitInitializationMode",
            "fmi2Terminate" => "fmi3Terminate",
            "fmi2Reset" => "fmi3Reset",
            "fmi2DoStep" => "fmi3DoStep",
            other => other,
        }
    }

    /// Check the state table; log and return false when `func` is not allowed now.
    #[inline]
    pub(crate) fn allowed(&self, func: &str, a: Allowed) -> bool {
        if a.0 & (1 << self.s.state as u8) != 0 {
            self.log.call(func);
            true
        } else {
            self.refuse(func)
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse(&self, func: &str) -> bool {
        let rule = match self.version {
            Version::Fmi2 => "FMI 2.0.4 §4.2.4",
            Version::Fmi3 => "FMI 3.0 Co-Simulation state machine",
        };
        self.log.error(&format!(
            "{func} is not allowed in state {:?} ({rule})",
            self.s.state
        ));
        false
    }

    /// Record a model failure: log it and move to Error/Fatal.
    pub(crate) fn fail(&mut self, func: &str, e: &ModelError) -> Status {
        let st = e.status();
        let msg = format!("{func}: {e}");
        if st == Status::Fatal {
            self.s.state = Fatal;
            self.log.fatal(&msg);
        } else {
            self.s.state = Error;
            self.log.error(&msg);
        }
        st
    }

    /// Build the model from the current values if it is missing or stale, and compute outputs.
    fn ensure_model(&mut self, func: &str) -> Status {
        if !self.s.outputs_stale && self.s.model.is_some() {
            return Status::Ok;
        }
        let fault = match parse_fault(self.s.values.string(&FAULT_INJECTION)) {
            Ok(f) => f,
            Err(e) => {
                return self.fail(func, &ModelError::parameter(FAULT_INJECTION.name, e));
            }
        };
        let res = {
            let mut ctx = Ctx {
                logger: &self.log,
                resource_dir: self.resource_dir.as_deref(),
                worst: Status::Ok,
            };
            let r = M::initialize(&self.s.values, &mut ctx);
            (r, ctx.worst)
        };
        match res {
            (Ok(mut m), worst) => {
                m.calculate_outputs(&mut self.s.values);
                self.s.model = Some(m);
                self.s.fault = fault;
                self.s.outputs_stale = false;
                if let Some(e) = non_finite_error(&self.s.values, "initialization", None) {
                    self.s.outputs_stale = true;
                    return self.fail(func, &e);
                }
                worst
            }
            (Err(e), _) => self.fail(func, &e),
        }
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        if !self.allowed(self.fname("fmi2SetupExperiment"), ONLY_INSTANTIATED) {
            return Status::Error;
        }
        if !start.is_finite() || stop.is_some_and(|s| !s.is_finite() || s < start) {
            self.log.error(&format!(
                "{}: invalid startTime {start} / stopTime {stop:?}",
                self.fname("fmi2SetupExperiment")
            ));
            return Status::Error;
        }
        self.s.start_time = start;
        self.s.time = start;
        self.s.stop_time = stop;
        Status::Ok
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Status {
        if !self.allowed(self.fname("fmi2EnterInitializationMode"), ONLY_INSTANTIATED) {
            return Status::Error;
        }
        self.s.state = InitializationMode;
        self.s.outputs_stale = true;
        Status::Ok
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Status {
        if !self.allowed(self.fname("fmi2ExitInitializationMode"), ONLY_INIT) {
            return Status::Error;
        }
        let st = self.ensure_model(self.fname("fmi2ExitInitializationMode"));
        if st <= Status::Warning {
            self.s.state = StepComplete;
            self.log.log(
                Status::Ok,
                "logEvents",
                &format!("initialized at t = {}", self.s.time),
            );
        }
        st
    }

    /// fmi3EnterConfigurationMode: from Instantiated, for the structural parameters.
    pub(crate) fn enter_configuration_mode(&mut self, func: &str) -> Status {
        if !self.allowed(func, ONLY_INSTANTIATED) {
            return Status::Error;
        }
        self.s.state = ConfigurationMode;
        Status::Ok
    }

    /// fmi3ExitConfigurationMode: back to Instantiated, the arrays at their new lengths.
    pub(crate) fn exit_configuration_mode(&mut self, func: &str) -> Status {
        if !self.allowed(func, ONLY_CONFIGURATION) {
            return Status::Error;
        }
        self.s.state = Instantiated;
        self.s.outputs_stale = true;
        Status::Ok
    }

    /// Set structural parameters (table slots `slots`) in Configuration Mode only (FMI 3.0:
    /// a fixed structural parameter changes there and nowhere else); each at most
    /// [`MAX_ARRAY_LEN`]. All checked before any is set.
    pub(crate) fn set_structurals(&mut self, func: &str, slots: &[usize], vals: &[u64]) -> Status {
        let idx = self.s.values.index_arc();
        let Some(idx) = idx else {
            return Status::Error;
        };
        for (&k, &n) in slots.iter().zip(vals) {
            let v = idx.structurals[k];
            let why = if self.s.state != ConfigurationMode {
                Some(format!(
                    "is a structural parameter: it can only be set in Configuration Mode (fmi3EnterConfigurationMode after instantiation), not in state {:?}",
                    self.s.state
                ))
            } else if n > MAX_ARRAY_LEN {
                Some(format!(
                    "{n} is above the largest array length {MAX_ARRAY_LEN}"
                ))
            } else {
                None
            };
            if let Some(w) = why {
                let _ = self.allowed(func, ANY_BUT_FATAL);
                self.log
                    .error(&format!("{func}: {}", bad_value(v.name, &w)));
                return Status::Error;
            }
        }
        self.log.call(func);
        for (&k, &n) in slots.iter().zip(vals) {
            self.s.values.set_uint64(idx.structurals[k], n);
        }
        Status::Ok
    }

    /// Set FMI 3.0 arrays (slots `arrays`, each with its part of `vals`) and scalar Reals
    /// (`vrs`, `xs`) of one fmi3SetFloat64 call: arrays are fixed parameters (before the end
    /// of initialization, every element finite); nothing is set unless everything may be.
    pub(crate) fn set_reals_and_arrays(
        &mut self,
        func: &str,
        (vrs, xs): (&[u32], &[f64]),
        arrays: &[(usize, &[f64])],
    ) -> Status {
        if !self.allowed(func, SETTERS) {
            return Status::Error;
        }
        let idx = self.s.values.index_arc();
        let Some(idx) = idx else {
            return Status::Error;
        };
        for &(k, x) in arrays {
            let v = idx.arrays[k].0;
            let why = if self.s.state == StepComplete {
                Some("is a fixed parameter and cannot be set after initialization".to_string())
            } else {
                x.iter()
                    .position(|e| !e.is_finite())
                    .map(|i| format!("element {i} = {} is not finite", x[i]))
            };
            if let Some(w) = why {
                self.log
                    .error(&format!("{func}: {}", bad_value(v.name, &w)));
                return Status::Error;
            }
        }
        if !vrs.is_empty() && self.set_reals(func, vrs, xs) > Status::Warning {
            return Status::Error;
        }
        for &(k, x) in arrays {
            self.s.values.set_real_array(idx.arrays[k].0, x);
        }
        self.after_set(func, true)
    }

    pub(crate) fn terminate(&mut self) -> Status {
        if !self.allowed(self.fname("fmi2Terminate"), TERMINATE) {
            return Status::Error;
        }
        self.s.state = Terminated;
        Status::Ok
    }

    pub(crate) fn reset(&mut self) -> Status {
        if !self.allowed(self.fname("fmi2Reset"), ANY_BUT_FATAL) {
            return Status::Error;
        }
        self.s = Self::fresh();
        self.do_step_calls = 0;
        Status::Ok
    }

    /// Look up a variable for get/set, logging an unknown value reference.
    fn lookup(&self, func: &str, space: Space, vr: u32) -> Option<&'static Var> {
        let v = self.s.values.index().var(space, vr);
        if v.is_none() {
            self.log.error(&format!(
                "{func}: unknown {} value reference {vr}",
                space.name()
            ));
        }
        v
    }

    /// Prepare a get: state check and, during initialization, fresh outputs.
    pub(crate) fn begin_get(&mut self, func: &str) -> Status {
        if !self.allowed(func, GETTERS) {
            return Status::Error;
        }
        if self.s.state == InitializationMode {
            return self.ensure_model(func);
        }
        Status::Ok
    }

    /// Slot of `vr`, logging an unknown value reference. Allocation-free (hot path).
    pub(crate) fn slot(&self, func: &str, space: Space, vr: u32) -> Option<usize> {
        let s = self.s.values.index().slot(space, vr);
        if s.is_none() {
            self.lookup(func, space, vr);
        }
        s
    }

    /// Check that every variable of `vrs` may be set now; names the first that may not.
    /// Returns whether any of them is a parameter.
    pub(crate) fn check_settable(&self, func: &str, space: Space, vrs: &[u32]) -> Option<bool> {
        let mut any_param = false;
        for &vr in vrs {
            let v = self.lookup(func, space, vr)?;
            let why = if !matches!(v.causality, Causality::Parameter | Causality::Input) {
                Some(format!("is an {} and cannot be set", v.causality.name()))
            } else if v.variability == Variability::Constant {
                Some("is a constant".to_string())
            } else if self.s.state == StepComplete
                && v.causality == Causality::Parameter
                && v.variability != Variability::Tunable
            {
                Some("is a fixed parameter and cannot be set after initialization".to_string())
            } else {
                None
            };
            if let Some(w) = why {
                self.log
                    .error(&format!("{func}: {}", bad_value(v.name, &w)));
                return None;
            }
            any_param |= v.causality == Causality::Parameter;
        }
        Some(any_param)
    }

    /// After a successful set: mark outputs stale during initialization; notify tunables.
    pub(crate) fn after_set(&mut self, func: &str, any_param: bool) -> Status {
        match self.s.state {
            Instantiated | InitializationMode => {
                self.s.outputs_stale = true;
                Status::Ok
            }
            _ if any_param => {
                let Some(mut m) = self.s.model.take() else {
                    return Status::Ok;
                };
                let r = {
                    let mut ctx = Ctx {
                        logger: &self.log,
                        resource_dir: self.resource_dir.as_deref(),
                        worst: Status::Ok,
                    };
                    m.parameters_changed(&self.s.values, &mut ctx)
                };
                self.s.model = Some(m);
                match r {
                    Ok(()) => Status::Ok,
                    Err(e) => self.fail(func, &e),
                }
            }
            _ => Status::Ok,
        }
    }

    fn begin_set(&self, func: &str, space: Space, vrs: &[u32]) -> Option<bool> {
        if !self.allowed(func, SETTERS) {
            return None;
        }
        self.check_settable(func, space, vrs)
    }

    pub(crate) fn set_reals(&mut self, func: &str, vrs: &[u32], vals: &[f64]) -> Status {
        if !self.allowed(func, SETTERS) {
            return Status::Error;
        }
        // Fast path (every input, every step): one slot lookup and precomputed flags per value.
        let need = if self.s.state == StepComplete {
            crate::values::SET_IN_STEP
        } else {
            crate::values::SET_BEFORE_STEP
        };
        let mut any_param = false;
        // The slots found while checking, written from below without a second lookup (for
        // calls of up to SLOTS values: every input set of our models; u32 like the index).
        const SLOTS: usize = 16;
        let mut slots = [0u32; SLOTS];
        {
            let idx = self.s.values.index();
            for (i, (&vr, &x)) in vrs.iter().zip(vals).enumerate() {
                let ok = idx.slot(Space::Real, vr).is_some_and(|slot| {
                    if i < SLOTS {
                        slots[i] = slot as u32;
                    }
                    let f = idx.flags(Space::Real, slot);
                    any_param |= f & crate::values::IS_PARAM != 0;
                    f & need != 0
                        && x.is_finite()
                        && (f & crate::values::HAS_BOUNDS == 0 || {
                            let v = idx.var_at(Space::Real, slot);
                            !(v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m))
                        })
                });
                if !ok {
                    return self.reject_real(func, vrs, vals);
                }
            }
        }
        let n = vrs.len().min(vals.len());
        if n <= SLOTS {
            let reals = &mut self.s.values.reals;
            for (&s, &x) in slots[..n].iter().zip(vals) {
                reals[s as usize] = x;
            }
        } else {
            for (&vr, &x) in vrs.iter().zip(vals) {
                if let Some(s) = self.s.values.index().slot(Space::Real, vr) {
                    self.s.values.reals[s] = x;
                }
            }
        }
        self.after_set(func, any_param)
    }

    /// Slow path of [`Self::set_reals`]: find and name the first offending value.
    fn reject_real(&self, func: &str, vrs: &[u32], vals: &[f64]) -> Status {
        if self.check_settable(func, Space::Real, vrs).is_none() {
            return Status::Error;
        }
        let idx = self.s.values.index();
        for (&vr, &x) in vrs.iter().zip(vals) {
            let Some(v) = idx.var(Space::Real, vr) else {
                continue;
            };
            let why = if !x.is_finite() {
                Some(format!("value {x} is not finite"))
            } else if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                Some(format!(
                    "value {} outside [{:?}, {:?}]",
                    num(x),
                    v.min,
                    v.max
                ))
            } else {
                None
            };
            if let Some(w) = why {
                self.log
                    .error(&format!("{func}: {}", bad_value(v.name, &w)));
                return Status::Error;
            }
        }
        Status::Error
    }

    pub(crate) fn set_integers(&mut self, func: &str, vrs: &[u32], vals: &[i32]) -> Status {
        let Some(any_param) = self.begin_set(func, Space::Integer, vrs) else {
            return Status::Error;
        };
        let idx = self.s.values.index();
        for (&vr, &x) in vrs.iter().zip(vals) {
            let Some(v) = idx.var(Space::Integer, vr) else {
                return Status::Error;
            };
            if let VarType::Enumeration(e) = v.ty {
                if e.name_of(x).is_none() {
                    self.log.error(&format!(
                        "{func}: {}",
                        bad_value(
                            v.name,
                            &format!(
                                "{x} is not an item of enumeration {} (1..={})",
                                e.name,
                                e.items.len()
                            )
                        )
                    ));
                    return Status::Error;
                }
            }
        }
        for (&vr, &x) in vrs.iter().zip(vals) {
            if let Some(s) = self.s.values.index().slot(Space::Integer, vr) {
                self.s.values.integers[s] = x;
            }
        }
        self.after_set(func, any_param)
    }

    pub(crate) fn set_booleans(&mut self, func: &str, vrs: &[u32], vals: &[i32]) -> Status {
        let Some(any_param) = self.begin_set(func, Space::Boolean, vrs) else {
            return Status::Error;
        };
        for (&vr, &x) in vrs.iter().zip(vals) {
            if let Some(s) = self.s.values.index().slot(Space::Boolean, vr) {
                self.s.values.booleans[s] = x != 0;
            }
        }
        self.after_set(func, any_param)
    }

    pub(crate) fn set_strings(&mut self, func: &str, vrs: &[u32], vals: &[String]) -> Status {
        let Some(any_param) = self.begin_set(func, Space::String, vrs) else {
            return Status::Error;
        };
        for (&vr, x) in vrs.iter().zip(vals) {
            if let Some(s) = self.s.values.index().slot(Space::String, vr) {
                self.s.values.strings[s].clone_from(x);
            }
        }
        self.after_set(func, any_param)
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Status {
        let func = self.fname("fmi2DoStep");
        if !self.allowed(func, ONLY_STEP_COMPLETE) {
            return Status::Error;
        }
        // Positive and finite (NaN fails both comparisons): two compares on the hot path.
        if !(h > 0.0 && h < f64::INFINITY) {
            self.log.error(&format!(
                "{func}: communicationStepSize {} must be positive and finite",
                num(h)
            ));
            return Status::Error;
        }
        let tol = 1e-9 * self.s.time.abs().max(1.0);
        if !t.is_finite() || (t - self.s.time).abs() > tol {
            self.log.error(&format!(
                "{func}: currentCommunicationPoint {} does not match the instance time {}",
                num(t),
                num(self.s.time)
            ));
            return Status::Error;
        }
        if let Some(e) = self.costly_step(h) {
            self.log.error(&format!("{func}: {e}"));
            return Status::Error;
        }
        let call = self.do_step_calls;
        self.do_step_calls += 1;
        if let Some(f) = self.s.fault {
            if f.at_step == call {
                return self.inject(func, f, t);
            }
        }
        // Borrow the model and the values disjointly: no move of the model per step.
        let Snapshot { model, values, .. } = &mut self.s;
        let Some(m) = model.as_mut() else {
            return self.fail(
                func,
                &ModelError::Other("model missing after initialization (internal error)".into()),
            );
        };
        let mut ctx = Ctx {
            logger: &self.log,
            resource_dir: self.resource_dir.as_deref(),
            worst: Status::Ok,
        };
        let res = m.do_step(values, t, h, &mut ctx);
        let worst = ctx.worst;
        if matches!(res, Ok(StepOutcome::Continue | StepOutcome::Terminate(_))) {
            m.calculate_outputs(values);
            if !values.reals_finite() {
                if let Some(e) = non_finite_error(values, "fmi2DoStep", Some((t, h))) {
                    return self.fail(func, &e);
                }
            }
        }
        match res {
            Ok(StepOutcome::Continue) => {
                self.s.time = t + h;
                self.s.steps_done += 1;
                worst
            }
            Ok(StepOutcome::Terminate(why)) => {
                self.s.time = t + h;
                self.s.steps_done += 1;
                self.s.terminated = true;
                self.log
                    .log(Status::Ok, "logEvents", &format!("model terminated: {why}"));
                worst
            }
            Ok(StepOutcome::Discard(why)) => {
                self.s.state = StepFailed;
                self.log.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("{func}: {why}"),
                );
                Status::Discard
            }
            Err(e) => self.fail(func, &e),
        }
    }

    /// The injected fault `f` of the step from `t`, in place of the step.
    #[cold]
    fn inject(&mut self, func: &str, f: Fault, t: f64) -> Status {
        let msg = format!("fault_injection: {:?} at step {}", f.kind, f.at_step);
        match f.kind {
            FaultKind::Error => self.fail(func, &ModelError::Other(msg.into())),
            FaultKind::Fatal => self.fail(func, &ModelError::Fatal(msg.into())),
            FaultKind::Discard => {
                self.s.state = StepFailed;
                self.log.log(Status::Discard, "logStatusDiscard", &msg);
                Status::Discard
            }
            FaultKind::Terminate => {
                self.s.state = StepFailed;
                self.s.terminated = true;
                self.log.log(
                    Status::Ok,
                    "logEvents",
                    &format!(
                        "{msg}: the model asks to end the simulation at t = {t} (fmi2Terminated)"
                    ),
                );
                Status::Discard
            }
            FaultKind::Panic => panic!("{msg}"),
        }
    }

    /// The refusal of a step whose [`Model::step_cost`] exceeds [`MAX_WORK_PER_STEP`].
    fn costly_step(&self, h: f64) -> Option<ModelError> {
        let (cost, what) = self.s.model.as_ref()?.step_cost(h)?;
        (cost.is_nan() || cost > MAX_WORK_PER_STEP).then(|| {
            ModelError::input(
                "communicationStepSize",
                format!(
                    "{} s needs {cost:.3e} {what} (limit {MAX_WORK_PER_STEP:e} per fmi2DoStep); use smaller steps",
                    num(h)
                ),
            )
        })
    }

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        self.s.clone()
    }

    pub(crate) fn restore(&mut self, snap: &Snapshot<M>) {
        let idx = self.s.values.index_arc();
        self.s = snap.clone();
        self.s.values.set_index(idx);
    }
}
