//! The FMI 3.0 modelDescription.xml and instantiation token of a [`Table`], and the FMI 3.0
//! value references of its variables.
//!
//! The same table as the FMI 2.0 XML ([`crate::xml`]): names, units, starts, descriptions,
//! dependencies all come from the one `Var` each. What FMI 3.0 needs and 2.0 does not is
//! derived here, never declared twice:
//! * value references unique across all types: FMI 2.0 numbers each type's variables on its
//!   own (Real 1 and Enumeration 1 coexist), so a variable's FMI 3.0 value reference is
//!   [`vr3`] = its type space's offset + its FMI 2.0 value reference (Reals keep theirs);
//! * the one `causality="independent"` variable FMI 3.0 requires, `time`, at [`TIME_VR`];
//! * FMI 3.0 types: Real → Float64, Integer → Int32, Enumeration → Enumeration (Int64 in the
//!   C API), Boolean, String;
//! * what only FMI 3.0 has ([`crate::table::Shape`]): a structural parameter is a
//!   `<UInt64 causality="structuralParameter" variability="fixed" start="0">` whose value
//!   reference is in a fifth space, [`STRUCTURAL_OFFSET`] + its table value reference; an
//!   array is a `<Float64>` fixed parameter (a Real value reference, unique among the Reals)
//!   with an empty start (its length starts at 0) and a `<Dimension valueReference>` naming
//!   its structural parameter. Neither is an unknown of the ModelStructure (FMI 3.0 lists
//!   outputs, derivatives, event indicators and calculated parameters there).
//!
//! The instantiation token is the SHA-256 of the XML written with an empty token, like the
//! FMI 2.0 GUID; the two XMLs differ, so token and GUID differ.

use crate::table::{Causality, Dep, Initial, Shape, Space, Start, Table, Var, VarType};
use crate::xml::{self, empty, end, fmt_real, start, unit_definitions, units_used, W};
use crate::xml::{guid_format, LOG_CATEGORIES};
use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

/// The value reference of `time`, the independent variable the kit adds to every FMU.
pub const TIME_VR: u32 = 0;

/// FMI 3.0 value references of one type space are `SPACE_STRIDE · k + vr` (k: Real 0,
/// Integer and Enumeration 1, Boolean 2, String 3, UInt64 structural parameters 4); every
/// table value reference is below it ([`check`]).
pub const SPACE_STRIDE: u32 = 1_000_000;

/// The offset of the FMI 3.0 structural parameters' value references (k = 4).
pub const STRUCTURAL_OFFSET: u32 = 4 * SPACE_STRIDE;

const SPACES: [Space; 4] = [Space::Real, Space::Integer, Space::Boolean, Space::String];

fn space_offset(space: Space) -> u32 {
    match space {
        Space::Real => 0,
        Space::Integer => SPACE_STRIDE,
        Space::Boolean => 2 * SPACE_STRIDE,
        Space::String => 3 * SPACE_STRIDE,
    }
}

/// The FMI 3.0 value reference of `v`.
pub fn vr3(v: &Var) -> u32 {
    match v.shape {
        Shape::Structural => STRUCTURAL_OFFSET + v.vr,
        _ => space_offset(v.space()) + v.vr,
    }
}

/// The table value reference of a structural parameter behind an FMI 3.0 one, if in its space.
pub fn structural_from_vr3(vr: u32) -> Option<u32> {
    (vr / SPACE_STRIDE == 4).then_some(vr % SPACE_STRIDE)
}

/// The type space and FMI 2.0 value reference behind an FMI 3.0 value reference (`None` for
/// one outside every space; whether a variable has it is the table's business).
pub fn from_vr3(vr: u32) -> Option<(Space, u32)> {
    let space = *SPACES.get((vr / SPACE_STRIDE) as usize)?;
    Some((space, vr % SPACE_STRIDE))
}

