//! What can be wrong with an FMU: its structural problems and why it could not be opened.

use std::path::PathBuf;

use super::unzip::UnzipError;
use crate::slave::{Space, VarType};
use drape_fmi2 as md2;

/// One structural problem of an FMU (all are listed by `drape check`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmuProblem {
    #[error("fmiVersion is {0:?}; drape imports FMI 2.0 and 3.0 only")]
    FmiVersion(String),
    #[error("no <CoSimulation> element: drape imports Co-Simulation FMUs only")]
    NotCoSimulation,
    #[error("the guid attribute is empty")]
    EmptyGuid,
    #[error("binary {expected} is missing (found: {})", if found.is_empty() { "no binaries at all".to_string() } else { found.join(", ") })]
    MissingBinary {
        expected: String,
        found: Vec<String>,
    },
    #[error("{space:?} value reference {vr} is used by {first:?} ({first_type}) and {second:?} ({second_type}); aliases must have the same base type (FMI 2.0 §2.2.7)")]
    AliasBaseType {
        space: Space,
        vr: u32,
        first: String,
        first_type: VarType,
        second: String,
        second_type: VarType,
    },
    #[error("alias set {} ({ty} value reference {vr}) has {} variables a master may set ({}); FMI 2.0 §2.2.7 allows a start value on one variable of an alias set only", names.join(", "), settable.len(), settable.join(", "))]
    AliasSettable {
        ty: VarType,
        vr: u32,
        names: Vec<String>,
        settable: Vec<String>,
    },
    #[error("alias set {} ({ty} value reference {vr}): {constant:?} is a constant but {other:?} is not, or has another start value; an alias of a constant is that constant (FMI 2.0 §2.2.7)", names.join(", "))]
    AliasConstant {
        ty: VarType,
        vr: u32,
        names: Vec<String>,
        constant: String,
        other: String,
    },
    #[error("variable {name:?}: start value {start:?} is not a valid {ty}")]
    BadStart {
        name: String,
        start: String,
        ty: VarType,
    },
    #[error(
        "ModelStructure/Outputs lists {listed} variables but the model has {declared} outputs"
    )]
    OutputsCount { listed: usize, declared: usize },
    #[error("ModelStructure/Outputs index {0} is not an output variable")]
    OutputsIndex(u32),
    #[error(transparent)]
    Validation(md2::Problem),
    #[error(transparent)]
    Validation3(drape_fmi3::Problem),
}

/// Why an FMU could not be opened or instantiated.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error(transparent)]
    Unzip(#[from] UnzipError),
    #[error("{path}: cannot create a temporary directory: {source}")]
    TempDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: modelDescription.xml is missing")]
    MissingModelDescription { path: PathBuf },
    #[error("{path}: modelDescription.xml: {detail}")]
    ModelDescription { path: PathBuf, detail: String },
    #[error("{path}: {} problem(s):\n  - {}", problems.len(), problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n  - "))]
    Invalid {
        path: PathBuf,
        problems: Vec<FmuProblem>,
    },
    #[error("{path}: this FMU was exported by PythonFMU and needs libpython loaded first, but none could be loaded (tried {}); set DRAPE_LIBPYTHON to the path of libpython3.x.so", tried.join(", "))]
    LibPython { path: PathBuf, tried: Vec<String> },
    #[error("{path}: cannot load {binary}: {detail}")]
    Load {
        path: PathBuf,
        binary: PathBuf,
        detail: String,
    },
    #[error("{path}: binary {binary} lacks the FMI function {symbol}")]
    MissingSymbol {
        path: PathBuf,
        binary: PathBuf,
        symbol: &'static str,
    },
    #[error("{path}: {function} returned NULL for instance {instance:?} (does the {} in modelDescription.xml match the binary?){}", if *function == "fmi2Instantiate" { "guid" } else { "instantiationToken" }, if messages.is_empty() { String::new() } else { format!("; FMU log: {}", messages.join(" | ")) })]
    Instantiate {
        function: &'static str,
        path: PathBuf,
        instance: String,
        messages: Vec<String>,
    },
    #[error("{path}: instance name {instance:?} contains a NUL byte")]
    BadInstanceName { path: PathBuf, instance: String },
    /// Setting structural parameters in FMI 3.0 Configuration Mode failed, or the arrays
    /// they size could not be sized.
    #[error("{path}: instance {instance:?}: structural parameters (Configuration Mode): {detail}")]
    Configure {
        path: PathBuf,
        instance: String,
        detail: String,
    },
}
