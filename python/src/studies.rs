//! The studies of the command line from Python: `esosmc tune`,
//! `esosmc montecarlo` (by shard, merged as `esosmc merge` merges) and
//! `esosmc model`, each returning the command's JSON document as text.

use crate::errors::{InputError, RunError};
use esosmc::model::inspect::{
    channel_names, is_urdf, plant_document, plant_report, robot_document, robot_terms,
    InspectError, ModelState,
};
use esosmc::model::rigid_body::RigidBodyModel;
use esosmc::scenario::Scenario;
use esosmc::studies::montecarlo::{
    read_samples_csv, samples_csv, summarise, MonteCarlo, MonteCarloError, PERCENTILES,
};
use esosmc::studies::shard::Shard;
use esosmc::studies::tune::{Start, TuneError, Tuning};
use pyo3::prelude::*;
use serde_json::json;

/// Bad input, with the command line's text.
fn input(e: impl ToString) -> PyErr {
    InputError::new_err(e.to_string())
}

/// A failed run, with the command line's text.
fn failed(e: impl ToString) -> PyErr {
    RunError::new_err(e.to_string())
}

/// A study's document as the command writes it (pretty JSON, without the
/// final newline).
fn pretty(doc: &serde_json::Value) -> PyResult<String> {
    serde_json::to_string_pretty(doc).map_err(failed)
}

/// The start of a tune: the file's values, or Gao's bandwidth rule with
/// tracking bandwidth `omega_c` and `ωo = ratio · ωc` (`--rule bandwidth`).
fn tune_start(omega_c: Option<f64>, ratio: f64) -> PyResult<Start> {
    match omega_c {
        None => Ok(Start::File),
        Some(w) if w > 0.0 && w.is_finite() && ratio > 0.0 && ratio.is_finite() => {
            Ok(Start::Bandwidth { omega_c: w, ratio })
        }
        Some(_) => Err(input(TuneError::NoOmegaC)),
    }
}

/// `esosmc tune`: tunes every controller of `[tune]` in the scenario `text`
/// (named `name`) and returns the document of `tune.json` (`file`, `budget`,
/// `seed`, `controllers`). A controller whose best candidate still violates a
/// constraint is a failed run, as the command's exit 1.
#[pyfunction]
#[pyo3(signature = (text, name, budget=None, seed=None, omega_c=None, ratio=5.0))]
pub fn tune_document(
    py: Python<'_>,
    text: String,
    name: String,
    budget: Option<usize>,
    seed: Option<u64>,
    omega_c: Option<f64>,
    ratio: f64,
) -> PyResult<String> {
    let start = tune_start(omega_c, ratio)?;
    let t = Tuning::from_text(text, name, budget, seed).map_err(input)?;
    let results = py.allow_threads(|| {
        t.tune
            .controllers
            .iter()
            .map(|c| t.run(c, start, &|| ()))
            .collect::<Result<Vec<_>, TuneError>>()
    });
    let results = results.map_err(failed)?;
    if let Some(r) = results.iter().find(|r| !r.feasible) {
        return Err(failed(format!(
            "{}: no candidate met every constraint of [tune] (best score {:.6e})",
            r.controller, r.objective
        )));
    }
    pretty(&esosmc::studies::tune_files::document(&t, &results))
}

/// A Monte Carlo study of the scenario `text`, validated before any work.
fn study(text: &str, name: &str, samples: usize, seed: u64, full: bool) -> PyResult<MonteCarlo> {
    MonteCarlo::from_text(text, name, samples, seed, full).map_err(|e| match e {
        MonteCarloError::Write(m) => failed(m),
        other => input(other),
    })
}

/// Validates a Monte Carlo study (as `esosmc montecarlo` before any run):
/// its number of runs (samples × controllers).
#[pyfunction]
pub fn montecarlo_runs(
    text: &str,
    name: &str,
    samples: usize,
    seed: u64,
    full: bool,
) -> PyResult<usize> {
    Ok(study(text, name, samples, seed, full)?.runs(Shard::WHOLE))
}

