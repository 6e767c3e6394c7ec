//! The byte link to a firmware: the [`Link`] trait, the firmware's
//! [`Responder`] run in this process ([`InProcess`], the host's `f32` loop),
//! and faults injected on the way ([`Faulty`]) for the link's tests. The
//! emulator's link is [`super::qemu::Qemu`].

use esosmc_link::{Encoded, Frame, FrameError, FrameReader, Responder};
use std::collections::VecDeque;
use std::time::Duration;
use thiserror::Error;

/// What went wrong on a link.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum LinkError {
    /// No complete frame arrived in time.
    #[error("no answer within {0:?}")]
    Timeout(Duration),
    /// A frame arrived but its bytes were refused.
    #[error("an answer arrived corrupted: {0}")]
    Corrupted(FrameError),
    /// The other end is gone (the emulator exited), with what it printed
    /// outside frames (a panic's message, QEMU's error).
    #[error("the firmware's link closed{}", text_of(.0))]
    Closed(String),
    /// The operating system refused a read or write.
    #[error("the link failed: {0}")]
    Io(String),
}

fn text_of(text: &str) -> String {
    let t = text.trim();
    if t.is_empty() {
        String::new()
    } else {
        format!(" (it printed: {t})")
    }
}

/// Frames to and from a firmware.
pub trait Link {
    /// Sends a frame.
    fn send(&mut self, frame: &Encoded) -> Result<(), LinkError>;
    /// The next frame received, waiting at most `timeout`.
    fn receive(&mut self, timeout: Duration) -> Result<Frame, LinkError>;
    /// Makes the firmware stop answering, for the stall test (the emulator
    /// is paused; the in-process responder goes silent).
    fn stall(&mut self) -> Result<(), LinkError>;
    /// What the firmware printed outside frames so far (a panic's message).
    fn stray_text(&self) -> String {
        String::new()
    }
}

/// The firmware's [`Responder`] in this process: the host's `f32` loop runs
/// the same code as the firmware, on the host's processor, through the same
/// frames.
pub struct InProcess {
    responder: Responder<()>,
    answers: VecDeque<Encoded>,
    stalled: bool,
}

impl Default for InProcess {
    fn default() -> Self {
        Self::new()
    }
}

impl InProcess {
    /// A fresh responder, its `Hello` waiting to be received.
    pub fn new() -> Self {
        let responder = Responder::new(());
        let hello = responder.hello(0);
        InProcess {
            responder,
            answers: VecDeque::from([hello]),
            stalled: false,
        }
    }
}

impl Link for InProcess {
    fn send(&mut self, frame: &Encoded) -> Result<(), LinkError> {
        if self.stalled {
            return Ok(());
        }
        for &b in frame.as_bytes() {
            if let Some(answer) = self.responder.push(b) {
                self.answers.push_back(answer);
            }
        }
        Ok(())
    }

    fn receive(&mut self, timeout: Duration) -> Result<Frame, LinkError> {
        let Some(answer) = self.answers.pop_front() else {
            return Err(LinkError::Timeout(timeout));
        };
        let mut reader = FrameReader::new();
        for &b in answer.as_bytes() {
            if let Some(frame) = reader.push(b) {
                return frame.map_err(LinkError::Corrupted);
            }
        }
        Err(LinkError::Timeout(timeout))
    }

    fn stall(&mut self) -> Result<(), LinkError> {
        self.stalled = true;
        self.answers.clear();
        Ok(())
    }
}

/// A fault to inject on the link, at the frame of a given sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Injected {
    /// Flip one bit of the frame's payload.
    Corrupt(u16),
    /// Never send the frame.
    Drop(u16),
    /// Stall the firmware just before the frame.
    Stall(u16),
}

/// A link that injects one fault into another.
pub struct Faulty<L> {
    /// The link faulted.
    pub inner: L,
    /// The fault.
    pub fault: Injected,
}

impl<L: Link> Link for Faulty<L> {
    fn send(&mut self, frame: &Encoded) -> Result<(), LinkError> {
        let seq = u16::from_le_bytes([frame.bytes[2], frame.bytes[3]]);
        match self.fault {
            Injected::Corrupt(s) if s == seq => {
                let mut bad = *frame;
                bad.bytes[5] ^= 0x10;
                self.inner.send(&bad)
            }
            Injected::Drop(s) if s == seq => Ok(()),
            Injected::Stall(s) if s == seq => {
                self.inner.stall()?;
                self.inner.send(frame)
            }
            _ => self.inner.send(frame),
        }
    }

    fn receive(&mut self, timeout: Duration) -> Result<Frame, LinkError> {
        self.inner.receive(timeout)
    }

    fn stall(&mut self) -> Result<(), LinkError> {
        self.inner.stall()
    }

    fn stray_text(&self) -> String {
        self.inner.stray_text()
    }
}
