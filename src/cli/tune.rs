//! `esosmc tune`.

use super::common::{
    emit, input_error, output_error, progress_bar, run_error, shard, stage, Failure,
};
use esosmc::files::destination::StagedDir;
use esosmc::studies::shard::Shard;
use esosmc::studies::tune::{best_restart, Start, TuneError, TuneResult, Tuning};
use esosmc::studies::tune_files::{merge_parts, read_part, write_part, write_tune};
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
    /// Evaluations per controller and restart (default: [tune] budget, or
    /// 400).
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
    /// Run part I of K (I from 0) of the restarts of [tune] (`restarts`) and
    /// write it as a part for `esosmc merge` (needs --out).
    #[arg(long, value_name = "I/K", requires = "out")]
    pub shard: Option<String>,
    /// The output folder: tuned.toml, tune.json, gains.csv, report.md and the
    /// convergence figure (a part: tune-part.json).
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
    let shard = shard(args.shard.as_deref())?;
    let t = Tuning::new(&args.file, args.budget, args.seed).map_err(input_error)?;
    let staged = stage(args.out.as_deref())?;
    let restarts = shard.unwrap_or(Shard::WHOLE).range(t.tune.restarts);
    let total = (t.tune.budget * t.tune.controllers.len() * restarts.len()) as u64;
    let bar = progress_bar(total, "tune {bar:30} {pos}/{len} evaluations, {eta} left");
    let mut parts = Vec::new();
    for c in &t.tune.controllers {
        let done = || bar.inc(1);
        parts.push(
            t.run_restarts(c, start, restarts.clone(), &done)
                .map_err(run_error)?,
        );
    }
    bar.finish_and_clear();
    if let Some(shard) = shard {
        let staged = staged.ok_or_else(|| run_error("--shard needs --out"))?;
        write_part(&staged, &t, shard, parts).map_err(run_error)?;
        return finish_part(staged, shard, restarts.len(), args.out.unwrap_or_default());
    }
    let results: Vec<TuneResult> = parts.into_iter().filter_map(best_restart).collect();
    report(&t, &results, staged, args.out)
}

/// Commits a part and says what it holds.
fn finish_part(
    staged: StagedDir,
    shard: Shard,
    restarts: usize,
    out: PathBuf,
) -> Result<(), Failure> {
    staged.commit().map_err(output_error)?;
    emit(&format!(
        "wrote shard {shard} ({restarts} restart(s) per controller) to {}\n",
        out.display()
    ))
}

/// `esosmc merge` of the parts of a sharded tune (folders holding
/// tune-part.json): the files of the unsharded tune.
pub(crate) fn merge_tune(parts: &[PathBuf], out: &std::path::Path) -> Result<(), Failure> {
    let read = parts
        .iter()
        .map(|p| read_part(p).map(|part| (p.display().to_string(), part)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input_error)?;
    let (t, results) = merge_parts(read).map_err(input_error)?;
    let staged = stage(Some(out))?;
    report(&t, &results, staged, Some(out.to_path_buf()))
}

/// Prints (and with `staged`, writes) the results of a tune; an error when a
/// controller found no feasible candidate.
fn report(
    t: &Tuning,
    results: &[TuneResult],
    staged: Option<StagedDir>,
    out: Option<PathBuf>,
) -> Result<(), Failure> {
    let mut text = String::new();
    for r in results {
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
        write_tune(&staged, t, results).map_err(run_error)?;
        staged.commit().map_err(output_error)?;
        text += &format!("wrote {}\n", out.unwrap_or_default().display());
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
