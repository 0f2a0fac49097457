//! The FMI 3.0 reader and checks on hand-written model descriptions.

use drape_fmi3::{Causality3, ModelDescription, Problem, ReadError, VariableType};

const MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="T" instantiationToken="{tok}" generationTool="hand">
  <CoSimulation modelIdentifier="T" canGetAndSetFMUState="true" canHandleVariableCommunicationStepSize="true"
      fixedInternalStepSize="1e-3" hasEventMode="true" providesIntermediateUpdate="true" vendor:x="1"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/><DisplayUnit name="ft" factor="3.280839895"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Position" unit="m"/>
    <EnumerationType name="Mode"><Item name="off" value="0"/><Item name="on" value="1"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="h" valueReference="1" causality="output" initial="exact" declaredType="Position" start="1">
      <Alias name="h_ft" displayUnit="ft"/>
      <Annotations><Annotation type="x"><deep><deeper/></deep></Annotation></Annotations>
    </Float64>
    <Float32 name="u" valueReference="2" causality="input" start="0.5"/>
    <Int8 name="i8" valueReference="3" causality="parameter" variability="fixed" start="-7"/>
    <UInt64 name="n" valueReference="4" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="a" valueReference="5" causality="parameter" variability="fixed" start="1 2 3">
      <Dimension valueReference="4"/>
    </Float64>
    <String name="s" valueReference="6" causality="parameter" variability="fixed"><Start value="hi there"/></String>
    <Enumeration name="mode" valueReference="7" causality="input" declaredType="Mode" start="1"/>
    <Binary name="b" valueReference="8" causality="parameter" variability="fixed"><Start value="0a0b"/></Binary>
    <Boolean name="flag" valueReference="9" causality="output"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="" dependenciesKind=""/>
    <Output valueReference="9" dependencies="2 7" dependenciesKind="dependent constant"/>
    <InitialUnknown valueReference="9" dependencies="2"/>
  </ModelStructure>
</fmiModelDescription>"#;

#[test]
fn reads_every_variable_type_dimension_alias_and_the_co_simulation_attributes() {
    let md = ModelDescription::from_text(MD).unwrap();
    assert_eq!(md.validate(), vec![]);
    assert_eq!(md.instantiation_token, "{tok}");
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.can_get_and_set_fmu_state && cs.has_event_mode && cs.provides_intermediate_update);
    assert_eq!(cs.fixed_internal_step_size, Some(1e-3));
    assert!(!cs.might_return_early_from_do_step);
    let types: Vec<VariableType> = md.model_variables.iter().map(|v| v.ty).collect();
    use VariableType as T;
    assert_eq!(
        types,
        [
            T::Float64,
            T::Float64,
            T::Float32,
            T::Int8,
            T::UInt64,
            T::Float64,
            T::String,
            T::Enumeration,
            T::Binary,
            T::Boolean
        ]
    );
    let h = &md.model_variables[1];
    assert_eq!(h.aliases[0].name, "h_ft");
    assert_eq!(h.aliases[0].display_unit.as_deref(), Some("ft"));
    assert_eq!(
        md.effective(h, |v| &v.unit, |t| &t.unit).as_deref(),
        Some("m")
    );
    let a = &md.model_variables[5];
    assert!(a.is_array());
    assert_eq!(a.dimensions[0].value_reference, Some(4));
    assert_eq!(
        a.start.as_deref(),
        Some(&["1".to_string(), "2".into(), "3".into()][..])
    );
    assert_eq!(
        md.model_variables[4].causality,
        Causality3::StructuralParameter
    );
    assert_eq!(
        md.model_variables[6].start.as_deref(),
        Some(&["hi there".to_string()][..])
    );
    // Default variability: continuous for floats, discrete for the others (FMI 3.0 §2.4.7.4).
    assert_eq!(
        md.model_variables[2].variability_or_default().name(),
        "continuous"
    );
    assert_eq!(
        md.model_variables[9].variability_or_default().name(),
        "discrete"
    );
    assert_eq!(md.items(&md.model_variables[7]).len(), 2);
    let out = &md.model_structure.outputs[1];
    assert_eq!(out.dependencies.as_deref(), Some(&[2, 7][..]));
    assert_eq!(md.model_structure.initial_unknowns.len(), 1);
}

fn problems(edit: impl Fn(&str) -> String) -> Vec<Problem> {
    ModelDescription::from_text(&edit(MD)).unwrap().validate()
}

