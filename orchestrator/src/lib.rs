//! The drape co-simulation master.
