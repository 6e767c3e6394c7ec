//! `esosmc model`: the JSON document of a URDF robot at a fixture state
//! equals Pinocchio's terms (tests/fixtures/robots_pinocchio.json), a
//! continuous joint takes an angle, a scenario gives its channels, and a list
//! of the wrong length is refused (exit 2).

mod common;

use common::{esosmc, refused};
use serde_json::Value;

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => vec![other.as_f64().expect("a number")],
    }
}

fn list(v: &Value) -> String {
    numbers(v)
        .iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn model_json(args: &[&str]) -> Value {
    let mut all = vec!["model"];
    all.extend_from_slice(args);
    all.push("--json");
    let os: Vec<&std::ffi::OsStr> = all.iter().map(|a| a.as_ref()).collect();
    let out = esosmc(&os);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn the_document_of_a_robot_is_pinocchios_terms() {
    let text = std::fs::read_to_string("tests/fixtures/robots_pinocchio.json").unwrap();
    let fixture: Value = serde_json::from_str(&text).unwrap();
    for robot in ["ur5", "panda", "double_pendulum_continuous"] {
        let r = &fixture["robots"][robot];
        let s = &r["states"][3];
        let (q, dq, tau) = (list(&s["q"]), list(&s["dq"]), list(&s["tau"]));
        let file = r["file"].as_str().unwrap();
        let doc = model_json(&[file, "--q", &q, "--dq", &dq, "--tau", &tau]);
        assert_eq!(doc["joints"], r["joints"], "{robot}: joints");
        for key in ["mass_matrix", "bias", "gravity", "acceleration"] {
            let (ours, truth) = (numbers(&doc[key]), numbers(&s[key]));
            let scale = truth.iter().fold(1e-300_f64, |m, v| m.max(v.abs()));
            assert_eq!(ours.len(), truth.len(), "{robot} {key}");
            for (a, b) in ours.iter().zip(&truth) {
                assert!((a - b).abs() <= 1e-10 * scale, "{robot} {key}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn a_scenario_gives_its_channels_and_the_arm_its_rigid_body_terms() {
    let doc = model_json(&["scenarios/paper/manipulator.toml", "--q", "0.1,0.2"]);
    assert_eq!(doc["channels"], serde_json::json!(["q1", "q2"]));
    assert_eq!(numbers(&doc["mass_matrix"]).len(), 4);
    let g = numbers(&doc["gravity"]);
    let acc = numbers(&doc["acceleration"]);
    // At rest without input, the acceleration is −M⁻¹ g: M acc = −g.
    let m = numbers(&doc["mass_matrix"]);
    for i in 0..2 {
        let lhs = m[2 * i] * acc[0] + m[2 * i + 1] * acc[1];
        assert!((lhs + g[i]).abs() < 1e-9 * g[i].abs().max(1.0), "row {i}");
    }
}

#[test]
fn a_list_of_the_wrong_length_is_refused() {
    let out = esosmc(&[
        "model".as_ref(),
        "robots/ur5.urdf".as_ref(),
        "--q".as_ref(),
        "1,2".as_ref(),
    ]);
    let msg = refused(&out, "model --q 1,2");
    assert!(
        msg.starts_with("--q: 2 values given, the model has 6 joints"),
        "{msg}"
    );
}

#[test]
fn a_urdf_scenario_gives_the_rigid_body_terms_of_its_file() {
    let (q, dq) = ("0.1,-0.4,0.7,0.2,-0.3,0.5", "0.3,0.1,-0.2,0.4,0.0,-0.1");
    let scenario = model_json(&["scenarios/robots/ur5.toml", "--q", q, "--dq", dq]);
    let robot = model_json(&["robots/ur5.urdf", "--q", q, "--dq", dq]);
    for key in ["mass_matrix", "bias", "gravity"] {
        let (a, b) = (numbers(&scenario[key]), numbers(&robot[key]));
        assert_eq!(a.len(), b.len(), "{key}");
        assert!(!a.is_empty(), "{key} missing for a urdf scenario");
        assert_eq!(a, b, "{key}: the scenario's plant is the file's robot");
    }
}
