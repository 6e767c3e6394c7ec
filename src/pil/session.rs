//! The host's side of the link protocol: sequence numbers, the questions
//! (configure a channel, step it, ping) and what each answer, or its absence,
//! means ([`LinkFault`]).

use super::link::{Link, LinkError};
use esosmc_link::message::ping;
use esosmc_link::{
    Configure, Configured, Frame, FrameKind, Hello, LawSpec, Output, Report, Sample, Status,
};
use std::time::Duration;
use thiserror::Error;

/// What went wrong with one question to the firmware.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum LinkFault {
    /// The firmware received the frame corrupted, held its last output and
    /// said so.
    #[error(
        "the firmware received the frame (sequence {seq}) corrupted (checksum mismatch) \
         and held its last output"
    )]
    CorruptedOnTheWay {
        /// The frame's sequence number.
        seq: u16,
    },
    /// The firmware's answer arrived corrupted.
    #[error("the firmware's answer to frame {seq} arrived corrupted: {error}")]
    CorruptedAnswer {
        /// The frame's sequence number.
        seq: u16,
        /// What the reader refused.
        error: String,
    },
    /// The frame never reached the firmware: it answered a later ping by
    /// reporting the gap.
    #[error(
        "the frame (sequence {seq}) was lost on the way: no answer within {timeout:?}, \
         and the firmware, still alive, reported frame {expected} missing when the next \
         frame came (it held its last output)"
    )]
    Dropped {
        /// The lost frame's sequence number.
        seq: u16,
        /// The frame the firmware was waiting for.
        expected: u16,
        /// The wait.
        timeout: Duration,
    },
    /// The firmware received the frame but its answer never came back.
    #[error(
        "no answer to frame {seq} within {timeout:?}, though the firmware, still \
         alive, had received it (it now waits for frame {expected}): the answer was lost"
    )]
    AnswerLost {
        /// The frame's sequence number.
        seq: u16,
        /// The frame the firmware waits for.
        expected: u16,
        /// The wait.
        timeout: Duration,
    },
    /// The firmware answers nothing at all.
    #[error(
        "the firmware stalled: no answer to frame {seq} within {timeout:?}, nor to a \
         ping after it{stray}"
    )]
    Stalled {
        /// The frame's sequence number.
        seq: u16,
        /// The wait.
        timeout: Duration,
        /// What it printed outside frames, if anything (a panic).
        stray: String,
    },
    /// An answer of the wrong kind or sequence number.
    #[error("the firmware answered frame {seq} with {what}")]
    Unexpected {
        /// The frame's sequence number.
        seq: u16,
        /// What came instead.
        what: String,
    },
    /// The firmware refused a channel's law.
    #[error("the firmware refused the law of channel {channel} (code {code})")]
    Refused {
        /// The channel.
        channel: u8,
        /// Its error code.
        code: u8,
    },
    /// The link itself failed (the emulator exited, a pipe broke).
    #[error("{0}")]
    Link(LinkError),
}

/// A conversation with one firmware.
pub struct Session<L> {
    link: L,
    seq: u16,
    timeout: Duration,
}

impl<L: Link> Session<L> {
    /// Waits for the firmware's `Hello` on `link`; every answer after is
    /// awaited at most `timeout`.
    pub fn open(mut link: L, timeout: Duration) -> Result<(Self, Hello), LinkFault> {
        let f = link.receive(timeout.max(Duration::from_secs(5)));
        let f = f.map_err(|e| match e {
            LinkError::Timeout(timeout) => LinkFault::Stalled {
                seq: 0,
                timeout,
                stray: stray(&link),
            },
            e => LinkFault::Link(e),
        })?;
        if f.kind != FrameKind::Hello {
            return Err(unexpected(0, &f));
        }
        let session = Session {
            link,
            seq: 0,
            timeout,
        };
        Ok((session, Hello::decode(&f)))
    }

