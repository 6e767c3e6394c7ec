//! `esosmc montecarlo` and `esosmc merge`.

use super::common::{
    emit, input_error, output_error, progress_bar, run_error, shard, stage, Failure,
};
use esosmc::studies::montecarlo::{merge as merge_parts, MonteCarlo, MonteCarloError};
use esosmc::studies::montecarlo_files::{read_part, summary_text, write_part, write_study};
use esosmc::studies::shard::Shard;
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct MonteCarloArgs {
    /// The scenario file (TOML) with an [uncertainty] table.
    pub file: PathBuf,
    /// The number of samples (the whole study's, also when sharded).
    #[arg(long, value_name = "N")]
    pub samples: usize,
    /// The seed: sample i draws from the stream (seed, i) alone.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Run part I of K (I from 0) and write it as a part for `esosmc merge`
    /// (needs --out).
    #[arg(long, value_name = "I/K", requires = "out")]
    pub shard: Option<String>,
    /// Every metric (control TV, energy, max |u|), not only the tracking ones.
    #[arg(long)]
    pub full: bool,
    /// The output folder: samples.csv, summary.csv, summary.json, report.md and
    /// the histogram and ECDF figures (a part: part.json and samples.csv).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

fn study_error(e: MonteCarloError) -> Failure {
    match e {
        MonteCarloError::Output(e) => output_error(e),
        MonteCarloError::Write(m) => run_error(m),
        other => input_error(other),
    }
}

/// `esosmc montecarlo FILE --samples N`.
pub(crate) fn montecarlo(args: MonteCarloArgs) -> Result<(), Failure> {
    let shard = shard(args.shard.as_deref())?;
    let mc =
        MonteCarlo::new(&args.file, args.samples, args.seed, args.full).map_err(study_error)?;
    let staged = stage(args.out.as_deref())?;
    let part = shard.unwrap_or(Shard::WHOLE);
    let bar = progress_bar(
        mc.runs(part) as u64,
        "montecarlo {bar:30} {pos}/{len} runs, {eta} left",
    );
    let rows = mc.run(part, || bar.inc(1));
    bar.finish_and_clear();
    match (staged, shard) {
        (Some(staged), Some(shard)) => {
            write_part(&staged, &mc.meta, shard, &rows).map_err(study_error)?;
            staged.commit().map_err(output_error)?;
            emit(&format!(
                "wrote shard {shard} ({} rows) to {}\n",
                rows.len(),
                args.out.unwrap_or_default().display()
            ))
        }
        (Some(staged), None) => {
            let summary = write_study(&staged, &mc.meta, &rows).map_err(study_error)?;
            staged.commit().map_err(output_error)?;
            emit(&format!(
                "{}wrote {}\n",
                summary_text(&summary),
                args.out.unwrap_or_default().display()
            ))
        }
        _ => emit(&summary_text(&esosmc::studies::montecarlo::summarise(
            &mc.meta, &rows,
        ))),
    }
}

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The parts: folders written by `montecarlo --shard` or `tune --shard`,
    /// or CSV files written by `sweep --shard`.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// The output: a folder as the unsharded `montecarlo --out` or `tune
    /// --out` writes it, or the CSV file of the unsharded sweep.
    #[arg(long, value_name = "DIR|FILE")]
    pub out: PathBuf,
}

/// Merges the CSVs of a sharded sweep into `out`.
fn merge_sweep(args: &MergeArgs) -> Result<(), Failure> {
    let parts = args
        .parts
        .iter()
        .map(|p| {
            std::fs::read(p)
                .map(|b| (p.display().to_string(), b))
                .map_err(|e| input_error(format!("{}: {e}", p.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let csv = esosmc::studies::sweep::merge_csv(&parts).map_err(input_error)?;
    let staged = esosmc::render::output::StagedFiles::new(std::slice::from_ref(&args.out))
        .map_err(output_error)?;
    let path = staged
        .path(0)
        .ok_or_else(|| run_error("the staged file is missing"))?;
    std::fs::write(path, csv).map_err(|e| run_error(format!("{}: {e}", args.out.display())))?;
    staged.commit().map_err(output_error)?;
    emit(&format!(
        "merged {} sweep part(s) to {}\n",
        parts.len(),
        args.out.display()
    ))
}

/// `esosmc merge PART… --out DIR`.
pub(crate) fn merge(args: MergeArgs) -> Result<(), Failure> {
    if args.parts.iter().all(|p| p.is_file()) {
        return merge_sweep(&args);
    }
    let tune_part = |p: &PathBuf| p.join(esosmc::studies::tune_files::PART_FILE).is_file();
    if args.parts.iter().any(tune_part) {
        return super::tune::merge_tune(&args.parts, &args.out);
    }
    let parts = args
        .parts
        .iter()
        .map(|p| read_part(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input_error)?;
    let (meta, rows) = merge_parts(parts).map_err(study_error)?;
    let staged = stage(Some(&args.out))?.ok_or_else(|| run_error("no output folder"))?;
    let summary = write_study(&staged, &meta, &rows).map_err(study_error)?;
    staged.commit().map_err(output_error)?;
    emit(&format!(
        "{}merged {} part(s) to {}\n",
        summary_text(&summary),
        args.parts.len(),
        args.out.display()
    ))
}
