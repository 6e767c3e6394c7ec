//! The second-order plant has one formula, `ẍ = b u + gain · ẋ cos x + d(t)`
//! (eq 1, docs/model.md §2), whichever path integrates it: the continuous
//! mode (the plant and the law integrated together) and the sampled mode (the
//! plant stepped between the controller's samples) both record, at every
//! output sample, the true extended state `x3 = ẍ − b0 u`, so `x3 + b0 u` is
//! the acceleration each path computed for the recorded state and input.
//! Both are checked against the formula written here, with `b ≠ b0` and a
//! disturbance so that every term shows, and against each other at `t = 0`,
//! where the two paths start from the same state.

use esosmc::scenario::{Mode, Scenario};
use esosmc::sim::record::Recording;
use esosmc::sim::simulate::{run_all, Keep};

mod common;

/// Case 3 (ramp plus sine reference, 10 sin(0.9 t) disturbance, f = 5 ẋ cos x)
/// over 1 s, with the true input gain b = 1.5 (the laws keep b0 = 1), in
/// `mode`.
fn case3(mode: &str) -> Scenario {
    let text = common::edited(
        "case3",
        &[
            ("duration_s = 10.0", "duration_s = 1.0"),
            ("step_s = 1e-5", "step_s = 1e-4"),
            ("input_gain = 1.0", "input_gain = 1.5"),
            ("mode = \"continuous\"", mode),
        ],
    );
    Scenario::from_toml(&text, "case3.toml").expect("the edited case 3")
}

const B: f64 = 1.5;
const B0: f64 = 1.0;

/// `ẍ = b u + 5 ẋ cos x + 10 sin(0.9 t)`.
fn acceleration(t: f64, x: f64, v: f64, u: f64) -> f64 {
    B * u + 5.0 * v * x.cos() + 10.0 * (0.9 * t).sin()
}

/// The recordings of every controller of `s`.
fn recordings(s: &Scenario) -> Vec<Recording> {
    run_all(s, Keep::TimeSeries)
        .expect("bounded")
        .into_iter()
        .map(|r| r.recording.expect("a time series"))
        .collect()
}

/// The acceleration `x3 + b0 u` each sample of `rec` implies, checked against
/// [`acceleration`]; returns them.
fn accelerations(rec: &Recording, what: &str) -> Vec<f64> {
    let series = &rec.channels[0];
    assert_eq!(series.len(), 1001, "{what}");
    rec.times
        .iter()
        .zip(series)
        .map(|(&t, s)| {
            let got = s.x3 + B0 * s.u;
            let want = acceleration(t, s.y, s.velocity, s.u);
            let scale = 1.0 + (B * s.u).abs() + 10.0;
            assert!(
                (got - want).abs() <= 1e-13 * scale,
                "{what} at t = {t}: acceleration {got}, the formula gives {want}"
            );
            got
        })
        .collect()
}

#[test]
fn continuous_and_sampled_paths_compute_the_same_acceleration() {
    let continuous = case3("mode = \"continuous\"");
    let sampled = case3("mode = \"sampled\"\nsample_period_s = 1e-3");
    assert_eq!(continuous.mode, Mode::Continuous);
    assert!(
        matches!(sampled.mode, Mode::Sampled { .. }),
        "{:?}",
        sampled.mode
    );
    let (c, s) = (recordings(&continuous), recordings(&sampled));
    assert_eq!(c.len(), 2);
    for (rc, rs) in c.iter().zip(&s) {
        let ac = accelerations(rc, "continuous");
        let as_ = accelerations(rs, "sampled");
        // The same state, input and time at t = 0: the same number.
        assert_eq!(rc.channels[0][0], rs.channels[0][0], "the first samples");
        assert_eq!(ac[0], as_[0], "the acceleration at t = 0");
        assert!(ac[0] != 0.0);
    }
}
