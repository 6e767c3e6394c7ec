//! Work-precision sweep of esosmc on the paper's case 1, case 4 and the arm:
//! RK4 at several fixed steps, Dormand–Prince 5(4), DOP853 and RODAS4 at
//! several tolerances,
//! each run timed in-process (no process start, no parsing: `runner::run_counted`
//! into a metrics sink, then the metrics, exactly what `esosmc run
//! --metrics-only` computes).
//!
//! The controller is the ESO-based PIDSMC, as in `bench/python/work_precision.py`.
//! A configuration is run until it has taken at least `--min-time` seconds and
//! at least three times; its wall time is the best run (as the scipy sweep
//! reports it). Prints one JSON document on stdout.
//!
//! Each configuration is timed three ways:
//!
//! * `wall_s`: every metric (`MetricsSink`, what `esosmc run --metrics-only`
//!   computes: the law and the plant evaluated at each of the 10 001 samples);
//! * `tracking_s`: the tracking-error metrics alone (`TrackingSink`, what
//!   `esosmc run --tracking-only` computes: mean, RMS and max |e|, IAE, ITAE
//!   from the integrator's state or dense output at the samples) — the same
//!   work as the scipy side, which samples the state at the 10 001 times;
//! * `integration_only_s` (the adaptive methods only): two output samples
//!   instead of 10 001, the integration alone.
//!
//! Run: `cargo run --release --example work_precision [-- --min-time 0.3]
//! [--case case1|case4|arm]`.

use esosmc::scenario::Scenario;
use esosmc::sim::record::{MetricsSink, TrackingSink};
use esosmc::sim::runner::{run_counted, RunStats};
use esosmc::sim::simulate::channel_names;
use esosmc::solve::Method;
use esosmc::solve::Tolerances;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Serialize)]
struct Run {
    case: &'static str,
    method: &'static str,
    /// RK4: the step (s); the adaptive methods: rtol (atol = rtol · 1e-3).
    param: f64,
    wall_s: f64,
    repeats: u32,
    /// Mean |e| in degrees; for the arm, the mean over the two joints.
    mean_abs_error_deg: f64,
    steps: u64,
    rejected: u64,
    evaluations: u64,
    /// The same run computing the tracking-error metrics only.
    tracking_s: f64,
    /// Its mean |e| (degrees; the arm: mean over the joints): must equal
    /// `mean_abs_error_deg` bit for bit.
    tracking_mean_abs_error_deg: f64,
    /// The same run with two output samples (t = 0 and T) instead of 10 001:
    /// the integration alone, without the per-sample law evaluation and
    /// metrics (the adaptive methods only: their steps do not depend on the
    /// samples).
    integration_only_s: Option<f64>,
}

/// One run of the PIDSMC (the scenario's last controller): metrics and work.
fn once(s: &Scenario) -> (f64, RunStats) {
    let i = s.controllers.len() - 1;
    let mut sink = MetricsSink::new(s, i);
    let stats = run_counted(s, i, &mut sink).expect("the paper's runs do not diverge");
    let m = sink.finish(&channel_names(s));
    let mean = m.iter().map(|c| c.mean_abs_error_deg).sum::<f64>() / m.len() as f64;
    (mean, stats)
}

/// One run of the PIDSMC computing the tracking-error metrics only.
fn once_tracking(s: &Scenario) -> (f64, RunStats) {
    let i = s.controllers.len() - 1;
    let mut sink = TrackingSink::new(s);
    let stats = run_counted(s, i, &mut sink).expect("the paper's runs do not diverge");
    let m = sink.finish(&channel_names(s));
    let mean = m.iter().map(|c| c.mean_abs_error_deg).sum::<f64>() / m.len() as f64;
    (mean, stats)
}

fn timed(s: &Scenario, min_time: f64) -> (f64, u32, f64, RunStats) {
    timed_with(s, min_time, once)
}

