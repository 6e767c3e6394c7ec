//! The firmware's side of the link, free of any hardware: [`Responder`] takes
//! the bytes the host sends, one at a time, and returns each answer frame.
//!
//! * `Configure` builds a channel's law ([`crate::LawSpec::build`]) and zeroes
//!   its state; the answer `Configured` says whether it was built and how
//!   many bytes its state and configuration take.
//! * `Sample` steps the channel's law ([`crate::Law::step`]) and answers
//!   `Output` with the status, `u`, the terms and the instructions of each
//!   half of the update (from [`Probe::instructions`]).
//! * `Ping` answers `Report`: the sequence number it waits for, the deepest
//!   stack so far ([`Probe::stack_bytes`]) and the updates it made.
//!
//! Every frame from the host carries the next sequence number. A corrupted
//! frame ([`Status::Corrupted`]) or a frame after a gap ([`Status::Missing`])
//! is not acted on: the answer holds the channel's last output and names the
//! fault, as the core holds on a refused update ([`Status::LawFault`]).

use crate::frame::{Frame, FrameKind, FrameReader};
use crate::law::{fault_code, Actuator, Law, LawState, Split, Terms};
use crate::message::{Configure, Configured, Encoded, Hello, Output, Report, Sample};

/// The protocol's version, in `Hello`.
pub const VERSION: u8 = 1;
/// The channels a firmware holds.
pub const MAX_CHANNELS: usize = 2;

/// What an `Output` frame says of its sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Updated: `u` is the law's new output.
    Ok = 0,
    /// The core refused the update (the fault code says why); `u` is held.
    LawFault = 1,
    /// A frame arrived corrupted (checksum or kind); `u` is held.
    Corrupted = 2,
    /// A frame arrived after a gap in the sequence numbers; `u` is held.
    Missing = 3,
    /// The sample names a channel that has no law; `u` is 0.
    Unconfigured = 4,
}

impl Status {
    /// The status of byte `b`, if any.
    pub fn from_byte(b: u8) -> Option<Self> {
        Some(match b {
            0 => Status::Ok,
            1 => Status::LawFault,
            2 => Status::Corrupted,
            3 => Status::Missing,
            4 => Status::Unconfigured,
            _ => return None,
        })
    }
}

/// What the firmware measures of itself.
pub trait Probe {
    /// A counter of instructions retired (wrapping).
    fn instructions(&self) -> u32;
    /// The deepest the stack has been so far (bytes).
    fn stack_bytes(&self) -> u32;
}

/// A host's probe: nothing measured.
impl Probe for () {
    fn instructions(&self) -> u32 {
        0
    }
    fn stack_bytes(&self) -> u32 {
        0
    }
}

/// One configured channel.
#[derive(Clone, Copy, Debug)]
struct Channel {
    law: Law,
    dt: f32,
    actuator: Actuator,
    state: LawState,
    /// The input last applied (after the actuator).
    last_u: f32,
}

/// The firmware's protocol state: the frame being read, the channels, the
/// sequence number it expects next.
pub struct Responder<P: Probe> {
    reader: FrameReader,
    channels: [Option<Channel>; MAX_CHANNELS],
    expected: u16,
    updates: u32,
    /// The instructions two back-to-back clock reads take, subtracted from
    /// every measured half.
    clock_cost: u32,
    probe: P,
}

impl<P: Probe> Responder<P> {
    /// A responder with no channel configured, expecting sequence number 0.
    pub fn new(probe: P) -> Self {
        let a = probe.instructions();
        let b = probe.instructions();
        Responder {
            reader: FrameReader::new(),
            channels: [None; MAX_CHANNELS],
            expected: 0,
            updates: 0,
            clock_cost: b.wrapping_sub(a),
            probe,
        }
    }

    /// The `Hello` frame the firmware sends once it can receive; `nops` is
    /// its count of 100 `nop`s ([`Hello::nops`]).
    pub fn hello(&self, nops: u16) -> Encoded {
        Hello {
            version: VERSION,
            channels: MAX_CHANNELS as u8,
            nops,
        }
        .encode()
    }

