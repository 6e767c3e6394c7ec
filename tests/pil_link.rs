//! The processor-in-the-loop link: faults injected on the link (a corrupted
//! frame, a dropped frame, a stalled firmware) are reported with the sample
//! and what happened, in this process (always) and through `esosmc pil` on
//! QEMU (when `qemu-system-arm` and the built firmware are present) over the
//! link users run, semihosting; the emulated firmware's trajectory is the
//! host's `f32` loop's, bit for bit, over semihosting and over the UART.

mod common;

use esosmc::pil::closed_loop::LoopError;
use esosmc::pil::link::{Faulty, InProcess, Injected};
use esosmc::pil::session::{LinkFault, Session};
use esosmc::pil::{deviation, host_f32, host_f64, run_all, Setup};
use esosmc::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const CASE2: &str = include_str!("../scenarios/paper/case2.toml");

/// Case 2 shortened to `seconds`.
fn case2(seconds: f64) -> Scenario {
    let text = CASE2.replace("duration_s = 10.0", &format!("duration_s = {seconds:?}"));
    Scenario::from_toml(&text, "case2.toml").unwrap()
}

/// The first controller of case 2 (1 s) in process, with `fault` injected.
fn faulted(fault: Injected) -> LoopError {
    let s = case2(1.0);
    let link = Faulty {
        inner: InProcess::new(),
        fault,
    };
    let (mut session, _) = Session::open(link, Duration::from_millis(50)).unwrap();
    run_all(&mut session, &s, &Setup::of(&s)).unwrap_err()
}

/// The sample and the fault of a link error.
fn at(e: &LoopError) -> (usize, &LinkFault) {
    match e {
        LoopError::Link { sample, fault, .. } => (*sample, fault),
        other => panic!("not a link fault: {other}"),
    }
}

// One channel: frame 0 configures it, frame k + 1 carries sample k.
#[test]
fn a_corrupted_frame_is_reported_by_the_firmware_at_its_sample() {
    let e = faulted(Injected::Corrupt(101));
    assert_eq!(at(&e), (100, &LinkFault::CorruptedOnTheWay { seq: 101 }));
    assert!(e.to_string().contains("sample 100 (t = 0.100000 s)"), "{e}");
}

#[test]
fn a_dropped_frame_is_reported_missing_by_the_firmware() {
    let e = faulted(Injected::Drop(101));
    let (sample, fault) = at(&e);
    assert_eq!(sample, 100);
    assert!(
        matches!(
            fault,
            LinkFault::Dropped {
                seq: 101,
                expected: 101,
                ..
            }
        ),
        "{fault:?}"
    );
}

#[test]
fn a_stalled_firmware_is_told_from_a_lost_frame() {
    let e = faulted(Injected::Stall(101));
    let (sample, fault) = at(&e);
    assert_eq!(sample, 100);
    assert!(
        matches!(fault, LinkFault::Stalled { seq: 101, .. }),
        "{fault:?}"
    );
}

#[test]
fn the_f32_loop_stays_near_the_f64_loop_and_is_not_it() {
    let s = case2(2.0);
    let setup = Setup::of(&s);
    let f32_runs = host_f32(&s, &setup).unwrap();
    let f64_runs = host_f64(&s, &setup).unwrap();
    for (a, b) in f32_runs.iter().zip(&f64_runs) {
        let d = deviation(&a.recording, b);
        // f32 rounding (ulp 6e-8 near 1) moves the trajectory, a little.
        assert!(!d.identical && d.max_position > 0.0, "{}: {d:?}", a.name);
        assert!(d.max_position < 1e-5, "{}: {d:?}", a.name);
    }
    // The same code twice: the same bits.
    let again = host_f32(&s, &setup).unwrap();
    assert!(deviation(&again[1].recording, &f32_runs[1].recording).identical);
}

/// The emulator and the built firmware, if both are here.
fn emulator() -> Option<PathBuf> {
    let fw = Path::new(env!("CARGO_MANIFEST_DIR")).join(esosmc::pil::qemu::DEFAULT_FIRMWARE);
    let found = esosmc::pil::qemu::find_qemu().is_ok() && fw.is_file();
    // CI sets ESOSMC_REQUIRE_QEMU: there, a missing emulator is a failure.
    if !found && std::env::var_os("ESOSMC_REQUIRE_QEMU").is_some() {
        panic!(
            "ESOSMC_REQUIRE_QEMU is set but qemu-system-arm or {} is missing",
            fw.display()
        );
    }
    if !found {
        eprintln!("SKIPPED: qemu-system-arm or the firmware (cargo build --release in firmware/) is missing");
    }
    found.then_some(fw)
}

