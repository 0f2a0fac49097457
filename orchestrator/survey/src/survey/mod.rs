//! The case study (`docs/case-study.md`): the magma chamber of §VI (Table II,
//! Figs. 5 and 7) and the MEF cylinder of §II, run through the real FMUs.
//!
//! * [`scenario`]: embedded scenario definitions (`systems/scenarios/*.toml`).
//! * [`runner`]: one configuration (case, planner, estimator, gravimeter sampling, seed)
//!   through `systems/auv_survey.ssd` in memory, reduced by [`crate::reduce`].
//! * [`student`]: Student-t confidence intervals over seeds.
//! * [`report`]: `drape survey`: plan, run, compute, print. The survey is data first, then
//!   printers: [`plan`] makes the runs, [`result`] (with [`aggregate`] and [`summary`])
//!   computes one [`result::SurveyResult`] from them, and [`mod@print`] writes `summary.csv`,
//!   `summary.md` and the figures from it.
//! * [`plot`]: Fig. 5 and Fig. 7 (and the study's line plots) with plotters.
//! * [`scaleout`]: `drape survey --plan`, `drape task`, `drape survey --merge` (docs/scale-out.md).
//! * [`site`]: a surveyed line's map as the prior map, the map plus seeded detail as the
//!   truth (the closed-loop check of a planned line, [`crate::flight`]).
//! * [`mod@study`]: `drape study`: sweeps of timing offset, roughness, controller bandwidth and
//!   estimator gains.

pub mod aggregate;
pub mod batch;
pub mod cli;
pub mod error;
pub mod files;
mod finite;
pub mod plan;
pub mod plot;
pub mod print;
pub mod prior_map;
pub mod report;
pub mod result;
pub mod runner;
pub mod scaleout;
pub mod scenario;
pub mod sensors;
pub mod site;
pub mod student;
pub mod study;
pub mod summary;

#[cfg(test)]
mod tests;

pub use error::SurveyError;
pub use plan::SurveyOptions;
pub use report::{survey, SurveyOutput};
pub use runner::{RunResult, RunSpec, Survey};
pub use scenario::Scenario;
pub use sensors::SensorParams;
pub use study::{study, StudyOptions};
