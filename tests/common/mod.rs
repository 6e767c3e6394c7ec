//! Helpers shared by the integration tests (`mod common;`): scratch folders,
//! running the binary, checking a refusal, the shipped and the small
//! scenarios they edit. Each test crate uses some of them.

#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `esosmc` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_esosmc");

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty folder for one test: `CRATE-NAME` (`CRATE` the test file's
/// name) under cargo's folder for test files.
pub fn scratch(name: &str) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Runs the binary with `RUST_BACKTRACE=1` (a panic would show it).
pub fn esosmc(args: &[&OsStr]) -> Output {
    Command::new(BIN)
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("the binary runs")
}

/// Runs the binary with `RUST_BACKTRACE=1` and `env`, collecting stdout and
/// stderr; a run still going after `limit` is killed and fails the test.
pub fn esosmc_within(args: &[&str], env: &[(&str, &str)], limit: Duration) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .env("RUST_BACKTRACE", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("the binary runs");
    // The pipes are drained while the child runs (a long message must not
    // block it).
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut buf);
            }
            buf
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("esosmc {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().expect("stdout"),
        stderr: stderr.join().expect("stderr"),
    }
}

/// Checks a refusal of input: exit code 2, nothing on stdout, exactly one
/// line on stderr, `esosmc: error: MESSAGE`, with no panic and no backtrace.
/// Returns MESSAGE. `what` names the case in a failure (which quotes at most
/// 300 characters of stderr: a message may echo an enormous input).
pub fn refused(out: &Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: exit code; stderr: {stderr:.300}"
    );
    assert!(out.stdout.is_empty(), "{what}: stdout not empty");
    assert!(
        stderr.ends_with('\n') && stderr.matches('\n').count() == 1,
        "{what}: stderr must be exactly one line, got {stderr:.300}"
    );
    for word in ["panicked", "backtrace", "RUST_BACKTRACE"] {
        assert!(!stderr.contains(word), "{what}: {word} in {stderr:.300}");
    }
    let msg = stderr
        .strip_prefix("esosmc: error: ")
        .unwrap_or_else(|| panic!("{what}: no `esosmc: error: ` prefix in {stderr:.300}"));
    msg.trim_end().to_string()
}

/// `scenarios/paper/NAME.toml` with each `(from, to)` replaced (each must
/// occur).
pub fn edited(name: &str, edits: &[(&str, &str)]) -> String {
    let path = root().join("scenarios/paper").join(format!("{name}.toml"));
    let mut text = std::fs::read_to_string(path).expect("shipped scenario");
    for (from, to) in edits {
        assert!(text.contains(from), "{name}.toml has no {from:?}");
        text = text.replace(from, to);
    }
    text
}

/// A scenario `name` on the second-order plant (`input_gain = 1`) tracking
/// the constant 1: its `[simulation]` lines, then `tables` (TOML).
pub fn second_order(name: &str, simulation: &str, tables: &str) -> String {
    format!(
        "name = \"{name}\"\n[simulation]\n{simulation}\n[plant]\nkind = \"second-order\"\n\
         input_gain = 1.0\n[[reference]]\nkind = \"constant\"\nvalue = 1.0\n{tables}"
    )
}

/// A `[simulation]` table: `duration_s` s in steps of `step_s` s, sampled
/// every millisecond.
pub fn simulation_table(duration_s: f64, step_s: f64) -> String {
    format!(
        "[simulation]\nduration_s = {duration_s:?}\nstep_s = {step_s:?}\n\
         output_step_s = 1e-3\n"
    )
}

/// The paper's second-order plant of cases 1 to 4 as a `[plant]` table:
/// b = 1, f(x, ẋ) = 5 ẋ cos(x) (scenarios/paper/case1.toml).
pub const PAPER_PLANT: &str = "[plant]\nkind = \"second-order\"\ninput_gain = 1.0\n\
     dynamics = { kind = \"velocity-cos\", gain = 5.0 }\n";

/// An ESO-based SMC controller `name` for [`second_order`]: b0 = 1,
/// ω_o = 15, εo = 1, K = 50, εc = 1, c1 = 5.
pub fn smc(name: &str) -> String {
    controller(name, "eso-smc", "")
}

