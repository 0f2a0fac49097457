//! drape: the CLI and one facade over the two library crates, so `drape::System`,
//! `drape::survey` and `drape::reduce` name the same items as `drape_engine` and
//! `drape_survey` do.
//!
//! - [`drape_engine`]: FMU import, SSP systems, the master, observers, compare/regress.
//! - [`drape_survey`]: reduce, the case study and its sweeps, the noise fit.
//!
//! ```no_run
//! use drape::{LoadOptions, RunConfig, System};
//! let system = System::load("systems/auv_survey.ssd".as_ref(), &LoadOptions::from_env())?;
//! let rec = system.run_in_memory(&RunConfig::default().stop_time(10.0))?;
//! # let _ = rec;
//! # Ok::<(), drape::Error>(())
//! ```
pub use drape_engine::*;
pub use drape_survey::{fit_snr, flight, line_plan, reduce, survey};