fn timed_with(
    s: &Scenario,
    min_time: f64,
    once: fn(&Scenario) -> (f64, RunStats),
) -> (f64, u32, f64, RunStats) {
    let (mut best, mut n, mut total) = (f64::INFINITY, 0u32, 0.0);
    let mut out = once(s); // warm-up
    while n < 3 || total < min_time {
        let t0 = Instant::now();
        out = once(s);
        let dt = t0.elapsed().as_secs_f64();
        best = best.min(dt);
        total += dt;
        n += 1;
    }
    (best, n, out.0, out.1)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let min_time = args
        .iter()
        .position(|a| a == "--min-time")
        .and_then(|i| args.get(i + 1))
        .map_or(0.3, |v| v.parse().expect("--min-time SECONDS"));
    let only = args
        .iter()
        .position(|a| a == "--case")
        .and_then(|i| args.get(i + 1))
        .cloned();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper");
    let cases = [
        ("case1", "case1.toml"),
        ("case4", "case4.toml"),
        ("arm", "manipulator.toml"),
    ];
    let rk4_steps = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5];
    let rtols = [
        1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13,
    ];
    let mut runs = Vec::new();
    for (case, file) in cases {
        if only.as_deref().is_some_and(|o| o != case) {
            continue;
        }
        let base = Scenario::from_file(&root.join(file)).expect("paper scenario");
        let mut configs: Vec<(&'static str, f64, Scenario)> = Vec::new();
        for dt in rk4_steps {
            let mut s = base.clone();
            s.step = dt;
            configs.push(("rk4", dt, s));
        }
        for rtol in rtols {
            let mut s = base.clone();
            s.integrator = Method::Dopri5(Tolerances {
                rtol,
                atol: rtol * 1e-3,
            });
            configs.push(("dopri5", rtol, s));
        }
        for rtol in &rtols[..10] {
            let mut s = base.clone();
            s.integrator = Method::Dop853(Tolerances {
                rtol: *rtol,
                atol: rtol * 1e-3,
            });
            configs.push(("dop853", *rtol, s));
        }
        for rtol in &rtols[..8] {
            let mut s = base.clone();
            s.integrator = Method::Rodas4(Tolerances {
                rtol: *rtol,
                atol: rtol * 1e-3,
            });
            configs.push(("rodas4", *rtol, s));
        }
        for (method, param, s) in configs {
            let (wall_s, repeats, mean, st) = timed(&s, min_time);
            let (tracking_s, _, tracking_mean, _) = timed_with(&s, min_time, once_tracking);
            assert_eq!(
                tracking_mean.to_bits(),
                mean.to_bits(),
                "{case} {method} {param}: tracking-only mean |e| differs from the full run's"
            );
            let integration_only_s = (method != "rk4").then(|| {
                let mut bare = s.clone();
                bare.output_step = bare.duration;
                timed(&bare, min_time).0
            });
            eprintln!(
                "{case} {method:6} {param:.0e}: {:9.3} ms all metrics, {:9.3} ms tracking, {:9.3} ms integration  mean|e| {mean:.15} deg  {} evaluations",
                wall_s * 1e3,
                tracking_s * 1e3,
                integration_only_s.unwrap_or(f64::NAN) * 1e3,
                st.evaluations
            );
            runs.push(Run {
                case,
                method,
                param,
                wall_s,
                repeats,
                mean_abs_error_deg: mean,
                tracking_s,
                tracking_mean_abs_error_deg: tracking_mean,
                steps: st.steps,
                rejected: st.rejected,
                evaluations: st.evaluations,
                integration_only_s,
            });
        }
    }
    let doc = serde_json::json!({
        "meta": {
            "controller": "ESO-based PIDSMC",
            "timing": "best of >= 3 runs and >= min_time s, in-process (run + metrics)",
            "wall_s": "every metric (MetricsSink)",
            "tracking_s": "tracking-error metrics only (TrackingSink)",
            "min_time_s": min_time,
            "atol_rule": "atol = rtol * 1e-3",
            "threads": 1,
        },
        "runs": runs,
    });
    println!("{}", serde_json::to_string_pretty(&doc).expect("json"));
}
