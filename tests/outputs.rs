//! esosmc never deletes or overwrites a file it did not write, replaces its
//! own outputs atomically, and lets one of several concurrent writers win
//! whole: every command that writes (run, sweep, bode, study, reproduce).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::BIN;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh folder for one test, under the build's temporary folder (not the
/// system's: a test run leaves nothing behind in `/tmp`).
fn scratch(name: &str) -> PathBuf {
    common::scratch(name)
}

fn scenario(name: &str) -> String {
    format!("{ROOT}/scenarios/paper/{name}.toml")
}

/// A short case 2 (0.5 s): quick enough to run many times.
fn short_scenario(dir: &Path, duration: &str) -> PathBuf {
    let text = common::edited(
        "case2",
        &[("duration_s = 10.0", &format!("duration_s = {duration}"))],
    );
    let path = dir.join(format!("short-{duration}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Every file under `dir` (relative path → bytes), symbolic links as their
/// destination.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.file_type().is_symlink() {
                let to = std::fs::read_link(&p).unwrap();
                out.insert(rel, format!("-> {}", to.display()).into_bytes());
            } else if meta.is_dir() {
                out.insert(format!("{rel}/"), Vec::new());
                stack.push(p);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// A user's folder: a note and a sub-folder with a file.
fn user_folder(dir: &Path) {
    std::fs::create_dir_all(dir.join("inner")).unwrap();
    std::fs::write(dir.join("notes.txt"), "my notes\n").unwrap();
    std::fs::write(dir.join("inner/data.csv"), "a,b\n1,2\n").unwrap();
}

fn esosmc(cwd: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .current_dir(cwd)
        .args(args)
        .env_remove("ESOSMC_TEST_COMMIT_DELAY_MS")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `esosmc run SCENARIO --metrics-only --out OUT` in `dir`.
fn run_metrics_only(dir: &Path, scenario: &str, out: &str) -> Output {
    esosmc(dir, &["run", scenario, "--metrics-only", "--out", out])
}

/// Checks that `o` is a refusal (exit code 2) whose stderr says `why`;
/// `what` names the case in a failure.
fn refused_saying(o: &Output, why: &str, what: &str) {
    assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(o));
    assert!(stderr(o).contains(why), "{what}: {}", stderr(o));
}

/// `esosmc sweep SCENARIO --set controller[*].channel[0].k=VALUES --out OUT`
/// in `dir`, with `--plot` when asked.
fn sweep_k(dir: &Path, scenario: &str, values: &str, out: &str, plot: bool) -> Output {
    let set = format!("controller[*].channel[0].k={values}");
    let mut args = vec!["sweep", scenario, "--set", &set, "--out", out];
    if plot {
        args.push("--plot");
    }
    esosmc(dir, &args)
}

/// The staging entries (`.NAME.esosmc-…`, not the manifest) in `dir`.
fn staging_left(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".esosmc-") && n != ".esosmc-manifest")
        .collect()
}

/// Each writing command, with `OUT` standing for its output.
fn writers(case2: &str) -> Vec<Vec<String>> {
    let s = |v: &[&str]| v.iter().map(|x| x.replace("CASE2", case2)).collect();
    vec![
        s(&["run", "CASE2", "--out", "OUT"]),
        s(&["bode", "CASE2", "--omega", "1,10", "--out", "OUT"]),
        s(&["study", "CASE2", "--out", "OUT"]),
        s(&["reproduce", "--out", "OUT"]),
        s(&["reproduce", "--suite", "hardware", "--out", "OUT"]),
        s(&[
            "sweep",
            "CASE2",
            "--set",
            "controller[*].channel[0].k=20,30",
            "--out",
            "OUT",
        ]),
    ]
}

fn with_out(args: &[String], out: &str) -> Vec<String> {
    args.iter()
        .map(|a| {
            if a == "OUT" {
                out.to_string()
            } else {
                a.clone()
            }
        })
        .collect()
}

fn run_args(cwd: &Path, args: &[String]) -> Output {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    esosmc(cwd, &refs)
}

#[test]
fn a_folder_holding_user_files_is_untouched_by_every_command() {
    let dir = scratch("user-files");
    let case2 = scenario("case2");
    user_folder(&dir.join("mine"));
    let before = tree(&dir);
    for args in writers(&case2) {
        let o = run_args(&dir, &with_out(&args, "mine"));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("mine: refused:")
                && (e.contains("did not write") || e.contains("is a folder")),
            "{args:?}: {e}"
        );
        assert_eq!(tree(&dir), before, "{args:?} changed the folder");
    }
}

