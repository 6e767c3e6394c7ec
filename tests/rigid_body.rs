//! The rigid-body algorithms (RNEA, CRBA, ABA) against Pinocchio on the URDF
//! files of `robots/`: the mass matrix, the bias `C(q, q̇) q̇ + g(q)`, the
//! gravity torques, their Jacobian `∂g/∂q` and the forward dynamics at 40
//! random states per robot (tests/fixtures/robots_pinocchio.json, made by
//! fixtures/gen_robots_pinocchio.py), each to 1e-10 relative to the largest
//! entry of the quantity. `∂g/∂q` also against central differences of the
//! RNEA's `g(q)` and against the two-link arm's closed form.

use esosmc::model::rigid_body::RigidBodyModel;
use serde_json::Value;
use std::path::Path;

const TOLERANCE: f64 = 1e-10;

fn fixture() -> Value {
    let text = std::fs::read_to_string("tests/fixtures/robots_pinocchio.json").unwrap();
    serde_json::from_str(&text).unwrap()
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        other => vec![other.as_f64().unwrap()],
    }
}

/// `Err` naming the first entry of `ours` that differs from `truth` by more
/// than [`TOLERANCE`] times the largest entry of `truth`.
fn agree(what: &str, ours: &[f64], truth: &[f64]) -> Result<(), String> {
    assert_eq!(ours.len(), truth.len(), "{what}: lengths");
    let scale = truth.iter().fold(1e-300_f64, |m, v| m.max(v.abs()));
    for (k, (a, b)) in ours.iter().zip(truth).enumerate() {
        let off = (a - b).abs();
        if off.is_nan() || off > TOLERANCE * scale {
            return Err(format!(
                "{what}[{k}]: {a} vs Pinocchio's {b} (scale {scale})"
            ));
        }
    }
    Ok(())
}

