//! The robot scenarios and what they rest on: the Panda's arm-only URDF is the
//! full Panda with its fingers held at 0; `observer_start = "measured"` is
//! what lets the UR5 start away from zero; and `bode`, `study` and `sweep`
//! work on a URDF plant, giving on the paper's arm written as a URDF
//! (`robots/two_link_arm.urdf`) the built-in arm's results.

mod common;

use common::json_close;
use esosmc::model::rigid_body::RigidBodyModel;
use esosmc::scenario::{ObserverStart, Scenario};
use esosmc::sim::simulate::{run_all, Keep};
use esosmc::studies::bode::analyse;
use esosmc::studies::study::study;
use std::path::Path;
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(rel)).expect("a shipped file")
}

#[test]
fn the_panda_arm_is_the_full_panda_with_its_fingers_at_zero() {
    let full = RigidBodyModel::from_urdf_file(&Path::new(ROOT).join("robots/panda.urdf")).unwrap();
    let arm =
        RigidBodyModel::from_urdf_file(&Path::new(ROOT).join("robots/panda_arm.urdf")).unwrap();
    assert_eq!((full.dof(), arm.dof()), (9, 7));
    assert_eq!(arm.joint_names(), full.joint_names()[..7].to_vec());
    for q in [
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        [0.4, 0.3, -1.2, -1.0, 2.1, 0.5, -2.0],
    ] {
        let mut qf = q.to_vec();
        qf.extend([0.0, 0.0]);
        let f = full.terms(&qf, &[0.0; 9], &[0.0; 9]).unwrap();
        let a = arm.terms(&q, &[0.0; 7], &[0.0; 7]).unwrap();
        for i in 0..7 {
            let tol = 1e-12 * f.gravity[i].abs().max(1.0);
            assert!((a.gravity[i] - f.gravity[i]).abs() <= tol, "g[{i}]");
            for j in 0..7 {
                let (x, y) = (a.mass_matrix[i][j], f.mass_matrix[i][j]);
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                    "M[{i}][{j}]: {x} vs {y}"
                );
            }
        }
    }
}

/// `scenarios/robots/ur5.toml` with every controller's `observer_start` set to
/// `start`.
fn ur5_with_start(start: &str) -> Scenario {
    let text = read("scenarios/robots/ur5.toml");
    assert_eq!(text.matches("\nobserver_start = \"measured\"").count(), 4);
    let text = text.replace(
        "\nobserver_start = \"measured\"",
        &format!("\nobserver_start = \"{start}\""),
    );
    let path = Path::new(ROOT).join("scenarios/robots/ur5.toml");
    Scenario::from_toml(&text, &path.display().to_string()).expect("valid")
}

#[test]
fn the_ur5_away_from_zero_needs_the_measured_start() {
    let measured = ur5_with_start("measured");
    assert!(
        measured.initial_position[1] < -1.5,
        "the pose is away from zero"
    );
    assert!(measured
        .controllers
        .iter()
        .all(|c| c.observer_start == ObserverStart::Measured));
    let results = run_all(&measured, Keep::MetricsOnly).expect("every law completes");
    for r in &results[..2] {
        for m in &r.metrics {
            assert!(
                m.max_abs_error_deg < 1.0,
                "{}: {}",
                r.name,
                m.max_abs_error_deg
            );
        }
    }
    // The same laws started at zero: the first sample sees a jump of π/2 that
    // the arm never made, and the ESO-based SMC diverges.
    let zero = ur5_with_start("zero");
    let err = esosmc::sim::simulate::run_controller(&zero, 0, Keep::MetricsOnly)
        .expect_err("the zero start diverges");
    assert!(err.to_string().contains("diverged"), "{err}");
}

#[test]
fn a_bad_observer_start_is_refused_with_its_line() {
    let text = read("scenarios/robots/ur5.toml");
    let bad = text.replacen(
        "\nobserver_start = \"measured\"",
        "\nobserver_start = \"first\"",
        1,
    );
    let line = 1 + bad[..bad.find("\"first\"").unwrap()].matches('\n').count();
    let path = Path::new(ROOT).join("scenarios/robots/ur5.toml");
    let err = Scenario::from_toml(&bad, &path.display().to_string())
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains(&format!("ur5.toml:{line}:"))
            && err.contains("controller[0].observer_start")
            && err.contains("expected one of: zero, measured"),
        "{err}"
    );
}

/// The plant table of `text` (from `[plant]` to the next table) replaced by
/// the two-link arm's URDF at `file`.
fn with_urdf_arm(text: &str, file: &str) -> String {
    let start = text.find("[plant]").unwrap();
    let end = start + 1 + text[start + 1..].find("\n[").unwrap();
    format!(
        "{}[plant]\nkind = \"urdf\"\nfile = \"{file}\"\n{}",
        &text[..start],
        &text[end..]
    )
}

