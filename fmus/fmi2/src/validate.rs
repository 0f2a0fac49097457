//! The rules of FMI 2.0 a reader can check, with the section of the standard each comes
//! from. They are the checks of FMPy's `validate_model_description` (unique names, legal
//! causality/variability/initial, required and forbidden start values, defined units and
//! display units, structured names) plus the ModelStructure checks fmi-rs made (indices,
//! dependencies, derivatives, the set of InitialUnknowns) and declaredType and bounds checks.

use crate::model::*;
use crate::names::check_structured_name;
use std::collections::{BTreeSet, HashMap};

/// One rule of FMI 2.0 that a model description breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    #[error("variable {index} has an empty name (FMI 2.0 §2.2.7)")]
    EmptyName { index: usize },
    #[error("variable name {name:?} (line {line}) is not unique (FMI 2.0 §2.2.7)")]
    DuplicateName { name: String, line: usize },
    #[error("variable name {name:?} (line {line}) does not follow the structured naming convention: {detail} (FMI 2.0 §2.2.9)")]
    StructuredName {
        name: String,
        line: usize,
        detail: String,
    },
    #[error("variable {name:?} (line {line}) is {base} and cannot be continuous; only Real variables can (FMI 2.0 §2.2.7)")]
    ContinuousNotReal {
        name: String,
        line: usize,
        base: BaseType,
    },
    #[error("variable {name:?} (line {line}): causality={causality}, variability={variability}, initial={} is not an allowed combination (FMI 2.0 §2.2.7)", initial.map_or("(none)", Initial::name))]
    IllegalCombination {
        name: String,
        line: usize,
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
    },
    #[error("variable {name:?} (line {line}) has no start value, which initial=exact/approx and inputs require (FMI 2.0 §2.2.7)")]
    MissingStart { name: String, line: usize },
    #[error(
        "variable {name:?} (line {line}) is {why} but provides a start value (FMI 2.0 §2.2.7)"
    )]
    ForbiddenStart {
        name: String,
        line: usize,
        why: &'static str,
    },
    #[error("there are {0} independent variables; at most one is allowed (FMI 2.0 §2.2.7)")]
    SeveralIndependent(usize),
    #[error("the independent variable {name:?} must be a continuous Real (FMI 2.0 §2.2.7)")]
    BadIndependent { name: String },
    #[error("variable {name:?} (line {line}) has declaredType {declared:?}, which is not defined in TypeDefinitions (FMI 2.0 §2.2.3)")]
    UnknownDeclaredType {
        name: String,
        line: usize,
        declared: String,
    },
    #[error("variable {name:?} (line {line}) is {base} but its declaredType {declared:?} is {type_base} (FMI 2.0 §2.2.3)")]
    DeclaredTypeMismatch {
        name: String,
        line: usize,
        declared: String,
        base: BaseType,
        type_base: BaseType,
    },
    #[error("Enumeration variable {name:?} (line {line}) has no declaredType (FMI 2.0 §2.2.7)")]
    EnumerationWithoutType { name: String, line: usize },
    #[error("the unit {unit:?} of {owner} is not defined in UnitDefinitions (FMI 2.0 §2.2.2)")]
    UnknownUnit { owner: String, unit: String },
    #[error("the display unit {display_unit:?} of {owner} is not a DisplayUnit of its unit {} (FMI 2.0 §2.2.2)", unit.as_deref().map_or("(none)".to_string(), |u| format!("{u:?}")))]
    UnknownDisplayUnit {
        owner: String,
        unit: Option<String>,
        display_unit: String,
    },
    #[error("the unit {0:?} is defined more than once (FMI 2.0 §2.2.2)")]
    DuplicateUnit(String),
    #[error("the type {0:?} is defined more than once (FMI 2.0 §2.2.3)")]
    DuplicateType(String),
    #[error("enumeration type {name:?} has no items (FMI 2.0 §2.2.3)")]
    NoItems { name: String },
    #[error("enumeration type {name:?}: item value {value} is used twice (FMI 2.0 §2.2.3)")]
    DuplicateItem { name: String, value: i32 },
    #[error("enumeration type {name:?}: item name {item:?} is used twice (values {first} and {second}); a value given by name would be ambiguous (FMI 2.0 §2.2.3)")]
    DuplicateItemName {
        name: String,
        item: String,
        first: i32,
        second: i32,
    },
    #[error("<{element}> (line {line}) comes after <{after}> (line {after_line}), but the schema of fmiModelDescription orders its elements {} (FMI 2.0 §2.2.1)", ELEMENT_ORDER.join(", "))]
    ElementOrder {
        element: String,
        line: usize,
        after: String,
        after_line: usize,
    },
    #[error("{owner}: min {min} is greater than max {max} (FMI 2.0 §2.2.7)")]
    MinAboveMax { owner: String, min: f64, max: f64 },
    #[error("variable {name:?} (line {line}): start {start} is outside [{}, {}] (FMI 2.0 §2.2.7: min <= start <= max)", fmt_bound(*min, "-inf"), fmt_bound(*max, "+inf"))]
    StartOutOfBounds {
        name: String,
        line: usize,
        start: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
    #[error("ModelStructure/{list}: index {index} is not a variable (there are {count}) (FMI 2.0 §2.2.8)")]
    BadIndex {
        list: &'static str,
        index: u32,
        count: usize,
    },
    #[error("ModelStructure/{list}: Unknown {index} depends on {dependency}, which is not a variable (FMI 2.0 §2.2.8)")]
    BadDependency {
        list: &'static str,
        index: u32,
        dependency: u32,
    },
    #[error("ModelStructure/{list}: Unknown {index} has {dependencies} dependencies but {kinds} dependenciesKind (FMI 2.0 §2.2.8)")]
    DependencyKindCount {
        list: &'static str,
        index: u32,
        dependencies: usize,
        kinds: usize,
    },
    #[error("ModelStructure/Derivatives: variable {name:?} is not a Real with a derivative attribute naming a Real state (FMI 2.0 §2.2.8)")]
    BadDerivative { name: String },
    #[error("variable {name:?}: derivative={index} is not a variable index (FMI 2.0 §2.2.7)")]
    BadDerivativeIndex { name: String, index: u32 },
    #[error("ModelStructure/InitialUnknowns lists {actual:?} but FMI 2.0 §2.2.8 requires exactly {expected:?} (outputs and states/derivatives with initial approx or calculated, calculated parameters)")]
    InitialUnknowns {
        expected: Vec<u32>,
        actual: Vec<u32>,
    },
}

