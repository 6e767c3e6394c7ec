//! The function fuzzed by `fuzz_targets/scenario.rs` and replayed over the
//! committed corpus by the main crate's `tests/fuzz_corpus.rs`.

use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{run_all, Keep};

/// The most integration steps, summed over the controllers, that one input may
/// run (a few milliseconds); longer scenarios are only parsed.
pub const MAX_RUN_STEPS: usize = 20_000;

/// Parses `data` as a scenario and, when it parses and is short enough, runs
/// every controller on it (metrics only). Panics on any broken invariant.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Scenario::from_toml(text, "fuzz") {
        Ok(s) => {
            assert!(s.steps() >= 1 && s.steps_per_output() >= 1);
            assert!(!s.controllers.is_empty());
            let work = s.steps().saturating_mul(s.controllers.len());
            if work <= MAX_RUN_STEPS {
                // Divergence is an answer, not a failure; a panic is.
                if let Ok(results) = run_all(&s, Keep::MetricsOnly) {
                    assert_eq!(results.len(), s.controllers.len());
                }
            }
        }
        Err(e) => {
            // A refusal names the file and a line of the text, on one line.
            let shown = e.to_string();
            assert!(!shown.contains('\n'), "{shown:?}");
            assert!(shown.starts_with("fuzz:"), "{shown:?}");
            let lines = text.split('\n').count();
            assert!(
                e.line.is_some_and(|l| (1..=lines).contains(&l)),
                "line {:?} of {lines}: {shown:?}",
                e.line
            );
        }
    }
}
