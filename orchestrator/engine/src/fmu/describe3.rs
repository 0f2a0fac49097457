//! An FMI 3.0 model description as the master sees every model: [`ModelInfo`], the one data
//! model of both versions. Each FMI 3.0 number joins one of the engine's four spaces (Float32
//! and Float64 are Reals; Int8 … UInt64 Integers, carried as 64-bit signed values),
//! `<Alias>`es are local aliases of their variable, arrays of Float64, Float32, Int32 and Boolean are
//! [`crate::arrays`] (one scalar variable per element, sized by their dimensions), and what
//! the engine cannot carry yet (other arrays, Binary, Clock, a UInt64 start above `i64::MAX`)
//! is listed in [`ModelInfo::unsupported`] so that naming it is refused with the reason.

use super::error::FmuProblem;
use crate::arrays::{ArrayVariable, Extent};
use crate::slave::{
    Causality, DefaultExperiment, EnumItem, FmiVersion, ModelInfo, Unsupported, Value, VarType,
    Variable,
};
use drape_fmi3 as md3;
use md3::{Causality3, VariableType as T};

/// The engine's base type of an FMI 3.0 variable type; `None` for Binary and Clock.
pub fn engine_type(ty: T) -> Option<VarType> {
    Some(match ty {
        T::Float32 | T::Float64 => VarType::Real,
        T::Boolean => VarType::Boolean,
        T::String => VarType::String,
        T::Enumeration => VarType::Enumeration,
        T::Binary | T::Clock => return None,
        _ => VarType::Integer,
    })
}

fn causality(c: Causality3) -> Causality {
    match c {
        Causality3::StructuralParameter | Causality3::Parameter => Causality::Parameter,
        Causality3::CalculatedParameter => Causality::CalculatedParameter,
        Causality3::Input => Causality::Input,
        Causality3::Output => Causality::Output,
        Causality3::Local => Causality::Local,
        Causality3::Independent => Causality::Independent,
    }
}

/// A start value as the FMU holds it (a Float32 rounded to f32), or why drape cannot carry it.
fn start(ty: T, text: &str) -> Result<Value, String> {
    let t = text.trim();
    let bad = || format!("start value {text:?} is not a valid {ty}");
    match ty {
        T::Float64 => t.parse().map(Value::Real).map_err(|_| bad()),
        T::Float32 => t
            .parse::<f32>()
            .map(|x| Value::Real(x.into()))
            .map_err(|_| bad()),
        T::Boolean => match t {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            _ => Err(bad()),
        },
        T::String => Ok(Value::String(text.to_owned())),
        _ => {
            let x: i128 = t.parse().map_err(|_| bad())?;
            let (lo, hi) = ty
                .integer_range()
                .unwrap_or((i64::MIN.into(), i64::MAX.into()));
            if !(lo..=hi).contains(&x) {
                return Err(bad());
            }
            i64::try_from(x).map(Value::Integer).map_err(|_| {
                format!("a {ty} whose start value {x} does not fit drape's 64-bit integers")
            })
        }
    }
}

/// Why a variable is left out of the engine's variables, if it is.
fn unsupported_reason(v: &md3::Variable) -> Option<String> {
    let array_type = matches!(v.ty, T::Float64 | T::Float32 | T::Int32 | T::Boolean);
    if v.is_array() && !array_type {
        return Some(format!(
            "an FMI 3.0 {} array; drape carries arrays of Float64, Float32, Int32 and Boolean only",
            v.ty
        ));
    }
    if v.is_array() && !v.aliases.is_empty() {
        return Some("an FMI 3.0 array with aliases; drape does not alias arrays".into());
    }
    match v.ty {
        T::Binary => Some("a Binary variable; drape does not support Binary values yet".into()),
        T::Clock => Some("a Clock; drape does not use Event Mode".into()),
        _ => None,
    }
}

