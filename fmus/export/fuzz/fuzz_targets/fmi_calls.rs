//! Fuzz arbitrary FMI call sequences against the export kit (Vehicle FMU linked in-process).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let api = drape_testhost::in_process_api!(vehicle::fmu::fmi2);
    let fmu = drape_testhost::Fmu::in_process(api, drape_export::xml::model_description(&vehicle::TABLE));
    if let Err(v) = drape_testhost::sequence::run(&fmu, data) {
        panic!("{}", v.0);
    }
});
