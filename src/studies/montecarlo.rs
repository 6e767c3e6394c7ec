//! Monte Carlo studies (`esosmc montecarlo FILE --samples N`): every
//! controller of a scenario run on N scenarios drawn from its
//! `[uncertainty]` table.
//!
//! Sample `i` draws its keys, in the table's order, from a ChaCha8 stream
//! seeded by `(seed, i)` alone ([`draws`]): the samples of any shard
//! (`--shard I/K`) and any thread count are the same, and the rows of the
//! parts, merged in sample order ([`merge`]), give the bytes of the unsharded
//! run. Per controller, channel and metric the summary gives the 5th, 50th,
//! 95th and 99th percentiles (linear interpolation between order
//! statistics, numpy's default) over the samples that finished, and the
//! probability of failure: the fraction of samples that diverged, were not
//! valid scenarios, or violated a `[tune.constraints]` bound.

use super::evaluate::{evaluate, evaluate_tracking, Evaluation, Status};
use super::shard::Shard;
use super::sweep::value_text;
use super::tables::{number, Constraints, Distribution, Metric, StudyTables, Uncertainty};
use crate::scenario::{GeneratedError, Scenario, ScenarioError};
use crate::sim::lanes;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal};
use std::path::Path;

/// Why a Monte Carlo study cannot start or its parts cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MonteCarloError {
    /// The file or its tables are not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The file has no `[uncertainty]` table.
    #[error("{0}: no [uncertainty] table: give the keys to draw, [[uncertainty.parameter]]")]
    NoUncertainty(String),
    /// `--samples 0`, or more than [`MAX_SAMPLES`].
    #[error("--samples must be 1 … {MAX_SAMPLES}, found {0}")]
    Samples(usize),
    /// A part that cannot be read or does not belong with the others.
    #[error("{0}")]
    Part(String),
    /// The output folder cannot be written.
    #[error(transparent)]
    Output(#[from] crate::files::destination::OutputError),
    /// A file of the study cannot be written.
    #[error("{0}")]
    Write(String),
}

/// The most samples of one study.
pub const MAX_SAMPLES: usize = 10_000_000;

/// A Monte Carlo study, ready to run.
#[derive(Debug)]
pub struct MonteCarlo {
    /// What the study is (written in every part).
    pub meta: Meta,
    base: toml::Value,
    uncertainty: Uncertainty,
    constraints: Constraints,
    /// The file's own scenario.
    pub scenario: Scenario,
}

/// What identifies a study: parts merge only when theirs are equal.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Meta {
    /// The scenario's name.
    pub scenario: String,
    /// The file as given.
    pub file: String,
    /// The seed.
    pub seed: u64,
    /// The number of samples of the whole study.
    pub samples: usize,
    /// Every metric (`--full`) or the tracking ones.
    pub full: bool,
    /// The drawn keys, in order.
    pub keys: Vec<String>,
    /// The controllers, in order.
    pub controllers: Vec<String>,
}

/// One row of `samples.csv`: one sample, controller and channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The sample's index.
    pub sample: usize,
    /// The drawn values, as text.
    pub draws: Vec<String>,
    /// The controller.
    pub controller: String,
    /// The channel.
    pub channel: String,
    /// `ok`, `violated`, `invalid`, `diverged`, `stopped`, `not-finite`.
    pub status: String,
    /// The values of [`Metric::ALL`], `None` where undefined.
    pub values: Vec<Option<f64>>,
    /// Why it failed, or what it violated.
    pub detail: String,
}

/// `u` uniform on (0, 1), never 0 or 1: 53 random bits and a half.
fn open_unit(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// `Φ⁻¹` of a standard normal truncated to `[a, b]`, at `u` in (0, 1).
fn truncated_standard_normal(a: f64, b: f64, u: f64) -> f64 {
    let Ok(n) = Normal::new(0.0, 1.0) else {
        return 0.0;
    };
    let (pa, pb) = (n.cdf(a), n.cdf(b));
    n.inverse_cdf(pa + u * (pb - pa)).clamp(a, b)
}

impl Distribution {
    /// A value of the distribution by its inverse CDF at a uniform draw.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> toml::Value {
        let u = open_unit(rng);
        let v = match *self {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => mean + std * truncated_standard_normal((low - mean) / std, (high - mean) / std, u),
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                let m = median.ln();
                let a = if low > 0.0 {
                    (low.ln() - m) / sigma
                } else {
                    f64::NEG_INFINITY
                };
                let b = (high.ln() - m) / sigma;
                (m + sigma * truncated_standard_normal(a, b, u)).exp()
            }
            Distribution::Seed => return toml::Value::Integer((rng.next_u64() >> 32) as i64),
        };
        toml::Value::Float(v)
    }
}

