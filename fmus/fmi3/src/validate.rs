//! The rules of FMI 3.0 a reader can check, each citing its section of the standard (FMI
//! 3.0.2): unique names and value references, legal causality/variability/initial, required
//! and forbidden start values that parse as their type and lie within its range and the
//! bounds, declared types, enumeration items, units, dimensions, and the ModelStructure.

use crate::model::*;
use drape_fmi2::{Initial, Variability};
use std::collections::{BTreeSet, HashMap, HashSet};

/// One rule of FMI 3.0 that a model description breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    #[error("instantiationToken is empty (FMI 3.0 §2.4.1)")]
    EmptyToken,
    #[error("variable name {name:?} (line {line}) is empty or not unique, aliases included (FMI 3.0 §2.4.7)")]
    DuplicateName { name: String, line: usize },
    #[error("variable {name:?} (line {line}) has the valueReference {vr} of {first:?}; FMI 3.0 value references are unique (FMI 3.0 §2.4.7)")]
    DuplicateValueReference {
        name: String,
        line: usize,
        vr: u32,
        first: String,
    },
    #[error("variable {name:?} (line {line}) is {ty} and cannot be continuous; only Float32 and Float64 can (FMI 3.0 §2.4.7.4)")]
    ContinuousNotFloat {
        name: String,
        line: usize,
        ty: VariableType,
    },
    #[error("variable {name:?} (line {line}): causality={causality}, variability={variability}, initial={} is not an allowed combination (FMI 3.0 §2.4.7.4)", initial.map_or("(none)", Initial::name))]
    IllegalCombination {
        name: String,
        line: usize,
        causality: Causality3,
        variability: Variability,
        initial: Option<Initial>,
    },
    #[error("variable {name:?} (line {line}) has no start value, which initial=exact/approx and inputs require (FMI 3.0 §2.4.7.5)")]
    MissingStart { name: String, line: usize },
    #[error(
        "variable {name:?} (line {line}) is {why} but provides a start value (FMI 3.0 §2.4.7.5)"
    )]
    ForbiddenStart {
        name: String,
        line: usize,
        why: &'static str,
    },
    #[error("variable {name:?} (line {line}): start {start:?} is not a valid {ty} value (FMI 3.0 §2.4.7.5)")]
    BadStart {
        name: String,
        line: usize,
        start: String,
        ty: VariableType,
    },
    #[error("variable {name:?} (line {line}) has {given} start values but its fixed dimensions hold {expected} elements (FMI 3.0 §2.4.7.5)")]
    StartCount {
        name: String,
        line: usize,
        given: usize,
        expected: u64,
    },
    #[error("there are {0} independent variables; at most one is allowed (FMI 3.0 §2.4.7.4)")]
    SeveralIndependent(usize),
    #[error("the independent variable {name:?} must be a continuous Float32 or Float64 scalar (FMI 3.0 §2.4.7.4)")]
    BadIndependent { name: String },
    #[error("variable {name:?} (line {line}) has declaredType {declared:?}, which is not a {ty}Type of TypeDefinitions (FMI 3.0 §2.4.4)")]
    DeclaredType {
        name: String,
        line: usize,
        declared: String,
        ty: VariableType,
    },
    #[error("Enumeration variable {name:?} (line {line}) has no declaredType (FMI 3.0 §2.4.7.5)")]
    EnumerationWithoutType { name: String, line: usize },
    #[error("enumeration type {name:?} {detail} (FMI 3.0 §2.4.4)")]
    Items { name: String, detail: String },
    #[error("the type {0:?} is defined more than once (FMI 3.0 §2.4.4)")]
    DuplicateType(String),
    #[error("the unit {unit:?} of {owner} is not defined in UnitDefinitions (FMI 3.0 §2.4.3)")]
    UnknownUnit { owner: String, unit: String },
    #[error("{owner}: {detail} (FMI 3.0 §2.4.7.5)")]
    Bounds { owner: String, detail: String },
    #[error("variable {name:?}: <Dimension> (line {line}) {detail} (FMI 3.0 §2.4.7.5)")]
    Dimension {
        name: String,
        line: usize,
        detail: String,
    },
    #[error("<ModelStructure> (line {line}): {detail} (FMI 3.0 §2.4.8)")]
    Structure { line: usize, detail: String },
}