fn check_robot(name: &str, robot: &Value) -> Result<usize, String> {
    let model = RigidBodyModel::from_urdf_file(Path::new(robot["file"].as_str().unwrap()))
        .map_err(|e| e.to_string())?;
    let joints: Vec<String> = robot["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap().to_string())
        .collect();
    assert_eq!(model.joint_names(), joints, "{name}: joints in tree order");
    agree(
        &format!("{name} gravity"),
        model.gravity.as_slice(),
        &numbers(&robot["gravity"]),
    )?;
    let n = model.dof();
    let mut ws = model.workspace();
    let (mut m, mut bias, mut g, mut ddq) =
        (vec![0.0; n * n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut dg = vec![0.0; n * n];
    let states = robot["states"].as_array().unwrap();
    for (k, s) in states.iter().enumerate() {
        let (q, dq, tau) = (numbers(&s["q"]), numbers(&s["dq"]), numbers(&s["tau"]));
        model.crba(&mut ws, &q, &mut m).unwrap();
        model.bias(&mut ws, &q, &dq, &mut bias).unwrap();
        model.gravity_torque(&mut ws, &q, &mut g).unwrap();
        model.aba(&mut ws, &q, &dq, &tau, &mut ddq).unwrap();
        model.gravity_jacobian(&q, &mut dg).unwrap();
        agree(
            &format!("{name} state {k} dg/dq"),
            &dg,
            &numbers(&s["gravity_derivative"]),
        )?;
        agree(
            &format!("{name} state {k} M"),
            &m,
            &numbers(&s["mass_matrix"]),
        )?;
        agree(
            &format!("{name} state {k} bias"),
            &bias,
            &numbers(&s["bias"]),
        )?;
        agree(&format!("{name} state {k} g"), &g, &numbers(&s["gravity"]))?;
        agree(
            &format!("{name} state {k} ddq"),
            &ddq,
            &numbers(&s["acceleration"]),
        )?;
    }
    Ok(states.len())
}

#[test]
fn every_robot_agrees_with_pinocchio() {
    let doc = fixture();
    let robots = doc["robots"].as_object().unwrap();
    let mut failures = Vec::new();
    for (name, robot) in robots {
        match check_robot(name, robot) {
            Ok(count) => assert!(count >= 32, "{name}: {count} states"),
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for expected in [
        "ur5",
        "panda",
        "double_pendulum",
        "double_pendulum_continuous",
    ] {
        assert!(robots.contains_key(expected), "{expected} in the fixture");
    }
}

#[test]
fn the_panda_has_seven_arm_joints_and_two_prismatic_fingers() {
    let model = RigidBodyModel::from_urdf_file(Path::new("robots/panda.urdf")).unwrap();
    assert_eq!(model.dof(), 9);
    let prismatic: Vec<&str> = model
        .joints
        .iter()
        .filter(|j| j.kind == esosmc::model::rigid_body::JointKind::Prismatic)
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(prismatic, ["panda_finger_joint1", "panda_finger_joint2"]);
}

/// A deterministic value in `[-scale, scale)` (a linear congruential sequence).
fn next(seed: &mut u64, scale: f64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * scale
}

#[test]
fn the_two_link_arm_urdf_is_the_built_in_arm() {
    use esosmc::model::plant::TwoLinkArm;
    let model = RigidBodyModel::from_urdf_file(Path::new("robots/two_link_arm.urdf")).unwrap();
    let arm = TwoLinkArm::paper();
    let mut seed = 7;
    for k in 0..64 {
        let q = [next(&mut seed, 3.2), next(&mut seed, 3.2)];
        let dq = [next(&mut seed, 5.0), next(&mut seed, 5.0)];
        let tau = [next(&mut seed, 30.0), next(&mut seed, 30.0)];
        let t = model.terms(&q, &dq, &tau).unwrap();
        let [m11, m12, m22] = arm.mass_matrix(q);
        let (c, g) = (arm.coriolis(q, dq), arm.gravity_torque(q));
        let ours = [t.mass_matrix.concat(), t.bias.clone(), t.gravity.clone()];
        let truth = [
            vec![m11, m12, m12, m22],
            vec![c[0] + g[0], c[1] + g[1]],
            g.to_vec(),
        ];
        for (what, (a, b)) in ["M", "bias", "g"].iter().zip(ours.iter().zip(&truth)) {
            agree(&format!("state {k} {what}"), a, b).unwrap();
        }
        agree(
            &format!("state {k} ddq"),
            &t.acceleration,
            &arm.acceleration(q, dq, tau),
        )
        .unwrap();
    }
}

#[test]
fn damping_and_coulomb_friction_are_a_separate_term() {
    let text = std::fs::read_to_string("robots/double_pendulum.urdf").unwrap();
    let text = text.replace("damping=\"0.05\"", "damping=\"0.05\" friction=\"1.5\"");
    let model = RigidBodyModel::from_urdf_str(&text, "pendulum").unwrap();
    assert!(model.joints.iter().all(|j| j.friction == 1.5));
    let b: Vec<f64> = model.joints.iter().map(|j| j.damping).collect();
    assert!(b.iter().all(|&d| d > 0.0), "the file states damping: {b:?}");
    let mut tau = [0.0; 2];
    model.passive_torque(&[2.0, -3.0], &mut tau).unwrap();
    let f: Vec<f64> = model.joints.iter().map(|j| j.friction).collect();
    assert_eq!(tau, [b[0] * 2.0 + f[0], -b[1] * 3.0 - f[1]]);
    model.passive_torque(&[0.0, 0.0], &mut tau).unwrap();
    assert_eq!(tau, [0.0, 0.0]);
}

#[test]
fn gravity_is_configurable() {
    let mut model = RigidBodyModel::from_urdf_file(Path::new("robots/two_link_arm.urdf")).unwrap();
    let q = [0.3, -0.4];
    let g = model.terms(&q, &[0.0; 2], &[0.0; 2]).unwrap().gravity;
    model.gravity *= 2.0;
    let g2 = model.terms(&q, &[0.0; 2], &[0.0; 2]).unwrap().gravity;
    agree("doubled gravity", &g2, &[2.0 * g[0], 2.0 * g[1]]).unwrap();
    model.gravity *= 0.0;
    let none = model.terms(&q, &[0.0; 2], &[0.0; 2]).unwrap().gravity;
    assert_eq!(none, [0.0, 0.0]);
}

#[test]
fn a_slice_of_the_wrong_length_is_an_error() {
    let model = RigidBodyModel::from_urdf_file(Path::new("robots/ur5.urdf")).unwrap();
    let e = model.terms(&[0.0; 5], &[0.0; 6], &[0.0; 6]).unwrap_err();
    assert_eq!(e.to_string(), "q has 5 entries, the model has 6 joints");
}

/// `∂g/∂q` at `q` by central differences of the RNEA's `g(q)`, by rows, step
/// `h` per joint.
fn gravity_differences(model: &RigidBodyModel, q: &[f64], h: f64) -> Vec<f64> {
    let n = model.dof();
    let mut ws = model.workspace();
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    let mut out = vec![0.0; n * n];
    let mut x = q.to_vec();
    for j in 0..n {
        x[j] = q[j] + h;
        model.gravity_torque(&mut ws, &x, &mut plus).unwrap();
        x[j] = q[j] - h;
        model.gravity_torque(&mut ws, &x, &mut minus).unwrap();
        x[j] = q[j];
        for i in 0..n {
            out[i * n + j] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    out
}

/// The exact `∂g/∂q` against central differences (step 1e-5: truncation and
/// rounding both near 1e-10 of the entries) at 32 random states per robot,
/// to 1e-7 relative to the largest entry; and symmetric, as the Hessian of
/// the potential energy is.
#[test]
fn the_gravity_jacobian_matches_finite_differences() {
    for file in [
        "robots/ur5.urdf",
        "robots/panda.urdf",
        "robots/double_pendulum.urdf",
        "robots/double_pendulum_continuous.urdf",
    ] {
        let model = RigidBodyModel::from_urdf_file(Path::new(file)).unwrap();
        let n = model.dof();
        let mut seed = 14;
        let mut exact = vec![0.0; n * n];
        for k in 0..32 {
            let q: Vec<f64> = (0..n).map(|_| next(&mut seed, 3.0)).collect();
            model.gravity_jacobian(&q, &mut exact).unwrap();
            let fd = gravity_differences(&model, &q, 1e-5);
            let scale = fd.iter().fold(1e-300_f64, |m, v| m.max(v.abs()));
            assert!(scale > 1e-3, "{file} state {k}: no gravity stiffness");
            for (e, (a, b)) in exact.iter().zip(&fd).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-7 * scale,
                    "{file} state {k} entry {e}: {a} vs {b} (scale {scale})"
                );
            }
            for i in 0..n {
                for j in 0..i {
                    let (a, b) = (exact[i * n + j], exact[j * n + i]);
                    assert!((a - b).abs() <= 1e-12 * scale, "{file}: ({i}, {j})");
                }
            }
        }
    }
}

/// The two-link arm as a URDF: `∂g/∂q` equals the built-in arm's closed form
/// `[[−s1 − s12, −s12], [−s12, −s12]]` to 1e-12.
#[test]
fn the_gravity_jacobian_is_the_two_link_arms_closed_form() {
    use esosmc::model::plant::{ArmJacobian, TwoLinkArm};
    let model = RigidBodyModel::from_urdf_file(Path::new("robots/two_link_arm.urdf")).unwrap();
    let arm = TwoLinkArm::paper();
    let mut seed = 21;
    let mut exact = [0.0; 4];
    for k in 0..64 {
        let q = [next(&mut seed, 3.2), next(&mut seed, 3.2)];
        model.gravity_jacobian(&q, &mut exact).unwrap();
        let truth = ArmJacobian::at(&arm, q).gravity_stiffness.concat();
        let scale = truth.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for (a, b) in exact.iter().zip(&truth) {
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "state {k}: {exact:?} vs {truth:?}"
            );
        }
    }
}