/// The values sample `index` draws for each key of `u`, from the stream
/// `(seed, index)` alone.
pub fn draws(u: &Uncertainty, seed: u64, index: usize) -> Vec<toml::Value> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    u.keys
        .iter()
        .map(|k| k.distribution.draw(&mut rng))
        .collect()
}

/// `base` with the drawn `values` applied (a `scale` key multiplies the
/// file's value), as a scenario; the label names the sample in errors.
pub fn apply(
    base: &toml::Value,
    u: &Uncertainty,
    values: &[toml::Value],
    label: &str,
) -> Result<Scenario, String> {
    let mut doc = base.clone();
    for (k, v) in u.keys.iter().zip(values) {
        let result = if k.scale {
            let f = number(v).unwrap_or(1.0);
            k.key.update(&mut doc, &mut |old| {
                toml::Value::Float(old.and_then(number).unwrap_or(f64::NAN) * f)
            })
        } else {
            k.key.set(&mut doc, v)
        };
        result.map_err(|e| format!("{}: {e}", k.key.key))?;
    }
    scenario_of(&doc, label)
}

/// The scenario of a document with keys set (a sample, a tune candidate),
/// [`Scenario::from_generated`]'s, its error in words; the label names it in
/// errors.
pub(crate) fn scenario_of(doc: &toml::Value, label: &str) -> Result<Scenario, String> {
    Scenario::from_generated(doc, || label.to_string()).map_err(|e| match e {
        GeneratedError::Serialise(e) => e.to_string(),
        GeneratedError::Scenario(e) => e.to_string(),
    })
}

/// The file as a TOML value.
pub(crate) fn document(text: &str, file: &str) -> Result<toml::Value, ScenarioError> {
    toml::from_str::<toml::Table>(text)
        .map(toml::Value::Table)
        .map_err(|e| ScenarioError {
            file: file.to_string(),
            line: None,
            key: None,
            message: e.to_string(),
        })
}

impl MonteCarlo {
    /// Reads and validates `file` and its tables, before any work.
    pub fn new(
        file: &Path,
        samples: usize,
        seed: u64,
        full: bool,
    ) -> Result<MonteCarlo, MonteCarloError> {
        let text = crate::scenario::read_input(file)?;
        Self::from_text(&text, &file.display().to_string(), samples, seed, full)
    }

    /// [`MonteCarlo::new`] of scenario text; `name` names it in errors.
    pub fn from_text(
        text: &str,
        name: &str,
        samples: usize,
        seed: u64,
        full: bool,
    ) -> Result<MonteCarlo, MonteCarloError> {
        let (text, name) = (text.to_string(), name.to_string());
        let scenario = Scenario::from_toml(&text, &name)?;
        let tables = StudyTables::from_toml(&text, &name, &scenario)?;
        let uncertainty = tables
            .uncertainty
            .ok_or_else(|| MonteCarloError::NoUncertainty(name.clone()))?;
        if !(1..=MAX_SAMPLES).contains(&samples) {
            return Err(MonteCarloError::Samples(samples));
        }
        let constraints = tables.tune.map(|t| t.constraints).unwrap_or_default();
        let full = full
            || constraints.max_abs_control.is_some()
            || constraints.max_control_tv.is_some()
            || constraints.stability_margin;
        let meta = Meta {
            scenario: scenario.name.clone(),
            file: name,
            seed,
            samples,
            full,
            keys: uncertainty.keys.iter().map(|k| k.key.key.clone()).collect(),
            controllers: scenario
                .controllers
                .iter()
                .map(|c| c.name.clone())
                .collect(),
        };
        Ok(MonteCarlo {
            base: document(&text, &meta.file)?,
            meta,
            uncertainty,
            constraints,
            scenario,
        })
    }

    /// The runs of one shard (`shard.range(samples)` × every controller).
    pub fn runs(&self, shard: Shard) -> usize {
        shard.range(self.meta.samples).len() * self.scenario.controllers.len()
    }

