//! The embedded suite (`esosmc reproduce --suite embedded`): the error the
//! `f32` law adds to the `f64` one, on the paper's cases and the arm, over a
//! long run, and against the sample period.
//!
//! The `f32` loop is the firmware's own code run on the host
//! ([`crate::pil::host_f32`]; `esosmc pil` shows the emulated Cortex-M4F's
//! trajectory to be the same bits); the `f64` loop is the host's sampled loop
//! at the same period. Each comparison is of one controller's RMS tracking
//! error (its relative difference, `|RMS₃₂ − RMS₆₄| / RMS₆₄`) and of the
//! trajectories (the largest `|y₃₂ − y₆₄|`).

use crate::pil::{deviation, host_f32, host_f64, PilError, Setup};
use crate::render::report::Document;
use crate::scenario::{Mode, Scenario};
use crate::suites::bundle::{Bundle, ReproduceError};
use crate::suites::hardware::HARDWARE_SCENARIOS;
use crate::suites::paper::PAPER_SCENARIOS;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// The sample periods of the period sweep (s), longest first.
pub const PERIODS: [f64; 7] = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5];
/// The relative difference of the RMS error that counts as holding the
/// `f64` result.
pub const TOLERANCE: f64 = 0.01;
/// How many times longer than the scenario the long run lasts.
pub const LONG_RUN_FACTOR: f64 = 10.0;

/// One controller's `f32` run against its `f64` run.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The scenario.
    pub scenario: String,
    /// The controller.
    pub controller: String,
    /// The sample period (s).
    pub period_s: f64,
    /// The run's duration (s).
    pub duration_s: f64,
    /// RMS tracking error of the `f64` loop, per channel (the channel's unit).
    pub rms_f64: Vec<f64>,
    /// The same of the `f32` loop.
    pub rms_f32: Vec<f64>,
    /// The largest `|RMS₃₂ − RMS₆₄| / RMS₆₄` over the channels.
    pub relative_rms_difference: f64,
    /// The largest `|y₃₂ − y₆₄|` over samples and channels.
    pub max_position_difference: f64,
}

/// What the suite computed.
#[derive(Clone, Debug, Serialize)]
pub struct EmbeddedStudy {
    /// Every paper case and the arm at its own sampling (a continuous
    /// scenario at its output step, forward Euler).
    pub scenarios: Vec<Comparison>,
    /// Case 2 run ten times as long.
    pub long_run: Vec<Comparison>,
    /// Case 2 over [`PERIODS`].
    pub periods: Vec<Comparison>,
    /// Per controller of case 2, the smallest period of [`PERIODS`] from
    /// which up every period holds the `f64` RMS error within
    /// [`TOLERANCE`] (`None`: not even the longest).
    pub smallest_period_within_tolerance: Vec<(String, Option<f64>)>,
}

/// Every controller of `scenario` in `f32` and in `f64` at `setup`.
pub fn compare(scenario: &Scenario, setup: &Setup) -> Result<Vec<Comparison>, PilError> {
    let f32_runs = host_f32(scenario, setup)?;
    let f64_runs = host_f64(scenario, setup)?;
    let f64_metrics = crate::sim::simulate::run_all(
        &setup.sampled(scenario)?,
        crate::sim::simulate::Keep::MetricsOnly,
    )
    .map_err(|e| PilError::HostF64(Box::new(e)))?;
    let rms = |m: &[crate::analysis::metrics::ChannelMetrics]| -> Vec<f64> {
        m.iter().map(|c| c.tracking.errors()[1]).collect()
    };
    Ok(f32_runs
        .iter()
        .zip(&f64_runs)
        .zip(&f64_metrics)
        .map(|((a, rec), b)| {
            let (r32, r64) = (rms(&a.metrics), rms(&b.metrics));
            let rel = r32
                .iter()
                .zip(&r64)
                .map(|(x, y)| (x - y).abs() / y.abs())
                .fold(0.0, f64::max);
            Comparison {
                scenario: scenario.name.clone(),
                controller: a.name.clone(),
                period_s: setup.period,
                duration_s: scenario.duration,
                rms_f64: r64,
                rms_f32: r32,
                relative_rms_difference: rel,
                max_position_difference: deviation(&a.recording, rec).max_position,
            }
        })
        .collect())
}

fn parse(path: &str, text: &str) -> Result<Scenario, ReproduceError> {
    Scenario::from_toml(text, &format!("{path} (embedded)")).map_err(ReproduceError::failed)
}

/// Sampling at period `ts` with forward Euler.
fn at_period(ts: f64) -> Setup {
    Setup {
        period: ts,
        discretisation: crate::model::controller::Discretisation::ForwardEuler,
    }
}

