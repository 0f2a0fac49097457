//! Replays the committed corpora of the parser fuzz targets (orchestrator/fuzz) so CI keeps
//! every input the fuzzers found interesting: each must parse or fail with an error, never panic.

use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "empty corpus {}", dir.display());
    v
}

fn texts(target: &str) -> impl Iterator<Item = (PathBuf, String)> {
    corpus(target).into_iter().filter_map(|p| {
        let bytes = std::fs::read(&p).ok()?;
        String::from_utf8(bytes).ok().map(|t| (p, t))
    })
}

#[test]
fn model_description_corpus() {
    let mut parsed = 0;
    for (_, t) in texts("model_description") {
        if drape::fmu::parse_model_description(&t).is_ok() {
            parsed += 1;
        }
    }
    assert!(parsed >= 5, "the seeds (our own XMLs) parse: {parsed}");
}

#[test]
fn ssp_corpus() {
    let base = Path::new("/nonexistent");
    for (_, t) in texts("ssp") {
        let _ = drape::ssp::parse_ssd_text(&base.join("SystemStructure.ssd"), &t, base);
    }
}

#[test]
fn scenario_corpus() {
    for (_, t) in texts("scenario") {
        for name in ["scenario.toml", "scenario.json"] {
            let _ = sensor_suite::model::scenario::Scenario::parse(&t, Path::new(name));
        }
    }
}
