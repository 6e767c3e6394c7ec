//! The thread pool, sized from `RAYON_NUM_THREADS` and built explicitly, so
//! that no value of the environment can make the first parallel loop panic
//! (rayon's own lazy start panics when it cannot spawn the threads asked for).
//!
//! * unset, empty or `0`: one thread per CPU ([`std::thread::available_parallelism`]);
//! * a whole number `n` (digits only): `n` threads, at most
//!   [`MAX_THREADS_PER_CPU`] per CPU (more only adds scheduling; any larger
//!   value, however many digits, is that many);
//! * anything else: an error naming the variable.
//!
//! When the threads asked for cannot be started, the pool falls back to one
//! per CPU and then to one thread.

use std::ffi::OsStr;
use std::fmt;

/// The variable read.
pub const VARIABLE: &str = "RAYON_NUM_THREADS";

/// The most threads per CPU a pool is given.
pub const MAX_THREADS_PER_CPU: usize = 8;

/// A value of [`VARIABLE`] that is not a thread count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ThreadsError {
    /// The value is not valid Unicode.
    NotUnicode,
    /// The value is not a whole number.
    NotAWholeNumber(String),
    /// No thread pool could be started, not even one of one thread.
    CannotStart(String),
}

impl fmt::Display for ThreadsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let expected =
            "expected a whole number of threads (digits only; empty or 0 for one per CPU)";
        match self {
            ThreadsError::NotUnicode => write!(f, "{VARIABLE}: not valid Unicode; {expected}"),
            ThreadsError::NotAWholeNumber(v) => write!(f, "{VARIABLE}={v:?}: {expected}"),
            ThreadsError::CannotStart(e) => write!(f, "cannot start the thread pool: {e}"),
        }
    }
}

impl std::error::Error for ThreadsError {}

/// The thread count a value of [`VARIABLE`] asks for: `None` for one per CPU
/// (unset, empty or `0`); a count too large for `usize` saturates.
pub fn requested(value: Option<&OsStr>) -> Result<Option<usize>, ThreadsError> {
    let Some(value) = value else { return Ok(None) };
    let text = value.to_str().ok_or(ThreadsError::NotUnicode)?;
    if text.is_empty() {
        return Ok(None);
    }
    if !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err(ThreadsError::NotAWholeNumber(text.to_string()));
    }
    // Digits only: the parse fails only by overflow.
    let n = text.parse::<usize>().unwrap_or(usize::MAX);
    Ok((n > 0).then_some(n))
}

/// The threads a pool is given for `requested` on a machine of `cpus` CPUs.
pub fn count(requested: Option<usize>, cpus: usize) -> usize {
    let cpus = cpus.max(1);
    requested.map_or(cpus, |n| n.min(cpus.saturating_mul(MAX_THREADS_PER_CPU)))
}

/// The CPUs this process may use (1 when unknown).
pub fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Checks [`VARIABLE`] without starting any thread or asking how many CPUs
/// there are (for a command that may need no pool: the count reads the
/// process's CPU quota from its cgroup files): the error [`init`] would give
/// for its value.
pub fn check() -> Result<(), ThreadsError> {
    requested(std::env::var_os(VARIABLE).as_deref()).map(|_| ())
}

/// The pool size [`VARIABLE`] asks for on a machine of `cpus` CPUs.
fn size_on(cpus: usize) -> Result<usize, ThreadsError> {
    Ok(count(
        requested(std::env::var_os(VARIABLE).as_deref())?,
        cpus,
    ))
}

/// Builds the global thread pool from [`VARIABLE`]; returns its size. Call
/// once, before any parallel work.
pub fn init() -> Result<usize, ThreadsError> {
    let cpus = cpus();
    let n = size_on(cpus)?;
    let mut last = String::new();
    for size in [n, cpus, 1] {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(size)
            .build_global()
        {
            Ok(()) => return Ok(size),
            Err(e) => last = e.to_string(),
        }
    }
    Err(ThreadsError::CannotStart(last))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_of_the_variable() {
        let r = |s: &str| requested(Some(OsStr::new(s)));
        assert_eq!(requested(None), Ok(None));
        assert_eq!(r(""), Ok(None));
        assert_eq!(r("0"), Ok(None));
        assert_eq!(r("000"), Ok(None));
        assert_eq!(r("3"), Ok(Some(3)));
        assert_eq!(r("99999999999999999999999"), Ok(Some(usize::MAX)));
        for bad in ["abc", "-1", "+2", " 2", "2 ", "1.5", "1e3", "٣"] {
            assert_eq!(r(bad), Err(ThreadsError::NotAWholeNumber(bad.into())));
            assert!(r(bad).unwrap_err().to_string().contains(VARIABLE));
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_value_that_is_not_unicode_is_refused() {
        use std::os::unix::ffi::OsStrExt;
        let v = OsStr::from_bytes(b"\xff2");
        assert_eq!(requested(Some(v)), Err(ThreadsError::NotUnicode));
    }

    #[test]
    fn counts_are_clamped_per_cpu() {
        assert_eq!(count(None, 4), 4);
        assert_eq!(count(None, 0), 1);
        assert_eq!(count(Some(2), 4), 2);
        assert_eq!(count(Some(100_000), 2), 2 * MAX_THREADS_PER_CPU);
        assert_eq!(count(Some(usize::MAX), usize::MAX), usize::MAX);
    }
}
