//! The drape co-simulation engine: FMU import, SSP systems, the master algorithm, observers,
//! result files, `drape compare` and `drape regress`. It knows no FMU: every variable it
//! touches is read from a model description or named in a system file.
//!
//! Running a system in memory:
//! ```no_run
//! use drape_engine::{LoadOptions, RunConfig, System};
//! let system = System::load("systems/auv_survey.ssd".as_ref(), &LoadOptions::from_env())?;
//! let config = RunConfig::default().set("planner.mode", "1").stop_time(1000.0);
//! let rec = system.run_in_memory(&config)?;
//! let z: &[f64] = rec.column("vehicle.z").unwrap();
//! # let _ = z;
//! # Ok::<(), drape_engine::Error>(())
//! ```
//! See `docs/orchestrator.md` for the stepping semantics and `docs/architecture.md` for what
//! each module may import (slave ← buffers ← master/observers ← system; no cycles).
pub mod arrays;
mod buffers;
pub mod compare;
pub mod fmu;
pub mod format;
pub mod graph;
pub mod master;
pub mod mock;
pub mod observer;
pub mod output;
pub mod probe;
pub mod regress;
pub mod set_file;
pub mod slave;
pub mod ssp;
pub mod system;
pub mod transform;

pub use master::{Algorithm, ComponentSetup, DiscardPolicy, Master, MasterOptions, SimError};
pub use observer::{CsvObserver, MemoryObserver, Observer, Outcome, Recording};
pub use slave::{Slave, SlaveError, Value};
pub use system::{ConfigError, Error, LoadOptions, RunConfig, System};