/// Something FMI 2.0 asks for that a model description leaves out, where a master can still
/// proceed safely by assuming the conservative case. Tools run such FMUs (fmpy, libcosim), so
/// drape warns instead of refusing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Warning {
    #[error("ModelStructure/InitialUnknowns is missing or empty but FMI 2.0 §2.2.8 requires {expected:?}; drape assumes each of them depends on every input")]
    NoInitialUnknowns { expected: Vec<u32> },
    #[error("ModelStructure/{list}: Unknown {index} ({name:?}) has no dependencies attribute; drape assumes it depends on every input (FMI 2.0 §2.2.8)")]
    NoDependencies {
        list: &'static str,
        index: u32,
        name: String,
    },
}

/// The [`Warning`]s of a model description.
pub(crate) fn warnings(md: &ModelDescription) -> Vec<Warning> {
    let mut out = Vec::new();
    let ms = &md.model_structure;
    let expected = expected_initial_unknowns(md);
    if ms.initial_unknowns.is_empty() && !expected.is_empty() {
        out.push(Warning::NoInitialUnknowns {
            expected: expected.into_iter().collect(),
        });
    }
    for (list, unknowns) in [("Outputs", &ms.outputs), ("Derivatives", &ms.derivatives)] {
        for u in unknowns.iter().filter(|u| u.dependencies.is_none()) {
            out.push(Warning::NoDependencies {
                list,
                index: u.index,
                name: md
                    .variable_at(u.index)
                    .map_or_else(String::new, |v| v.name.clone()),
            });
        }
    }
    out
}

/// A bound for messages: `missing` (`-inf` for a min, `+inf` for a max) when there is none.
fn fmt_bound(b: Option<f64>, missing: &str) -> String {
    b.map_or(missing.into(), |x| x.to_string())
}

