//! An FMI 3.0 model description as the master sees every model: [`ModelInfo`], the one data
//! model of both versions. Each FMI 3.0 number joins one of the engine's four spaces (Float32
//! and Float64 are Reals; Int8 … UInt64 Integers, carried as 32-bit values), `<Alias>`es are
//! local aliases of their variable, and what the engine cannot carry yet (arrays, Binary,
//! Clock, an integer start beyond 32 bits) is listed in [`ModelInfo::unsupported`] so that
//! naming it is refused with the reason.

use super::error::FmuProblem;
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
            i32::try_from(x).map(Value::Integer).map_err(|_| {
                format!("a {ty} whose start value {x} does not fit drape's 32-bit integers")
            })
        }
    }
}

/// Why a variable is left out of the engine's variables, if it is.
fn unsupported_reason(v: &md3::Variable) -> Option<String> {
    if v.is_array() {
        return Some(format!(
            "an FMI 3.0 array of {} dimension(s); drape does not support arrays yet",
            v.dimensions.len()
        ));
    }
    match v.ty {
        T::Binary => Some("a Binary variable; drape does not support Binary values yet".into()),
        T::Clock => Some("a Clock; drape does not use Event Mode".into()),
        _ => None,
    }
}

/// Declared bounds, with the type's applied, intersected with what the type and drape's
/// 32-bit integers can hold (so `--set u8=300` is refused as out of bounds).
fn bounds(md: &md3::ModelDescription, v: &md3::Variable) -> (Option<f64>, Option<f64>) {
    let num = |s: Option<String>| s.and_then(|t| t.trim().parse::<f64>().ok());
    let min = num(md.effective(v, |v| &v.min, |t| &t.min));
    let max = num(md.effective(v, |v| &v.max, |t| &t.max));
    match v.ty.integer_range() {
        Some((lo, hi)) if v.ty != T::Enumeration => {
            let lo = lo.max(i32::MIN.into()) as f64;
            let hi = hi.min(i32::MAX.into()) as f64;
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
        Some([s]) => Some(start(v.ty, s)?),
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
                .filter_map(|i| {
                    Some(EnumItem {
                        name: i.name.clone(),
                        value: i32::try_from(i.value).ok()?,
                        description: i.description.clone(),
                    })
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
    for v in &md.model_variables {
        match variable(md, v) {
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
    ModelInfo {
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
    fn fmi3_variables_join_the_engine_s_spaces_and_arrays_are_named_as_unsupported() {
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
        // Structural parameters are set in Configuration Mode only, which drape does not enter.
        assert!(!info.variable("n").unwrap().is_settable());
        // A Float32 start is the f32 the FMU holds.
        assert_eq!(
            info.variable("u").unwrap().start,
            Some(Value::Real(f64::from(0.1f32)))
        );
        assert!(info.variable("a").is_none());
        assert!(
            info.missing_note("a").contains("array"),
            "{}",
            info.missing_note("a")
        );
        assert!(
            info.missing_note("big").contains("32-bit"),
            "{}",
            info.missing_note("big")
        );
        assert_eq!(info.missing_note("nope"), "");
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
