//! The firmware on QEMU's emulated STM32F405 (Cortex-M4F): the emulator is
//! started with the firmware as its kernel, USART1 on its standard input and
//! output, and `-icount shift=0` (one instruction per nanosecond of virtual
//! time, which the firmware's TIM2 counts: its instruction counter).

use super::link::{Link, LinkError};
use esosmc_link::{Encoded, Frame, FrameReader};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use thiserror::Error;

/// The emulator's program, unless `ESOSMC_QEMU` names another.
pub const QEMU: &str = "qemu-system-arm";
/// The machine emulated unless `--machine` names another: the Netduino Plus 2
/// (STM32F405, Cortex-M4F with its single-precision FPU).
pub const DEFAULT_MACHINE: &str = "netduinoplus2";
/// Where `cargo build --release` in `firmware/` puts the firmware.
pub const DEFAULT_FIRMWARE: &str = "firmware/target/thumbv7em-none-eabihf/release/esosmc-firmware";

/// Why the emulator could not be started (bad input: exit 2).
#[derive(Debug, Error)]
pub enum StartError {
    /// The emulator is not installed.
    #[error(
        "{0} not found on PATH (nor ESOSMC_QEMU): install it (Debian/Ubuntu: \
         apt-get install qemu-system-arm)"
    )]
    NotFound(String),
    /// The firmware was not built.
    #[error(
        "firmware {0}: not found: build it with `cargo build --release` in firmware/ \
         (needs `rustup target add thumbv7em-none-eabihf`), or name it with --firmware"
    )]
    NoFirmware(PathBuf),
    /// The emulator would not start.
    #[error("{program}: cannot start: {error}")]
    Spawn {
        /// The program.
        program: String,
        /// Why.
        error: String,
    },
}

/// The emulator's program: `ESOSMC_QEMU`, else [`QEMU`] found on `PATH`.
pub fn find_qemu() -> Result<PathBuf, StartError> {
    if let Some(p) = std::env::var_os("ESOSMC_QEMU") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(StartError::NotFound(p.display().to_string()))
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|d| d.join(QEMU))
        .find(|p| p.is_file())
        .ok_or_else(|| StartError::NotFound(QEMU.to_string()))
}

/// A running emulator and the firmware's link through it.
pub struct Qemu {
    child: Child,
    stdin: ChildStdin,
    bytes: Receiver<Vec<u8>>,
    pending: VecDeque<u8>,
    reader: FrameReader,
    stray: Vec<u8>,
    stderr: Arc<Mutex<Vec<u8>>>,
}

impl Qemu {
    /// Starts `qemu` emulating `machine` with `firmware`.
    pub fn start(qemu: &Path, machine: &str, firmware: &Path) -> Result<Qemu, StartError> {
        if !firmware.is_file() {
            return Err(StartError::NoFirmware(firmware.to_path_buf()));
        }
        let spawn_error = |e: std::io::Error| StartError::Spawn {
            program: qemu.display().to_string(),
            error: e.to_string(),
        };
        let mut child = Command::new(qemu)
            .args(["-machine", machine, "-nographic", "-monitor", "none"])
            .args(["-serial", "stdio", "-icount", "shift=0", "-kernel"])
            .arg(firmware)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(spawn_error)?;
        let missing = || spawn_error(std::io::Error::other("no standard streams"));
        let stdin = child.stdin.take().ok_or_else(missing)?;
        let stdout = child.stdout.take().ok_or_else(missing)?;
        let stderr_pipe = child.stderr.take().ok_or_else(missing)?;
        let (tx, bytes) = std::sync::mpsc::channel();
        std::thread::spawn(move || pump(stdout, |chunk| tx.send(chunk.to_vec()).is_ok()));
        let stderr = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&stderr);
        std::thread::spawn(move || {
            pump(stderr_pipe, |chunk| {
                if let Ok(mut s) = sink.lock() {
                    s.extend_from_slice(chunk);
                }
                true
            })
        });
        Ok(Qemu {
            child,
            stdin,
            bytes,
            pending: VecDeque::new(),
            reader: FrameReader::new(),
            stray: Vec::new(),
            stderr,
        })
    }

    /// The first frame in the bytes received so far, if complete.
    fn frame_in_pending(&mut self) -> Option<Result<Frame, LinkError>> {
        while let Some(b) = self.pending.pop_front() {
            if self.reader.is_idle() && b != esosmc_link::frame::SYNC {
                self.stray.push(b);
                continue;
            }
            if let Some(f) = self.reader.push(b) {
                return Some(f.map_err(LinkError::Corrupted));
            }
        }
        None
    }
}

/// Reads `from` in chunks until it ends, handing each to `to` (which says
/// whether to go on).
fn pump(mut from: impl Read, mut to: impl FnMut(&[u8]) -> bool) {
    let mut buf = [0u8; 4096];
    while let Ok(n @ 1..) = from.read(&mut buf) {
        if !to(&buf[..n]) {
            break;
        }
    }
}

impl Link for Qemu {
    fn send(&mut self, frame: &Encoded) -> Result<(), LinkError> {
        self.stdin
            .write_all(frame.as_bytes())
            .and_then(|()| self.stdin.flush())
            .map_err(|e| LinkError::Io(e.to_string()))
    }

    fn receive(&mut self, timeout: Duration) -> Result<Frame, LinkError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.frame_in_pending() {
                return f;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.bytes.recv_timeout(left) {
                Ok(chunk) => self.pending.extend(chunk),
                Err(RecvTimeoutError::Timeout) => return Err(LinkError::Timeout(timeout)),
                Err(RecvTimeoutError::Disconnected) => {
                    // Let the stderr pump finish what QEMU printed.
                    let _ = self.child.wait();
                    std::thread::sleep(Duration::from_millis(20));
                    let mut text = self.stray_text();
                    if let Ok(e) = self.stderr.lock() {
                        text.push_str(&String::from_utf8_lossy(&e));
                    }
                    return Err(LinkError::Closed(text));
                }
            }
        }
    }

    /// Pauses the emulator (`SIGSTOP`).
    #[cfg(target_os = "linux")]
    fn stall(&mut self) -> Result<(), LinkError> {
        let pid =
            libc::pid_t::try_from(self.child.id()).map_err(|e| LinkError::Io(e.to_string()))?;
        // SAFETY: signals the emulator this link started and still owns.
        let rc = unsafe { libc::kill(pid, libc::SIGSTOP) };
        if rc == 0 {
            Ok(())
        } else {
            Err(LinkError::Io(std::io::Error::last_os_error().to_string()))
        }
    }

    /// Pausing the emulator needs Linux's signals.
    #[cfg(not(target_os = "linux"))]
    fn stall(&mut self) -> Result<(), LinkError> {
        Err(LinkError::Io("pausing the emulator needs Linux".into()))
    }

    fn stray_text(&self) -> String {
        String::from_utf8_lossy(&self.stray).into_owned()
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
