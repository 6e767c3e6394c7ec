//! The payload of every frame kind, encoded and decoded in one place for both
//! ends of the link.

use crate::frame::{encode, Frame, FrameKind, PayloadReader, PayloadWriter};
use crate::frame::{MAX_FRAME, MAX_PAYLOAD};
use crate::law::{Actuator, LawSpec, SpecError, Terms, SPEC_PARAMS};
use esosmc_core::Reference;

/// An encoded frame, ready to send.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Encoded {
    /// The frame's bytes (the first `len`).
    pub bytes: [u8; MAX_FRAME],
    /// Its length.
    pub len: usize,
}

impl Encoded {
    /// The frame's bytes.
    pub fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }
}

/// Encodes the payload `write` writes as a frame of kind `kind`.
fn frame(kind: FrameKind, seq: u16, write: impl FnOnce(&mut PayloadWriter)) -> Encoded {
    let mut p = [0u8; MAX_PAYLOAD];
    write(&mut PayloadWriter::new(&mut p));
    let mut bytes = [0u8; MAX_FRAME];
    let len = encode(kind, seq, &p, &mut bytes);
    Encoded { bytes, len }
}

/// `Hello`: `[version, channels, nops (u16)]`, `nops` the instructions the
/// firmware counted for 100 `nop`s (100 when instructions are counted).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// The protocol version.
    pub version: u8,
    /// The channels the firmware holds.
    pub channels: u8,
    /// The count of 100 `nop`s.
    pub nops: u16,
}

impl Hello {
    /// As a frame.
    pub fn encode(&self) -> Encoded {
        frame(FrameKind::Hello, 0, |w| {
            w.u8(self.version).u8(self.channels).u16(self.nops);
        })
    }
    /// From a frame's payload.
    pub fn decode(f: &Frame) -> Self {
        let mut r = PayloadReader::new(&f.payload);
        Hello {
            version: r.u8(),
            channels: r.u8(),
            nops: r.u16(),
        }
    }
}

/// `Configure`: `[channel, kind, discretisation, 0, Ts, 9 parameters, input
/// limit, rate limit]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Configure {
    /// The channel.
    pub channel: u8,
    /// Its law.
    pub spec: LawSpec,
}

impl Configure {
    /// As a frame.
    pub fn encode(&self, seq: u16) -> Encoded {
        let s = &self.spec;
        frame(FrameKind::Configure, seq, |w| {
            w.u8(self.channel).bytes(&s.bytes()).u8(0).f32(s.dt);
            for p in s.params {
                w.f32(p);
            }
            w.f32(s.actuator.limit).f32(s.actuator.rate);
        })
    }
    /// From a frame's payload: the channel and its law's spec, if valid.
    pub fn decode(f: &Frame) -> (u8, Result<LawSpec, SpecError>) {
        let mut r = PayloadReader::new(&f.payload);
        let channel = r.u8();
        let (kind, disc, _) = (r.u8(), r.u8(), r.u8());
        let dt = r.f32();
        let params: [f32; SPEC_PARAMS] = core::array::from_fn(|_| r.f32());
        let actuator = Actuator {
            limit: r.f32(),
            rate: r.f32(),
        };
        (
            channel,
            LawSpec::from_bytes(kind, disc, dt, params, actuator),
        )
    }
}

/// `Configured`: `[channel, result (0 built, else the error's code), 0, 0,
/// state bytes (u16), law bytes (u16)]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Configured {
    /// The channel.
    pub channel: u8,
    /// 0 when built, else the [`SpecError::code`] (4: no such channel).
    pub result: u8,
    /// The bytes of one channel's state on the firmware.
    pub state_bytes: u16,
    /// The bytes of one channel's law (configuration) on the firmware.
    pub law_bytes: u16,
}

impl Configured {
    /// As a frame.
    pub fn encode(&self, seq: u16) -> Encoded {
        frame(FrameKind::Configured, seq, |w| {
            w.u8(self.channel)
                .u8(self.result)
                .u16(0)
                .u16(self.state_bytes)
                .u16(self.law_bytes);
        })
    }
    /// From a frame's payload.
    pub fn decode(f: &Frame) -> Self {
        let mut r = PayloadReader::new(&f.payload);
        let (channel, result, _) = (r.u8(), r.u8(), r.u16());
        Configured {
            channel,
            result,
            state_bytes: r.u16(),
            law_bytes: r.u16(),
        }
    }
}