/// Declared bounds, with the type's applied, intersected with what the type and drape's
/// 64-bit integers can hold (so `--set u8=300` is refused as out of bounds).
fn bounds(md: &md3::ModelDescription, v: &md3::Variable) -> (Option<f64>, Option<f64>) {
    let num = |s: Option<String>| s.and_then(|t| t.trim().parse::<f64>().ok());
    let min = num(md.effective(v, |v| &v.min, |t| &t.min));
    let max = num(md.effective(v, |v| &v.max, |t| &t.max));
    match v.ty.integer_range() {
        Some((lo, hi)) if v.ty != T::Enumeration => {
            let lo = lo.max(i64::MIN.into()) as f64;
            let hi = hi.min(i64::MAX.into()) as f64;
            (
                Some(min.map_or(lo, |m| m.max(lo))),
                Some(max.map_or(hi, |m| m.min(hi))),
            )
        }
        _ => (min, max),
    }
}

/// One FMI 3.0 variable as the engine's, or why it cannot be one.
fn variable(md: &md3::ModelDescription, v: &md3::Variable) -> Result<Variable, String> {
    if let Some(why) = unsupported_reason(v) {
        return Err(why);
    }
    let ty = engine_type(v.ty).ok_or_else(|| format!("a {} variable", v.ty))?;
    let start = match v.start.as_deref() {
        Some([s]) if !v.is_array() => Some(start(v.ty, s)?),
        _ => None,
    };
    let (min, max) = bounds(md, v);
    Ok(Variable {
        name: v.name.clone(),
        vr: v.value_reference,
        ty,
        causality: causality(v.causality),
        variability: v.variability_or_default(),
        initial: v.initial_or_default(),
        start,
        unit: md.effective(v, |v| &v.unit, |t| &t.unit),
        display_unit: md.effective(v, |v| &v.display_unit, |t| &t.display_unit),
        description: v.description.clone(),
        declared_type: v.declared_type.clone(),
        min,
        max,
        fmi3_type: Some(v.ty),
        structural: v.causality == Causality3::StructuralParameter,
    })
}

/// An array variable (not yet sized): its dimensions and flattened start values.
fn array(v: &md3::Variable, var: Variable, at: usize) -> Result<ArrayVariable, String> {
    let dims = v
        .dimensions
        .iter()
        .map(|d| match (d.start, d.value_reference) {
            (Some(s), None) => Ok(Extent::Fixed(s)),
            (None, Some(vr)) => Ok(Extent::Variable(vr)),
            _ => Err(format!(
                "an FMI 3.0 array whose <Dimension> (line {}) has not exactly one of start and valueReference",
                d.line
            )),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let start = v
        .start
        .iter()
        .flatten()
        .map(|s| start(v.ty, s))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ArrayVariable {
        var,
        // No elements until sized.
        shape: vec![0; dims.len()],
        dims,
        start,
        first: 0,
        at,
    })
}

/// `<Alias>`es: other names of the same value, seen as local aliases (never settable
/// themselves: setting one sets the variable, as FMI 2.0 alias sets do).
fn aliases<'a>(v: &'a md3::Variable, base: &Variable) -> impl Iterator<Item = Variable> + 'a {
    let base = base.clone();
    v.aliases.iter().map(move |a| Variable {
        name: a.name.clone(),
        causality: Causality::Local,
        initial: None,
        start: None,
        structural: false,
        description: a.description.clone().or_else(|| base.description.clone()),
        display_unit: a.display_unit.clone().or_else(|| base.display_unit.clone()),
        ..base.clone()
    })
}

fn enumerations(md: &md3::ModelDescription) -> Vec<(String, Vec<EnumItem>)> {
    md.type_definitions
        .iter()
        .filter(|t| t.ty == T::Enumeration)
        .map(|t| {
            let items = t
                .items
                .iter()
                .map(|i| EnumItem {
                    name: i.name.clone(),
                    value: i.value,
                    description: i.description.clone(),
                })
                .collect();
            (t.name.clone(), items)
        })
        .collect()
}