/// `(causality, variability, initial)` triples FMI 3.0 §2.4.7.4 allows (structural
/// parameters as parameters; an independent variable has no initial).
fn legal(c: Causality3, v: Variability, i: Option<Initial>) -> bool {
    use Causality3 as C;
    use Initial as I;
    use Variability as V;
    matches!(
        (c, v, i),
        (
            C::Parameter | C::StructuralParameter,
            V::Fixed | V::Tunable,
            Some(I::Exact)
        ) | (
            C::CalculatedParameter,
            V::Fixed | V::Tunable,
            Some(I::Calculated | I::Approx)
        ) | (C::Input, V::Discrete | V::Continuous, Some(I::Exact))
            | (C::Output | C::Local, V::Constant, Some(I::Exact))
            | (
                C::Local,
                V::Fixed | V::Tunable,
                Some(I::Calculated | I::Approx)
            )
            | (C::Output | C::Local, V::Discrete | V::Continuous, Some(_))
            | (C::Independent, V::Continuous, None)
    )
}

pub fn validate(md: &ModelDescription) -> Vec<Problem> {
    let mut out = Vec::new();
    if md.instantiation_token.trim().is_empty() {
        out.push(Problem::EmptyToken);
    }
    types(md, &mut out);
    names_and_references(md, &mut out);
    for v in &md.model_variables {
        variable(md, v, &mut out);
        dimensions(md, v, &mut out);
    }
    let independents: Vec<&Variable> = md
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality3::Independent)
        .collect();
    if independents.len() > 1 {
        out.push(Problem::SeveralIndependent(independents.len()));
    }
    structure(md, &mut out);
    out
}

fn types(md: &ModelDescription, out: &mut Vec<Problem>) {
    let mut seen = HashSet::new();
    for t in &md.type_definitions {
        if !seen.insert(t.name.as_str()) {
            out.push(Problem::DuplicateType(t.name.clone()));
        }
        unit(md, &format!("type {:?}", t.name), t.unit.as_deref(), out);
        if t.ty != VariableType::Enumeration {
            continue;
        }
        let item = |detail: String| Problem::Items {
            name: t.name.clone(),
            detail,
        };
        if t.items.is_empty() {
            out.push(item("has no items".into()));
        }
        let (mut values, mut names) = (BTreeSet::new(), HashSet::new());
        for i in &t.items {
            if !values.insert(i.value) {
                out.push(item(format!("has two items of value {}", i.value)));
            }
            if !names.insert(i.name.as_str()) {
                out.push(item(format!("has two items named {:?}", i.name)));
            }
        }
    }
}

fn unit(md: &ModelDescription, owner: &str, unit: Option<&str>, out: &mut Vec<Problem>) {
    if let Some(u) = unit {
        if !md.unit_definitions.iter().any(|d| d.name == u) {
            out.push(Problem::UnknownUnit {
                owner: owner.into(),
                unit: u.into(),
            });
        }
    }
}

fn names_and_references(md: &ModelDescription, out: &mut Vec<Problem>) {
    let mut names = HashSet::new();
    let mut vrs: HashMap<u32, &str> = HashMap::new();
    for v in &md.model_variables {
        let all = std::iter::once(&v.name).chain(v.aliases.iter().map(|a| &a.name));
        for name in all {
            if name.is_empty() || !names.insert(name.as_str()) {
                out.push(Problem::DuplicateName {
                    name: name.clone(),
                    line: v.line,
                });
            }
        }
        if let Some(first) = vrs.insert(v.value_reference, &v.name) {
            out.push(Problem::DuplicateValueReference {
                name: v.name.clone(),
                line: v.line,
                vr: v.value_reference,
                first: first.into(),
            });
        }
    }
}

