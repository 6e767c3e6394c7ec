//! The `esosmc` command line.

use clap::{Parser, Subcommand};
use esosmc::output::{metrics_document, table, write_timeseries, StagedDir};
use esosmc::scenario::Scenario;
use esosmc::simulate::{run_all, Keep};
use std::path::PathBuf;
use std::process::ExitCode;

/// ESO-based sliding-mode control: simulate, analyse, reproduce.
#[derive(Parser)]
#[command(name = "esosmc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every controller of a scenario file and print a table of metrics.
    Run {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Write DIR/timeseries.csv and DIR/metrics.json (the folder is replaced
        /// as a whole).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print the metrics document (JSON) instead of the table.
        #[arg(long)]
        json: bool,
        /// Compute the metrics on the fly; keep and write no time series.
        #[arg(long)]
        metrics_only: bool,
    },
}

/// A failure and its exit code: 2 for bad input, 1 for a failed run.
struct Failure {
    code: u8,
    message: String,
}

fn input_error(message: impl ToString) -> Failure {
    Failure {
        code: 2,
        message: message.to_string(),
    }
}

fn run_error(message: impl ToString) -> Failure {
    Failure {
        code: 1,
        message: message.to_string(),
    }
}

fn cmd_run(
    file: PathBuf,
    out: Option<PathBuf>,
    json: bool,
    metrics_only: bool,
) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    // Prepare the output folder first, so an unwritable path fails before work.
    let staged = out
        .as_deref()
        .map(StagedDir::new)
        .transpose()
        .map_err(input_error)?;
    let keep = if metrics_only || staged.is_none() {
        Keep::MetricsOnly
    } else {
        Keep::TimeSeries
    };
    let results = run_all(&scenario, keep).map_err(run_error)?;
    let doc = metrics_document(&scenario, &results);
    let doc_json = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        if keep == Keep::TimeSeries {
            let f = std::fs::File::create(staged.path("timeseries.csv")).map_err(run_error)?;
            write_timeseries(std::io::BufWriter::new(f), &scenario, &results).map_err(run_error)?;
        }
        staged
            .write("metrics.json", format!("{doc_json}\n").as_bytes())
            .map_err(run_error)?;
        staged.commit().map_err(run_error)?;
    }
    if json {
        println!("{doc_json}");
    } else {
        print!("{}", table(&scenario, &results));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            file,
            out,
            json,
            metrics_only,
        } => cmd_run(file, out, json, metrics_only),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("esosmc: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
