//! The JSON results of every shipped scenario, the discretisation study and
//! the paper, hardware and robots `reproduce` suites, held byte for byte in `tests/golden/`: a change of
//! structure must leave every number as it was. A change that is meant to
//! change results regenerates them with `ESOSMC_BLESS=1 cargo test --test
//! golden` and says why in its commit.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// `esosmc ARGS`, its standard output, which must be a success.
fn json_of(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .current_dir(ROOT)
        .args(args)
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Compares `got` with the golden file `name`, or writes it when blessing.
fn check(name: &str, got: &[u8]) -> Result<(), String> {
    let path = Path::new(ROOT).join("tests/golden").join(name);
    if std::env::var_os("ESOSMC_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, got).unwrap();
        return Ok(());
    }
    let want = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    if want == got {
        return Ok(());
    }
    let (w, g) = (String::from_utf8_lossy(&want), String::from_utf8_lossy(got));
    let line = w
        .lines()
        .zip(g.lines())
        .position(|(a, b)| a != b)
        .unwrap_or(w.lines().count().min(g.lines().count()));
    Err(format!(
        "{name} differs from tests/golden/{name} from line {}:\n  golden: {}\n  now:    {}",
        line + 1,
        w.lines().nth(line).unwrap_or("<end>"),
        g.lines().nth(line).unwrap_or("<end>")
    ))
}

fn shipped_scenarios() -> Vec<PathBuf> {
    let mut files = Vec::new();
    // Every folder of scenarios/: a scenario shipped is a scenario pinned.
    for group in std::fs::read_dir(Path::new(ROOT).join("scenarios")).unwrap() {
        let dir = group.unwrap().path();
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_shipped_scenario_gives_its_golden_metrics() {
    let files = shipped_scenarios();
    assert!(files.len() >= 8, "{files:?}");
    let mut failures = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(ROOT).unwrap().to_string_lossy().into_owned();
        let name = rel
            .trim_start_matches("scenarios/")
            .trim_end_matches(".toml")
            .replace('/', "-");
        let got = json_of(&["run", &rel, "--json"]);
        if let Err(e) = check(&format!("run-{name}.json"), &got) {
            failures.push(e);
        }
    }
    let study = json_of(&[
        "study",
        "scenarios/study/case2_four_controllers.toml",
        "--json",
    ]);
    if let Err(e) = check("study-case2_four_controllers.json", &study) {
        failures.push(e);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_reproduce_suites_give_their_golden_metrics() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden");
    let _ = std::fs::remove_dir_all(&tmp);
    let mut failures = Vec::new();
    for suite in ["paper", "hardware", "robots"] {
        let out = tmp.join(suite);
        let got = json_of(&[
            "reproduce",
            "--suite",
            suite,
            "--json",
            "--out",
            out.to_str().unwrap(),
        ]);
        if let Err(e) = check(&format!("reproduce-{suite}.json"), &got) {
            failures.push(e);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
