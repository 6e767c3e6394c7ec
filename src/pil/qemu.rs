//! The firmware on QEMU's emulated STM32F405 (Cortex-M4F): the emulator is
//! started with the firmware as its kernel, `-icount shift=0` (one
//! instruction per nanosecond of virtual time, which the firmware's TIM2
//! counts: its instruction counter) and semihosting on, in a folder of its
//! own as its working directory. The frames go one of two ways
//! ([`Transport`]): through semihosting on two FIFOs in that folder
//! ([`super::fifo`], the default: one system call per frame), or over USART1
//! on the emulator's standard input and output (one byte per pass of QEMU's
//! main loop, several times slower).

use super::link::{Link, LinkError};
use esosmc_link::{Encoded, Frame, FrameReader};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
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

/// How the frames travel between the host and the firmware.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// ARM semihosting on two host FIFOs: a whole frame per system call.
    Semihosting,
    /// USART1 on QEMU's standard input and output: a byte per main-loop
    /// pass.
    Uart,
}

impl Transport {
    /// Every transport, in the order the help lists them.
    pub const ALL: [Transport; 2] = [Transport::Semihosting, Transport::Uart];

    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Transport::Semihosting => "semihosting",
            Transport::Uart => "uart",
        }
    }

    /// The transport named `name`, if any.
    pub fn from_name(name: &str) -> Option<Transport> {
        Transport::ALL.into_iter().find(|t| t.as_str() == name)
    }
}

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
    /// The semihosting link's FIFOs could not be made.
    #[error("the semihosting link's FIFOs: {0} (--link uart does without them)")]
    Fifos(String),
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

/// The FIFO of the host's frames, in QEMU's working directory (the name
/// the firmware opens through semihosting; absent, it uses the UART).
pub const TO_FIRMWARE: &str = "to-firmware";
/// The FIFO of the firmware's frames.
pub const FROM_FIRMWARE: &str = "from-firmware";

/// A running emulator and the firmware's link through it.
pub struct Qemu {
    child: Child,
    wire: Wire,
    pending: VecDeque<u8>,
    reader: FrameReader,
    stray: Vec<u8>,
    /// What the emulator printed on its standard error and, on the
    /// semihosting link, the UART's output.
    printed: Arc<Mutex<Vec<u8>>>,
    /// The emulator's working directory, removed after it.
    _folder: Folder,
}

/// The two ways of [`Transport`], with their ends.
enum Wire {
    #[cfg(target_os = "linux")]
    Semihosting {
        fifos: super::fifo::Fifos,
        /// The UART's input, open and unused.
        _uart: ChildStdin,
    },
    Uart {
        stdin: ChildStdin,
        bytes: Receiver<Vec<u8>>,
    },
}

/// QEMU's working directory: a fresh folder of the temporary directory,
/// removed when dropped with the FIFOs made in it (and nothing else: a file
/// someone else put there keeps it).
struct Folder(PathBuf);

