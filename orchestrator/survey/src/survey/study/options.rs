//! The options of a study.

use std::path::PathBuf;

use crate::survey::prior_map::PriorMapOverrides;
use crate::survey::runner::default_system_path;
use drape_engine::LoadOptions;

/// Options of a study (`drape study`).
#[derive(Clone, Debug)]
pub struct StudyOptions {
    pub scenario: String,
    pub seeds: u32,
    pub out_dir: PathBuf,
    pub system: PathBuf,
    pub load: LoadOptions,
    pub track_length: Option<f64>,
    /// Subset of [`SWEEPS`](super::kind::SWEEPS) (default all).
    pub sweeps: Option<Vec<String>>,
    /// Use only the first `values` values of each sweep (tiny CI version); None = all.
    pub max_values: Option<usize>,
    pub progress: bool,
    /// As [`crate::survey::SurveyOptions::interrupt`].
    pub interrupt: Option<drape_engine::output::Interrupt>,
    /// Overrides for every run (`--set`, `--set-file`), applied before each sweep's own.
    pub extra: Vec<(String, String)>,
    /// Overrides of the scenario's prior-map quality (`--map-*`), before the sweeps' own.
    pub prior_map: PriorMapOverrides,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            scenario: "magma_chamber".into(),
            seeds: 3,
            out_dir: PathBuf::from("results"),
            system: default_system_path(),
            load: LoadOptions::from_env(),
            track_length: None,
            sweeps: None,
            max_values: None,
            progress: true,
            interrupt: None,
            extra: Vec::new(),
            prior_map: PriorMapOverrides::default(),
        }
    }
}
