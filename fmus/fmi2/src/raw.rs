//! The XML as serde sees it (every attribute a string), and its conversion to the data model
//! with one typed error per unreadable attribute. Unknown elements (VendorAnnotations,
//! Annotations, SourceFiles, ...) are skipped by serde whatever they contain.

use crate::model::*;
use serde::Deserialize;

type S = Option<String>;

#[derive(Deserialize)]
struct RawRoot {
    #[serde(rename = "@fmiVersion")]
    fmi_version: S,
    #[serde(rename = "@modelName")]
    model_name: S,
    #[serde(rename = "@guid")]
    guid: S,
    #[serde(rename = "@description")]
    description: S,
    #[serde(rename = "@author")]
    author: S,
    #[serde(rename = "@version")]
    version: S,
    #[serde(rename = "@copyright")]
    copyright: S,
    #[serde(rename = "@license")]
    license: S,
    #[serde(rename = "@generationTool")]
    generation_tool: S,
    #[serde(rename = "@generationDateAndTime")]
    generation_date_and_time: S,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: S,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: S,
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<RawInterface>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<RawInterface>,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: Option<RawUnits>,
    #[serde(rename = "TypeDefinitions")]
    type_definitions: Option<RawTypes>,
    #[serde(rename = "LogCategories")]
    log_categories: Option<RawCategories>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<RawExperiment>,
    #[serde(rename = "ModelVariables")]
    model_variables: Option<RawVariables>,
    #[serde(rename = "ModelStructure")]
    model_structure: Option<RawStructure>,
}

#[derive(Deserialize)]
struct RawInterface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: S,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: S,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: S,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: S,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: S,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: S,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: S,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: S,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: S,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: S,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: S,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: S,
}

#[derive(Deserialize)]
struct RawUnits {
    #[serde(rename = "Unit", default)]
    units: Vec<RawUnit>,
}

#[derive(Deserialize)]
struct RawUnit {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "BaseUnit")]
    base_unit: Option<RawBaseUnit>,
    #[serde(rename = "DisplayUnit", default)]
    display_units: Vec<RawDisplayUnit>,
}

#[derive(Deserialize)]
struct RawBaseUnit {
    #[serde(rename = "@kg")]
    kg: S,
    #[serde(rename = "@m")]
    m: S,
    #[serde(rename = "@s")]
    s: S,
    #[serde(rename = "@A")]
    a: S,
    #[serde(rename = "@K")]
    k: S,
    #[serde(rename = "@mol")]
    mol: S,
    #[serde(rename = "@cd")]
    cd: S,
    #[serde(rename = "@rad")]
    rad: S,
    #[serde(rename = "@factor")]
    factor: S,
    #[serde(rename = "@offset")]
    offset: S,
}

#[derive(Deserialize)]
struct RawDisplayUnit {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "@factor")]
    factor: S,
    #[serde(rename = "@offset")]
    offset: S,
}

#[derive(Deserialize)]
struct RawTypes {
    #[serde(rename = "SimpleType", default)]
    types: Vec<RawSimpleType>,
}

#[derive(Deserialize)]
struct RawSimpleType {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "@description")]
    description: S,
    #[serde(rename = "Real")]
    real: Option<RawAttrs>,
    #[serde(rename = "Integer")]
    integer: Option<RawAttrs>,
    #[serde(rename = "Boolean")]
    boolean: Option<RawAttrs>,
    #[serde(rename = "String")]
    string: Option<RawAttrs>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<RawAttrs>,
}

#[derive(Deserialize)]
struct RawAttrs {
    #[serde(rename = "@declaredType")]
    declared_type: S,
    #[serde(rename = "@quantity")]
    quantity: S,
    #[serde(rename = "@unit")]
    unit: S,
    #[serde(rename = "@displayUnit")]
    display_unit: S,
    #[serde(rename = "@relativeQuantity")]
    relative_quantity: S,
    #[serde(rename = "@min")]
    min: S,
    #[serde(rename = "@max")]
    max: S,
    #[serde(rename = "@nominal")]
    nominal: S,
    #[serde(rename = "@unbounded")]
    unbounded: S,
    #[serde(rename = "@start")]
    start: S,
    #[serde(rename = "@derivative")]
    derivative: S,
    #[serde(rename = "@reinit")]
    reinit: S,
    #[serde(rename = "Item", default)]
    items: Vec<RawItem>,
}