/// An ESO-based PID-SMC controller `name` for [`second_order`]: the gains of
/// [`smc`], and c2 = 2.5.
pub fn pidsmc(name: &str) -> String {
    controller(name, "eso-pidsmc", "c2 = 2.5\n")
}

fn controller(name: &str, kind: &str, more: &str) -> String {
    format!(
        "[[controller]]\nname = \"{name}\"\nkind = \"{kind}\"\n[[controller.channel]]\n\
         b0 = 1.0\nobserver_bandwidth = 15.0\neps_o = 1.0\nk = 50.0\neps_c = 1.0\nc1 = 5.0\n{more}"
    )
}

/// The paper's arm (docs/scenarios.md §3) as a `[plant]` table: m = (2, 1.5)
/// kg, L = (0.5, 0.4) m, lc = L/2, I = m L²/12, g = 9.81 m/s².
pub const ARM_PLANT: &str = "[plant]\nkind = \"two-link-arm\"\nmasses_kg = [2.0, 1.5]\n\
     lengths_m = [0.5, 0.4]\ncom_m = [0.25, 0.2]\ninertias_kg_m2 = [0.041666666666666664, 0.02]\n\
     gravity_m_s2 = 9.81\n";

/// An ESO-based SMC controller `name` for the arm, the gains of the paper's
/// Table 5: joint 1 ω_o = 20, K = 100, c1 = 10; joint 2 ω_o = 18, K = 88,
/// c1 = 5; b0 = 1 and εo = εc = 1 for both.
pub fn arm_smc(name: &str) -> String {
    arm_controller(name, "eso-smc", "")
}

/// An ESO-based PID-SMC controller `name` for the arm: the gains of
/// [`arm_smc`], and c2 = 2.5 for both joints.
pub fn arm_pidsmc(name: &str) -> String {
    arm_controller(name, "eso-pidsmc", "c2 = 2.5\n")
}

fn arm_controller(name: &str, kind: &str, more: &str) -> String {
    let joint = |a: f64, k: f64, c1: f64| {
        format!(
            "[[controller.channel]]\nb0 = 1.0\nobserver_bandwidth = {a:?}\neps_o = 1.0\n\
             k = {k:?}\neps_c = 1.0\nc1 = {c1:?}\n{more}"
        )
    };
    format!(
        "[[controller]]\nname = \"{name}\"\nkind = \"{kind}\"\n{}{}",
        joint(20.0, 100.0, 10.0),
        joint(18.0, 88.0, 5.0)
    )
}

/// The numeric step metrics' keys in the metrics document and the sweep's
/// CSV, in their order (src/analysis/step.rs).
pub const STEP_NUMBER_KEYS: [&str; 6] = [
    "rise_time_s",
    "settling_time_s",
    "overshoot_percent",
    "peak",
    "peak_time_s",
    "steady_state_error",
];

/// Runs the binary on `threads` threads (`RAYON_NUM_THREADS`) and requires
/// it to succeed within five minutes; its output.
pub fn esosmc_ok(args: &[&str], threads: &str) -> Output {
    let out = esosmc_within(
        args,
        &[("RAYON_NUM_THREADS", threads)],
        Duration::from_secs(300),
    );
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Compares every number of `a` and `b` to `tol` (relative, at least
/// absolute), skipping the keys in `skip`; returns how many were compared.
pub fn json_close(
    a: &serde_json::Value,
    b: &serde_json::Value,
    tol: f64,
    skip: &[&str],
    path: &str,
) -> usize {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .filter(|(k, _)| !skip.contains(&k.as_str()))
            .map(|(k, v)| {
                let w = y.get(k).unwrap_or_else(|| panic!("{path}.{k} missing"));
                json_close(v, w, tol, skip, &format!("{path}.{k}"))
            })
            .sum(),
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            x.iter()
                .zip(y)
                .enumerate()
                .map(|(i, (v, w))| json_close(v, w, tol, skip, &format!("{path}[{i}]")))
                .sum()
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= tol * x.abs().max(1.0),
                "{path}: {x} vs {y}"
            );
            1
        }
        (Value::String(x), Value::String(y)) => {
            assert_eq!(x, y, "{path}");
            0
        }
        (x, y) => {
            assert_eq!(x, y, "{path}");
            0
        }
    }
}
