//! `esosmc tune`.

use super::common::{emit, input_error, output_error, progress_bar, run_error, stage, Failure};
use esosmc::studies::tune::{Start, TuneError, Tuning};
use esosmc::studies::tune_files::write_tune;
use std::path::PathBuf;

/// The start of the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Rule {
    /// Gao's bandwidth rule from --omega-c (ωo = --ratio · ωc).
    Bandwidth,
}

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct TuneArgs {
    /// The scenario file (TOML) with a [tune] table.
    pub file: PathBuf,
    /// Evaluations per controller (default: [tune] budget, or 400).
    #[arg(long, value_name = "N")]
    pub budget: Option<usize>,
    /// The optimiser's seed (default: [tune] seed, or 1).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Start from a rule instead of the file's values.
    #[arg(long, value_enum)]
    pub rule: Option<Rule>,
    /// The rule's tracking bandwidth ωc (rad/s).
    #[arg(long, value_name = "RAD_S")]
    pub omega_c: Option<f64>,
    /// The rule's ωo / ωc (Gao: 3-10).
    #[arg(long, value_name = "R", default_value_t = 5.0)]
    pub ratio: f64,
    /// The output folder: tuned.toml, tune.json, gains.csv, report.md and the
    /// convergence figure.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// `esosmc tune FILE`.
pub(crate) fn tune(args: TuneArgs) -> Result<(), Failure> {
    let start = match args.rule {
        None => Start::File,
        Some(Rule::Bandwidth) => match args.omega_c {
            Some(w) if w > 0.0 && w.is_finite() && args.ratio > 0.0 && args.ratio.is_finite() => {
                Start::Bandwidth {
                    omega_c: w,
                    ratio: args.ratio,
                }
            }
            _ => return Err(input_error(TuneError::NoOmegaC)),
        },
    };
    let t = Tuning::new(&args.file, args.budget, args.seed).map_err(input_error)?;
    let staged = stage(args.out.as_deref())?;
    let total = (t.tune.budget * t.tune.controllers.len()) as u64;
    let bar = progress_bar(total, "tune {bar:30} {pos}/{len} evaluations, {eta} left");
    let mut results = Vec::new();
    for c in &t.tune.controllers {
        results.push(t.run(c, start, &|| bar.inc(1)).map_err(run_error)?);
    }
    bar.finish_and_clear();
    let mut text = String::new();
    for r in &results {
        text += &format!(
            "{}: objective {:.6e} (start {:.6e}){} after {} evaluations\n",
            r.controller,
            r.objective,
            r.start_objective,
            if r.feasible { "" } else { ", INFEASIBLE" },
            r.evaluations
        );
        for (k, v) in r.keys.iter().zip(&r.best) {
            text += &format!("  {k} = {v}\n");
        }
    }
    if let Some(staged) = staged {
        write_tune(&staged, &t, &results).map_err(run_error)?;
        staged.commit().map_err(output_error)?;
        text += &format!("wrote {}\n", args.out.unwrap_or_default().display());
    }
    emit(&text)?;
    match results.iter().find(|r| !r.feasible) {
        Some(r) => Err(run_error(format!(
            "{}: no candidate met every constraint of [tune] (best score {:.6e})",
            r.controller, r.objective
        ))),
        None => Ok(()),
    }
}
