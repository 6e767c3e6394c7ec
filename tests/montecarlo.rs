//! `esosmc montecarlo` and `esosmc merge`: percentiles against a
//! hand-computed small case, shards merged into the bytes of the unsharded
//! run for K = 1, 2, 3, 7 (and on any thread count), and the Slurm and
//! Kubernetes templates' own shard and merge commands run locally.

mod common;

use common::{esosmc_within, root, scratch, BIN};
use std::path::{Path, PathBuf};
use std::time::Duration;

const SAMPLES: &str = "9";

fn scenario() -> PathBuf {
    root().join("scenarios/study/case2_uncertain.toml")
}

fn run(args: &[&str], threads: &str) {
    common::esosmc_ok(args, threads);
}

/// Every file of an output folder but its manifest (which holds times and
/// inodes), by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap() != ".esosmc-manifest")
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn whole(dir: &Path) -> PathBuf {
    let out = dir.join("whole");
    let f = scenario();
    run(
        &[
            "montecarlo",
            f.to_str().unwrap(),
            "--samples",
            SAMPLES,
            "--seed",
            "7",
            "--out",
            out.to_str().unwrap(),
        ],
        "2",
    );
    out
}

#[test]
fn shards_merge_into_the_bytes_of_the_unsharded_run() {
    let dir = scratch("shards");
    let whole = whole(&dir);
    let f = scenario();
    for k in [1, 2, 3, 7] {
        let mut parts = Vec::new();
        for i in 0..k {
            let part = dir.join(format!("k{k}-part{i}"));
            // Thread counts differ between the parts and the whole.
            run(
                &[
                    "montecarlo",
                    f.to_str().unwrap(),
                    "--samples",
                    SAMPLES,
                    "--seed",
                    "7",
                    "--shard",
                    &format!("{i}/{k}"),
                    "--out",
                    part.to_str().unwrap(),
                ],
                if i % 2 == 0 { "1" } else { "3" },
            );
            parts.push(part.to_str().unwrap().to_string());
        }
        // Given in any order.
        parts.reverse();
        let merged = dir.join(format!("k{k}-merged"));
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(String::as_str));
        args.extend(["--out", merged.to_str().unwrap()]);
        run(&args, "1");
        assert_eq!(files(&merged), files(&whole), "K = {k}");
    }
    // A missing shard is refused.
    let out = esosmc_within(
        &[
            "merge",
            &format!("{}", dir.join("k3-part0").display()),
            "--out",
            dir.join("bad").to_str().unwrap(),
        ],
        &[],
        Duration::from_secs(60),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard 1/3 is missing"));
}

#[test]
fn percentiles_match_a_hand_computed_small_case() {
    let dir = scratch("percentiles");
    let whole = whole(&dir);
    let samples = std::fs::read_to_string(whole.join("samples.csv")).unwrap();
    let mut r = csv::Reader::from_reader(samples.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 9 * 2);
    // The draws: the input gain's scale on [0.7, 1.3], the same for both
    // controllers of a sample.
    for pair in rows.chunks(2) {
        let g: f64 = pair[0][col("plant.input_gain")].parse().unwrap();
        assert!((0.7..=1.3).contains(&g), "{g}");
        assert_eq!(
            &pair[0][col("plant.input_gain")],
            &pair[1][col("plant.input_gain")]
        );
        let w: f64 = pair[0][col("disturbance[0].omega_rad_s")].parse().unwrap();
        assert!((0.5..=1.5).contains(&w), "{w}");
    }
    // By hand: nine values x0 ≤ … ≤ x8, h = 8p/100: p5 = x0 + 0.4 (x1 − x0),
    // p50 = x4, p95 = x7 + 0.6 (x8 − x7), p99 = x7 + 0.92 (x8 − x7).
    let summary = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    let mut s = csv::Reader::from_reader(summary.as_bytes());
    let mut checked = 0;
    for rec in s.records() {
        let rec = rec.unwrap();
        let (controller, metric) = (&rec[0], &rec[2]);
        let mut x: Vec<f64> = rows
            .iter()
            .filter(|r| &r[col("controller")] == controller)
            .map(|r| r[col(metric)].parse::<f64>().unwrap())
            .collect();
        x.sort_by(f64::total_cmp);
        let want = [
            x[0] + 0.4 * (x[1] - x[0]),
            x[4],
            x[7] + 0.6 * (x[8] - x[7]),
            x[7] + 0.92 * (x[8] - x[7]),
        ];
        for (k, w) in want.iter().enumerate() {
            let got: f64 = rec[4 + k].parse().unwrap();
            approx::assert_relative_eq!(got, *w, max_relative = 1e-12, epsilon = 1e-300);
        }
        assert_eq!(&rec[3], "9");
        assert_eq!(&rec[8], "0");
        checked += 1;
    }
    assert!(checked >= 2 * 6, "{checked}");
}

