//! # drape-fmi3: the FMI 3.0 C ABI
//!
//! The types of fmi3PlatformTypes.h and fmi3FunctionTypes.h, written in Rust, and
//! [`fmi3_functions!`](crate::fmi3_functions!), the one list of every function of
//! fmi3Functions.h from which the export kit's trait and exported symbols and the hosts'
//! function tables are generated (as drape-fmi2 does for FMI 2.0). No modelDescription
//! reader: drape reads FMI 2.0 FMUs only; the FMI 3.0 XML is written by drape-export.

pub mod abi;

pub use abi::Status3;
