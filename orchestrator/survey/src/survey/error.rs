//! The case study's error type, in a leaf module: every part of the survey uses it and
//! it uses none of them (but the prior map's and the flight spec's own errors, from other
//! leaves).

use std::path::PathBuf;

/// Everything that can go wrong in the case study.
#[derive(Debug, thiserror::Error)]
pub enum SurveyError {
    #[error("scenario: {0}")]
    Scenario(String),
    /// A prior-map quality parameter out of range (the error names it).
    #[error(transparent)]
    PriorMap(#[from] super::prior_map::PriorMapError),
    /// A closed-loop flight's spec refused (the error names the field).
    #[error(transparent)]
    Flight(#[from] crate::flight::error::FlightError),
    #[error("unknown scenario `{name}` (known: {known})")]
    UnknownScenario { name: String, known: String },
    #[error(transparent)]
    System(#[from] drape_engine::Error),
    #[error("{}: no connection {from} -> {to}, which the SensorSuite needs to reconstruct the acceleration inside each step (docs/sensor-suite.md); add it to the system file", system.display())]
    MissingConnection {
        system: PathBuf,
        from: String,
        to: String,
    },
    #[error("the system's `{component}.{name}` {why}")]
    MissingParameter {
        component: String,
        name: String,
        why: String,
    },
    #[error("the system has no enumeration variable `{component}.{variable}`")]
    NoEnumeration { component: String, variable: String },
    #[error("{label}: {source}")]
    Run {
        label: String,
        #[source]
        source: Box<drape_engine::Error>,
    },
    #[error("{label}: the recording has no column `{column}`")]
    MissingColumn { label: String, column: String },
    #[error("{label}: reduction: {source}")]
    Reduce {
        label: String,
        #[source]
        source: crate::reduce::ReduceError,
    },
    #[error("world {}: {message}", file.display())]
    World { file: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("figure {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    #[error("{0}")]
    Options(String),
    /// One run ended by a signal: stopped at a step boundary (`started`) or never begun.
    #[error("{label}: interrupted by {signal}")]
    RunInterrupted {
        label: String,
        signal: &'static str,
        started: bool,
    },
    /// A signal ended the survey or study before all its runs were done; nothing was
    /// written to its output directory.
    #[error("interrupted by {signal}: {completed} of {total} runs completed, {stopped} stopped at a step boundary, {not_started} not started")]
    Interrupted {
        signal: &'static str,
        completed: usize,
        stopped: usize,
        not_started: usize,
        total: usize,
    },
    #[error("{failed} of {total} runs failed; first: {first}")]
    Runs {
        failed: usize,
        total: usize,
        first: Box<SurveyError>,
    },
}
