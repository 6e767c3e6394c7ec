//! The closed loop: one RK4 step of case 1 (plant + ESO-based PIDSMC, six
//! states), measured as a 10 ms run of 1000 steps at dt = 1e-5 with streamed
//! metrics and reported per step; one RK4 step of the two-link arm (twelve
//! states) the same way; and whole 10 s runs of case 1 by RK4 and by
//! Dormand–Prince.
//!
//! Run: `cargo bench --bench closed_loop`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use esosmc::scenario::Scenario;
use esosmc::sim::record::MetricsSink;
use esosmc::sim::runner::run;
use esosmc::solve::Method;
use esosmc::solve::Tolerances;
use std::path::Path;

fn paper(file: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper")
        .join(file);
    Scenario::from_file(&path).unwrap()
}

/// Runs the last controller (PIDSMC) of `s` into a fresh metrics sink.
fn run_once(s: &Scenario) {
    let i = s.controllers.len() - 1;
    let mut sink = MetricsSink::new(s, i);
    run(black_box(s), i, &mut sink).unwrap();
    black_box(sink);
}

fn rk4_step(c: &mut Criterion, file: &str, name: &str) {
    let mut s = paper(file);
    s.duration = 0.01;
    let steps = s.steps() as u64;
    assert_eq!(steps, 1000);
    let mut g = c.benchmark_group("closed_loop_rk4_step");
    g.throughput(Throughput::Elements(steps));
    g.bench_function(name, |b| b.iter(|| run_once(&s)));
    g.finish();
}

fn whole_runs(c: &mut Criterion) {
    let rk4 = paper("case1.toml");
    let mut dopri5 = rk4.clone();
    dopri5.integrator = Method::Dopri5(Tolerances {
        rtol: 1e-8,
        atol: 1e-11,
    });
    let mut g = c.benchmark_group("case1_10s_run");
    g.sample_size(10);
    g.bench_function("rk4_dt1e-5", |b| b.iter(|| run_once(&rk4)));
    g.bench_function("dopri5_rtol1e-8", |b| b.iter(|| run_once(&dopri5)));
    g.finish();
}

fn benches(c: &mut Criterion) {
    rk4_step(c, "case1.toml", "case1_pidsmc");
    rk4_step(c, "manipulator.toml", "arm_pidsmc");
    whole_runs(c);
}

criterion_group!(closed_loop, benches);
criterion_main!(closed_loop);
