//! Fuzz arbitrary FMI call sequences against the export kit, through each of the four
//! FMUs linked in-process (the first byte picks the FMU).
#![no_main]

use drape_testhost::{sequence, Fmu};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let fmu = match which % 4 {
        0 => Fmu::of_model::<vehicle::VehicleFmu>(),
        1 => Fmu::of_model::<sensor_suite::SensorSuiteFmu>(),
        2 => Fmu::of_model::<estimator_controller::EstimatorControllerFmu>(),
        _ => Fmu::of_model::<planner::PlannerFmu>(),
    };
    if let Err(v) = sequence::run(&fmu, rest) {
        panic!("{}", v.0);
    }
});
