//! The variable table: the single source of truth of an FMU's interface.
//!
//! Each FMU declares its variables as `const Var`s and lists them in one `const Table`.
//! The same constants are the handles the model code uses (`values.real(&TAU)`), the
//! input of the modelDescription.xml generator ([`crate::xml`]) and of the GUID.

use crate::units::Unit;

/// FMI base type of a variable, with its Enumeration type ([`BaseType`] without it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    /// An FMI Enumeration; get and set through fmi2GetInteger / fmi2SetInteger.
    Enumeration(&'static EnumType),
}

impl VarType {
    /// The FMI base type (the element name in the XML).
    #[inline]
    pub fn base(&self) -> BaseType {
        match self {
            VarType::Real => BaseType::Real,
            VarType::Integer => BaseType::Integer,
            VarType::Boolean => BaseType::Boolean,
            VarType::String => BaseType::String,
            VarType::Enumeration(_) => BaseType::Enumeration,
        }
    }
    /// The value-reference space this type lives in (Enumerations share the Integer space).
    #[inline]
    pub fn space(&self) -> Space {
        self.base().space()
    }
}

// Causality, variability, initial, base types and value-reference spaces are the FMI 2.0
// data model's (drape-fmi2), shared with the master's reader; the XML writer writes their
// `name()`.
pub use drape_fmi2::{BaseType, Causality, Initial, Space, Variability};

/// A start value. `None` where the spec forbids one (initial = calculated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    None,
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// An FMI Enumeration type; item values are 1..=n in order.
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// (name, description)
    pub items: &'static [(&'static str, &'static str)],
}

impl EnumType {
    /// The value of item `name` (1-based), if it exists.
    pub fn value_of(&self, name: &str) -> Option<i32> {
        self.items
            .iter()
            .position(|(n, _)| *n == name)
            .map(|i| i as i32 + 1)
    }
    /// The item name of `value`, if in range.
    pub fn name_of(&self, value: i32) -> Option<&'static str> {
        usize::try_from(value - 1)
            .ok()
            .and_then(|i| self.items.get(i))
            .map(|(n, _)| *n)
    }
}

/// How a known enters an unknown (FMI 2.0 `dependenciesKind`; the two kinds allowed for
/// InitialUnknowns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepKind {
    /// No particular structure: f(.., v, ..).
    Dependent,
    /// A constant factor: c·v.
    Constant,
}

impl DepKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            DepKind::Dependent => "dependent",
            DepKind::Constant => "constant",
        }
    }
}

/// One dependency of an output on an input of the same table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dep {
    pub on: &'static Var,
    pub kind: DepKind,
}

impl Dep {
    /// `on` enters without a particular structure.
    pub const fn on(v: &'static Var) -> Dep {
        Dep {
            on: v,
            kind: DepKind::Dependent,
        }
    }
    /// `on` enters as a constant factor (c·v).
    pub const fn linear(v: &'static Var) -> Dep {
        Dep {
            on: v,
            kind: DepKind::Constant,
        }
    }
}

/// What a variable holds: FMI 2.0 knows scalars only; the other two exist in the FMI 3.0
/// build only (left out of the FMI 2.0 XML, its GUID and the fmi2 functions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Scalar,
    /// A UInt64 structural parameter (`causality="structuralParameter"`, fixed, start 0):
    /// the length of the arrays that name it. Set in Configuration Mode only.
    Structural,
    /// A 1-D Float64 fixed parameter whose length is the structural parameter given.
    Array(&'static Var),
}

/// Most elements an array may have (8 MB of f64): a structural parameter above it is refused,
/// so no host can make the FMU allocate without bound.
pub const MAX_ARRAY_LEN: u64 = 1 << 20;

/// One variable. Build with the `const fn` constructors and modifiers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    pub vr: u32,
    pub name: &'static str,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Start,
    pub unit: Option<&'static Unit>,
    /// Display unit name (must be one of the unit's display units); defaults to the unit's first.
    pub display_unit: Option<&'static str>,
    pub description: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Outputs: the inputs this output reads directly at a communication point (between
    /// steps). Empty = it changes only in fmi2DoStep. Written to ModelStructure/Outputs.
    pub output_deps: &'static [Dep],
    /// Outputs: the inputs this output's value at the end of initialization reads (the
    /// inputs set in Initialization Mode). Written to ModelStructure/InitialUnknowns.
    /// Both lists name inputs only (see docs/architecture.md, "Dependencies").
    pub initial_deps: &'static [Dep],
    /// Scalar, or one of the FMI 3.0-only kinds.
    pub shape: Shape,
}