#[test]
fn dot_dotdot_root_and_home_like_targets_never_delete_anything() {
    let dir = scratch("dots");
    let case2 = scenario("case2");
    let work = dir.join("home/work");
    user_folder(&work);
    user_folder(&dir.join("home"));
    std::fs::create_dir_all(work.join("sub")).unwrap();
    let before = tree(&dir);
    let home = dir.join("home").to_string_lossy().into_owned();
    for args in writers(&case2) {
        for target in [".", "..", "./", "sub/..", "inner/.", "/", home.as_str()] {
            let o = run_args(&work, &with_out(&args, target));
            assert_eq!(
                o.status.code(),
                Some(2),
                "{args:?} {target}: {}",
                stderr(&o)
            );
            assert!(
                stderr(&o).contains("refused"),
                "{args:?} {target}: {}",
                stderr(&o)
            );
            assert_eq!(tree(&dir), before, "{args:?} {target} changed files");
        }
    }
}

#[test]
fn an_own_output_is_replaced_and_a_changed_one_is_refused() {
    let dir = scratch("replace");
    let short = short_scenario(&dir, "0.5");
    let short = short.to_str().unwrap();
    let o = esosmc(&dir, &["run", short, "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("res/timeseries.csv").is_file());
    // A second run replaces the folder as a whole: metrics only, so the time
    // series it no longer writes is gone.
    let o = run_metrics_only(&dir, short, "res");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.join("res/timeseries.csv").exists());
    assert!(dir.join("res/metrics.json").is_file());
    // Edited since: refused, and left as the user left it.
    std::fs::write(dir.join("res/metrics.json"), "{}").unwrap();
    let before = tree(&dir);
    let o = esosmc(&dir, &["run", short, "--out", "res"]);
    refused_saying(
        &o,
        "changed since esosmc wrote them: `metrics.json`",
        "edited",
    );
    assert_eq!(tree(&dir), before);
    // An empty folder the user made is fine.
    std::fs::create_dir(dir.join("empty")).unwrap();
    let o = esosmc(&dir, &["run", short, "--out", "empty"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // No staging left beside the outputs, and no manifest: only folders
    // were written here.
    assert!(staging_left(&dir).is_empty(), "{:?}", staging_left(&dir));
    assert!(!dir.join(".esosmc-manifest").exists());
}

#[test]
fn sweep_files_are_esosmc_s_own_or_refused_before_any_work() {
    let dir = scratch("sweep-files");
    let short = short_scenario(&dir, "0.5");
    let short = short.to_str().unwrap();
    let sweep = |out: &str, plot: bool| sweep_k(&dir, short, "20,30", out, plot);
    // A missing parent folder is created; a rerun replaces esosmc's own file.
    let o = sweep("new/parent/s.csv", true);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["s.csv", "s.png", "s.svg", ".esosmc-manifest"] {
        assert!(dir.join("new/parent").join(f).is_file(), "{f}");
    }
    let o = sweep("new/parent/s.csv", true);
    assert!(o.status.success(), "{}", stderr(&o));
    // A user's file, a folder, a symbolic link, the plot over the CSV: refused.
    std::fs::write(dir.join("mine.csv"), "precious\n").unwrap();
    std::fs::write(dir.join("target.txt"), "precious\n").unwrap();
    std::os::unix::fs::symlink(dir.join("target.txt"), dir.join("link.csv")).unwrap();
    std::fs::create_dir(dir.join("folder.csv")).unwrap();
    std::fs::write(dir.join("p.png"), "user png\n").unwrap();
    let before = tree(&dir);
    for (out, plot, why) in [
        ("mine.csv", false, "esosmc did not write it"),
        ("link.csv", false, "symbolic link"),
        ("folder.csv", false, "is a folder"),
        ("pl/e.png", true, "give --out a .csv name"),
        ("p.csv", true, "esosmc did not write it"),
        ("new/parent/s.csv/x.csv", false, "is a file, not a folder"),
    ] {
        let o = sweep(out, plot);
        refused_saying(&o, why, out);
        assert_eq!(tree(&dir), before, "{out} changed files");
    }
    // The old fixed staging name, planted as a link, is not followed.
    std::os::unix::fs::symlink(dir.join("target.txt"), dir.join("new/parent/s.csv.partial"))
        .unwrap();
    let o = sweep("new/parent/s.csv", false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("target.txt")).unwrap(),
        b"precious\n"
    );
}

#[test]
fn a_long_output_name_fits_its_staging_name() {
    let dir = scratch("long");
    let short = short_scenario(&dir, "0.2");
    let name = "r".repeat(245);
    let o = run_metrics_only(&dir, short.to_str().unwrap(), &name);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join(&name).join("metrics.json").is_file());
    let csv = format!("{}.csv", "s".repeat(240));
    let o = sweep_k(&dir, short.to_str().unwrap(), "20", &csv, false);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join(&csv).is_file());
}

