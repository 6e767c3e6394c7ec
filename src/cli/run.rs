//! `esosmc run`.

use super::common::{
    emit, input_error, output_error, progress_bar, run_error, stage, start_threads, Failure,
};
use esosmc::render::output::{metrics_document, table, tracking_table, StagedDir};
use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{
    run_all_tracking_with, run_all_with, runs_in_parallel, total_samples, Keep,
};
use std::path::PathBuf;

// The command's doc comment, its help text, is on [`super::Command`].
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// Write DIR/timeseries.csv and DIR/metrics.json. DIR must be new,
    /// empty or an earlier esosmc output (it is then replaced as a whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the metrics document (JSON) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Compute the metrics on the fly; keep and write no time series.
    #[arg(long)]
    pub metrics_only: bool,
    /// Compute only the tracking-error metrics (mean, RMS and max |e|, IAE,
    /// ITAE, the step metrics) on the fly, without evaluating the law and
    /// the plant at the output samples: for gain sweeps that rank on
    /// tracking. Implies --metrics-only.
    #[arg(long)]
    pub tracking_only: bool,
}

/// `esosmc run FILE`: every controller of the scenario, a table of metrics
/// (or the metrics document), and with `--out` the time series and metrics
/// files.
pub(crate) fn run(args: RunArgs) -> Result<(), Failure> {
    let RunArgs {
        file,
        out,
        json,
        metrics_only,
        tracking_only,
    } = args;
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    // The thread pool only for runs that gain from it (`cli::main` has checked
    // the variable).
    if runs_in_parallel(&scenario) {
        start_threads(true)?;
    }
    // Prepare the output folder first, so an unwritable path fails before work.
    let staged = stage(out.as_deref())?;
    // Simulated output samples, all controllers together.
    let bar = progress_bar(
        total_samples(&scenario),
        "simulating {bar:30} {percent:>3}% {eta} left",
    );
    let progress = |n: u64| bar.inc(n);
    if tracking_only {
        let results = run_all_tracking_with(&scenario, &progress);
        bar.finish_and_clear();
        let results = results.map_err(run_error)?;
        let doc = metrics_document(&scenario, &results);
        let doc_json = serde_json::to_string_pretty(&doc).map_err(run_error)?;
        commit_metrics(staged, &doc_json)?;
        return if json {
            emit(&format!("{doc_json}\n"))
        } else {
            emit(&tracking_table(&scenario, &results))
        };
    }
    let results = match &staged {
        // The time series streams to the staging folder as it is simulated.
        Some(dir) if !metrics_only => {
            esosmc::files::spool::run_all_to_csv(&scenario, dir, "timeseries.csv", &progress)
                .map_err(|e| match e {
                    esosmc::files::spool::StreamError::Output(e) => output_error(e),
                    e => run_error(e),
                })
        }
        _ => run_all_with(&scenario, Keep::MetricsOnly, &progress).map_err(run_error),
    };
    bar.finish_and_clear();
    let results = results?;
    let doc = metrics_document(&scenario, &results);
    let doc_json = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    commit_metrics(staged, &doc_json)?;
    if json {
        emit(&format!("{doc_json}\n"))?;
    } else {
        emit(&table(&scenario, &results))?;
    }
    Ok(())
}

/// Adds `metrics.json` to the staged folder, if any, and commits it.
fn commit_metrics(staged: Option<StagedDir>, doc_json: &str) -> Result<(), Failure> {
    let Some(staged) = staged else {
        return Ok(());
    };
    staged
        .write("metrics.json", format!("{doc_json}\n").as_bytes())
        .map_err(output_error)?;
    staged.commit().map_err(output_error)
}
