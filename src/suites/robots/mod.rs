//! The robots suite (`esosmc reproduce --suite robots`): the four controllers
//! (ESO-based SMC and PIDSMC, PID, linear ADRC) on URDF robots (the UR5 and the
//! Panda's arm) following quintic joint-space moves under the hardware effects,
//! with their tables, figures and report.
//!
//! Every controller of every robot runs on its own: one that diverges is
//! reported as diverged (its message in the report's status table and in
//! `metrics.json`), the others are still reported, and the suite then fails
//! ([`ReproduceError::Failed`], exit 1) after writing the bundle. One that
//! completes with a joint's largest |e| above [`TRACKING_LIMIT_DEG`] is
//! reported as having lost tracking. The report
//! sections are the hardware suite's (conditions, the tuning rule stated in
//! each scenario's comments, results); the figures are its per-run figures
//! ([`ROBOT_FIGURES`]), named `robot_<robot>_<figure>`.

use crate::render::plot::Figure;
use crate::render::report::Document;
use crate::scenario::Scenario;
use crate::sim::simulate::{run_controller, Keep};
use crate::suites::bundle::{metrics_documents, Bundle, ReproduceError};
use crate::suites::hardware::figures::{RunFigure, RUN_FIGURES};
use crate::suites::hardware::report::{conditions, results, tuning};
use crate::suites::hardware::HardwareRun;
use rayon::prelude::*;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::Path;

/// One robot scenario of the suite: its short name (for figure names), the
/// path its URDF file is read relative to, and its text.
#[derive(Clone, Copy, Debug)]
pub struct RobotScenario {
    /// The short name (`ur5`).
    pub key: &'static str,
    /// The scenario's path: its `plant.file` is read relative to it.
    pub path: &'static str,
    /// The scenario's TOML text.
    pub text: &'static str,
}

/// The suite's scenarios. Their text is embedded; their URDF files are read
/// from the source tree the binary was built from (`robots/`).
pub const ROBOT_SCENARIOS: [RobotScenario; 2] = [
    RobotScenario {
        key: "ur5",
        path: concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/robots/ur5.toml"),
        text: include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/robots/ur5.toml"
        )),
    },
    RobotScenario {
        key: "panda",
        path: concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/robots/panda.toml"),
        text: include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/robots/panda.toml"
        )),
    },
];

/// The figures of each robot: the hardware suite's per-run figures.
pub const ROBOT_FIGURES: [&RunFigure; 3] = RUN_FIGURES;

/// How one controller's run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerStatus {
    /// The scenario's name.
    pub scenario: String,
    /// The controller's name.
    pub controller: String,
    /// `completed`, `lost tracking` (completed, but some joint's largest
    /// |e| above [`TRACKING_LIMIT_DEG`]) or `diverged`.
    pub status: &'static str,
    /// The divergence message, or the joints that lost tracking (empty when
    /// completed).
    pub message: String,
}

/// The largest |e| (degrees) on every joint below which a completed run
/// counts as tracking its moves.
pub const TRACKING_LIMIT_DEG: f64 = 5.0;

/// One robot's runs.
#[derive(Clone, Debug)]
pub struct RobotRun {
    /// The scenario's short name.
    pub key: &'static str,
    /// The scenario and the results of the controllers that completed.
    pub run: HardwareRun,
    /// Every controller's status, in the scenario's order.
    pub status: Vec<ControllerStatus>,
}

/// What the suite produced.
#[derive(Clone, Debug)]
pub struct RobotsReport {
    /// One entry per robot.
    pub robots: Vec<RobotRun>,
    /// Files written (relative to the output folder), sorted.
    pub files: Vec<String>,
}

/// Runs the suite on `scenarios` (normally [`ROBOT_SCENARIOS`]) and writes
/// `out` (replaced as a whole). Fails after writing when a controller
/// diverged.
pub fn robots(out: &Path, scenarios: &[RobotScenario]) -> Result<RobotsReport, ReproduceError> {
    let mut bundle = Bundle::open(out)?;
    let parsed = scenarios
        .iter()
        .map(|s| Scenario::from_toml(s.text, s.path).map_err(ReproduceError::failed))
        .collect::<Result<Vec<_>, _>>()?;
    if std::io::stderr().is_terminal() {
        eprintln!(
            "esosmc: robots suite: {} robots × 4 controllers …",
            parsed.len()
        );
    }
    let robots: Vec<RobotRun> = scenarios
        .iter()
        .zip(parsed)
        .map(|(s, scenario)| run_robot(s.key, scenario))
        .collect();
    let figures: Vec<Figure> = robots
        .iter()
        .flat_map(|r| {
            ROBOT_FIGURES
                .iter()
                .map(move |f| f.build_as(&stem(r.key, f), &r.run))
        })
        .collect();
    bundle.figures(&figures, || ())?;
    let doc = report(&robots, scenarios);
    let docs = metrics_documents(
        robots
            .iter()
            .map(|r| (&r.run.scenario, r.run.results.as_slice())),
    )?;
    let status: Vec<&ControllerStatus> = robots.iter().flat_map(|r| &r.status).collect();
    let json = serde_json::json!({ "scenarios": docs, "status": status });
    let files = bundle.commit(&doc, &json)?;
    let failed: Vec<String> = status
        .iter()
        .filter(|s| s.status == "diverged")
        .map(|s| format!("{}: {}: {}", s.scenario, s.controller, s.message))
        .collect();
    if !failed.is_empty() {
        return Err(ReproduceError::Failed(format!(
            "{} controller(s) diverged (the report in {} says which): {}",
            failed.len(),
            out.display(),
            failed.join("; ")
        )));
    }
    Ok(RobotsReport { robots, files })
}