/// Starts `args` in `cwd` with the commit slowed down by `delay_ms` at each
/// step.
fn spawn(cwd: &Path, args: &[&str], delay_ms: u64) -> Child {
    Command::new(BIN)
        .current_dir(cwd)
        .args(args)
        .env("ESOSMC_TEST_COMMIT_DELAY_MS", delay_ms.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// How long `args` take with the delayed commit.
fn duration(cwd: &Path, args: &[&str], delay_ms: u64) -> Duration {
    let start = Instant::now();
    let out = spawn(cwd, args, delay_ms).wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed()
}

/// The files of an output, without the manifest (whose fingerprints differ
/// from run to run).
fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut t = tree(dir);
    t.remove(".esosmc-manifest");
    t
}

/// Kills `args` at `trials` instants spread over its run (the commit slowed
/// down so that several land inside it); after each, `check` sees the
/// target.
fn kill_at_instants(cwd: &Path, args: &[&str], trials: u32, check: impl Fn(u32)) {
    let delay = 40;
    let total = duration(cwd, args, delay);
    for i in 0..trials {
        let mut child = spawn(cwd, args, delay);
        std::thread::sleep(total.mul_f64(f64::from(i) / f64::from(trials)));
        let _ = child.kill();
        let _ = child.wait();
        check(i);
    }
}

#[test]
fn kill_9_anywhere_leaves_the_old_or_the_new_folder_whole() {
    let dir = scratch("kill-folder");
    let old_s = short_scenario(&dir, "0.3");
    let new_s = short_scenario(&dir, "0.6");
    let (old_s, new_s) = (old_s.to_str().unwrap(), new_s.to_str().unwrap());
    // The complete old and new outputs, written alone.
    assert!(esosmc(&dir, &["run", old_s, "--out", "old"])
        .status
        .success());
    assert!(esosmc(&dir, &["run", new_s, "--out", "new"])
        .status
        .success());
    let (old, new) = (outputs(&dir.join("old")), outputs(&dir.join("new")));
    assert_ne!(old, new);
    assert!(esosmc(&dir, &["run", old_s, "--out", "res"])
        .status
        .success());
    let args = ["run", new_s, "--out", "res"];
    let seen = std::cell::RefCell::new((0, 0));
    kill_at_instants(&dir, &args, 24, |i| {
        let now = outputs(&dir.join("res"));
        if now == old {
            seen.borrow_mut().0 += 1;
        } else if now == new {
            seen.borrow_mut().1 += 1;
            // Back to the old one for the next trial.
            assert!(esosmc(&dir, &["run", old_s, "--out", "res"])
                .status
                .success());
        } else {
            panic!(
                "kill {i}: neither the old nor the new output: {:?}",
                now.keys()
            );
        }
    });
    let (olds, news) = seen.into_inner();
    assert!(
        olds > 0 && news > 0,
        "kills never landed both sides: {olds} old, {news} new"
    );
    // The next run clears the staging the killed ones left.
    assert!(esosmc(&dir, &["run", new_s, "--out", "res"])
        .status
        .success());
    let left = staging_left(&dir);
    assert!(left.is_empty(), "stale staging left: {left:?}");
}

#[test]
fn kill_9_anywhere_leaves_the_old_or_the_new_sweep_file_whole() {
    let dir = scratch("kill-file");
    let short = short_scenario(&dir, "0.5");
    let short = short.to_str().unwrap();
    let sweep = |values: &str, out: &str| sweep_k(&dir, short, values, out, false);
    assert!(sweep("20,30", "old.csv").status.success());
    assert!(sweep("40,50,60", "new.csv").status.success());
    let old = std::fs::read(dir.join("old.csv")).unwrap();
    let new = std::fs::read(dir.join("new.csv")).unwrap();
    assert!(sweep("20,30", "res.csv").status.success());
    let set = "controller[*].channel[0].k=40,50,60";
    let args = ["sweep", short, "--set", set, "--out", "res.csv"];
    kill_at_instants(&dir, &args, 24, |i| {
        let now = std::fs::read(dir.join("res.csv")).unwrap();
        assert!(now == old || now == new, "kill {i}: a torn CSV");
        if now == new {
            assert!(
                sweep("20,30", "res.csv").status.success(),
                "kill {i}: refused after"
            );
        }
    });
    assert!(sweep("20,30", "res.csv").status.success());
    let left = staging_left(&dir);
    assert!(left.is_empty(), "stale staging left: {left:?}");
}

/// The arguments of one command, owned.
fn owned(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| a.to_string()).collect()
}

