//! `esosmc sweep`: every point is the scenario a hand-edited file gives, the
//! rows come in grid order with the metrics of a run of that file, a diverging
//! point is a row, bad sweeps are refused before any output, and the CSV does
//! not depend on the thread count.

use esosmc::scenario::Scenario;
use esosmc::sim::simulate::run_all_tracking;
use esosmc::studies::sweep::Grid;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

use common::{root, scratch, BIN};

fn case1() -> PathBuf {
    root().join("scenarios/paper/case1.toml")
}

fn esosmc(args: &[&str], threads: &str) -> Output {
    Command::new(BIN)
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("the binary runs")
}

/// `text` with its `n`-th (0-based) line starting with `prefix` replaced by `line`.
fn edit(text: &str, prefix: &str, n: usize, line: &str) -> String {
    let mut seen = 0;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with(prefix) {
                seen += 1;
                if seen == n + 1 {
                    return line.to_string();
                }
            }
            l.to_string()
        })
        .collect();
    assert!(seen > n, "no line {n} starting with {prefix:?}");
    out.join("\n") + "\n"
}

#[test]
fn a_key_set_to_its_own_value_gives_the_file_itself() {
    // Every scenario shipped: the file read back through the sweep's edit is
    // the same scenario, to the last bit of every number.
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .flat_map(|d| std::fs::read_dir(d.unwrap().path()).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 15);
    for f in files {
        let s = Scenario::from_file(&f).unwrap();
        let grid = Grid::new(&f, &[format!("name={}", s.name)]).unwrap();
        assert_eq!(grid.len(), 1);
        let mut g = grid.scenarios[0].clone();
        assert_eq!(g.name, s.name);
        g.name.clone_from(&s.name);
        assert_eq!(g, s, "{}", f.display());
    }
}

#[test]
fn points_are_the_files_edited_by_hand_first_axis_slowest() {
    let text = std::fs::read_to_string(case1()).unwrap();
    let grid = Grid::new(
        &case1(),
        &[
            "controller[1].channel[0].k=20,80".to_string(),
            "controller[*].channel[0].c1=2:6:3".to_string(),
        ],
    )
    .unwrap();
    assert_eq!(grid.len(), 6);
    let dir = scratch("by-hand");
    let mut i = 0;
    for k in ["20.0", "80.0"] {
        for c1 in ["2.0", "4.0", "6.0"] {
            let t = edit(&text, "k = ", 1, &format!("k = {k}"));
            let t = edit(&t, "c1 = ", 0, &format!("c1 = {c1}"));
            let t = edit(&t, "c1 = ", 1, &format!("c1 = {c1}"));
            let path = dir.join(format!("point{i}.toml"));
            std::fs::write(&path, t).unwrap();
            let mut by_hand = Scenario::from_file(&path).unwrap();
            by_hand.name.clone_from(&grid.scenarios[i].name);
            assert_eq!(grid.scenarios[i], by_hand, "point {i}: k = {k}, c1 = {c1}");
            i += 1;
        }
    }
}

/// `a` and `b` agree to 1e-12 relative to `scale` (at least `|b|`).
fn close(a: f64, b: f64, scale: f64, what: &str) {
    let scale = scale.max(b.abs());
    assert!(
        (a - b).abs() <= 1e-12 * scale,
        "{what}: {a} vs {b} ({:e} relative to {scale})",
        (a - b).abs() / scale
    );
}