/// The master's view of an FMI 3.0 model description, with the standard's problems and
/// drape's own (no Co-Simulation).
pub fn model_info3(md: &md3::ModelDescription, problems: &mut Vec<FmuProblem>) -> ModelInfo {
    problems.extend(md.validate().into_iter().map(FmuProblem::Validation3));
    let Some(cs) = &md.co_simulation else {
        problems.push(FmuProblem::NotCoSimulation);
        return ModelInfo::default();
    };
    let mut variables = Vec::new();
    let mut unsupported = Vec::new();
    let mut arrays = Vec::new();
    for v in &md.model_variables {
        match variable(md, v) {
            Ok(var) if v.is_array() => match array(v, var, variables.len()) {
                Ok(a) => arrays.push(a),
                Err(why) => unsupported.push(Unsupported {
                    name: v.name.clone(),
                    why,
                }),
            },
            Ok(var) => {
                let extra: Vec<Variable> = aliases(v, &var).collect();
                variables.push(var);
                variables.extend(extra);
            }
            Err(why) => {
                let names = std::iter::once(&v.name).chain(v.aliases.iter().map(|a| &a.name));
                unsupported.extend(names.map(|name| Unsupported {
                    name: name.clone(),
                    why: why.clone(),
                }));
            }
        }
    }
    let de = md.default_experiment.unwrap_or_default();
    let info = ModelInfo {
        fmi_version: FmiVersion::V3,
        model_name: md.model_name.clone(),
        model_identifier: cs.model_identifier.clone(),
        guid: md.instantiation_token.clone(),
        description: md.description.clone(),
        generation_tool: md.generation_tool.clone(),
        variables,
        enumerations: enumerations(md),
        units: md.unit_definitions.clone(),
        default_experiment: DefaultExperiment {
            start_time: de.start_time,
            stop_time: de.stop_time,
            step_size: de.step_size,
            tolerance: de.tolerance,
        },
        can_get_and_set_state: cs.can_get_and_set_fmu_state,
        can_handle_variable_step: cs.can_handle_variable_communication_step_size,
        unsupported,
        arrays,
    };
    sized_at_start(info)
}

