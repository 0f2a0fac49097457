//! The master's view of one component: its variables and the FMI 2.0 Co-Simulation calls
//! the master makes, batched by value-reference slices.
//!
//! [`crate::fmu::FmuSlave`] implements [`Slave`] for a real FMU; [`crate::mock::MockSlave`]
//! implements it in Rust for tests. Every check an import crate may lack (lengths of the
//! value-reference and value slices, supported capabilities) happens here or in the FMU
//! implementation, never in the master.

use std::fmt;

/// An FMI 2.0 value reference.
pub type ValueRef = u32;

// One FMI 2.0 data model for the reader, the master and the export kit: base types (`VarType`,
// Enumerations transported as Integers), value-reference spaces, causality, variability,
// initial, and the status codes (`FmiStatus`).
pub use drape_fmi2::{
    BaseType as VarType, Causality, Initial, Space, Status as FmiStatus, Variability,
};

/// A typed value (start values, parameter bindings, `--set` overrides).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
}

impl Value {
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
            Value::String(_) => "String",
        }
    }

    /// The space this value is set in.
    pub fn space(&self) -> Space {
        match self {
            Value::Real(_) => Space::Real,
            Value::Integer(_) => Space::Integer,
            Value::Boolean(_) => Space::Boolean,
            Value::String(_) => Space::String,
        }
    }
}

impl fmt::Display for Value {
    /// Reals as in result CSVs ([`crate::format::RealFormat`]): exact and short.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => f.write_str(crate::format::RealFormat::default().format(*x)),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s:?}"),
        }
    }
}

/// One item of an enumeration type.
#[derive(Debug, Clone, PartialEq)]
pub struct EnumItem {
    pub name: String,
    pub value: i64,
    pub description: Option<String>,
}

/// One scalar variable of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: ValueRef,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<Value>,
    /// Unit and display unit, with the declared type's applied (FMI 2.0 §2.2.7).
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub description: Option<String>,
    /// The declared type (for enumerations: the enumeration type's name).
    pub declared_type: Option<String>,
    /// Declared bounds, with the declared type's applied (Integer/Enumeration ones are
    /// integers, exact in f64). Values set by the master must lie within them.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The FMI 3.0 type of the variable (`Float32`, `UInt8`, …); `None` for FMI 2.0, whose
    /// base type is [`Variable::ty`]. The engine sees every FMI 3.0 number as one of its four
    /// spaces; the FMI 3.0 slave converts at its calls.
    pub fmi3_type: Option<drape_fmi3::VariableType>,
    /// An FMI 3.0 structural parameter: set in Configuration Mode, right after instantiation
    /// (the run's value, or the one an array's length implies), never with the other
    /// parameters.
    pub structural: bool,
}

impl Variable {
    /// Can the master set this variable before or during initialization (parameters,
    /// inputs and start values of non-constant, non-calculated variables)?
    pub fn is_settable(&self) -> bool {
        match self.causality {
            Causality::Input => true,
            Causality::Parameter => self.variability != Variability::Constant,
            Causality::Local | Causality::Output => {
                self.variability != Variability::Constant
                    && matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx))
            }
            Causality::CalculatedParameter | Causality::Independent => false,
        }
    }
}

/// The DefaultExperiment of a model description or system file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub tolerance: Option<f64>,
}

/// The FMI version of a model (the master never branches on it; import and inspection do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersion {
    #[default]
    V2,
    V3,
}

/// A variable drape reads and shows but cannot set, connect or record yet (an FMI 3.0
/// array, Binary or Clock): naming it is refused with `why`.
#[derive(Debug, Clone, PartialEq)]
pub struct Unsupported {
    pub name: String,
    pub why: String,
}

