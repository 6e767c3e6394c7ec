//! Tuning (`esosmc tune FILE`): each controller of `[tune]` searched over its
//! keys by CMA-ES for the smallest objective under hard constraints.
//!
//! The objective of a candidate is `J = Σ_ch Σ_m w_m · m_ch`, the weighted
//! metrics summed over the channels; with `[tune.robust]` it is the worst
//! case or a percentile of `J` over `samples` plants drawn from
//! `[uncertainty]` (the same plants, `(seed, j)` for `j < samples`, for every
//! candidate). A candidate that violates a constraint scores
//! [`VIOLATED`] `+ min(J, 1e9)`; one whose run fails (diverges, is not a valid
//! scenario, a metric undefined) scores [`FAILED`]: every feasible candidate
//! beats every infeasible one.
//!
//! The search runs in the unit cube: key `i` is `low + (high − low) z_i`
//! (`low · (high/low)^z_i` on a log scale) with `z` reflected into [0, 1].
//! Why CMA-ES (the `cmaes` crate): on the paper's cases it reached a lower
//! objective than a random search of the same budget (BENCHMARKS.md,
//! "Tuning"), it needs no gradient (the metrics of a sliding-mode loop are
//! not smooth in the gains), it is invariant to the scaling of the keys, and
//! its population is evaluated in parallel with results that do not depend
//! on the thread count. The start is the file's values, or `--rule
//! bandwidth`'s ([`bandwidth_rule`]).

use super::evaluate::{evaluate, evaluate_tracking, Evaluation, Status};
use super::montecarlo::{apply, document, draws, percentile, scenario_of};
use super::tables::{number, RobustForm, StudyTables, Tune, TunedController, Uncertainty};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::lanes;
use cmaes::{CMAESOptions, DVector};
use std::path::Path;

/// The score of a candidate that violates a constraint (plus its objective,
/// at most 1e9).
pub const VIOLATED: f64 = 1e9;
/// The score of a candidate whose run fails.
pub const FAILED: f64 = 1e12;

/// Why a tune cannot start or failed.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The file or its tables are not valid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The file has no `[tune]` table.
    #[error("{0}: no [tune] table: give the objective and the keys to tune")]
    NoTune(String),
    /// `--rule bandwidth` without a positive ωc.
    #[error("--rule bandwidth needs --omega-c greater than zero")]
    NoOmegaC,
    /// The optimiser refused its options.
    #[error("the optimiser: {0}")]
    Optimiser(String),
    /// A tuned file cannot be written.
    #[error("{0}")]
    Edit(String),
}

/// The start of the search: the file's values, or Gao's bandwidth rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// The values in the file.
    File,
    /// [`bandwidth_rule`] with tracking bandwidth `omega_c` and observer
    /// bandwidth `ratio · omega_c`.
    Bandwidth {
        /// ωc (rad/s).
        omega_c: f64,
        /// ωo / ωc (Gao: 3-10).
        ratio: f64,
    },
}

/// Gao's bandwidth rule for a key named `name` (its last part) of a
/// controller of kind `kind`, with ωo = ratio · ωc: observer bandwidth ωo;
/// ADRC `controller_bandwidth` ωc; PD surface `c1 = ωc` (the sliding pole at
/// −ωc); PID surface `c1 = 2ωc`, `c2 = ωc²` (a double pole at −ωc); PID
/// poles at (s + ωc)³: `kp = 3ωc²`, `ki = ωc³`, `kd = 3ωc`, derivative filter
/// `1/ωo`, anti-windup gain ωc. `None` for a key the rule does not set.
pub fn bandwidth_rule(kind: &str, name: &str, omega_c: f64, ratio: f64) -> Option<f64> {
    let wo = ratio * omega_c;
    let wc = omega_c;
    Some(match (kind, name) {
        (_, "observer_bandwidth") => wo,
        ("adrc", "controller_bandwidth") => wc,
        ("eso-smc", "c1") => wc,
        ("eso-pidsmc", "c1") => 2.0 * wc,
        ("eso-pidsmc", "c2") => wc * wc,
        ("pid", "kp") => 3.0 * wc * wc,
        ("pid", "ki") => wc * wc * wc,
        ("pid", "kd") => 3.0 * wc,
        ("pid", "derivative_filter_s") => 1.0 / wo,
        ("pid", "anti_windup_gain") => wc,
        _ => return None,
    })
}

