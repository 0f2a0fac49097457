//! modelDescription.xml and GUID generation from a [`Table`] (FMI 2.0, Co-Simulation).
//!
//! The GUID is the SHA-256 of the XML generated with an empty guid attribute, so it
//! changes whenever anything in the table (or in this generator) changes.

use crate::table::{Causality, Dep, Initial, Start, Table, Var, VarType};
use crate::units::Unit;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use sha2::{Digest, Sha256};

/// Log category of expected limit events (saturation, planner fallbacks): status fmi2OK.
pub const LOG_LIMITS: &str = "logLimits";

/// The log categories every drape FMU declares (FMI 2.0 §2.2.4 standard names, plus
/// `logLimits`).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Initialization, termination and model events",
    ),
    (
        LOG_LIMITS,
        "Expected limits of normal control (thrust saturation, planner envelope fallback, safety climb, setpoint clamp); the call returns fmi2OK",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusDiscard", "Calls that return fmi2Discard"),
    ("logStatusError", "Calls that return fmi2Error"),
    ("logStatusFatal", "Calls that return fmi2Fatal"),
    ("logCalls", "Every FMI function call (verbose)"),
];

pub(crate) fn fmt_real(x: f64) -> String {
    // Rust's Display is the shortest string that round-trips.
    format!("{x}")
}

/// The units of `vars` (a table's FMI 2.0 or FMI 3.0 view), by name.
pub(crate) fn units_used<'a>(vars: impl Iterator<Item = &'a Var>) -> Vec<&'static Unit> {
    let mut out: Vec<&'static Unit> = Vec::new();
    for v in vars {
        if let Some(u) = v.unit {
            if !out.iter().any(|o| o.name == u.name) {
                out.push(u);
            }
        }
    }
    out.sort_by_key(|u| u.name);
    out
}

pub(crate) type W = Writer<Vec<u8>>;

pub(crate) fn start(w: &mut W, name: &str, attrs: &[(&str, String)]) {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    // Writing to a Vec cannot fail.
    let _ = w.write_event(Event::Start(e));
}

pub(crate) fn empty(w: &mut W, name: &str, attrs: &[(&str, String)]) {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    let _ = w.write_event(Event::Empty(e));
}

pub(crate) fn end(w: &mut W, name: &str) {
    let _ = w.write_event(Event::End(BytesEnd::new(name)));
}

/// The variable's own attributes (name … initial), with value reference `vr` (FMI 2.0's per
/// type, FMI 3.0's unique across types).
pub(crate) fn var_attrs(v: &Var, vr: u32) -> Vec<(&'static str, String)> {
    let mut a = vec![
        ("name", v.name.to_string()),
        ("valueReference", vr.to_string()),
    ];
    if !v.description.is_empty() {
        a.push(("description", v.description.to_string()));
    }
    a.push(("causality", v.causality.name().to_string()));
    a.push(("variability", v.variability.name().to_string()));
    // `initial` is written where the spec allows a choice; inputs never carry it.
    if let Some(i) = v.initial {
        if v.causality != Causality::Input {
            a.push(("initial", i.name().to_string()));
        }
    }
    a
}

/// The type's attributes (declaredType, unit, displayUnit, min, max, start).
pub(crate) fn type_attrs(v: &Var) -> Vec<(&'static str, String)> {
    let mut a = Vec::new();
    if let VarType::Enumeration(e) = v.ty {
        a.push(("declaredType", e.name.to_string()));
    }
    if let Some(u) = v.unit {
        a.push(("unit", u.name.to_string()));
        if let Some(d) = v.display_unit.or_else(|| u.default_display()) {
            a.push(("displayUnit", d.to_string()));
        }
    }
    if let Some(m) = v.min {
        a.push(("min", fmt_real(m)));
    }
    if let Some(m) = v.max {
        a.push(("max", fmt_real(m)));
    }
    match v.start {
        Start::None => {}
        Start::Real(x) => a.push(("start", fmt_real(x))),
        Start::Integer(i) => a.push(("start", i.to_string())),
        Start::Boolean(b) => a.push(("start", b.to_string())),
        Start::String(s) => a.push(("start", s.to_string())),
    }
    a
}

fn type_element(v: &Var) -> &'static str {
    v.ty.base().name()
}

/// `<UnitDefinitions>` of `units` (the same element in FMI 2.0 and 3.0).
pub(crate) fn unit_definitions(w: &mut W, units: Vec<&'static Unit>) {
    if !units.is_empty() {
        start(w, "UnitDefinitions", &[]);
        for u in units {
            start(w, "Unit", &[("name", u.name.into())]);
            let mut base = Vec::new();
            for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
                if e != 0 {
                    base.push((k, e.to_string()));
                }
            }
            empty(w, "BaseUnit", &base);
            for d in u.display {
                let mut a = vec![("name", d.name.to_string()), ("factor", fmt_real(d.factor))];
                if d.offset != 0.0 {
                    a.push(("offset", fmt_real(d.offset)));
                }
                empty(w, "DisplayUnit", &a);
            }
            end(w, "Unit");
        }
        end(w, "UnitDefinitions");
    }
}