impl Var {
    const fn base(vr: u32, name: &'static str, ty: VarType) -> Var {
        Var {
            vr,
            name,
            ty,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: Start::None,
            unit: None,
            display_unit: None,
            description: "",
            min: None,
            max: None,
            output_deps: &[],
            initial_deps: &[],
            shape: Shape::Scalar,
        }
    }
    pub const fn real(vr: u32, name: &'static str) -> Var {
        Var::base(vr, name, VarType::Real)
    }
    pub const fn integer(vr: u32, name: &'static str) -> Var {
        let mut v = Var::base(vr, name, VarType::Integer);
        v.variability = Variability::Discrete;
        v
    }
    pub const fn boolean(vr: u32, name: &'static str) -> Var {
        let mut v = Var::base(vr, name, VarType::Boolean);
        v.variability = Variability::Discrete;
        v
    }
    pub const fn string(vr: u32, name: &'static str) -> Var {
        let mut v = Var::base(vr, name, VarType::String);
        v.variability = Variability::Discrete;
        v
    }
    pub const fn enumeration(vr: u32, name: &'static str, ty: &'static EnumType) -> Var {
        let mut v = Var::base(vr, name, VarType::Enumeration(ty));
        v.variability = Variability::Discrete;
        v
    }

    /// An FMI 3.0 structural parameter: a UInt64, fixed, start 0, the length of the arrays
    /// that name it ([`Var::real_array`]). Its value reference lives in its own FMI 3.0
    /// space ([`crate::xml3::vr3`]); FMI 2.0 does not see it.
    pub const fn structural(vr: u32, name: &'static str) -> Var {
        let mut v = Var::base(vr, name, VarType::Integer).parameter();
        v.start = Start::Integer(0);
        v.shape = Shape::Structural;
        v
    }

    /// An FMI 3.0 Float64 array parameter (fixed) of `len` elements, `len` a
    /// [`Var::structural`] of the same table; its value reference is a Real one. Until a host
    /// sets it, its elements are 0. FMI 2.0 does not see it.
    pub const fn real_array(vr: u32, name: &'static str, len: &'static Var) -> Var {
        let mut v = Var::base(vr, name, VarType::Real).parameter();
        v.shape = Shape::Array(len);
        v
    }

    /// Whether FMI 2.0 sees this variable (the FMI 3.0-only shapes are not scalars).
    #[inline]
    pub const fn is_scalar(&self) -> bool {
        matches!(self.shape, Shape::Scalar)
    }

    /// The name of this variable's FMI 3.0 value-reference space (FMI 2.0's for scalars and
    /// arrays, `UInt64` for structural parameters): value references are unique within one.
    pub fn vr_space_name(&self) -> &'static str {
        match self.shape {
            Shape::Structural => "UInt64",
            _ => self.space().name(),
        }
    }

    /// An Enumeration of the Rust enum `E` ([`crate::fmi_enum!`]), starting at `E::DEFAULT`.
    pub const fn enumeration_of<E: crate::FmiEnum>(vr: u32, name: &'static str) -> Var {
        Var::enumeration(vr, name, E::TYPE).start_int(E::DEFAULT_INDEX)
    }

    const fn time_variability(&self) -> Variability {
        match self.ty {
            VarType::Real => Variability::Continuous,
            _ => Variability::Discrete,
        }
    }

    /// A fixed parameter (set before initialization ends). Needs a start value.
    pub const fn parameter(mut self) -> Var {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self
    }
    /// A parameter that may also change between steps.
    pub const fn tunable(mut self) -> Var {
        self.causality = Causality::Parameter;
        self.variability = Variability::Tunable;
        self.initial = Some(Initial::Exact);
        self
    }
    /// An input. Needs a start value.
    pub const fn input(mut self) -> Var {
        self.causality = Causality::Input;
        self.variability = self.time_variability();
        self.initial = None;
        self
    }
    /// An output, computed by the model (initial = calculated, no start).
    pub const fn output(mut self) -> Var {
        self.causality = Causality::Output;
        self.variability = self.time_variability();
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }
    /// A local variable (exposed for inspection, not for connection).
    pub const fn local(mut self) -> Var {
        self.causality = Causality::Local;
        self.variability = self.time_variability();
        self.initial = Some(Initial::Calculated);
        self
    }
    pub const fn start(mut self, v: f64) -> Var {
        self.start = Start::Real(v);
        self
    }
    pub const fn start_int(mut self, v: i32) -> Var {
        self.start = Start::Integer(v);
        self
    }
    pub const fn start_bool(mut self, v: bool) -> Var {
        self.start = Start::Boolean(v);
        self
    }
    pub const fn start_str(mut self, v: &'static str) -> Var {
        self.start = Start::String(v);
        self
    }
    pub const fn unit(mut self, u: &'static Unit) -> Var {
        self.unit = Some(u);
        self
    }
    pub const fn display(mut self, display_unit: &'static str) -> Var {
        self.display_unit = Some(display_unit);
        self
    }
    pub const fn describe(mut self, d: &'static str) -> Var {
        self.description = d;
        self
    }
    pub const fn min(mut self, m: f64) -> Var {
        self.min = Some(m);
        self
    }
    pub const fn max(mut self, m: f64) -> Var {
        self.max = Some(m);
        self
    }

    /// Declare the inputs this output reads at the end of initialization.
    pub const fn initial_depends_on(mut self, deps: &'static [Dep]) -> Var {
        self.initial_deps = deps;
        self
    }
    /// Declare the inputs this output reads directly between steps (direct feedthrough).
    pub const fn depends_on(mut self, deps: &'static [Dep]) -> Var {
        self.output_deps = deps;
        self
    }

    #[inline]
    pub fn space(&self) -> Space {
        self.ty.space()
    }

    /// Whether a host may set this variable (in some state).
    pub fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
            && self.variability != Variability::Constant
    }
}