/// The model with its arrays at their start sizes; an array that has none (a structural
/// parameter without start) is listed as unsupported instead.
fn sized_at_start(mut info: ModelInfo) -> ModelInfo {
    loop {
        match info.sized(&[]) {
            Ok(sized) => return sized,
            Err(e) => {
                let bad = match &e {
                    crate::arrays::SizeError::NoSize { array, .. }
                    | crate::arrays::SizeError::TooLarge { array, .. } => Some(array.clone()),
                    crate::arrays::SizeError::NoValueReferences => None,
                };
                let names: Vec<String> = match bad {
                    Some(a) => vec![a],
                    None => info.arrays.iter().map(|a| a.var.name.clone()).collect(),
                };
                info.arrays.retain(|a| !names.contains(&a.var.name));
                info.unsupported
                    .extend(names.into_iter().map(|name| Unsupported {
                        name,
                        why: e.to_string(),
                    }));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::parse_model_description;

    const MD: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="T" instantiationToken="{t}">
  <CoSimulation modelIdentifier="T" canGetAndSetFMUState="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="y" valueReference="1" causality="output"><Alias name="y2"/></Float32>
    <UInt8 name="k" valueReference="2" causality="parameter" variability="fixed" start="200"/>
    <UInt64 name="n" valueReference="3" causality="structuralParameter" variability="fixed" start="2"/>
    <Float64 name="a" valueReference="4" causality="parameter" variability="fixed" start="1 2"><Dimension valueReference="3"/></Float64>
    <Int64 name="big" valueReference="5" causality="parameter" variability="fixed" start="5000000000"/>
    <Float32 name="u" valueReference="6" causality="input" start="0.1"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn fmi3_variables_join_the_engine_s_spaces_and_arrays_their_elements() {
        let (info, problems) = parse_model_description(MD).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(info.fmi_version, FmiVersion::V3);
        assert_eq!(info.guid, "{t}");
        let y = info.variable("y").unwrap();
        assert_eq!((y.ty, y.fmi3_type), (VarType::Real, Some(T::Float32)));
        // The alias is the output's other name: a connection may start at it.
        let y2 = info.variable_as("y2", Causality::Output).unwrap();
        assert_eq!((y2.name.as_str(), y2.vr), ("y", 1));
        // A UInt8's bounds are its type's, so --set k=300 is refused before the run.
        let k = info.variable("k").unwrap();
        assert_eq!(
            (k.min, k.max, k.start.clone()),
            (Some(0.0), Some(255.0), Some(Value::Integer(200)))
        );
        assert!(k.is_settable());
        // A structural parameter is settable (in Configuration Mode, by the FMI 3.0 slave).
        let n = info.variable("n").unwrap();
        assert!(n.structural && n.is_settable());
        // A Float32 start is the f32 the FMU holds.
        assert_eq!(
            info.variable("u").unwrap().start,
            Some(Value::Real(f64::from(0.1f32)))
        );
        // The array is its elements, sized by n's start, with engine value references
        // above the model's own.
        assert!(info.variable("a").is_none());
        assert!(
            info.missing_note("a").contains("array"),
            "{}",
            info.missing_note("a")
        );
        let a = info.array("a").unwrap();
        assert_eq!((a.shape.clone(), a.len(), a.first), (vec![2], 2, 7));
        let a2 = info.variable("a[2]").unwrap();
        assert_eq!((a2.vr, a2.start.clone()), (8, Some(Value::Real(2.0))));
        assert_eq!(info.element(8).map(|(a, k)| (a.var.vr, k)), Some((4, 1)));
        assert!(info.variable("a[3]").is_none());
        assert!(info.missing_note("a[3]").contains("2 element(s)"));
        // Sized for n = 4: four elements without start (the model gives two).
        let four = info.sized(&[(3, 4)]).unwrap();
        let names: Vec<&str> = four.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            ["time", "y", "y2", "k", "n", "a[1]", "a[2]", "a[3]", "a[4]", "big", "u"]
        );
        assert_eq!(four.variable("a[4]").unwrap().start, None);
        assert!(four.element(10).is_some() && four.element(11).is_none());
        // An Int64 start beyond 32 bits is carried exactly.
        let big = info.variable("big").unwrap();
        assert_eq!(big.start, Some(Value::Integer(5_000_000_000)));
        assert_eq!(info.missing_note("nope"), "");
        // A UInt64 above i64::MAX cannot be, nor a start beyond its type.
        for (ty, start, why) in [
            ("UInt64", "10000000000000000000", "64-bit"),
            ("UInt8", "300", "not a valid UInt8"),
        ] {
            let md = MD.replace(
                r#"<Int64 name="big" valueReference="5" causality="parameter" variability="fixed" start="5000000000"/>"#,
                &format!(r#"<{ty} name="big" valueReference="5" causality="parameter" variability="fixed" start="{start}"/>"#),
            );
            let (info, _) = parse_model_description(&md).unwrap();
            let note = info.missing_note("big");
            assert!(
                info.variable("big").is_none() && note.contains(why),
                "{note}"
            );
        }
    }

    #[test]
    fn integer_bounds_are_the_type_s_within_64_bits() {
        let (info, _) = parse_model_description(MD).unwrap();
        let b = |name: &str| {
            let v = info.variable(name).unwrap();
            (v.min, v.max)
        };
        assert_eq!(b("k"), (Some(0.0), Some(255.0)));
        assert_eq!(b("big"), (Some(i64::MIN as f64), Some(i64::MAX as f64)));
        // A UInt64 holds up to i64::MAX in drape: above is out of bounds, never wrapped.
        assert_eq!(b("n"), (Some(0.0), Some(i64::MAX as f64)));
    }

    #[test]
    fn fmi3_problems_and_model_exchange_only_are_reported() {
        let md = MD.replace(
            r#"<CoSimulation modelIdentifier="T" canGetAndSetFMUState="true"/>"#,
            r#"<ModelExchange modelIdentifier="T"/>"#,
        );
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems.contains(&FmuProblem::NotCoSimulation),
            "{problems:?}"
        );
        let md = MD.replace(r#"<Output valueReference="1"/>"#, "");
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems
                .iter()
                .any(|p| matches!(p, FmuProblem::Validation3(md3::Problem::Structure { .. }))),
            "{problems:?}"
        );
    }
}
