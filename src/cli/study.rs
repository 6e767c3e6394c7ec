//! `esosmc study`.

use super::common::{emit, input_error, output_error, run_error, stage, Failure};
use esosmc::scenario::Scenario;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct StudyArgs {
    /// The scenario file (TOML); its controllers are studied on its plant.
    pub file: PathBuf,
    /// Print the study document (JSON).
    #[arg(long)]
    pub json: bool,
    /// Write DIR/study.json (the folder is replaced as a whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `esosmc study FILE`: the discretisation study of every controller, as a
/// table or JSON, and with `--out` its document.
pub(crate) fn study(args: StudyArgs) -> Result<(), Failure> {
    let StudyArgs { file, json, out } = args;
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    let staged = stage(out.as_deref())?;
    // The study's runs are many and short: a spinner with the time elapsed.
    let spinner = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{spinner} studying {elapsed}") {
        spinner.set_style(style);
    }
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let doc = esosmc::studies::study::study(&scenario);
    spinner.finish_and_clear();
    let doc = doc.map_err(run_error)?;
    let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        staged
            .write("study.json", format!("{text}\n").as_bytes())
            .map_err(output_error)?;
        staged.commit().map_err(output_error)?;
    }
    if json {
        return emit(&format!("{text}\n"));
    }
    let mut lines = String::from("max |y_Ts - y_continuous| (rad) by sample period Ts:\n");
    lines += &format!("{:<22} {:<14}", "controller", "discretisation");
    for ts in esosmc::studies::study::CONVERGENCE_PERIODS {
        lines += &format!(" {:>10}", format!("{ts:e}"));
    }
    lines += "\n";
    for c in &doc.convergence {
        lines += &format!("{:<22} {:<14}", c.controller, c.discretisation);
        for p in &c.points {
            lines += &format!(" {:>10.3e}", p.max_deviation);
        }
        lines += "\n";
    }
    lines += "\nlargest working sample period:\n";
    for l in &doc.stability {
        let fmt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.3} ms", x * 1e3));
        lines += &format!(
            "{:<22} {:<14} works up to {}, fails from {}\n",
            l.controller,
            l.discretisation,
            fmt(l.largest_stable_ts),
            fmt(l.smallest_failing_ts)
        );
    }
    emit(&lines)
}
