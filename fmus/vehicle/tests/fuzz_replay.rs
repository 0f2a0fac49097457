//! Replays the committed corpus of the `fmi_calls` fuzz target (fmus/export/fuzz) against
//! the in-process Vehicle FMU, so CI keeps every sequence the fuzzer found interesting.

#[test]
fn fmi_call_corpus_replays_without_violations() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../export/fuzz/corpus/fmi_calls");
    let api = drape_testhost::in_process_api!(vehicle::fmu::fmi2);
    let fmu =
        drape_testhost::Fmu::in_process(api, drape_export::xml::model_description(&vehicle::TABLE));
    let mut n = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("corpus dir")
        .flatten()
        .collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let data = std::fs::read(e.path()).expect("corpus file");
        if let Err(v) = drape_testhost::sequence::run(&fmu, &data) {
            panic!("{}: {}", e.path().display(), v.0);
        }
        n += 1;
    }
    assert!(n >= 20, "corpus too small: {n}");
}