    /// Runs the samples of `shard`, in parallel; `done` after each run. The
    /// rows come in sample order, then controller, then channel.
    ///
    /// The samples go in chunks of 64 to the threads; in a chunk, the
    /// tracking-only runs the lanes support run four at a time
    /// ([`lanes::run_tracking`]), the others one by one. A sample's rows do
    /// not depend on its chunk, so neither on the shard nor the threads.
    pub fn run(&self, shard: Shard, done: impl Fn() + Sync) -> Vec<Row> {
        let range = shard.range(self.meta.samples);
        let starts: Vec<usize> = range.clone().step_by(CHUNK).collect();
        let rows: Vec<Vec<Row>> = starts
            .into_par_iter()
            .map(|start| self.chunk_rows(start..(start + CHUNK).min(range.end), &done))
            .collect();
        rows.into_iter().flatten().collect()
    }

    /// The rows of the samples `samples`, every controller.
    fn chunk_rows(&self, samples: std::ops::Range<usize>, done: &(impl Fn() + Sync)) -> Vec<Row> {
        let controllers = self.scenario.controllers.len();
        let drawn: Vec<Drawn> = samples.map(|i| self.draw(i)).collect();
        // Every (sample, controller) run, in row order.
        let mut evaluations: Vec<Option<Evaluation>> = Vec::new();
        let mut lane_runs: Vec<(&Scenario, usize)> = Vec::new();
        for d in &drawn {
            for c in 0..controllers {
                evaluations.push(match &d.scenario {
                    Err(_) => None,
                    Ok(s) if self.meta.full => {
                        let e = evaluate(s, c, true, &self.constraints);
                        done();
                        Some(e)
                    }
                    Ok(s) => {
                        lane_runs.push((s, c));
                        None
                    }
                });
            }
        }
        let mut lane_results = lanes::run_tracking(&lane_runs).into_iter();
        let mut rows = Vec::new();
        for (k, e) in evaluations.into_iter().enumerate() {
            let (d, c) = (&drawn[k / controllers], k % controllers);
            let e = match (&d.scenario, e) {
                (Ok(s), None) => {
                    let run = lane_results.next().expect("one result per lane run");
                    done();
                    Ok(evaluate_tracking(s, c, run, &self.constraints))
                }
                (Ok(_), Some(e)) => Ok(e),
                (Err(why), _) => Err(why.as_str()),
            };
            rows.extend(self.rows_of(d, c, e.as_ref().map_err(|why| *why)));
        }
        rows
    }

    /// Sample `i`'s draws and its scenario (or why it is not valid).
    fn draw(&self, i: usize) -> Drawn {
        let values = draws(&self.uncertainty, self.meta.seed, i);
        let texts: Vec<String> = values.iter().map(value_text).collect();
        let label = format!("{} (sample {i})", self.meta.file);
        Drawn {
            sample: i,
            scenario: apply(&self.base, &self.uncertainty, &values, &label),
            texts,
        }
    }

    /// The rows of controller `c` on sample `d`, from its evaluation (or why
    /// the sample is not a valid scenario).
    fn rows_of(&self, d: &Drawn, c: usize, e: Result<&Evaluation, &str>) -> Vec<Row> {
        let channels: Vec<String> = (0..self.scenario.plant.channels())
            .map(|ch| self.scenario.plant.channel_name(ch))
            .collect();
        let row = |channel: &str, status: &str, values: Vec<Option<f64>>, detail: &str| Row {
            sample: d.sample,
            draws: d.texts.clone(),
            controller: self.meta.controllers[c].clone(),
            channel: channel.to_string(),
            status: status.to_string(),
            values,
            detail: detail.to_string(),
        };
        let none = vec![None; Metric::ALL.len()];
        let e = match e {
            Ok(e) => e,
            Err(why) => {
                return channels
                    .iter()
                    .map(|ch| row(ch, "invalid", none.clone(), why))
                    .collect()
            }
        };
        match &e.status {
            Status::Failed(..) => channels
                .iter()
                .map(|ch| row(ch, e.status.word(), none.clone(), e.status.detail()))
                .collect(),
            _ => channels
                .iter()
                .zip(&e.channels)
                .map(|(ch, v)| row(ch, e.status.word(), v.to_vec(), e.status.detail()))
                .collect(),
        }
    }
}

/// Samples per chunk of work ([`MonteCarlo::run`]): enough to fill the
/// lanes, few enough to keep both threads busy to the end.
const CHUNK: usize = 64;

/// One sample: its index, its draws as text, its scenario.
struct Drawn {
    sample: usize,
    texts: Vec<String>,
    scenario: Result<Scenario, String>,
}