#[derive(Deserialize)]
struct RawItem {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "@value")]
    value: S,
    #[serde(rename = "@description")]
    description: S,
}

#[derive(Deserialize)]
struct RawCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<RawCategory>,
}

#[derive(Deserialize)]
struct RawCategory {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "@description")]
    description: S,
}

#[derive(Deserialize)]
struct RawExperiment {
    #[serde(rename = "@startTime")]
    start_time: S,
    #[serde(rename = "@stopTime")]
    stop_time: S,
    #[serde(rename = "@tolerance")]
    tolerance: S,
    #[serde(rename = "@stepSize")]
    step_size: S,
}

#[derive(Deserialize)]
struct RawVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<RawVariable>,
}

#[derive(Deserialize)]
struct RawVariable {
    #[serde(rename = "@name")]
    name: S,
    #[serde(rename = "@valueReference")]
    value_reference: S,
    #[serde(rename = "@description")]
    description: S,
    #[serde(rename = "@causality")]
    causality: S,
    #[serde(rename = "@variability")]
    variability: S,
    #[serde(rename = "@initial")]
    initial: S,
    #[serde(rename = "@canHandleMultipleSetPerTimeInstant")]
    can_handle_multiple_set_per_time_instant: S,
    #[serde(rename = "Real")]
    real: Option<RawAttrs>,
    #[serde(rename = "Integer")]
    integer: Option<RawAttrs>,
    #[serde(rename = "Boolean")]
    boolean: Option<RawAttrs>,
    #[serde(rename = "String")]
    string: Option<RawAttrs>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<RawAttrs>,
}

#[derive(Deserialize)]
struct RawStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<RawUnknowns>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<RawUnknowns>,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Option<RawUnknowns>,
}

#[derive(Deserialize)]
struct RawUnknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<RawUnknown>,
}

#[derive(Deserialize)]
struct RawUnknown {
    #[serde(rename = "@index")]
    index: S,
    #[serde(rename = "@dependencies")]
    dependencies: S,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: S,
}

/// Attribute parsing with errors that name the element and the attribute.
struct At<'a>(&'a str);

impl At<'_> {
    fn err(&self, attribute: &'static str, value: &str, expected: &'static str) -> ReadError {
        ReadError::Attribute {
            element: self.0.to_owned(),
            attribute,
            value: value.to_owned(),
            expected,
        }
    }

    /// xs:boolean.
    fn boolean(&self, attribute: &'static str, v: &S) -> Result<Option<bool>, ReadError> {
        match v.as_deref().map(str::trim) {
            None => Ok(None),
            Some("true" | "1") => Ok(Some(true)),
            Some("false" | "0") => Ok(Some(false)),
            Some(t) => Err(self.err(attribute, t, "expected true, false, 1 or 0")),
        }
    }

    fn flag(&self, attribute: &'static str, v: &S) -> Result<bool, ReadError> {
        Ok(self.boolean(attribute, v)?.unwrap_or(false))
    }

    /// xs:double (also INF, -INF, NaN).
    fn real(&self, attribute: &'static str, v: &S) -> Result<Option<f64>, ReadError> {
        match v.as_deref().map(str::trim) {
            None => Ok(None),
            Some(t) => {
                let parsed = match t {
                    "INF" | "+INF" => Some(f64::INFINITY),
                    "-INF" => Some(f64::NEG_INFINITY),
                    "NaN" => Some(f64::NAN),
                    _ if t
                        .bytes()
                        .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
                        && !t.is_empty() =>
                    {
                        t.parse().ok()
                    }
                    _ => None,
                };
                parsed
                    .map(Some)
                    .ok_or_else(|| self.err(attribute, t, "expected a number (xs:double)"))
            }
        }
    }

    fn int<T: std::str::FromStr>(
        &self,
        attribute: &'static str,
        v: &S,
        expected: &'static str,
    ) -> Result<Option<T>, ReadError> {
        match v.as_deref().map(str::trim) {
            None => Ok(None),
            Some(t) => t
                .strip_prefix('+')
                .unwrap_or(t)
                .parse()
                .map(Some)
                .map_err(|_| self.err(attribute, t, expected)),
        }
    }

    fn required(&self, attribute: &'static str, v: &S) -> Result<String, ReadError> {
        v.clone()
            .ok_or_else(|| self.err(attribute, "", "the attribute is required"))
    }
}

