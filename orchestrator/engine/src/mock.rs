//! Mock slaves: components written in Rust behind the [`Slave`] trait, for tests of the
//! master (ordering, decimation, stepping semantics, failures) without any FMU.
//!
//! A mock is declared variable by variable; its behaviour is a closure called on each
//! `do_step` (and optionally at the end of initialization) that reads and writes values by
//! name. Every call the master makes is appended to a shared [`CallLog`] that the test keeps.

use crate::slave::{
    check_len, Causality, DefaultExperiment, FmiStatus, Initial, ModelInfo, Slave, SlaveError,
    Space, Value, ValueRef, VarType, Variability, Variable,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

/// One call the master made into a mock.
#[derive(Debug, Clone, PartialEq)]
pub enum Call {
    SetupExperiment {
        start: f64,
    },
    EnterInit,
    ExitInit,
    /// `do_step(time, step, no_set_prior)`.
    DoStep {
        time: f64,
        step: f64,
        no_set_prior: bool,
    },
    Set {
        name: String,
        value: Value,
    },
    Get {
        name: String,
    },
    SaveState,
    RestoreState,
    Terminate,
}

/// The shared log of a mock's calls.
pub type CallLog = Rc<RefCell<Vec<Call>>>;

/// The values of a mock, by name, as the behaviour closures see them.
#[derive(Debug, Clone, Default)]
pub struct MockIo {
    values: Vec<Value>,
    by_name: HashMap<String, usize>,
}

impl MockIo {
    /// The Real value of `name`; NaN if there is no such Real (tests then fail loudly).
    pub fn real(&self, name: &str) -> f64 {
        match self.by_name.get(name).map(|&i| &self.values[i]) {
            Some(Value::Real(x)) => *x,
            _ => f64::NAN,
        }
    }
    pub fn integer(&self, name: &str) -> i64 {
        match self.by_name.get(name).map(|&i| &self.values[i]) {
            Some(Value::Integer(x)) => *x,
            _ => i64::MIN,
        }
    }
    /// The Boolean value of `name` (false if there is no such Boolean).
    pub fn boolean(&self, name: &str) -> bool {
        matches!(
            self.by_name.get(name).map(|&i| &self.values[i]),
            Some(Value::Boolean(true))
        )
    }
    pub fn string(&self, name: &str) -> &str {
        match self.by_name.get(name).map(|&i| &self.values[i]) {
            Some(Value::String(s)) => s,
            _ => "",
        }
    }
    /// Sets `name` (ignored if it does not exist: the test's assertions will show it).
    pub fn set(&mut self, name: &str, value: Value) {
        if let Some(&i) = self.by_name.get(name) {
            self.values[i] = value;
        }
    }
    pub fn set_real(&mut self, name: &str, x: f64) {
        self.set(name, Value::Real(x));
    }
}

type StepFn = Box<dyn FnMut(&mut MockIo, f64, f64) -> Result<(), FmiStatus>>;
type InitFn = Box<dyn FnMut(&mut MockIo)>;

/// Declares a mock slave.
pub struct MockBuilder {
    info: ModelInfo,
    next_vr: HashMap<Space, ValueRef>,
    start: Vec<Value>,
}

impl MockBuilder {
    pub fn new(model_name: &str) -> MockBuilder {
        MockBuilder {
            info: ModelInfo {
                model_name: model_name.into(),
                model_identifier: model_name.into(),
                guid: format!("mock-{model_name}"),
                generation_tool: Some("drape mock".into()),
                default_experiment: DefaultExperiment::default(),
                can_get_and_set_state: true,
                can_handle_variable_step: true,
                ..ModelInfo::default()
            },
            next_vr: HashMap::new(),
            start: Vec::new(),
        }
    }

    /// Adds a variable with a given causality and start value; value references are
    /// assigned in declaration order, per space.
    pub fn var(
        mut self,
        name: &str,
        causality: Causality,
        start: Value,
        unit: Option<&str>,
    ) -> Self {
        let ty = match start {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        };
        let counter = self.next_vr.entry(ty.space()).or_insert(0);
        let vr = *counter;
        *counter += 1;
        let (variability, initial) = match causality {
            Causality::Parameter => (Variability::Fixed, Some(Initial::Exact)),
            Causality::Output => (Variability::Continuous, Some(Initial::Exact)),
            Causality::Input => (Variability::Continuous, None),
            _ => (Variability::Continuous, Some(Initial::Exact)),
        };
        self.info.variables.push(Variable {
            name: name.into(),
            vr,
            ty,
            causality,
            variability,
            initial,
            start: Some(start.clone()),
            unit: unit.map(str::to_owned),
            display_unit: None,
            description: None,
            declared_type: None,
            min: None,
            max: None,
            fmi3_type: None,
            structural: false,
        });
        self.start.push(start);
        self
    }

    /// Adds an Enumeration variable of enumeration type `type_name` (declare the type with
    /// [`MockBuilder::enumeration_type`]).
    pub fn enumeration(
        mut self,
        name: &str,
        causality: Causality,
        type_name: &str,
        start: i64,
    ) -> Self {
        self = self.var(name, causality, Value::Integer(start), None);
        if let Some(v) = self.info.variables.last_mut() {
            v.ty = VarType::Enumeration;
            v.declared_type = Some(type_name.into());
        }
        self
    }

    /// Declares an enumeration type with `(item name, value)` items.
    pub fn enumeration_type(mut self, type_name: &str, items: &[(&str, i64)]) -> Self {
        self.info.enumerations.push((
            type_name.into(),
            items
                .iter()
                .map(|(n, v)| crate::slave::EnumItem {
                    name: (*n).into(),
                    value: *v,
                    description: None,
                })
                .collect(),
        ));
        self
    }

    /// Declares a unit of `UnitDefinitions`.
    pub fn unit_definition(mut self, name: &str, base: drape_fmi2::BaseUnit) -> Self {
        self.info.units.push(drape_fmi2::Unit {
            name: name.into(),
            base_unit: Some(base),
            display_units: Vec::new(),
        });
        self
    }

    pub fn input(self, name: &str, start: f64) -> Self {
        self.var(name, Causality::Input, Value::Real(start), None)
    }
    pub fn output(self, name: &str, start: f64) -> Self {
        self.var(name, Causality::Output, Value::Real(start), None)
    }
    pub fn parameter(self, name: &str, start: f64) -> Self {
        self.var(name, Causality::Parameter, Value::Real(start), None)
    }

    /// Builds the mock. `step` is called on every `do_step(time, h)`.
    pub fn build(
        self,
        step: impl FnMut(&mut MockIo, f64, f64) -> Result<(), FmiStatus> + 'static,
    ) -> MockSlave {
        let by_name = self
            .info
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        let index = self
            .info
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| ((v.ty.space(), v.vr), i))
            .collect();
        MockSlave {
            info: self.info,
            io: MockIo {
                values: self.start,
                by_name,
            },
            index,
            step: Box::new(step),
            on_init: None,
            saved: None,
            log: Rc::new(RefCell::new(Vec::new())),
            log_get_set: false,
        }
    }
}

