//! `esosmc-link`: the processor-in-the-loop link between the host (`esosmc pil`)
//! and the firmware (`firmware/`), written once for both ends.
//!
//! * [`frame`]: fixed binary frames, each with a sequence number and a
//!   CRC-16 checksum, and a byte-by-byte reader that refuses a corrupted one.
//! * [`law`]: a law's parameters as they travel ([`LawSpec`]), and the `f32`
//!   law built from them with the core's own constructors ([`Law`]), stepped
//!   exactly as the core's discrete face steps it.
//! * [`responder`]: what the firmware does with each frame ([`Responder`]):
//!   configure a channel, step its law, answer with `u` and the terms; a
//!   corrupted or missing frame makes it hold the last output and say so.
//!
//! The host runs the same [`Responder`] in its own process for the `f32`
//! reference loop, so the emulated microcontroller and the host differ only in
//! the processor that executes the code.
#![no_std]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable
    )
)]

#[cfg(test)]
extern crate std;

pub mod frame;
pub mod law;
pub mod message;
pub mod responder;

pub use frame::{crc16, Frame, FrameError, FrameKind, FrameReader, MAX_FRAME};
pub use law::{Actuator, Discretisation, Law, LawKind, LawSpec, LawState, Split, Terms};
pub use message::{Configure, Configured, Encoded, Hello, Output, Report, Sample};
pub use responder::{Probe, Responder, Status, MAX_CHANNELS};
