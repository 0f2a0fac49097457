//! The FMI 2.0 model description as data: every element drape reads, and the attribute
//! rules that need no reader or checker ([`ModelDescription::effective`]).

/// JSON has no infinity or NaN: they are written as the XML writes them ("INF", "-INF", "NaN").
mod ser {
    use serde::Serializer;
    fn text(x: f64) -> Option<&'static str> {
        if x.is_nan() {
            Some("NaN")
        } else if x == f64::INFINITY {
            Some("INF")
        } else if x == f64::NEG_INFINITY {
            Some("-INF")
        } else {
            None
        }
    }
    pub fn f64<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        match text(*x) {
            Some(t) => s.serialize_str(t),
            None => s.serialize_f64(*x),
        }
    }
    pub fn opt_f64<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match x {
            None => s.serialize_none(),
            Some(x) => f64(x, s),
        }
    }
}

use serde::Serialize;
use std::fmt;

/// Why a text is not a readable FMI 2.0 model description. Anything that can be read is
/// read; what breaks a rule of the standard is a [`Problem`](crate::Problem) instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadError {
    #[error("not well-formed XML or not a model description: {0}")]
    Xml(String),
    #[error("fmiVersion is {0:?}, not 2.0")]
    Version(String),
    #[error("<{element}> {attribute}={value:?}: {expected}")]
    Attribute {
        element: String,
        attribute: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("ScalarVariable {name:?}: {detail}")]
    Variable { name: String, detail: String },
    #[error("SimpleType {name:?}: {detail}")]
    SimpleType { name: String, detail: String },
}

/// An FMI attribute enumeration with its XML names (also used by drape-fmi3, whose schema shares
/// the pattern); the caller's scope needs `Serialize` and `fmt`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi_enum {
    ($(#[$m:meta])* $name:ident { $($variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
        pub enum $name {
            $(#[serde(rename = $text)] $variant),+
        }
        impl $name {
            /// The attribute value as written in the XML.
            pub fn name(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
            /// Parses the attribute value (case-sensitive, as the XSD).
            pub fn parse(text: &str) -> Option<$name> {
                match text { $($text => Some($name::$variant),)+ _ => None }
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

fmi_enum!(
    /// `causality` of a ScalarVariable (default `local`).
    Causality {
        Parameter = "parameter",
        CalculatedParameter = "calculatedParameter",
        Input = "input",
        Output = "output",
        Local = "local",
        Independent = "independent",
    }
);
fmi_enum!(
    /// `variability` of a ScalarVariable (default `continuous`).
    Variability {
        Constant = "constant",
        Fixed = "fixed",
        Tunable = "tunable",
        Discrete = "discrete",
        Continuous = "continuous",
    }
);
fmi_enum!(
    /// `initial` of a ScalarVariable (default from causality and variability, FMI 2.0 §2.2.7).
    Initial {
        Exact = "exact",
        Approx = "approx",
        Calculated = "calculated",
    }
);
fmi_enum!(
    /// The element naming a variable's or a type's base type.
    BaseType {
        Real = "Real",
        Integer = "Integer",
        Boolean = "Boolean",
        String = "String",
        Enumeration = "Enumeration",
    }
);
fmi_enum!(
    /// One entry of `dependenciesKind` (FMI 2.0 §2.2.8).
    DependencyKind {
        Dependent = "dependent",
        Constant = "constant",
        Fixed = "fixed",
        Tunable = "tunable",
        Discrete = "discrete",
    }
);
fmi_enum!(
    /// `variableNamingConvention` (default `flat`).
    NamingConvention {
        Flat = "flat",
        Structured = "structured",
    }
);

/// The four value-reference spaces of FMI 2.0, one get/set function pair each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Space {
    Real,
    Integer,
    Boolean,
    String,
}

impl Space {
    pub fn name(self) -> &'static str {
        match self {
            Space::Real => "Real",
            Space::Integer => "Integer",
            Space::Boolean => "Boolean",
            Space::String => "String",
        }
    }
}

impl BaseType {
    /// The value-reference space of this type (Enumerations use the Integer functions).
    #[inline]
    pub fn space(self) -> Space {
        match self {
            BaseType::Real => Space::Real,
            BaseType::Integer | BaseType::Enumeration => Space::Integer,
            BaseType::Boolean => Space::Boolean,
            BaseType::String => Space::String,
        }
    }
}

impl Initial {
    /// The `initial` FMI 2.0 §2.2.7 implies when the attribute is absent; `None` where the
    /// standard defines none (independent variables, and illegal combinations).
    pub fn default_for(causality: Causality, variability: Variability) -> Option<Initial> {
        use Causality as C;
        use Variability as V;
        match (variability, causality) {
            (V::Constant, C::Output | C::Local) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::Parameter) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(Initial::Calculated),
            (V::Discrete | V::Continuous, C::Input) => Some(Initial::Exact),
            (V::Discrete | V::Continuous, C::Output | C::Local) => Some(Initial::Calculated),
            _ => None,
        }
    }
}

/// The whole model description.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: NamingConvention,
    pub number_of_event_indicators: Option<u32>,
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: Option<CoSimulation>,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<Category>,
    pub default_experiment: Option<DefaultExperiment>,
    pub model_variables: Vec<ScalarVariable>,
    pub model_structure: ModelStructure,
    /// The child elements of `<fmiModelDescription>` in document order, each with its
    /// 1-based line (FMI 2.0 §2.2.1 fixes their order; [`Problem::ElementOrder`](crate::Problem::ElementOrder)).
    #[serde(skip)]
    pub child_elements: Vec<(String, usize)>,
}

/// `<CoSimulation>`: absent flags are `false` (0 for the derivative order), as the XSD says.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "canGetAndSetFMUstate")]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "canSerializeFMUstate")]
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// `<ModelExchange>` (read so that `drape check` can say an FMU is Model Exchange only).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "canGetAndSetFMUstate")]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "canSerializeFMUstate")]
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// One `<Unit>` of `UnitDefinitions`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// SI exponents and the affine map value_SI = factor * value_unit + offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    #[serde(rename = "A")]
    pub a: i32,
    #[serde(rename = "K")]
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    #[serde(serialize_with = "ser::f64")]
    pub factor: f64,
    #[serde(serialize_with = "ser::f64")]
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// value_display = factor * value_unit + offset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisplayUnit {
    pub name: String,
    #[serde(serialize_with = "ser::f64")]
    pub factor: f64,
    #[serde(serialize_with = "ser::f64")]
    pub offset: f64,
}

/// One `<SimpleType>`: its base type's attributes and, for enumerations, the items.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    #[serde(flatten)]
    pub attributes: TypeAttributes,
    pub items: Vec<Item>,
}