/// Whether the FMI 3.0 numbering works for `table`: every value reference below
/// [`SPACE_STRIDE`], none on [`TIME_VR`], and no variable called `time`.
pub fn check(table: &Table) -> Result<(), String> {
    for v in table.fmi3_variables() {
        if v.vr >= SPACE_STRIDE {
            return Err(format!(
                "variable `{}`: value reference {} is not below {SPACE_STRIDE} (the FMI 3.0 numbering)",
                v.name, v.vr
            ));
        }
        if vr3(v) == TIME_VR || v.name == "time" {
            return Err(format!(
                "variable `{}` (value reference {}) takes the place of the FMI 3.0 independent variable `time`",
                v.name, v.vr
            ));
        }
    }
    Ok(())
}

/// The FMI 3.0 element name of `v` (`Float64`, `Int32`, `UInt64` for a structural parameter…).
pub(crate) fn element(v: &Var) -> &'static str {
    if v.shape == Shape::Structural {
        return "UInt64";
    }
    match v.ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration(_) => "Enumeration",
    }
}

/// FMI 2.0's variable and type attributes on one element, with the FMI 3.0 value reference;
/// a String's start is a child element here (`variable`), not an attribute.
fn var_attrs(v: &Var) -> Vec<(&'static str, String)> {
    if v.shape == Shape::Structural {
        let mut a = vec![
            ("name", v.name.to_string()),
            ("valueReference", vr3(v).to_string()),
        ];
        if !v.description.is_empty() {
            a.push(("description", v.description.to_string()));
        }
        a.push(("causality", "structuralParameter".into()));
        a.push(("variability", "fixed".into()));
        a.push(("start", "0".into()));
        return a;
    }
    let mut a = xml::var_attrs(v, vr3(v));
    let string_start = matches!(v.start, Start::String(_));
    a.extend(
        xml::type_attrs(v)
            .into_iter()
            .filter(|(k, _)| !(string_start && *k == "start")),
    );
    a
}

fn variable(w: &mut W, v: &Var) {
    if let Shape::Array(len) = v.shape {
        // initial="exact" needs a start: the empty list, the length's start being 0.
        let mut a = var_attrs(v);
        a.push(("start", String::new()));
        start(w, element(v), &a);
        empty(w, "Dimension", &[("valueReference", vr3(len).to_string())]);
        end(w, element(v));
    } else if let Start::String(s) = v.start {
        start(w, element(v), &var_attrs(v));
        empty(w, "Start", &[("value", s.to_string())]);
        end(w, element(v));
    } else {
        empty(w, element(v), &var_attrs(v));
    }
}