/// Everything the master needs to know about a model, independent of how it is implemented.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelInfo {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    pub model_identifier: String,
    pub guid: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    pub variables: Vec<Variable>,
    /// Enumeration types by name, with their items.
    pub enumerations: Vec<(String, Vec<EnumItem>)>,
    /// `UnitDefinitions` (for unit conversions on connections and parameter values).
    pub units: Vec<drape_fmi2::Unit>,
    pub default_experiment: DefaultExperiment,
    pub can_get_and_set_state: bool,
    pub can_handle_variable_step: bool,
    /// Variables left out of [`ModelInfo::variables`] (FMI 3.0 Binary, Clock, arrays of
    /// types drape does not carry as arrays).
    pub unsupported: Vec<Unsupported>,
    /// FMI 3.0 arrays: their elements are among [`ModelInfo::variables`] ([`crate::arrays`]).
    pub arrays: Vec<ArrayVariable>,
}

impl ModelInfo {
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The name of the Integer-space variable with value reference `vr`, for messages
    /// (the first alias; `value reference N` if there is none).
    pub fn integer_name(&self, vr: ValueRef) -> String {
        self.variables
            .iter()
            .find(|v| v.vr == vr && v.ty.space() == Space::Integer)
            .map_or_else(|| format!("value reference {vr}"), |v| v.name.clone())
    }

    /// Why `name` is not among the variables though the model has it (" (…)" for a
    /// message), or "" for a name the model does not have.
    pub fn missing_note(&self, name: &str) -> String {
        if let Some(a) = self.array(name) {
            return format!(
                " (an FMI 3.0 {} array {}{}: name its elements, {})",
                a.var.fmi3_type.map_or("", |t| t.name()),
                name,
                a.dims_text(self),
                a.element_name(0)
            );
        }
        if let Some(a) = name.split_once('[').and_then(|(base, _)| self.array(base)) {
            return format!(
                " (the FMI 3.0 array {}{} has {} element(s) in this run, {} … {})",
                a.var.name,
                a.dims_text(self),
                a.len(),
                a.element_name(0),
                a.element_name(a.len().saturating_sub(1))
            );
        }
        self.unsupported
            .iter()
            .find(|u| u.name == name)
            .map_or(String::new(), |u| format!(" ({})", u.why))
    }

    /// The alias set of `v`: every variable with its value reference and base type (FMI 2.0
    /// §2.2.7: they always have the same value), `v` included, in model order.
    pub fn aliases<'a>(&'a self, v: &'a Variable) -> impl Iterator<Item = &'a Variable> + 'a {
        self.variables
            .iter()
            .filter(move |o| o.vr == v.vr && o.ty == v.ty)
    }

    /// The variable named `name`, seen with causality `causality`: itself if it has it, else
    /// the member of its alias set that has it (a connection may name `gain.y`, a local alias
    /// of the output `y`); else itself, so a check can name what it found.
    pub fn variable_as(&self, name: &str, causality: Causality) -> Option<&Variable> {
        let v = self.variable(name)?;
        if v.causality == causality {
            return Some(v);
        }
        Some(
            self.aliases(v)
                .find(|a| a.causality == causality)
                .unwrap_or(v),
        )
    }

    /// The variable the master sets for `name`: itself if it is settable, else the settable
    /// member of its alias set (at most one may be: `check` refuses more); else itself.
    pub fn settable(&self, name: &str) -> Option<&Variable> {
        let v = self.variable(name)?;
        if v.is_settable() {
            return Some(v);
        }
        Some(self.aliases(v).find(|a| a.is_settable()).unwrap_or(v))
    }

    pub fn enumeration(&self, type_name: &str) -> Option<&[EnumItem]> {
        self.enumerations
            .iter()
            .find(|(n, _)| n == type_name)
            .map(|(_, items)| items.as_slice())
    }

    /// The base unit of a unit of `UnitDefinitions`, if it is defined with one.
    pub fn unit_base(&self, name: &str) -> Option<&drape_fmi2::BaseUnit> {
        self.units
            .iter()
            .find(|u| u.name == name)
            .and_then(|u| u.base_unit.as_ref())
    }

    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }
}

/// A status as the FMI version of the call that returned it names it (`fmi2Error`,
/// `fmi3Error`): the engine has one status type for both.
pub fn status_name(status: FmiStatus, fmi3: bool) -> String {
    let name = status.to_string();
    match name.strip_prefix("fmi2") {
        Some(rest) if fmi3 => format!("fmi3{rest}"),
        _ => name,
    }
}

