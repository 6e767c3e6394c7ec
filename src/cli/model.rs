//! `esosmc model`.

use super::common::{emit, input_error, run_error, Failure};
use esosmc::model::plant::Plant;
use esosmc::model::rigid_body::terms::RigidBodyTerms;
use esosmc::model::rigid_body::{Joint, RigidBodyModel};
use esosmc::scenario::Scenario;
use serde_json::json;
use std::path::{Path, PathBuf};

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct ModelArgs {
    /// A URDF file (`.urdf`) or a scenario file (TOML).
    pub file: PathBuf,
    /// Joint positions, one per joint or channel, comma-separated (rad or m;
    /// a continuous joint takes an angle). Default: zeros.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub q: Option<Vec<f64>>,
    /// Joint velocities, one per joint or channel. Default: zeros.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub dq: Option<Vec<f64>>,
    /// Joint torques (or forces, or a channel's inputs), one per joint or
    /// channel. Default: zeros.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub tau: Option<Vec<f64>>,
    /// Print a JSON document: `joints` (or `channels`), `mass_matrix`,
    /// `bias`, `gravity`, `acceleration`.
    #[arg(long)]
    pub json: bool,
}

/// The state `--q`, `--dq`, `--tau` for `n` joints named `names`.
struct State {
    q: Vec<f64>,
    dq: Vec<f64>,
    tau: Vec<f64>,
}

/// `esosmc model FILE`: a URDF robot's joints and rigid-body terms, or a
/// scenario plant's channels and accelerations, at one state.
pub(crate) fn model(args: ModelArgs) -> Result<(), Failure> {
    if is_urdf(&args.file) {
        let robot = RigidBodyModel::from_urdf_file(&args.file).map_err(input_error)?;
        let state = state(&args, &robot.joint_names(), "joints")?;
        let terms = robot
            .terms(&state.q, &state.dq, &state.tau)
            .map_err(run_error)?;
        finite(&terms.acceleration)?;
        return emit(&if args.json {
            urdf_json(&robot, &terms)?
        } else {
            urdf_text(&robot, &state, &terms)
        });
    }
    let scenario = Scenario::from_file(&args.file).map_err(input_error)?;
    let plant = scenario.plant;
    let names: Vec<String> = (0..plant.channels())
        .map(|c| plant.channel_name(c))
        .collect();
    let state = state(&args, &names, "channels")?;
    let layout = plant.layout();
    let mut x: Vec<f64> = state.q.iter().chain(&state.dq).copied().collect();
    x.resize(layout.state_len(), 0.0);
    plant.initial_internal(&mut x[2 * names.len()..]);
    let mut derivative = vec![0.0; layout.state_len() - names.len()];
    plant.derivative(
        0.0,
        &x,
        &state.tau,
        &vec![0.0; names.len()],
        &mut derivative,
    );
    let acc = derivative[..names.len()].to_vec();
    finite(&acc)?;
    let rigid = rigid_terms(&plant, &state);
    let mut doc = json!({
        "kind": plant.kind(),
        "channels": names,
        "acceleration": acc,
        "dynamics": plant.dynamics_formula(&|v| format!("{v}")),
    });
    if let (Some(t), Some(map)) = (&rigid, doc.as_object_mut()) {
        map.insert("mass_matrix".into(), json!(t.mass_matrix));
        map.insert("bias".into(), json!(t.bias));
        map.insert("gravity".into(), json!(t.gravity));
    }
    emit(&if args.json {
        pretty(&doc)?
    } else {
        scenario_text(&plant, &names, &state, &acc, rigid.as_ref())
    })
}

/// The rigid-body terms of a plant that has them (the two-link arm), its
/// acceleration with them including its viscous friction.
fn rigid_terms(plant: &Plant, state: &State) -> Option<RigidBodyTerms> {
    let Plant::TwoLinkArm(arm) = plant else {
        return None;
    };
    let q = [state.q[0], state.q[1]];
    let dq = [state.dq[0], state.dq[1]];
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

/// A file is read as URDF when its name ends `.urdf` or its text starts with `<`.
fn is_urdf(path: &Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        return true;
    }
    std::fs::read_to_string(path).is_ok_and(|t| t.trim_start().starts_with('<'))
}