#[test]
fn problems_name_the_rule_of_fmi_3() {
    let cases: [(&str, &str, &str); 9] = [
        (
            r#"valueReference="9" causality="output""#,
            r#"valueReference="3" causality="output""#,
            "value references are unique",
        ),
        (r#"start="-7""#, r#"start="300""#, "not a valid Int8"),
        (
            r#"<Int8 name="i8" valueReference="3" causality="parameter" variability="fixed""#,
            r#"<Int8 name="i8" valueReference="3" causality="local" variability="continuous""#,
            "cannot be continuous",
        ),
        (
            r#"causality="input" start="0.5""#,
            r#"causality="input""#,
            "has no start value",
        ),
        (
            r#"<Dimension valueReference="4"/>"#,
            r#"<Dimension valueReference="1"/>"#,
            "not a UInt64 scalar structural parameter",
        ),
        (
            r#"<Output valueReference="1" dependencies="" dependenciesKind=""/>"#,
            "",
            "is not listed as an <Output>",
        ),
        (
            r#"dependenciesKind="dependent constant""#,
            r#"dependenciesKind="dependent""#,
            "2 dependencies but 1 dependenciesKind",
        ),
        (
            r#"instantiationToken="{tok}""#,
            r#"instantiationToken="""#,
            "instantiationToken is empty",
        ),
        (
            r#"declaredType="Mode" start="1""#,
            r#"start="1""#,
            "has no declaredType",
        ),
    ];
    for (from, to, want) in cases {
        assert!(MD.contains(from), "{from}");
        let p = problems(|md| md.replace(from, to));
        let text: Vec<String> = p.iter().map(|p| p.to_string()).collect();
        assert!(
            text.iter()
                .any(|t| t.contains(want) && t.contains("(FMI 3.0 §")),
            "{want}: {text:?}"
        );
    }
    // An array's start values must fill its fixed dimensions.
    let p = problems(|md| {
        md.replace(
            r#"<Dimension valueReference="4"/>"#,
            r#"<Dimension start="2"/>"#,
        )
    });
    assert!(
        matches!(
            p[..],
            [Problem::StartCount {
                given: 3,
                expected: 2,
                ..
            }]
        ),
        "{p:?}"
    );
}

#[test]
fn other_versions_and_broken_xml_are_read_errors() {
    let v2 = MD.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="2.0""#);
    assert_eq!(
        ModelDescription::from_text(&v2),
        Err(ReadError::Version("2.0".into()))
    );
    assert!(matches!(
        ModelDescription::from_text("<fmiModelDescription fmiVersion=\"3.0\""),
        Err(ReadError::Xml(_))
    ));
    let bad = MD.replace(r#"valueReference="2""#, r#"valueReference="two""#);
    let e = ModelDescription::from_text(&bad).unwrap_err();
    assert!(e.to_string().contains("valueReference=\"two\""), "{e}");
}

#[test]
fn deep_nesting_is_refused_without_recursion() {
    let deep = format!(
        "<fmiModelDescription fmiVersion=\"3.0\">{}{}</fmiModelDescription>",
        "<x>".repeat(10_000),
        "</x>".repeat(10_000)
    );
    assert!(matches!(
        ModelDescription::from_text(&deep),
        Err(ReadError::TooDeep(_))
    ));
}

/// drape's own FMUs' FMI 3.0 model descriptions (written by the export kit) read without a
/// problem, every variable with a value reference of its own, and arrays only where drape declares them.
#[test]
fn drape_s_own_fmi3_model_descriptions_read_without_problems() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescriptions/fmi3");
    let mut n = 0;
    for name in [
        "Vehicle",
        "SensorSuite",
        "EstimatorController",
        "Planner",
        "PassThrough",
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.xml"))).unwrap();
        let md = ModelDescription::from_text(&text).unwrap();
        assert_eq!(md.validate(), vec![], "{name}");
        assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, name);
        // Arrays only where drape declares them (the profiles of the Planner and the
        // SensorSuite), each sized by a UInt64 structural parameter.
        let arrays: Vec<&str> = md
            .model_variables
            .iter()
            .filter(|v| v.is_array())
            .map(|v| v.name.as_str())
            .collect();
        let expected: &[&str] = match name {
            "Planner" => &["prior_map_x", "prior_map_depth"],
            "SensorSuite" => &["seafloor_x", "seafloor_depth"],
            _ => &[],
        };
        assert_eq!(arrays, expected, "{name}");
        n += md.model_variables.len();
    }
    assert!(n > 100, "{n} variables");
}