/// `Sample`: `[channel, 0, 0, 0, y, r, ṙ, r̈]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The channel.
    pub channel: u8,
    /// The measurement.
    pub y: f32,
    /// The reference.
    pub r: Reference<f32>,
}

impl Sample {
    /// As a frame: `Setpoint` (`[channel, y, r]`) when `ṙ` and `r̈` are both
    /// zero (the bits of `+0.0`), else `Sample` (`[channel, 0, 0, 0, y, r, ṙ,
    /// r̈]`).
    pub fn encode(&self, seq: u16) -> Encoded {
        let at_rest = self.r.dr.to_bits() == 0 && self.r.ddr.to_bits() == 0;
        if at_rest {
            return frame(FrameKind::Setpoint, seq, |w| {
                w.u8(self.channel).f32(self.y).f32(self.r.r);
            });
        }
        frame(FrameKind::Sample, seq, |w| {
            w.u8(self.channel).u8(0).u16(0);
            w.f32(self.y).f32(self.r.r).f32(self.r.dr).f32(self.r.ddr);
        })
    }
    /// From a `Sample` or `Setpoint` frame's payload.
    pub fn decode(f: &Frame) -> Self {
        let mut rd = PayloadReader::new(&f.payload);
        let channel = rd.u8();
        if f.kind == FrameKind::Setpoint {
            let y = rd.f32();
            let r = Reference {
                r: rd.f32(),
                dr: 0.0,
                ddr: 0.0,
            };
            return Sample { channel, y, r };
        }
        let (_, _) = (rd.u8(), rd.u16());
        let y = rd.f32();
        let r = Reference {
            r: rd.f32(),
            dr: rd.f32(),
            ddr: rd.f32(),
        };
        Sample { channel, y, r }
    }
}

/// `Output`: `[channel, status, fault, 0, u, u applied, ŝ, σ, z, x̂1, x̂2, x̂3,
/// instructions of the output (u32), of the step (u32), expected sequence
/// number (u16), 0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// The channel (0xFF when the fault concerns the link).
    pub channel: u8,
    /// The status byte ([`crate::Status`]).
    pub status: u8,
    /// The core's fault code, for [`crate::Status::LawFault`].
    pub fault: u8,
    /// The terms (the applied input held on a fault, the rest NaN).
    pub terms: Terms,
    /// Instructions of the output half and of the step half of the update.
    pub instructions: [u32; 2],
    /// The sequence number the firmware expects next.
    pub expected: u16,
}

impl Output {
    /// As a frame.
    pub fn encode(&self, seq: u16) -> Encoded {
        frame(FrameKind::Output, seq, |w| {
            w.u8(self.channel).u8(self.status).u8(self.fault).u8(0);
            w.f32(self.terms.u).f32(self.terms.applied);
            for v in self.terms.recorded {
                w.f32(v);
            }
            w.u32(self.instructions[0]).u32(self.instructions[1]);
            w.u16(self.expected).u16(0);
        })
    }
    /// From a frame's payload.
    pub fn decode(f: &Frame) -> Self {
        let mut r = PayloadReader::new(&f.payload);
        let (channel, status, fault, _) = (r.u8(), r.u8(), r.u8(), r.u8());
        let (u, applied) = (r.f32(), r.f32());
        let recorded = core::array::from_fn(|_| r.f32());
        let instructions = [r.u32(), r.u32()];
        Output {
            channel,
            status,
            fault,
            terms: Terms {
                u,
                applied,
                recorded,
            },
            instructions,
            expected: r.u16(),
        }
    }
}

/// `Report`: `[expected sequence number (u16), 0, deepest stack (u32),
/// updates (u32)]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Report {
    /// The sequence number the firmware expects next.
    pub expected: u16,
    /// The deepest the stack has been (bytes).
    pub stack_bytes: u32,
    /// The updates made.
    pub updates: u32,
}

impl Report {
    /// As a frame.
    pub fn encode(&self, seq: u16) -> Encoded {
        frame(FrameKind::Report, seq, |w| {
            w.u16(self.expected)
                .u16(0)
                .u32(self.stack_bytes)
                .u32(self.updates);
        })
    }
    /// From a frame's payload.
    pub fn decode(f: &Frame) -> Self {
        let mut r = PayloadReader::new(&f.payload);
        let (expected, _) = (r.u16(), r.u16());
        Report {
            expected,
            stack_bytes: r.u32(),
            updates: r.u32(),
        }
    }
}

/// `Ping`: no payload.
pub fn ping(seq: u16) -> Encoded {
    frame(FrameKind::Ping, seq, |_| {})
}
