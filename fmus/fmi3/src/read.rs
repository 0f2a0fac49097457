//! The reader: quick-xml events into a small element tree (iterative, depth-limited;
//! `Annotations` subtrees are skipped whatever they contain), then the tree into the data
//! model with one typed error per unreadable attribute. Unknown attributes and elements are
//! ignored, as vendors add their own.

use crate::model::*;
use drape_fmi2::{
    BaseUnit, Category, DefaultExperiment, DependencyKind, DisplayUnit, Initial, NamingConvention,
    Unit, Variability,
};
use quick_xml::events::{BytesStart, Event};

/// Deeper than any model description nests (variables sit at depth 3).
const MAX_DEPTH: usize = 64;

struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
    line: usize,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    fn string(&self, key: &str) -> Option<String> {
        self.attr(key).map(str::to_owned)
    }
    fn required(&self, key: &'static str) -> Result<String, ReadError> {
        self.string(key).ok_or_else(|| ReadError::Missing {
            element: self.name.clone(),
            attribute: key,
            line: self.line,
        })
    }
    fn bad(&self, key: &str, value: &str, expected: &'static str) -> ReadError {
        ReadError::Attribute {
            element: self.name.clone(),
            attribute: key.into(),
            value: value.into(),
            expected,
            line: self.line,
        }
    }
    fn parsed<T: std::str::FromStr>(
        &self,
        key: &str,
        expected: &'static str,
    ) -> Result<Option<T>, ReadError> {
        match self.attr(key) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| self.bad(key, v, expected)),
        }
    }
    fn boolean(&self, key: &str) -> Result<Option<bool>, ReadError> {
        match self.attr(key).map(str::trim) {
            None => Ok(None),
            Some("true" | "1") => Ok(Some(true)),
            Some("false" | "0") => Ok(Some(false)),
            Some(v) => Err(self.bad(key, v, "expected true or false")),
        }
    }
    fn flag(&self, key: &str) -> Result<bool, ReadError> {
        Ok(self.boolean(key)?.unwrap_or(false))
    }
    fn real(&self, key: &str) -> Result<Option<f64>, ReadError> {
        self.parsed(key, "expected a number")
    }
    fn keyword<T>(
        &self,
        key: &str,
        parse: impl Fn(&str) -> Option<T>,
        expected: &'static str,
    ) -> Result<Option<T>, ReadError> {
        match self.attr(key) {
            None => Ok(None),
            Some(v) => parse(v).map(Some).ok_or_else(|| self.bad(key, v, expected)),
        }
    }
}

fn line_of(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

fn element(e: &BytesStart, line: usize) -> Result<Element, ReadError> {
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|e| ReadError::Xml(e.to_string()))?;
        let value = a
            .unescape_value()
            .map_err(|e| ReadError::Xml(e.to_string()))?;
        attrs.push((
            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
            value.into_owned(),
        ));
    }
    Ok(Element {
        name: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        attrs,
        children: Vec::new(),
        line,
    })
}

/// The root element and everything under it except `Annotations`.
fn tree(text: &str) -> Result<Element, ReadError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut skipping = 0usize;
    loop {
        let pos = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| ReadError::Xml(format!("line {}: {e}", line_of(text, pos))))?;
        match event {
            Event::Start(e) if skipping > 0 || e.name().as_ref() == b"Annotations" => {
                skipping += 1;
            }
            Event::End(_) if skipping > 0 => skipping -= 1,
            Event::Empty(_) if skipping > 0 => {}
            Event::Start(e) => {
                if stack.len() >= MAX_DEPTH {
                    return Err(ReadError::TooDeep(MAX_DEPTH));
                }
                stack.push(element(&e, line_of(text, pos))?);
            }
            Event::Empty(e) => {
                let el = element(&e, line_of(text, pos))?;
                match stack.last_mut() {
                    Some(parent) if el.name != "Annotations" => parent.children.push(el),
                    Some(_) => {}
                    None => return Ok(el),
                }
            }
            Event::End(_) => {
                let done = stack
                    .pop()
                    .ok_or_else(|| ReadError::Xml("unbalanced end tag".into()))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => return Ok(done),
                }
            }
            Event::Eof => return Err(ReadError::Xml("unexpected end of the document".into())),
            _ => {}
        }
    }
}