fn pil(fw: &Path, scenario: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .arg("pil")
        .arg(scenario)
        .arg("--firmware")
        .arg(fw)
        .args(extra)
        .output()
        .unwrap()
}

fn short_case2_file(dir: &Path) -> PathBuf {
    case2_file(dir, 1.0)
}

/// Case 2 shortened to `seconds`, as a file in `dir`.
fn case2_file(dir: &Path, seconds: f64) -> PathBuf {
    let file = dir.join(format!("case2_{seconds}s.toml"));
    std::fs::write(
        &file,
        CASE2.replace("duration_s = 10.0", &format!("duration_s = {seconds:?}")),
    )
    .unwrap();
    file
}

#[test]
fn on_qemu_both_eso_laws_match_the_host_f32_loop_bit_for_bit() {
    let Some(fw) = emulator() else { return };
    let dir = tempdir("pil_match");
    let out = pil(&fw, &short_case2_file(&dir), &["--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["link"], "semihosting");
    let controllers = doc["controllers"].as_array().unwrap();
    assert_eq!(controllers.len(), 2);
    for c in controllers {
        assert_eq!(c["deviation_from_host_f32"]["identical"], true, "{c}");
        let max = c["instructions"]["update"]["max"].as_u64().unwrap();
        assert!(max > 50 && max <= 150, "{}: {max} instructions", c["name"]);
        assert_eq!(c["instructions"]["updates"], 1001);
    }
    assert!(doc["sizes"]["law_update_code_bytes"].as_u64().unwrap() > 0);
    assert!(doc["worst_stack_bytes"].as_u64().unwrap() > 0);
}

// The UART, a byte per pass of QEMU's main loop, is several times slower:
// a fifth of a second of case 2 shows it carries the same bits.
#[test]
fn on_qemu_over_the_uart_both_eso_laws_match_the_host_f32_loop_bit_for_bit() {
    let Some(fw) = emulator() else { return };
    let dir = tempdir("pil_uart");
    let out = pil(&fw, &case2_file(&dir, 0.2), &["--json", "--link", "uart"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["link"], "uart");
    let controllers = doc["controllers"].as_array().unwrap();
    assert_eq!(controllers.len(), 2);
    for c in controllers {
        assert_eq!(c["deviation_from_host_f32"]["identical"], true, "{c}");
        assert_eq!(c["instructions"]["updates"], 201);
    }
}

#[test]
fn on_qemu_each_link_fault_fails_the_run_naming_the_sample_and_writes_nothing() {
    let Some(fw) = emulator() else { return };
    let dir = tempdir("pil_faults");
    let file = short_case2_file(&dir);
    for (fault, what) in [
        ("corrupt:100", "corrupted (checksum mismatch)"),
        ("drop:100", "was lost on the way"),
        ("stall:100", "the firmware stalled"),
    ] {
        let out_dir = dir.join(fault.replace(':', "_"));
        let out_arg = out_dir.display().to_string();
        let out = pil(&fw, &file, &["--out", &out_arg, "--inject", fault]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{fault}: {err}");
        assert!(
            err.contains("sample 100 (t = 0.100000 s)"),
            "{fault}: {err}"
        );
        assert!(err.contains(what), "{fault}: {err}");
        assert!(!out_dir.exists(), "{fault}: an output was written");
    }
}

/// A fresh folder for one test, under the build's temporary folder.
fn tempdir(name: &str) -> PathBuf {
    common::scratch(name)
}

#[test]
fn without_the_emulator_pil_refuses_before_any_work_naming_the_package() {
    let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
        .args(["pil", "scenarios/paper/case2.toml"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("ESOSMC_QEMU", "/nonexistent/qemu-system-arm")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("apt-get install qemu-system-arm"), "{err}");
}

#[test]
fn a_measured_start_is_refused_before_the_emulator_starts() {
    // The firmware starts every law at zero: a scenario asking otherwise
    // (the robots start their laws from the first measurement) is refused,
    // exit 2, whether or not QEMU is installed.
    let out = common::esosmc(&["pil".as_ref(), "scenarios/robots/ur5.toml".as_ref()]);
    let msg = common::refused(&out, "pil scenarios/robots/ur5.toml");
    assert!(
        msg.contains("key `controller[0].observer_start`: `measured` is not supported"),
        "{msg}"
    );
}
