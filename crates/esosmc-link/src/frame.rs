//! Fixed binary frames with a sequence number and a checksum.
//!
//! Every frame is laid out as
//!
//! ```text
//! byte   0        1      2..4         4..4+P     4+P..6+P
//!        SYNC     kind   seq (u16 LE) payload    CRC-16 (u16 LE) of bytes 1..4+P
//! ```
//!
//! The payload length `P` is fixed by the kind ([`FrameKind::payload_len`]), so
//! a frame never says how long it is and a corrupted length cannot make the
//! reader wait for bytes that never come. Numbers are little-endian; reals are
//! IEEE-754 `f32`. The checksum is CRC-16/CCITT-FALSE ([`crc16`]).

/// The first byte of every frame.
pub const SYNC: u8 = 0xA5;
/// The longest payload of any kind.
pub const MAX_PAYLOAD: usize = 52;
/// The longest frame: header, payload, checksum.
pub const MAX_FRAME: usize = 4 + MAX_PAYLOAD + 2;

/// What a frame carries; its payload length is fixed by its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// Firmware → host, once at boot: ready to receive (protocol version,
    /// channels).
    Hello = 1,
    /// Host → firmware: a channel's law ([`crate::LawSpec`]).
    Configure = 2,
    /// Firmware → host: the channel's law was built, or why not.
    Configured = 3,
    /// Host → firmware: one sample of one channel (`y`, `r`, `ṙ`, `r̈`).
    Sample = 4,
    /// Host → firmware: one sample of one channel whose reference is at rest
    /// (`y`, `r`; `ṙ = r̈ = 0`): the same update in fewer bytes.
    Setpoint = 8,
    /// Firmware → host: the answer to a sample (status, `u`, the terms, the
    /// instructions the update took).
    Output = 5,
    /// Host → firmware: are you there, and where are you?
    Ping = 6,
    /// Firmware → host: the answer to a ping (the sequence number it waits
    /// for, its deepest stack, its updates so far).
    Report = 7,
}

impl FrameKind {
    /// The kind of byte `b`, if any.
    pub fn from_byte(b: u8) -> Option<Self> {
        Some(match b {
            1 => FrameKind::Hello,
            2 => FrameKind::Configure,
            3 => FrameKind::Configured,
            4 => FrameKind::Sample,
            5 => FrameKind::Output,
            6 => FrameKind::Ping,
            7 => FrameKind::Report,
            8 => FrameKind::Setpoint,
            _ => return None,
        })
    }

    /// The payload length of this kind (bytes).
    pub fn payload_len(self) -> usize {
        match self {
            FrameKind::Hello => 4,
            FrameKind::Configure => 52,
            FrameKind::Configured => 8,
            FrameKind::Sample => 20,
            FrameKind::Output => 48,
            FrameKind::Ping => 0,
            FrameKind::Report => 12,
            FrameKind::Setpoint => 9,
        }
    }

    /// The whole frame's length (bytes).
    pub fn frame_len(self) -> usize {
        4 + self.payload_len() + 2
    }
}

/// CRC-16/CCITT-FALSE of `bytes`: polynomial `x¹⁶ + x¹² + x⁵ + 1` (0x1021),
/// initial value 0xFFFF, no reflection, no final XOR (check value 0x29B1 for
/// the ASCII digits `123456789`).
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// A frame whose checksum held: its kind, sequence number and payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// The kind.
    pub kind: FrameKind,
    /// The sender's sequence number.
    pub seq: u16,
    /// The payload (the first [`FrameKind::payload_len`] bytes).
    pub payload: [u8; MAX_PAYLOAD],
}

/// A frame the reader refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The kind byte names no kind.
    UnknownKind(u8),
    /// The checksum does not match the bytes received.
    Checksum {
        /// The checksum the frame carried.
        carried: u16,
        /// The checksum of the bytes received.
        computed: u16,
    },
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FrameError::UnknownKind(b) => write!(f, "unknown frame kind {b:#04x}"),
            FrameError::Checksum { carried, computed } => write!(
                f,
                "checksum mismatch (frame says {carried:#06x}, bytes give {computed:#06x})"
            ),
        }
    }
}

impl core::error::Error for FrameError {}

/// Writes a frame of kind `kind`, sequence number `seq` and payload `payload`
/// (its first [`FrameKind::payload_len`] bytes) into `out`; returns its length.
pub fn encode(kind: FrameKind, seq: u16, payload: &[u8], out: &mut [u8; MAX_FRAME]) -> usize {
    let p = kind.payload_len();
    out[0] = SYNC;
    out[1] = kind as u8;
    out[2..4].copy_from_slice(&seq.to_le_bytes());
    for (o, b) in out[4..4 + p]
        .iter_mut()
        .zip(payload.iter().chain([0u8; MAX_PAYLOAD].iter()))
    {
        *o = *b;
    }
    let crc = crc16(&out[1..4 + p]);
    out[4 + p..6 + p].copy_from_slice(&crc.to_le_bytes());
    kind.frame_len()
}

