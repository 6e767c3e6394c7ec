//! A loop that is unstable by analysis diverges in simulation, and the run says
//! when, where and why, exits 1, and leaves no output that looks complete.

use esosmc::lti::paper::{exact_linearisation, LinearPlant, LoopParams};
use std::path::Path;
use std::process::Command;

const UNSTABLE: &str = "tests/unstable/reversed_actuator.toml";

/// Why the reversed actuator is unstable: with b = -b0 the exact linearisation
/// of either controller has a pole in the right half-plane (with b = +b0, as
/// designed, all poles are in the left half-plane).
#[test]
fn reversed_actuator_is_unstable_by_analysis() {
    for c2 in [None, Some(2.5)] {
        let p = LoopParams::from_bandwidth(15.0, 50.0, 1.0, 1.0, 5.0, c2);
        let reversed = LinearPlant {
            b: -1.0,
            f1: 0.0,
            f2: 0.0,
        };
        let max_re = |b: &LinearPlant| {
            exact_linearisation(&p, b)
                .poles()
                .iter()
                .map(|z| z.re)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        assert!(
            max_re(&reversed) > 0.1,
            "c2 = {c2:?}: expected an unstable pole"
        );
        assert!(max_re(&LinearPlant::nominal(1.0)) < 0.0);
    }
}

#[test]
fn divergence_names_time_controller_channel_and_state_and_keeps_old_output() {
    let dir = std::env::temp_dir().join(format!("esosmc-divergence-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // A previous esosmc output in the folder.
    let previous = Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .args([
            "run",
            "scenarios/paper/case1.toml",
            "--tracking-only",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(previous.status.success());
    let previous = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .args(["run", UNSTABLE, "--out"])
        .arg(&dir)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    for needle in [
        "diverged at t = ",
        "controller 'ESO-based SMC'",
        "channel x",
        "exceeds the bound",
    ] {
        assert!(err.contains(needle), "missing {needle:?} in {err}");
    }
    assert!(!err.contains("panicked"));
    // The time is a number inside the run.
    let t: f64 = err
        .split("t = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(t > 0.0 && t < 10.0);
    // The previous output is untouched, and nothing partial is left beside it.
    assert_eq!(
        std::fs::read_to_string(dir.join("metrics.json")).unwrap(),
        previous
    );
    assert!(!dir.join("timeseries.csv").exists());
    let parent = dir.parent().unwrap();
    let stem = dir.file_name().unwrap().to_string_lossy().into_owned();
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(&format!(".{stem}.partial"))
        })
        .collect();
    assert!(leftovers.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(Path::new(UNSTABLE).exists());
}

/// The same unstable loop under every adaptive integrator: the run stops with
/// the divergence (when, where, why), exit 1, whatever the method.
#[test]
fn divergence_is_reported_by_every_adaptive_integrator() {
    let text = std::fs::read_to_string(UNSTABLE).unwrap();
    let dir =
        std::env::temp_dir().join(format!("esosmc-divergence-adaptive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for method in ["dopri5", "dop853", "rodas4", "auto"] {
        let file = dir.join(format!("{method}.toml"));
        let with = text.replace(
            "mode = \"continuous\"",
            &format!("mode = \"continuous\"\nintegrator = \"{method}\"\nrtol = 1e-8\natol = 1e-11"),
        );
        assert_ne!(with, text);
        std::fs::write(&file, with).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
            .arg("run")
            .arg(&file)
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{method}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{method}: {err}");
        for needle in [
            "diverged at t = ",
            "controller 'ESO-based SMC'",
            "exceeds the bound",
        ] {
            assert!(
                err.contains(needle),
                "{method}: missing {needle:?} in {err}"
            );
        }
        assert!(!err.contains("panicked"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
