//! Replays every committed fuzz corpus (`fuzz/corpus/TARGET/*`) through the function its fuzz
//! target calls, so the normal test suite keeps each input that once found a bug (or reached new
//! code) working, on stable and without libFuzzer.

use std::panic::{catch_unwind, AssertUnwindSafe};

use penumbra_fuzz_harness::{corpus_dir, TARGETS};

fn replay(target: &str) {
    let (_, run) = TARGETS
        .iter()
        .find(|(name, _)| *name == target)
        .expect("a target of that name");
    let dir = corpus_dir(target);
    let mut inputs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e}; every target has a committed corpus",
                dir.display()
            )
        })
        .map(|entry| entry.expect("a readable directory entry").path())
        .filter(|path| path.is_file())
        .collect();
    inputs.sort();
    assert!(
        inputs.len() >= 3,
        "{}: only {} inputs; seed the corpus (docs/reliability.md)",
        dir.display(),
        inputs.len()
    );
    let mut failed = Vec::new();
    for path in &inputs {
        let data = std::fs::read(path).expect("a readable corpus file");
        if catch_unwind(AssertUnwindSafe(|| run(&data))).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} `{target}` corpus inputs panic (messages above): {}",
        failed.len(),
        inputs.len(),
        failed.join(", ")
    );
}

#[test]
fn scene_corpus() {
    replay("scene");
}

#[test]
fn shader_corpus() {
    replay("shader");
}

#[test]
fn graph_corpus() {
    replay("graph");
}

#[test]
fn gltf_corpus() {
    replay("gltf");
}

#[test]
fn unity_corpus() {
    replay("unity");
}

#[test]
fn editor_request_corpus() {
    replay("editor_request");
}
