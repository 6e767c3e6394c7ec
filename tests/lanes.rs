//! The lockstep lanes (`esosmc::sim::lanes`) against the scalar runs, for
//! Dormand–Prince 5(4) and RK4: the metrics of case 2 under uncertainty
//! (Monte Carlo draws, both controllers) within 1e-12, bit for bit on RK4
//! where no sine or cosine is taken, failures reported as the scalar runs
//! report them, and a run's result independent of the runs that share its
//! lanes.

mod common;

use esosmc::analysis::metrics::TrackingMetrics;
use esosmc::scenario::Scenario;
use esosmc::sim::lanes::{run_tracking, supports};
use esosmc::sim::runner::Divergence;
use esosmc::sim::simulate::{run_controller_tracking, ControllerResult};
use esosmc::studies::montecarlo::{apply, draws};
use esosmc::studies::tables::StudyTables;

type Outcome = Result<ControllerResult<TrackingMetrics>, Divergence>;

/// Case 2 under uncertainty, integrated by `integrator`.
fn case2_text(integrator: &str) -> String {
    let text = std::fs::read_to_string(common::root().join("scenarios/study/case2_uncertain.toml"))
        .unwrap();
    assert!(text.contains("integrator = \"dopri5\""));
    text.replace(
        "integrator = \"dopri5\"",
        &format!("integrator = \"{integrator}\""),
    )
}

/// The scalar runs of `runs`, one by one.
fn one_by_one(runs: &[(&Scenario, usize)]) -> Vec<Outcome> {
    runs.iter()
        .map(|&(s, c)| run_controller_tracking(s, c))
        .collect()
}

/// Controller 0 and 1 of every scenario.
fn both(scenarios: &[Scenario]) -> Vec<(&Scenario, usize)> {
    scenarios
        .iter()
        .flat_map(|s| (0..2).map(move |c| (s, c)))
        .collect()
}

/// `n` Monte Carlo draws of case 2 (seed 11) from `text`.
fn drawn(text: &str, n: usize) -> Vec<Scenario> {
    let base = Scenario::from_toml(text, "case2.toml").unwrap();
    let tables = StudyTables::from_toml(text, "case2.toml", &base).unwrap();
    let u = tables.uncertainty.unwrap();
    let doc: toml::Value = toml::from_str(text).unwrap();
    (0..n)
        .map(|i| apply(&doc, &u, &draws(&u, 11, i), "case2.toml").unwrap())
        .collect()
}

/// Every number of a run's metrics, by path.
fn numbers(m: &[TrackingMetrics]) -> Vec<(String, f64)> {
    fn walk(v: &serde_json::Value, path: String, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Number(n) => out.push((path, n.as_f64().unwrap())),
            serde_json::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(v, format!("{path}[{i}]"), out)
                }
            }
            serde_json::Value::Object(o) => {
                for (k, v) in o {
                    walk(v, format!("{path}.{k}"), out)
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(&serde_json::to_value(m).unwrap(), String::new(), &mut out);
    out
}

/// The worst relative difference between the lanes' and the scalar runs'
/// metrics, and how many runs finished. A run that fails must fail on both,
/// for the same cause in the same state (a diverging loop amplifies the
/// ulps of the sine and cosine: its time may differ in the last digits).
fn worst_difference(lanes: &[Outcome], scalar: &[Outcome]) -> (f64, usize) {
    let mut worst = 0.0_f64;
    let mut finished = 0;
    for (a, b) in lanes.iter().zip(scalar) {
        let (a, b) = match (a, b) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(a), Err(b)) => {
                assert_eq!(
                    (a.cause, &a.state, &a.channel),
                    (b.cause, &b.state, &b.channel)
                );
                assert!((a.time - b.time).abs() < 1e-3 * b.time, "{a} against {b}");
                continue;
            }
            (a, b) => panic!(
                "lanes {:?}\nscalar {:?}",
                a.as_ref().err(),
                b.as_ref().err()
            ),
        };
        finished += 1;
        assert_eq!(a.name, b.name);
        assert_eq!(a.work.samples, b.work.samples);
        let (na, nb) = (numbers(&a.metrics), numbers(&b.metrics));
        assert_eq!(na.len(), nb.len());
        assert!(na.len() >= 10, "{na:?}");
        for ((pa, va), (pb, vb)) in na.iter().zip(&nb) {
            assert_eq!(pa, pb);
            worst = worst.max((va - vb).abs() / vb.abs().max(1e-300));
        }
    }
    (worst, finished)
}

