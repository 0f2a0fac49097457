//! The FMI 3.0 model description as data: every element drape reads. Units are FMI 2.0's
//! (`drape_fmi2::Unit`: FMI 3.0 keeps the same BaseUnit exponents, factor and offset), and so
//! are variability, initial and the dependency kinds; what FMI 3.0 changed has its own type.

use drape_fmi2::Variability;
use drape_fmi2::{Category, DefaultExperiment, DependencyKind, Initial, NamingConvention, Unit};
use serde::Serialize;
use std::fmt;

/// Why a text is not a readable FMI 3.0 model description (what breaks a rule of the
/// standard but can be read is a [`Problem`](crate::Problem) instead).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadError {
    #[error("not well-formed XML or not a model description: {0}")]
    Xml(String),
    #[error("fmiVersion is {0:?}, not 3.0")]
    Version(String),
    #[error("line {line}: <{element}> {attribute}={value:?}: {expected}")]
    Attribute {
        element: String,
        attribute: String,
        value: String,
        expected: &'static str,
        line: usize,
    },
    #[error("line {line}: <{element}> lacks the required attribute {attribute}")]
    Missing {
        element: String,
        attribute: &'static str,
        line: usize,
    },
    #[error("nesting deeper than {0} levels")]
    TooDeep(usize),
}

use drape_fmi2::fmi_enum;

fmi_enum!(
    /// `causality` of an FMI 3.0 variable (default `local`); FMI 3.0 adds `structuralParameter`.
    Causality3 {
        StructuralParameter = "structuralParameter",
        Parameter = "parameter",
        CalculatedParameter = "calculatedParameter",
        Input = "input",
        Output = "output",
        Local = "local",
        Independent = "independent",
    }
);
fmi_enum!(
    /// The element of an FMI 3.0 variable: its type (FMI 3.0 §2.4.7.5).
    VariableType {
        Float32 = "Float32",
        Float64 = "Float64",
        Int8 = "Int8",
        UInt8 = "UInt8",
        Int16 = "Int16",
        UInt16 = "UInt16",
        Int32 = "Int32",
        UInt32 = "UInt32",
        Int64 = "Int64",
        UInt64 = "UInt64",
        Boolean = "Boolean",
        String = "String",
        Binary = "Binary",
        Enumeration = "Enumeration",
        Clock = "Clock",
    }
);

impl VariableType {
    pub fn is_float(self) -> bool {
        matches!(self, VariableType::Float32 | VariableType::Float64)
    }
    /// Int8 .. UInt64 (not Enumeration).
    pub fn is_integer(self) -> bool {
        use VariableType as T;
        matches!(
            self,
            T::Int8 | T::UInt8 | T::Int16 | T::UInt16 | T::Int32 | T::UInt32 | T::Int64 | T::UInt64
        )
    }
    /// The range of an integer type (Enumerations are Int64), `None` for the others.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        use VariableType as T;
        Some(match self {
            T::Int8 => (i8::MIN.into(), i8::MAX.into()),
            T::UInt8 => (0, u8::MAX.into()),
            T::Int16 => (i16::MIN.into(), i16::MAX.into()),
            T::UInt16 => (0, u16::MAX.into()),
            T::Int32 => (i32::MIN.into(), i32::MAX.into()),
            T::UInt32 => (0, u32::MAX.into()),
            T::Int64 | T::Enumeration => (i64::MIN.into(), i64::MAX.into()),
            T::UInt64 => (0, u64::MAX.into()),
            _ => return None,
        })
    }
    /// The `<…Type>` element of TypeDefinitions declaring a type for this variable element.
    pub fn type_element(self) -> String {
        format!("{}Type", self.name())
    }
    /// The default variability (FMI 3.0 §2.4.7.4: continuous for floats, discrete otherwise).
    pub fn default_variability(self) -> Variability {
        if self.is_float() {
            Variability::Continuous
        } else {
            Variability::Discrete
        }
    }
}

/// The whole FMI 3.0 model description.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub instantiation_token: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: Option<NamingConvention>,
    pub model_exchange: Option<Interface>,
    pub co_simulation: Option<CoSimulation>,
    pub scheduled_execution: Option<Interface>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<TypeDefinition>,
    pub log_categories: Vec<Category>,
    pub default_experiment: Option<DefaultExperiment>,
    pub model_variables: Vec<Variable>,
    pub model_structure: ModelStructure,
}

/// `<ModelExchange>` or `<ScheduledExecution>`: read so that `drape check` can say an FMU
/// lacks Co-Simulation.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Interface {
    pub model_identifier: String,
}

/// `<CoSimulation>`: absent flags are `false`, as the XSD says.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "canGetAndSetFMUState")]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "canSerializeFMUState")]
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub provides_per_element_dependencies: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub fixed_internal_step_size: Option<f64>,
    pub max_output_derivative_order: u32,
    pub recommended_intermediate_input_smoothness: i32,
    pub provides_intermediate_update: bool,
    pub might_return_early_from_do_step: bool,
    pub can_return_early_after_intermediate_update: bool,
    pub has_event_mode: bool,
    pub provides_evaluate_discrete_states: bool,
}

