//! `esosmc tune`: a known optimum found, the tuned file reproduces the
//! reported objective, the same seed gives the same bytes on any thread
//! count.

mod common;

use common::scratch;
use std::path::Path;

/// PID on the double integrator x'' = u + d under a unit step of d from
/// rest (no derivative kick: the error and its rate start at zero), kp = 4
/// and kd = 3 fixed, ki tuned for the smallest RMS error. The error's
/// transform is E(s) = −1/(s³ + kd s² + kp s + ki), whose integral of e² is
/// kd / (2 ki (kp kd − ki)) (the table of integrals for a third-order
/// denominator): least where ki (kp kd − ki) is largest, ki* = kp kd / 2 = 6.
const QUADRATIC: &str = r#"
# A known optimum: ki* = 6.
name = "pd-optimum"

[simulation]
duration_s = 40.0
step_s = 1e-3
output_step_s = 1e-3
mode = "continuous"
integrator = "dopri5"
rtol = 1e-10
atol = 1e-12

[plant]
kind = "second-order"
input_gain = 1.0
dynamics = { kind = "none" }

[[reference]]
kind = "constant"
value = 0.0

[[disturbance]]
kind = "constant"
value = 1.0

[[controller]]
name = "PID"
kind = "pid"
[[controller.channel]]
kp = 4.0
ki = 1.0                         # the start, far from the optimum
kd = 3.0
derivative_filter_s = 1e-3
anti_windup_gain = 0.0

[tune]
budget = 120
seed = 3
objective = { rms_error = 1.0 }

[[tune.controller]]
name = "PID"
key = [{ key = "channel[0].ki", low = 0.5, high = 11.0 }]
"#;

fn run(args: &[&str], threads: &str) -> std::process::Output {
    common::esosmc_ok(args, threads)
}

fn tune_json(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("tune.json")).unwrap()).unwrap()
}

