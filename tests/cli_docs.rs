//! `esosmc completions SHELL` and `esosmc man`: a completion script for every
//! shell clap_complete knows, naming every subcommand, and manual pages in
//! roff.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_esosmc");

fn esosmc(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("UTF-8 output")
}

/// The subcommands `esosmc --help` lists (without `help`).
fn subcommands() -> Vec<String> {
    let help = stdout(&esosmc(&["--help"]));
    let list: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(String::from)
        .collect();
    for name in [
        "run",
        "sweep",
        "bode",
        "study",
        "reproduce",
        "completions",
        "man",
    ] {
        assert!(list.iter().any(|n| n == name), "{name} not in {list:?}");
    }
    list
}

#[test]
fn bash_completion_names_every_subcommand() {
    let script = stdout(&esosmc(&["completions", "bash"]));
    assert!(script.contains("complete -F _esosmc"), "not a bash script");
    for name in subcommands() {
        assert!(
            script.contains(&format!("esosmc__{name}")) || script.contains(&format!(" {name} ")),
            "bash completion does not mention `{name}`"
        );
    }
    // Options of a subcommand are completed too.
    assert!(script.contains("--suite"));
}

#[test]
fn every_shell_gets_a_script_and_others_are_refused() {
    for (shell, marker) in [
        ("bash", "_esosmc()"),
        ("zsh", "#compdef esosmc"),
        ("fish", "complete -c esosmc"),
        ("elvish", "edit:completion:arg-completer[esosmc]"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let script = stdout(&esosmc(&["completions", shell]));
        assert!(script.contains(marker), "{shell}: no {marker:?}");
        for name in subcommands() {
            assert!(script.contains(&name), "{shell}: no `{name}`");
        }
    }
    let out = esosmc(&["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
}

#[test]
fn man_prints_a_roff_page() {
    let page = stdout(&esosmc(&["man"]));
    assert!(
        page.starts_with(".TH esosmc 1 "),
        "{}",
        &page[..80.min(page.len())]
    );
    for section in [
        ".SH NAME",
        ".SH SYNOPSIS",
        ".SH OPTIONS",
        ".SH SUBCOMMANDS",
        ".SH \"EXIT STATUS\"",
    ] {
        assert!(page.contains(section), "no {section}");
    }
    let status = &page[page.find(".SH \"EXIT STATUS\"").unwrap()..];
    for code in [
        "\\fB0\\fR\nSuccess",
        "\\fB1\\fR\nThe run failed",
        "\\fB2\\fR\nBad input",
    ] {
        assert!(status.contains(code), "no {code:?} in {status}");
    }
    for name in subcommands() {
        assert!(page.contains(&format!("esosmc\\-{name}")), "no `{name}`");
    }
}

#[test]
fn man_out_writes_one_page_per_command() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_docs-man");
    let _ = std::fs::remove_dir_all(&dir);
    let said = stdout(&esosmc(&["man", "--out", dir.to_str().unwrap()]));
    let mut want: Vec<String> = subcommands()
        .iter()
        .map(|n| format!("esosmc-{n}.1"))
        .collect();
    want.push("esosmc.1".into());
    // esosmc's manifest of the files it wrote there.
    want.push(".esosmc-manifest".into());
    want.sort();
    let mut got: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    got.sort();
    assert_eq!(got, want);
    assert!(said.contains(&format!("wrote {} manual pages", want.len() - 1)));
    let run = std::fs::read_to_string(dir.join("esosmc-run.1")).unwrap();
    assert!(
        run.starts_with(".TH esosmc-run 1 "),
        "{}",
        &run[..60.min(run.len())]
    );
    assert!(run.contains("\\-\\-metrics\\-only"));
}

#[test]
fn help_texts_name_files_and_values_as_they_are() {
    let bode = stdout(&esosmc(&["bode", "--help"]));
    assert!(
        bode.contains("DIR/bode_<controller>_<channel>.png and .svg"),
        "{bode}"
    );
    let sweep = stdout(&esosmc(&["sweep", "--help"]));
    let plot = sweep
        .lines()
        .find(|l| l.trim_start().starts_with("--plot"))
        .expect("--plot in sweep --help");
    // A flag: no value.
    assert!(!plot.contains('<'), "{plot}");
}
