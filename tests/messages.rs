//! Error messages that were once unhelpful, each run through the binary: a
//! bare carriage return, an enormous key, two controllers whose CSV columns
//! would collide, and a geometric sweep range whose middle overflowed.

use std::path::Path;
use std::process::Output;

mod common;

use common::{esosmc, refused, scratch, second_order};

fn run(file: &Path) -> Output {
    esosmc(&["run".as_ref(), file.as_os_str()])
}

/// The controller of the scenarios here: ESO-based SMC, `name = "SMC"`.
fn controller() -> String {
    common::smc("SMC")
}

/// A scenario `x` on the second-order plant, 10 ms long, with `controllers`.
fn scenario(controllers: &str) -> String {
    let simulation = "duration_s = 0.01\nstep_s = 1e-4\noutput_step_s = 1e-3";
    second_order("x", simulation, controllers)
}

#[test]
fn a_bare_carriage_return_is_named_with_its_line_and_column() {
    let dir = scratch("cr");
    let file = dir.join("f.toml");
    std::fs::write(&file, "# c\rname = \"x\"\n").unwrap();
    let msg = refused(&run(&file), "bare CR");
    let name = file.display().to_string();
    assert!(msg.starts_with(&format!("{name}:1: column 4: ")), "{msg}");
    assert!(msg.contains("carriage return"), "{msg}");
    assert!(msg.contains("not a line ending"), "{msg}");

    // Further down, inside a table: the line, column and key.
    let text = scenario(&controller()).replace(
        "duration_s = 0.01\n",
        "duration_s = 0.01 # ten ms\r step_s_2 = 1\n",
    );
    std::fs::write(&file, text).unwrap();
    let msg = refused(&run(&file), "CR in a table");
    assert!(
        msg.starts_with(&format!(
            "{name}:3: key `simulation.duration_s`: column 27: "
        )),
        "{msg}"
    );
    // CRLF line endings are line endings.
    let crlf = scenario(&controller()).replace('\n', "\r\n");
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
        scenario(&controller()).replace("[plant]\n", &format!("{key} = 1\n[plant]\n")),
        scenario(&controller()).replace("duration_s = 0.01", &format!("duration_s = \"{key}\"")),
        scenario(&controller().repeat(2)).replace("name = \"SMC\"", &format!("name = \"{key}\"")),
    ] {
        std::fs::write(&file, &text).unwrap();
        let msg = refused(&run(&file), "long key");
        assert!(msg.len() < 600, "{} bytes: {msg:.300}", msg.len());
        assert!(msg.contains("kkkk…"), "{msg}");
    }
    // The same through --set (an argument is at most 128 KiB on Linux).
    let key = "k".repeat(100_000);
    let case1 = common::root().join("scenarios/paper/case1.toml");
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
        let msg = refused(&out, "long key in --set");
        assert!(msg.len() < 600, "{} bytes: {msg:.300}", msg.len());
        assert!(msg.contains("kkkk…"), "{msg}");
    }
}

#[test]
fn controllers_whose_columns_would_collide_are_refused() {
    let dir = scratch("slug");
    let file = dir.join("f.toml");
    let second = controller().replace("name = \"SMC\"", "name = \"eso-smc\"");
    let first = controller().replace("name = \"SMC\"", "name = \"ESO SMC\"");
    std::fs::write(&file, scenario(&format!("{first}{second}"))).unwrap();
    let msg = refused(&run(&file), "colliding names");
    assert!(msg.contains("key `controller[1].name`"), "{msg}");
    for part in ["`ESO SMC`", "`eso-smc`", "column", "controller[0]"] {
        assert!(msg.contains(part), "{part} not in {msg}");
    }
    // A name with no letter or digit names no column.
    let bad = controller().replace("name = \"SMC\"", "name = \"--\"");
    std::fs::write(&file, scenario(&bad)).unwrap();
    let msg = refused(&run(&file), "a name without letters");
    assert!(msg.contains("key `controller[0].name`"), "{msg}");
}

#[test]
fn a_geometric_range_over_many_decades_has_its_middle_at_one() {
    let case1 = common::root().join("scenarios/paper/case1.toml");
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

#[test]
fn a_channel_key_its_kind_does_not_declare_is_refused_naming_the_kind_and_its_keys() {
    let check = |controllers: &str, key: &str, message: &str| {
        let text = scenario(controllers);
        let e = esosmc::scenario::Scenario::from_toml(&text, "f.toml").expect_err(key);
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert_eq!(e.message, message, "{e}");
    };
    // A key of another kind, with the kind's hint.
    check(
        &format!("{}c2 = 1.0\n", controller()),
        "controller[0].channel[0].c2",
        "unknown key `c2`: not a parameter of eso-smc (its surface is PD); its keys are: \
         b0, observer_bandwidth, l, eps_o, k, eps_c, c1",
    );
    // A key of no kind, in the second controller.
    check(
        &format!("{}{}gain = 1.0\n", controller(), common::pidsmc("P")),
        "controller[1].channel[0].gain",
        "unknown key `gain`: not a parameter of eso-pidsmc; its keys are: \
         b0, observer_bandwidth, l, eps_o, k, eps_c, c1, c2",
    );
    // A sliding-mode key on PID.
    let pid = "[[controller]]\nname = \"PID\"\nkind = \"pid\"\n[[controller.channel]]\n\
               kp = 1.0\nki = 0.0\nkd = 0.1\nderivative_filter_s = 0.01\neps_o = 1.0\n";
    check(
        pid,
        "controller[0].channel[0].eps_o",
        "unknown key `eps_o`: not a parameter of pid; its keys are: \
         kp, ki, kd, derivative_filter_s, anti_windup_gain, output_limit",
    );
    // Anything but a table is refused by the document pass.
    let e = esosmc::scenario::Scenario::from_toml(
        &scenario("[[controller]]\nname = \"A\"\nkind = \"pid\"\nchannel = [1]\n"),
        "f.toml",
    )
    .expect_err("a channel that is not a table");
    assert!(e.message.contains("expected a table"), "{e}");
}
