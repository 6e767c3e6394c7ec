//! The hardware suite (`esosmc reproduce --suite hardware`): the four
//! controllers (ESO-based SMC and PIDSMC, PID, linear ADRC) on the paper's
//! plants under the conditions of real hardware, and the discretisation study,
//! with their tables, figures and report.
//!
//! Every number in the report comes from the run that writes it. The parts:
//! the figures ([`figures`]), the report (`report`), the tuning rule read
//! from each scenario's comments (`tuning`).

pub mod figures;
pub(crate) mod report;
mod tuning;

use crate::scenario::Scenario;
use crate::sim::simulate::{run_all, ControllerResult, Keep};
use crate::studies::study::{study, StudyDocument};
use crate::suites::bundle::{metrics_documents, Bundle, ReproduceError};
use figures::{stem, RUN_FIGURES, STUDY_FIGURES};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::Path;

/// The embedded hardware scenarios and the study scenario, with their paths.
pub const HARDWARE_SCENARIOS: [(&str, &str); 2] = [
    (
        "scenarios/hardware/second_order.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/hardware/second_order.toml"
        )),
    ),
    (
        "scenarios/hardware/arm.toml",
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/hardware/arm.toml"
        )),
    ),
];

/// The scenario of the discretisation study.
pub const STUDY_SCENARIO: (&str, &str) = (
    "scenarios/study/case2_four_controllers.toml",
    include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/study/case2_four_controllers.toml"
    )),
);

/// One hardware scenario and its results.
#[derive(Clone, Debug)]
pub struct HardwareRun {
    /// The scenario.
    pub scenario: Scenario,
    /// One result per controller, time series kept.
    pub results: Vec<ControllerResult>,
}

/// What the suite produced.
#[derive(Clone, Debug)]
pub struct HardwareReport {
    /// The two hardware runs.
    pub runs: Vec<HardwareRun>,
    /// The discretisation study.
    pub study: StudyDocument,
    /// Files written (relative to the output folder), sorted.
    pub files: Vec<String>,
}

fn parse(path: &str, text: &str) -> Result<Scenario, ReproduceError> {
    Scenario::from_toml(text, &format!("{path} (embedded)")).map_err(ReproduceError::failed)
}

/// Runs the suite and writes `out` (replaced as a whole).
pub fn hardware(out: &Path) -> Result<HardwareReport, ReproduceError> {
    let mut bundle = Bundle::open(out)?;
    let scenarios = HARDWARE_SCENARIOS
        .iter()
        .map(|(p, t)| parse(p, t))
        .collect::<Result<Vec<_>, _>>()?;
    let study_scenario = parse(STUDY_SCENARIO.0, STUDY_SCENARIO.1)?;
    // What is running, on a terminal only: redirected, stderr carries errors.
    if std::io::stderr().is_terminal() {
        eprintln!(
            "esosmc: hardware suite: 2 scenarios × 4 controllers, and the discretisation study …"
        );
    }
    let (runs, study_doc) = rayon::join(
        || {
            scenarios
                .into_par_iter()
                .map(run_scenario)
                .collect::<Result<Vec<_>, ReproduceError>>()
        },
        || study(&study_scenario).map_err(ReproduceError::failed),
    );
    let (runs, study_doc) = (runs?, study_doc?);

    bundle.figures(&all_figures(&runs, &study_doc), || ())?;
    let doc = report::report(&runs, &study_doc, &study_scenario);
    let docs = metrics_documents(runs.iter().map(|r| (&r.scenario, r.results.as_slice())))?;
    let json = serde_json::json!({ "scenarios": docs, "study": study_doc });
    let files = bundle.commit(&doc, &json)?;
    Ok(HardwareReport {
        runs,
        study: study_doc,
        files,
    })
}

/// Runs one hardware scenario, time series kept.
fn run_scenario(scenario: Scenario) -> Result<HardwareRun, ReproduceError> {
    let results = run_all(&scenario, Keep::TimeSeries)
        .map_err(|e| ReproduceError::Failed(format!("scenario {}: {e}", scenario.name)))?;
    Ok(HardwareRun { scenario, results })
}

/// The figures of each run, then the study's.
fn all_figures(runs: &[HardwareRun], study: &StudyDocument) -> Vec<crate::render::plot::Figure> {
    let mut figures = Vec::new();
    for run in runs {
        figures.extend(RUN_FIGURES.iter().map(|f| f.build_as(&stem(run, f), run)));
    }
    figures.extend(STUDY_FIGURES.iter().map(|f| f.build(study)));
    figures
}