/// The elements of `<fmiModelDescription>` in the order its schema's `xs:sequence` gives
/// them (FMI 2.0 §2.2.1), each at most once.
const ELEMENT_ORDER: [&str; 9] = [
    "ModelExchange",
    "CoSimulation",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "VendorAnnotations",
    "ModelVariables",
    "ModelStructure",
];

/// Each known element that comes after one the schema puts later. (The reader itself takes
/// the elements in any order; fmpy's schema validation refuses such a file.)
fn element_order(md: &ModelDescription, out: &mut Vec<Problem>) {
    let rank = |name: &str| ELEMENT_ORDER.iter().position(|e| *e == name);
    let mut latest: Option<(usize, &str, usize)> = None;
    for (name, line) in &md.child_elements {
        let Some(r) = rank(name) else {
            continue;
        };
        match latest {
            Some((lr, after, after_line)) if r < lr => out.push(Problem::ElementOrder {
                element: name.clone(),
                line: *line,
                after: after.to_string(),
                after_line,
            }),
            Some((lr, ..)) if r == lr => {}
            _ => latest = Some((r, name, *line)),
        }
    }
}

const LEGAL: &[(Causality, Variability, Option<Initial>)] = {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    &[
        (C::Parameter, V::Fixed, Some(I::Exact)),
        (C::Parameter, V::Tunable, Some(I::Exact)),
        (C::CalculatedParameter, V::Fixed, Some(I::Calculated)),
        (C::CalculatedParameter, V::Fixed, Some(I::Approx)),
        (C::CalculatedParameter, V::Tunable, Some(I::Calculated)),
        (C::CalculatedParameter, V::Tunable, Some(I::Approx)),
        (C::Input, V::Discrete, Some(I::Exact)),
        (C::Input, V::Continuous, Some(I::Exact)),
        (C::Output, V::Constant, Some(I::Exact)),
        (C::Output, V::Discrete, Some(I::Calculated)),
        (C::Output, V::Discrete, Some(I::Exact)),
        (C::Output, V::Discrete, Some(I::Approx)),
        (C::Output, V::Continuous, Some(I::Calculated)),
        (C::Output, V::Continuous, Some(I::Exact)),
        (C::Output, V::Continuous, Some(I::Approx)),
        (C::Local, V::Constant, Some(I::Exact)),
        (C::Local, V::Fixed, Some(I::Calculated)),
        (C::Local, V::Fixed, Some(I::Approx)),
        (C::Local, V::Tunable, Some(I::Calculated)),
        (C::Local, V::Tunable, Some(I::Approx)),
        (C::Local, V::Discrete, Some(I::Calculated)),
        (C::Local, V::Discrete, Some(I::Exact)),
        (C::Local, V::Discrete, Some(I::Approx)),
        (C::Local, V::Continuous, Some(I::Calculated)),
        (C::Local, V::Continuous, Some(I::Exact)),
        (C::Local, V::Continuous, Some(I::Approx)),
        (C::Independent, V::Continuous, None),
    ]
};

fn check_units(
    md: &ModelDescription,
    owner: &str,
    unit: Option<&str>,
    display_unit: Option<&str>,
    out: &mut Vec<Problem>,
) {
    let defined = unit.and_then(|u| md.unit(u));
    if let (Some(u), None) = (unit, defined) {
        out.push(Problem::UnknownUnit {
            owner: owner.into(),
            unit: u.into(),
        });
        return;
    }
    if let Some(d) = display_unit {
        if !defined.is_some_and(|u| u.display_units.iter().any(|x| x.name == d)) {
            out.push(Problem::UnknownDisplayUnit {
                owner: owner.into(),
                unit: unit.map(str::to_owned),
                display_unit: d.into(),
            });
        }
    }
}

fn check_unknowns(
    md: &ModelDescription,
    list: &'static str,
    us: &[Unknown],
    out: &mut Vec<Problem>,
) {
    let count = md.model_variables.len();
    for u in us {
        if md.variable_at(u.index).is_none() {
            out.push(Problem::BadIndex {
                list,
                index: u.index,
                count,
            });
        }
        if let Some(deps) = &u.dependencies {
            for &d in deps {
                if md.variable_at(d).is_none() {
                    out.push(Problem::BadDependency {
                        list,
                        index: u.index,
                        dependency: d,
                    });
                }
            }
            if let Some(kinds) = &u.dependencies_kind {
                if kinds.len() != deps.len() {
                    out.push(Problem::DependencyKindCount {
                        list,
                        index: u.index,
                        dependencies: deps.len(),
                        kinds: kinds.len(),
                    });
                }
            }
        }
    }
}