/// Runs `command(v)` for every `v` of `variants` at once in `dir`, `trials`
/// times; after each trial `target` holds exactly one writer's complete
/// output, every writer either succeeded or failed cleanly, and at least one
/// succeeded.
fn concurrent(
    dir: &Path,
    target: &str,
    variants: &[&str],
    command: impl Fn(&str) -> Vec<String>,
    trials: u32,
) {
    let commands: Vec<Vec<String>> = variants.iter().map(|v| command(v)).collect();
    let read = || std::fs::read(dir.join(target)).unwrap_or_default();
    // Each writer's complete output, written alone.
    let alone: Vec<Vec<u8>> = commands
        .iter()
        .map(|c| {
            let o = run_args(dir, c);
            assert!(o.status.success(), "{c:?}: {}", stderr(&o));
            read()
        })
        .collect();
    for trial in 0..trials {
        let children: Vec<Child> = commands
            .iter()
            .map(|c| {
                let refs: Vec<&str> = c.iter().map(String::as_str).collect();
                spawn(dir, &refs, 2)
            })
            .collect();
        let outs: Vec<Output> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let mut won = 0;
        for o in &outs {
            match o.status.code() {
                Some(0) => won += 1,
                Some(1) | Some(2) => {
                    let e = stderr(o);
                    assert!(
                        e.contains("changed while this run was working")
                            || e.contains("did not write")
                            || e.contains("changed since"),
                        "trial {trial}: {e}"
                    );
                }
                c => panic!("trial {trial}: exit {c:?}: {}", stderr(o)),
            }
        }
        assert!(won >= 1, "trial {trial}: no writer won");
        let now = read();
        assert!(
            alone.contains(&now),
            "trial {trial}: the target is no writer's whole output"
        );
    }
}

#[test]
fn three_concurrent_folder_writers_never_tear_the_output() {
    let dir = scratch("concurrent-folder");
    let run = |duration: &str| {
        let s = short_scenario(&dir, duration)
            .to_string_lossy()
            .into_owned();
        owned(&["run", &s, "--metrics-only", "--out", "res"])
    };
    concurrent(&dir, "res/metrics.json", &["0.2", "0.3", "0.4"], run, 50);
}

#[test]
fn three_concurrent_sweeps_to_one_file_never_tear_it() {
    let dir = scratch("concurrent-file");
    let short = short_scenario(&dir, "0.2").to_string_lossy().into_owned();
    let sweep = |values: &str| {
        let set = format!("controller[*].channel[0].k={values}");
        owned(&["sweep", &short, "--set", &set, "--out", "res.csv"])
    };
    concurrent(&dir, "res.csv", &["20", "20,30", "20,30,40"], sweep, 50);
}