/// `valueReference`, `dependencies` (FMI 3.0 value references, ascending) and
/// `dependenciesKind` of one unknown; both lists always written, as in FMI 2.0 (absent means
/// "depends on every known").
fn unknown_attrs(v: &Var, deps: &[Dep]) -> Vec<(&'static str, String)> {
    let mut d: Vec<(u32, &'static str)> =
        deps.iter().map(|d| (vr3(d.on), d.kind.as_str())).collect();
    d.sort_unstable();
    let vrs: Vec<String> = d.iter().map(|(r, _)| r.to_string()).collect();
    let kinds: Vec<&str> = d.iter().map(|(_, k)| *k).collect();
    vec![
        ("valueReference", vr3(v).to_string()),
        ("dependencies", vrs.join(" ")),
        ("dependenciesKind", kinds.join(" ")),
    ]
}

fn header(w: &mut W, table: &Table, token: &str) {
    let _ = w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    start(
        w,
        "fmiModelDescription",
        &[
            ("fmiVersion", "3.0".into()),
            ("modelName", table.model_identifier.into()),
            ("instantiationToken", token.into()),
            ("description", table.description.into()),
            ("author", "drape developers".into()),
            ("version", env!("CARGO_PKG_VERSION").into()),
            ("license", "MIT OR Apache-2.0".into()),
            (
                "generationTool",
                concat!("drape-export ", env!("CARGO_PKG_VERSION")).into(),
            ),
            ("variableNamingConvention", "structured".into()),
        ],
    );
    empty(
        w,
        "CoSimulation",
        &[
            ("modelIdentifier", table.model_identifier.into()),
            ("needsExecutionTool", "false".into()),
            ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
            ("canGetAndSetFMUState", "true".into()),
            ("canSerializeFMUState", "true".into()),
            ("providesDirectionalDerivatives", "false".into()),
            ("providesAdjointDerivatives", "false".into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("providesIntermediateUpdate", "false".into()),
            ("mightReturnEarlyFromDoStep", "false".into()),
            ("hasEventMode", "false".into()),
        ],
    );
}

fn type_definitions(w: &mut W, table: &Table) {
    if table.enum_types.is_empty() {
        return;
    }
    start(w, "TypeDefinitions", &[]);
    for e in table.enum_types {
        let mut a = vec![("name", e.name.to_string())];
        if !e.description.is_empty() {
            a.push(("description", e.description.to_string()));
        }
        start(w, "EnumerationType", &a);
        for (i, (n, d)) in e.items.iter().enumerate() {
            let mut a = vec![("name", n.to_string()), ("value", (i + 1).to_string())];
            if !d.is_empty() {
                a.push(("description", d.to_string()));
            }
            empty(w, "Item", &a);
        }
        end(w, "EnumerationType");
    }
    end(w, "TypeDefinitions");
}

fn model_structure(w: &mut W, table: &Table) {
    start(w, "ModelStructure", &[]);
    let vars: Vec<&Var> = table.fmi3_variables().collect();
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        empty(w, "Output", &unknown_attrs(v, v.output_deps));
    }
    let initial = vars.iter().filter(|v| {
        (v.causality == Causality::Output
            && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
            || v.causality == Causality::CalculatedParameter
    });
    for v in initial {
        empty(w, "InitialUnknown", &unknown_attrs(v, v.initial_deps));
    }
    end(w, "ModelStructure");
}

fn generate_with_token(table: &Table, token: &str) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    header(&mut w, table, token);
    unit_definitions(&mut w, units_used(table.fmi3_variables()));
    type_definitions(&mut w, table);
    start(&mut w, "LogCategories", &[]);
    for (n, d) in LOG_CATEGORIES {
        let d = d.replace("fmi2", "fmi3");
        empty(
            &mut w,
            "Category",
            &[("name", n.to_string()), ("description", d)],
        );
    }
    end(&mut w, "LogCategories");
    let de = table.default_experiment;
    empty(
        &mut w,
        "DefaultExperiment",
        &[
            ("startTime", fmt_real(de.start)),
            ("stopTime", fmt_real(de.stop)),
            ("stepSize", fmt_real(de.step)),
        ],
    );
    start(&mut w, "ModelVariables", &[]);
    empty(
        &mut w,
        "Float64",
        &[
            ("name", "time".into()),
            ("valueReference", TIME_VR.to_string()),
            ("description", "Simulation time".into()),
            ("causality", "independent".into()),
            ("variability", "continuous".into()),
        ],
    );
    for v in table.fmi3_variables() {
        variable(&mut w, v);
    }
    end(&mut w, "ModelVariables");
    model_structure(&mut w, table);
    end(&mut w, "fmiModelDescription");
    let mut s = String::from_utf8(w.into_inner()).unwrap_or_default();
    s.push('\n');
    s
}

/// The instantiation token of a table: SHA-256 of its FMI 3.0 XML (generated with an empty
/// token), as `{8-4-4-4-12}`.
pub fn instantiation_token(table: &Table) -> String {
    guid_format(&generate_with_token(table, ""))
}

/// The complete FMI 3.0 modelDescription.xml of a table.
pub fn model_description(table: &Table) -> String {
    generate_with_token(table, &instantiation_token(table))
}