pub(crate) fn validate(md: &ModelDescription) -> Vec<Problem> {
    let mut out = Vec::new();
    element_order(md, &mut out);

    let mut seen_units = BTreeSet::new();
    for u in &md.unit_definitions {
        if !seen_units.insert(u.name.as_str()) {
            out.push(Problem::DuplicateUnit(u.name.clone()));
        }
    }
    let mut seen_types = BTreeSet::new();
    for t in &md.type_definitions {
        if !seen_types.insert(t.name.as_str()) {
            out.push(Problem::DuplicateType(t.name.clone()));
        }
        let owner = format!("type {:?}", t.name);
        let a = &t.attributes;
        check_units(
            md,
            &owner,
            a.unit.as_deref(),
            a.display_unit.as_deref(),
            &mut out,
        );
        if let (Some(min), Some(max)) = (a.min, a.max) {
            if min > max {
                out.push(Problem::MinAboveMax { owner, min, max });
            }
        }
        if a.base == BaseType::Enumeration {
            if t.items.is_empty() {
                out.push(Problem::NoItems {
                    name: t.name.clone(),
                });
            }
            let mut values = BTreeSet::new();
            let mut names: HashMap<&str, i32> = HashMap::new();
            for i in &t.items {
                if !values.insert(i.value) {
                    out.push(Problem::DuplicateItem {
                        name: t.name.clone(),
                        value: i.value,
                    });
                }
                if let Some(&first) = names.get(i.name.as_str()) {
                    out.push(Problem::DuplicateItemName {
                        name: t.name.clone(),
                        item: i.name.clone(),
                        first,
                        second: i.value,
                    });
                } else {
                    names.insert(&i.name, i.value);
                }
            }
        }
    }

    let mut names: HashMap<&str, usize> = HashMap::new();
    let mut independents = Vec::new();
    for (i, v) in md.model_variables.iter().enumerate() {
        let (name, line) = (v.name.clone(), v.line);
        if v.name.is_empty() {
            out.push(Problem::EmptyName { index: i + 1 });
        } else if md.variable_naming_convention == NamingConvention::Structured {
            if let Err(detail) = check_structured_name(&v.name) {
                out.push(Problem::StructuredName {
                    name: name.clone(),
                    line,
                    detail,
                });
            }
        }
        if names.insert(&v.name, i).is_some() {
            out.push(Problem::DuplicateName {
                name: name.clone(),
                line,
            });
        }
        let base = v.base_type();
        if base != BaseType::Real && v.variability == Variability::Continuous {
            out.push(Problem::ContinuousNotReal {
                name: name.clone(),
                line,
                base,
            });
        }
        let initial = v.initial_or_default();
        if !LEGAL.contains(&(v.causality, v.variability, initial)) {
            out.push(Problem::IllegalCombination {
                name: name.clone(),
                line,
                causality: v.causality,
                variability: v.variability,
                initial,
            });
        }
        let has_start = v.attributes.start.is_some();
        if !has_start
            && (matches!(initial, Some(Initial::Exact | Initial::Approx))
                || v.causality == Causality::Input)
        {
            out.push(Problem::MissingStart {
                name: name.clone(),
                line,
            });
        }
        if has_start && initial == Some(Initial::Calculated) {
            out.push(Problem::ForbiddenStart {
                name: name.clone(),
                line,
                why: "initial=calculated",
            });
        }
        if v.causality == Causality::Independent {
            independents.push(v);
            if has_start {
                out.push(Problem::ForbiddenStart {
                    name: name.clone(),
                    line,
                    why: "causality=independent",
                });
            }
            if base != BaseType::Real || v.variability != Variability::Continuous {
                out.push(Problem::BadIndependent { name: name.clone() });
            }
        }
        match v.attributes.declared_type.as_deref() {
            Some(d) => match md.type_definition(d) {
                None => out.push(Problem::UnknownDeclaredType {
                    name: name.clone(),
                    line,
                    declared: d.into(),
                }),
                Some(t) if t.attributes.base != base => out.push(Problem::DeclaredTypeMismatch {
                    name: name.clone(),
                    line,
                    declared: d.into(),
                    base,
                    type_base: t.attributes.base,
                }),
                Some(_) => {}
            },
            None if base == BaseType::Enumeration => out.push(Problem::EnumerationWithoutType {
                name: name.clone(),
                line,
            }),
            None => {}
        }
        let eff = md.effective(v);
        let owner = format!("variable {:?} (line {line})", v.name);
        if base == BaseType::Real {
            // A unit that comes from the declared type was checked with the type.
            let own_unit = v.attributes.unit.as_deref();
            if own_unit.is_some() || v.attributes.display_unit.is_some() {
                check_units(
                    md,
                    &owner,
                    eff.unit.as_deref(),
                    v.attributes.display_unit.as_deref(),
                    &mut out,
                );
            }
        }
        if let (Some(min), Some(max)) = (eff.min, eff.max) {
            if min > max && (v.attributes.min.is_some() || v.attributes.max.is_some()) {
                out.push(Problem::MinAboveMax {
                    owner: owner.clone(),
                    min,
                    max,
                });
            }
        }
        if matches!(
            base,
            BaseType::Real | BaseType::Integer | BaseType::Enumeration
        ) {
            if let Some(start) = v
                .attributes
                .start
                .as_deref()
                .and_then(|s| s.trim().parse::<f64>().ok())
            {
                let below = eff.min.is_some_and(|m| start < m);
                let above = eff.max.is_some_and(|m| start > m);
                if below || above {
                    out.push(Problem::StartOutOfBounds {
                        name: name.clone(),
                        line,
                        start,
                        min: eff.min,
                        max: eff.max,
                    });
                }
            }
        }
        if let Some(d) = v.attributes.derivative {
            if md.variable_at(d).is_none() {
                out.push(Problem::BadDerivativeIndex {
                    name: name.clone(),
                    index: d,
                });
            }
        }
    }
    if independents.len() > 1 {
        out.push(Problem::SeveralIndependent(independents.len()));
    }

    let ms = &md.model_structure;
    check_unknowns(md, "Outputs", &ms.outputs, &mut out);
    check_unknowns(md, "Derivatives", &ms.derivatives, &mut out);
    check_unknowns(md, "InitialUnknowns", &ms.initial_unknowns, &mut out);

    for d in bad_derivatives(md) {
        out.push(d);
    }
    let expected = expected_initial_unknowns(md);
    let actual: BTreeSet<u32> = ms.initial_unknowns.iter().map(|u| u.index).collect();
    // Missing or empty is a Warning (a master can assume full dependency); a wrong list is not.
    if expected != actual && !actual.is_empty() {
        out.push(Problem::InitialUnknowns {
            expected: expected.into_iter().collect(),
            actual: actual.into_iter().collect(),
        });
    }
    out
}