/// A tune, validated and ready to run.
#[derive(Debug)]
pub struct Tuning {
    /// The file as given.
    pub file: String,
    /// The file's text.
    pub text: String,
    base: toml::Value,
    /// The file's scenario.
    pub scenario: Scenario,
    /// The `[tune]` table (budget and seed as overridden).
    pub tune: Tune,
    uncertainty: Option<Uncertainty>,
}

/// One controller's tune.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TuneResult {
    /// The controller.
    pub controller: String,
    /// Its keys (full paths).
    pub keys: Vec<String>,
    /// The start.
    pub start: Vec<f64>,
    /// The score of the start.
    pub start_objective: f64,
    /// The best values found.
    pub best: Vec<f64>,
    /// Their score.
    pub objective: f64,
    /// Whether the best meets every constraint.
    pub feasible: bool,
    /// Evaluations made.
    pub evaluations: usize,
    /// `(evaluations, best score so far)` after each generation.
    pub history: Vec<(usize, f64)>,
    /// The restart that found it (0 for the first).
    pub restart: usize,
    /// `(restart, best score)` of every restart run, in order.
    pub restarts: Vec<(usize, f64)>,
}

impl Tuning {
    /// Reads and validates `file` and its tables; `budget` and `seed`
    /// override the table's.
    pub fn new(file: &Path, budget: Option<usize>, seed: Option<u64>) -> Result<Tuning, TuneError> {
        let text = crate::scenario::read_input(file)?;
        Self::from_text(text, file.display().to_string(), budget, seed)
    }

    /// [`Tuning::new`] of scenario `text`; `name` names it in errors.
    pub fn from_text(
        text: String,
        name: String,
        budget: Option<usize>,
        seed: Option<u64>,
    ) -> Result<Tuning, TuneError> {
        let scenario = Scenario::from_toml(&text, &name)?;
        let tables = StudyTables::from_toml(&text, &name, &scenario)?;
        let mut tune = tables.tune.ok_or_else(|| TuneError::NoTune(name.clone()))?;
        tune.budget = budget.unwrap_or(tune.budget).max(2);
        tune.seed = seed.unwrap_or(tune.seed);
        Ok(Tuning {
            base: document(&text, &name)?,
            file: name,
            text,
            scenario,
            tune,
            uncertainty: tables.uncertainty,
        })
    }

    /// The values of `c`'s keys in `doc` (the first element for `[*]`).
    fn file_values(&self, c: &TunedController) -> Vec<f64> {
        c.keys
            .iter()
            .map(|k| {
                let mut found = None;
                let mut d = self.base.clone();
                let _ = k.key.update(&mut d, &mut |old| {
                    if found.is_none() {
                        found = old.and_then(number);
                    }
                    old.cloned().unwrap_or(toml::Value::Float(0.0))
                });
                found.unwrap_or(0.5 * (k.low + k.high)).clamp(k.low, k.high)
            })
            .collect()
    }

    /// The start of controller `c` (clamped into the bounds).
    pub fn start(&self, c: &TunedController, start: Start) -> Vec<f64> {
        let file = self.file_values(c);
        let Start::Bandwidth { omega_c, ratio } = start else {
            return file;
        };
        let kind = self.scenario.controllers[c.index].kind.as_str();
        c.keys
            .iter()
            .zip(file)
            .map(|(k, v)| {
                let name = k.key.key.rsplit('.').next().unwrap_or_default();
                bandwidth_rule(kind, name, omega_c, ratio).map_or(v, |r| r.clamp(k.low, k.high))
            })
            .collect()
    }