fn variable(md: &ModelDescription, v: &Variable, out: &mut Vec<Problem>) {
    let (name, line) = (v.name.clone(), v.line);
    let variability = v.variability_or_default();
    if variability == Variability::Continuous && !v.ty.is_float() {
        out.push(Problem::ContinuousNotFloat {
            name: name.clone(),
            line,
            ty: v.ty,
        });
    }
    let initial = v.initial_or_default();
    if !legal(v.causality, variability, initial) {
        out.push(Problem::IllegalCombination {
            name: name.clone(),
            line,
            causality: v.causality,
            variability,
            initial,
        });
    }
    starts(v, initial, out);
    declared_type(md, v, out);
    unit(md, &format!("variable {name:?}"), v.unit.as_deref(), out);
    if v.causality == Causality3::Independent
        && (!v.ty.is_float() || v.is_array() || variability != Variability::Continuous)
    {
        out.push(Problem::BadIndependent { name });
    }
    bounds(md, v, out);
}

fn starts(v: &Variable, initial: Option<Initial>, out: &mut Vec<Problem>) {
    let (name, line) = (v.name.clone(), v.line);
    // Clocks have no start; a Clock input is set by the importer's events, not a value.
    let needs = matches!(initial, Some(Initial::Exact | Initial::Approx))
        || v.causality == Causality3::Input;
    match &v.start {
        None if needs && v.ty != VariableType::Clock => {
            out.push(Problem::MissingStart { name, line })
        }
        None => {}
        Some(_) if v.causality == Causality3::Independent => out.push(Problem::ForbiddenStart {
            name,
            line,
            why: "the independent variable",
        }),
        Some(_) if initial == Some(Initial::Calculated) => out.push(Problem::ForbiddenStart {
            name,
            line,
            why: "initial=calculated",
        }),
        Some(values) => {
            for s in values {
                if !parses_as(v.ty, s) {
                    out.push(Problem::BadStart {
                        name: name.clone(),
                        line,
                        start: s.clone(),
                        ty: v.ty,
                    });
                }
            }
            let fixed: Option<u64> = v.dimensions.iter().map(|d| d.start).product();
            if let Some(n) = fixed.filter(|_| v.is_array()) {
                if values.len() as u64 != n {
                    out.push(Problem::StartCount {
                        name,
                        line,
                        given: values.len(),
                        expected: n,
                    });
                }
            }
        }
    }
}

/// Does `text` parse as a value of `ty` (integers within their type's range)?
pub fn parses_as(ty: VariableType, text: &str) -> bool {
    let t = text.trim();
    if let Some((lo, hi)) = ty.integer_range() {
        return t.parse::<i128>().is_ok_and(|x| lo <= x && x <= hi);
    }
    match ty {
        VariableType::Float32 | VariableType::Float64 => {
            t.parse::<f64>().is_ok() || matches!(t, "INF" | "-INF" | "NaN")
        }
        VariableType::Boolean => matches!(t, "true" | "false" | "1" | "0"),
        VariableType::Binary => {
            t.len().is_multiple_of(2) && t.bytes().all(|b| b.is_ascii_hexdigit())
        }
        _ => true,
    }
}

fn declared_type(md: &ModelDescription, v: &Variable, out: &mut Vec<Problem>) {
    match &v.declared_type {
        None if v.ty == VariableType::Enumeration => out.push(Problem::EnumerationWithoutType {
            name: v.name.clone(),
            line: v.line,
        }),
        Some(d) if md.type_definition(d).is_none_or(|t| t.ty != v.ty) => {
            out.push(Problem::DeclaredType {
                name: v.name.clone(),
                line: v.line,
                declared: d.clone(),
                ty: v.ty,
            })
        }
        _ => {}
    }
}

