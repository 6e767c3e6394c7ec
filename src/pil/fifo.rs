//! The semihosting link's two FIFOs (Linux): `to-firmware` and
//! `from-firmware` in QEMU's working directory (a fresh folder,
//! [`super::qemu`]), which the firmware opens through ARM semihosting.
//!
//! The host opens `to-firmware` for reading and writing (so the open never
//! waits for the firmware, and a write never waits: a full FIFO is an
//! error) and `from-firmware` for reading without waiting, then waits for
//! its bytes with `poll`: one system call per frame each way, where the UART
//! takes one main-loop pass of QEMU per byte.

use super::qemu::{FROM_FIRMWARE, TO_FIRMWARE};
use std::ffi::CString;
use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Read, Write};
use std::os::fd::AsRawFd;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};

/// The host's ends of the two FIFOs.
pub struct Fifos {
    to_firmware: File,
    from_firmware: File,
}

/// What one wait for the firmware's bytes gave.
pub enum Received {
    /// This many bytes, in the buffer.
    Bytes(usize),
    /// Nothing within the wait.
    Nothing,
    /// The firmware's end closed (QEMU exited).
    End,
}

impl Fifos {
    /// Makes both FIFOs in `folder` and opens the host's ends.
    pub fn create_in(folder: &Path) -> std::io::Result<Fifos> {
        for name in [TO_FIRMWARE, FROM_FIRMWARE] {
            mkfifo(&folder.join(name))?;
        }
        let to_firmware = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(folder.join(TO_FIRMWARE))?;
        let from_firmware = OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(folder.join(FROM_FIRMWARE))?;
        Ok(Fifos {
            to_firmware,
            from_firmware,
        })
    }

    /// Writes a whole frame (one system call: a frame is shorter than the
    /// FIFO's atomic write); a full FIFO (a firmware that stopped reading)
    /// is an error, not a wait.
    pub fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match self.to_firmware.write(bytes) {
            Ok(n) if n == bytes.len() => Ok(()),
            Ok(n) => Err(std::io::Error::other(format!(
                "the FIFO to the firmware took {n} of {} bytes",
                bytes.len()
            ))),
            Err(e) if e.kind() == ErrorKind::WouldBlock => Err(std::io::Error::other(
                "the FIFO to the firmware is full: the firmware stopped reading",
            )),
            Err(e) => Err(e),
        }
    }

    /// Waits until `deadline` for the firmware's next bytes, into `buf`.
    pub fn receive(&mut self, buf: &mut [u8], deadline: Instant) -> std::io::Result<Received> {
        loop {
            match self.from_firmware.read(buf) {
                // No writer: before the firmware opened its end, and after
                // it closed it. `poll` tells the two apart (POLLHUP only
                // once a writer came and went).
                Ok(0) => {}
                Ok(n) => return Ok(Received::Bytes(n)),
                Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(Received::Nothing);
            }
            match poll_in(&self.from_firmware, left)? {
                Ready::In => continue,
                Ready::Hangup => return Ok(self.drain(buf)),
                Ready::No => continue,
            }
        }
    }

    /// The bytes still in the FIFO after its writer left, else its end.
    fn drain(&mut self, buf: &mut [u8]) -> Received {
        match self.from_firmware.read(buf) {
            Ok(n @ 1..) => Received::Bytes(n),
            _ => Received::End,
        }
    }
}

/// What `poll` said of the firmware's end.
enum Ready {
    /// Bytes to read.
    In,
    /// Its writer left (and no bytes).
    Hangup,
    /// Nothing yet (the wait ended or a signal came).
    No,
}

/// Waits at most `left` for `file` to have bytes or lose its writer.
fn poll_in(file: &File, left: Duration) -> std::io::Result<Ready> {
    let mut fd = libc::pollfd {
        fd: file.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    // Round up: a wait of 0.4 ms must not be a busy loop of 0 ms polls.
    let ms = left.as_micros().div_ceil(1000).min(i32::MAX as u128) as libc::c_int;
    // SAFETY: one valid pollfd, owned here, for the duration of the call.
    let rc = unsafe { libc::poll(&mut fd, 1, ms) };
    if rc < 0 {
        let e = std::io::Error::last_os_error();
        return if e.kind() == ErrorKind::Interrupted {
            Ok(Ready::No)
        } else {
            Err(e)
        };
    }
    Ok(if fd.revents & libc::POLLIN != 0 {
        Ready::In
    } else if fd.revents & libc::POLLHUP != 0 {
        Ready::Hangup
    } else {
        Ready::No
    })
}

fn mkfifo(path: &Path) -> std::io::Result<()> {
    let c = CString::new(path.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: a NUL-terminated path, alive for the call.
    if unsafe { libc::mkfifo(c.as_ptr(), 0o600) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}