/// The lanes' metrics of 16 draws of case 2 under `integrator` against the
/// scalar runs': within 1e-12.
fn within_1e_12_on_case_2_under_uncertainty(integrator: &str) {
    // (The input limit's clamp is held to the scalar one in the kernel's unit
    // test; under a limit that binds, case 2 loses control for the larger
    // draws, and its metrics then move by 1e-6 for an ulp of the sine, in
    // the scalar runs as in the lanes: no 1e-12 to hold there.)
    let scenarios = drawn(&case2_text(integrator), 16);
    let runs = both(&scenarios);
    for &(s, c) in &runs {
        assert!(supports(s, c), "the lanes run case 2's controller {c}");
    }
    let lanes = run_tracking(&runs);
    let scalar = one_by_one(&runs);
    let worst = all_finish_within_1e_12(&lanes, &scalar);
    // Quoted in BENCHMARKS.md (`--nocapture` shows it).
    eprintln!(
        "{integrator}: worst relative difference {worst:e} over {} runs",
        runs.len()
    );
}

/// Asserts that every run finished, on the lanes within 1e-12 of the scalar
/// run with the same steps and evaluations; returns the worst difference.
fn all_finish_within_1e_12(lanes: &[Outcome], scalar: &[Outcome]) -> f64 {
    let (worst, finished) = worst_difference(lanes, scalar);
    assert!(worst <= 1e-12, "worst relative difference {worst:e}");
    assert_eq!(finished, scalar.len());
    for (a, b) in lanes.iter().zip(scalar) {
        let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
        assert_eq!(a.work, b.work, "the same steps and evaluations");
    }
    worst
}

#[test]
fn the_lanes_give_the_scalar_metrics_within_1e_12_on_case_2_under_uncertainty() {
    within_1e_12_on_case_2_under_uncertainty("dopri5");
}

#[test]
fn the_rk4_lanes_give_the_scalar_metrics_within_1e_12_on_case_2_under_uncertainty() {
    within_1e_12_on_case_2_under_uncertainty("rk4");
}

#[test]
fn with_no_sine_or_cosine_an_rk4_lane_is_the_scalar_run_bit_for_bit() {
    // A linear f, a constant disturbance and reference: the lanes' only
    // difference from the scalar code, their sine and cosine, is never taken.
    let text = case2_text("rk4")
        .replace(
            "dynamics = { kind = \"velocity-cos\", gain = 5.0 }",
            "dynamics = { kind = \"linear\", position_gain = -2.0, velocity_gain = 1.5 }",
        )
        .replace(
            "kind = \"sine\"\namplitude = 10.0\nomega_rad_s = 0.9",
            "kind = \"constant\"\nvalue = 4.0",
        )
        .replace("value = 0.0", "value = 0.5");
    assert!(!text.contains("\"sine\"") && !text.contains("velocity-cos"));
    let scenarios = [Scenario::from_toml(&text, "case2.toml").unwrap()];
    let runs = both(&scenarios);
    let lanes = run_tracking(&runs);
    for (&(s, c), lane) in runs.iter().zip(&lanes) {
        assert!(supports(s, c));
        let scalar = run_controller_tracking(s, c).unwrap();
        let lane = lane.as_ref().unwrap();
        assert_eq!(
            format!("{:?}", lane.metrics),
            format!("{:?}", scalar.metrics)
        );
        assert_eq!(lane.work, scalar.work);
    }
}

/// A run on the lanes under `integrator` gives the same bits alone, with
/// others and in another order.
fn the_same_bits_whichever_runs_share_its_lanes(integrator: &str) {
    let scenarios = drawn(&case2_text(integrator), 7);
    let runs = both(&scenarios);
    let all = run_tracking(&runs);
    let mut reversed_runs = runs.clone();
    reversed_runs.reverse();
    let mut reversed = run_tracking(&reversed_runs);
    reversed.reverse();
    for (i, run) in runs.iter().enumerate() {
        let alone = run_tracking(std::slice::from_ref(run));
        let bits = |o: &Outcome| format!("{:?}", o.as_ref().unwrap().metrics);
        assert_eq!(bits(&all[i]), bits(&alone[0]), "run {i} alone");
        assert_eq!(bits(&all[i]), bits(&reversed[i]), "run {i} reversed");
    }
}

