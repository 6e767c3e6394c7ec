//! The studies of the command line from Python: `esosmc tune`,
//! `esosmc montecarlo` (by shard, merged as `esosmc merge` merges) and
//! `esosmc model`, each returning the command's JSON document as text.

use crate::errors::{InputError, RunError};
use esosmc::model::plant::Plant;
use esosmc::model::rigid_body::terms::RigidBodyTerms;
use esosmc::model::rigid_body::{Joint, RigidBodyModel};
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
    pretty(&json!({
        "file": t.file,
        "budget": t.tune.budget,
        "seed": t.tune.seed,
        "controllers": results,
    }))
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

/// A model's state: one position, velocity and input per joint or channel.
struct State {
    q: Vec<f64>,
    dq: Vec<f64>,
    tau: Vec<f64>,
}

/// The lists `q`, `dq`, `tau` (zeros when `None`) for the joints or channels
/// `names`, refused as `esosmc model --q …` refuses them.
fn state(lists: Lists, names: &[String], what: &str) -> PyResult<State> {
    let take = |(flag, list): (&str, Option<Vec<f64>>)| -> PyResult<Vec<f64>> {
        let Some(v) = list else {
            return Ok(vec![0.0; names.len()]);
        };
        if v.len() != names.len() {
            return Err(input(format!(
                "--{flag}: {} values given, the model has {} {what} ({})",
                v.len(),
                names.len(),
                names.join(", ")
            )));
        }
        match v.iter().find(|x| !x.is_finite()) {
            Some(bad) => Err(input(format!("--{flag}: {bad} is not a finite number"))),
            None => Ok(v),
        }
    };
    let [q, dq, tau] = lists;
    Ok(State {
        q: take(q)?,
        dq: take(dq)?,
        tau: take(tau)?,
    })
}

/// A failed evaluation unless every acceleration is finite.
fn finite(acc: &[f64]) -> PyResult<()> {
    match acc.iter().position(|a| !a.is_finite()) {
        Some(i) => Err(failed(format!(
            "the acceleration of joint {} is {} at this state",
            i + 1,
            acc[i]
        ))),
        None => Ok(()),
    }
}

/// One joint of a URDF robot, as `esosmc model --json` lists it.
fn joint_json(j: &Joint) -> serde_json::Value {
    json!({
        "name": j.name,
        "type": j.kind,
        "parent": j.parent,
        "axis": j.axis.as_slice(),
        "limits": j.limits,
        "damping": j.damping,
        "friction": j.friction,
    })
}

/// The document of a URDF robot at a state: its joints and the rigid-body
/// terms `M(q)`, `C(q, q̇)q̇ + g(q)`, `g(q)` and `q̈ = M⁻¹(τ − C q̇ − g)`.
fn urdf_document(robot: &RigidBodyModel, s: Lists) -> PyResult<String> {
    let st = state(s, &robot.joint_names(), "joints")?;
    let terms = robot.terms(&st.q, &st.dq, &st.tau).map_err(failed)?;
    finite(&terms.acceleration)?;
    let details: Vec<_> = robot.joints.iter().map(joint_json).collect();
    pretty(&json!({
        "robot": robot.name,
        "joints": robot.joint_names(),
        "joint_details": details,
        "gravity_vector": robot.gravity.as_slice(),
        "mass_matrix": terms.mass_matrix,
        "bias": terms.bias,
        "gravity": terms.gravity,
        "acceleration": terms.acceleration,
    }))
}

/// The rigid-body terms of a plant that has them (the two-link arm).
fn rigid_terms(plant: &Plant, st: &State) -> Option<RigidBodyTerms> {
    let Plant::TwoLinkArm(arm) = plant else {
        return None;
    };
    let q = [st.q[0], st.q[1]];
    let dq = [st.dq[0], st.dq[1]];
    let [m11, m12, m22] = arm.mass_matrix(q);
    let c = arm.coriolis(q, dq);
    let g = arm.gravity_torque(q);
    Some(RigidBodyTerms {
        mass_matrix: vec![vec![m11, m12], vec![m12, m22]],
        bias: vec![c[0] + g[0], c[1] + g[1]],
        gravity: g.to_vec(),
        acceleration: Vec::new(),
    })
}

/// The document of a scenario's plant at a state: its channels, its
/// accelerations `q̈ = f(q, q̇, z, u, d = 0)` and, for the two-link arm, its
/// rigid-body terms.
fn plant_document(scenario: Scenario, s: Lists) -> PyResult<String> {
    let plant = scenario.plant;
    let names: Vec<String> = (0..plant.channels())
        .map(|c| plant.channel_name(c))
        .collect();
    let st = state(s, &names, "channels")?;
    let mut x: Vec<f64> = st.q.iter().chain(&st.dq).copied().collect();
    x.resize(plant.state_len(), 0.0);
    plant.initial_internal(&mut x[2 * names.len()..]);
    let mut derivative = vec![0.0; plant.state_len() - names.len()];
    let zeros = vec![0.0; names.len()];
    plant.derivative(0.0, &x, &st.tau, &zeros, &mut derivative);
    let acc = derivative[..names.len()].to_vec();
    finite(&acc)?;
    let mut doc = json!({
        "kind": plant.kind(),
        "channels": names,
        "acceleration": acc,
        "dynamics": plant.dynamics_formula(&|v| format!("{v}")),
    });
    if let (Some(t), Some(map)) = (rigid_terms(&plant, &st), doc.as_object_mut()) {
        map.insert("mass_matrix".into(), json!(t.mass_matrix));
        map.insert("bias".into(), json!(t.bias));
        map.insert("gravity".into(), json!(t.gravity));
    }
    pretty(&doc)
}

/// The state lists as `(flag, list)` pairs.
type Lists = [(&'static str, Option<Vec<f64>>); 3];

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
    let lists: Lists = [("q", q), ("dq", dq), ("tau", tau)];
    if is_urdf(&path) {
        let robot = RigidBodyModel::from_urdf_file(&path).map_err(input)?;
        return urdf_document(&robot, lists);
    }
    plant_document(Scenario::from_file(&path).map_err(input)?, lists)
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
    let scenario = Scenario::from_toml(text, name).map_err(input)?;
    plant_document(scenario, [("q", q), ("dq", dq), ("tau", tau)])
}

/// A file is read as URDF when its name ends `.urdf` or its text starts
/// with `<` (the command's rule).
fn is_urdf(path: &std::path::Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        return true;
    }
    std::fs::read_to_string(path).is_ok_and(|t| t.trim_start().starts_with('<'))
}