/// The default experiment written into the XML.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// One FMU's interface.
#[derive(Debug)]
pub struct Table {
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub variables: &'static [Var],
    pub enum_types: &'static [&'static EnumType],
    pub default_experiment: DefaultExperiment,
    /// HTML fragment for documentation/index.html: the equations the FMU implements.
    pub documentation: &'static str,
}

/// Value reference of the kit's own `fault_injection` String parameter, appended to every table.
pub const FAULT_INJECTION_VR: u32 = 9000;

/// Value references at or above this are reserved for the kit.
pub const RESERVED_VR_START: u32 = 9000;

/// The kit's test hook, present in every FMU: `"<kind>@<n>"` makes the n-th (0-based)
/// `fmi2DoStep` call of the instance fail with kind `error`, `discard`, `fatal` or `panic`, or
/// return fmi2Discard with fmi2Terminated true (`terminate`: the FMU ends the simulation;
/// calls are counted across rollbacks, so a retried step passes). Empty = off.
pub const FAULT_INJECTION: Var = Var::string(FAULT_INJECTION_VR, "fault_injection")
    .parameter()
    .start_str("")
    .describe(
        "Testing hook: '<error|discard|fatal|panic>@<n>' fails the n-th (0-based) doStep, 'terminate@<n>' ends the simulation there (fmi2Discard, fmi2Terminated = true); empty = off",
    );