    /// Takes byte `b`; returns the answer when it completes a frame.
    pub fn push(&mut self, b: u8) -> Option<Encoded> {
        let frame = self.reader.push(b)?;
        let seq = self.expected;
        match frame {
            Err(_) => Some(self.held(Status::Corrupted, seq)),
            Ok(f) if f.seq != seq => {
                // Resynchronise on the frame received, acting on none.
                self.expected = f.seq.wrapping_add(1);
                Some(self.held(Status::Missing, seq))
            }
            Ok(f) => {
                self.expected = seq.wrapping_add(1);
                self.act(&f)
            }
        }
    }

    /// The answer to an intact frame in sequence (none to a frame only the
    /// firmware sends).
    fn act(&mut self, f: &Frame) -> Option<Encoded> {
        match f.kind {
            FrameKind::Configure => Some(self.configure(f)),
            FrameKind::Sample | FrameKind::Setpoint => Some(self.sample(f)),
            FrameKind::Ping => Some(self.report(f.seq)),
            _ => None,
        }
    }

    fn configure(&mut self, f: &Frame) -> Encoded {
        let (channel, spec) = Configure::decode(f);
        let built = spec.and_then(|s| s.build().map(|law| (law, s)));
        let slot = self.channels.get_mut(usize::from(channel));
        let result = match (built, slot) {
            (Ok((law, spec)), Some(slot)) => {
                *slot = Some(Channel {
                    law,
                    dt: spec.dt,
                    actuator: spec.actuator,
                    state: law.zero_state(),
                    last_u: 0.0,
                });
                0
            }
            (Err(e), _) => e.code(),
            (Ok(_), None) => 4,
        };
        Configured {
            channel,
            result,
            state_bytes: core::mem::size_of::<LawState>() as u16,
            law_bytes: core::mem::size_of::<Law>() as u16,
        }
        .encode(f.seq)
    }

    fn sample(&mut self, f: &Frame) -> Encoded {
        let Sample { channel, y, r } = Sample::decode(f);
        let probe = &self.probe;
        let clock = || probe.instructions();
        let expected = self.expected;
        let out = |status: Status, fault: u8, terms: Terms, instructions: [u32; 2]| {
            Output {
                channel,
                status: status as u8,
                fault,
                terms,
                instructions,
                expected,
            }
            .encode(f.seq)
        };
        let Some(Some(c)) = self.channels.get_mut(usize::from(channel)) else {
            return out(Status::Unconfigured, 0, Terms::NAN, [0, 0]);
        };
        let (last, actuator, dt) = (c.last_u, c.actuator, c.dt);
        // Without limits the update is compiled without the actuator's tests.
        let (result, split) = if actuator == Actuator::NONE {
            c.law.step(&mut c.state, y, &r, dt, |u| u, &clock)
        } else {
            let limit = |u| actuator.apply(u, last, dt);
            c.law.step(&mut c.state, y, &r, dt, limit, &clock)
        };
        let counts = halves(&split, self.clock_cost);
        self.updates = self.updates.wrapping_add(1);
        match result {
            Ok(terms) => {
                c.last_u = terms.applied;
                out(Status::Ok, 0, terms, counts)
            }
            Err(fault) => {
                let held = Terms {
                    applied: c.last_u,
                    ..Terms::NAN
                };
                out(Status::LawFault, fault_code(fault), held, counts)
            }
        }
    }

    /// An `Output` of status `status` that holds the last output of channel 0
    /// (the fault concerns the link, not one channel); `seq` is the sequence
    /// number the firmware was waiting for, in both its header and its
    /// `expected` field.
    fn held(&self, status: Status, seq: u16) -> Encoded {
        let applied = self
            .channels
            .first()
            .copied()
            .flatten()
            .map_or(0.0, |c| c.last_u);
        Output {
            channel: 0xFF,
            status: status as u8,
            fault: 0,
            terms: Terms {
                applied,
                ..Terms::NAN
            },
            instructions: [0, 0],
            expected: seq,
        }
        .encode(seq)
    }

    fn report(&self, seq: u16) -> Encoded {
        Report {
            expected: self.expected,
            stack_bytes: self.probe.stack_bytes(),
            updates: self.updates,
        }
        .encode(seq)
    }
}

/// The instructions of the output and of the step, less the clock's own
/// `cost`.
fn halves(s: &Split, cost: u32) -> [u32; 2] {
    [
        s.output_done.wrapping_sub(s.start).saturating_sub(cost),
        s.end.wrapping_sub(s.output_done).saturating_sub(cost),
    ]
}