/// Reads an FMI 3.0 model description.
pub fn read(text: &str) -> Result<ModelDescription, ReadError> {
    let root = tree(text)?;
    if root.name != "fmiModelDescription" {
        return Err(ReadError::Xml(format!(
            "the root element is <{}>, not <fmiModelDescription>",
            root.name
        )));
    }
    let version = root.string("fmiVersion").unwrap_or_default();
    if !version.starts_with("3.") {
        return Err(ReadError::Version(version));
    }
    Ok(ModelDescription {
        fmi_version: version,
        model_name: root.string("modelName").unwrap_or_default(),
        instantiation_token: root.string("instantiationToken").unwrap_or_default(),
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        copyright: root.string("copyright"),
        license: root.string("license"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.keyword(
            "variableNamingConvention",
            NamingConvention::parse,
            "expected flat or structured",
        )?,
        model_exchange: root.child("ModelExchange").map(interface).transpose()?,
        co_simulation: root.child("CoSimulation").map(co_simulation).transpose()?,
        scheduled_execution: root
            .child("ScheduledExecution")
            .map(interface)
            .transpose()?,
        unit_definitions: root
            .child("UnitDefinitions")
            .map_or(Ok(Vec::new()), units)?,
        type_definitions: root
            .child("TypeDefinitions")
            .map_or(Ok(Vec::new()), types)?,
        log_categories: root.child("LogCategories").map_or(Vec::new(), categories),
        default_experiment: root
            .child("DefaultExperiment")
            .map(experiment)
            .transpose()?,
        model_variables: root
            .child("ModelVariables")
            .map_or(Ok(Vec::new()), variables)?,
        model_structure: root
            .child("ModelStructure")
            .map_or(Ok(ModelStructure::default()), structure)?,
    })
}

fn interface(e: &Element) -> Result<Interface, ReadError> {
    Ok(Interface {
        model_identifier: e.required("modelIdentifier")?,
    })
}

fn co_simulation(e: &Element) -> Result<CoSimulation, ReadError> {
    Ok(CoSimulation {
        model_identifier: e.required("modelIdentifier")?,
        needs_execution_tool: e.flag("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: e.flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: e.flag("canGetAndSetFMUState")?,
        can_serialize_fmu_state: e.flag("canSerializeFMUState")?,
        provides_directional_derivatives: e.flag("providesDirectionalDerivatives")?,
        provides_adjoint_derivatives: e.flag("providesAdjointDerivatives")?,
        provides_per_element_dependencies: e.flag("providesPerElementDependencies")?,
        can_handle_variable_communication_step_size: e
            .flag("canHandleVariableCommunicationStepSize")?,
        fixed_internal_step_size: e.real("fixedInternalStepSize")?,
        max_output_derivative_order: e
            .parsed("maxOutputDerivativeOrder", "expected an unsigned integer")?
            .unwrap_or(0),
        recommended_intermediate_input_smoothness: e
            .parsed(
                "recommendedIntermediateInputSmoothness",
                "expected an integer",
            )?
            .unwrap_or(0),
        provides_intermediate_update: e.flag("providesIntermediateUpdate")?,
        might_return_early_from_do_step: e.flag("mightReturnEarlyFromDoStep")?,
        can_return_early_after_intermediate_update: e
            .flag("canReturnEarlyAfterIntermediateUpdate")?,
        has_event_mode: e.flag("hasEventMode")?,
        provides_evaluate_discrete_states: e.flag("providesEvaluateDiscreteStates")?,
    })
}

fn units(e: &Element) -> Result<Vec<Unit>, ReadError> {
    e.children_named("Unit").map(unit).collect()
}

fn unit(e: &Element) -> Result<Unit, ReadError> {
    let base_unit = match e.child("BaseUnit") {
        None => None,
        Some(b) => {
            let exp = |k: &str| -> Result<i32, ReadError> {
                Ok(b.parsed(k, "expected an integer")?.unwrap_or(0))
            };
            Some(BaseUnit {
                kg: exp("kg")?,
                m: exp("m")?,
                s: exp("s")?,
                a: exp("A")?,
                k: exp("K")?,
                mol: exp("mol")?,
                cd: exp("cd")?,
                rad: exp("rad")?,
                factor: b.real("factor")?.unwrap_or(1.0),
                offset: b.real("offset")?.unwrap_or(0.0),
            })
        }
    };
    let display_units = e
        .children_named("DisplayUnit")
        .map(|d| {
            Ok(DisplayUnit {
                name: d.required("name")?,
                factor: d.real("factor")?.unwrap_or(1.0),
                offset: d.real("offset")?.unwrap_or(0.0),
            })
        })
        .collect::<Result<_, ReadError>>()?;
    Ok(Unit {
        name: e.required("name")?,
        base_unit,
        display_units,
    })
}

fn types(e: &Element) -> Result<Vec<TypeDefinition>, ReadError> {
    let mut out = Vec::new();
    for t in &e.children {
        let Some(ty) = t.name.strip_suffix("Type").and_then(VariableType::parse) else {
            continue;
        };
        let items = t
            .children_named("Item")
            .map(|i| {
                Ok(Item {
                    name: i.required("name")?,
                    value: i.parsed("value", "expected an Int64")?.ok_or_else(|| {
                        ReadError::Missing {
                            element: "Item".into(),
                            attribute: "value",
                            line: i.line,
                        }
                    })?,
                    description: i.string("description"),
                })
            })
            .collect::<Result<_, ReadError>>()?;
        out.push(TypeDefinition {
            name: t.required("name")?,
            ty,
            description: t.string("description"),
            quantity: t.string("quantity"),
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            relative_quantity: t.boolean("relativeQuantity")?,
            min: t.string("min"),
            max: t.string("max"),
            nominal: t.string("nominal"),
            unbounded: t.boolean("unbounded")?,
            items,
        });
    }
    Ok(out)
}

fn categories(e: &Element) -> Vec<Category> {
    e.children_named("Category")
        .map(|c| Category {
            name: c.string("name").unwrap_or_default(),
            description: c.string("description"),
        })
        .collect()
}

fn experiment(e: &Element) -> Result<DefaultExperiment, ReadError> {
    Ok(DefaultExperiment {
        start_time: e.real("startTime")?,
        stop_time: e.real("stopTime")?,
        tolerance: e.real("tolerance")?,
        step_size: e.real("stepSize")?,
    })
}

fn variables(e: &Element) -> Result<Vec<Variable>, ReadError> {
    let mut out = Vec::new();
    for v in &e.children {
        if let Some(ty) = VariableType::parse(&v.name) {
            out.push(variable(v, ty)?);
        }
    }
    Ok(out)
}

/// The start values: the attribute (whitespace-separated for arrays), or for String and
/// Binary one `<Start value>` child per element.
fn start(v: &Element, ty: VariableType) -> Option<Vec<String>> {
    if matches!(ty, VariableType::String | VariableType::Binary) {
        let s: Vec<String> = v
            .children_named("Start")
            .map(|s| s.string("value").unwrap_or_default())
            .collect();
        return (!s.is_empty()).then_some(s);
    }
    v.attr("start")
        .map(|s| s.split_whitespace().map(str::to_owned).collect())
}

fn variable(v: &Element, ty: VariableType) -> Result<Variable, ReadError> {
    let dimensions = v
        .children_named("Dimension")
        .map(|d| {
            Ok(Dimension {
                start: d.parsed("start", "expected a UInt64")?,
                value_reference: d.parsed("valueReference", "expected a value reference")?,
                line: d.line,
            })
        })
        .collect::<Result<_, ReadError>>()?;
    let aliases = v
        .children_named("Alias")
        .map(|a| {
            Ok(Alias {
                name: a.required("name")?,
                description: a.string("description"),
                display_unit: a.string("displayUnit"),
            })
        })
        .collect::<Result<_, ReadError>>()?;
    let vr = v.required("valueReference")?;
    Ok(Variable {
        name: v.required("name")?,
        ty,
        value_reference: vr
            .trim()
            .parse()
            .map_err(|_| v.bad("valueReference", &vr, "expected a UInt32"))?,
        description: v.string("description"),
        causality: v
            .keyword("causality", Causality3::parse, "not an FMI 3.0 causality")?
            .unwrap_or(Causality3::Local),
        variability: v.keyword("variability", Variability::parse, "not a variability")?,
        initial: v.keyword(
            "initial",
            Initial::parse,
            "expected exact, approx or calculated",
        )?,
        can_handle_multiple_set_per_time_instant: v
            .boolean("canHandleMultipleSetPerTimeInstant")?,
        intermediate_update: v.boolean("intermediateUpdate")?,
        previous: v.parsed("previous", "expected a value reference")?,
        declared_type: v.string("declaredType"),
        quantity: v.string("quantity"),
        unit: v.string("unit"),
        display_unit: v.string("displayUnit"),
        relative_quantity: v.boolean("relativeQuantity")?,
        min: v.string("min"),
        max: v.string("max"),
        nominal: v.string("nominal"),
        unbounded: v.boolean("unbounded")?,
        start: start(v, ty),
        derivative: v.parsed("derivative", "expected a value reference")?,
        reinit: v.boolean("reinit")?,
        dimensions,
        aliases,
        line: v.line,
    })
}

fn structure(e: &Element) -> Result<ModelStructure, ReadError> {
    let list = |name: &str| -> Result<Vec<Unknown>, ReadError> {
        e.children_named(name).map(unknown).collect()
    };
    Ok(ModelStructure {
        outputs: list("Output")?,
        continuous_state_derivatives: list("ContinuousStateDerivative")?,
        clocked_states: list("ClockedState")?,
        initial_unknowns: list("InitialUnknown")?,
        event_indicators: list("EventIndicator")?,
    })
}

fn unknown(u: &Element) -> Result<Unknown, ReadError> {
    let vr = u.required("valueReference")?;
    let dependencies = match u.attr("dependencies") {
        None => None,
        Some(d) => Some(
            d.split_whitespace()
                .map(|x| x.parse())
                .collect::<Result<Vec<u32>, _>>()
                .map_err(|_| u.bad("dependencies", d, "expected value references"))?,
        ),
    };
    let dependencies_kind = match u.attr("dependenciesKind") {
        None => None,
        Some(d) => Some(
            d.split_whitespace()
                .map(DependencyKind::parse)
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| u.bad("dependenciesKind", d, "expected dependency kinds"))?,
        ),
    };
    Ok(Unknown {
        value_reference: vr
            .trim()
            .parse()
            .map_err(|_| u.bad("valueReference", &vr, "expected a UInt32"))?,
        dependencies,
        dependencies_kind,
        line: u.line,
    })
}