impl Folder {
    fn create() -> std::io::Result<Folder> {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        loop {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let name = format!("esosmc-pil-{}-{n}", std::process::id());
            let folder = std::env::temp_dir().join(name);
            match std::fs::create_dir(&folder) {
                Ok(()) => return Ok(Folder(folder)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }
}

impl Drop for Folder {
    fn drop(&mut self) {
        for name in [TO_FIRMWARE, FROM_FIRMWARE] {
            let _ = std::fs::remove_file(self.0.join(name));
        }
        let _ = std::fs::remove_dir(&self.0);
    }
}

impl Qemu {
    /// Starts `qemu` emulating `machine` with `firmware`, its frames going
    /// by `transport`.
    pub fn start(
        qemu: &Path,
        machine: &str,
        firmware: &Path,
        transport: Transport,
    ) -> Result<Qemu, StartError> {
        if !firmware.is_file() {
            return Err(StartError::NoFirmware(firmware.to_path_buf()));
        }
        // QEMU runs in another folder: the firmware's path must not be
        // relative.
        let firmware = std::fs::canonicalize(firmware)
            .map_err(|_| StartError::NoFirmware(firmware.to_path_buf()))?;
        let spawn_error = |e: std::io::Error| StartError::Spawn {
            program: qemu.display().to_string(),
            error: e.to_string(),
        };
        let fifos_error = |e: std::io::Error| StartError::Fifos(e.to_string());
        let folder = Folder::create().map_err(fifos_error)?;
        let fifos = open_fifos(transport, &folder.0).map_err(fifos_error)?;
        let mut child = Command::new(qemu)
            .args(["-machine", machine, "-nographic", "-monitor", "none"])
            .args(["-serial", "stdio", "-icount", "shift=0"])
            .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
            .arg(&firmware)
            .current_dir(&folder.0)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(spawn_error)?;
        let missing = || spawn_error(std::io::Error::other("no standard streams"));
        let stdin = child.stdin.take().ok_or_else(missing)?;
        let stdout = child.stdout.take().ok_or_else(missing)?;
        let stderr_pipe = child.stderr.take().ok_or_else(missing)?;
        let printed = Arc::new(Mutex::new(Vec::new()));
        let collect = |pipe: Box<dyn Read + Send>, sink: Arc<Mutex<Vec<u8>>>| {
            std::thread::spawn(move || {
                pump(pipe, |chunk| {
                    if let Ok(mut s) = sink.lock() {
                        s.extend_from_slice(chunk);
                    }
                    true
                })
            });
        };
        collect(Box::new(stderr_pipe), Arc::clone(&printed));
        let wire = match fifos {
            #[cfg(target_os = "linux")]
            Some(fifos) => {
                // The UART's output is text (a panic's message before the
                // FIFOs opened).
                collect(Box::new(stdout), Arc::clone(&printed));
                Wire::Semihosting {
                    fifos,
                    _uart: stdin,
                }
            }
            _ => {
                let (tx, bytes) = std::sync::mpsc::channel();
                std::thread::spawn(move || pump(stdout, |chunk| tx.send(chunk.to_vec()).is_ok()));
                Wire::Uart { stdin, bytes }
            }
        };
        Ok(Qemu {
            child,
            wire,
            pending: VecDeque::new(),
            reader: FrameReader::new(),
            stray: Vec::new(),
            printed,
            _folder: folder,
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

    /// The link closed: what the firmware and QEMU printed.
    fn closed(&mut self) -> LinkError {
        let _ = self.child.wait();
        // Let the pumps finish what QEMU printed.
        std::thread::sleep(Duration::from_millis(20));
        let mut text = self.stray_text();
        if let Ok(e) = self.printed.lock() {
            text.push_str(&String::from_utf8_lossy(&e));
        }
        LinkError::Closed(text)
    }

    /// The next bytes from the firmware into `pending`, waiting until
    /// `deadline`: `Ok(false)` if none came in time.
    fn more(&mut self, deadline: Instant) -> Result<bool, LinkError> {
        match &mut self.wire {
            #[cfg(target_os = "linux")]
            Wire::Semihosting { fifos, .. } => {
                use super::fifo::Received;
                let mut buf = [0u8; 4096];
                match fifos.receive(&mut buf, deadline) {
                    Ok(Received::Bytes(n)) => {
                        self.pending.extend(&buf[..n]);
                        Ok(true)
                    }
                    Ok(Received::Nothing) => match self.child.try_wait() {
                        // QEMU exited before the firmware opened its FIFO.
                        Ok(Some(_)) => Err(self.closed()),
                        _ => Ok(false),
                    },
                    Ok(Received::End) => Err(self.closed()),
                    Err(e) => Err(LinkError::Io(e.to_string())),
                }
            }
            Wire::Uart { bytes, .. } => {
                let left = deadline.saturating_duration_since(Instant::now());
                match bytes.recv_timeout(left) {
                    Ok(chunk) => {
                        self.pending.extend(chunk);
                        Ok(true)
                    }
                    Err(RecvTimeoutError::Timeout) => Ok(false),
                    Err(RecvTimeoutError::Disconnected) => Err(self.closed()),
                }
            }
        }
    }
}

/// The semihosting link's FIFOs in `folder` (none for the UART).
#[cfg(target_os = "linux")]
fn open_fifos(transport: Transport, folder: &Path) -> std::io::Result<Option<super::fifo::Fifos>> {
    match transport {
        Transport::Semihosting => super::fifo::Fifos::create_in(folder).map(Some),
        Transport::Uart => Ok(None),
    }
}

/// The semihosting link needs Linux's FIFOs.
#[cfg(not(target_os = "linux"))]
fn open_fifos(
    transport: Transport,
    _folder: &Path,
) -> std::io::Result<Option<std::convert::Infallible>> {
    match transport {
        Transport::Semihosting => Err(std::io::Error::other("they need Linux")),
        Transport::Uart => Ok(None),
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
        let sent = match &mut self.wire {
            #[cfg(target_os = "linux")]
            Wire::Semihosting { fifos, .. } => fifos.send(frame.as_bytes()),
            Wire::Uart { stdin, .. } => stdin
                .write_all(frame.as_bytes())
                .and_then(|()| stdin.flush()),
        };
        sent.map_err(|e| LinkError::Io(e.to_string()))
    }

    fn receive(&mut self, timeout: Duration) -> Result<Frame, LinkError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.frame_in_pending() {
                return f;
            }
            if !self.more(deadline)? {
                return Err(LinkError::Timeout(timeout));
            }
        }
    }

    /// Pauses the emulator (`SIGSTOP`).
    #[cfg(target_os = "linux")]
    fn stall(&mut self) -> Result<(), LinkError> {
        let pid =
            libc::pid_t::try_from(self.child.id()).map_err(|e| LinkError::Io(e.to_string()))?;
        // SAFETY: signals the emulator this link started and still owns.
        if unsafe { libc::kill(pid, libc::SIGSTOP) } != 0 {
            return Err(LinkError::Io(std::io::Error::last_os_error().to_string()));
        }
        // The signal is asynchronous: over semihosting the emulator answers
        // faster than it stops, so wait until every thread has stopped.
        let mut status = 0;
        // SAFETY: waits for a state change of this link's own child; the
        // status is a local.
        let rc = unsafe { libc::waitpid(pid, &mut status, libc::WUNTRACED) };
        if rc == pid && libc::WIFSTOPPED(status) {
            Ok(())
        } else {
            Err(LinkError::Io(format!(
                "the emulator did not stop (waitpid: {rc}, status {status:#x})"
            )))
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
