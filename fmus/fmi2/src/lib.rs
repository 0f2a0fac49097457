//! FMI 2.0 `modelDescription.xml`: the data model, a reader for all of it, and the checks of
//! the standard that drape reports (`drape check`).
//!
//! Read: the root attributes, `ModelExchange`/`CoSimulation` with every capability flag,
//! `UnitDefinitions` (base-unit exponents, factor/offset, display units), every `SimpleType`
//! of `TypeDefinitions` with its attributes and enumeration `Item`s, `LogCategories`,
//! `DefaultExperiment`, `ModelVariables` and `ModelStructure` (Outputs, Derivatives,
//! InitialUnknowns with dependencies and dependenciesKind). `VendorAnnotations` and variable
//! `Annotations` are skipped whatever they contain.
//!
//! Attributes keep what the file says ([`TypeAttributes`]); [`ModelDescription::effective`]
//! applies a variable's `declaredType` (the variable's own attributes win, FMI 2.0 §2.2.7).
//! The reader is pure Rust (quick-xml + serde) with no global state: safe from any thread.
//!
//! [`abi`] is the C side of the same standard: the FMI 2.0 Co-Simulation types and the one
//! list of its functions, from which the export kit and the hosts generate theirs.

pub mod abi;
mod model;
mod names;
mod raw;
mod validate;

pub use abi::Status;
pub use model::*;
pub use names::check_structured_name;
pub use validate::{Problem, Warning};

/// The reader and the checks: the data model itself knows neither.
impl ModelDescription {
    /// Reads a model description from its text.
    pub fn from_text(text: &str) -> Result<ModelDescription, ReadError> {
        raw::read(text)
    }

    /// Every problem with the rules of FMI 2.0 found (empty: valid).
    pub fn validate(&self) -> Vec<Problem> {
        validate::validate(self)
    }

    /// What FMI 2.0 asks for and this description leaves out, where a master can still
    /// proceed by assuming the conservative case (no problem: the FMU is valid to run).
    pub fn warnings(&self) -> Vec<Warning> {
        validate::warnings(self)
    }
}