/// The state of the arguments: each list of one entry per name (zeros when
/// absent), every value finite.
fn state(args: &ModelArgs, names: &[String], what: &str) -> Result<State, Failure> {
    let take = |flag: &str, list: &Option<Vec<f64>>| -> Result<Vec<f64>, Failure> {
        let Some(v) = list else {
            return Ok(vec![0.0; names.len()]);
        };
        if v.len() != names.len() {
            return Err(input_error(format!(
                "--{flag}: {} values given, the model has {} {what} ({})",
                v.len(),
                names.len(),
                names.join(", ")
            )));
        }
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(input_error(format!(
                "--{flag}: {bad} is not a finite number"
            )));
        }
        Ok(v.clone())
    };
    Ok(State {
        q: take("q", &args.q)?,
        dq: take("dq", &args.dq)?,
        tau: take("tau", &args.tau)?,
    })
}

/// A failed evaluation unless every acceleration is finite.
fn finite(acc: &[f64]) -> Result<(), Failure> {
    match acc.iter().position(|a| !a.is_finite()) {
        Some(i) => Err(run_error(format!(
            "the acceleration of joint {} is {} at this state",
            i + 1,
            acc[i]
        ))),
        None => Ok(()),
    }
}

fn pretty(doc: &serde_json::Value) -> Result<String, Failure> {
    serde_json::to_string_pretty(doc)
        .map(|t| format!("{t}\n"))
        .map_err(run_error)
}

/// The JSON document of a URDF robot.
fn urdf_json(robot: &RigidBodyModel, terms: &RigidBodyTerms) -> Result<String, Failure> {
    let details: Vec<_> = robot.joints.iter().map(joint_json).collect();
    let doc = json!({
        "robot": robot.name,
        "joints": robot.joint_names(),
        "joint_details": details,
        "gravity_vector": robot.gravity.as_slice(),
        "mass_matrix": terms.mass_matrix,
        "bias": terms.bias,
        "gravity": terms.gravity,
        "acceleration": terms.acceleration,
    });
    pretty(&doc)
}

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

/// `v` or `-` for none.
fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.4}"))
}

fn row(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:>12.6}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The text report of a URDF robot.
fn urdf_text(robot: &RigidBodyModel, state: &State, terms: &RigidBodyTerms) -> String {
    let mut out = format!(
        "robot `{}`: {} movable joints (tree order), gravity {:?} m/s²\n",
        robot.name,
        robot.dof(),
        robot.gravity.as_slice()
    );
    out += &format!(
        "{:<24} {:<10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}\n",
        "joint", "type", "lower", "upper", "effort", "velocity", "damping", "friction"
    );
    for j in &robot.joints {
        let l = &j.limits;
        out += &format!(
            "{:<24} {:<10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}\n",
            j.name,
            j.kind.name(),
            opt(l.lower),
            opt(l.upper),
            opt(l.effort),
            opt(l.velocity),
            j.damping,
            j.friction
        );
    }
    out += &format!(
        "\nat q = {:?}, dq = {:?}, tau = {:?} (without damping or friction):\n",
        state.q, state.dq, state.tau
    );
    out += "mass matrix M(q):\n";
    for r in &terms.mass_matrix {
        out += &format!("  {}\n", row(r));
    }
    out += &format!("bias C(q,dq)dq + g(q):\n  {}\n", row(&terms.bias));
    out += &format!("gravity g(q):\n  {}\n", row(&terms.gravity));
    out += &format!("acceleration ddq:\n  {}\n", row(&terms.acceleration));
    out
}

/// The text report of a scenario's plant.
fn scenario_text(
    plant: &Plant,
    names: &[String],
    state: &State,
    acc: &[f64],
    rigid: Option<&RigidBodyTerms>,
) -> String {
    let mut out = format!(
        "plant `{}`: {} channels ({})\n{}\n",
        plant.kind(),
        names.len(),
        names.join(", "),
        plant.dynamics_formula(&|v| format!("{v}"))
    );
    out += &format!(
        "\nat q = {:?}, dq = {:?}, u = {:?}, d = 0:\nacceleration ddq:\n  {}\n",
        state.q,
        state.dq,
        state.tau,
        row(acc)
    );
    if let Some(t) = rigid {
        out += "mass matrix M(q):\n";
        for r in &t.mass_matrix {
            out += &format!("  {}\n", row(r));
        }
        out += &format!("bias C(q,dq)dq + g(q):\n  {}\n", row(&t.bias));
        out += &format!("gravity g(q):\n  {}\n", row(&t.gravity));
    }
    out
}
