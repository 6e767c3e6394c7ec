//! The `esosmc` command line.

use clap::{Parser, Subcommand};
use esosmc::output::{metrics_document, table, tracking_table, write_timeseries, StagedDir};
use esosmc::scenario::Scenario;
use esosmc::simulate::{run_all_tracking_with, run_all_with, total_samples, Keep};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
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
        /// Compute only the tracking-error metrics (mean, RMS and max |e|, IAE,
        /// ITAE, the step metrics) on the fly, without evaluating the law and
        /// the plant at the output samples: for gain sweeps that rank on
        /// tracking. Implies --metrics-only.
        #[arg(long)]
        tracking_only: bool,
    },
    /// Run a scenario over a grid of values of its keys (gains, tolerances,
    /// anything in the file) and write one CSV row per point, controller and
    /// channel. A run that diverges is a row that says so, not a failure.
    Sweep {
        /// The scenario file (TOML).
        file: PathBuf,
        /// An axis of the grid, `KEY=VALUES` (repeatable; the first varies
        /// slowest). KEY as errors name it, `[*]` for every element:
        /// `controller[*].channel[0].k`. VALUES: `v1,v2,…`, `start:stop:count`
        /// (both ends included) or `start:stop:count:log`.
        #[arg(long = "set", value_name = "KEY=VALUES", required = true)]
        set: Vec<String>,
        /// Write the CSV to FILE (replaced only when the sweep succeeds) and
        /// print the best point of each controller; without it the CSV goes to
        /// stdout.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Every metric (the law and plant evaluated at the output samples), not
        /// only the tracking-error ones.
        #[arg(long)]
        full: bool,
        /// Also draw FILE's stem .png and .svg (needs --out): mean |e| against
        /// the first axis with several values, one panel per controller, one
        /// line per value of the second such axis (log x for a `:log` range).
        #[arg(long, requires = "out")]
        plot: bool,
    },
    /// Frequency analysis of a scenario's controllers: the paper's transfer
    /// functions (eqs 53, 60, 61, A31) beside the exact linearisation.
    Bode {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Angular frequencies in rad/s, comma-separated (default: 200 points,
        /// 0.01 to 1000, logarithmic).
        #[arg(long, value_name = "LIST", value_delimiter = ',')]
        omega: Option<Vec<f64>>,
        /// Print the analysis document (JSON).
        #[arg(long)]
        json: bool,
        /// Write DIR/bode.json and DIR/bode.csv (the folder is replaced as a
        /// whole).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Discretisation study: how each controller's discrete update converges to
    /// its continuous-time law as Ts → 0, and the largest Ts at which it still
    /// works, with forward Euler and with the exact zero-order hold.
    Study {
        /// The scenario file (TOML); its controllers are studied on its plant.
        file: PathBuf,
        /// Print the study document (JSON).
        #[arg(long)]
        json: bool,
        /// Write DIR/study.json (the folder is replaced as a whole).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Reproduce the paper end to end: run the five paper scenarios (embedded
    /// in the binary), write every figure (PNG and SVG), report.md,
    /// report.html and metrics.json to DIR (replaced as a whole).
    Reproduce {
        /// Which suite: `paper` (the paper's five simulations, every table and
        /// figure) or `hardware` (four controllers under sampling, noise,
        /// quantisation, limits and delay, and the discretisation study).
        #[arg(long, value_enum, default_value = "paper")]
        suite: Suite,
        /// Output folder (default: results/paper or results/hardware).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print `{"scenarios": [<metrics document of each scenario>]}` instead
        /// of the summary.
        #[arg(long)]
        json: bool,
    },
}

/// The suites of `esosmc reproduce`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Suite {
    /// The paper's simulations.
    Paper,
    /// The hardware comparison and discretisation study.
    Hardware,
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

/// Writes to stdout; a closed pipe (`esosmc … | head`) ends quietly.
fn emit(text: &str) -> Result<(), Failure> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(run_error(format!("stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// A progress bar on stderr (drawn only on a terminal, cleared when done).
fn progress_bar(total: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

fn cmd_run(
    file: PathBuf,
    out: Option<PathBuf>,
    json: bool,
    metrics_only: bool,
    tracking_only: bool,
) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    // Prepare the output folder first, so an unwritable path fails before work.
    let staged = out
        .as_deref()
        .map(StagedDir::new)
        .transpose()
        .map_err(input_error)?;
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
        if let Some(staged) = staged {
            staged
                .write("metrics.json", format!("{doc_json}\n").as_bytes())
                .map_err(run_error)?;
            staged.commit().map_err(run_error)?;
        }
        return if json {
            emit(&format!("{doc_json}\n"))
        } else {
            emit(&tracking_table(&scenario, &results))
        };
    }
    let keep = if metrics_only || staged.is_none() {
        Keep::MetricsOnly
    } else {
        Keep::TimeSeries
    };
    let results = run_all_with(&scenario, keep, &progress);
    bar.finish_and_clear();
    let results = results.map_err(run_error)?;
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
        emit(&format!("{doc_json}\n"))?;
    } else {
        emit(&table(&scenario, &results))?;
    }
    Ok(())
}

/// `path` with `suffix` added to its file name (`a/b.csv` → `a/b.csv.partial`).
fn beside(path: &std::path::Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

fn cmd_sweep(
    file: PathBuf,
    set: Vec<String>,
    out: Option<PathBuf>,
    full: bool,
    plot: bool,
) -> Result<(), Failure> {
    use esosmc::sweep::{self, Grid};
    let grid = Grid::new(&file, &set).map_err(input_error)?;
    if plot {
        sweep::plot_axes(&grid).map_err(input_error)?;
        esosmc::plot::register_fonts().map_err(run_error)?;
    }
    // The output file is written beside its target and renamed into place at
    // the end: an unwritable path fails before work, a failed sweep leaves no
    // partial file.
    let staged = out
        .as_deref()
        .map(|p| {
            let tmp = beside(p, ".partial");
            std::fs::File::create(&tmp)
                .map(|f| (f, tmp.clone(), p.to_path_buf()))
                .map_err(|e| input_error(format!("{}: {e}", p.display())))
        })
        .transpose()?;
    let runs: u64 = grid
        .scenarios
        .iter()
        .map(|s| s.controllers.len() as u64)
        .sum();
    let bar = progress_bar(runs, "sweep {bar:30} {pos}/{len} runs, {eta} left");
    let outcomes = sweep::run(&grid, full, || bar.inc(1));
    bar.finish_and_clear();
    match staged {
        Some((f, tmp, target)) => {
            // The figure's files as `<stem>.partial.png|svg` first, then every
            // file renamed into place.
            let stem = target.with_extension("");
            let figures: Vec<(PathBuf, PathBuf)> = if plot {
                ["png", "svg"]
                    .iter()
                    .map(|ext| {
                        (
                            beside(&stem, &format!(".partial.{ext}")),
                            stem.with_extension(ext),
                        )
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let written = sweep::write_csv(std::io::BufWriter::new(f), &grid, &outcomes, full)
                .and_then(|()| {
                    if !plot {
                        return Ok(());
                    }
                    let name = stem.file_name().unwrap_or_default().to_string_lossy();
                    let title = format!(
                        "Sweep of {}: mean |e| by {}",
                        file.display(),
                        grid.axes[sweep::plot_axes(&grid)?.0].key
                    );
                    let fig = sweep::figure(&grid, &outcomes, &name, &title)?;
                    fig.write_png(&figures[0].0)?;
                    std::fs::write(&figures[1].0, fig.to_svg()?).map_err(|e| e.to_string())
                })
                .and_then(|()| {
                    std::iter::once((tmp.clone(), target.clone()))
                        .chain(figures.iter().cloned())
                        .try_for_each(|(from, to)| std::fs::rename(from, to))
                        .map_err(|e| e.to_string())
                });
            if let Err(e) = written {
                let _ = std::fs::remove_file(&tmp);
                for (t, _) in &figures {
                    let _ = std::fs::remove_file(t);
                }
                return Err(run_error(format!("{}: {e}", target.display())));
            }
            let also: String = figures
                .iter()
                .map(|(_, f)| format!(" and {}", f.display()))
                .collect();
            emit(&format!(
                "{}wrote {} points, {runs} runs ({}) to {}{also}\n",
                sweep::summary(&grid, &outcomes),
                grid.len(),
                if full {
                    "every metric"
                } else {
                    "tracking metrics"
                },
                target.display()
            ))
        }
        None => {
            let mut buf = Vec::new();
            sweep::write_csv(&mut buf, &grid, &outcomes, full).map_err(run_error)?;
            emit(&String::from_utf8_lossy(&buf))
        }
    }
}

fn cmd_bode(
    file: PathBuf,
    omega: Option<Vec<f64>>,
    json: bool,
    out: Option<PathBuf>,
) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    let omega = match omega {
        Some(list) => {
            if let Some(bad) = list.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
                return Err(input_error(format!(
                    "--omega: every frequency must be a finite number greater than zero, found {bad}"
                )));
            }
            list
        }
        None => esosmc::bode::default_omega(),
    };
    let staged = out
        .as_deref()
        .map(StagedDir::new)
        .transpose()
        .map_err(input_error)?;
    let doc = esosmc::bode::analyse(&scenario, &omega);
    let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        staged
            .write("bode.json", format!("{text}\n").as_bytes())
            .map_err(run_error)?;
        staged
            .write("bode.csv", esosmc::bode::to_csv(&doc).as_bytes())
            .map_err(run_error)?;
        staged.commit().map_err(run_error)?;
    }
    if json {
        emit(&format!("{text}\n"))?;
    } else {
        let mut lines = String::new();
        for c in &doc.controllers {
            let poles: Vec<String> = c
                .poles
                .iter()
                .map(|[re, im]| {
                    if im.abs() < 1e-6 {
                        format!("{re:.4}")
                    } else {
                        format!("{re:.4}{im:+.4}j")
                    }
                })
                .collect();
            lines += &format!(
                "{} ({}), channel {}: poles {}\n",
                c.name,
                c.kind,
                c.channel,
                poles.join(", ")
            );
        }
        for (ch, m) in doc.crossover.iter().enumerate() {
            for (k, v) in m {
                let v = v.map_or("none in 1e-3..1e3 rad/s".to_string(), |w| {
                    format!("{w:.4} rad/s")
                });
                lines += &format!(
                    "channel {}: {k} curves meet at {v}\n",
                    scenario.plant.channel_name(ch)
                );
            }
        }
        emit(&lines)?;
    }
    Ok(())
}

fn cmd_study(file: PathBuf, json: bool, out: Option<PathBuf>) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&file).map_err(input_error)?;
    let staged = out
        .as_deref()
        .map(StagedDir::new)
        .transpose()
        .map_err(input_error)?;
    // The study's runs are many and short: a spinner with the time elapsed.
    let spinner = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{spinner} studying {elapsed}") {
        spinner.set_style(style);
    }
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let doc = esosmc::study::study(&scenario);
    spinner.finish_and_clear();
    let doc = doc.map_err(run_error)?;
    let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        staged
            .write("study.json", format!("{text}\n").as_bytes())
            .map_err(run_error)?;
        staged.commit().map_err(run_error)?;
    }
    if json {
        return emit(&format!("{text}\n"));
    }
    let mut lines = String::from("max |y_Ts - y_continuous| (rad) by sample period Ts:\n");
    lines += &format!("{:<22} {:<14}", "controller", "discretisation");
    for ts in esosmc::study::CONVERGENCE_PERIODS {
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

fn cmd_hardware(out: PathBuf, json: bool) -> Result<(), Failure> {
    use esosmc::reproduce::ReproduceError;
    let rep = esosmc::hardware::hardware(&out).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let docs: Vec<_> = rep
            .runs
            .iter()
            .map(|r| esosmc::output::metrics_document(&r.scenario, &r.results))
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

fn cmd_reproduce(suite: Suite, out: Option<PathBuf>, json: bool) -> Result<(), Failure> {
    use esosmc::reproduce::{self, Options, ReproduceError};
    if suite == Suite::Hardware {
        return cmd_hardware(
            out.unwrap_or_else(|| PathBuf::from("results/hardware")),
            json,
        );
    }
    let out = out.unwrap_or_else(|| PathBuf::from("results/paper"));
    let scenarios = reproduce::paper_scenarios().map_err(run_error)?;
    let opts = Options {
        out: out.clone(),
        ..Options::default()
    };
    let rep = reproduce::reproduce(scenarios, &opts).map_err(|e| match e {
        ReproduceError::Output(m) => input_error(m),
        ReproduceError::Failed(m) => run_error(m),
    })?;
    if json {
        let doc = reproduce::json_document(&rep.runs);
        let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
        emit(&format!("{text}\n"))
    } else {
        emit(&format!(
            "{}wrote {} files to {}\n",
            reproduce::summary(&rep),
            rep.files.len(),
            out.display()
        ))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            file,
            out,
            json,
            metrics_only,
            tracking_only,
        } => cmd_run(file, out, json, metrics_only, tracking_only),
        Command::Sweep {
            file,
            set,
            out,
            full,
            plot,
        } => cmd_sweep(file, set, out, full, plot),
        Command::Bode {
            file,
            omega,
            json,
            out,
        } => cmd_bode(file, omega, json, out),
        Command::Study { file, json, out } => cmd_study(file, json, out),
        Command::Reproduce { suite, out, json } => cmd_reproduce(suite, out, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("esosmc: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