#[test]
fn rows_carry_the_metrics_of_a_run_of_the_edited_file() {
    let dir = scratch("rows");
    let sets = [
        "--set",
        "controller[*].channel[0].k=30,60",
        "--set",
        "simulation.integrator=dopri5",
        "--set",
        "simulation.duration_s=2.0",
    ];
    let file = case1();
    let mut args = vec!["sweep", file.to_str().unwrap()];
    args.extend(sets);
    let out = esosmc(&args, "2");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut csv = csv::Reader::from_reader(out.stdout.as_slice());
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let expected: Vec<&str> = [
        "point",
        "controller[*].channel[0].k",
        "simulation.integrator",
        "simulation.duration_s",
        "controller",
        "channel",
        "status",
        "mean_abs_error_deg",
        "rms_error_deg",
        "max_abs_error_deg",
        "iae",
        "itae",
        "samples",
        "unit",
        "mean_abs_error",
        "rms_error",
        "max_abs_error",
    ]
    .into_iter()
    .chain(common::STEP_NUMBER_KEYS)
    .chain(["step_metrics_note", "detail"])
    .collect();
    assert_eq!(header, expected);
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4); // 2 points × 2 controllers × 1 channel
    let text = std::fs::read_to_string(&file).unwrap();
    for (p, k) in ["30.0", "60.0"].iter().enumerate() {
        // The point by hand, run through the library (the CSV's numbers are
        // Rust's shortest round-trip text, so parsing them back is exact).
        let mut t = edit(&text, "k = ", 0, &format!("k = {k}"));
        t = edit(&t, "k = ", 1, &format!("k = {k}"));
        t = edit(&t, "duration_s = ", 0, "duration_s = 2.0");
        t = t.replace("[simulation]\n", "[simulation]\nintegrator = \"dopri5\"\n");
        let path = dir.join(format!("point{p}.toml"));
        std::fs::write(&path, t).unwrap();
        let s = Scenario::from_file(&path).unwrap();
        let results = run_all_tracking(&s).unwrap();
        assert_eq!(results.len(), 2);
        for (c, result) in results.iter().enumerate() {
            let row = &rows[2 * p + c];
            assert_eq!(&row[0], p.to_string().as_str());
            assert_eq!(&row[4], result.name);
            assert_eq!(&row[6], "ok");
            let m = &result.metrics[0];
            let expect = [
                m.mean_abs_error_deg,
                m.rms_error_deg,
                m.max_abs_error_deg,
                m.iae,
                m.itae,
            ];
            // Dormand–Prince runs of this plant and law go on the lanes
            // (`esosmc::sim::lanes`): within 1e-12 of the scalar run, whose
            // cosine differs from the lanes' by at most one ulp.
            for (j, e) in expect.iter().enumerate() {
                let ours: f64 = row[7 + j].parse().unwrap();
                close(ours, *e, 0.0, &format!("point {p}, column {}", 7 + j));
            }
            assert_eq!(&row[12], "2001");
            assert_eq!(&row[13], "rad");
            // Case 1's constant reference is a step: its step metrics too.
            let st = &m.step;
            let step = [
                st.rise_time_s,
                st.settling_time_s,
                st.overshoot_percent,
                st.peak,
                st.peak_time_s,
                st.steady_state_error,
            ];
            // The steady-state error, a small difference of numbers near the
            // peak, to 1e-12 of the peak.
            let peak = st.peak.unwrap_or(0.0).abs();
            for (j, e) in step.iter().enumerate() {
                // Empty when undefined (the PIDSMC has not settled at 2 s).
                let ours = Some(&row[17 + j])
                    .filter(|v| !v.is_empty())
                    .map(|v| v.parse::<f64>().unwrap());
                assert_eq!(ours.is_some(), e.is_some(), "column {}", 17 + j);
                if let (Some(ours), Some(e)) = (ours, e) {
                    close(ours, *e, peak, &format!("point {p}, column {}", 17 + j));
                }
            }
            assert_eq!(&row[23], "");
        }
    }
}

#[test]
fn a_diverging_point_is_a_row_that_says_when_where_and_why() {
    let file = case1();
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "plant.input_gain=1,-1",
            "--set",
            "simulation.divergence_bound=1000",
            "--set",
            "simulation.integrator=dopri5",
        ],
        "2",
    );
    assert_eq!(out.status.code(), Some(0));
    let mut csv = csv::Reader::from_reader(out.stdout.as_slice());
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4);
    for r in &rows[..2] {
        assert_eq!(&r[6], "ok");
        assert!(r[7].parse::<f64>().unwrap() > 0.0);
    }
    for r in &rows[2..] {
        assert_eq!(&r[6], "diverged");
        // Every metric column empty, the divergence in `detail`, the last.
        let detail = &r[r.len() - 1];
        assert!(
            r.iter().skip(7).take(r.len() - 8).all(str::is_empty),
            "{r:?}"
        );
        assert!(
            detail.starts_with("simulation diverged at t = "),
            "{detail}"
        );
        assert!(detail.contains("exceeds the bound 1e3"), "{detail}");
    }
}

