//! The FMUs this repository builds: crate, library file and variable table, and what is
//! generated from each table (modelDescription.xml, documentation/index.html). `cargo xtask`
//! runs the `drape-fmus` binary for these, so xtask itself links no FMU crate.

use drape_export::Table;

pub struct FmuCrate {
    /// Cargo package name.
    pub package: &'static str,
    /// File name of the cdylib cargo builds (lib<name>.so).
    pub lib_file: &'static str,
    /// Folder of the crate (its optional `resources/` is packaged).
    pub dir: &'static str,
    pub table: &'static Table,
}

pub fn fmus() -> Vec<FmuCrate> {
    vec![
        FmuCrate {
            package: "vehicle",
            lib_file: "libvehicle.so",
            dir: "fmus/vehicle",
            table: &vehicle::TABLE,
        },
        FmuCrate {
            package: "sensor-suite",
            lib_file: "libsensor_suite.so",
            dir: "fmus/sensor_suite",
            table: &sensor_suite::TABLE,
        },
        FmuCrate {
            package: "estimator-controller",
            lib_file: "libestimator_controller.so",
            dir: "fmus/estimator_controller",
            table: &estimator_controller::TABLE,
        },
        FmuCrate {
            package: "planner",
            lib_file: "libplanner.so",
            dir: "fmus/planner",
            table: &planner::TABLE,
        },
        // Benchmark FMU (master and FMI overhead); not part of the survey system.
        FmuCrate {
            package: "passthrough",
            lib_file: "libpassthrough.so",
            dir: "fmus/passthrough",
            table: &passthrough::TABLE,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The committed modelDescriptions/<Id>.xml (FMI 2.0) and modelDescriptions/fmi3/<Id>.xml
    /// (FMI 3.0) must equal what its table generates.
    #[test]
    fn committed_model_descriptions_match_their_tables() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut problems = Vec::new();
        for f in fmus() {
            f.table.validate().expect("table is valid");
            drape_export::xml3::check(f.table).expect("table numbers for FMI 3.0");
            let id = f.table.model_identifier;
            let dir = root.join("modelDescriptions");
            for (path, want) in [
                (
                    dir.join(format!("{id}.xml")),
                    drape_export::xml::model_description(f.table),
                ),
                (
                    dir.join("fmi3").join(format!("{id}.xml")),
                    drape_export::xml3::model_description(f.table),
                ),
            ] {
                match std::fs::read_to_string(&path) {
                    Ok(have) if have == want => {}
                    Ok(_) => problems.push(format!(
                        "{} differs from its variable table: run `cargo xtask xml`",
                        path.display()
                    )),
                    Err(e) => {
                        problems.push(format!("{}: {e}: run `cargo xtask xml`", path.display()))
                    }
                }
            }
        }
        assert!(problems.is_empty(), "{}", problems.join("\n"));
    }

    /// The FMI 3.0 token is the table's too, and not its FMI 2.0 GUID.
    #[test]
    fn instantiation_tokens_differ_from_the_guids() {
        for f in fmus() {
            let token = drape_export::xml3::instantiation_token(f.table);
            assert_ne!(token, drape_export::xml::guid(f.table));
            assert!(drape_export::xml3::model_description(f.table)
                .contains(&format!("instantiationToken=\"{token}\"")));
        }
    }
}