/// The scenario at `rel` (a two-link arm), and the same with its `[plant]`
/// the arm's URDF.
fn built_in_and_urdf(rel: &str) -> (Scenario, Scenario) {
    let path = Path::new(ROOT).join(rel);
    let built_in = Scenario::from_file(&path).unwrap();
    let urdf = with_urdf_arm(&read(rel), "../../robots/two_link_arm.urdf");
    let label = path.with_file_name("arm_urdf.toml").display().to_string();
    (built_in, Scenario::from_toml(&urdf, &label).unwrap())
}

#[test]
fn bode_on_the_urdf_arm_gives_the_built_in_arms_loops() {
    let (arm, urdf) = built_in_and_urdf("scenarios/paper/manipulator.toml");
    let omega = [0.5, 2.0, 10.0, 50.0];
    let a = serde_json::to_value(analyse(&arm, &omega, None).unwrap()).unwrap();
    let b = serde_json::to_value(analyse(&urdf, &omega, None).unwrap()).unwrap();
    // The URDF's dg/dq is by central differences (about 1e-10 relative).
    let n = json_close(&a, &b, 1e-6, &["plant", "notes", "label"], "");
    assert!(n > 100, "only {n} numbers compared");
    // The loop does depend on the plant: a stated operating point moves it.
    let at = analyse(&urdf, &omega, Some(&[0.8, -0.4])).unwrap();
    assert_ne!(serde_json::to_value(at).unwrap(), b);
}

#[test]
fn study_on_the_urdf_arm_gives_the_built_in_arms_study() {
    // The hardware arm: the paper's manipulator diverges at Ts = 8 ms.
    let (arm, urdf) = built_in_and_urdf("scenarios/hardware/arm.toml");
    let a = study(&arm).unwrap();
    let b = study(&urdf).unwrap();
    // The convergence series: deviations of runs that agree to about 1e-10.
    let (ca, cb) = (
        serde_json::to_value(&a.convergence).unwrap(),
        serde_json::to_value(&b.convergence).unwrap(),
    );
    let n = json_close(&ca, &cb, 1e-6, &[], "");
    assert!(n > 40, "only {n} numbers compared");
    // The largest working periods are pass/fail verdicts refined by
    // bisection: both plants find one for the same laws, within a factor
    // 1.25 (a verdict near its threshold may flip on a difference of 1e-12).
    assert_eq!(a.stability.len(), b.stability.len());
    let mut found = 0;
    for (x, y) in a.stability.iter().zip(&b.stability) {
        let law = (&x.controller, x.discretisation);
        assert_eq!(law, (&y.controller, y.discretisation));
        match (x.largest_stable_ts, y.largest_stable_ts) {
            (Some(p), Some(q)) => {
                assert!(p / q < 1.25 && q / p < 1.25, "{law:?}: {p} vs {q}");
                found += 1;
            }
            (None, None) => {}
            (p, q) => panic!("{law:?}: built-in {p:?}, URDF {q:?}"),
        }
    }
    assert!(found >= 4, "{found} laws with a working period");
}

/// `esosmc sweep FILE --set SET`, its CSV.
fn sweep(file: &Path, set: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .current_dir(ROOT)
        .args(["sweep", &file.display().to_string(), "--set", set])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn sweep_on_the_urdf_arm_gives_the_built_in_arms_rows() {
    let file = Path::new(ROOT).join("robots/two_link_arm.urdf");
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_manipulator_urdf.toml");
    let text = with_urdf_arm(
        &read("scenarios/paper/manipulator.toml"),
        &file.display().to_string(),
    );
    std::fs::write(&scratch, text).unwrap();
    let set = "controller[*].channel[0].k=20,60";
    let a = sweep(
        &Path::new(ROOT).join("scenarios/paper/manipulator.toml"),
        set,
    );
    let b = sweep(&scratch, set);
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    assert_eq!(la.len(), lb.len());
    assert!(la.len() > 4, "{a}");
    let mut numbers = 0;
    for (x, y) in la.iter().zip(&lb) {
        for (u, v) in x.split(',').zip(y.split(',')) {
            match (u.parse::<f64>(), v.parse::<f64>()) {
                (Ok(u), Ok(v)) => {
                    assert!((u - v).abs() <= 1e-9 * u.abs().max(1.0), "{x}\n{y}");
                    numbers += 1;
                }
                _ => assert_eq!(u, v, "{x}\n{y}"),
            }
        }
    }
    assert!(numbers > 20, "{numbers}");
    // The swept key acts: the two values of k give different rows.
    assert_ne!(
        la[1].split_once(',').map(|p| p.1),
        la[la.len() / 2 + 1].split_once(',').map(|p| p.1)
    );
}