/// Runs the study.
pub fn study() -> Result<EmbeddedStudy, ReproduceError> {
    let mut all: Vec<(&str, &str)> = PAPER_SCENARIOS.to_vec();
    all.extend(
        HARDWARE_SCENARIOS
            .iter()
            .filter(|(p, _)| p.ends_with("arm.toml")),
    );
    let scenarios: Vec<Scenario> = all
        .iter()
        .map(|(p, t)| parse(p, t))
        .collect::<Result<_, _>>()?;
    let failed = |e: PilError| ReproduceError::failed(e);
    let per_scenario = scenarios
        .par_iter()
        .map(|s| compare(s, &Setup::of(s)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(failed)?;
    let case2 = scenarios
        .iter()
        .find(|s| s.name == "case2")
        .ok_or_else(|| ReproduceError::failed("case2 is not among the paper's scenarios"))?;
    let mut long = case2.clone();
    long.duration *= LONG_RUN_FACTOR;
    let long_run = compare(&long, &Setup::of(&long)).map_err(failed)?;
    let mut continuous = case2.clone();
    continuous.mode = Mode::Continuous;
    let periods = PERIODS
        .par_iter()
        .map(|&ts| compare(&continuous, &at_period(ts)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(failed)?;
    let smallest = smallest_periods(&periods);
    Ok(EmbeddedStudy {
        scenarios: per_scenario.into_iter().flatten().collect(),
        long_run,
        periods: periods.into_iter().flatten().collect(),
        smallest_period_within_tolerance: smallest,
    })
}

/// Per controller, the smallest period from which up (longest first) every
/// period holds the tolerance; `by_period[i]` is [`PERIODS`]`[i]`'s runs.
fn smallest_periods(by_period: &[Vec<Comparison>]) -> Vec<(String, Option<f64>)> {
    let Some(first) = by_period.first() else {
        return Vec::new();
    };
    (0..first.len())
        .map(|c| {
            let mut smallest = None;
            for runs in by_period {
                match runs.get(c) {
                    Some(r) if r.relative_rms_difference <= TOLERANCE => {
                        smallest = Some(r.period_s)
                    }
                    _ => break,
                }
            }
            (first[c].controller.clone(), smallest)
        })
        .collect()
}

/// Runs the suite and writes `out` (replaced as a whole): `report.md`,
/// `report.html`, `metrics.json`.
pub fn embedded(out: &Path) -> Result<(EmbeddedStudy, Vec<String>), ReproduceError> {
    let bundle = Bundle::open(out)?;
    let s = study()?;
    let doc = document(&s);
    let metrics = serde_json::to_value(&s).map_err(ReproduceError::failed)?;
    let files = bundle.commit(&doc, &metrics)?;
    Ok((s, files))
}

fn rows(runs: &[Comparison]) -> Vec<Vec<String>> {
    runs.iter()
        .map(|c| {
            vec![
                c.scenario.clone(),
                c.controller.clone(),
                format!("{}", c.period_s),
                format!("{}", c.duration_s),
                c.rms_f64
                    .iter()
                    .map(|v| format!("{v:.6e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                format!("{:.3e}", c.relative_rms_difference),
                format!("{:.3e}", c.max_position_difference),
            ]
        })
        .collect()
}

const HEADER: [&str; 7] = [
    "scenario",
    "controller",
    "Ts (s)",
    "T (s)",
    "RMS e, f64",
    "|ΔRMS|/RMS",
    "max |Δy|",
];

/// The report.
fn document(s: &EmbeddedStudy) -> Document {
    let mut d = Document::new("f32 against f64: the error the embedded law adds");
    d.para(
        "Each controller's discrete law in f32 (the firmware's own code, run on the host; \
         `esosmc pil` shows the emulated Cortex-M4F's trajectory to be the same bits) against \
         the host's f64 sampled loop at the same period, the plant integrated in f64 in both. \
         |ΔRMS|/RMS is the relative difference of the RMS tracking error; max |Δy| the \
         largest difference of the positions over the run.",
    );
    d.heading(2, "The paper's cases and the arm");
    d.para(
        "Continuous scenarios are sampled at their output step with forward Euler; the arm at \
         its own 1 kHz with its noise, encoders, limits and delay.",
    );
    d.table(&HEADER, rows(&s.scenarios));
    d.heading(2, "A long run");
    d.para(format!(
        "Case 2 for {LONG_RUN_FACTOR} times its duration: the PID surface's integral state \
         accumulates in f32 for the whole run."
    ));
    d.table(&HEADER, rows(&s.long_run));
    d.heading(2, "The sample period");
    d.para(format!(
        "Case 2 over Ts from {} s down to {} s (forward Euler): a shorter period makes each \
         Euler increment Ts·ẋ smaller against the state it is added to, so more of it is lost \
         to f32 rounding.",
        PERIODS[0],
        PERIODS[PERIODS.len() - 1]
    ));
    d.table(&HEADER, rows(&s.periods));
    let items = s
        .smallest_period_within_tolerance
        .iter()
        .map(|(c, p)| match p {
            Some(p) => format!(
                "{c}: f32 holds the f64 RMS error within {} % down to Ts = {p} s",
                TOLERANCE * 100.0
            ),
            None => format!(
                "{c}: f32 misses the f64 RMS error by more than {} % already at Ts = {} s",
                TOLERANCE * 100.0,
                PERIODS[0]
            ),
        })
        .collect();
    d.bullets(items);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(controller: &str, period_s: f64, rel: f64) -> Comparison {
        Comparison {
            scenario: "case2".into(),
            controller: controller.into(),
            period_s,
            duration_s: 10.0,
            rms_f64: vec![1.0],
            rms_f32: vec![1.0 + rel],
            relative_rms_difference: rel,
            max_position_difference: 0.0,
        }
    }

    #[test]
    fn the_smallest_period_is_the_last_of_an_unbroken_run_within_tolerance() {
        let by_period = vec![
            vec![run("a", 1e-3, 1e-4), run("b", 1e-3, 0.5)],
            vec![run("a", 1e-4, 2e-3), run("b", 1e-4, 1e-4)],
            vec![run("a", 1e-5, 0.2), run("b", 1e-5, 1e-4)],
        ];
        assert_eq!(
            smallest_periods(&by_period),
            vec![("a".to_string(), Some(1e-4)), ("b".to_string(), None)]
        );
    }
}
