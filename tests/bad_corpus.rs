//! The corpus of bad scenarios (`tests/bad/*.toml`) and the output folder's
//! failure modes, run through the `esosmc` binary.
//!
//! Each corpus file starts with three comment lines:
//!
//! ```text
//! # expect-line: 37
//! # expect-key: controller[0].channel[0].k
//! # expect: must be greater than zero
//! ```
//!
//! and must be refused with exit code 2 and exactly one line on stderr,
//! `esosmc: error: FILE:LINE: key `KEY`: MESSAGE`, where MESSAGE contains the
//! expected text, with no panic and no backtrace (even with `RUST_BACKTRACE=1`).

use esosmc::scenario::Scenario;
use std::path::{Path, PathBuf};

mod common;

use common::{esosmc, pidsmc, refused, scratch, second_order};

struct Expected {
    line: usize,
    key: String,
    text: String,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("bad")
}

fn corpus() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("tests/bad exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// Reads the three `# expect…:` lines at the top of a corpus file.
fn expected(path: &Path) -> Expected {
    let bytes = std::fs::read(path).expect("readable corpus file");
    let text = String::from_utf8_lossy(&bytes);
    let mut lines = text.lines();
    let mut field = |name: &str| -> String {
        let l = lines.next().unwrap_or_default();
        l.strip_prefix(&format!("# {name}: "))
            .unwrap_or_else(|| panic!("{}: first lines must be `# {name}: …`", path.display()))
            .to_string()
    };
    let line = field("expect-line").parse().expect("a line number");
    let key = field("expect-key");
    let text = field("expect");
    Expected { line, key, text }
}

#[test]
fn corpus_is_large_enough() {
    assert!(corpus().len() >= 30, "tests/bad holds {}", corpus().len());
}

#[test]
fn every_bad_scenario_is_refused_with_file_line_and_key() {
    let mut failures = Vec::new();
    for path in corpus() {
        let want = expected(&path);
        let out = esosmc(&["run".as_ref(), path.as_os_str(), "--metrics-only".as_ref()]);
        let name = path.display().to_string();
        let msg = refused(&out, &name);
        let prefix = format!("{name}:{}: key `{}`: ", want.line, want.key);
        if !msg.starts_with(&prefix) || !msg.contains(&want.text) {
            failures.push(format!(
                "{name}\n  want: {prefix}…{}…\n  got:  {msg}",
                want.text
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The bad `[uncertainty]` and `[tune]` tables (`tests/bad/studies/`, the
/// same three header lines): each refused by `montecarlo` and by `tune`
/// before any work, while `run`, which reads neither table, runs the file.
#[test]
fn every_bad_study_table_is_refused_with_file_line_and_key() {
    let dir = corpus_dir().join("studies");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/bad/studies exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "tests/bad/studies holds {}", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let want = expected(path);
        let name = path.display().to_string();
        let prefix = format!("{name}:{}: key `{}`: ", want.line, want.key);
        for args in [
            vec![
                "montecarlo".as_ref(),
                path.as_os_str(),
                "--samples".as_ref(),
                "2".as_ref(),
            ],
            vec!["tune".as_ref(), path.as_os_str()],
        ] {
            let out = esosmc(&args);
            let msg = refused(&out, &name);
            if !msg.starts_with(&prefix) || !msg.contains(&want.text) {
                failures.push(format!(
                    "{name} ({:?})\n  want: {prefix}…{}…\n  got:  {msg}",
                    args[0], want.text
                ));
            }
        }
        assert!(
            Scenario::from_file(path).is_ok(),
            "{name}: run reads no study table"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn library_errors_carry_the_same_line_and_key() {
    for path in corpus() {
        let want = expected(&path);
        let err = Scenario::from_file(&path).expect_err("a bad scenario");
        let name = path.display().to_string();
        assert_eq!(err.file, name);
        assert_eq!(err.line, Some(want.line), "{name}: {err}");
        assert_eq!(err.key.as_deref(), Some(want.key.as_str()), "{name}: {err}");
        assert!(err.message.contains(&want.text), "{name}: {err}");
        assert!(!err.to_string().contains('\n'), "{name}: {err}");
    }
}

#[test]
fn paper_scenarios_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper");
    for entry in std::fs::read_dir(dir).expect("scenarios/paper") {
        let path = entry.expect("entry").path();
        if let Err(e) = Scenario::from_file(&path) {
            panic!("{e}");
        }
    }
}

#[test]
fn missing_file_is_an_input_error() {
    let out = esosmc(&["run".as_ref(), "no/such/scenario.toml".as_ref()]);
    let msg = refused(&out, "missing file");
    assert!(msg.starts_with("no/such/scenario.toml: cannot read the file"));
}

// ----- the output folder (`--out`) -----

/// A short scenario; `bound` is its divergence bound (a small one makes the run
/// fail after the scenario was accepted).
fn short_scenario(dir: &Path, bound: f64) -> PathBuf {
    let simulation = format!(
        "duration_s = 0.01\nstep_s = 1e-4\noutput_step_s = 1e-3\ndivergence_bound = {bound:e}"
    );
    let text = second_order("short", &simulation, &pidsmc("PIDSMC"));
    let path = dir.join(format!("short-{bound:e}.toml"));
    std::fs::write(&path, text).expect("write scenario");
    path
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn unwritable_output_folder_is_an_input_error() {
    let dir = scratch("unwritable");
    let scenario = short_scenario(&dir, 1e6);
    let file = dir.join("a-file");
    std::fs::write(&file, "x").expect("write");
    let under_file = file.join("out");
    let targets: [&Path; 3] = [Path::new("/proc/esosmc-out"), &under_file, &file];
    for target in targets {
        let out = esosmc(&[
            "run".as_ref(),
            scenario.as_os_str(),
            "--out".as_ref(),
            target.as_os_str(),
        ]);
        let msg = refused(&out, &target.display().to_string());
        assert!(msg.len() > 10, "{msg}");
    }
    // Nothing was left behind next to the scenario but the two files.
    assert_eq!(names_in(&dir), ["a-file", "short-1e6.toml"]);
}

#[test]
fn existing_output_folder_is_replaced_as_a_whole() {
    let dir = scratch("replace");
    let scenario = short_scenario(&dir, 1e6);
    let target = dir.join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run".as_ref(),
            scenario.as_os_str(),
            "--out".as_ref(),
            target.as_os_str(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        esosmc(&args)
    };
    let out = run(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        names_in(&target),
        [".esosmc-manifest", "metrics.json", "timeseries.csv"]
    );
    let csv = std::fs::read_to_string(target.join("timeseries.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 11, "header and t = 0 … 10 ms");
    // No staging folder is left next to the output.
    assert_eq!(names_in(&dir), ["out", "short-1e6.toml"]);

    // --metrics-only replaces it too: the time series is gone.
    let out = run(&["--metrics-only"]);
    assert!(out.status.success());
    assert_eq!(names_in(&target), [".esosmc-manifest", "metrics.json"]);
    assert_eq!(names_in(&dir), ["out", "short-1e6.toml"]);
}

#[test]
fn failed_run_leaves_the_output_folder_untouched() {
    let dir = scratch("failed");
    let diverging = short_scenario(&dir, 1e-3);
    let target = dir.join("out");
    std::fs::create_dir_all(&target).expect("mkdir");
    let out = esosmc(&[
        "run".as_ref(),
        diverging.as_os_str(),
        "--out".as_ref(),
        target.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("diverged"), "{stderr}");
    assert_eq!(stderr.matches('\n').count(), 1, "{stderr}");
    assert!(names_in(&target).is_empty());
    assert_eq!(names_in(&dir), ["out", "short-1e-3.toml"]);

    // A refused scenario does not touch it either.
    let bad = corpus_dir().join("k-zero.toml");
    let out = esosmc(&[
        "run".as_ref(),
        bad.as_os_str(),
        "--out".as_ref(),
        target.as_os_str(),
    ]);
    refused(&out, "k-zero with --out");
    assert!(names_in(&target).is_empty());
}

/// The bad URDF files (`tests/bad/urdf/*.urdf`), each starting with
/// `<!-- expect-line: N -->` (0: no line) and `<!-- expect: TEXT -->`, refused
/// by `esosmc model` with exit code 2 and one line `FILE:N: …TEXT…`.
#[test]
fn every_bad_urdf_is_refused_with_file_line_and_reason() {
    let dir = corpus_dir().join("urdf");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/bad/urdf exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "urdf"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "tests/bad/urdf holds {}", files.len());
    let mut failures = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("readable corpus file");
        let mut lines = text.lines();
        let mut field = |name: &str| -> String {
            let l = lines.next().unwrap_or_default();
            l.strip_prefix(&format!("<!-- {name}: "))
                .and_then(|l| l.strip_suffix(" -->"))
                .unwrap_or_else(|| panic!("{}: `<!-- {name}: … -->` first", path.display()))
                .to_string()
        };
        let line: usize = field("expect-line").parse().expect("a line number");
        let want = field("expect");
        let name = path.display().to_string();
        let out = esosmc(&["model".as_ref(), path.as_os_str()]);
        let msg = refused(&out, &name);
        let prefix = match line {
            0 => format!("{name}: "),
            n => format!("{name}:{n}: "),
        };
        if !msg.starts_with(&prefix) || !msg.contains(&want) {
            failures.push(format!("{name}\n  want: {prefix}…{want}…\n  got:  {msg}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
