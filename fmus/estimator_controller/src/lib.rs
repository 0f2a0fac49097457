//! EstimatorController: the paper's state estimator (eqs 12-15) and PD depth controller
//! (eq 9). [`model`] is the pure model, [`design`] the gain design behind its defaults.

pub mod design;
pub mod fmu;
pub mod model;

pub use fmu::{EstimatorControllerFmu, TABLE};