/// 1-based line of every `<ScalarVariable>` start tag directly in `<ModelVariables>`, in
/// order, and the root's child elements in order with their lines.
fn element_lines(text: &str) -> (Vec<usize>, Vec<(String, usize)>) {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut lines = Vec::new();
    let mut children = Vec::new();
    let (mut counted, mut line) = (0usize, 1usize);
    let mut stack: Vec<Vec<u8>> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader.read_event();
        let (name, is_start) = match &event {
            Ok(Event::Start(e)) => (e.name().as_ref().to_vec(), true),
            Ok(Event::Empty(e)) => (e.name().as_ref().to_vec(), false),
            Ok(Event::End(_)) => {
                stack.pop();
                continue;
            }
            Ok(Event::Eof) | Err(_) => return (lines, children),
            Ok(_) => continue,
        };
        let variable = name == b"ScalarVariable"
            && stack.len() == 2
            && stack[1].as_slice() == b"ModelVariables";
        if variable || stack.len() == 1 {
            // The tag starts at the first '<' after `before` (whitespace may precede it).
            let start = text
                .get(before..)
                .and_then(|t| t.find('<'))
                .map_or(before, |i| before + i)
                .min(text.len());
            line += text.as_bytes()[counted.min(start)..start]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            counted = start;
            if variable {
                lines.push(line);
            } else {
                children.push((String::from_utf8_lossy(&name).into_owned(), line));
            }
        }
        if is_start {
            stack.push(name);
        }
    }
}

fn attributes(
    at: &At<'_>,
    base: BaseType,
    r: &RawAttrs,
) -> Result<(TypeAttributes, Vec<Item>), ReadError> {
    let is = |types: &[BaseType]| types.contains(&base);
    use BaseType::*;
    let numeric = is(&[Real, Integer, Enumeration]);
    let bound = |name: &'static str, v: &S| -> Result<Option<f64>, ReadError> {
        if base == Real {
            at.real(name, v)
        } else if numeric {
            Ok(at
                .int::<i32>(name, v, "expected a 32-bit integer")?
                .map(f64::from))
        } else {
            Ok(None)
        }
    };
    let attrs = TypeAttributes {
        base,
        declared_type: r.declared_type.clone(),
        quantity: if numeric { r.quantity.clone() } else { None },
        unit: if base == Real { r.unit.clone() } else { None },
        display_unit: if base == Real {
            r.display_unit.clone()
        } else {
            None
        },
        relative_quantity: if base == Real {
            at.boolean("relativeQuantity", &r.relative_quantity)?
        } else {
            None
        },
        min: bound("min", &r.min)?,
        max: bound("max", &r.max)?,
        nominal: if base == Real {
            at.real("nominal", &r.nominal)?
        } else {
            None
        },
        unbounded: if base == Real {
            at.boolean("unbounded", &r.unbounded)?
        } else {
            None
        },
        start: r.start.clone(),
        derivative: if base == Real {
            at.int("derivative", &r.derivative, "expected a variable index")?
        } else {
            None
        },
        reinit: if base == Real {
            at.boolean("reinit", &r.reinit)?
        } else {
            None
        },
    };
    let items = r
        .items
        .iter()
        .map(|i| {
            let at = At("Item");
            Ok(Item {
                name: at.required("name", &i.name)?,
                value: at
                    .int("value", &i.value, "expected a 32-bit integer")?
                    .ok_or_else(|| at.err("value", "", "the attribute is required"))?,
                description: i.description.clone(),
            })
        })
        .collect::<Result<Vec<_>, ReadError>>()?;
    Ok((attrs, items))
}