/// A component implemented by closures. See the module documentation.
pub struct MockSlave {
    info: ModelInfo,
    io: MockIo,
    index: HashMap<(Space, ValueRef), usize>,
    step: StepFn,
    on_init: Option<InitFn>,
    saved: Option<MockIo>,
    log: CallLog,
    log_get_set: bool,
}

impl MockSlave {
    /// A closure run at `exit_initialization_mode` (compute initial outputs from parameters
    /// and inputs, as an FMU does).
    pub fn on_init(mut self, f: impl FnMut(&mut MockIo) + 'static) -> Self {
        self.on_init = Some(Box::new(f));
        self
    }

    /// Also log every get/set (off by default: it makes logs long).
    pub fn log_get_set(mut self, on: bool) -> Self {
        self.log_get_set = on;
        self
    }

    /// The shared call log (clone it before boxing the mock).
    pub fn call_log(&self) -> CallLog {
        Rc::clone(&self.log)
    }

    fn lookup(
        &self,
        function: &'static str,
        space: Space,
        vr: ValueRef,
    ) -> Result<usize, SlaveError> {
        self.index
            .get(&(space, vr))
            .copied()
            .ok_or(SlaveError::UnknownValueRef {
                function,
                space,
                vr,
            })
    }

    fn set_values(
        &mut self,
        function: &'static str,
        space: Space,
        vrs: &[ValueRef],
        values: impl Iterator<Item = Value>,
    ) -> Result<(), SlaveError> {
        for (vr, value) in vrs.iter().zip(values) {
            let i = self.lookup(function, space, *vr)?;
            if self.log_get_set {
                self.log.borrow_mut().push(Call::Set {
                    name: self.info.variables[i].name.clone(),
                    value: value.clone(),
                });
            }
            self.io.values[i] = value;
        }
        Ok(())
    }

