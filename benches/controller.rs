//! The control law alone, as it runs on a microcontroller: one discrete update
//! of the ESO-based PIDSMC and SMC (output, then one Euler step of the observer
//! and integral states, with the core's fault checks) in `f64` and `f32`; the
//! law's output alone (what the simulator evaluates at every stage); and one
//! step of the ESO alone.
//!
//! Run: `cargo bench --bench controller`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use esosmc::core::{
    ControlLaw, EsoGains, EsoState, Float, Reference, SlidingModeConfig, SlidingModeState, Surface,
};
use std::time::Instant;

/// Table 1 of the paper: a = 15, K = 50, εo = εc = 1, c1 = 5 (c2 = 2.5 for PIDSMC).
fn table1<T: Float>(pid: bool) -> SlidingModeConfig<T> {
    let n = |v: f64| T::from(v).unwrap();
    let observer = EsoGains::from_bandwidth(n(15.0), n(1.0)).unwrap();
    let surface = if pid {
        Surface::pid(n(5.0), n(2.5)).unwrap()
    } else {
        Surface::pd(n(5.0)).unwrap()
    };
    SlidingModeConfig::new(observer, surface, n(50.0), n(1.0), n(1.0)).unwrap()
}

/// A state inside both boundary layers and one outside, alternated by the
/// benchmarks so that both branches of each saturation run.
fn two_states<T: Float>() -> [SlidingModeState<T>; 2] {
    let n = |v: f64| T::from(v).unwrap();
    [
        SlidingModeState {
            xhat: EsoState {
                x1: n(0.2),
                x2: n(0.1),
                x3: n(-0.3),
            },
            z: n(0.01),
        },
        SlidingModeState {
            xhat: EsoState {
                x1: n(-1.5),
                x2: n(4.0),
                x3: n(20.0),
            },
            z: n(-0.4),
        },
    ]
}

/// Updates per timed block of the running-controller benchmark.
const BLOCK: usize = 256;

/// One discrete update, two ways:
///
/// * `{name}` — independent updates: each iteration updates one of two fixed
///   states (one inside both boundary layers, one outside), so that successive
///   updates do not wait on each other (one configuration driving many
///   channels); criterion's time per iteration;
/// * `{name}/running` — one channel updated [`BLOCK`] times in a row, each update
///   starting from the state the previous one produced, on the measurements of
///   a damped step response (one controller at its sample rate: the latency of
///   an update, its dependent divisions or multiplications included); the time
///   reported is per update.
fn update<T: Float>(c: &mut Criterion, name: &str, pid: bool) {
    let cfg = table1::<T>(pid);
    let n = |v: f64| T::from(v).unwrap();
    let states = two_states::<T>();
    let reference = Reference::constant(n(1.0));
    let dt = n(1e-3);
    let mut k = 0usize;
    let y = n(0.25);
    c.bench_function(name, |b| {
        b.iter(|| {
            let mut s = states[k & 1];
            k += 1;
            let u = match cfg.update(&mut s, black_box(y), black_box(&reference), dt) {
                Ok(terms) => terms.u,
                Err(_) => T::nan(),
            };
            black_box(u);
            black_box(s.xhat.x3);
        })
    });
    // A damped step response sampled at dt: what a running loop measures.
    let ys: Vec<T> = (0..BLOCK)
        .map(|k| {
            let t = k as f64 * 1e-3;
            n(1.0 - (-20.0 * t).exp() * (60.0 * t).cos())
        })
        .collect();
    c.bench_function(&format!("{name}/running"), |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                let mut s = SlidingModeState::zero();
                for y in &ys {
                    let u = match cfg.update(&mut s, black_box(*y), black_box(&reference), dt) {
                        Ok(terms) => terms.u,
                        Err(_) => T::nan(),
                    };
                    black_box(u);
                }
                black_box(s.xhat.x3);
            }
            start.elapsed() / BLOCK as u32
        })
    });
}

/// The law's output alone (the continuous-time face the simulator evaluates at
/// every stage): no state change, no fault checks.
fn output<T: Float>(c: &mut Criterion, name: &str) {
    let cfg = table1::<T>(true);
    let n = |v: f64| T::from(v).unwrap();
    let states = two_states::<T>();
    let reference = Reference::constant(n(1.0));
    let y = n(0.25);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let s = &states[k & 1];
            k += 1;
            black_box(
                cfg.output(black_box(s), black_box(y), black_box(&reference))
                    .u,
            )
        })
    });
}

fn eso_step(c: &mut Criterion) {
    let g = EsoGains::from_bandwidth(15.0_f64, 1.0).unwrap();
    let mut s = EsoState::zero();
    let mut y = 0.0_f64;
    c.bench_function("eso_step_f64", |b| {
        b.iter(|| {
            y += 1e-4;
            let sigma = g.step(black_box(&mut s), black_box(y), 1.0, black_box(0.5), 1e-3);
            black_box(sigma)
        })
    });
    let g32 = EsoGains::from_bandwidth(15.0_f32, 1.0).unwrap();
    let mut s32 = EsoState::zero();
    let mut y32 = 0.0_f32;
    c.bench_function("eso_step_f32", |b| {
        b.iter(|| {
            y32 += 1e-4;
            let sigma = g32.step(
                black_box(&mut s32),
                black_box(y32),
                1.0,
                black_box(0.5),
                1e-3,
            );
            black_box(sigma)
        })
    });
}

fn benches(c: &mut Criterion) {
    update::<f64>(c, "pidsmc_update_f64", true);
    update::<f32>(c, "pidsmc_update_f32", true);
    update::<f64>(c, "smc_update_f64", false);
    update::<f32>(c, "smc_update_f32", false);
    output::<f64>(c, "pidsmc_output_f64");
    eso_step(c);
}

criterion_group!(controller, benches);
criterion_main!(controller);