/// The one type element of a variable or a simple type.
fn one_type<'a>(
    real: &'a Option<RawAttrs>,
    integer: &'a Option<RawAttrs>,
    boolean: &'a Option<RawAttrs>,
    string: &'a Option<RawAttrs>,
    enumeration: &'a Option<RawAttrs>,
) -> Result<(BaseType, &'a RawAttrs), String> {
    let all = [
        (BaseType::Real, real),
        (BaseType::Integer, integer),
        (BaseType::Boolean, boolean),
        (BaseType::String, string),
        (BaseType::Enumeration, enumeration),
    ];
    let mut present = all.iter().filter_map(|(b, r)| r.as_ref().map(|r| (*b, r)));
    match (present.next(), present.next()) {
        (Some(one), None) => Ok(one),
        (None, _) => Err("has no Real, Integer, Boolean, String or Enumeration element".into()),
        (Some(_), Some(_)) => Err("has more than one type element".into()),
    }
}

fn unknowns(list: Option<&RawUnknowns>) -> Result<Vec<Unknown>, ReadError> {
    let at = At("Unknown");
    let mut out = Vec::new();
    for u in list.map_or(&[][..], |l| l.unknowns.as_slice()) {
        let index = at
            .int("index", &u.index, "expected a variable index")?
            .ok_or_else(|| at.err("index", "", "the attribute is required"))?;
        let dependencies = match &u.dependencies {
            None => None,
            Some(d) => Some(
                d.split_whitespace()
                    .map(|t| {
                        t.parse()
                            .map_err(|_| at.err("dependencies", d, "expected variable indices"))
                    })
                    .collect::<Result<Vec<u32>, _>>()?,
            ),
        };
        let dependencies_kind = match &u.dependencies_kind {
            None => None,
            Some(d) => Some(
                d.split_whitespace()
                    .map(|t| {
                        DependencyKind::parse(t).ok_or_else(|| {
                            at.err(
                                "dependenciesKind",
                                d,
                                "expected dependent, constant, fixed, tunable or discrete",
                            )
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        out.push(Unknown {
            index,
            dependencies,
            dependencies_kind,
        });
    }
    Ok(out)
}

pub(crate) fn read(text: &str) -> Result<ModelDescription, ReadError> {
    let root: RawRoot = quick_xml::de::from_str(text).map_err(|e| ReadError::Xml(e.to_string()))?;
    let at = At("fmiModelDescription");
    let fmi_version = at.required("fmiVersion", &root.fmi_version)?;
    if fmi_version.trim() != "2.0" {
        return Err(ReadError::Version(fmi_version));
    }
    let interface = |r: &RawInterface, name: &'static str| -> Result<_, ReadError> {
        let at = At(name);
        Ok((at.required("modelIdentifier", &r.model_identifier)?, at))
    };
    let co_simulation = match &root.co_simulation {
        None => None,
        Some(r) => {
            let (model_identifier, at) = interface(r, "CoSimulation")?;
            Some(CoSimulation {
                model_identifier,
                needs_execution_tool: at.flag("needsExecutionTool", &r.needs_execution_tool)?,
                can_handle_variable_communication_step_size: at.flag(
                    "canHandleVariableCommunicationStepSize",
                    &r.can_handle_variable_communication_step_size,
                )?,
                can_interpolate_inputs: at
                    .flag("canInterpolateInputs", &r.can_interpolate_inputs)?,
                max_output_derivative_order: at
                    .int(
                        "maxOutputDerivativeOrder",
                        &r.max_output_derivative_order,
                        "expected a non-negative integer",
                    )?
                    .unwrap_or(0),
                can_run_asynchronuously: at
                    .flag("canRunAsynchronuously", &r.can_run_asynchronuously)?,
                can_be_instantiated_only_once_per_process: at.flag(
                    "canBeInstantiatedOnlyOncePerProcess",
                    &r.can_be_instantiated_only_once_per_process,
                )?,
                can_not_use_memory_management_functions: at.flag(
                    "canNotUseMemoryManagementFunctions",
                    &r.can_not_use_memory_management_functions,
                )?,
                can_get_and_set_fmu_state: at
                    .flag("canGetAndSetFMUstate", &r.can_get_and_set_fmu_state)?,
                can_serialize_fmu_state: at
                    .flag("canSerializeFMUstate", &r.can_serialize_fmu_state)?,
                provides_directional_derivative: at.flag(
                    "providesDirectionalDerivative",
                    &r.provides_directional_derivative,
                )?,
            })
        }
    };
    let model_exchange = match &root.model_exchange {
        None => None,
        Some(r) => {
            let (model_identifier, at) = interface(r, "ModelExchange")?;
            Some(ModelExchange {
                model_identifier,
                needs_execution_tool: at.flag("needsExecutionTool", &r.needs_execution_tool)?,
                completed_integrator_step_not_needed: at.flag(
                    "completedIntegratorStepNotNeeded",
                    &r.completed_integrator_step_not_needed,
                )?,
                can_be_instantiated_only_once_per_process: at.flag(
                    "canBeInstantiatedOnlyOncePerProcess",
                    &r.can_be_instantiated_only_once_per_process,
                )?,
                can_not_use_memory_management_functions: at.flag(
                    "canNotUseMemoryManagementFunctions",
                    &r.can_not_use_memory_management_functions,
                )?,
                can_get_and_set_fmu_state: at
                    .flag("canGetAndSetFMUstate", &r.can_get_and_set_fmu_state)?,
                can_serialize_fmu_state: at
                    .flag("canSerializeFMUstate", &r.can_serialize_fmu_state)?,
                provides_directional_derivative: at.flag(
                    "providesDirectionalDerivative",
                    &r.provides_directional_derivative,
                )?,
            })
        }
    };

    let mut unit_definitions = Vec::new();
    for u in root.unit_definitions.iter().flat_map(|u| &u.units) {
        let at = At("Unit");
        let base_unit = match &u.base_unit {
            None => None,
            Some(b) => {
                let at = At("BaseUnit");
                let e = |name: &'static str, v: &S| -> Result<i32, ReadError> {
                    Ok(at
                        .int(name, v, "expected an integer exponent")?
                        .unwrap_or(0))
                };
                Some(BaseUnit {
                    kg: e("kg", &b.kg)?,
                    m: e("m", &b.m)?,
                    s: e("s", &b.s)?,
                    a: e("A", &b.a)?,
                    k: e("K", &b.k)?,
                    mol: e("mol", &b.mol)?,
                    cd: e("cd", &b.cd)?,
                    rad: e("rad", &b.rad)?,
                    factor: at.real("factor", &b.factor)?.unwrap_or(1.0),
                    offset: at.real("offset", &b.offset)?.unwrap_or(0.0),
                })
            }
        };
        let mut display_units = Vec::new();
        for d in &u.display_units {
            let at = At("DisplayUnit");
            display_units.push(DisplayUnit {
                name: at.required("name", &d.name)?,
                factor: at.real("factor", &d.factor)?.unwrap_or(1.0),
                offset: at.real("offset", &d.offset)?.unwrap_or(0.0),
            });
        }
        unit_definitions.push(Unit {
            name: at.required("name", &u.name)?,
            base_unit,
            display_units,
        });
    }

    let mut type_definitions = Vec::new();
    for t in root.type_definitions.iter().flat_map(|t| &t.types) {
        let name = At("SimpleType").required("name", &t.name)?;
        let (base, r) = one_type(&t.real, &t.integer, &t.boolean, &t.string, &t.enumeration)
            .map_err(|detail| ReadError::SimpleType {
                name: name.clone(),
                detail,
            })?;
        let (attributes, items) = attributes(&At(base.name()), base, r)?;
        type_definitions.push(SimpleType {
            name,
            description: t.description.clone(),
            attributes,
            items,
        });
    }

    let log_categories = root
        .log_categories
        .iter()
        .flat_map(|c| &c.categories)
        .map(|c| {
            Ok(Category {
                name: At("Category").required("name", &c.name)?,
                description: c.description.clone(),
            })
        })
        .collect::<Result<Vec<_>, ReadError>>()?;

    let default_experiment = match &root.default_experiment {
        None => None,
        Some(d) => {
            let at = At("DefaultExperiment");
            Some(DefaultExperiment {
                start_time: at.real("startTime", &d.start_time)?,
                stop_time: at.real("stopTime", &d.stop_time)?,
                tolerance: at.real("tolerance", &d.tolerance)?,
                step_size: at.real("stepSize", &d.step_size)?,
            })
        }
    };

    let (lines, child_elements) = element_lines(text);
    let mut model_variables = Vec::new();
    for (i, v) in root
        .model_variables
        .iter()
        .flat_map(|m| &m.variables)
        .enumerate()
    {
        let at = At("ScalarVariable");
        let name = at.required("name", &v.name)?;
        let verr = |detail: String| ReadError::Variable {
            name: name.clone(),
            detail,
        };
        let value_reference = at
            .int(
                "valueReference",
                &v.value_reference,
                "expected an unsigned 32-bit integer",
            )?
            .ok_or_else(|| verr("the valueReference attribute is required".into()))?;
        let causality = match v.causality.as_deref() {
            None => Causality::Local,
            Some(t) => Causality::parse(t).ok_or_else(|| {
                at.err(
                    "causality",
                    t,
                    "expected parameter, calculatedParameter, input, output, local or independent",
                )
            })?,
        };
        let variability = match v.variability.as_deref() {
            None => Variability::Continuous,
            Some(t) => Variability::parse(t).ok_or_else(|| {
                at.err(
                    "variability",
                    t,
                    "expected constant, fixed, tunable, discrete or continuous",
                )
            })?,
        };
        let initial = match v.initial.as_deref() {
            None => None,
            Some(t) => Some(
                Initial::parse(t)
                    .ok_or_else(|| at.err("initial", t, "expected exact, approx or calculated"))?,
            ),
        };
        let (base, r) =
            one_type(&v.real, &v.integer, &v.boolean, &v.string, &v.enumeration).map_err(verr)?;
        let (attributes, _) = attributes(&At(base.name()), base, r)?;
        model_variables.push(ScalarVariable {
            name: name.clone(),
            value_reference,
            description: v.description.clone(),
            causality,
            variability,
            initial,
            can_handle_multiple_set_per_time_instant: at.boolean(
                "canHandleMultipleSetPerTimeInstant",
                &v.can_handle_multiple_set_per_time_instant,
            )?,
            attributes,
            line: lines.get(i).copied().unwrap_or(0),
        });
    }

    let st = root.model_structure.as_ref();
    let model_structure = ModelStructure {
        outputs: unknowns(st.and_then(|s| s.outputs.as_ref()))?,
        derivatives: unknowns(st.and_then(|s| s.derivatives.as_ref()))?,
        initial_unknowns: unknowns(st.and_then(|s| s.initial_unknowns.as_ref()))?,
    };

    Ok(ModelDescription {
        fmi_version,
        model_name: at.required("modelName", &root.model_name)?,
        guid: at.required("guid", &root.guid)?,
        description: root.description,
        author: root.author,
        version: root.version,
        copyright: root.copyright,
        license: root.license,
        generation_tool: root.generation_tool,
        generation_date_and_time: root.generation_date_and_time,
        variable_naming_convention: match root.variable_naming_convention.as_deref() {
            None => NamingConvention::Flat,
            Some(t) => NamingConvention::parse(t).ok_or_else(|| {
                at.err("variableNamingConvention", t, "expected flat or structured")
            })?,
        },
        number_of_event_indicators: at.int(
            "numberOfEventIndicators",
            &root.number_of_event_indicators,
            "expected a non-negative integer",
        )?,
        model_exchange,
        co_simulation,
        unit_definitions,
        type_definitions,
        log_categories,
        default_experiment,
        model_variables,
        model_structure,
        child_elements,
    })
}
