//! The platform libm calls that one right-hand-side evaluation of each
//! work-precision problem makes, timed per evaluation, with arguments spread
//! over the ranges the runs visit:
//!
//! * `case1`: `cos x1` (the plant's `5 x2 cos x1`), x1 in [0, 1.2] rad;
//! * `case4`: `cos x1` and the disturbance's `sin ω t`, ω = 24 rad/s over
//!   t in [5, 10) s (arguments up to 240 rad), x1 in [-0.5, 0.5] rad;
//! * `arm`: `cos q1`, `cos(q1 + q2)`, `sin q2` and `cos q2` (gravity, inertia and
//!   Coriolis terms), q1 in [0, π/2], q2 in [0, π/3].
//!
//! Together with the control law's output (`benches/controller.rs`,
//! `pidsmc_output_f64`) this is a floor under any evaluation of these loops on
//! this machine: `bench/python/evaluation_budget.py` turns it into the number
//! of evaluations a run may spend to be 300× faster than scipy.
//!
//! Run: `cargo bench --bench libm`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};

/// Evaluations per timed iteration.
const N: usize = 1000;

/// `N` points spread evenly over `[lo, hi)`, visited in a scrambled order so
/// that successive arguments are not close (as the stages of a step are not).
fn spread(lo: f64, hi: f64) -> Vec<f64> {
    (0..N)
        .map(|i| {
            let k = (i * 389) % N; // 389 is prime to N: a permutation
            lo + (hi - lo) * k as f64 / N as f64
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("libm_per_evaluation");
    g.throughput(Throughput::Elements(N as u64));

    let x1 = spread(0.0, 1.2);
    g.bench_function("case1", |b| {
        b.iter(|| black_box(&x1).iter().map(|x| x.cos()).sum::<f64>())
    });

    let x1 = spread(-0.5, 0.5);
    let t = spread(5.0, 10.0);
    g.bench_function("case4", |b| {
        b.iter(|| {
            let (x1, t) = (black_box(&x1), black_box(&t));
            x1.iter()
                .zip(t)
                .map(|(x, t)| x.cos() + (24.0 * t).sin())
                .sum::<f64>()
        })
    });

    let q1 = spread(0.0, std::f64::consts::FRAC_PI_2);
    let q2: Vec<f64> = spread(0.0, std::f64::consts::FRAC_PI_3)
        .into_iter()
        .rev()
        .collect();
    g.bench_function("arm", |b| {
        b.iter(|| {
            let (q1, q2) = (black_box(&q1), black_box(&q2));
            q1.iter()
                .zip(q2)
                .map(|(a, b)| a.cos() + (a + b).cos() + b.sin() + b.cos())
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(libm, benches);
criterion_main!(libm);
