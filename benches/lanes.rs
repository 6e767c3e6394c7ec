//! The lockstep lanes against the scalar runs, side by side on one core: the
//! same 64 runs (32 Monte Carlo draws of scenarios/study/case2_uncertain.toml
//! × its two controllers, tracking metrics), with its dopri5 and with RK4 at
//! its `step_s`, by
//! `esosmc::sim::lanes::run_tracking` and one by one by
//! `run_controller_tracking`. Run by `bench/studies.sh`; quoted in
//! BENCHMARKS.md ("Studies").

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use esosmc::scenario::Scenario;
use esosmc::sim::lanes::run_tracking;
use esosmc::sim::simulate::run_controller_tracking;
use esosmc::studies::montecarlo::{apply, draws};
use esosmc::studies::tables::StudyTables;
use std::hint::black_box;
use std::time::Duration;

const DRAWS: usize = 32;

/// The draws of case 2 under uncertainty, integrated by `integrator`.
fn scenarios(integrator: &str) -> Vec<Scenario> {
    let text = std::fs::read_to_string("scenarios/study/case2_uncertain.toml").unwrap();
    assert!(text.contains("integrator = \"dopri5\""));
    let text = text.replace(
        "integrator = \"dopri5\"",
        &format!("integrator = \"{integrator}\""),
    );
    let base = Scenario::from_toml(&text, "case2.toml").unwrap();
    let u = StudyTables::from_toml(&text, "case2.toml", &base)
        .unwrap()
        .uncertainty
        .unwrap();
    let doc: toml::Value = toml::from_str(&text).unwrap();
    (0..DRAWS)
        .map(|i| apply(&doc, &u, &draws(&u, 1, i), "case2.toml").unwrap())
        .collect()
}

fn lanes_against_scalar(c: &mut Criterion) {
    for (group, integrator) in [
        ("case2_montecarlo_runs", "dopri5"),
        ("case2_montecarlo_runs_rk4", "rk4"),
    ] {
        let scenarios = scenarios(integrator);
        let runs: Vec<(&Scenario, usize)> = scenarios
            .iter()
            .flat_map(|s| (0..2).map(move |c| (s, c)))
            .collect();
        let mut g = c.benchmark_group(group);
        g.throughput(Throughput::Elements(runs.len() as u64));
        g.sample_size(10);
        g.measurement_time(Duration::from_secs(8));
        g.bench_function("scalar", |b| {
            b.iter(|| {
                for &(s, c) in &runs {
                    black_box(run_controller_tracking(s, c).unwrap());
                }
            })
        });
        g.bench_function("lanes", |b| {
            b.iter(|| black_box(run_tracking(&runs)));
        });
        g.finish();
    }
}

criterion_group!(benches, lanes_against_scalar);
criterion_main!(benches);
