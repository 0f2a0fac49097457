//! FMI 3.0 array parameters and their structural parameters in a variable table: the rules
//! `Table::validate` enforces, their FMI 3.0 XML, and that the FMI 2.0 XML and GUID do not
//! see them.

use drape_export::units::*;
use drape_export::{xml, xml3, DefaultExperiment, Shape, Table, TableError, Var};

const A: Var = Var::real(1, "a").input().start(0.0).unit(&M_PER_S2);
const B: Var = Var::real(2, "b").output().unit(&RAD);
const I: Var = Var::integer(1, "i").parameter().start_int(3);
const N: Var = Var::structural(1, "n").describe("number of nodes");
const XS: Var = Var::real_array(5, "xs", &N).unit(&M).describe("node x");
const DS: Var = Var::real_array(6, "ds", &N).unit(&M);

fn table(vars: &'static [Var]) -> Table {
    Table {
        model_identifier: "T",
        description: "test table",
        variables: vars,
        enum_types: &[],
        default_experiment: DefaultExperiment {
            start: 0.0,
            stop: 1.0,
            step: 0.1,
        },
        documentation: "",
    }
}

#[test]
fn arrays_and_structural_parameters_are_validated() {
    table(&[A, B, I, N, XS, DS])
        .validate()
        .expect("valid: the structural's vr 1 is its own space's, beside Real a and Integer i");
    const OTHER_N: Var = Var::structural(2, "m");
    const ORPHAN: Var = Var::real_array(7, "orphan", &OTHER_N);
    assert_eq!(
        table(&[N, XS, ORPHAN]).validate(),
        Err(TableError::LengthNotInTable {
            name: "orphan",
            len: "m"
        })
    );
    const BY_SCALAR: Var = Var::real_array(7, "by_scalar", &I);
    assert_eq!(
        table(&[I, BY_SCALAR]).validate(),
        Err(TableError::LengthNotStructural {
            name: "by_scalar",
            len: "i"
        })
    );
    assert!(matches!(
        table(&[A, N]).validate(),
        Err(TableError::BadStructural { name: "n", .. })
    ));
    const WITH_MIN: Var = Var::real_array(7, "with_min", &N).min(0.0);
    assert!(matches!(
        table(&[N, WITH_MIN]).validate(),
        Err(TableError::BadArray {
            name: "with_min",
            ..
        })
    ));
    const TUNABLE: Var = Var::real_array(7, "tun", &N).tunable();
    assert!(matches!(
        table(&[N, TUNABLE]).validate(),
        Err(TableError::BadArray { name: "tun", .. })
    ));
    const INT_ARRAY: Var = Var {
        shape: Shape::Array(&N),
        ..Var::integer(7, "ints").parameter()
    };
    assert!(matches!(
        table(&[N, INT_ARRAY]).validate(),
        Err(TableError::BadArray { name: "ints", .. })
    ));
    const N_UNIT: Var = Var::structural(1, "n").unit(&M);
    const XS_U: Var = Var::real_array(5, "xs", &N_UNIT);
    assert!(matches!(
        table(&[N_UNIT, XS_U]).validate(),
        Err(TableError::BadStructural { name: "n", .. })
    ));
    // An array's value reference is a Real one; two structurals share a space of their own.
    const XS_ON_A: Var = Var::real_array(1, "xs_on_a", &N);
    assert!(matches!(
        table(&[A, N, XS_ON_A]).validate(),
        Err(TableError::DuplicateVr {
            name: "xs_on_a",
            other: "a",
            ..
        })
    ));
    const N2: Var = Var::structural(1, "n2");
    const XS2: Var = Var::real_array(8, "xs2", &N2);
    assert!(matches!(
        table(&[N, XS, N2, XS2]).validate(),
        Err(TableError::DuplicateVr {
            name: "n2",
            space: "UInt64",
            ..
        })
    ));
    const SAME_NAME: Var = Var::real_array(8, "a", &N);
    assert_eq!(
        table(&[A, N, XS, SAME_NAME]).validate(),
        Err(TableError::DuplicateName("a"))
    );
}

#[test]
fn fmi3_xml_declares_the_array_and_its_length_and_fmi2_does_not_see_them() {
    let with = table(&[A, B, I, N, XS, DS]);
    let without = table(&[A, B, I]);
    with.validate().unwrap();
    assert_eq!(
        xml::model_description(&with),
        xml::model_description(&without),
        "FMI 2.0 XML (and so the GUID) unchanged by FMI 3.0-only variables"
    );
    assert_ne!(
        xml3::instantiation_token(&with),
        xml3::instantiation_token(&without)
    );
    let x = xml3::model_description(&with);
    assert_eq!(xml3::vr3(&N), xml3::STRUCTURAL_OFFSET + 1);
    assert!(
        x.contains(r#"<UInt64 name="n" valueReference="4000001" description="number of nodes" causality="structuralParameter" variability="fixed" start="0"/>"#),
        "{x}"
    );
    assert!(
        x.contains(
            r#"<Float64 name="xs" valueReference="5" description="node x" causality="parameter" variability="fixed" initial="exact" unit="m" start="">
      <Dimension valueReference="4000001"/>
    </Float64>"#
        ),
        "{x}"
    );
    assert_eq!(x.matches("<Dimension ").count(), 2);
    assert!(!x.contains("<InitialUnknown valueReference=\"4000001\""));
    let md = drape_fmi3::ModelDescription::from_text(&x).expect("reads");
    assert_eq!(md.validate(), vec![], "drape-fmi3's FMI 3.0 rules");
    let xs = md.model_variables.iter().find(|v| v.name == "xs").unwrap();
    assert!(xs.is_array());
    assert_eq!(xs.dimensions[0].value_reference, Some(4_000_001));
}
