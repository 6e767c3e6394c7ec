//! What the commands share: the failure with its exit code, output staging,
//! stdout and progress bars.

use esosmc::render::output::{OutputError, StagedDir};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A failure and its exit code: 2 for bad input, 1 for a failed run.
pub(crate) struct Failure {
    /// The exit code.
    pub code: u8,
    /// The message, printed after `esosmc: error: `.
    pub message: String,
}

/// Checks RAYON_NUM_THREADS (a bad value is bad input, exit 2) and, when
/// `start`, builds the global thread pool (exit 1 when no thread can start).
/// Called before any parallel work: with `start` false, nothing may run in
/// parallel until a second call with `start` true.
pub(crate) fn start_threads(start: bool) -> Result<(), Failure> {
    use esosmc::sim::threads::{check, init, ThreadsError};
    let result = if start { init().map(|_| ()) } else { check() };
    result.map_err(|e| match e {
        ThreadsError::CannotStart(_) => run_error(e),
        _ => input_error(e),
    })
}

/// Bad input: exit 2.
pub(crate) fn input_error(message: impl ToString) -> Failure {
    Failure {
        code: 2,
        message: message.to_string(),
    }
}

/// A failed run: exit 1.
pub(crate) fn run_error(message: impl ToString) -> Failure {
    Failure {
        code: 1,
        message: message.to_string(),
    }
}

/// An output that cannot be written: exit 2 when refused before any work,
/// 1 when it failed after.
pub(crate) fn output_error(e: OutputError) -> Failure {
    Failure {
        code: e.exit_code(),
        message: e.to_string(),
    }
}

/// The `--shard I/K` of a study command, parsed (`None` without one); a bad
/// value is an input error, before any work.
pub(crate) fn shard(arg: Option<&str>) -> Result<Option<esosmc::studies::shard::Shard>, Failure> {
    arg.map(esosmc::studies::shard::Shard::parse)
        .transpose()
        .map_err(input_error)
}

/// The staged output folder `out`, checked before any work.
pub(crate) fn stage(out: Option<&std::path::Path>) -> Result<Option<StagedDir>, Failure> {
    out.map(StagedDir::new).transpose().map_err(output_error)
}

/// Writes to stdout; a closed pipe (`esosmc … | head`) ends quietly.
pub(crate) fn emit(text: &str) -> Result<(), Failure> {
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
pub(crate) fn progress_bar(total: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}