/// Joins the FMU's last log messages for an error message.
fn fmt_messages(messages: &[String]) -> String {
    if messages.is_empty() {
        String::new()
    } else {
        format!(" (FMU log: {})", messages.join(" | "))
    }
}

/// A failed call into one component. The master wraps it with the component's name and the time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SlaveError {
    /// The FMU returned a status other than fmi2OK / fmi2Warning.
    #[error("{function} returned {}{}", status_name(*status, function.starts_with("fmi3")), fmt_messages(messages))]
    Status {
        function: &'static str,
        status: FmiStatus,
        /// The FMU's most recent log messages (bounded), oldest first.
        messages: Vec<String>,
    },
    /// Value-reference and value slices of different lengths.
    #[error("{function}: {refs} value references but {values} values")]
    LengthMismatch {
        function: &'static str,
        refs: usize,
        values: usize,
    },
    /// A value reference the model does not have (mock slaves check this; FMUs report it
    /// through their status).
    #[error("{function}: unknown {space:?} value reference {vr}")]
    UnknownValueRef {
        function: &'static str,
        space: Space,
        vr: ValueRef,
    },
    /// The component does not support the call (e.g. state save/restore).
    #[error("{function} is not supported by this component")]
    Unsupported { function: &'static str },
    /// A String value contained a NUL byte and cannot cross the C interface.
    #[error("{function}: string value contains a NUL byte")]
    NulInString { function: &'static str },
    /// An integer the variable's type cannot hold: beyond fmi2Integer's 32 bits, beyond an
    /// FMI 3.0 Int8..UInt32's range or negative for a UInt, or a UInt64 above `i64::MAX`
    /// (beyond drape's 64-bit signed Integers). Never wrapped.
    #[error("{function}: {} (value reference {vr}) cannot hold {}, beyond its type {}", what.variable, what.value, what.ty)]
    OutOfRange {
        function: &'static str,
        vr: ValueRef,
        /// Boxed: rare, and every result of the hot path carries a SlaveError.
        what: Box<OutOfRange>,
    },
    /// A call made in the wrong state (a bug in the caller, reported instead of panicking).
    #[error("{function} called in state {state}")]
    WrongState {
        function: &'static str,
        state: &'static str,
    },
}

/// What [`SlaveError::OutOfRange`] names: the variable, the value and the type.
#[derive(Debug, Clone, PartialEq)]
pub struct OutOfRange {
    pub variable: String,
    pub value: String,
    pub ty: &'static str,
}

impl SlaveError {
    /// `value` does not fit `info`'s Integer-space variable `vr` of type `ty`.
    pub fn out_of_range(
        function: &'static str,
        info: &ModelInfo,
        vr: ValueRef,
        value: impl fmt::Display,
        ty: &'static str,
    ) -> SlaveError {
        SlaveError::OutOfRange {
            function,
            vr,
            what: Box::new(OutOfRange {
                variable: info.integer_name(vr),
                value: value.to_string(),
                ty,
            }),
        }
    }

    /// The function that failed.
    pub fn function(&self) -> &'static str {
        match self {
            SlaveError::Status { function, .. }
            | SlaveError::LengthMismatch { function, .. }
            | SlaveError::UnknownValueRef { function, .. }
            | SlaveError::Unsupported { function }
            | SlaveError::NulInString { function }
            | SlaveError::OutOfRange { function, .. }
            | SlaveError::WrongState { function, .. } => function,
        }
    }

    /// The FMI status this error corresponds to (Error for errors found on our side).
    pub fn status(&self) -> FmiStatus {
        match self {
            SlaveError::Status { status, .. } => *status,
            _ => FmiStatus::Error,
        }
    }
}

/// Checks that a call's slices have equal lengths.
pub(crate) fn check_len(
    function: &'static str,
    refs: usize,
    values: usize,
) -> Result<(), SlaveError> {
    if refs == values {
        Ok(())
    } else {
        Err(SlaveError::LengthMismatch {
            function,
            refs,
            values,
        })
    }
}

