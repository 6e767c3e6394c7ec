//! `esosmc model`.

use super::common::{emit, input_error, run_error, Failure};
use esosmc::model::inspect::{
    channel_names, is_urdf, plant_document, plant_report, robot_document, robot_terms,
    InspectError, ModelState, PlantReport,
};
use esosmc::model::plant::Plant;
use esosmc::model::rigid_body::terms::RigidBodyTerms;
use esosmc::model::rigid_body::RigidBodyModel;
use esosmc::scenario::Scenario;
use std::path::PathBuf;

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

/// An inspection error as the command reports it: exit 2 for the input's,
/// 1 for the evaluation's.
fn failure(e: InspectError) -> Failure {
    if e.is_input() {
        input_error(e)
    } else {
        run_error(e)
    }
}

fn pretty(doc: &serde_json::Value) -> Result<String, Failure> {
    serde_json::to_string_pretty(doc)
        .map(|t| format!("{t}\n"))
        .map_err(run_error)
}

/// `esosmc model FILE`: a URDF robot's joints and rigid-body terms, or a
/// scenario plant's channels and accelerations, at one state.
pub(crate) fn model(args: ModelArgs) -> Result<(), Failure> {
    let ModelArgs {
        file,
        q,
        dq,
        tau,
        json,
    } = args;
    if is_urdf(&file) {
        let robot = RigidBodyModel::from_urdf_file(&file).map_err(input_error)?;
        let state =
            ModelState::from_lists(q, dq, tau, &robot.joint_names(), "joints").map_err(failure)?;
        let terms = robot_terms(&robot, &state).map_err(failure)?;
        return emit(&if json {
            pretty(&robot_document(&robot, &terms))?
        } else {
            urdf_text(&robot, &state, &terms)
        });
    }
    let plant = Scenario::from_file(&file).map_err(input_error)?.plant;
    let state =
        ModelState::from_lists(q, dq, tau, &channel_names(&plant), "channels").map_err(failure)?;
    let report = plant_report(&plant, &state).map_err(failure)?;
    emit(&if json {
        pretty(&plant_document(&plant, &report))?
    } else {
        scenario_text(&plant, &state, &report)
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
fn urdf_text(robot: &RigidBodyModel, state: &ModelState, terms: &RigidBodyTerms) -> String {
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
fn scenario_text(plant: &Plant, state: &ModelState, report: &PlantReport) -> String {
    let names = &report.channels;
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
        row(&report.acceleration)
    );
    if let Some(t) = &report.rigid {
        out += "mass matrix M(q):\n";
        for r in &t.mass_matrix {
            out += &format!("  {}\n", row(r));
        }
        out += &format!("bias C(q,dq)dq + g(q):\n  {}\n", row(&t.bias));
        out += &format!("gravity g(q):\n  {}\n", row(&t.gravity));
    }
    out
}