/// A problem in a table, found by [`Table::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("variable `{name}`: duplicate {space} value reference {vr} (also used by `{other}`)")]
    DuplicateVr {
        name: &'static str,
        other: &'static str,
        space: &'static str,
        vr: u32,
    },
    #[error("variable `{0}` is declared twice")]
    DuplicateName(&'static str),
    #[error("variable `{name}`: value reference {vr} is reserved for the export kit (>= {RESERVED_VR_START})")]
    ReservedVr { name: &'static str, vr: u32 },
    #[error("variable `{name}`: {reason}")]
    Invalid {
        name: &'static str,
        reason: &'static str,
    },
    #[error("variable `{name}`: display unit `{display}` is not declared by unit `{unit}`")]
    UnknownDisplayUnit {
        name: &'static str,
        display: &'static str,
        unit: &'static str,
    },
    #[error("variable `{name}`: dependency on `{on}`: {reason}")]
    BadDependency {
        name: &'static str,
        on: &'static str,
        reason: &'static str,
    },
    #[error("variable `{name}`: enumeration type `{ty}` is not listed in the table's enum_types")]
    UnlistedEnum {
        name: &'static str,
        ty: &'static str,
    },
    #[error("array `{name}`: its length `{len}` is not a variable of this table")]
    LengthNotInTable {
        name: &'static str,
        len: &'static str,
    },
    #[error("array `{name}`: its length `{len}` is not a structural parameter (Var::structural)")]
    LengthNotStructural {
        name: &'static str,
        len: &'static str,
    },
    #[error("array `{name}`: {reason}")]
    BadArray {
        name: &'static str,
        reason: &'static str,
    },
    #[error("structural parameter `{name}`: {reason}")]
    BadStructural {
        name: &'static str,
        reason: &'static str,
    },
}

impl Table {
    /// The FMI 2.0 view: the table's scalar variables followed by the kit's own.
    pub fn all_variables(&self) -> impl Iterator<Item = &Var> {
        self.fmi3_variables().filter(|v| v.is_scalar())
    }

    /// The FMI 3.0 view: every variable of the table (structural parameters and arrays
    /// included) followed by the kit's own.
    pub fn fmi3_variables(&self) -> impl Iterator<Item = &Var> {
        self.variables
            .iter()
            .chain(std::iter::once(&FAULT_INJECTION))
    }

    /// Check the table against the FMI 2.0 rules the kit relies on, and its FMI 3.0-only
    /// variables against theirs ([`Table::validate_shape`]).
    pub fn validate(&self) -> Result<(), TableError> {
        let mut seen: Vec<&Var> = Vec::new();
        for v in self.variables {
            if v.vr >= RESERVED_VR_START {
                return Err(TableError::ReservedVr {
                    name: v.name,
                    vr: v.vr,
                });
            }
        }
        for v in self.fmi3_variables() {
            for o in &seen {
                if o.name == v.name {
                    return Err(TableError::DuplicateName(v.name));
                }
                if o.vr == v.vr && o.vr_space_name() == v.vr_space_name() {
                    return Err(TableError::DuplicateVr {
                        name: v.name,
                        other: o.name,
                        space: v.vr_space_name(),
                        vr: v.vr,
                    });
                }
            }
            seen.push(v);
            self.validate_shape(v)?;
            self.validate_deps(v)?;
            self.validate_display_unit(v)?;
            if !v.is_scalar() {
                continue;
            }
            let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input)
                || v.initial == Some(Initial::Exact)
                || v.initial == Some(Initial::Approx);
            if needs_start && v.start == Start::None {
                return Err(TableError::Invalid {
                    name: v.name,
                    reason: "parameters, inputs and initial=exact variables need a start value",
                });
            }
            if v.initial == Some(Initial::Calculated) && v.start != Start::None {
                return Err(TableError::Invalid {
                    name: v.name,
                    reason: "initial=calculated variables must not have a start value",
                });
            }
            let start_ok = matches!(
                (v.ty, v.start),
                (_, Start::None)
                    | (VarType::Real, Start::Real(_))
                    | (VarType::Integer, Start::Integer(_))
                    | (VarType::Enumeration(_), Start::Integer(_))
                    | (VarType::Boolean, Start::Boolean(_))
                    | (VarType::String, Start::String(_))
            );
            if !start_ok {
                return Err(TableError::Invalid {
                    name: v.name,
                    reason: "start value does not match the variable's type",
                });
            }
            if let (VarType::Enumeration(e), Start::Integer(i)) = (v.ty, v.start) {
                if e.name_of(i).is_none() {
                    return Err(TableError::Invalid {
                        name: v.name,
                        reason: "enumeration start value is not an item",
                    });
                }
            }
            if let VarType::Enumeration(e) = v.ty {
                if !self
                    .enum_types
                    .iter()
                    .any(|t| std::ptr::eq(*t, e) || *t == e)
                {
                    return Err(TableError::UnlistedEnum {
                        name: v.name,
                        ty: e.name,
                    });
                }
            }
            if v.ty != VarType::Real && (v.unit.is_some() || v.min.is_some() || v.max.is_some()) {
                return Err(TableError::Invalid {
                    name: v.name,
                    reason: "unit, min and max are only supported on Real variables",
                });
            }
            if v.ty != VarType::Real && v.variability == Variability::Continuous {
                return Err(TableError::Invalid {
                    name: v.name,
                    reason: "only Real variables can be continuous",
                });
            }
            if let Start::Real(x) = v.start {
                if !x.is_finite() {
                    return Err(TableError::Invalid {
                        name: v.name,
                        reason: "start value must be finite",
                    });
                }
                if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                    return Err(TableError::Invalid {
                        name: v.name,
                        reason: "start value outside [min, max]",
                    });
                }
            }
        }
        Ok(())
    }

    /// The FMI 3.0-only kinds: an array is a unit-only fixed Real parameter whose length is a
    /// structural parameter of this table; a structural parameter is what
    /// [`Var::structural`] makes and is the length of some array.
    fn validate_shape(&self, v: &Var) -> Result<(), TableError> {
        let fixed_param =
            v.causality == Causality::Parameter && v.variability == Variability::Fixed;
        match v.shape {
            Shape::Scalar => Ok(()),
            Shape::Array(len) => {
                let bad = |reason| TableError::BadArray {
                    name: v.name,
                    reason,
                };
                if v.ty != VarType::Real {
                    return Err(bad("only Float64 (Real) arrays are supported"));
                }
                if !fixed_param || v.initial != Some(Initial::Exact) {
                    return Err(bad("an array must be a fixed parameter"));
                }
                if v.start != Start::None || v.min.is_some() || v.max.is_some() {
                    return Err(bad(
                        "an array has no start, min or max (its length starts at 0)",
                    ));
                }
                if !self.variables.iter().any(|x| x == len) {
                    return Err(TableError::LengthNotInTable {
                        name: v.name,
                        len: len.name,
                    });
                }
                if len.shape != Shape::Structural {
                    return Err(TableError::LengthNotStructural {
                        name: v.name,
                        len: len.name,
                    });
                }
                Ok(())
            }
            Shape::Structural => {
                let bad = |reason| TableError::BadStructural {
                    name: v.name,
                    reason,
                };
                if v.ty != VarType::Integer || !fixed_param || v.start != Start::Integer(0) {
                    return Err(bad(
                        "must be a fixed Integer parameter starting at 0 (Var::structural)",
                    ));
                }
                if v.unit.is_some() || v.min.is_some() || v.max.is_some() {
                    return Err(bad("has no unit, min or max"));
                }
                if !self
                    .variables
                    .iter()
                    .any(|a| matches!(a.shape, Shape::Array(l) if l == v))
                {
                    return Err(bad("no array of this table has it as its length"));
                }
                Ok(())
            }
        }
    }

    fn validate_display_unit(&self, v: &Var) -> Result<(), TableError> {
        if let (Some(d), Some(u)) = (v.display_unit, v.unit) {
            if !u.display.iter().any(|du| du.name == d) {
                return Err(TableError::UnknownDisplayUnit {
                    name: v.name,
                    display: d,
                    unit: u.name,
                });
            }
        }
        if v.display_unit.is_some() && v.unit.is_none() {
            return Err(TableError::Invalid {
                name: v.name,
                reason: "a display unit needs a unit",
            });
        }
        Ok(())
    }

    fn validate_deps(&self, v: &Var) -> Result<(), TableError> {
        let lists = [v.output_deps, v.initial_deps];
        if v.causality != Causality::Output && lists.iter().any(|l| !l.is_empty()) {
            return Err(TableError::Invalid {
                name: v.name,
                reason: "only outputs declare dependencies",
            });
        }
        for list in lists {
            for (i, d) in list.iter().enumerate() {
                let bad = |reason| TableError::BadDependency {
                    name: v.name,
                    on: d.on.name,
                    reason,
                };
                if !self.variables.iter().any(|x| x == d.on) {
                    return Err(bad("not a variable of this table"));
                }
                if d.on.causality != Causality::Input {
                    return Err(bad("only inputs may be listed"));
                }
                if list[..i].iter().any(|o| o.on.name == d.on.name) {
                    return Err(bad("listed twice"));
                }
                if d.kind == DepKind::Constant
                    && (v.ty != VarType::Real || d.on.ty != VarType::Real)
                {
                    return Err(bad("a constant factor needs Real variables"));
                }
            }
        }
        Ok(())
    }

    /// 1-based ScalarVariable index of `v` in the generated XML.
    pub fn index_of(&self, v: &Var) -> Option<usize> {
        self.all_variables()
            .position(|x| x.name == v.name)
            .map(|i| i + 1)
    }

    /// Find a scalar variable by name (the FMI 2.0 view).
    pub fn by_name(&self, name: &str) -> Option<&Var> {
        self.all_variables().find(|v| v.name == name)
    }

    /// Whether the table has FMI 3.0 arrays.
    pub fn has_arrays(&self) -> bool {
        self.variables.iter().any(|v| !v.is_scalar())
    }
}