/// Reads frames byte by byte: skips to the next [`SYNC`], takes as many bytes
/// as the kind says, and checks the checksum.
#[derive(Clone, Debug)]
pub struct FrameReader {
    buf: [u8; MAX_FRAME],
    have: usize,
    need: usize,
}

impl Default for FrameReader {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameReader {
    /// A reader waiting for a [`SYNC`] byte.
    pub const fn new() -> Self {
        FrameReader {
            buf: [0; MAX_FRAME],
            have: 0,
            need: 0,
        }
    }

    /// True between frames: the next byte is skipped unless it is [`SYNC`].
    pub fn is_idle(&self) -> bool {
        self.have == 0
    }

    /// Takes byte `b`: `None` while a frame is incomplete (or bytes before a
    /// [`SYNC`] are skipped), then the frame or why it was refused.
    pub fn push(&mut self, b: u8) -> Option<Result<Frame, FrameError>> {
        match self.have {
            0 => {
                if b == SYNC {
                    self.have = 1;
                }
                None
            }
            1 => match FrameKind::from_byte(b) {
                Some(kind) => {
                    self.buf[1] = b;
                    self.have = 2;
                    self.need = kind.frame_len();
                    None
                }
                None => {
                    self.have = 0;
                    Some(Err(FrameError::UnknownKind(b)))
                }
            },
            _ => {
                if let Some(slot) = self.buf.get_mut(self.have) {
                    *slot = b;
                }
                self.have += 1;
                if self.have < self.need {
                    return None;
                }
                self.have = 0;
                Some(self.finish())
            }
        }
    }

    /// The frame in the buffer, its checksum checked.
    fn finish(&self) -> Result<Frame, FrameError> {
        let kind = FrameKind::from_byte(self.buf[1]).ok_or(FrameError::UnknownKind(self.buf[1]))?;
        let p = kind.payload_len();
        let computed = crc16(&self.buf[1..4 + p]);
        let carried = u16::from_le_bytes([self.buf[4 + p], self.buf[5 + p]]);
        if carried != computed {
            return Err(FrameError::Checksum { carried, computed });
        }
        let mut payload = [0u8; MAX_PAYLOAD];
        payload[..p].copy_from_slice(&self.buf[4..4 + p]);
        Ok(Frame {
            kind,
            seq: u16::from_le_bytes([self.buf[2], self.buf[3]]),
            payload,
        })
    }
}

/// Writes little-endian numbers into a payload, in order.
pub struct PayloadWriter<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl<'a> PayloadWriter<'a> {
    /// A writer at the start of `buf`.
    pub fn new(buf: &'a mut [u8]) -> Self {
        PayloadWriter { buf, at: 0 }
    }

    /// Appends bytes `b` (dropped past the end of the payload).
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        for &v in b {
            if let Some(slot) = self.buf.get_mut(self.at) {
                *slot = v;
            }
            self.at += 1;
        }
        self
    }

    /// Appends a byte.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.bytes(&[v])
    }

    /// Appends a `u16`.
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    /// Appends a `u32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    /// Appends an `f32`.
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }
}

/// Reads little-endian numbers from a payload, in order (zero past its end).
pub struct PayloadReader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> PayloadReader<'a> {
    /// A reader at the start of `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        PayloadReader { buf, at: 0 }
    }

    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for o in out.iter_mut() {
            *o = self.buf.get(self.at).copied().unwrap_or(0);
            self.at += 1;
        }
        out
    }

    /// The next byte.
    pub fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }

    /// The next `u16`.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }

    /// The next `u32`.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }

    /// The next `f32`.
    pub fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc16_is_ccitt_false() {
        // The catalogue check value of CRC-16/CCITT-FALSE.
        assert_eq!(crc16(b"123456789"), 0x29B1);
        assert_eq!(crc16(b""), 0xFFFF);
    }

    #[test]
    fn a_frame_round_trips_through_the_reader() {
        let mut out = [0u8; MAX_FRAME];
        let payload: [u8; 20] = core::array::from_fn(|i| i as u8 * 7);
        let n = encode(FrameKind::Sample, 513, &payload, &mut out);
        assert_eq!(n, 26);
        let mut reader = FrameReader::new();
        // Noise before the frame is skipped.
        for b in [0x00, 0x13] {
            assert_eq!(reader.push(b), None);
        }
        let mut got = None;
        for &b in &out[..n] {
            if let Some(r) = reader.push(b) {
                got = Some(r);
            }
        }
        let frame = got.unwrap().unwrap();
        assert_eq!((frame.kind, frame.seq), (FrameKind::Sample, 513));
        assert_eq!(&frame.payload[..20], &payload);
    }

    #[test]
    fn every_single_bit_flip_in_a_frame_is_refused() {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(FrameKind::Sample, 7, &[0x3C; 20], &mut out);
        for byte in 1..n {
            for bit in 0..8 {
                let mut bad = out;
                bad[byte] ^= 1 << bit;
                let mut reader = FrameReader::new();
                let results: std::vec::Vec<_> =
                    bad[..n].iter().filter_map(|&b| reader.push(b)).collect();
                assert!(
                    results.iter().all(|r| r.is_err()),
                    "byte {byte} bit {bit}: {results:?}"
                );
            }
        }
    }
}
