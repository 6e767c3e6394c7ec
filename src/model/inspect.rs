//! What `esosmc model FILE` reports, and the Python package's `esosmc.model`
//! with it: a URDF robot's joints and rigid-body terms, or a scenario plant's
//! channels and accelerations, at one state `(q, q̇)` and input `τ`.
//!
//! For a URDF robot the terms are `M(q)`, `C(q, q̇) q̇ + g(q)`, `g(q)` and
//! `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` (ABA), without the `<dynamics>`
//! damping and friction. For a scenario the acceleration is the plant's own,
//! `q̈ = f(q, q̇, z(0), u = τ, d = 0)`, and a rigid-body kind adds its terms.

use super::plant::Plant;
use super::rigid_body::terms::RigidBodyTerms;
use super::rigid_body::{Joint, LengthError, RigidBodyModel};
use serde_json::{json, Value};
use std::path::Path;

/// Why a model could not be reported at a state.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// A list of the wrong length (bad input).
    #[error("--{flag}: {given} values given, the model has {expected} {what} ({names})")]
    Count {
        /// The list's flag (`q`, `dq`, `tau`).
        flag: &'static str,
        /// Its length.
        given: usize,
        /// One per joint or channel.
        expected: usize,
        /// `joints` or `channels`.
        what: &'static str,
        /// Their names, comma-separated.
        names: String,
    },
    /// A value that is not a finite number (bad input).
    #[error("--{flag}: {value} is not a finite number")]
    NotFinite {
        /// The list's flag.
        flag: &'static str,
        /// The value.
        value: f64,
    },
    /// The model's acceleration is not finite at this state (a failed
    /// evaluation).
    #[error("the acceleration of joint {joint} is {value} at this state")]
    Acceleration {
        /// The joint or channel, from 1.
        joint: usize,
        /// Its acceleration.
        value: f64,
    },
    /// The rigid-body algorithms refused the state's lengths.
    #[error(transparent)]
    Length(#[from] LengthError),
}

impl InspectError {
    /// Whether the error is the input's (exit 2), not the evaluation's.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            InspectError::Count { .. } | InspectError::NotFinite { .. }
        )
    }
}

/// A state: one position, velocity and input per joint or channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelState {
    /// Positions (rad or m).
    pub q: Vec<f64>,
    /// Velocities.
    pub dq: Vec<f64>,
    /// Inputs: joint torques or forces, or a channel's `u`.
    pub tau: Vec<f64>,
}

impl ModelState {
    /// The state of the lists `q`, `dq`, `tau` (zeros where `None`) for the
    /// joints or channels `names` (`what` says which): each list one value
    /// per name, every value finite.
    pub fn from_lists(
        q: Option<Vec<f64>>,
        dq: Option<Vec<f64>>,
        tau: Option<Vec<f64>>,
        names: &[String],
        what: &'static str,
    ) -> Result<ModelState, InspectError> {
        let take = |flag: &'static str, list: Option<Vec<f64>>| {
            let Some(v) = list else {
                return Ok(vec![0.0; names.len()]);
            };
            if v.len() != names.len() {
                return Err(InspectError::Count {
                    flag,
                    given: v.len(),
                    expected: names.len(),
                    what,
                    names: names.join(", "),
                });
            }
            match v.iter().find(|x| !x.is_finite()) {
                Some(&value) => Err(InspectError::NotFinite { flag, value }),
                None => Ok(v),
            }
        };
        Ok(ModelState {
            q: take("q", q)?,
            dq: take("dq", dq)?,
            tau: take("tau", tau)?,
        })
    }
}

/// A file is read as URDF when its name ends `.urdf` or its text starts with
/// `<`; anything else is a scenario.
pub fn is_urdf(path: &Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        return true;
    }
    std::fs::read_to_string(path).is_ok_and(|t| t.trim_start().starts_with('<'))
}

/// An error unless every acceleration is finite.
fn finite(acc: &[f64]) -> Result<(), InspectError> {
    match acc.iter().position(|a| !a.is_finite()) {
        Some(i) => Err(InspectError::Acceleration {
            joint: i + 1,
            value: acc[i],
        }),
        None => Ok(()),
    }
}

/// A URDF robot's terms at a state, its acceleration finite.
pub fn robot_terms(
    robot: &RigidBodyModel,
    state: &ModelState,
) -> Result<RigidBodyTerms, InspectError> {
    let terms = robot.terms(&state.q, &state.dq, &state.tau)?;
    finite(&terms.acceleration)?;
    Ok(terms)
}

/// One joint as the document lists it.
fn joint_json(j: &Joint) -> Value {
    json!({
        "name": j.name,
        "type": j.kind,
        "parent": j.parent,
        "axis": j.axis().as_slice(),
        "limits": j.limits,
        "damping": j.damping,
        "friction": j.friction,
    })
}

/// The document of a URDF robot with its terms: `robot`, `joints` (names in
/// tree order), `joint_details`, `gravity_vector`, `mass_matrix`, `bias`,
/// `gravity`, `acceleration`.
pub fn robot_document(robot: &RigidBodyModel, terms: &RigidBodyTerms) -> Value {
    let details: Vec<_> = robot.joints.iter().map(joint_json).collect();
    json!({
        "robot": robot.name,
        "joints": robot.joint_names(),
        "joint_details": details,
        "gravity_vector": robot.gravity.as_slice(),
        "mass_matrix": terms.mass_matrix,
        "bias": terms.bias,
        "gravity": terms.gravity,
        "acceleration": terms.acceleration,
    })
}

/// A scenario plant at a state.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantReport {
    /// The channels' names.
    pub channels: Vec<String>,
    /// `q̈` per channel, with `u = τ`, `d = 0` and the internal states at
    /// their start.
    pub acceleration: Vec<f64>,
    /// The rigid-body terms of a kind that has them.
    pub rigid: Option<RigidBodyTerms>,
}

/// The channels' names of `plant`.
pub fn channel_names(plant: &Plant) -> Vec<String> {
    (0..plant.channels())
        .map(|c| plant.channel_name(c))
        .collect()
}

/// `plant` at `state` (one entry per channel of [`channel_names`]).
pub fn plant_report(plant: &Plant, state: &ModelState) -> Result<PlantReport, InspectError> {
    let channels = channel_names(plant);
    let n = channels.len();
    let mut x: Vec<f64> = state.q.iter().chain(&state.dq).copied().collect();
    x.resize(plant.state_len(), 0.0);
    plant.initial_internal(&mut x[2 * n..]);
    let mut derivative = vec![0.0; plant.state_len() - n];
    let zeros = vec![0.0; n];
    plant.derivative(0.0, &x, &state.tau, &zeros, &mut derivative);
    derivative.truncate(n);
    finite(&derivative)?;
    Ok(PlantReport {
        rigid: plant.rigid_body_terms(&state.q, &state.dq),
        channels,
        acceleration: derivative,
    })
}

/// The document of a scenario plant: `kind`, `channels`, `acceleration`,
/// `dynamics` and, for a rigid-body kind, `mass_matrix`, `bias`, `gravity`.
pub fn plant_document(plant: &Plant, report: &PlantReport) -> Value {
    let mut doc = json!({
        "kind": plant.kind(),
        "channels": report.channels,
        "acceleration": report.acceleration,
        "dynamics": plant.dynamics_formula(&|v| format!("{v}")),
    });
    if let (Some(t), Some(map)) = (&report.rigid, doc.as_object_mut()) {
        map.insert("mass_matrix".into(), json!(t.mass_matrix));
        map.insert("bias".into(), json!(t.bias));
        map.insert("gravity".into(), json!(t.gravity));
    }
    doc
}