fn approx_or_calc(v: &ScalarVariable) -> bool {
    matches!(
        v.initial_or_default(),
        Some(Initial::Approx | Initial::Calculated)
    )
}

/// Derivatives that do not name a Real state.
fn bad_derivatives(md: &ModelDescription) -> Vec<Problem> {
    let mut out = Vec::new();
    for u in &md.model_structure.derivatives {
        let Some(der) = md.variable_at(u.index) else {
            continue;
        };
        let state = der
            .attributes
            .derivative
            .and_then(|s| md.variable_at(s).map(|v| (s, v)));
        match state {
            Some((_, state))
                if der.base_type() == BaseType::Real && state.base_type() == BaseType::Real => {}
            _ => out.push(Problem::BadDerivative {
                name: der.name.clone(),
            }),
        }
    }
    out
}

/// The indices FMI 2.0 §2.2.8 requires in InitialUnknowns: outputs and states/derivatives
/// with initial approx or calculated, and calculated parameters.
fn expected_initial_unknowns(md: &ModelDescription) -> BTreeSet<u32> {
    let ms = &md.model_structure;
    let mut expected: BTreeSet<u32> = md
        .model_variables
        .iter()
        .zip(1u32..)
        .filter(|(v, _)| {
            (v.causality == Causality::Output && approx_or_calc(v))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(_, i)| i)
        .collect();
    for u in &ms.derivatives {
        let Some(der) = md.variable_at(u.index) else {
            continue;
        };
        let state = der
            .attributes
            .derivative
            .and_then(|s| md.variable_at(s).map(|v| (s, v)));
        if let Some((s, state)) = state {
            if der.base_type() == BaseType::Real && state.base_type() == BaseType::Real {
                if approx_or_calc(der) {
                    expected.insert(u.index);
                }
                if approx_or_calc(state) {
                    expected.insert(s);
                }
            }
        }
    }
    expected
}

#[cfg(test)]
mod tests {
    use crate::model::ModelDescription;

    const MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{t}">
  <CoSimulation modelIdentifier="T"/>
  <UnitDefinitions><Unit name="m"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="E"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="1" causality="parameter" variability="fixed"><Real start="5" unit="m"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="2" causality="parameter" variability="fixed"><Enumeration declaredType="E" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    fn problems(text: &str) -> Vec<String> {
        ModelDescription::from_text(text)
            .unwrap()
            .validate()
            .iter()
            .map(|p| p.to_string())
            .collect()
    }

    #[test]
    fn the_valid_description_has_no_problem() {
        assert_eq!(problems(MD), Vec::<String>::new());
    }

    #[test]
    fn a_missing_bound_prints_as_the_infinity_of_its_side() {
        let only_max = MD.replace(r#"<Real start="5""#, r#"<Real start="5" max="1""#);
        assert!(
            problems(&only_max)
                .iter()
                .any(|p| p.contains("start 5 is outside [-inf, 1]")),
            "{:?}",
            problems(&only_max)
        );
        let only_min = MD.replace(r#"<Real start="5""#, r#"<Real start="5" min="7""#);
        assert!(
            problems(&only_min)
                .iter()
                .any(|p| p.contains("start 5 is outside [7, +inf]")),
            "{:?}",
            problems(&only_min)
        );
    }

    #[test]
    fn duplicate_enumeration_item_names_are_a_problem() {
        let dup = MD.replace(
            r#"<Item name="b" value="2"/>"#,
            r#"<Item name="a" value="2"/>"#,
        );
        assert_eq!(
            problems(&dup),
            vec![
                r#"enumeration type "E": item name "a" is used twice (values 1 and 2); a value given by name would be ambiguous (FMI 2.0 §2.2.3)"#
            ]
        );
    }

    #[test]
    fn elements_out_of_the_schema_order_are_a_problem_naming_both() {
        // TypeDefinitions before UnitDefinitions: the reader reads both either way.
        let units = "  <UnitDefinitions><Unit name=\"m\"/></UnitDefinitions>\n";
        let swapped = MD.replace(units, "").replace(
            "  <DefaultExperiment",
            &format!("{units}  <DefaultExperiment"),
        );
        let md = ModelDescription::from_text(&swapped).unwrap();
        assert_eq!(md.unit_definitions.len(), 1);
        assert_eq!(md.type_definitions.len(), 1);
        let p = problems(&swapped);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with(
                "<UnitDefinitions> (line 7) comes after <TypeDefinitions> (line 4), but the schema of fmiModelDescription orders its elements ModelExchange, CoSimulation, UnitDefinitions, TypeDefinitions,"
            ) && p[0].ends_with("(FMI 2.0 §2.2.1)"),
            "{p:?}"
        );
        // CoSimulation last: it comes after every other element.
        let cs = "  <CoSimulation modelIdentifier=\"T\"/>\n";
        let last = MD.replace(cs, "").replace(
            "</fmiModelDescription>",
            &format!("{cs}</fmiModelDescription>"),
        );
        let p = problems(&last);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with("<CoSimulation> (line 13) comes after <ModelStructure> (line 12)"),
            "{p:?}"
        );
        // Unknown elements (not in the schema) are skipped by the order rule as by the reader.
        let extra = MD.replace("  <ModelStructure/>", "  <ModelStructure/>\n  <Extension/>");
        assert_eq!(problems(&extra), Vec::<String>::new());
    }
}