    /// The document with `c`'s keys set to `values`.
    pub fn with_values(&self, c: &TunedController, values: &[f64]) -> Result<toml::Value, String> {
        let mut doc = self.base.clone();
        for (k, v) in c.keys.iter().zip(values) {
            k.key
                .set(&mut doc, &toml::Value::Float(*v))
                .map_err(|e| e.to_string())?;
        }
        Ok(doc)
    }

    /// The score of `c` at `values` (see the module documentation).
    pub fn score(&self, c: &TunedController, values: &[f64]) -> f64 {
        let Ok(doc) = self.with_values(c, values) else {
            return FAILED;
        };
        let label = format!("{} (tune candidate)", self.file);
        match (&self.tune.robust, &self.uncertainty) {
            (Some(robust), Some(u)) => {
                let mut plants = Vec::with_capacity(robust.samples);
                for j in 0..robust.samples {
                    let drawn = draws(u, self.tune.seed, j);
                    let Ok(s) = apply(&doc, u, &drawn, &label) else {
                        return FAILED;
                    };
                    plants.push(s);
                }
                let mut scores = self.scores_of(&plants, c.index);
                scores.sort_by(f64::total_cmp);
                match robust.form {
                    RobustForm::Worst => scores.last().copied().unwrap_or(FAILED),
                    RobustForm::Percentile(p) => percentile(&scores, p),
                }
            }
            _ => match scenario_of(&doc, &label) {
                Ok(s) => self.score_of(&s, c.index),
                Err(_) => FAILED,
            },
        }
    }

    /// The start of `c` as a point of the unit cube the search runs in.
    pub fn start_unit(&self, c: &TunedController, start: Start) -> Vec<f64> {
        c.keys
            .iter()
            .zip(self.start(c, start))
            .map(|(k, v)| to_unit(k.low, k.high, k.log, v))
            .collect()
    }

    /// The values of `c`'s keys at the point `z` of the unit cube (each
    /// coordinate reflected into [0, 1], then mapped onto its key's bounds).
    pub fn values_at(&self, c: &TunedController, z: &[f64]) -> Vec<f64> {
        c.keys
            .iter()
            .zip(z)
            .map(|(k, z)| from_unit(k.low, k.high, k.log, reflect(*z)))
            .collect()
    }

    /// The score of `c` at the point `z` of the unit cube: the problem every
    /// optimiser sees (`cargo bench --bench optimiser` compares them on it).
    pub fn score_unit(&self, c: &TunedController, z: &[f64]) -> f64 {
        self.score(c, &self.values_at(c, z))
    }

    /// The score of controller `c` on scenario `s`.
    pub fn score_of(&self, s: &Scenario, c: usize) -> f64 {
        let e = evaluate(s, c, !self.tune.tracking_only(), &self.tune.constraints);
        score_of_evaluation(&self.tune, &e)
    }

    /// The scores of controller `c` on each of `plants`: with the
    /// tracking-error metrics alone, the runs the lockstep lanes support go
    /// four at a time ([`lanes::run_tracking`], their metrics within 1e-12
    /// of the scalar runs'), else one by one ([`Self::score_of`]).
    pub fn scores_of(&self, plants: &[Scenario], c: usize) -> Vec<f64> {
        if !self.tune.tracking_only() {
            return plants.iter().map(|s| self.score_of(s, c)).collect();
        }
        let runs: Vec<(&Scenario, usize)> = plants.iter().map(|s| (s, c)).collect();
        let k = &self.tune.constraints;
        plants
            .iter()
            .zip(lanes::run_tracking(&runs))
            .map(|(s, run)| score_of_evaluation(&self.tune, &evaluate_tracking(s, c, run, k)))
            .collect()
    }

    /// Tunes controller `c` from `start` with every restart of `[tune]`
    /// (`restarts`), returning the best ([`best_restart`]); `done` after each
    /// evaluation.
    pub fn run(
        &self,
        c: &TunedController,
        start: Start,
        done: &(dyn Fn() + Sync),
    ) -> Result<TuneResult, TuneError> {
        let all = self.run_restarts(c, start, 0..self.tune.restarts, done)?;
        best_restart(all).ok_or_else(|| TuneError::Optimiser("no restart ran".into()))
    }

