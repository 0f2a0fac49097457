//! The survey science on top of the drape engine: post-processing of a recorded run
//! (`reduce`: VIGA correction, stencils, Butterworth, response estimation), the case study
//! and its sweeps (`survey`), the closed-loop check of a planned line (`flight`), the
//! gravimeter noise fit (`fit_snr`), and `drape plan`'s off-line plan of one line of a
//! bathymetry map (`line_plan`).
//!
//! It runs the shipped system through [`drape_engine::System`] like any host would, and
//! reads the world (seafloor, sources) through the world model's public API.
pub mod fit_snr;
pub mod flight;
pub mod line_plan;
pub mod reduce;
pub mod survey;