/// The `p`-th percentile (0-100) of `sorted` (ascending, not empty), linear
/// between order statistics: `x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋])` with
/// `h = (n − 1) p / 100` (numpy's default).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p / 100.0;
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The percentiles of the summary.
pub const PERCENTILES: [f64; 4] = [5.0, 50.0, 95.0, 99.0];

/// The summary of one metric of one controller and channel.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MetricSummary {
    /// The metric.
    pub metric: &'static str,
    /// Samples with a value.
    pub count: usize,
    /// [`PERCENTILES`] in order.
    pub percentiles: [f64; 4],
    /// The values, ascending (for figures).
    #[serde(skip)]
    pub sorted: Vec<f64>,
}

/// One controller's summary.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ControllerSummary {
    /// Its name.
    pub controller: String,
    /// Samples run.
    pub samples: usize,
    /// Samples that failed (diverged, invalid, violated a constraint).
    pub failures: usize,
    /// `failures / samples`.
    pub probability_of_failure: f64,
    /// Per channel: its name and metrics.
    pub channels: Vec<(String, Vec<MetricSummary>)>,
}

/// The summary of `rows` (every sample of a study) per controller of `meta`.
pub fn summarise(meta: &Meta, rows: &[Row]) -> Vec<ControllerSummary> {
    meta.controllers
        .iter()
        .map(|name| {
            let mine: Vec<&Row> = rows.iter().filter(|r| &r.controller == name).collect();
            let mut failed: Vec<usize> = mine
                .iter()
                .filter(|r| r.status != "ok")
                .map(|r| r.sample)
                .collect();
            failed.dedup();
            let mut channels: Vec<String> = Vec::new();
            for r in &mine {
                if !channels.contains(&r.channel) {
                    channels.push(r.channel.clone());
                }
            }
            let channels = channels
                .into_iter()
                .map(|ch| {
                    let here: Vec<&&Row> = mine.iter().filter(|r| r.channel == ch).collect();
                    let metrics = (0..Metric::ALL.len())
                        .filter_map(|m| {
                            let mut v: Vec<f64> = here.iter().filter_map(|r| r.values[m]).collect();
                            v.sort_by(f64::total_cmp);
                            (!v.is_empty()).then(|| MetricSummary {
                                metric: Metric::ALL[m].1,
                                count: v.len(),
                                percentiles: PERCENTILES.map(|p| percentile(&v, p)),
                                sorted: v,
                            })
                        })
                        .collect();
                    (ch, metrics)
                })
                .collect();
            ControllerSummary {
                controller: name.clone(),
                samples: meta.samples,
                failures: failed.len(),
                probability_of_failure: failed.len() as f64 / meta.samples as f64,
                channels,
            }
        })
        .collect()
}

/// The header of `samples.csv`.
fn header(meta: &Meta) -> Vec<String> {
    let mut h = vec!["sample".to_string()];
    h.extend(meta.keys.iter().cloned());
    h.extend(["controller", "channel", "status"].map(String::from));
    h.extend(Metric::ALL.iter().map(|(_, n)| n.to_string()));
    h.push("detail".to_string());
    h
}

