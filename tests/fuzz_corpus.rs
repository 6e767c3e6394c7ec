//! Replays the committed fuzz corpus (`fuzz/corpus/scenario/`, `fuzz/seeds/`),
//! the bad corpus and the shipped scenarios through the fuzzed function, on
//! stable and without cargo-fuzz: any panic fails the test.

#[path = "../fuzz/src/check.rs"]
mod check;

use std::path::{Path, PathBuf};

fn files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

fn replay(dir: &str) -> usize {
    let list = files(dir);
    for path in &list {
        let data = std::fs::read(path).expect("readable input");
        eprintln!("{}", path.display());
        check::scenario(&data);
    }
    list.len()
}

#[test]
fn fuzz_corpus_replays_without_panic() {
    let n = replay("fuzz/corpus/scenario");
    assert!(n > 0, "the committed fuzz corpus is empty");
    assert!(replay("fuzz/seeds") > 0);
}

#[test]
fn bad_and_shipped_scenarios_replay_without_panic() {
    assert!(replay("tests/bad") >= 30);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut shipped = 0;
    for entry in std::fs::read_dir(root).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            let name = path.file_name().expect("a name").to_string_lossy();
            shipped += replay(&format!("scenarios/{name}"));
        }
    }
    assert!(shipped >= 5);
}
