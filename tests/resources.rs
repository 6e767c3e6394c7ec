//! What a run may cost, whatever its input: input files have a size limit
//! (checked before they are read whole), a piecewise signal of a million
//! pieces runs in seconds, and no value of the environment makes the binary
//! panic.

use esosmc::model::signal::Signal;
use esosmc::scenario::{Scenario, MAX_INPUT_BYTES};
use esosmc::sim::simulate::{run_all, Keep};
use std::io::Write;
use std::process::Command;
use std::time::Duration;

mod common;

use common::{esosmc_within, refused, scratch, second_order, smc, BIN};

/// A one-controller scenario on the second-order plant with `disturbance`
/// (TOML lines of a `[[disturbance]]` table) over `duration` s.
fn scenario_text(duration: f64, disturbance: &str) -> String {
    second_order(
        "resources",
        &format!("duration_s = {duration:?}\nstep_s = 1e-5\noutput_step_s = 1e-3"),
        &format!("[[disturbance]]\n{disturbance}\n{}", smc("SMC")),
    )
}

#[test]
fn a_file_beyond_the_size_limit_is_refused_before_it_is_read() {
    assert_eq!(MAX_INPUT_BYTES, 16 << 20);
    let dir = scratch("big");
    // 200 MB, sparse: a valid first line and then zeros.
    let file = dir.join("big.toml");
    let mut f = std::fs::File::create(&file).unwrap();
    f.write_all(b"name = \"big\"\n").unwrap();
    f.set_len(200 << 20).unwrap();
    drop(f);
    let name = file.to_str().unwrap();
    for args in [
        vec!["run", name],
        vec!["bode", name],
        vec!["study", name],
        vec!["sweep", name, "--set", "name=x"],
    ] {
        let out = esosmc_within(&args, &[], Duration::from_secs(60));
        let err = refused(&out, args[0]);
        assert!(err.contains(name), "{err}");
        assert!(err.contains("209715200 bytes"), "{err}");
        assert!(err.contains("more than the 16 MiB"), "{err}");
    }
    // At the limit itself the file is read (and refused for what it says: a
    // long comment and no table).
    let at = dir.join("at.toml");
    let head = b"name = \"at\"\n#";
    let mut text = head.to_vec();
    text.resize(MAX_INPUT_BYTES as usize - 1, b'x');
    text.push(b'\n');
    std::fs::write(&at, &text).unwrap();
    let out = esosmc_within(&["run", at.to_str().unwrap()], &[], Duration::from_secs(60));
    let err = refused(&out, "at the limit");
    assert!(!err.contains("MiB"), "{err}");
}

/// A file whose size the file system does not tell (a device, a pipe) is read
/// only up to the limit.
#[cfg(target_os = "linux")]
#[test]
fn an_endless_input_is_read_only_up_to_the_limit() {
    let out = esosmc_within(&["run", "/dev/zero"], &[], Duration::from_secs(60));
    let err = refused(&out, "/dev/zero");
    assert!(err.contains("more than the 16 MiB"), "{err}");
}

/// `n` pieces alternating 0 and 1 on `(0, duration)` as TOML lines.
fn piecewise_toml(n: usize, duration: f64) -> String {
    let breaks: Vec<String> = (1..n)
        .map(|i| format!("{:?}", i as f64 * duration / n as f64))
        .collect();
    let pieces: Vec<String> = (0..n)
        .map(|i| format!("{{kind=\"constant\",value={}}}", i % 2))
        .collect();
    format!(
        "kind = \"piecewise\"\nbreaks_s = [{}]\npieces = [{}]",
        breaks.join(","),
        pieces.join(",")
    )
}