    /// The restarts `restarts` of controller `c`'s tune, in order (a shard's
    /// part of them: [`crate::studies::shard::Shard::range`]).
    pub fn run_restarts(
        &self,
        c: &TunedController,
        start: Start,
        restarts: std::ops::Range<usize>,
        done: &(dyn Fn() + Sync),
    ) -> Result<Vec<TuneResult>, TuneError> {
        restarts
            .map(|r| self.run_restart(c, start, r, done))
            .collect()
    }

    /// Restart `restart` of controller `c`'s tune: CMA-ES from `start` with
    /// the seed [`restart_seed`]`(seed, restart)` and the whole budget.
    pub fn run_restart(
        &self,
        c: &TunedController,
        start: Start,
        restart: usize,
        done: &(dyn Fn() + Sync),
    ) -> Result<TuneResult, TuneError> {
        let z0 = self.start_unit(c, start);
        let start = self.start(c, start);
        let values = |z: &DVector<f64>| self.values_at(c, z.as_slice());
        let objective = |z: &DVector<f64>| {
            let v = self.score(c, &values(z));
            done();
            v
        };
        let mut cma = CMAESOptions::new(z0.clone(), 0.25)
            .max_function_evals(self.tune.budget)
            .seed(restart_seed(self.tune.seed, restart))
            .build(objective)
            .map_err(|e| TuneError::Optimiser(format!("{e:?}")))?;
        let mut history = Vec::new();
        loop {
            let end = cma.next_parallel();
            if let Some(best) = cma.overall_best_individual() {
                history.push((cma.function_evals(), best.value));
            }
            if end.is_some() {
                break;
            }
        }
        let start_objective = self.score(c, &start);
        let (best, objective) = match cma.overall_best_individual() {
            Some(b) if b.value < start_objective => (values(&b.point), b.value),
            _ => (start.clone(), start_objective),
        };
        Ok(TuneResult {
            controller: c.name.clone(),
            keys: c.keys.iter().map(|k| k.key.key.clone()).collect(),
            start,
            start_objective,
            best,
            objective,
            feasible: objective < VIOLATED,
            evaluations: cma.function_evals(),
            history,
            restart,
            restarts: vec![(restart, objective)],
        })
    }
}