    fn get_values<T>(
        &mut self,
        function: &'static str,
        space: Space,
        vrs: &[ValueRef],
        out: &mut [T],
        conv: impl Fn(&Value) -> T,
    ) -> Result<(), SlaveError> {
        check_len(function, vrs.len(), out.len())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = self.lookup(function, space, *vr)?;
            if self.log_get_set {
                self.log.borrow_mut().push(Call::Get {
                    name: self.info.variables[i].name.clone(),
                });
            }
            *o = conv(&self.io.values[i]);
        }
        Ok(())
    }
}

impl Slave for MockSlave {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn setup_experiment(&mut self, start_time: f64, _stop: Option<f64>) -> Result<(), SlaveError> {
        self.log
            .borrow_mut()
            .push(Call::SetupExperiment { start: start_time });
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::EnterInit);
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::ExitInit);
        if let Some(f) = self.on_init.as_mut() {
            f(&mut self.io);
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[ValueRef], values: &[f64]) -> Result<(), SlaveError> {
        check_len("fmi2SetReal", vrs.len(), values.len())?;
        self.set_values(
            "fmi2SetReal",
            Space::Real,
            vrs,
            values.iter().map(|x| Value::Real(*x)),
        )
    }
    fn set_integer(&mut self, vrs: &[ValueRef], values: &[i64]) -> Result<(), SlaveError> {
        check_len("fmi2SetInteger", vrs.len(), values.len())?;
        self.set_values(
            "fmi2SetInteger",
            Space::Integer,
            vrs,
            values.iter().map(|x| Value::Integer(*x)),
        )
    }
    fn set_boolean(&mut self, vrs: &[ValueRef], values: &[bool]) -> Result<(), SlaveError> {
        check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        self.set_values(
            "fmi2SetBoolean",
            Space::Boolean,
            vrs,
            values.iter().map(|x| Value::Boolean(*x)),
        )
    }
    fn set_string(&mut self, vrs: &[ValueRef], values: &[String]) -> Result<(), SlaveError> {
        check_len("fmi2SetString", vrs.len(), values.len())?;
        self.set_values(
            "fmi2SetString",
            Space::String,
            vrs,
            values.iter().map(|x| Value::String(x.clone())),
        )
    }

    fn get_real(&mut self, vrs: &[ValueRef], out: &mut [f64]) -> Result<(), SlaveError> {
        self.get_values("fmi2GetReal", Space::Real, vrs, out, |v| match v {
            Value::Real(x) => *x,
            _ => f64::NAN,
        })
    }
    fn get_integer(&mut self, vrs: &[ValueRef], out: &mut [i64]) -> Result<(), SlaveError> {
        self.get_values("fmi2GetInteger", Space::Integer, vrs, out, |v| match v {
            Value::Integer(x) => *x,
            _ => 0,
        })
    }
    fn get_boolean(&mut self, vrs: &[ValueRef], out: &mut [bool]) -> Result<(), SlaveError> {
        self.get_values("fmi2GetBoolean", Space::Boolean, vrs, out, |v| match v {
            Value::Boolean(x) => *x,
            _ => false,
        })
    }
    fn get_string(&mut self, vrs: &[ValueRef], out: &mut [String]) -> Result<(), SlaveError> {
        self.get_values("fmi2GetString", Space::String, vrs, out, |v| match v {
            Value::String(x) => x.clone(),
            _ => String::new(),
        })
    }

    fn do_step(&mut self, time: f64, step: f64, no_set_prior: bool) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::DoStep {
            time,
            step,
            no_set_prior,
        });
        (self.step)(&mut self.io, time, step).map_err(|status| SlaveError::Status {
            function: "fmi2DoStep",
            status,
            messages: vec![format!("mock {} failed at t={time}", self.info.model_name)],
        })
    }

    fn save_state(&mut self) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::SaveState);
        self.saved = Some(self.io.clone());
        Ok(())
    }

    fn restore_state(&mut self) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::RestoreState);
        match &self.saved {
            Some(s) => {
                self.io = s.clone();
                Ok(())
            }
            None => Err(SlaveError::WrongState {
                function: "fmi2SetFMUstate",
                state: "no saved state",
            }),
        }
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.log.borrow_mut().push(Call::Terminate);
        Ok(())
    }
}
