//! Forward dynamics (ABA) per call on the UR5 (6 joints) and the Panda arm
//! (7 joints, its fingers fixed): the targets are 0.8 µs and 1 µs per call.
//! RNEA and CRBA beside them for scale.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use esosmc::model::rigid_body::RigidBodyModel;
use std::path::Path;

/// The UR5 and the Panda with its two prismatic fingers made fixed.
fn robots() -> Vec<(&'static str, RigidBodyModel)> {
    let ur5 = RigidBodyModel::from_urdf_file(Path::new("robots/ur5.urdf")).expect("ur5");
    let panda = std::fs::read_to_string("robots/panda.urdf").expect("panda");
    let arm = panda.replace("type=\"prismatic\"", "type=\"fixed\"");
    let panda = RigidBodyModel::from_urdf_str(&arm, "panda arm").expect("panda arm");
    assert_eq!((ur5.dof(), panda.dof()), (6, 7));
    vec![("ur5_6", ur5), ("panda_7", panda)]
}

fn bench(c: &mut Criterion) {
    for (name, model) in robots() {
        let n = model.dof();
        let mut ws = model.workspace();
        let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
        let dq: Vec<f64> = (0..n).map(|i| 0.5 - 0.2 * i as f64).collect();
        let tau: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut out = vec![0.0; n];
        let mut m = vec![0.0; n * n];
        c.bench_function(&format!("aba_{name}"), |b| {
            b.iter(|| {
                model.aba(
                    &mut ws,
                    black_box(&q),
                    black_box(&dq),
                    black_box(&tau),
                    &mut out,
                )
            })
        });
        c.bench_function(&format!("rnea_{name}"), |b| {
            b.iter(|| {
                model.rnea(
                    &mut ws,
                    black_box(&q),
                    black_box(&dq),
                    black_box(&tau),
                    &mut out,
                )
            })
        });
        c.bench_function(&format!("crba_{name}"), |b| {
            b.iter(|| model.crba(&mut ws, black_box(&q), &mut m))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