/// The CMA-ES seed of restart `r`: the tune's `seed` itself for the first
/// (so one restart is the tune as it was), else the first number of the
/// ChaCha8 stream `(seed, r)`: it depends on `(seed, r)` alone, whichever
/// machine or shard runs the restart.
pub fn restart_seed(seed: u64, restart: usize) -> u64 {
    use rand::{RngCore, SeedableRng};
    if restart == 0 {
        return seed;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(restart as u64);
    rng.next_u64()
}

/// The best of one controller's restarts: the lowest score, the earliest
/// restart on a tie (so the choice does not depend on the order the restarts
/// arrive in), with the score of every restart in
/// [`TuneResult::restarts`], in restart order. `None` for no restart.
pub fn best_restart(mut all: Vec<TuneResult>) -> Option<TuneResult> {
    all.sort_by_key(|r| r.restart);
    let scores: Vec<(usize, f64)> = all.iter().map(|r| (r.restart, r.objective)).collect();
    let mut best = all
        .into_iter()
        .reduce(|a, b| if b.objective < a.objective { b } else { a })?;
    best.restarts = scores;
    Some(best)
}

/// The score of one evaluation under `tune`'s objective.
pub fn score_of_evaluation(tune: &Tune, e: &Evaluation) -> f64 {
    if matches!(e.status, Status::Failed(..)) {
        return FAILED;
    }
    let mut j = 0.0;
    for ch in &e.channels {
        for (m, w) in &tune.objective {
            match ch[*m as usize] {
                Some(v) if v.is_finite() => j += w * v,
                _ if *w == 0.0 => {}
                _ => return FAILED,
            }
        }
    }
    match e.status {
        Status::Violated(_) => VIOLATED + j.min(1e9),
        _ => j,
    }
}

/// `z` reflected into [0, 1] (a triangle wave of period 2).
fn reflect(z: f64) -> f64 {
    let m = z.rem_euclid(2.0);
    if m > 1.0 {
        2.0 - m
    } else {
        m
    }
}

/// The key's value at `z` in [0, 1].
fn from_unit(low: f64, high: f64, log: bool, z: f64) -> f64 {
    if log {
        (low.ln() + (high.ln() - low.ln()) * z)
            .exp()
            .clamp(low, high)
    } else {
        (low + (high - low) * z).clamp(low, high)
    }
}

/// `z` in [0, 1] of the key's value `v`.
fn to_unit(low: f64, high: f64, log: bool, v: f64) -> f64 {
    if log {
        (v.ln() - low.ln()) / (high.ln() - low.ln())
    } else {
        (v - low) / (high - low)
    }
}

/// The tuned file: the scenario text with every tuned key set in place
/// (comments and layout kept), for each controller's best values.
pub fn tuned_text(
    t: &Tuning,
    results: &[(&TunedController, &TuneResult)],
) -> Result<String, TuneError> {
    let mut doc: toml_edit::DocumentMut = t
        .text
        .parse()
        .map_err(|e: toml_edit::TomlError| TuneError::Edit(e.to_string()))?;
    for (c, r) in results {
        for (k, v) in c.keys.iter().zip(&r.best) {
            for key in k.key.concrete(&t.base) {
                super::sweep::set_in_document(&mut doc, &key, *v)
                    .map_err(|e| TuneError::Edit(e.to_string()))?;
            }
        }
    }
    Ok(doc.to_string())
}

/// A random search of the same budget (the baseline CMA-ES is measured
/// against): `budget` points uniform in the unit cube from the stream
/// `(seed, 0)`; the best score and its values.
pub fn random_search(t: &Tuning, c: &TunedController, budget: usize) -> (f64, Vec<f64>) {
    use rand::{RngCore, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(t.tune.seed);
    let points: Vec<Vec<f64>> = (0..budget)
        .map(|_| {
            c.keys
                .iter()
                .map(|k| {
                    let z = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    from_unit(k.low, k.high, k.log, z)
                })
                .collect()
        })
        .collect();
    use rayon::prelude::*;
    let scores: Vec<f64> = points.par_iter().map(|p| t.score(c, p)).collect();
    let mut best = (f64::INFINITY, Vec::new());
    for (s, p) in scores.into_iter().zip(points) {
        if s < best.0 {
            best = (s, p);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_cube_maps_to_the_bounds_and_back() {
        for z in [-0.3, 0.0, 0.25, 1.0, 1.7, 2.2] {
            let r = reflect(z);
            assert!((0.0..=1.0).contains(&r), "{z} → {r}");
        }
        assert_eq!(reflect(1.25), 0.75);
        assert_eq!(reflect(-0.25), 0.25);
        for log in [false, true] {
            let v = from_unit(2.0, 200.0, log, 0.5);
            let back = to_unit(2.0, 200.0, log, v);
            approx::assert_relative_eq!(back, 0.5, max_relative = 1e-12);
        }
        approx::assert_relative_eq!(from_unit(2.0, 200.0, true, 0.5), 20.0, max_relative = 1e-12);
    }

    #[test]
    fn the_bandwidth_rule_places_the_poles() {
        assert_eq!(bandwidth_rule("pid", "kp", 5.0, 3.0), Some(75.0));
        assert_eq!(bandwidth_rule("pid", "ki", 5.0, 3.0), Some(125.0));
        assert_eq!(
            bandwidth_rule("eso-smc", "observer_bandwidth", 5.0, 3.0),
            Some(15.0)
        );
        assert_eq!(bandwidth_rule("eso-pidsmc", "c2", 4.0, 3.0), Some(16.0));
        assert_eq!(bandwidth_rule("eso-smc", "k", 4.0, 3.0), None);
    }
}