    /// The link, for the fault tests.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// Builds channel `channel`'s law `spec` on the firmware (its state
    /// zeroed).
    pub fn configure(&mut self, channel: u8, spec: LawSpec) -> Result<Configured, LinkFault> {
        let f = self.ask(|seq| Configure { channel, spec }.encode(seq))?;
        if f.kind != FrameKind::Configured {
            return Err(unexpected(f.seq, &f));
        }
        let c = Configured::decode(&f);
        if c.result != 0 {
            return Err(LinkFault::Refused {
                channel,
                code: c.result,
            });
        }
        Ok(c)
    }

    /// One update of channel `sample.channel`.
    pub fn sample(&mut self, sample: Sample) -> Result<Output, LinkFault> {
        let f = self.ask(|seq| sample.encode(seq))?;
        if f.kind != FrameKind::Output {
            return Err(unexpected(f.seq, &f));
        }
        let out = Output::decode(&f);
        match Status::from_byte(out.status) {
            Some(Status::Ok | Status::LawFault) => Ok(out),
            Some(Status::Corrupted) => Err(LinkFault::CorruptedOnTheWay { seq: f.seq }),
            _ => Err(LinkFault::Unexpected {
                seq: f.seq,
                what: format!("status {}", out.status),
            }),
        }
    }

    /// The firmware's report (its deepest stack, its updates).
    pub fn report(&mut self) -> Result<Report, LinkFault> {
        let f = self.ask(ping)?;
        if f.kind != FrameKind::Report {
            return Err(unexpected(f.seq, &f));
        }
        Ok(Report::decode(&f))
    }

    /// Sends the frame `make` builds for the next sequence number and
    /// returns its answer; without one, pings to tell a lost frame, a lost
    /// answer and a stalled firmware apart.
    fn ask(&mut self, make: impl FnOnce(u16) -> esosmc_link::Encoded) -> Result<Frame, LinkFault> {
        let seq = self.next_seq();
        self.link.send(&make(seq)).map_err(LinkFault::Link)?;
        match self.link.receive(self.timeout) {
            Ok(f) => Ok(f),
            Err(LinkError::Corrupted(e)) => Err(LinkFault::CorruptedAnswer {
                seq,
                error: e.to_string(),
            }),
            Err(LinkError::Timeout(_)) => Err(self.diagnose(seq)),
            Err(e) => Err(LinkFault::Link(e)),
        }
    }

    /// Why frame `seq` had no answer: pings the firmware.
    fn diagnose(&mut self, seq: u16) -> LinkFault {
        let timeout = self.timeout;
        let probe = self.next_seq();
        if let Err(e) = self.link.send(&ping(probe)) {
            return LinkFault::Link(e);
        }
        match self.link.receive(timeout) {
            Ok(f) if f.kind == FrameKind::Output => {
                let out = Output::decode(&f);
                if out.status == Status::Missing as u8 {
                    LinkFault::Dropped {
                        seq,
                        expected: out.expected,
                        timeout,
                    }
                } else {
                    unexpected(seq, &f)
                }
            }
            Ok(f) if f.kind == FrameKind::Report => LinkFault::AnswerLost {
                seq,
                expected: Report::decode(&f).expected,
                timeout,
            },
            Ok(f) => unexpected(seq, &f),
            Err(LinkError::Timeout(_)) => LinkFault::Stalled {
                seq,
                timeout,
                stray: stray(&self.link),
            },
            Err(e) => LinkFault::Link(e),
        }
    }

    fn next_seq(&mut self) -> u16 {
        let s = self.seq;
        self.seq = self.seq.wrapping_add(1);
        s
    }
}

fn unexpected(seq: u16, f: &Frame) -> LinkFault {
    LinkFault::Unexpected {
        seq,
        what: format!("a {:?} frame (sequence {})", f.kind, f.seq),
    }
}

fn stray(link: &impl Link) -> String {
    let t = link.stray_text();
    let t = t.trim();
    if t.is_empty() {
        String::new()
    } else {
        format!(" (it printed: {t})")
    }
}