/// `samples.csv`: one row per sample, controller and channel.
pub fn samples_csv(meta: &Meta, rows: &[Row]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(meta))?;
    for r in rows {
        let mut rec = vec![r.sample.to_string()];
        rec.extend(r.draws.iter().cloned());
        rec.extend([r.controller.clone(), r.channel.clone(), r.status.clone()]);
        rec.extend(
            r.values
                .iter()
                .map(|v| v.map_or(String::new(), |v| v.to_string())),
        );
        rec.push(r.detail.clone());
        w.write_record(&rec)?;
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// Reads the rows of a `samples.csv` written by [`samples_csv`] for `meta`.
pub fn read_samples_csv(meta: &Meta, bytes: &[u8], name: &str) -> Result<Vec<Row>, String> {
    let mut r = csv::Reader::from_reader(bytes);
    let want = header(meta);
    let got: Vec<String> = r
        .headers()
        .map_err(|e| format!("{name}: {e}"))?
        .iter()
        .map(String::from)
        .collect();
    if got != want {
        return Err(format!("{name}: its columns are not those of the study"));
    }
    let k = meta.keys.len();
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{name}: {e}"))?;
        let bad = |what: &str| format!("{name}: row {}: {what}", line + 1);
        let field = |i: usize| rec.get(i).unwrap_or_default().to_string();
        let values = (0..Metric::ALL.len())
            .map(|m| {
                let t = field(k + 4 + m);
                if t.is_empty() {
                    Ok(None)
                } else {
                    t.parse::<f64>().map(Some).map_err(|_| bad("not a number"))
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(Row {
            sample: field(0).parse().map_err(|_| bad("no sample index"))?,
            draws: (1..=k).map(field).collect(),
            controller: field(k + 1),
            channel: field(k + 2),
            status: field(k + 3),
            values,
            detail: field(k + 4 + Metric::ALL.len()),
        });
    }
    Ok(rows)
}

/// `summary.csv`: one row per controller, channel and metric.
pub fn summary_csv(summary: &[ControllerSummary]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "controller",
        "channel",
        "metric",
        "count",
        "p5",
        "p50",
        "p95",
        "p99",
        "probability_of_failure",
    ])?;
    for c in summary {
        for (ch, metrics) in &c.channels {
            for m in metrics {
                let mut rec = vec![
                    c.controller.clone(),
                    ch.clone(),
                    m.metric.to_string(),
                    m.count.to_string(),
                ];
                rec.extend(m.percentiles.iter().map(|p| p.to_string()));
                rec.push(c.probability_of_failure.to_string());
                w.write_record(&rec)?;
            }
        }
    }
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// Merges the rows of parts: each part is its meta, its shard and its rows.
/// The parts must be the K shards of one study, each once; the rows come
/// out in sample order.
pub fn merge(
    parts: Vec<(String, Meta, Shard, Vec<Row>)>,
) -> Result<(Meta, Vec<Row>), MonteCarloError> {
    let fail = |m: String| MonteCarloError::Part(m);
    let Some((first_name, meta, first_shard, _)) = parts.first().cloned() else {
        return Err(fail("give at least one part".into()));
    };
    let k = first_shard.count;
    let mut seen = vec![None::<String>; k];
    for (name, m, shard, _) in &parts {
        if m != &meta {
            return Err(fail(format!(
                "{name} is a part of another study than {first_name} (scenario, file, seed, \
                 samples, keys or controllers differ)"
            )));
        }
        if shard.count != k {
            return Err(fail(format!(
                "{name} is shard {shard}, {first_name} of {k} shards"
            )));
        }
        if let Some(other) = &seen[shard.index] {
            return Err(fail(format!("{name} and {other} are both shard {shard}")));
        }
        seen[shard.index] = Some(name.clone());
    }
    if let Some(i) = seen.iter().position(Option::is_none) {
        return Err(fail(format!("shard {i}/{k} is missing")));
    }
    let mut parts = parts;
    parts.sort_by_key(|p| p.2.index);
    let rows: Vec<Row> = parts.into_iter().flat_map(|p| p.3).collect();
    Ok((meta, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_as_numpy_does() {
        // numpy.percentile([1, 2, 3, 4], [0, 25, 50, 90, 100]) =
        // [1, 1.75, 2.5, 3.7, 4].
        let x = [1.0, 2.0, 3.0, 4.0];
        for (p, want) in [
            (0.0, 1.0),
            (25.0, 1.75),
            (50.0, 2.5),
            (90.0, 3.7),
            (100.0, 4.0),
        ] {
            approx::assert_relative_eq!(percentile(&x, p), want, max_relative = 1e-15);
        }
        assert_eq!(percentile(&[7.0], 99.0), 7.0);
    }

    #[test]
    fn draws_stay_in_their_truncation_and_have_their_moments() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let normal = Distribution::Normal {
            mean: 1.0,
            std: 0.5,
            low: 0.8,
            high: 2.0,
        };
        let uniform = Distribution::Uniform {
            low: 2.0,
            high: 4.0,
        };
        let n = 20_000;
        let (mut sum_u, mut sum_n) = (0.0, 0.0);
        for _ in 0..n {
            let v = number(&normal.draw(&mut rng)).unwrap();
            assert!((0.8..=2.0).contains(&v), "{v}");
            sum_n += v;
            sum_u += number(&uniform.draw(&mut rng)).unwrap();
        }
        // Uniform mean 3, σ/√n ≈ 0.004.
        assert!((sum_u / n as f64 - 3.0).abs() < 0.02);
        // The truncated normal's mean, μ + σ (φ(α) − φ(β)) / (Φ(β) − Φ(α)) with
        // α = −0.4, β = 2: 1 + 0.5 (0.36827 − 0.05399) / (0.97725 − 0.34458) = 1.24838.
        assert!(
            (sum_n / n as f64 - 1.24838).abs() < 0.01,
            "{}",
            sum_n / n as f64
        );
    }
}