#[test]
fn tune_finds_the_known_optimum_and_its_file_reproduces_the_objective() {
    let dir = scratch("optimum");
    let file = dir.join("pd.toml");
    std::fs::write(&file, QUADRATIC).unwrap();
    let f = file.to_str().unwrap();
    let one = dir.join("one");
    let two = dir.join("two");
    run(&["tune", f, "--out", one.to_str().unwrap()], "1");
    run(&["tune", f, "--out", two.to_str().unwrap()], "2");
    let doc = tune_json(&one);
    let c = &doc["controllers"][0];
    let ki = c["best"][0].as_f64().unwrap();
    // Within 1 % of the closed form (the derivative filter at 1 ms and the
    // sampled mean over 40 s move it by less).
    assert!((ki - 6.0).abs() < 0.06, "ki = {ki}");
    let objective = c["objective"].as_f64().unwrap();
    // And its RMS error is the closed form's, sqrt(ISE / T), ISE = 1/24.
    let closed = (1.0f64 / 24.0 / 40.0).sqrt();
    assert!(
        (objective / closed - 1.0).abs() < 5e-3,
        "{objective} vs {closed}"
    );
    assert!(objective < c["start_objective"].as_f64().unwrap());
    // The tuned file runs and gives the reported objective, bit for bit.
    let tuned = one.join("tuned.toml");
    let text = std::fs::read_to_string(&tuned).unwrap();
    assert!(
        text.contains("# A known optimum: ki* = 6."),
        "comments kept"
    );
    assert!(
        text.contains("# the start, far from the optimum"),
        "comments kept"
    );
    let out = run(
        &["run", tuned.to_str().unwrap(), "--json", "--tracking-only"],
        "1",
    );
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rms = m["results"][0]["channels"][0]["rms_error"]
        .as_f64()
        .unwrap();
    assert_eq!(rms, objective);
    // The same seed, the same bytes, on one thread or two.
    for name in [
        "tuned.toml",
        "tune.json",
        "gains.csv",
        "report.md",
        "convergence.svg",
    ] {
        assert_eq!(
            std::fs::read(one.join(name)).unwrap(),
            std::fs::read(two.join(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn the_bandwidth_rule_is_the_start_and_a_robust_tune_runs() {
    let dir = scratch("rule");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/study/case2_tune.toml");
    let out = dir.join("out");
    let text = std::fs::read_to_string(&file).unwrap();
    // A robust form over three drawn plants.
    let robust = text.replace(
        "[tune.constraints]",
        "[tune.robust]\nform = \"worst\"\nsamples = 3\n\n[tune.constraints]",
    ) + &std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/study/case2_uncertain.toml"),
    )
    .unwrap()
    .split_once("[[uncertainty.parameter]]")
    .map(|(_, u)| format!("[[uncertainty.parameter]]{u}"))
    .unwrap();
    let robust_file = dir.join("robust.toml");
    std::fs::write(&robust_file, robust).unwrap();
    run(
        &[
            "tune",
            robust_file.to_str().unwrap(),
            "--budget",
            "16",
            "--rule",
            "bandwidth",
            "--omega-c",
            "4",
            "--ratio",
            "5",
            "--out",
            out.to_str().unwrap(),
        ],
        "2",
    );
    let doc = tune_json(&out);
    let c = &doc["controllers"][0];
    // ESO-based SMC: k (no rule: the file's 50), eps_c (file), c1 = ωc,
    // observer bandwidth = 5 ωc.
    let start: Vec<f64> = c["start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(start, [50.0, 1.0, 4.0, 20.0]);
    let pidsmc = &doc["controllers"][1]["start"];
    assert_eq!(pidsmc[2].as_f64(), Some(8.0));
    assert_eq!(pidsmc[3].as_f64(), Some(16.0));
}

/// The files of a tune, by name.
const TUNE_FILES: [&str; 5] = [
    "tuned.toml",
    "tune.json",
    "gains.csv",
    "report.md",
    "convergence.svg",
];

#[test]
fn restarts_sharded_and_merged_give_the_unsharded_bytes() {
    let dir = scratch("restarts");
    let one = dir.join("one.toml");
    std::fs::write(&one, QUADRATIC.replace("budget = 120", "budget = 24")).unwrap();
    let three = dir.join("three.toml");
    std::fs::write(
        &three,
        QUADRATIC.replace("budget = 120", "budget = 24\nrestarts = 3"),
    )
    .unwrap();
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let single = dir.join("single");
    run(&["tune", &path(&one), "--out", &path(&single)], "2");
    let whole = dir.join("whole");
    run(&["tune", &path(&three), "--out", &path(&whole)], "2");

    // The first restart is the tune with one restart; the best is the least
    // of the three, and each restart searched on its own seed.
    let c1 = &tune_json(&single)["controllers"][0];
    let doc = tune_json(&whole);
    assert_eq!(doc["restarts"], 3);
    let c3 = &doc["controllers"][0];
    let scores: Vec<f64> = c3["restarts"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, r)| {
            assert_eq!(r[0].as_u64(), Some(i as u64));
            r[1].as_f64().unwrap()
        })
        .collect();
    assert_eq!(scores.len(), 3);
    assert_eq!(scores[0], c1["objective"].as_f64().unwrap());
    let least = scores.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(c3["objective"].as_f64().unwrap(), least);
    let winner = c3["restart"].as_u64().unwrap() as usize;
    assert_eq!(scores[winner], least);
    assert!(
        scores[1] != scores[0] && scores[2] != scores[0],
        "the restarts found the same score: {scores:?}"
    );

    // Sharded over K = 1, 2, 3 and 4 (one shard empty) and merged: the same
    // bytes as the unsharded tune.
    for k in [1usize, 2, 3, 4] {
        let parts: Vec<String> = (0..k)
            .map(|i| {
                let part = dir.join(format!("part-{i}-of-{k}"));
                let shard = format!("{i}/{k}");
                run(
                    &[
                        "tune",
                        &path(&three),
                        "--shard",
                        &shard,
                        "--out",
                        &path(&part),
                    ],
                    "1",
                );
                path(&part)
            })
            .collect();
        let merged = dir.join(format!("merged-{k}"));
        let mut args = vec!["merge".to_string()];
        args.extend(parts.iter().cloned());
        args.extend(["--out".to_string(), path(&merged)]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        run(&args, "2");
        for name in TUNE_FILES {
            assert!(
                std::fs::read(whole.join(name)).unwrap()
                    == std::fs::read(merged.join(name)).unwrap(),
                "K = {k}: {name} differs from the unsharded tune's"
            );
        }
        // A part missing, or one given twice, is refused before any file is
        // written.
        if k > 1 {
            let twice = dir.join(format!("twice-{k}"));
            let mut args = vec!["merge".to_string(), parts[0].clone()];
            args.extend(parts[..k - 1].iter().cloned());
            args.extend(["--out".to_string(), path(&twice)]);
            let args: Vec<std::ffi::OsString> = args.iter().map(Into::into).collect();
            let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let msg = common::refused(&common::esosmc(&args), "a part twice");
            assert!(msg.contains("are both shard 0/"), "{msg}");
            assert!(!twice.exists());
            let missing = dir.join(format!("missing-{k}"));
            let mut args = vec!["merge".to_string()];
            args.extend(parts[1..].iter().cloned());
            args.extend(["--out".to_string(), path(&missing)]);
            let args: Vec<std::ffi::OsString> = args.iter().map(Into::into).collect();
            let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let msg = common::refused(&common::esosmc(&args), "a part missing");
            assert!(msg.contains("shard 0/") && msg.contains("missing"), "{msg}");
            assert!(!missing.exists());
        }
    }
}

#[test]
fn a_tracking_only_robust_score_on_the_lanes_is_the_scalar_score_within_1e_12() {
    use esosmc::scenario::Scenario;
    use esosmc::studies::evaluate::evaluate;
    use esosmc::studies::montecarlo::{apply, draws};
    use esosmc::studies::tables::StudyTables;
    use esosmc::studies::tune::{score_of_evaluation, Tuning};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let uncertain =
        std::fs::read_to_string(root.join("scenarios/study/case2_uncertain.toml")).unwrap();
    let table = "\n[tune]\nbudget = 8\nseed = 3\nobjective = { mean_abs_error_deg = 1.0, rms_error = 0.5 }\n\
                 [tune.robust]\nform = \"worst\"\nsamples = 9\n\
                 [tune.constraints]\nstable_linearisation = true\n\
                 [[tune.controller]]\nname = \"ESO-based SMC\"\n\
                 key = [{ key = \"channel[0].k\", low = 5.0, high = 200.0 }]\n";
    for integrator in ["rk4", "dopri5"] {
        assert!(uncertain.contains("integrator = \"dopri5\""));
        let text = uncertain.replace(
            "integrator = \"dopri5\"",
            &format!("integrator = \"{integrator}\""),
        ) + table;
        let t = Tuning::from_text(text.clone(), "robust.toml".into(), None, None).unwrap();
        assert!(t.tune.tracking_only());
        let c = &t.tune.controllers[0];
        let base = Scenario::from_toml(&text, "robust.toml").unwrap();
        let u = StudyTables::from_toml(&text, "robust.toml", &base)
            .unwrap()
            .uncertainty
            .unwrap();
        for k in [8.0, 30.0, 120.0] {
            let doc = t.with_values(c, &[k]).unwrap();
            // The worst of the scalar runs' scores, one by one.
            let scalar = (0..9)
                .map(|j| {
                    let s = apply(&doc, &u, &draws(&u, 3, j), "robust.toml").unwrap();
                    let e = evaluate(&s, c.index, false, &t.tune.constraints);
                    score_of_evaluation(&t.tune, &e)
                })
                .fold(f64::NEG_INFINITY, f64::max);
            let lanes = t.score(c, &[k]);
            assert!(
                scalar.is_finite() && scalar > 0.0 && scalar < 1e9,
                "{scalar}"
            );
            assert!(
                (lanes - scalar).abs() <= 1e-12 * scalar,
                "{integrator}, k = {k}: lanes {lanes}, scalar {scalar}"
            );
        }
    }
}
