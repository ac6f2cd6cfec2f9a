//! Replays the fuzzers' saved inputs (fuzz/corpus/) as regression tests.

use std::path::Path;

use satcons_core::fuzzing;

fn replay(target: &str, run: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).expect("corpus folder") {
        let path = entry.expect("entry").path();
        run(&std::fs::read(&path).expect("readable"));
        count += 1;
    }
    assert!(count > 0, "no corpus in {}", dir.display());
}

#[test]
fn scenario_corpus() {
    replay("scenario", fuzzing::scenario);
}

#[test]
fn graph_and_run_corpus() {
    replay("graph_and_run", fuzzing::graph_and_run);
}