/// One `<…Type>` of TypeDefinitions (`Float64Type`, `EnumerationType`, …).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TypeDefinition {
    pub name: String,
    /// The variable element this type is for (`Float64Type` → Float64).
    #[serde(rename = "type")]
    pub ty: VariableType,
    pub description: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    /// Bounds as written (an Int64 or UInt64 bound need not be exact in f64).
    pub min: Option<String>,
    pub max: Option<String>,
    pub nominal: Option<String>,
    pub unbounded: Option<bool>,
    pub items: Vec<Item>,
}

/// One `<Item>` of an `EnumerationType` (values are Int64 in FMI 3.0).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    pub name: String,
    pub value: i64,
    pub description: Option<String>,
}

/// One `<Dimension>` of an array variable: a fixed size (`start`) or the value reference of
/// the structural parameter or constant giving it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Dimension {
    pub start: Option<u64>,
    pub value_reference: Option<u32>,
    pub line: usize,
}

/// One `<Alias>` of a variable: another name of the same value.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Alias {
    pub name: String,
    pub description: Option<String>,
    pub display_unit: Option<String>,
}

/// One variable of ModelVariables. `variability` keeps what is written (see
/// [`Variable::variability_or_default`]); so does `initial`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Variable {
    pub name: String,
    #[serde(rename = "type")]
    pub ty: VariableType,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality3,
    pub variability: Option<Variability>,
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    pub intermediate_update: Option<bool>,
    pub previous: Option<u32>,
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub min: Option<String>,
    pub max: Option<String>,
    pub nominal: Option<String>,
    pub unbounded: Option<bool>,
    /// The start values as written: one for a scalar (the attribute, split on whitespace,
    /// or one `<Start value=…>` per element for String and Binary), one per element for an
    /// array.
    pub start: Option<Vec<String>>,
    pub derivative: Option<u32>,
    pub reinit: Option<bool>,
    pub dimensions: Vec<Dimension>,
    pub aliases: Vec<Alias>,
    /// 1-based line of the element, for messages.
    pub line: usize,
}

impl Variable {
    pub fn variability_or_default(&self) -> Variability {
        self.variability
            .unwrap_or_else(|| self.ty.default_variability())
    }
    /// The `initial` FMI 3.0 §2.4.7.4 implies where the attribute is absent.
    pub fn initial_or_default(&self) -> Option<Initial> {
        self.initial
            .or_else(|| default_initial(self.causality, self.variability_or_default()))
    }
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }
}

/// FMI 3.0's table of `initial` defaults (the FMI 2.0 one with structural parameters as
/// parameters).
pub fn default_initial(causality: Causality3, variability: Variability) -> Option<Initial> {
    use drape_fmi2::Causality as C2;
    let c = match causality {
        Causality3::StructuralParameter | Causality3::Parameter => C2::Parameter,
        Causality3::CalculatedParameter => C2::CalculatedParameter,
        Causality3::Input => C2::Input,
        Causality3::Output => C2::Output,
        Causality3::Local => C2::Local,
        Causality3::Independent => C2::Independent,
    };
    Initial::default_for(c, variability)
}

/// `<ModelStructure>`: each unknown names a value reference (not an index, as FMI 2.0 did).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub continuous_state_derivatives: Vec<Unknown>,
    pub clocked_states: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    pub event_indicators: Vec<Unknown>,
}

/// One `<Output>`, `<InitialUnknown>`, …: `dependencies` is `None` when absent ("depends on
/// everything"), empty when present and empty.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Unknown {
    pub value_reference: u32,
    pub dependencies: Option<Vec<u32>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
    pub line: usize,
}

impl ModelDescription {
    pub fn type_definition(&self, name: &str) -> Option<&TypeDefinition> {
        self.type_definitions.iter().find(|t| t.name == name)
    }
    pub fn variable_by_vr(&self, vr: u32) -> Option<&Variable> {
        self.model_variables
            .iter()
            .find(|v| v.value_reference == vr)
    }
    /// The attribute `pick` of a variable, else of its declared type (FMI 3.0 §2.4.7: the
    /// variable's own attributes win).
    pub fn effective<T: Clone>(
        &self,
        v: &Variable,
        pick: impl Fn(&Variable) -> &Option<T>,
        pick_type: impl Fn(&TypeDefinition) -> &Option<T>,
    ) -> Option<T> {
        pick(v).clone().or_else(|| {
            v.declared_type
                .as_deref()
                .and_then(|d| self.type_definition(d))
                .and_then(|t| pick_type(t).clone())
        })
    }
    /// The enumeration items a variable may take (its declared type's).
    pub fn items(&self, v: &Variable) -> &[Item] {
        v.declared_type
            .as_deref()
            .and_then(|d| self.type_definition(d))
            .map_or(&[], |t| t.items.as_slice())
    }
}
