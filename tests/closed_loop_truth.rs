//! The closed-loop metrics of every paper scenario (cases 1-4 and the arm, every
//! controller) against an independent computation: `tests/fixtures/closed_loop_scipy.json`,
//! written by `fixtures/gen_closed_loop_scipy.py`, which implements the plants,
//! the observer, the surfaces and the laws itself from docs/model.md and
//! integrates them with scipy's DOP853 at rtol = atol = 1e-13 (its provenance
//! is in the file). esosmc runs each shipped scenario with its own DOP853 at
//! the same tolerances, set in the scenario's text.
//!
//! Every metric agrees to [`REL`] relative. The one value near zero, the error
//! at the last sample (`steady_state_error`, about 1e-15 rad in case 1), is
//! compared absolutely, to [`REL`] times the channel's largest error: a
//! relative bound would ask two integrators to agree on rounding noise.

use esosmc::analysis::metrics::ChannelMetrics;
use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{run_all, Keep};
use esosmc::solve::Method;
use serde_json::Value;

mod common;

/// The agreement asked of every metric (relative).
const REL: f64 = 1e-8;

/// The paper scenarios, by file stem.
const SCENARIOS: [&str; 5] = ["case1", "case2", "case3", "case4", "manipulator"];

/// The fixture.
fn fixture() -> Value {
    let path = common::root().join("tests/fixtures/closed_loop_scipy.json");
    let text = std::fs::read_to_string(&path).expect("the scipy fixture");
    serde_json::from_str(&text).expect("the fixture is JSON")
}

/// `scenarios/paper/NAME.toml` integrated by DOP853 at the fixture's
/// tolerances.
fn tight(name: &str, fixture: &Value) -> Scenario {
    let provenance = &fixture["provenance"];
    let (rtol, atol) = (provenance["rtol"].as_f64(), provenance["atol"].as_f64());
    let (rtol, atol) = (rtol.expect("rtol"), atol.expect("atol"));
    let simulation =
        format!("mode = \"continuous\"\nintegrator = \"dop853\"\nrtol = {rtol:e}\natol = {atol:e}");
    let text = common::edited(name, &[("mode = \"continuous\"", &simulation)]);
    let s = Scenario::from_toml(&text, &format!("{name}.toml")).expect("the edited scenario");
    assert!(matches!(s.integrator, Method::Dop853(t) if t.rtol == rtol && t.atol == atol));
    s
}

/// The metrics esosmc reports, under the fixture's keys.
fn metrics(m: &ChannelMetrics) -> Vec<(&'static str, f64)> {
    vec![
        ("mean_abs_error", m.mean_abs_error),
        ("rms_error", m.rms_error),
        ("max_abs_error", m.max_abs_error),
        ("iae", m.iae),
        ("itae", m.itae),
        ("control_tv", m.control_tv),
        ("control_energy", m.control_energy),
        ("max_abs_control", m.max_abs_control),
        ("x3_rms_estimation_error", m.x3_rms_estimation_error),
        (
            "stability_margin",
            m.stability_margin.expect("an ESO-based law"),
        ),
    ]
}

/// The largest deviation of `got` from `truth`, as a multiple of the bound
/// (above 1 fails), with the key.
fn worst(got: &ChannelMetrics, truth: &Value) -> (f64, String) {
    let mut worst = (0.0, String::new());
    let mut note = |key: &str, ratio: f64| {
        // A NaN deviation is the worst of all, and stays so.
        if ratio.is_nan() || ratio > worst.0 {
            worst = (ratio, key.to_string());
        }
    };
    for (key, v) in metrics(got) {
        let t = truth[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in the fixture"));
        note(key, ((v - t) / t).abs() / REL);
    }
    if let Some(e) = got.step.steady_state_error {
        let t = truth["final_error"].as_f64().expect("final_error");
        note("final_error", (e - t).abs() / (REL * got.max_abs_error));
    }
    assert_eq!(Some(got.samples), truth["samples"].as_u64());
    worst
}

#[test]
fn paper_scenarios_match_an_independent_scipy_integration() {
    let fixture = fixture();
    let mut compared = 0;
    for name in SCENARIOS {
        let results = run_all(&tight(name, &fixture), Keep::MetricsOnly).expect("bounded");
        let truth = &fixture["scenarios"][name];
        assert_eq!(
            truth.as_object().map(|o| o.len()),
            Some(results.len()),
            "{name}"
        );
        for r in &results {
            let channels = truth[&r.name]
                .as_array()
                .expect("the controller in the fixture");
            assert_eq!(channels.len(), r.metrics.len(), "{name} {}", r.name);
            for (ch, (got, want)) in r.metrics.iter().zip(channels).enumerate() {
                let (ratio, key) = worst(got, want);
                eprintln!(
                    "{name} / {} / {ch}: worst {key} at {:.2e}",
                    r.name,
                    ratio * REL
                );
                assert!(
                    ratio <= 1.0,
                    "{name} / {} / channel {ch}: {key} differs by {:.2e} (bound {REL:e})",
                    r.name,
                    ratio * REL
                );
                compared += 1;
            }
        }
    }
    // Four cases of one channel and the arm's two joints, two controllers each.
    assert_eq!(compared, 2 * (4 + 2));
}
