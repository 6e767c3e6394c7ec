//! A run ends `ok` only when it stayed bounded relative to the scenario's own
//! scale and every result is finite; anything else is exit 1 with a message
//! that says when, where and why (and a `sweep` row that says so).
//!
//! Each test is a failure once seen: a reversed actuator that ran to the end
//! as `ok`, an overflowing disturbance printed as `inf`, a frequency that made
//! the analysis NaN, and a switching gain that made the adaptive integrators
//! take tiny steps forever.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

mod common;

use common::{edited, esosmc_within, root, scratch};

fn esosmc(args: &[&str]) -> Output {
    esosmc_within(args, &[], Duration::from_secs(120))
}

/// Checks a failed run: exit 1, nothing on stdout, one line on stderr, no
/// panic. Returns that line.
fn failed(out: &Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{what}: exit code; stderr: {err}"
    );
    assert!(
        out.stdout.is_empty(),
        "{what}: stdout {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(err.lines().count(), 1, "{what}: one line: {err}");
    assert!(err.starts_with("esosmc: error: "), "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    err
}

/// The time `t = …` of a divergence message.
fn time_of(msg: &str) -> f64 {
    msg.split("t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no time in {msg}"))
}

/// Case 1 with the actuator reversed and doubled (b = -2) under laws that
/// assume b0 = +2, with no `divergence_bound`: the plant runs away (|x| ≈ 1e4
/// rad at 3 s, 6e5 at 10 s) and the run must stop early, naming it.
fn reversed(dir: &Path) -> PathBuf {
    let text = edited(
        "case1",
        &[
            ("input_gain = 1.0", "input_gain = -2.0"),
            ("b0 = 1.0", "b0 = 2.0"),
        ],
    );
    let path = dir.join("reversed.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_reversed_actuator_is_caught_early_by_the_scale_of_the_scenario() {
    let dir = scratch("reversed");
    let file = reversed(&dir);
    let file = file.to_str().unwrap();
    for extra in [&[][..], &["--tracking-only"], &["--json"]] {
        let mut args = vec!["run", file];
        args.extend_from_slice(extra);
        let err = failed(&esosmc(&args), &format!("run {extra:?}"));
        for needle in [
            "simulation diverged at t = ",
            "controller 'ESO-based SMC'",
            "channel x",
            "|position| = ",
            "exceeds the bound 2e1",
            "scale",
        ] {
            assert!(
                err.contains(needle),
                "{extra:?}: missing {needle:?} in {err}"
            );
        }
        let t = time_of(&err);
        assert!(
            t > 0.0 && t < 2.0,
            "{extra:?}: caught at t = {t} s of 10: {err}"
        );
    }
}

#[test]
fn a_reversed_actuator_is_caught_by_every_integrator() {
    let dir = scratch("reversed-integrators");
    let text = std::fs::read_to_string(reversed(&dir)).unwrap();
    for method in ["rk4", "dopri5", "dop853", "rodas4", "auto"] {
        let file = dir.join(format!("{method}.toml"));
        let with = text.replace(
            "mode = \"continuous\"",
            &format!("mode = \"continuous\"\nintegrator = \"{method}\""),
        );
        std::fs::write(&file, with).unwrap();
        let err = failed(&esosmc(&["run", file.to_str().unwrap()]), method);
        assert!(err.contains("exceeds the bound"), "{method}: {err}");
        assert!(time_of(&err) < 2.0, "{method}: {err}");
    }
}

#[test]
fn a_reversed_actuator_is_a_diverged_row_of_a_sweep() {
    let file = root().join("scenarios/paper/case1.toml");
    for full in [false, true] {
        let mut args = vec![
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "plant.input_gain=2,-2",
            "--set",
            "controller[*].channel[0].b0=2",
        ];
        if full {
            args.push("--full");
        }
        let out = esosmc(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{err}");
        let mut csv = csv::Reader::from_reader(out.stdout.as_slice());
        let header = csv.headers().unwrap().clone();
        let status = header.iter().position(|h| h == "status").unwrap();
        let detail = header.iter().position(|h| h == "detail").unwrap();
        let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 4);
        for r in &rows[..2] {
            assert_eq!(&r[status], "ok", "{r:?}");
        }
        for r in &rows[2..] {
            assert_eq!(&r[status], "diverged", "{r:?}");
            assert!(
                r[detail].starts_with("simulation diverged at t = "),
                "{r:?}"
            );
            assert!(r[detail].contains("|position|"), "{r:?}");
            assert!(time_of(&r[detail]) < 2.0, "{r:?}");
            // No metric of a diverged run is printed.
            assert!((status + 1..detail).all(|i| r[i].is_empty()), "{r:?}");
        }
    }
}

/// Case 1 with a fifth of its input gain: unstable, but slowly; the error
/// grows to tens of radians within 6 s without ever nearing a thousand times
/// the scenario's scale. Twenty times it is not a tracking result.
#[test]
fn a_slowly_unstable_loop_is_caught_well_before_the_end() {
    let dir = scratch("slow");
    let file = dir.join("slow.toml");
    let text = edited(
        "case1",
        &[
            ("input_gain = 1.0", "input_gain = 0.2"),
            ("duration_s = 10.0", "duration_s = 6.0"),
        ],
    );
    std::fs::write(&file, text).unwrap();
    let file = file.to_str().unwrap();
    let err = failed(&esosmc(&["run", file]), "run");
    for needle in [
        "simulation diverged at t = ",
        "|position| = ",
        "exceeds the bound 2e1",
    ] {
        assert!(err.contains(needle), "missing {needle:?} in {err}");
    }
    let out = esosmc(&["sweep", file, "--set", "plant.input_gain=0.2,1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8_lossy(&out.stdout).into_owned();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(rows[..2].iter().all(|r| r.contains(",diverged,")), "{csv}");
    assert!(rows[2..].iter().all(|r| r.contains(",ok,")), "{csv}");
}

/// Case 2 with a disturbance of amplitude 1e300 and the bound set out of the
/// way: the states stay finite, the metrics overflow.
#[test]
fn an_overflowing_metric_is_a_failure_not_a_result() {
    let dir = scratch("overflow");
    let file = dir.join("overflow.toml");
    std::fs::write(
        &file,
        edited(
            "case2",
            &[
                ("amplitude = 10.0", "amplitude = 1e300"),
                (
                    "mode = \"continuous\"",
                    "mode = \"continuous\"\ndivergence_bound = 1e308",
                ),
            ],
        ),
    )
    .unwrap();
    let file = file.to_str().unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    for extra in [
        &[][..],
        &["--json"],
        &["--tracking-only"],
        &["--metrics-only"],
        // The time series streamed to disk: the same verdict, no output.
        &["--out", out],
    ] {
        let mut args = vec!["run", file];
        args.extend_from_slice(extra);
        let err = failed(&esosmc(&args), &format!("{extra:?}"));
        for needle in [
            "controller 'ESO-based SMC'",
            "channel x",
            "is not finite",
            "rms_error_deg = inf",
        ] {
            assert!(
                err.contains(needle),
                "{extra:?}: missing {needle:?} in {err}"
            );
        }
    }
    assert!(!dir.join("out").exists(), "a failed run wrote its output");
    // Without the override, the scale of the scenario stops it at the start.
    let plain = dir.join("plain.toml");
    std::fs::write(
        &plain,
        edited("case2", &[("amplitude = 10.0", "amplitude = 1e300")]),
    )
    .unwrap();
    let err = failed(&esosmc(&["run", plain.to_str().unwrap()]), "plain");
    assert!(err.contains("simulation diverged at t = "), "{err}");
}

#[test]
fn a_non_finite_analysis_is_a_failure_naming_the_value() {
    let file = root().join("scenarios/paper/case1.toml");
    for extra in [&[][..], &["--json"]] {
        let mut args = vec!["bode", file.to_str().unwrap(), "--omega", "1e308"];
        args.extend_from_slice(extra);
        let err = failed(&esosmc(&args), &format!("{extra:?}"));
        assert!(err.contains("is not finite"), "{err}");
        assert!(err.contains("omega"), "{err}");
        assert!(err.contains("ESO-based SMC"), "{err}");
    }
    // The default grid and ordinary frequencies still analyse.
    for omega in [None, Some("0.5,1e3,1e5")] {
        let mut args = vec!["bode", file.to_str().unwrap()];
        if let Some(w) = omega {
            args.extend(["--omega", w]);
        }
        let out = esosmc(&args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{omega:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// A switching gain of 1e77: RK4 and RODAS4 stop at once; the explicit
/// adaptive methods once took ever smaller steps without end.
#[test]
fn every_integrator_stops_on_a_gain_it_cannot_integrate() {
    let dir = scratch("huge-gain");
    for method in ["rk4", "dopri5", "dop853", "rodas4", "auto"] {
        let file = dir.join(format!("{method}.toml"));
        std::fs::write(
            &file,
            edited(
                "case1",
                &[
                    ("k = 50.0", "k = 1e77"),
                    (
                        "mode = \"continuous\"",
                        &format!("mode = \"continuous\"\nintegrator = \"{method}\""),
                    ),
                ],
            ),
        )
        .unwrap();
        let out = esosmc_within(
            &["run", file.to_str().unwrap()],
            &[],
            Duration::from_secs(60),
        );
        let err = failed(&out, method);
        assert!(
            err.contains("controller 'ESO-based SMC'"),
            "{method}: {err}"
        );
        if method.starts_with("dop") {
            assert!(
                err.contains(&format!("{method} step size")) && err.contains("minimum"),
                "{method}: {err}"
            );
        }
    }
}

/// The adaptive integrators' budget of steps: a loop that needs far more
/// steps than the scenario's own RK4 grid stops, naming the budget.
#[test]
fn an_adaptive_run_that_exceeds_its_step_budget_stops_naming_it() {
    let dir = scratch("budget");
    // K/εc = 1e9/s: DOPRI5 is held to steps of about 3e-9 s by stability,
    // 30 000 times fewer than the 1e-4 s the file asks for.
    let file = dir.join("stiff.toml");
    std::fs::write(
        &file,
        edited(
            "case1",
            &[
                ("k = 50.0", "k = 1e9"),
                ("step_s = 1e-5", "step_s = 1e-4"),
                ("duration_s = 10.0", "duration_s = 1.0"),
                (
                    "mode = \"continuous\"",
                    "mode = \"continuous\"\nintegrator = \"dopri5\"",
                ),
            ],
        ),
    )
    .unwrap();
    let out = esosmc_within(
        &["run", file.to_str().unwrap()],
        &[],
        Duration::from_secs(120),
    );
    let err = failed(&out, "stiff");
    assert!(err.contains("dopri5"), "{err}");
    assert!(err.contains("steps"), "{err}");
    assert!(err.contains("rodas4"), "hint: {err}");
}

/// Gains of extreme magnitude make a loop whose poles the Schur iteration
/// cannot find: bode fails in a moment naming what is not finite, instead of
/// iterating for ever.
#[test]
fn an_analysis_of_extreme_gains_ends_with_a_failure() {
    let dir = scratch("extreme-gains");
    for (i, edit) in [
        ("k = 50.0", "k = 1e150"),
        ("input_gain = 1.0", "input_gain = 1e308"),
    ]
    .into_iter()
    .enumerate()
    {
        let file = dir.join(format!("extreme-{i}.toml"));
        std::fs::write(&file, edited("case1", &[edit])).unwrap();
        let out = esosmc_within(
            &["bode", file.to_str().unwrap()],
            &[],
            Duration::from_secs(60),
        );
        let err = failed(&out, edit.1);
        assert!(err.contains("is not finite"), "{edit:?}: {err}");
    }
}