/// The lines between `# >>> esosmc NAME` and `# <<< esosmc NAME` in a
/// template, as a shell script (the YAML block's indentation removed).
fn block(template: &Path, name: &str) -> String {
    let text = std::fs::read_to_string(template).unwrap();
    let start = format!("# >>> esosmc {name}");
    let end = format!("# <<< esosmc {name}");
    let lines: Vec<&str> = text
        .lines()
        .skip_while(|l| l.trim() != start)
        .skip(1)
        .take_while(|l| l.trim() != end)
        .collect();
    assert!(!lines.is_empty(), "{}: no {name} block", template.display());
    let indent = lines
        .iter()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .min()
        .unwrap_or(0);
    lines
        .iter()
        .map(|l| l.get(indent..).unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn sh(script: &str, env: &[(&str, String)]) {
    let mut cmd = std::process::Command::new("sh");
    cmd.arg("-ec")
        .arg(script)
        .env("ESOSMC", BIN)
        .current_dir(root());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{script}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_slurm_and_kubernetes_templates_shard_and_merge() {
    let dir = scratch("templates");
    let whole = whole(&dir);
    let common = |out: &Path| {
        vec![
            ("SCENARIO", scenario().display().to_string()),
            ("SAMPLES", SAMPLES.to_string()),
            ("SEED", "7".to_string()),
            ("OUT", out.display().to_string()),
        ]
    };
    // Slurm: tasks 0 … K-1 of an array of K.
    let slurm = root().join("deploy/slurm");
    let out = dir.join("slurm");
    let shard = block(&slurm.join("montecarlo.sbatch"), "shard");
    for i in 0..3 {
        let mut env = common(&out);
        env.push(("SLURM_ARRAY_TASK_ID", i.to_string()));
        env.push(("SLURM_ARRAY_TASK_COUNT", "3".to_string()));
        env.push(("SLURM_CPUS_PER_TASK", "1".to_string()));
        sh(&shard, &env);
    }
    sh(&block(&slurm.join("merge.sbatch"), "merge"), &common(&out));
    assert_eq!(files(&out.join("merged")), files(&whole), "slurm");
    // Kubernetes: pods 0 … K-1 of an indexed job, SHARDS = completions.
    let k8s = root().join("deploy/k8s");
    let job = std::fs::read_to_string(k8s.join("montecarlo-job.yaml")).unwrap();
    let completions = job
        .lines()
        .find_map(|l| l.trim().strip_prefix("completions: "))
        .unwrap();
    assert!(
        job.contains(&format!("{{ name: SHARDS, value: \"{completions}\" }}")),
        "SHARDS = completions"
    );
    let out = dir.join("k8s");
    let shard = block(&k8s.join("montecarlo-job.yaml"), "shard");
    for i in 0..2 {
        let mut env = common(&out);
        env.push(("JOB_COMPLETION_INDEX", i.to_string()));
        env.push(("SHARDS", "2".to_string()));
        sh(&shard, &env);
    }
    sh(&block(&k8s.join("merge-job.yaml"), "merge"), &common(&out));
    assert_eq!(files(&out.join("merged")), files(&whole), "kubernetes");
}

#[test]
fn sweep_shards_merge_into_the_unsharded_csv() {
    let dir = scratch("sweep");
    let f = root().join("scenarios/paper/case1.toml");
    let f = f.to_str().unwrap();
    let sets = [
        "--set",
        "simulation.integrator=dopri5",
        "--set",
        "controller[*].channel[0].k=20:100:5",
    ];
    let whole = dir.join("whole.csv");
    let mut args = vec!["sweep", f];
    args.extend(sets);
    args.extend(["--out", whole.to_str().unwrap()]);
    run(&args, "2");
    for k in [1, 2, 3] {
        let mut parts = Vec::new();
        for i in 0..k {
            let part = dir.join(format!("k{k}-{i}.csv"));
            let shard = format!("{i}/{k}");
            let mut args = vec!["sweep", f];
            args.extend(sets);
            args.extend(["--shard", &shard, "--out", part.to_str().unwrap()]);
            run(&args, "1");
            parts.push(part.to_str().unwrap().to_string());
        }
        let merged = dir.join(format!("k{k}-merged.csv"));
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(String::as_str));
        args.extend(["--out", merged.to_str().unwrap()]);
        run(&args, "1");
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            std::fs::read(&whole).unwrap(),
            "K = {k}"
        );
    }
}