/// 200 000 pieces through the binary: once a linear scan per evaluation (and
/// per jump), minutes; now well under a second of simulation.
#[test]
fn a_piecewise_signal_of_many_pieces_runs_through_the_binary() {
    let dir = scratch("pieces");
    let file = dir.join("pieces.toml");
    std::fs::write(&file, scenario_text(1.0, &piecewise_toml(200_000, 1.0))).unwrap();
    assert!(std::fs::metadata(&file).unwrap().len() < MAX_INPUT_BYTES);
    for extra in [&[][..], &["--tracking-only"]] {
        let mut args = vec!["run", file.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = esosmc_within(&args, &[], Duration::from_secs(60));
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("SMC"));
    }
    let adaptive = dir.join("pieces-dopri5.toml");
    let text = std::fs::read_to_string(&file).unwrap().replace(
        "output_step_s = 1e-3",
        "output_step_s = 1e-3\nintegrator = \"dopri5\"",
    );
    std::fs::write(&adaptive, text).unwrap();
    let out = esosmc_within(
        &["run", adaptive.to_str().unwrap(), "--tracking-only"],
        &[],
        Duration::from_secs(60),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A million pieces (a file of 40 MB, beyond the input limit, so built in
/// code): evaluation by binary search, every jump landed on in one pass.
#[test]
fn a_piecewise_signal_of_a_million_pieces_runs_in_seconds() {
    let mut s = Scenario::from_toml(
        &scenario_text(1.0, "kind = \"constant\"\nvalue = 0.0"),
        "million.toml",
    )
    .unwrap();
    let n = 1_000_000;
    let breaks: Vec<f64> = (1..n).map(|i| i as f64 * 1.0 / n as f64).collect();
    let pieces: Vec<Signal> = (0..n)
        .map(|i| Signal::Constant {
            value: (i % 2) as f64,
        })
        .collect();
    let signal = Signal::Piecewise {
        breaks: breaks.clone(),
        pieces,
    };
    // The piece that holds each time, against a linear scan, at breaks and
    // between them.
    for &t in &[0.0, 0.5e-6, 1e-6, 0.25, 0.999_999, 1.0, 2.0] {
        let i = breaks.iter().take_while(|&&b| t >= b).count();
        assert_eq!(signal.value(t), (i % 2) as f64, "t = {t}");
        assert_eq!(signal.eval(t), [(i % 2) as f64, 0.0, 0.0], "t = {t}");
    }
    s.disturbances[0] = signal;
    // In a thread, so that a run that takes minutes fails the test instead
    // of holding it.
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(run_all(&s, Keep::MetricsOnly).map(|r| r[0].metrics[0].samples));
    });
    let samples = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("a million pieces still running after 120 s")
        .expect("the run succeeds");
    assert_eq!(samples, 1001);
}

#[test]
fn no_thread_count_in_the_environment_panics() {
    let dir = scratch("threads");
    let file = dir.join("short.toml");
    std::fs::write(
        &file,
        scenario_text(0.01, "kind = \"constant\"\nvalue = 0.0"),
    )
    .unwrap();
    let file = file.to_str().unwrap();
    // Two controllers and 60 000 steps: this run starts the thread pool.
    let parallel = dir.join("parallel.toml");
    let two = format!(
        "[[disturbance]]\nkind = \"constant\"\nvalue = 0.0\n{}{}",
        smc("SMC"),
        smc("SMC too")
    );
    let timing = "duration_s = 0.3\nstep_s = 1e-5\noutput_step_s = 1e-3";
    std::fs::write(&parallel, second_order("resources", timing, &two)).unwrap();
    let parallel = parallel.to_str().unwrap();
    // Accepted: a whole number (clamped to what the machine can run, however
    // many digits), or empty / 0 for the default.
    let values = [
        "1",
        "2",
        "100000",
        "18446744073709551615",
        "18446744073709551616",
        "0",
        "",
    ];
    for (file, value) in [file, parallel]
        .into_iter()
        .flat_map(|f| values.map(|v| (f, v)))
    {
        let out = esosmc_within(
            &["run", file],
            &[("RAYON_NUM_THREADS", value)],
            Duration::from_secs(60),
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(0),
            "RAYON_NUM_THREADS={value:?}: {err}"
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("SMC"));
    }
    // Refused with a message naming the variable.
    for value in ["abc", "-1", "+2", "1.5", " 2"] {
        let out = esosmc_within(
            &["run", file],
            &[("RAYON_NUM_THREADS", value)],
            Duration::from_secs(60),
        );
        let err = refused(&out, value);
        assert!(err.contains("RAYON_NUM_THREADS"), "{value:?}: {err}");
        assert!(err.contains("whole number"), "{value:?}: {err}");
    }
    // Not Unicode.
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let out = Command::new(BIN)
            .args(["run", file])
            .env("RAYON_NUM_THREADS", std::ffi::OsStr::from_bytes(b"\xff2"))
            .output()
            .expect("the binary runs");
        let err = refused(&out, "not Unicode");
        assert!(
            err.contains("RAYON_NUM_THREADS: not valid Unicode"),
            "{err}"
        );
    }
}