#[test]
fn bad_sweeps_are_refused_before_any_output() {
    let dir = scratch("bad");
    let out_file = dir.join("sweep.csv");
    std::fs::write(&out_file, "previous\n").unwrap();
    let file = case1();
    for (set, expect) in [
        (
            "controller[*].channel[0].k=10,-5",
            "(sweep point 1: controller[*].channel[0].k = -5): key `controller[0].channel[0].k`: must be greater than zero",
        ),
        ("controller[7].channel[0].k=1", "`controller` has 2 element(s), no [7]"),
        ("controller[*].chanel[0].k=1", "`controller[0].chanel` is not in the file"),
        ("controller[*].channel[0].kk=1", "unknown key `kk`"),
        ("controller[0].channel[0].c2=1", "not a parameter of eso-smc"),
        ("simulation.integrator=rk5", "expected `rk4`, `dopri5`, `dop853`, `rodas4` or `auto`"),
        ("k=1:2", "expected v1,v2,…, start:stop:count or start:stop:count:log"),
        ("k=1:2:0", "count `0` must be a whole number ≥ 1"),
        ("k=0:1:3:log", "a geometric range needs start and stop greater than zero"),
        ("k", "expected KEY=VALUES"),
    ] {
        let out = esosmc(
            &[
                "sweep",
                file.to_str().unwrap(),
                "--set",
                set,
                "--out",
                out_file.to_str().unwrap(),
            ],
            "2",
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert_eq!(err.lines().count(), 1, "{set}: {err}");
        assert!(err.starts_with("esosmc: error: "), "{set}: {err}");
        assert!(err.contains(expect), "{set}: {err}");
        assert!(out.stdout.is_empty());
        assert_eq!(std::fs::read_to_string(&out_file).unwrap(), "previous\n");
        assert!(!dir.join("sweep.csv.partial").exists());
    }
    // A grid over 100 000 points is refused, whatever the product.
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "plant.input_gain=1:2:1000",
            "--set",
            "simulation.divergence_bound=1:2:101",
        ],
        "2",
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("more than 100000 points"));
}

#[test]
fn the_csv_file_is_the_same_bytes_on_one_thread_and_on_two() {
    let dir = scratch("threads");
    let file = case1();
    let mut csvs = Vec::new();
    for threads in ["1", "2"] {
        let target = dir.join(format!("sweep{threads}.csv"));
        let out = esosmc(
            &[
                "sweep",
                file.to_str().unwrap(),
                "--set",
                "controller[*].channel[0].observer_bandwidth=5:40:3:log",
                "--set",
                "simulation.integrator=dop853",
                "--set",
                "simulation.duration_s=2.0",
                "--full",
                "--out",
                target.to_str().unwrap(),
            ],
            threads,
        );
        assert_eq!(out.status.code(), Some(0));
        let summary = String::from_utf8_lossy(&out.stdout);
        assert!(
            summary.contains("ESO-based PIDSMC: best mean |e|"),
            "{summary}"
        );
        assert!(
            summary.contains("wrote 3 points, 6 runs (every metric)"),
            "{summary}"
        );
        assert!(!Path::new(&format!("{}.partial", target.display())).exists());
        csvs.push(std::fs::read(&target).unwrap());
    }
    assert_eq!(csvs[0], csvs[1]);
    let text = String::from_utf8(csvs.remove(0)).unwrap();
    assert_eq!(text.lines().count(), 1 + 3 * 2);
    assert!(text
        .lines()
        .next()
        .unwrap()
        .ends_with("stability_margin,detail"));
}

