//! Error messages that were once unhelpful, each run through the binary: a
//! bare carriage return, an enormous key, two controllers whose CSV columns
//! would collide, and a geometric sweep range whose middle overflowed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_esosmc");

fn esosmc(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("messages-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Exit code 2, nothing on stdout, one line on stderr: the message.
fn refused(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "exit code; stderr: {stderr:.300}"
    );
    assert!(out.stdout.is_empty(), "stdout not empty");
    assert_eq!(stderr.matches('\n').count(), 1, "one line: {stderr:.300}");
    stderr
        .strip_prefix("esosmc: error: ")
        .unwrap_or_else(|| panic!("no prefix: {stderr:.300}"))
        .trim_end()
        .to_string()
}

fn run(file: &Path) -> Output {
    esosmc(&["run".as_ref(), file.as_os_str()])
}

const CONTROLLER: &str = r#"
[[controller]]
name = "SMC"
kind = "eso-smc"
[[controller.channel]]
b0 = 1.0
observer_bandwidth = 15.0
eps_o = 1.0
k = 50.0
eps_c = 1.0
c1 = 5.0
"#;

fn scenario(head: &str, controllers: &str) -> String {
    format!(
        "{head}\n[simulation]\nduration_s = 0.01\nstep_s = 1e-4\noutput_step_s = 1e-3\n\
         [plant]\nkind = \"second-order\"\ninput_gain = 1.0\n\
         [[reference]]\nkind = \"constant\"\nvalue = 1.0\n{controllers}"
    )
}

#[test]
fn a_bare_carriage_return_is_named_with_its_line_and_column() {
    let dir = scratch("cr");
    let file = dir.join("f.toml");
    std::fs::write(&file, "# c\rname = \"x\"\n").unwrap();
    let msg = refused(&run(&file));
    let name = file.display().to_string();
    assert!(msg.starts_with(&format!("{name}:1: column 4: ")), "{msg}");
    assert!(msg.contains("carriage return"), "{msg}");
    assert!(msg.contains("not a line ending"), "{msg}");

    // Further down, inside a table: the line, column and key.
    let text = scenario("name = \"x\"", CONTROLLER).replace(
        "duration_s = 0.01\n",
        "duration_s = 0.01 # ten ms\r step_s_2 = 1\n",
    );
    std::fs::write(&file, text).unwrap();
    let msg = refused(&run(&file));
    assert!(
        msg.starts_with(&format!(
            "{name}:3: key `simulation.duration_s`: column 27: "
        )),
        "{msg}"
    );
    // CRLF line endings are line endings.
    let crlf = scenario("name = \"x\"", CONTROLLER).replace('\n', "\r\n");
    std::fs::write(&file, crlf).unwrap();
    let out = run(&file);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_enormous_key_is_echoed_cut_short() {
    let dir = scratch("long-key");
    // Up to 8 MB (twice in the last file, under the 16 MiB input limit).
    let key = "k".repeat(8_000_000);
    let file = dir.join("f.toml");
    for text in [
        format!("{key} = 1\n"),
        scenario("name = \"x\"", CONTROLLER).replace("[plant]\n", &format!("{key} = 1\n[plant]\n")),
        scenario("name = \"x\"", CONTROLLER)
            .replace("duration_s = 0.01", &format!("duration_s = \"{key}\"")),
        scenario("name = \"x\"", &format!("{CONTROLLER}{CONTROLLER}"))
            .replace("name = \"SMC\"", &format!("name = \"{key}\"")),
    ] {
        std::fs::write(&file, &text).unwrap();
        let msg = refused(&run(&file));
        assert!(msg.len() < 600, "{} bytes: {msg:.300}", msg.len());
        assert!(msg.contains("kkkk…"), "{msg}");
    }
    // The same through --set (an argument is at most 128 KiB on Linux).
    let key = "k".repeat(100_000);
    let case1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/case1.toml");
    for set in [
        format!("{key}=1"),
        format!("simulation.{key}=1"),
        format!("simulation.duration_s={key}"),
    ] {
        let out = esosmc(&[
            "sweep".as_ref(),
            case1.as_os_str(),
            "--set".as_ref(),
            set.as_ref(),
        ]);
        let msg = refused(&out);
        assert!(msg.len() < 600, "{} bytes: {msg:.300}", msg.len());
        assert!(msg.contains("kkkk…"), "{msg}");
    }
}

#[test]
fn controllers_whose_columns_would_collide_are_refused() {
    let dir = scratch("slug");
    let file = dir.join("f.toml");
    let second = CONTROLLER.replace("name = \"SMC\"", "name = \"eso-smc\"");
    let first = CONTROLLER.replace("name = \"SMC\"", "name = \"ESO SMC\"");
    std::fs::write(&file, scenario("name = \"x\"", &format!("{first}{second}"))).unwrap();
    let msg = refused(&run(&file));
    assert!(msg.contains("key `controller[1].name`"), "{msg}");
    for part in ["`ESO SMC`", "`eso-smc`", "column", "controller[0]"] {
        assert!(msg.contains(part), "{part} not in {msg}");
    }
    // A name with no letter or digit names no column.
    let bad = CONTROLLER.replace("name = \"SMC\"", "name = \"--\"");
    std::fs::write(&file, scenario("name = \"x\"", &bad)).unwrap();
    let msg = refused(&run(&file));
    assert!(msg.contains("key `controller[0].name`"), "{msg}");
}

#[test]
fn a_geometric_range_over_many_decades_has_its_middle_at_one() {
    let case1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/case1.toml");
    let out = esosmc(&[
        "sweep".as_ref(),
        case1.as_os_str(),
        "--set".as_ref(),
        "controller[*].channel[0].eps_c=1e-170:1e170:3:log".as_ref(),
        "--set".as_ref(),
        "simulation.duration_s=0.01".as_ref(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr:.500}");
    let csv = String::from_utf8_lossy(&out.stdout);
    let values: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(values.len(), 6, "{csv}");
    assert!(!csv.contains("inf"), "{csv}");
    let middle: f64 = values[2].parse().unwrap();
    assert!((middle - 1.0).abs() <= f64::EPSILON, "middle {middle}");
    assert_eq!(values[0].parse::<f64>().unwrap(), 1e-170);
    assert_eq!(values[4].parse::<f64>().unwrap(), 1e170);
}
