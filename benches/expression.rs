//! The pendulum's acceleration, `-g_l sin(q1) - c dq1 - fc tanh(50 dq1) +
//! b u1 + d1`, evaluated by esosmc's own expression tape
//! (`src/model/plant/expression/lang.rs`) and by two crates, exmex and
//! fasteval, each parsed once and evaluated at 1000 states per iteration;
//! beside them the same formula written in Rust, the floor.
//!
//! Run: `cargo bench --bench expression`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use esosmc::model::plant::expression::lang::{Compiled, Name, Names, Slot};

/// Evaluations per timed iteration.
const N: usize = 1000;

const PARAMETERS: [(&str, f64); 4] = [("g_l", 19.6), ("c", 0.5), ("fc", 1.5), ("b", 2.0)];
const EXPRESSION: &str = "-g_l*sin(q1) - c*dq1 - fc*tanh(50*dq1) + b*u1 + d1";
/// The same with the parameters' values written in (for the crates).
const WRITTEN_IN: &str = "-19.6*sin(q1) - 0.5*dq1 - 1.5*tanh(50*dq1) + 2.0*u1 + d1";

/// `N` states `(q1, dq1, u1, d1)`.
fn states() -> Vec<[f64; 4]> {
    (0..N)
        .map(|i| {
            let s = ((i * 389) % N) as f64 / N as f64;
            [1.2 * s - 0.6, 2.0 - 4.0 * s, 3.0 * s, 0.1 * s]
        })
        .collect()
}

fn own() -> Compiled {
    let resolve = |name: &str| match name {
        "q1" => Some(Name::Slot(Slot::State(0))),
        "dq1" => Some(Name::Slot(Slot::State(1))),
        "u1" => Some(Name::Slot(Slot::Input(0))),
        "d1" => Some(Name::Slot(Slot::Disturbance(0))),
        _ => PARAMETERS
            .iter()
            .find(|(p, _)| *p == name)
            .map(|(_, v)| Name::Constant(*v)),
    };
    let names = Names {
        resolve: &resolve,
        listed: "",
    };
    Compiled::new(EXPRESSION, &names).expect("the pendulum parses")
}

fn benches(c: &mut Criterion) {
    let xs = states();
    let mut g = c.benchmark_group("pendulum_expression");
    g.throughput(Throughput::Elements(N as u64));

    g.bench_function("rust", |b| {
        b.iter(|| {
            black_box(&xs)
                .iter()
                .map(|[q, dq, u, d]| {
                    -19.6 * q.sin() - 0.5 * dq - 1.5 * (50.0 * dq).tanh() + 2.0 * u + d
                })
                .sum::<f64>()
        })
    });

    let tape = own();
    g.bench_function("esosmc_tape", |b| {
        b.iter(|| {
            black_box(&xs)
                .iter()
                .map(|[q, dq, u, d]| tape.eval(&[*q, *dq], &[*u], &[*d], 0.0))
                .sum::<f64>()
        })
    });

    // exmex orders the variables alphabetically: d1, dq1, q1, u1.
    let ex = exmex::parse::<f64>(WRITTEN_IN).expect("exmex parses");
    g.bench_function("exmex", |b| {
        use exmex::Express;
        b.iter(|| {
            black_box(&xs)
                .iter()
                .map(|[q, dq, u, d]| ex.eval(&[*d, *dq, *q, *u]).unwrap_or(f64::NAN))
                .sum::<f64>()
        })
    });

    let parser = fasteval::Parser::new();
    let mut slab = fasteval::Slab::new();
    let compiled = {
        use fasteval::Compiler;
        parser
            .parse(WRITTEN_IN, &mut slab.ps)
            .expect("fasteval parses")
            .from(&slab.ps)
            .compile(&slab.ps, &mut slab.cs)
    };
    g.bench_function("fasteval", |b| {
        use fasteval::Evaler;
        b.iter(|| {
            black_box(&xs)
                .iter()
                .map(|[q, dq, u, d]| {
                    let mut vars = |name: &str, _: Vec<f64>| match name {
                        "q1" => Some(*q),
                        "dq1" => Some(*dq),
                        "u1" => Some(*u),
                        "d1" => Some(*d),
                        _ => None,
                    };
                    compiled.eval(&slab, &mut vars).unwrap_or(f64::NAN)
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(expression, benches);
criterion_main!(expression);