/// One component as the master sees it. All get/set calls are batched: one call per space
/// per component per step, with value-reference slices resolved once before the first step.
///
/// Life cycle (FMI 2.0 Co-Simulation): instantiated (by the constructor of the implementation)
/// → [`setup_experiment`](Slave::setup_experiment) → setting parameters and start values →
/// [`enter_initialization_mode`](Slave::enter_initialization_mode) → setting inputs →
/// [`exit_initialization_mode`](Slave::exit_initialization_mode) → repeated
/// set inputs / [`do_step`](Slave::do_step) / get outputs → [`terminate`](Slave::terminate).
pub trait Slave {
    fn info(&self) -> &ModelInfo;

    fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), SlaveError>;
    fn enter_initialization_mode(&mut self) -> Result<(), SlaveError>;
    fn exit_initialization_mode(&mut self) -> Result<(), SlaveError>;

    fn set_real(&mut self, vrs: &[ValueRef], values: &[f64]) -> Result<(), SlaveError>;
    fn set_integer(&mut self, vrs: &[ValueRef], values: &[i64]) -> Result<(), SlaveError>;
    fn set_boolean(&mut self, vrs: &[ValueRef], values: &[bool]) -> Result<(), SlaveError>;
    fn set_string(&mut self, vrs: &[ValueRef], values: &[String]) -> Result<(), SlaveError>;

    fn get_real(&mut self, vrs: &[ValueRef], out: &mut [f64]) -> Result<(), SlaveError>;
    fn get_integer(&mut self, vrs: &[ValueRef], out: &mut [i64]) -> Result<(), SlaveError>;
    fn get_boolean(&mut self, vrs: &[ValueRef], out: &mut [bool]) -> Result<(), SlaveError>;
    fn get_string(&mut self, vrs: &[ValueRef], out: &mut [String]) -> Result<(), SlaveError>;

    /// Advance from `time` to `time + step`. A Discard is reported as
    /// `SlaveError::Status { status: Discard, .. }` so the master can decide to retry.
    /// `no_set_prior` is FMI 2.0's `noSetFMUStatePriorToCurrentPoint`: true when the master
    /// will never restore a state from before `time + step` (an FMU may then drop its
    /// history, and some change their numerics), false only when it may roll back.
    fn do_step(&mut self, time: f64, step: f64, no_set_prior: bool) -> Result<(), SlaveError>;

    /// Save the component's state into its single internal slot (overwriting the previous one).
    fn save_state(&mut self) -> Result<(), SlaveError> {
        Err(SlaveError::Unsupported {
            function: "fmi2GetFMUstate",
        })
    }

    /// Restore the state saved by the last [`save_state`](Slave::save_state).
    fn restore_state(&mut self) -> Result<(), SlaveError> {
        Err(SlaveError::Unsupported {
            function: "fmi2SetFMUstate",
        })
    }

    /// After a step returned fmi2Discard or fmi2Error: does the component ask to end the
    /// simulation (FMI 2.0 `fmi2GetBooleanStatus(fmi2Terminated)`)? Default: no.
    fn terminated(&mut self) -> bool {
        false
    }

    /// After a termination request: the time the component reached (FMI 2.0
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`), if it can say. Default: unknown.
    fn last_successful_time(&mut self) -> Option<f64> {
        None
    }

    fn terminate(&mut self) -> Result<(), SlaveError>;
}

/// Sets one typed value (used for parameters and overrides, outside the hot path).
pub fn set_value(slave: &mut dyn Slave, vr: ValueRef, value: &Value) -> Result<(), SlaveError> {
    match value {
        Value::Real(x) => slave.set_real(&[vr], &[*x]),
        Value::Integer(i) => slave.set_integer(&[vr], &[*i]),
        Value::Boolean(b) => slave.set_boolean(&[vr], &[*b]),
        Value::String(s) => slave.set_string(&[vr], std::slice::from_ref(s)),
    }
}

/// Reads one variable's current value (outside the hot path).
pub fn get_value(slave: &mut dyn Slave, var: &Variable) -> Result<Value, SlaveError> {
    let vr = [var.vr];
    Ok(match var.ty.space() {
        Space::Real => {
            let mut v = [0.0];
            slave.get_real(&vr, &mut v)?;
            Value::Real(v[0])
        }
        Space::Integer => {
            let mut v = [0];
            slave.get_integer(&vr, &mut v)?;
            Value::Integer(v[0])
        }
        Space::Boolean => {
            let mut v = [false];
            slave.get_boolean(&vr, &mut v)?;
            Value::Boolean(v[0])
        }
        Space::String => {
            let mut v = [String::new()];
            slave.get_string(&vr, &mut v)?;
            let [s] = v;
            Value::String(s)
        }
    })
}

/// One dimension of an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extent {
    /// `<Dimension start="3"/>`.
    Fixed(u64),
    /// `<Dimension valueReference="…"/>`: the value of that (structural) parameter.
    Variable(ValueRef),
}

/// An array variable of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayVariable {
    /// The array as one variable (its own value reference, type, causality, …; no start).
    pub var: Variable,
    pub dims: Vec<Extent>,
    /// The start values as the model description gives them, flattened row-major.
    pub start: Vec<Value>,
    /// The size of each dimension in this [`ModelInfo`].
    pub shape: Vec<u64>,
    /// The value reference of the first element (the others follow).
    pub first: ValueRef,
    /// How many of the model's scalar variables precede it (so elements keep its place).
    pub at: usize,
}

impl ArrayVariable {
    /// The number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product::<u64>() as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of the element at flat (row-major) position `k`: `a[1]` is the first.
    pub fn element_name(&self, k: usize) -> String {
        let mut index = vec![0u64; self.shape.len()];
        let mut rest = k as u64;
        for (d, size) in self.shape.iter().enumerate().rev() {
            index[d] = rest % size.max(&1) + 1;
            rest /= size.max(&1);
        }
        let parts: Vec<String> = index.iter().map(u64::to_string).collect();
        format!("{}[{}]", self.var.name, parts.join(","))
    }

    /// The dimensions with their sizes in this model: `[3]`, `[n=3]`.
    pub fn shape_text(&self, info: &ModelInfo) -> String {
        let names = self.dims_text(info);
        let names = names.trim_start_matches('[').trim_end_matches(']');
        let parts: Vec<String> = names
            .split(',')
            .zip(&self.dims)
            .zip(&self.shape)
            .map(|((n, d), s)| match d {
                Extent::Fixed(_) => s.to_string(),
                Extent::Variable(_) => format!("{n}={s}"),
            })
            .collect();
        format!("[{}]", parts.join(","))
    }

    /// Does `vr` name one of its elements? Its flat position, if so.
    pub fn position(&self, vr: ValueRef) -> Option<usize> {
        let k = vr.checked_sub(self.first)? as usize;
        (k < self.len()).then_some(k)
    }

    /// The dimensions as text, each a size or the parameter that sizes it: `[n]`, `[3]`.
    pub fn dims_text(&self, info: &ModelInfo) -> String {
        let parts: Vec<String> = self
            .dims
            .iter()
            .map(|d| match d {
                Extent::Fixed(s) => s.to_string(),
                Extent::Variable(vr) => info
                    .variables
                    .iter()
                    .find(|v| v.vr == *vr && info.element(v.vr).is_none())
                    .map_or(format!("vr {vr}"), |v| v.name.clone()),
            })
            .collect();
        format!("[{}]", parts.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_of_different_lengths_never_reach_an_fmu() {
        assert!(check_len("fmi2SetReal", 3, 3).is_ok());
        let e = check_len("fmi2SetReal", 3, 2).unwrap_err();
        assert!(matches!(
            e,
            SlaveError::LengthMismatch {
                refs: 3,
                values: 2,
                ..
            }
        ));
        assert!(e.to_string().contains("fmi2SetReal"), "{e}");
    }
}