/// Shard `index` of `count` of a Monte Carlo study (`--shard I/K`): the
/// `samples.csv` of its samples `Shard { index, count }.range(samples)`,
/// header included.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_shard(
    py: Python<'_>,
    text: &str,
    name: &str,
    samples: usize,
    seed: u64,
    full: bool,
    index: usize,
    count: usize,
) -> PyResult<String> {
    let mc = study(text, name, samples, seed, full)?;
    if index >= count {
        return Err(input(format!(
            "shard {index} of {count}: expected 0 ≤ index < count"
        )));
    }
    let rows = py.allow_threads(|| mc.run(Shard { index, count }, || ()));
    let csv = samples_csv(&mc.meta, &rows).map_err(failed)?;
    String::from_utf8(csv).map_err(failed)
}

/// Merges the shards' `samples.csv` (in shard order) as `esosmc merge` does:
/// the whole study's `samples.csv` and the document of its `summary.json`.
#[pyfunction]
pub fn montecarlo_merge(
    text: &str,
    name: &str,
    samples: usize,
    seed: u64,
    full: bool,
    parts: Vec<String>,
) -> PyResult<(String, String)> {
    let mc = study(text, name, samples, seed, full)?;
    let mut rows = Vec::new();
    for (i, part) in parts.iter().enumerate() {
        let label = format!("shard {i}/{}", parts.len());
        rows.extend(read_samples_csv(&mc.meta, part.as_bytes(), &label).map_err(failed)?);
    }
    let summary = summarise(&mc.meta, &rows);
    let csv = samples_csv(&mc.meta, &rows).map_err(failed)?;
    let doc = json!({ "study": mc.meta, "percentiles": PERCENTILES, "controllers": summary });
    Ok((String::from_utf8(csv).map_err(failed)?, pretty(&doc)?))
}

/// An inspection error as a Python exception: [`InputError`] for the
/// input's, [`RunError`] for the evaluation's (the command's exit 2 and 1).
fn inspect_error(e: InspectError) -> PyErr {
    if e.is_input() {
        input(e)
    } else {
        failed(e)
    }
}

/// `esosmc model FILE --json`: the document of the URDF robot (a file named
/// `.urdf` or whose text starts with `<`) or of the scenario's plant in the
/// file `path`, at the state `q`, `dq`, `tau` (zeros where `None`).
#[pyfunction]
#[pyo3(signature = (path, q=None, dq=None, tau=None))]
pub fn model_file(
    path: std::path::PathBuf,
    q: Option<Vec<f64>>,
    dq: Option<Vec<f64>>,
    tau: Option<Vec<f64>>,
) -> PyResult<String> {
    if is_urdf(&path) {
        let robot = RigidBodyModel::from_urdf_file(&path).map_err(input)?;
        let state = ModelState::from_lists(q, dq, tau, &robot.joint_names(), "joints")
            .map_err(inspect_error)?;
        let terms = robot_terms(&robot, &state).map_err(inspect_error)?;
        return pretty(&robot_document(&robot, &terms));
    }
    plant_json(Scenario::from_file(&path).map_err(input)?, q, dq, tau)
}

/// `esosmc model --json` of the scenario `text` (named `name` in errors).
#[pyfunction]
#[pyo3(signature = (text, name, q=None, dq=None, tau=None))]
pub fn model_scenario(
    text: &str,
    name: &str,
    q: Option<Vec<f64>>,
    dq: Option<Vec<f64>>,
    tau: Option<Vec<f64>>,
) -> PyResult<String> {
    plant_json(Scenario::from_toml(text, name).map_err(input)?, q, dq, tau)
}

/// The document of a scenario's plant at the state of the lists.
fn plant_json(
    scenario: Scenario,
    q: Option<Vec<f64>>,
    dq: Option<Vec<f64>>,
    tau: Option<Vec<f64>>,
) -> PyResult<String> {
    let plant = scenario.plant;
    let state = ModelState::from_lists(q, dq, tau, &channel_names(&plant), "channels")
        .map_err(inspect_error)?;
    let report = plant_report(&plant, &state).map_err(inspect_error)?;
    pretty(&plant_document(&plant, &report))
}
