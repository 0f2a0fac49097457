//! Fuzz arbitrary FMI call sequences against the export kit, through each of the four
//! FMUs linked in-process (the first byte picks the FMU).
#![no_main]

use drape_testhost::{in_process_api, sequence, Fmu};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let fmu = match which % 4 {
        0 => Fmu::in_process(in_process_api!(vehicle::VehicleFmu), drape_export::xml::model_description(&vehicle::TABLE)),
        1 => Fmu::in_process(in_process_api!(sensor_suite::SensorSuiteFmu), drape_export::xml::model_description(&sensor_suite::TABLE)),
        2 => Fmu::in_process(in_process_api!(estimator_controller::EstimatorControllerFmu), drape_export::xml::model_description(&estimator_controller::TABLE)),
        _ => Fmu::in_process(in_process_api!(planner::PlannerFmu), drape_export::xml::model_description(&planner::TABLE)),
    };
    if let Err(v) = sequence::run(&fmu, rest) {
        panic!("{}", v.0);
    }
});
