//! An FMU's public interface as a host reads it: the generated modelDescription.xml parsed
//! back by drape-fmi2, not searched as text.

use drape_export::{Causality, Table};
use drape_fmi2::ModelDescription;

/// Asserts that `table` validates; that its modelDescription.xml reads back with drape-fmi2
/// and passes the standard's checks; that its Co-Simulation model identifier is
/// `identifier`; and that each `(name, causality)` is a variable with that causality.
/// Returns the model description for further checks.
pub fn assert_interface(
    table: &Table,
    identifier: &str,
    vars: &[(&str, Causality)],
) -> ModelDescription {
    if let Err(e) = table.validate() {
        panic!("{identifier}: invalid table: {e}");
    }
    let xml = drape_export::xml::model_description(table);
    let md = ModelDescription::from_text(&xml)
        .unwrap_or_else(|e| panic!("{identifier}: the generated XML does not read back: {e}"));
    let problems = md.validate();
    assert!(problems.is_empty(), "{identifier}: {problems:?}");
    let cs = md.co_simulation.as_ref();
    assert_eq!(cs.map(|c| c.model_identifier.as_str()), Some(identifier));
    for (name, causality) in vars {
        let v = md
            .model_variables
            .iter()
            .find(|v| v.name == *name)
            .unwrap_or_else(|| panic!("{identifier}: no variable {name}"));
        assert_eq!(v.causality, *causality, "{identifier}.{name}");
    }
    md
}