#[test]
fn outputs_of_different_commands_do_not_replace_each_other() {
    let dir = scratch("mixed");
    let short = short_scenario(&dir, "0.3");
    let short = short.to_str().unwrap();
    let sweep = |out: &str, plot: bool| sweep_k(&dir, short, "20,30", out, plot);
    // Sweep files in a folder: a later `run --out` of that folder keeps them.
    assert!(sweep("exp/k.csv", true).status.success());
    let before = tree(&dir);
    let o = esosmc(&dir, &["run", short, "--out", "exp"]);
    let why = "another esosmc command wrote there on their own: `k.csv`, `k.png`, `k.svg`";
    refused_saying(&o, why, "run over sweep files");
    assert_eq!(tree(&dir), before);
    // A run's output folder: a sweep does not replace one of its files.
    assert!(esosmc(&dir, &["run", short, "--out", "r1"])
        .status
        .success());
    let before = tree(&dir);
    let o = sweep("r1/timeseries.csv", false);
    refused_saying(
        &o,
        "part of an esosmc output folder",
        "sweep into a run's folder",
    );
    assert_eq!(tree(&dir), before);
    // An output inside another: the outer one is not replaced, and the
    // message names the inner output, not its files.
    assert!(esosmc(&dir, &["run", short, "--out", "outer/inner"])
        .status
        .success());
    std::fs::remove_file(dir.join("outer/.esosmc-manifest")).ok();
    assert!(run_metrics_only(&dir, short, "solo").status.success());
    std::fs::rename(dir.join("outer/inner"), dir.join("solo/inner")).unwrap();
    let o = esosmc(&dir, &["run", short, "--out", "solo"]);
    refused_saying(
        &o,
        "holds other esosmc outputs: `inner/`",
        "run over nested outputs",
    );
}

#[test]
fn names_esosmc_keeps_for_itself_are_refused() {
    let dir = scratch("own-names");
    let short = short_scenario(&dir, "0.2");
    let short = short.to_str().unwrap();
    for out in [
        ".esosmc-manifest",
        ".x.esosmc-0123456789abcdef.csv",
        "d/.esosmc-manifest",
    ] {
        let o = sweep_k(&dir, short, "20", out, false);
        refused_saying(&o, "keeps for itself", out);
        let o = esosmc(&dir, &["run", short, "--out", out]);
        assert_eq!(o.status.code(), Some(2), "{out}: {}", stderr(&o));
    }
    // A file output named like a folder.
    let o = sweep_k(&dir, short, "20", "d2/", false);
    refused_saying(&o, "names a folder", "d2/");
    assert!(!dir.join("d2").exists());
}

#[test]
fn figures_are_named_by_the_csv_s_whole_stem() {
    let dir = scratch("stem");
    let short = short_scenario(&dir, "0.2");
    for v in ["exp.v1.csv", "exp.v2.csv"] {
        let o = sweep_k(&dir, short.to_str().unwrap(), "20,30", v, true);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in ["exp.v1.png", "exp.v1.svg", "exp.v2.png", "exp.v2.svg"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert!(!dir.join("exp.png").exists());
}

#[test]
fn a_replaced_folder_keeps_its_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("mode");
    let short = short_scenario(&dir, "0.2");
    std::fs::create_dir(dir.join("out")).unwrap();
    std::fs::set_permissions(dir.join("out"), std::fs::Permissions::from_mode(0o750)).unwrap();
    let o = run_metrics_only(&dir, short.to_str().unwrap(), "out");
    assert!(o.status.success(), "{}", stderr(&o));
    let mode = std::fs::metadata(dir.join("out"))
        .unwrap()
        .permissions()
        .mode()
        & 0o7777;
    assert_eq!(mode, 0o750);
}

#[test]
fn a_run_killed_before_marking_its_staging_is_cleaned_but_a_user_folder_is_kept() {
    let dir = scratch("unmarked-staging");
    let short = short_scenario(&dir, "0.2");
    let short = short.to_str().unwrap();
    // What a kill between creating the staging folder and marking it leaves.
    let empty = dir.join(".res.esosmc-0123456789abcdef");
    std::fs::create_dir(&empty).unwrap();
    // A folder of that shape with a file of the user's in it is not esosmc's.
    let user = dir.join(".res.esosmc-fedcba9876543210");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("notes.txt"), "mine").unwrap();
    let o = esosmc(&dir, &["run", short, "--out", "res"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!empty.exists(), "the empty staging folder is left");
    assert_eq!(std::fs::read(user.join("notes.txt")).unwrap(), b"mine");
}