/// min ≤ max and min ≤ start ≤ max for numbers, the type's own attributes applied.
fn bounds(md: &ModelDescription, v: &Variable, out: &mut Vec<Problem>) {
    if !(v.ty.is_float() || v.ty.integer_range().is_some()) {
        return;
    }
    let num = |s: &Option<String>| s.as_deref().and_then(|t| t.trim().parse::<f64>().ok());
    let min = num(&md.effective(v, |v| &v.min, |t| &t.min));
    let max = num(&md.effective(v, |v| &v.max, |t| &t.max));
    let owner = format!("variable {:?} (line {})", v.name, v.line);
    let bad = |detail: String| Problem::Bounds {
        owner: owner.clone(),
        detail,
    };
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            out.push(bad(format!("min {lo} is above max {hi}")));
        }
    }
    for s in v.start.iter().flatten() {
        let Ok(x) = s.trim().parse::<f64>() else {
            continue;
        };
        if min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi) {
            out.push(bad(format!("start {s} is outside [min, max]")));
        }
    }
}

fn dimensions(md: &ModelDescription, v: &Variable, out: &mut Vec<Problem>) {
    for d in &v.dimensions {
        let detail = match (d.start, d.value_reference) {
            (Some(_), Some(_)) | (None, None) => {
                Some("must have exactly one of start and valueReference".to_string())
            }
            (Some(_), None) => None,
            (None, Some(vr)) => match md.variable_by_vr(vr) {
                None => Some(format!("names valueReference {vr}, which no variable has")),
                Some(s)
                    if s.ty != VariableType::UInt64
                        || s.is_array()
                        || !(s.causality == Causality3::StructuralParameter
                            || s.variability == Some(Variability::Constant)) =>
                {
                    Some(format!(
                        "names {:?}, which is not a UInt64 scalar structural parameter or constant",
                        s.name
                    ))
                }
                Some(_) => None,
            },
        };
        if let Some(detail) = detail {
            out.push(Problem::Dimension {
                name: v.name.clone(),
                line: d.line,
                detail,
            });
        }
    }
}

fn structure(md: &ModelDescription, out: &mut Vec<Problem>) {
    let ms = &md.model_structure;
    let lists = [
        ("Output", &ms.outputs),
        (
            "ContinuousStateDerivative",
            &ms.continuous_state_derivatives,
        ),
        ("ClockedState", &ms.clocked_states),
        ("InitialUnknown", &ms.initial_unknowns),
        ("EventIndicator", &ms.event_indicators),
    ];
    for (element, list) in lists {
        for u in list.iter() {
            unknown(md, element, u, out);
        }
    }
    let listed: Vec<u32> = ms.outputs.iter().map(|u| u.value_reference).collect();
    for v in &md.model_variables {
        if v.causality == Causality3::Output && !listed.contains(&v.value_reference) {
            out.push(Problem::Structure {
                line: v.line,
                detail: format!("the output {:?} is not listed as an <Output>", v.name),
            });
        }
    }
}

fn unknown(md: &ModelDescription, element: &str, u: &Unknown, out: &mut Vec<Problem>) {
    let mut bad = |detail: String| {
        out.push(Problem::Structure {
            line: u.line,
            detail: format!(
                "<{element} valueReference=\"{}\">: {detail}",
                u.value_reference
            ),
        })
    };
    match md.variable_by_vr(u.value_reference) {
        None => bad("no variable has this value reference".into()),
        Some(v) if element == "Output" && v.causality != Causality3::Output => {
            bad(format!("{:?} is not an output", v.name))
        }
        Some(_) => {}
    }
    for d in u.dependencies.iter().flatten() {
        if md.variable_by_vr(*d).is_none() {
            bad(format!(
                "depends on value reference {d}, which no variable has"
            ));
        }
    }
    match (&u.dependencies, &u.dependencies_kind) {
        (None, Some(_)) => bad("dependenciesKind without dependencies".into()),
        (Some(d), Some(k)) if d.len() != k.len() => bad(format!(
            "{} dependencies but {} dependenciesKind",
            d.len(),
            k.len()
        )),
        _ => {}
    }
}
