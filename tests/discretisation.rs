//! The discrete `update` of every controller converges to its continuous-time
//! law as the sample period goes to zero (sampled-data closed loop with
//! zero-order hold against the continuous-time closed loop).

use esosmc::model::controller::Discretisation;
use esosmc::scenario::Scenario;
use esosmc::studies::study::sampled_deviation;

fn study_scenario() -> Scenario {
    let text = include_str!("../scenarios/study/case2_four_controllers.toml");
    Scenario::from_toml(text, "case2_four_controllers.toml").unwrap()
}

#[test]
fn sampled_loops_converge_to_the_continuous_loop() {
    let s = study_scenario();
    let periods = [4e-3, 2e-3, 1e-3, 5e-4];
    for d in [Discretisation::ForwardEuler, Discretisation::ZeroOrderHold] {
        for (i, c) in s.controllers.iter().enumerate() {
            let dev: Vec<f64> = periods
                .iter()
                .map(|&ts| sampled_deviation(&s, i, ts, d, 1e-4, 4e-3, 4.0).unwrap())
                .collect();
            eprintln!("{} {}: {dev:?}", c.name, d.as_str());
            // First order: halving Ts roughly halves the deviation.
            for w in dev.windows(2) {
                let ratio = w[0] / w[1];
                assert!(
                    (1.6..2.6).contains(&ratio),
                    "{} ({}): deviations {dev:?}, ratio {ratio}",
                    c.name,
                    d.as_str()
                );
            }
            assert!(dev[3] < 1e-3, "{}: {dev:?}", c.name);
        }
    }
}