#[test]
fn plot_draws_the_figure_beside_the_csv_or_refuses_up_front() {
    let dir = scratch("plot");
    let file = case1();
    let target = dir.join("gains.csv");
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "sweep".to_string(),
            file.to_str().unwrap().to_string(),
            "--set".to_string(),
            "controller[*].channel[0].k=20:80:4".to_string(),
            "--set".to_string(),
            "controller[*].channel[0].observer_bandwidth=5:40:2:log".to_string(),
            "--set".to_string(),
            "simulation.integrator=dopri5".to_string(),
            "--set".to_string(),
            "simulation.duration_s=2.0".to_string(),
            "--out".to_string(),
            target.to_str().unwrap().to_string(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        esosmc(&a, "2")
    };
    let mut bytes = Vec::new();
    for _ in 0..2 {
        let out = run(args(&["--plot"]));
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let png = std::fs::read(dir.join("gains.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join("gains.svg")).unwrap();
        for text in [
            "ESO-based SMC",
            "ESO-based PIDSMC",
            "controller[*].channel[0].observer_bandwidth = 5",
            "controller[*].channel[0].observer_bandwidth = 40",
        ] {
            assert!(svg.contains(text), "the SVG lacks {text:?}");
        }
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        // The CSV, the figures and esosmc's manifest: no partial file left.
        assert_eq!(names.len(), 4, "{names:?}");
        assert!(names.iter().any(|n| n == ".esosmc-manifest"), "{names:?}");
        bytes.push((png, svg));
    }
    assert!(
        bytes[0] == bytes[1],
        "the figure's bytes differ between two runs"
    );

    // Three varying axes, a non-numeric first axis, no --out: refused before work.
    for (extra, expect) in [
        (
            vec!["--set", "controller[*].channel[0].c1=2,5", "--plot"],
            "--plot draws one or two axes with several values; this sweep has 3",
        ),
        (
            vec!["--set", "plant.input_gain=1,2", "--plot"],
            "this sweep has 3",
        ),
    ] {
        let mut a = args(&[]);
        a.extend(extra.iter().map(|s| s.to_string()));
        let out = run(a);
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains(expect));
    }
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "simulation.integrator=rk4,dopri5",
            "--set",
            "simulation.duration_s=1.0,2.0",
            "--plot",
            "--out",
            target.to_str().unwrap(),
        ],
        "2",
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(
        "the first varying axis, `simulation.integrator`, must be numeric (found `rk4`)"
    ));
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "name=a,b",
            "--plot",
        ],
        "2",
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "name=a",
            "--plot",
            "--out",
            target.to_str().unwrap(),
        ],
        "2",
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("--plot needs an axis with two or more values"));
}

#[test]
fn two_axes_that_set_a_common_key_are_refused_before_any_work() {
    let dir = scratch("overlap");
    let out_file = dir.join("sweep.csv");
    let file = case1();
    for (sets, expect) in [
        (
            [
                "controller[0].channel[0].k=20,30",
                "controller[*].channel[0].k=40",
            ],
            "--set `controller[*].channel[0].k=40` sets `controller[0].channel[0].k`, \
             which --set `controller[0].channel[0].k=20,30` sets too",
        ),
        (
            [
                "simulation.integrator=rk4,dopri5",
                "simulation.integrator=dopri5",
            ],
            "--set `simulation.integrator=dopri5` sets `simulation.integrator`, \
             which --set `simulation.integrator=rk4,dopri5` sets too",
        ),
        (
            ["simulation={rtol=1e-6}", "simulation.rtol=1e-8,1e-9"],
            "--set `simulation.rtol=1e-8,1e-9` sets `simulation.rtol`, \
             which --set `simulation={rtol=1e-6}` sets too",
        ),
        (
            ["controller[*].channel[*].k=1,2", "controller[1].channel=[]"],
            "--set `controller[1].channel=[]` sets `controller[1].channel[0].k`, \
             which --set `controller[*].channel[*].k=1,2` sets too",
        ),
    ] {
        let out = esosmc(
            &[
                "sweep",
                file.to_str().unwrap(),
                "--set",
                sets[0],
                "--set",
                sets[1],
                "--out",
                out_file.to_str().unwrap(),
            ],
            "2",
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
        assert_eq!(
            err.trim_end(),
            format!("esosmc: error: {expect}"),
            "{sets:?}"
        );
        assert!(out.stdout.is_empty());
        assert!(!out_file.exists());
    }
    // Different keys under one wildcard are no overlap.
    let out = esosmc(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--set",
            "controller[*].channel[0].k=40",
            "--set",
            "controller[*].channel[0].c1=4",
            "--set",
            "simulation.integrator=dopri5",
        ],
        "2",
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
}
