//! `esosmc reproduce`.

use super::common::{emit, input_error, run_error, Failure};
use esosmc::render::output::table;
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Which suite: `paper` (the paper's five simulations, every table and
    /// figure) or `hardware` (four controllers under sampling, noise,
    /// quantisation, limits and delay, and the discretisation study).
    #[arg(long, value_enum, default_value = "paper")]
    pub suite: Suite,
    /// Output folder (default: results/SUITE).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print `{"scenarios": [<metrics document of each scenario>]}` instead
    /// of the summary.
    #[arg(long)]
    pub json: bool,
}

/// The suites of `esosmc reproduce`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Suite {
    /// The paper's simulations.
    Paper,
    /// The hardware comparison and discretisation study.
    Hardware,
    /// The f32 law against the f64 law: the paper's cases and the arm, a
    /// long run, the sample period.
    Embedded,
    /// ESO-based SMC, PIDSMC, PID and linear ADRC each tuned by the same optimiser,
    /// budget and constraints on cases 1-4 and the arm, then a Monte Carlo of each
    /// under ±30 % plant uncertainty.
    Fair,
    /// ESO-based SMC, PIDSMC, PID and linear ADRC on the UR5 and the Panda arm
    /// (URDF) following quintic joint-space moves under the hardware effects.
    Robots,
}

/// `esosmc reproduce --suite robots`.
fn robots(out: PathBuf, json: bool) -> Result<(), Failure> {
    use esosmc::suites::paper::ReproduceError;
    use esosmc::suites::robots::{robots, ROBOT_SCENARIOS};
    let rep = robots(&out, &ROBOT_SCENARIOS).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let docs: Vec<_> = rep
            .robots
            .iter()
            .map(|r| esosmc::render::output::metrics_document(&r.run.scenario, &r.run.results))
            .collect();
        let status: Vec<_> = rep.robots.iter().flat_map(|r| &r.status).collect();
        let doc = serde_json::json!({ "scenarios": docs, "status": status });
        let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
        return emit(&format!("{text}\n"));
    }
    let mut lines = String::new();
    for r in &rep.robots {
        lines += &table(&r.run.scenario, &r.run.results);
    }
    lines += &format!("wrote {} files to {}\n", rep.files.len(), out.display());
    emit(&lines)
}

/// `esosmc reproduce --suite embedded`.
fn embedded(out: PathBuf, json: bool) -> Result<(), Failure> {
    use esosmc::suites::paper::ReproduceError;
    let (study, files) = esosmc::suites::embedded::embedded(&out).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let text = serde_json::to_string_pretty(&study).map_err(run_error)?;
        return emit(&format!("{text}\n"));
    }
    let mut lines = String::new();
    for (c, p) in &study.smallest_period_within_tolerance {
        let p = p.map_or("none".to_string(), |p| format!("{p} s"));
        lines += &format!("case2, {c}: smallest Ts holding f64 within 1 %: {p}\n");
    }
    lines += &format!("wrote {} files to {}\n", files.len(), out.display());
    emit(&lines)
}

/// `esosmc reproduce --suite fair`.
fn fair(out: PathBuf, json: bool) -> Result<(), Failure> {
    use esosmc::suites::paper::ReproduceError;
    let rows = esosmc::suites::fair::fair(&out, Default::default()).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let doc = serde_json::to_string_pretty(&rows).map_err(run_error)?;
        return emit(&format!("{doc}\n"));
    }
    let text = std::fs::read_to_string(out.join("report.md")).map_err(run_error)?;
    emit(&format!("{text}wrote {}\n", out.display()))
}

/// `esosmc reproduce --suite hardware`.
fn hardware(out: PathBuf, json: bool) -> Result<(), Failure> {
    use esosmc::suites::paper::ReproduceError;
    let rep = esosmc::suites::hardware::hardware(&out).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let docs: Vec<_> = rep
            .runs
            .iter()
            .map(|r| esosmc::render::output::metrics_document(&r.scenario, &r.results))
            .collect();
        let doc = serde_json::json!({ "scenarios": docs, "study": rep.study });
        let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
        return emit(&format!("{text}\n"));
    }
    let mut lines = String::new();
    for r in &rep.runs {
        lines += &table(&r.scenario, &r.results);
    }
    lines += &format!("wrote {} files to {}\n", rep.files.len(), out.display());
    emit(&lines)
}

/// `esosmc reproduce`: the paper's suite (or the hardware suite) into its
/// output folder, and a summary (or the metrics documents).
pub(crate) fn reproduce(args: ReproduceArgs) -> Result<(), Failure> {
    use esosmc::suites::paper::{self, Options, ReproduceError};
    let ReproduceArgs { suite, out, json } = args;
    if suite == Suite::Embedded {
        return embedded(
            out.unwrap_or_else(|| PathBuf::from("results/embedded")),
            json,
        );
    }
    if suite == Suite::Robots {
        return robots(out.unwrap_or_else(|| PathBuf::from("results/robots")), json);
    }
    if suite == Suite::Fair {
        return fair(out.unwrap_or_else(|| PathBuf::from("results/fair")), json);
    }
    if suite == Suite::Hardware {
        return hardware(
            out.unwrap_or_else(|| PathBuf::from("results/hardware")),
            json,
        );
    }
    let out = out.unwrap_or_else(|| PathBuf::from("results/paper"));
    let scenarios = paper::paper_scenarios().map_err(run_error)?;
    let opts = Options {
        out: out.clone(),
        ..Options::default()
    };
    let rep = paper::reproduce(scenarios, &opts).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let doc = paper::json_document(&rep.runs);
        let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
        emit(&format!("{text}\n"))
    } else {
        emit(&format!(
            "{}wrote {} files to {}\n",
            paper::summary(&rep),
            rep.files.len(),
            out.display()
        ))
    }
}
