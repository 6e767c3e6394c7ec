//! Determinism: the same scenario gives the same bytes (CSV, metrics JSON,
//! stdout) across runs, across thread counts, and with or without the time
//! series; and parsing never silently rounds a number.

use esosmc::scenario::Scenario;
use std::path::Path;
use std::process::Command;

mod common;

use common::{scratch, BIN};

/// Three short scenarios covering both plants, both modes, both laws,
/// disturbances and seeded measurement noise.
fn scenarios() -> [(&'static str, String); 3] {
    [
        (
            "second-order",
            format!(
                r#"name = "det-second-order"
description = "sine disturbance, both laws, continuous"
{}{}[[reference]]
kind = "sine"
amplitude = 1.0
omega_rad_s = 3.0
[[disturbance]]
kind = "sine"
amplitude = 5.0
omega_rad_s = 9.0
{}{}"#,
                common::simulation_table(0.2, 1e-4),
                common::PAPER_PLANT,
                common::smc("ESO-based SMC"),
                common::pidsmc("ESO-based PIDSMC")
            ),
        ),
        (
            "sampled-noise",
            format!(
                r#"name = "det-sampled-noise"
description = "sampled mode with seeded measurement noise"
{}mode = "sampled"
sample_period_s = 1e-3
[plant]
kind = "second-order"
input_gain = 1.2
[[reference]]
kind = "step"
time_s = 0.05
before = 0.0
after = 1.0
[effects]
noise_std = 1e-3
noise_seed = 42
{}{}[[controller]]
name = "PIDSMC fast observer"
kind = "eso-pidsmc"
[[controller.channel]]
b0 = 1.0
observer_bandwidth = 30.0
eps_o = 0.5
k = 50.0
eps_c = 1.0
c1 = 5.0
c2 = 2.5
"#,
                common::simulation_table(0.2, 1e-4),
                common::smc("SMC"),
                common::pidsmc("PIDSMC")
            ),
        ),
        (
            "arm",
            format!(
                r#"name = "det-arm"
description = "two-link arm, quintic moves"
{}{}[[reference]]
kind = "quintic"
duration_s = 0.1
to = 0.5
[[reference]]
kind = "quintic"
duration_s = 0.1
to = 0.3
{}{}"#,
                common::simulation_table(0.1, 1e-4),
                common::ARM_PLANT,
                common::arm_smc("SMC"),
                common::arm_pidsmc("PIDSMC")
            ),
        ),
    ]
}

/// What one run produced: stdout (the JSON document), and the files written.
#[derive(Debug, PartialEq)]
struct Run {
    stdout: Vec<u8>,
    metrics: Vec<u8>,
    csv: Option<Vec<u8>>,
}

fn run(file: &Path, out: &Path, threads: &str, metrics_only: bool) -> Run {
    let mut cmd = Command::new(BIN);
    cmd.arg("run")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--json")
        .env("RAYON_NUM_THREADS", threads);
    if metrics_only {
        cmd.arg("--metrics-only");
    }
    let o = cmd.output().expect("the binary runs");
    assert!(
        o.status.success(),
        "{}: {}",
        file.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = out.join("timeseries.csv");
    Run {
        stdout: o.stdout,
        metrics: std::fs::read(out.join("metrics.json")).expect("metrics.json"),
        csv: csv.exists().then(|| std::fs::read(&csv).expect("csv")),
    }
}

#[test]
fn same_bytes_across_runs_thread_counts_and_metrics_only() {
    // The scenarios are short enough for their controllers to run one after the
    // other; the long one's run in parallel (`runs_in_parallel`).
    let long = scenarios()[0]
        .1
        .replace("duration_s = 0.2", "duration_s = 3.0");
    let all = scenarios().into_iter().chain([("second-order-long", long)]);
    for (name, text) in all {
        let dir = scratch(name);
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &text).expect("write scenario");

        let first = run(&file, &dir.join("a"), "1", false);
        let again = run(&file, &dir.join("b"), "1", false);
        let two = run(&file, &dir.join("c"), "2", false);
        let two_again = run(&file, &dir.join("c"), "2", false);
        let many = run(&file, &dir.join("d"), "4", false);
        let csv = first.csv.as_ref().expect("a time series");
        assert!(csv.len() > 1000, "{name}: a real time series");
        assert_eq!(first, again, "{name}: two runs differ");
        assert_eq!(first, two, "{name}: 1 vs 2 threads differ");
        assert_eq!(first, two_again, "{name}: a replaced folder differs");
        assert_eq!(first, many, "{name}: 1 vs 4 threads differ");

        // Metrics computed on the fly equal those of the recorded run.
        let lean = run(&file, &dir.join("e"), "2", true);
        assert_eq!(lean.csv, None, "{name}: --metrics-only wrote a time series");
        assert_eq!(lean.metrics, first.metrics, "{name}: metrics.json differs");
        assert_eq!(lean.stdout, first.stdout, "{name}: --json differs");
        let lean1 = run(&file, &dir.join("f"), "1", true);
        assert_eq!(lean1.metrics, first.metrics, "{name}: metrics.json differs");
    }
}

#[test]
fn library_runs_are_repeatable() {
    use esosmc::render::output::{metrics_document, write_timeseries};
    use esosmc::sim::simulate::{run_all, Keep};
    let s = Scenario::from_toml(&scenarios()[1].1, "sampled-noise.toml").expect("valid");
    let render = |keep| {
        let results = run_all(&s, keep).expect("runs");
        let json = serde_json::to_string(&metrics_document(&s, &results)).expect("json");
        let mut csv = Vec::new();
        if keep == Keep::TimeSeries {
            write_timeseries(&mut csv, &s, &results).expect("csv");
        }
        (json, csv)
    };
    let a = render(Keep::TimeSeries);
    assert_eq!(a, render(Keep::TimeSeries));
    assert_eq!(a.0, render(Keep::MetricsOnly).0);
}

/// A scenario's controllers run in parallel only when their steps reach
/// `PARALLEL_MIN_STEPS`, and either way give what each gives run alone.
#[test]
fn parallel_and_sequential_runs_of_the_controllers_agree() {
    use esosmc::render::output::metrics_document;
    use esosmc::sim::simulate::{map_controllers, run_all, run_controller, runs_in_parallel};
    use esosmc::sim::simulate::{Keep, PARALLEL_MIN_STEPS};
    let short = Scenario::from_toml(&scenarios()[0].1, "short.toml").expect("valid");
    let long_text = scenarios()[0]
        .1
        .replace("duration_s = 0.2", "duration_s = 3.0");
    let long = Scenario::from_toml(&long_text, "long.toml").expect("valid");
    assert!((short.steps() as u64) * 2 < PARALLEL_MIN_STEPS);
    assert!((long.steps() as u64) * 2 >= PARALLEL_MIN_STEPS);
    assert!(!runs_in_parallel(&short));
    assert!(runs_in_parallel(&long));
    // Each run on the pool's threads for the long scenario, on this one for the short.
    let on_pool = |s: &Scenario| map_controllers(s, |_| rayon::current_thread_index().is_some());
    assert_eq!(on_pool(&short), [false, false]);
    assert_eq!(on_pool(&long), [true, true]);
    for s in [&short, &long] {
        let together = run_all(s, Keep::MetricsOnly).expect("runs");
        let alone: Vec<_> = (0..s.controllers.len())
            .map(|i| run_controller(s, i, Keep::MetricsOnly).expect("runs"))
            .collect();
        let doc = |r: &[_]| serde_json::to_string(&metrics_document(s, r)).expect("json");
        assert_eq!(doc(&together), doc(&alone), "{}", s.name);
    }
}

// ----- parsing never silently rounds -----

/// The second-order scenario with `k = LITERAL` in its first controller.
fn with_k(literal: &str) -> String {
    let text = scenarios()[0].1.clone();
    let replaced = text.replacen("k = 50.0", &format!("k = {literal}"), 1);
    assert_ne!(replaced, text);
    replaced
}

fn first_k(s: &Scenario) -> f64 {
    let json = serde_json::to_value(&s.controllers[0].params[0]).expect("params");
    json["k"].as_f64().expect("k")
}

#[test]
fn integers_beyond_2_pow_53_are_refused_not_rounded() {
    const EXACT: i64 = 1 << 53;
    for ok in [EXACT, EXACT - 1, 50, 1] {
        let s = Scenario::from_toml(&with_k(&ok.to_string()), "k.toml").expect("exact integer");
        assert_eq!(first_k(&s), ok as f64);
        assert_eq!(first_k(&s) as i64, ok, "{ok} held exactly");
    }
    for bad in [
        (EXACT + 1).to_string(),
        (EXACT + 2).to_string(),
        i64::MAX.to_string(),
        u64::MAX.to_string(),
        "1_000_000_000_000_000_001".to_string(),
        "0x7fffffffffffffff".to_string(),
        "0o777777777777777777777".to_string(),
    ] {
        let e = Scenario::from_toml(&with_k(&bad), "k.toml").expect_err(&bad);
        assert_eq!(
            e.key.as_deref(),
            Some("controller[0].channel[0].k"),
            "{bad}: {e}"
        );
        assert!(e.line.is_some(), "{bad}: {e}");
        assert!(
            e.message.contains("cannot be represented exactly")
                || e.message.contains("integer out of range"),
            "{bad}: {e}"
        );
    }
    // Negative integers beyond -2^53, as an initial position.
    let text = scenarios()[0].1.replacen(
        "[plant]",
        "[initial]\nposition = [-9007199254740993]\nvelocity = [0]\n[plant]",
        1,
    );
    let e = Scenario::from_toml(&text, "neg.toml").expect_err("beyond -2^53");
    assert!(e.message.contains("cannot be represented exactly"), "{e}");
}

#[test]
fn floats_are_kept_to_the_last_bit() {
    // Each literal must reach the controller as the f64 nearest to it, and be
    // reported back (metrics.json) as the same f64.
    for literal in [
        "50.123456789012345",
        "0.1",
        "1e-300",
        "4.9406564584124654e-324",
        "1.7976931348623157e308",
        "33.333333333333336",
        "12345678901234567890.0",
    ] {
        let s = Scenario::from_toml(&with_k(literal), "k.toml").expect(literal);
        let want: f64 = literal.parse().expect("a float");
        assert_eq!(first_k(&s).to_bits(), want.to_bits(), "{literal}");
    }
}