/// The file stem of a robot's figure: `robot_<key>_<name>`.
pub fn stem(key: &str, f: &RunFigure) -> String {
    format!("robot_{key}_{}", f.name)
}

/// Every controller of `scenario`, each on its own (time series kept).
fn run_robot(key: &'static str, scenario: Scenario) -> RobotRun {
    let outcomes: Vec<_> = (0..scenario.controllers.len())
        .into_par_iter()
        .map(|i| run_controller(&scenario, i, Keep::TimeSeries))
        .collect();
    let mut status = Vec::new();
    let mut completed = Vec::new();
    for (spec, outcome) in scenario.controllers.iter().zip(outcomes) {
        let (state, message) = match outcome {
            Ok(r) => {
                let lost: Vec<String> = r
                    .metrics
                    .iter()
                    .enumerate()
                    // A NaN error is lost tracking too.
                    .filter(|(_, m)| {
                        m.max_abs_error_deg.is_nan() || m.max_abs_error_deg > TRACKING_LIMIT_DEG
                    })
                    .map(|(c, m)| {
                        format!(
                            "{}: max |e| = {:.1}°",
                            scenario.plant.channel_name(c),
                            m.max_abs_error_deg
                        )
                    })
                    .collect();
                completed.push(r);
                if lost.is_empty() {
                    ("completed", String::new())
                } else {
                    ("lost tracking", lost.join(", "))
                }
            }
            Err(e) => ("diverged", e.to_string()),
        };
        status.push(ControllerStatus {
            scenario: scenario.name.clone(),
            controller: spec.name.clone(),
            status: state,
            message,
        });
    }
    RobotRun {
        key,
        run: HardwareRun {
            scenario,
            results: completed,
        },
        status,
    }
}

/// The report: per robot, the conditions, the tuning rule, every
/// controller's status, the results of those that completed, the figures.
fn report(robots: &[RobotRun], scenarios: &[RobotScenario]) -> Document {
    let mut d = Document::new("esosmc robots suite: four controllers on URDF robots");
    d.para(
        "The paper's laws need only b0. This suite runs them, with PID and linear ADRC, on serial \
         robots read from URDF files (rigid-body dynamics by the articulated-body algorithm), each \
         joint a channel, on quintic joint-space moves under the conditions of real hardware. \
         Every controller starts from the first measurement. Every number below was computed by \
         the run that wrote this report.",
    );
    for (r, s) in robots.iter().zip(scenarios) {
        let scenario = &r.run.scenario;
        d.heading(
            1,
            format!(
                "{} (`scenarios/robots/{}.toml`)",
                scenario.description, s.key
            ),
        );
        conditions(&mut d, scenario);
        d.bullets(vec![format!(
            "Plant: {}.",
            scenario.plant.dynamics_formula(&|v| v.to_string())
        )]);
        tuning(&mut d, &r.run, s.text);
        d.heading(2, "Status");
        d.para(format!(
            "Each controller ran on its own: `completed` when the run ended with every joint's \
             largest |e| at most {TRACKING_LIMIT_DEG}°, `lost tracking` when it ended with a \
             larger one, `diverged` when a state left its bound (then it has no results below)."
        ));
        d.table(
            &["controller", "status", "message"],
            r.status
                .iter()
                .map(|c| {
                    let message = if c.message.is_empty() {
                        "-".to_string()
                    } else {
                        c.message.clone()
                    };
                    vec![c.controller.clone(), c.status.to_string(), message]
                })
                .collect(),
        );
        if r.run.results.is_empty() {
            d.para("No controller completed the run: no results or figures.");
            continue;
        }
        results(&mut d, &r.run);
        for f in ROBOT_FIGURES {
            f.show_as(&stem(r.key, f), &mut d);
        }
    }
    d
}
