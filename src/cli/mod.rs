//! The `esosmc` command line: one file per command (its arguments and what it
//! does) and [`common`], what they share (the [`common::Failure`] with its exit
//! code, output staging, progress bars, stdout).
//!
//! A new command is one new file with its `Args` struct and its function, plus
//! its variant in [`Command`] and its arm in [`main`].

mod bode;
mod common;
mod docs;
mod model;
mod montecarlo;
mod pil;
mod reproduce;
mod run;
mod study;
mod sweep;
mod tune;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// ESO-based sliding-mode control: simulate, analyse, reproduce.
#[derive(Parser)]
#[command(name = "esosmc", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every controller of a scenario file and print a table of metrics.
    Run(run::RunArgs),
    /// Run a scenario over a grid of values of its keys (gains, tolerances,
    /// anything in the file) and write one CSV row per point, controller and
    /// channel. A run that diverges is a row that says so, not a failure.
    Sweep(sweep::SweepArgs),
    /// Frequency analysis of every controller of a scenario on its own plant,
    /// linearised at an equilibrium, beside the nominal model (the paper's
    /// transfer functions, eqs 53, 60, 61, A31): closed-loop poles, stability,
    /// gain and phase margins of the loop broken at the plant input.
    Bode(bode::BodeArgs),
    /// Discretisation study: how each controller's discrete update converges to
    /// its continuous-time law as Ts → 0, and the largest Ts at which it still
    /// works, with forward Euler and with the exact zero-order hold.
    Study(study::StudyArgs),
    /// Processor in the loop: run every controller of a scenario as f32
    /// firmware on an emulated Cortex-M4F (QEMU), closed around the plant
    /// simulated here, and report its metrics, its deviation from the host's
    /// f32 and f64 loops, instructions per update, flash, RAM and stack.
    Pil(pil::PilArgs),
    /// Reproduce the paper end to end: run the five paper scenarios (embedded
    /// in the binary), write every figure (PNG and SVG), report.md,
    /// report.html and metrics.json to DIR (replaced as a whole).
    Reproduce(reproduce::ReproduceArgs),
    /// Tune the keys of each controller of the file's [tune] table by CMA-ES:
    /// a weighted sum of metrics under hard constraints, optionally robust
    /// over [uncertainty]; writes the tuned scenario file (comments kept).
    Tune(tune::TuneArgs),
    /// Monte Carlo: every controller on N scenarios drawn from the file's
    /// [uncertainty] table; percentiles of every metric, probability of
    /// failure, histograms and ECDFs. --shard I/K runs one part.
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Merge the parts of a sharded Monte Carlo, tune or sweep into the files
    /// of the unsharded run, byte for byte.
    Merge(montecarlo::MergeArgs),
    /// A plant's model at one state: a URDF robot's movable joints (tree
    /// order, limits, damping, friction) and its rigid-body terms M(q),
    /// C(q, dq) dq + g(q), g(q) and the acceleration for --tau; or a
    /// scenario plant's channels and accelerations.
    Model(model::ModelArgs),
    /// Print a shell completion script: `esosmc completions bash >
    /// ~/.local/share/bash-completion/completions/esosmc`.
    Completions(docs::CompletionsArgs),
    /// Print the manual page (roff): `esosmc man | man -l -`. With --out, write
    /// one page per command instead, esosmc.1 and esosmc-SUBCOMMAND.1.
    Man(docs::ManArgs),
}

/// Parses the command line, runs the command and reports its failure on
/// stderr: exit 0 on success, 2 for bad input, 1 for a failed run.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // RAYON_NUM_THREADS is checked before any work, and the pool built before any
    // parallel work, so that no value of it may panic. Commands that run nothing in
    // parallel start no thread, and `run` starts the pool only for runs long enough
    // to gain from it (`runs_in_parallel`).
    let needs_pool = !matches!(
        cli.command,
        Command::Run(_) | Command::Model(_) | Command::Completions(_) | Command::Man(_)
    );
    if let Err(f) = common::start_threads(needs_pool) {
        eprintln!("esosmc: error: {}", f.message);
        return ExitCode::from(f.code);
    }
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Bode(args) => bode::bode(args),
        Command::Study(args) => study::study(args),
        Command::Pil(args) => pil::pil(args),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Tune(args) => tune::tune(args),
        Command::Montecarlo(args) => montecarlo::montecarlo(args),
        Command::Merge(args) => montecarlo::merge(args),
        Command::Model(args) => model::model(args),
        Command::Completions(args) => docs::completions(args),
        Command::Man(args) => docs::man(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("esosmc: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
