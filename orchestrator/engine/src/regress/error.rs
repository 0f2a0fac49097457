//! Why a regression run could not be carried out (a case's failure is a verdict, not an error).

use std::path::PathBuf;

use crate::compare;

#[derive(Debug, thiserror::Error)]
pub enum RegressError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Refused by the bounded reader (FIFO, device, too large) or unreadable.
    #[error(transparent)]
    Input(#[from] crate::output::OutputError),
    #[error("{}: {what}: {message}", path.display())]
    Suite {
        path: PathBuf,
        what: String,
        message: String,
    },
    /// An output path that would overwrite an input or cannot be written.
    #[error("{option} {}: {message}", path.display())]
    Output {
        option: &'static str,
        path: PathBuf,
        message: String,
    },
    #[error("--filter {0:?} matches no case")]
    NoCase(String),
    #[error("cannot start the worker {}: {source}", exe.display())]
    Spawn {
        exe: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Compare(#[from] compare::CompareError),
}
