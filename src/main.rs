//! The `esosmc` command line.

use clap::{Parser, Subcommand};
use esosmc::render::output::{
    metrics_document, table, tracking_table, OutputError, StagedDir, StagedFiles,
};
use esosmc::scenario::Scenario;
use esosmc::sim::simulate::{run_all_tracking_with, run_all_with, total_samples, Keep};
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
        /// Write DIR/timeseries.csv and DIR/metrics.json. DIR must be new,
        /// empty or an earlier esosmc output (it is then replaced as a whole).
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
    /// Frequency analysis of every controller of a scenario on its own plant,
    /// linearised at an equilibrium, beside the nominal model (the paper's
    /// transfer functions, eqs 53, 60, 61, A31): closed-loop poles, stability,
    /// gain and phase margins of the loop broken at the plant input.
    Bode {
        /// The scenario file (TOML).
        file: PathBuf,
        /// Angular frequencies in rad/s, comma-separated (default: 200 points,
        /// 0.01 to 1000, logarithmic).
        #[arg(long, value_name = "LIST", value_delimiter = ',')]
        omega: Option<Vec<f64>>,
        /// Linearise at these positions, one per channel, velocity zero
        /// (default: the scenario's initial positions).
        #[arg(
            long,
            value_name = "LIST",
            value_delimiter = ',',
            allow_hyphen_values = true
        )]
        at: Option<Vec<f64>>,
        /// Print the analysis document (JSON).
        #[arg(long)]
        json: bool,
        /// Write DIR/bode.json, DIR/bode.csv, DIR/margins.csv and one Bode
        /// figure per controller and channel,
        /// DIR/bode_<controller>_<channel>.png and .svg (the folder is
        /// replaced as a whole).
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
    /// Print a shell completion script: `esosmc completions bash >
    /// ~/.local/share/bash-completion/completions/esosmc`.
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff): `esosmc man | man -l -`. With --out, write
    /// one page per command instead, esosmc.1 and esosmc-SUBCOMMAND.1.
    Man {
        /// Write the pages to DIR (the folder is replaced as a whole).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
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

/// An output that cannot be written: exit 2 when refused before any work,
/// 1 when it failed after.
fn output_error(e: OutputError) -> Failure {
    Failure {
        code: e.exit_code(),
        message: e.to_string(),
    }
}

/// The staged output folder `out`, checked before any work.
fn stage(out: Option<&std::path::Path>) -> Result<Option<StagedDir>, Failure> {
    out.map(StagedDir::new).transpose().map_err(output_error)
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

/// `FILE`'s stem with the extension `ext`, beside it: `a/exp.v1.csv` →
/// `a/exp.v1.png`.
fn beside_stem(file: &std::path::Path, ext: &str) -> PathBuf {
    let stem = file.file_stem().unwrap_or_default().to_string_lossy();
    file.with_file_name(format!("{stem}.{ext}"))
}

fn cmd_sweep(
    file: PathBuf,
    set: Vec<String>,
    out: Option<PathBuf>,
    full: bool,
    plot: bool,
) -> Result<(), Failure> {
    use esosmc::studies::sweep::{self, Grid};
    let grid = Grid::new(&file, &set).map_err(input_error)?;
    if plot {
        sweep::plot_axes(&grid).map_err(input_error)?;
        esosmc::render::plot::register_fonts().map_err(run_error)?;
    }
    // The CSV (and the figure's files) are staged beside their targets and
    // renamed into place at the end: every refusal comes before any work, a
    // failed sweep leaves no partial file.
    if let (Some(p), true) = (&out, plot) {
        let ext = p.extension().map(|e| e.to_ascii_lowercase());
        if ext.as_deref().is_some_and(|e| e == "png" || e == "svg") {
            return Err(input_error(format!(
                "{}: refused: --plot writes the figure beside the CSV as {} and {}, \
                 so the CSV cannot be named .{}: give --out a .csv name",
                p.display(),
                beside_stem(p, "png").display(),
                beside_stem(p, "svg").display(),
                ext.unwrap_or_default().to_string_lossy()
            )));
        }
    }
    let targets: Option<Vec<PathBuf>> = out.as_deref().map(|p| {
        let mut t = vec![p.to_path_buf()];
        if plot {
            t.extend(["png", "svg"].map(|ext| beside_stem(p, ext)));
        }
        t
    });
    let staged = targets
        .as_deref()
        .map(StagedFiles::new)
        .transpose()
        .map_err(output_error)?;
    let runs: u64 = grid
        .scenarios
        .iter()
        .map(|s| s.controllers.len() as u64)
        .sum();
    let bar = progress_bar(runs, "sweep {bar:30} {pos}/{len} runs, {eta} left");
    let outcomes = sweep::run(&grid, full, || bar.inc(1));
    bar.finish_and_clear();
    let (Some(staged), Some(targets)) = (staged, targets) else {
        let mut buf = Vec::new();
        sweep::write_csv(&mut buf, &grid, &outcomes, full).map_err(run_error)?;
        return emit(&String::from_utf8_lossy(&buf));
    };
    let target = &targets[0];
    let csv = staged.file(0).map_err(output_error)?;
    sweep::write_csv(std::io::BufWriter::new(csv), &grid, &outcomes, full)
        .map_err(|e| run_error(format!("{}: {e}", target.display())))?;
    if plot {
        let name = target
            .with_extension("")
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let axis = sweep::plot_axes(&grid).map_err(run_error)?.0;
        let title = format!(
            "Sweep of {}: mean |e| by {}",
            file.display(),
            grid.axes[axis].key
        );
        let fig = sweep::figure(&grid, &outcomes, &name, &title).map_err(run_error)?;
        let (png, svg) = (staged.path(1), staged.path(2));
        let (Some(png), Some(svg)) = (png, svg) else {
            return Err(run_error("the staged figures are missing"));
        };
        fig.write_png(png).map_err(run_error)?;
        let text = fig.to_svg().map_err(run_error)?;
        std::fs::write(svg, text)
            .map_err(|e| run_error(format!("{}: {e}", targets[2].display())))?;
    }
    staged.commit().map_err(output_error)?;
    let also: String = targets[1..]
        .iter()
        .map(|f| format!(" and {}", f.display()))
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

fn cmd_bode(
    file: PathBuf,
    omega: Option<Vec<f64>>,
    at: Option<Vec<f64>>,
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
        None => esosmc::studies::bode::default_omega(),
    };
    let staged = stage(out.as_deref())?;
    let doc = esosmc::studies::bode::analyse(&scenario, &omega, at.as_deref()).map_err(|e| {
        let source = if at.is_some() {
            "--at".to_string()
        } else {
            file.display().to_string()
        };
        input_error(format!("{source}: {e}"))
    })?;
    non_finite_analysis(&doc).map_err(run_error)?;
    let text = serde_json::to_string_pretty(&doc).map_err(run_error)?;
    if let Some(staged) = staged {
        staged
            .write("bode.json", format!("{text}\n").as_bytes())
            .map_err(output_error)?;
        staged
            .write("bode.csv", esosmc::studies::bode::to_csv(&doc).as_bytes())
            .map_err(output_error)?;
        staged
            .write(
                "margins.csv",
                esosmc::studies::bode::margins_csv(&doc).as_bytes(),
            )
            .map_err(output_error)?;
        for f in esosmc::studies::bode::figures(&doc) {
            f.write_png(&staged.path(&format!("{}.png", f.name)))
                .map_err(run_error)?;
            staged
                .write(
                    &format!("{}.svg", f.name),
                    f.to_svg().map_err(run_error)?.as_bytes(),
                )
                .map_err(output_error)?;
        }
        staged.commit().map_err(output_error)?;
    }
    if json {
        emit(&format!("{text}\n"))?;
    } else {
        emit(&esosmc::studies::bode::to_text(&doc))?;
    }
    Ok(())
}

/// The first number of the analysis that is not finite, as an error naming
/// the controller, the value and, for a response, its frequency.
fn non_finite_analysis(doc: &esosmc::studies::bode::BodeDocument) -> Result<(), String> {
    use esosmc::sim::finite::first_non_finite;
    let bad = |what: String, n: esosmc::sim::finite::NonFinite| {
        // A response's values are indexed by frequency: `…[j]` at the end.
        let at = n
            .path
            .rsplit_once('[')
            .and_then(|(_, j)| j.strip_suffix(']')?.parse::<usize>().ok())
            .and_then(|j| doc.omega.get(j))
            .map_or(String::new(), |w| format!(" at omega = {w:e} rad/s"));
        Err(format!(
            "the analysis of {what} is not finite: {n}{at} (a frequency in --omega, or a \
             gain, beyond what the analysis can evaluate)"
        ))
    };
    for c in &doc.controllers {
        if let Some(n) = first_non_finite(c) {
            return bad(format!("'{}', channel {}", c.name, c.channel), n);
        }
    }
    match first_non_finite(doc) {
        Some(n) => bad(format!("scenario {}", doc.scenario), n),
        None => Ok(()),
    }
}

fn cmd_study(file: PathBuf, json: bool, out: Option<PathBuf>) -> Result<(), Failure> {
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

fn cmd_hardware(out: PathBuf, json: bool) -> Result<(), Failure> {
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

fn cmd_reproduce(suite: Suite, out: Option<PathBuf>, json: bool) -> Result<(), Failure> {
    use esosmc::suites::paper::{self, Options, ReproduceError};
    if suite == Suite::Hardware {
        return cmd_hardware(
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Before any parallel work: no value of RAYON_NUM_THREADS may panic.
    if let Err(e) = esosmc::sim::threads::init() {
        eprintln!("esosmc: error: {e}");
        let input = !matches!(e, esosmc::sim::threads::ThreadsError::CannotStart(_));
        return ExitCode::from(if input { 2 } else { 1 });
    }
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
            at,
            json,
            out,
        } => cmd_bode(file, omega, at, json, out),
        Command::Study { file, json, out } => cmd_study(file, json, out),
        Command::Reproduce { suite, out, json } => cmd_reproduce(suite, out, json),
        Command::Completions { shell } => cmd_completions(shell),
        Command::Man { out } => cmd_man(out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("esosmc: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// `esosmc completions SHELL`: the completion script on stdout.
fn cmd_completions(shell: clap_complete::Shell) -> Result<(), Failure> {
    use clap::CommandFactory;
    let mut cmd = Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut cmd, "esosmc", &mut script);
    emit(&String::from_utf8_lossy(&script))
}

/// `esosmc man [--out DIR]`: the manual page on stdout, or one page per
/// command in DIR.
fn cmd_man(out: Option<PathBuf>) -> Result<(), Failure> {
    use clap::CommandFactory;
    // Built, every subcommand carries its page name (`esosmc-run`).
    let mut cmd = Cli::command().disable_help_subcommand(true);
    cmd.build();
    let render = |man: &clap_mangen::Man| -> Result<Vec<u8>, Failure> {
        let mut page = Vec::new();
        man.render(&mut page).map_err(run_error)?;
        let mut page = title_first(&String::from_utf8_lossy(&page));
        // Before VERSION, where man pages have it; else at the end.
        let at = page.find("\n.SH VERSION\n").map_or(page.len(), |i| i + 1);
        page.insert_str(at, EXIT_STATUS);
        Ok(page.into_bytes())
    };
    let top = clap_mangen::Man::new(cmd.clone());
    let Some(out) = out else {
        return emit(&String::from_utf8_lossy(&render(&top)?));
    };
    let staged = StagedDir::new(&out).map_err(output_error)?;
    let pages: Vec<clap_mangen::Man> = std::iter::once(top)
        .chain(cmd.get_subcommands().cloned().map(clap_mangen::Man::new))
        .collect();
    for man in &pages {
        staged
            .write(&man.get_filename(), &render(man)?)
            .map_err(output_error)?;
    }
    staged.commit().map_err(output_error)?;
    emit(&format!(
        "wrote {} manual pages to {}\n",
        pages.len(),
        out.display()
    ))
}

/// The EXIT STATUS section of every manual page (roff).
const EXIT_STATUS: &str = r#".SH "EXIT STATUS"
.TP
\fB0\fR
Success.
.TP
\fB1\fR
The run failed (a diverging simulation: the message names the time, controller, channel and state).
.TP
\fB2\fR
Bad input (the message names the file, line and key), or output refused.
"#;

/// A page with its `.TH` title line first: the renderer puts its definition of
/// the apostrophe string (`.ie`/`.el`) above the title; below it the string
/// is defined just as well, and the page starts as man pages do.
fn title_first(page: &str) -> String {
    let mut lines: Vec<&str> = page.lines().collect();
    if let Some(i) = lines.iter().position(|l| l.starts_with(".TH ")) {
        let title = lines.remove(i);
        lines.insert(0, title);
    }
    lines.join("\n") + "\n"
}
