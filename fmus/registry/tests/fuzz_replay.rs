//! Replays the committed corpus of the `fmi_calls` fuzz target (fmus/export/fuzz) against
//! the four FMUs linked in-process, with the target's own dispatch (first byte = FMU), so
//! CI keeps every call sequence the fuzzer found interesting (including past hangs).

use drape_testhost::{sequence, Fmu};

fn fmus() -> [Fmu; 4] {
    [
        Fmu::of_model::<vehicle::VehicleFmu>(),
        Fmu::of_model::<sensor_suite::SensorSuiteFmu>(),
        Fmu::of_model::<estimator_controller::EstimatorControllerFmu>(),
        Fmu::of_model::<planner::PlannerFmu>(),
    ]
}

#[test]
fn fmi_call_corpus_replays_without_violations() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../export/fuzz/corpus/fmi_calls");
    let fmus = fmus();
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("corpus dir")
        .flatten()
        .collect();
    entries.sort_by_key(|e| e.file_name());
    assert!(entries.len() >= 20, "corpus too small: {}", entries.len());
    for e in entries {
        let data = std::fs::read(e.path()).expect("corpus file");
        let Some((&which, rest)) = data.split_first() else {
            continue;
        };
        if let Err(v) = sequence::run(&fmus[which as usize % 4], rest) {
            panic!("{}: {}", e.path().display(), v.0);
        }
    }
}