#[test]
fn a_run_gives_the_same_bits_whichever_runs_share_its_lanes() {
    the_same_bits_whichever_runs_share_its_lanes("dopri5");
    the_same_bits_whichever_runs_share_its_lanes("rk4");
}

/// Runs that fail next to runs that finish, under `integrator`: each fails
/// on the lanes with the scalar run's message. Returns how many failed.
fn fails_as_in_the_scalar_run(integrator: &str) -> usize {
    // A wrong sign of b0 diverges; a gain too large stops an explicit
    // method (the step budget of Dormand–Prince, the stability of RK4).
    let text = case2_text(integrator);
    let wrong_sign = text.replacen("b0 = 1.0", "b0 = -1.0", 1);
    let stiff = text
        .replace("observer_bandwidth = 15.0", "observer_bandwidth = 1e9")
        .replace("duration_s = 10.0", "duration_s = 0.05");
    let mut scenarios = drawn(&text, 2);
    scenarios.extend(drawn(&wrong_sign, 2));
    scenarios.extend(drawn(&stiff, 1));
    let runs = both(&scenarios);
    let lanes = run_tracking(&runs);
    let scalar = one_by_one(&runs);
    // The runs that finish on lanes freed by a failure and refilled: the
    // scalar metrics, with no trace of the run before them.
    let (worst, finished) = worst_difference(&lanes, &scalar);
    assert!(worst <= 1e-12, "worst relative difference {worst:e}");
    let mut failures = 0;
    for (lane, scalar) in lanes.iter().zip(&scalar) {
        match (lane, scalar) {
            (Ok(a), Ok(b)) => assert_eq!(a.work, b.work),
            (Err(a), Err(b)) => {
                failures += 1;
                assert_eq!(a.to_string(), b.to_string());
            }
            (a, b) => panic!("lanes {:?} against scalar {:?}", a.is_ok(), b.is_ok()),
        }
    }
    assert!(finished >= 4, "{finished} runs finished");
    failures
}

#[test]
fn rk4_lanes_with_different_steps_durations_and_sampling_are_each_the_scalar_run() {
    // One lane group (the same shape) whose runs step by different `dt`,
    // sample every 1, 4 or 10 steps, and end at different times, so that
    // lanes are freed and refilled while the others run on.
    let text = case2_text("rk4");
    let variants = [
        ("step_s = 1e-3", "output_step_s = 1e-3", "duration_s = 10.0"),
        ("step_s = 1e-3", "output_step_s = 1e-2", "duration_s = 3.0"),
        ("step_s = 5e-4", "output_step_s = 2e-3", "duration_s = 7.5"),
        ("step_s = 2e-3", "output_step_s = 2e-2", "duration_s = 1.0"),
    ];
    let mut scenarios = Vec::new();
    for (step, output, duration) in variants {
        let edited = text
            .replace(
                "step_s = 1e-3\noutput_step_s = 1e-3",
                &format!("{step}\n{output}"),
            )
            .replace("duration_s = 10.0", duration);
        assert!(
            edited.contains(output) && edited.contains(duration),
            "{edited}"
        );
        scenarios.extend(drawn(&edited, 3));
    }
    let per_output: Vec<usize> = scenarios.iter().map(|s| s.steps_per_output()).collect();
    assert!(
        per_output.contains(&10) && per_output.contains(&4),
        "{per_output:?}"
    );
    let runs = both(&scenarios);
    let lanes = run_tracking(&runs);
    all_finish_within_1e_12(&lanes, &one_by_one(&runs));
}

#[test]
fn a_failing_run_fails_on_the_lanes_as_in_the_scalar_run() {
    let dopri5 = fails_as_in_the_scalar_run("dopri5");
    assert!(dopri5 >= 3, "dopri5: {dopri5} failures");
    let rk4 = fails_as_in_the_scalar_run("rk4");
    assert!(rk4 >= 3, "rk4: {rk4} failures");
}
