//! The `urdf` plant kind: the paper's two-link arm written as a URDF
//! (`robots/two_link_arm.urdf`) gives the built-in `two-link-arm` plant's
//! accelerations, linearisation and run metrics.

mod common;

use common::json_close;
use esosmc::model::plant::Plant;
use esosmc::scenario::Scenario;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// `scenarios/paper/manipulator.toml` with its `[plant]` table replaced by
/// the two-link arm's URDF (`file` relative to that scenario's folder).
fn manipulator_as_urdf() -> String {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/paper/manipulator.toml"))
        .expect("the manipulator scenario");
    let start = text.find("[plant]").expect("a [plant] table");
    let end = start
        + text[start..]
            .find("\n[initial]")
            .expect("an [initial] table");
    format!(
        "{}[plant]\nkind = \"urdf\"\nfile = \"../../robots/two_link_arm.urdf\"\n{}",
        &text[..start],
        &text[end..]
    )
}

/// Both plants: the built-in arm and the URDF arm.
fn plants() -> (Plant, Plant) {
    let dir = Path::new(ROOT).join("scenarios/paper");
    let built_in = Scenario::from_file(&dir.join("manipulator.toml")).expect("valid");
    let label = dir.join("manipulator_urdf.toml").display().to_string();
    let urdf = Scenario::from_toml(&manipulator_as_urdf(), &label).expect("valid");
    (built_in.plant, urdf.plant)
}

#[test]
fn the_urdf_arm_has_the_built_in_accelerations() {
    let (arm, urdf) = plants();
    assert_eq!(urdf.kind(), "urdf");
    assert_eq!(urdf.channels(), 2);
    for (k, x) in [
        [0.0, 0.0, 0.0, 0.0],
        [0.4, -1.1, 2.0, -3.0],
        [-2.5, 0.7, -0.3, 5.0],
    ]
    .iter()
    .enumerate()
    {
        let u = [1.5 + k as f64, -0.5];
        let d = [0.2, -0.1 * k as f64];
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        arm.derivative(0.0, x, &u, &d, &mut a);
        urdf.derivative(0.0, x, &u, &d, &mut b);
        for i in 0..2 {
            assert!(
                (a[i] - b[i]).abs() <= 1e-12 * a[i].abs().max(1.0),
                "{a:?} vs {b:?}"
            );
        }
    }
}

/// The URDF plant's `∂q̈/∂q` (the exact `∂g/∂q` of
/// `RigidBodyModel::gravity_jacobian`) against the built-in arm's analytic
/// Jacobian.
#[test]
fn the_urdf_arm_has_the_built_in_linearisation() {
    let (arm, urdf) = plants();
    for q in [[0.0, 0.0], [0.3, -0.8], [1.2, 2.0]] {
        let rest_arm = arm.rest(&q).expect("a rest point");
        let rest_urdf = urdf.rest(&q).expect("a rest point");
        for i in 0..2 {
            assert!((rest_arm.input[i] - rest_urdf.input[i]).abs() < 1e-12);
        }
        let (a, b) = (
            arm.linearisation(&q, &rest_arm),
            urdf.linearisation(&q, &rest_urdf),
        );
        let scale = a.a.amax().max(1.0);
        assert!((&a.a - &b.a).amax() <= 1e-12 * scale, "{} vs {}", a.a, b.a);
        assert!(
            (&a.b_u - &b.b_u).amax() <= 1e-12 * a.b_u.amax(),
            "{} vs {}",
            a.b_u,
            b.b_u
        );
        assert!((&a.b_d - &b.b_d).amax() <= 1e-12 * a.b_d.amax());
    }
}

/// The JSON metrics of `esosmc run FILE --json`.
fn metrics_json(path: &Path) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .current_dir(ROOT)
        .arg("run")
        .arg(path)
        .arg("--json")
        .output()
        .expect("esosmc runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn the_urdf_arm_gives_the_built_in_metrics() {
    let dir = Path::new(ROOT).join("scenarios/paper");
    let built_in = metrics_json(&dir.join("manipulator.toml"));
    let swapped = Path::new(env!("CARGO_TARGET_TMPDIR")).join("manipulator_urdf.toml");
    let text = manipulator_as_urdf().replace(
        "../../robots/two_link_arm.urdf",
        &Path::new(ROOT)
            .join("robots/two_link_arm.urdf")
            .display()
            .to_string(),
    );
    std::fs::write(&swapped, text).expect("a scratch scenario");
    let urdf = metrics_json(&swapped);
    let count = json_close(
        &built_in,
        &urdf,
        1e-9,
        &["scenario", "plant", "dynamics"],
        "",
    );
    assert!(count > 20, "only {count} numbers compared");
}

/// The shipped UR5 scenario runs under its hardware effects, from a pose away
/// from zero, and its ESO-based laws track every joint's move to within 1
/// degree (the four laws' numbers are pinned in tests/golden/).
#[test]
fn the_ur5_scenario_tracks_its_moves() {
    let doc = metrics_json(&Path::new(ROOT).join("scenarios/robots/ur5.toml"));
    let results = doc["results"].as_array().expect("results");
    assert_eq!(results.len(), 4);
    for r in &results[..2] {
        let channels = r["channels"].as_array().expect("channels");
        assert_eq!(channels.len(), 6);
        for c in channels {
            let v = c["max_abs_error"].as_f64().expect("a number");
            assert!(
                v < 1.0_f64.to_radians(),
                "{}: max |e| = {v}",
                r["controller"]
            );
        }
    }
}
