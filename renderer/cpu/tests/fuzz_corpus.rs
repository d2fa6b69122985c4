//! Replays the scene fuzzer's committed corpus (fuzz/corpus/scene) and any crash reproducers
//! (fuzz/artifacts/scene) through the fuzz target's function, on stable, in every `cargo test`:
//! each input that ever found a bug stays a regression test.

use std::path::Path;

#[test]
fn every_corpus_input_parses_or_fails_cleanly() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let files = fuzz.join("files");
    let mut inputs = Vec::new();
    for dir in ["corpus/scene", "artifacts/scene"] {
        if let Ok(entries) = std::fs::read_dir(fuzz.join(dir)) {
            inputs.extend(entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    inputs.sort();
    assert!(inputs.len() >= 50, "the committed corpus has {} inputs", inputs.len());
    let mut failed = Vec::new();
    for path in &inputs {
        let data = std::fs::read(path).unwrap();
        if std::panic::catch_unwind(|| footprint_cpu::fuzz_scene(&data, &files)).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(failed.is_empty(), "{} of {} inputs panicked: {failed:?}", failed.len(), inputs.len());
}

/// The glTF importer's corpus (fuzz/corpus/gltf: files written by pygltflib, their damaged
/// variants and what the fuzzer grew from them) and crash reproducers (fuzz/artifacts/gltf).
#[test]
fn every_gltf_corpus_input_loads_or_fails_cleanly() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let files = fuzz.join("files");
    let mut inputs = Vec::new();
    for dir in ["corpus/gltf", "artifacts/gltf"] {
        if let Ok(entries) = std::fs::read_dir(fuzz.join(dir)) {
            inputs.extend(entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    inputs.sort();
    assert!(inputs.len() >= 10, "the committed glTF corpus has {} inputs", inputs.len());
    let mut failed = Vec::new();
    for path in &inputs {
        let data = std::fs::read(path).unwrap();
        if std::panic::catch_unwind(|| footprint_cpu::fuzz_gltf(&data, &files)).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(failed.is_empty(), "{} of {} inputs panicked: {failed:?}", failed.len(), inputs.len());
}
