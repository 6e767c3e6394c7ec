//! Progress reporting (`simulate::*_with`, the bars of `esosmc run`): a run
//! reports every output sample once, whatever the integrator, the mode or the
//! sink, and reporting changes no result.

use esosmc::scenario::Scenario;
use esosmc::sim::record::{MetricsSink, TrackingSink};
use esosmc::sim::runner::run_counted;
use esosmc::sim::simulate::{
    channel_names, run_all_tracking_with, run_all_with, total_samples, Keep,
};
use esosmc::solve::Method;
use esosmc::solve::Tolerances;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

fn scenario(file: &str, duration: f64) -> Scenario {
    let mut s = Scenario::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join(file)).unwrap();
    s.duration = duration;
    s
}

/// The scenarios of the test: fixed-step, adaptive (with a jump) and sampled-data.
fn cases() -> Vec<(&'static str, Scenario)> {
    let mut dopri5 = scenario("scenarios/paper/case4.toml", 6.0);
    dopri5.integrator = Method::Dopri5(Tolerances {
        rtol: 1e-8,
        atol: 1e-11,
    });
    vec![
        ("case 1, RK4", scenario("scenarios/paper/case1.toml", 0.5)),
        ("case 4, Dormand–Prince", dopri5),
        (
            "hardware arm, sampled",
            scenario("scenarios/hardware/arm.toml", 1.0),
        ),
    ]
}

#[test]
fn every_sample_is_reported_once_and_results_are_unchanged() {
    for (name, s) in cases() {
        for tracking in [false, true] {
            let told = AtomicU64::new(0);
            let calls = AtomicU64::new(0);
            let progress = |n: u64| {
                assert!(n > 0);
                told.fetch_add(n, Ordering::Relaxed);
                calls.fetch_add(1, Ordering::Relaxed);
            };
            // Against the same runs into bare sinks, without any reporting.
            let names = channel_names(&s);
            if tracking {
                let r = run_all_tracking_with(&s, &progress).unwrap();
                for (i, c) in r.iter().enumerate() {
                    let mut bare = TrackingSink::new(&s);
                    run_counted(&s, i, &mut bare).unwrap();
                    assert_eq!(c.metrics, bare.finish(&names), "{name}");
                }
            } else {
                let r = run_all_with(&s, Keep::MetricsOnly, &progress).unwrap();
                for (i, c) in r.iter().enumerate() {
                    let mut bare = MetricsSink::new(&s, i);
                    run_counted(&s, i, &mut bare).unwrap();
                    let bare = bare.finish(&names);
                    // NaN-free metrics compare with ==; bit equality via Debug.
                    assert_eq!(format!("{:?}", c.metrics), format!("{bare:?}"), "{name}");
                }
            }
            assert_eq!(
                told.into_inner(),
                total_samples(&s),
                "{name}, tracking {tracking}"
            );
            // Reported in blocks, not per sample.
            let calls = calls.into_inner();
            assert!(calls >= s.controllers.len() as u64, "{name}");
            let most = s.controllers.len() as u64 * (1 + s.output_samples() as u64 / 1000);
            assert!(calls <= most, "{name}: {calls} calls");
        }
    }
}

#[test]
fn a_diverging_run_reports_the_samples_it_produced() {
    let s = scenario("tests/unstable/reversed_actuator.toml", 10.0);
    let told = AtomicU64::new(0);
    let progress = |n: u64| {
        told.fetch_add(n, Ordering::Relaxed);
    };
    let e = run_all_with(&s, Keep::MetricsOnly, &progress).unwrap_err();
    let told = told.into_inner();
    // Each controller reported the samples up to its divergence, not the rest.
    let per_controller = (e.time / s.output_step) as u64;
    assert!(told > per_controller / 2, "{told} samples reported");
    assert!(told < total_samples(&s) / 2, "{told} samples reported");
}
