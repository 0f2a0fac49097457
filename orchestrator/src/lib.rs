//! The drape co-simulation master: FMU import, SSP systems, stepping, observers,
//! post-processing (`reduce`) and the case study.
pub mod reduce;