/// `index`, `dependencies` (ascending indices) and `dependenciesKind` of one Unknown. Both
/// lists are always written: an absent `dependencies` means "depends on every known" in
/// FMI 2.0, which makes masters see algebraic loops that do not exist.
fn unknown_attrs(table: &Table, index: usize, deps: &[Dep]) -> Vec<(&'static str, String)> {
    let mut d: Vec<(usize, &'static str)> = deps
        .iter()
        .filter_map(|d| table.index_of(d.on).map(|i| (i, d.kind.as_str())))
        .collect();
    d.sort_unstable();
    let join = |f: &dyn Fn(&(usize, &str)) -> String| d.iter().map(f).collect::<Vec<_>>().join(" ");
    vec![
        ("index", index.to_string()),
        ("dependencies", join(&|(i, _)| i.to_string())),
        ("dependenciesKind", join(&|(_, k)| k.to_string())),
    ]
}

fn generate_with_guid(table: &Table, guid: &str) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let _ = w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    start(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0".into()),
            ("modelName", table.model_identifier.into()),
            ("guid", guid.into()),
            ("description", table.description.into()),
            ("author", "drape developers".into()),
            ("version", env!("CARGO_PKG_VERSION").into()),
            ("license", "MIT OR Apache-2.0".into()),
            (
                "generationTool",
                concat!("drape-export ", env!("CARGO_PKG_VERSION")).into(),
            ),
            ("variableNamingConvention", "structured".into()),
            ("numberOfEventIndicators", "0".into()),
        ],
    );
    empty(
        &mut w,
        "CoSimulation",
        &[
            ("modelIdentifier", table.model_identifier.into()),
            ("needsExecutionTool", "false".into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("canInterpolateInputs", "false".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("canRunAsynchronuously", "false".into()),
            ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
            ("canNotUseMemoryManagementFunctions", "true".into()),
            ("canGetAndSetFMUstate", "true".into()),
            ("canSerializeFMUstate", "true".into()),
            ("providesDirectionalDerivative", "false".into()),
        ],
    );
    unit_definitions(&mut w, units_used(table.all_variables()));
    if !table.enum_types.is_empty() {
        start(&mut w, "TypeDefinitions", &[]);
        for e in table.enum_types {
            let mut a = vec![("name", e.name.to_string())];
            if !e.description.is_empty() {
                a.push(("description", e.description.to_string()));
            }
            start(&mut w, "SimpleType", &a);
            start(&mut w, "Enumeration", &[]);
            for (i, (n, d)) in e.items.iter().enumerate() {
                let mut a = vec![("name", n.to_string()), ("value", (i + 1).to_string())];
                if !d.is_empty() {
                    a.push(("description", d.to_string()));
                }
                empty(&mut w, "Item", &a);
            }
            end(&mut w, "Enumeration");
            end(&mut w, "SimpleType");
        }
        end(&mut w, "TypeDefinitions");
    }
    start(&mut w, "LogCategories", &[]);
    for (n, d) in LOG_CATEGORIES {
        empty(
            &mut w,
            "Category",
            &[("name", n.to_string()), ("description", d.to_string())],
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
    for v in table.all_variables() {
        start(&mut w, "ScalarVariable", &var_attrs(v, v.vr));
        empty(&mut w, type_element(v), &type_attrs(v));
        end(&mut w, "ScalarVariable");
    }
    end(&mut w, "ModelVariables");
    start(&mut w, "ModelStructure", &[]);
    let indexed: Vec<(usize, &Var)> = table
        .all_variables()
        .enumerate()
        .map(|(i, v)| (i + 1, v))
        .collect();
    let outputs: Vec<_> = indexed
        .iter()
        .filter(|(_, v)| v.causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        start(&mut w, "Outputs", &[]);
        for (i, v) in &outputs {
            empty(&mut w, "Unknown", &unknown_attrs(table, *i, v.output_deps));
        }
        end(&mut w, "Outputs");
    }
    let initial: Vec<_> = indexed
        .iter()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .collect();
    if !initial.is_empty() {
        start(&mut w, "InitialUnknowns", &[]);
        for (i, v) in &initial {
            empty(&mut w, "Unknown", &unknown_attrs(table, *i, v.initial_deps));
        }
        end(&mut w, "InitialUnknowns");
    }
    end(&mut w, "ModelStructure");
    end(&mut w, "fmiModelDescription");
    let mut s = String::from_utf8(w.into_inner()).unwrap_or_default();
    s.push('\n');
    s
}

/// The GUID of a table: SHA-256 of its XML (generated with an empty guid), as `{8-4-4-4-12}`.
pub fn guid(table: &Table) -> String {
    guid_format(&generate_with_guid(table, ""))
}

/// The first 16 bytes of the SHA-256 of `xml` as `{8-4-4-4-12}` hex.
pub(crate) fn guid_format(xml: &str) -> String {
    let h = Sha256::digest(xml.as_bytes());
    let x: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// The complete modelDescription.xml of a table.
pub fn model_description(table: &Table) -> String {
    generate_with_guid(table, &guid(table))
}
