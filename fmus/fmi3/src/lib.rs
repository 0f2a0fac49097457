//! # drape-fmi3: FMI 3.0, the C ABI and the model description
//!
//! [`abi`]: the types of fmi3PlatformTypes.h and fmi3FunctionTypes.h, written in Rust, and
//! [`fmi3_functions!`](crate::fmi3_functions!), the one list of every function of
//! fmi3Functions.h from which the export kit's trait and exported symbols and the hosts'
//! function tables are generated (as drape-fmi2 does for FMI 2.0).
//!
//! [`ModelDescription`]: an FMI 3.0 `modelDescription.xml` as data (every variable type,
//! `<Dimension>`s, `<Alias>`es, structural parameters, the CoSimulation attributes, the
//! ModelStructure by value reference), its reader (quick-xml, pure Rust, no global state)
//! and the standard's checks ([`Problem`], each citing its section of FMI 3.0). Units,
//! variability, initial and dependency kinds are drape-fmi2's types: FMI 3.0 kept them.

pub mod abi;
mod model;
mod read;
mod validate;

pub use abi::Status3;
pub use model::*;
pub use validate::{parses_as, Problem};

impl ModelDescription {
    /// Reads an FMI 3.0 model description from its text.
    pub fn from_text(text: &str) -> Result<ModelDescription, ReadError> {
        read::read(text)
    }

    /// Every problem with the rules of FMI 3.0 found (empty: valid).
    pub fn validate(&self) -> Vec<Problem> {
        validate::validate(self)
    }
}