/// One `<Item>` of an enumeration type.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// The attributes of a `<Real>`, `<Integer>`, `<Boolean>`, `<String>` or `<Enumeration>`
/// element as written (in a variable or a type definition). Attributes the base type does
/// not have are `None`. Integer and Enumeration bounds are integers, exact in `f64`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TypeAttributes {
    #[serde(rename = "type")]
    pub base: BaseType,
    /// Only on variables.
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub min: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub max: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub nominal: Option<f64>,
    pub unbounded: Option<bool>,
    /// Only on variables; the text (parsed by whoever knows what to do with a bad one).
    pub start: Option<String>,
    /// Only on Real variables: 1-based index of the state this is the derivative of.
    pub derivative: Option<u32>,
    pub reinit: Option<bool>,
}

/// One `<Category>` of `LogCategories`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Category {
    pub name: String,
    pub description: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DefaultExperiment {
    #[serde(serialize_with = "ser::opt_f64")]
    pub start_time: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub stop_time: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub tolerance: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub step_size: Option<f64>,
}

/// One `<ScalarVariable>`. `variability` is defaulted (continuous) when absent; `initial`
/// keeps what is written (see [`ScalarVariable::initial_or_default`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    #[serde(flatten)]
    pub attributes: TypeAttributes,
    /// 1-based line of the `<ScalarVariable>` in the file, for messages.
    pub line: usize,
}

impl ScalarVariable {
    pub fn base_type(&self) -> BaseType {
        self.attributes.base
    }
    pub fn initial_or_default(&self) -> Option<Initial> {
        self.initial
            .or_else(|| Initial::default_for(self.causality, self.variability))
    }
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// One `<Unknown>`: 1-based indices into `ModelVariables`. `None` when the attribute is
/// absent (meaning "depends on everything"), empty when it is present and empty.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Unknown {
    pub index: u32,
    pub dependencies: Option<Vec<u32>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

/// A variable's attributes after applying its declared type.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Effective {
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: bool,
    #[serde(serialize_with = "ser::opt_f64")]
    pub min: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub max: Option<f64>,
    #[serde(serialize_with = "ser::opt_f64")]
    pub nominal: Option<f64>,
    pub unbounded: bool,
}

impl ModelDescription {
    pub fn type_definition(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.iter().find(|u| u.name == name)
    }

    /// The variable at a 1-based `ModelStructure` index.
    pub fn variable_at(&self, index: u32) -> Option<&ScalarVariable> {
        index
            .checked_sub(1)
            .and_then(|i| self.model_variables.get(i as usize))
    }

    /// The enumeration items a variable may take (its declared type's), if any.
    pub fn items(&self, v: &ScalarVariable) -> &[Item] {
        v.attributes
            .declared_type
            .as_deref()
            .and_then(|d| self.type_definition(d))
            .map_or(&[], |t| t.items.as_slice())
    }

    /// A variable's attributes with its declared type applied: each attribute the variable
    /// does not give itself comes from the type (FMI 2.0 §2.2.7: "the attributes of the
    /// variable override the attributes of the declared type").
    pub fn effective(&self, v: &ScalarVariable) -> Effective {
        let own = &v.attributes;
        let ty = own
            .declared_type
            .as_deref()
            .and_then(|d| self.type_definition(d))
            .map(|t| &t.attributes);
        fn pick<T: Clone>(own: &Option<T>, ty: Option<&Option<T>>) -> Option<T> {
            own.clone().or_else(|| ty.and_then(|t| t.clone()))
        }
        Effective {
            quantity: pick(&own.quantity, ty.map(|t| &t.quantity)),
            unit: pick(&own.unit, ty.map(|t| &t.unit)),
            display_unit: pick(&own.display_unit, ty.map(|t| &t.display_unit)),
            relative_quantity: pick(&own.relative_quantity, ty.map(|t| &t.relative_quantity))
                .unwrap_or(false),
            min: pick(&own.min, ty.map(|t| &t.min)),
            max: pick(&own.max, ty.map(|t| &t.max)),
            nominal: pick(&own.nominal, ty.map(|t| &t.nominal)),
            unbounded: pick(&own.unbounded, ty.map(|t| &t.unbounded)).unwrap_or(false),
        }
    }
}
