//! Framing of the wire protocol (PROTOCOL.md, section 3, "Framing"): a start marker,
//! a length, a message type, a sequence number, the payload and a CRC-16, and a streaming
//! decoder that drops corrupted or truncated frames and resynchronises on the next marker.
//!
//! ```text
//! A5 5A | len | type | seq | payload (len bytes) | crc16 lo | crc16 hi
//! ```
//!
//! The CRC ([`crate::crc::crc16`]) covers `len`, `type`, `seq` and the payload. There is no
//! byte stuffing (unlike COBS or Dynamixel 2.0), so a marker may occur inside a payload; the
//! decoder therefore never trusts a marker until the whole frame's CRC has checked, and when
//! it does not check it discards only the first marker byte and searches again. That gives
//! the decoder's guarantee, which `tests/decoder_props.rs` tests exactly: it delivers the same
//! frames as a scan of the whole stream that, at each position, takes a complete frame with a
//! good CRC if one starts there and otherwise moves on one byte. So a valid frame is lost only
//! if a false frame that passes the CRC starts earlier and overlaps it. A false marker whose
//! header promises more bytes than ever come would hold back the frames behind it; so when
//! the line has been quiet for [`IDLE_GAP_MS`] a receiver calls [`Decoder::line_idle`], which
//! treats every incomplete candidate as false and delivers the good frames it was hiding.

use crate::crc::crc16;
use crate::kind::payload_len_allowed;
use serde::Serialize;

/// The two bytes that start every frame.
pub const START: [u8; 2] = [0xA5, 0x5A];
/// Marker, length, type and sequence number.
pub const HEADER_LEN: usize = 5;
/// The CRC-16 at the end.
pub const CRC_LEN: usize = 2;
// The payload limit belongs with the length rule of each type (`kind`); it is part of the
// framing too (`len` is 0 to 80), so it is named here as well.
pub use crate::kind::MAX_PAYLOAD;
/// The longest frame on the wire.
pub const MAX_FRAME: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// A receiver holding an incomplete frame that has had no byte for this long calls
/// `line_idle` (PROTOCOL.md, section 3): a frame is sent without pauses (87 bytes take 7.6 ms
/// at 115200 baud, and a byte follows the last within 87 us), so 10 ms of silence means the
/// rest is not coming; it is below the host's 25 ms reply timeout and above the emulator's
/// longest injected byte delay (5 ms).
pub const IDLE_GAP_MS: u64 = 10;

/// One frame whose CRC checked: its message type, sequence number and payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// The type byte as received: an unknown type is still a good frame (answered
    /// "unsupported"), so it is not narrowed to a `MessageKind` here.
    pub kind: u8,
    /// Sequence number: the host's count, or for a reply that of the message it answers.
    pub seq: u8,
    /// The payload bytes (0 to [`MAX_PAYLOAD`]).
    pub payload: Vec<u8>,
}

/// A frame could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "payload of message type 0x{kind:02X} is {len} bytes, over the protocol's limit of {max} bytes"
)]
pub struct PayloadTooLong {
    /// The message's type byte.
    pub kind: u8,
    /// The payload's length, bytes.
    pub len: usize,
    /// The longest payload a frame may carry ([`MAX_PAYLOAD`]), bytes.
    pub max: usize,
}

/// The bytes of one frame.
pub fn encode_frame(kind: u8, seq: u8, payload: &[u8]) -> Result<Vec<u8>, PayloadTooLong> {
    if payload.len() > MAX_PAYLOAD {
        return Err(PayloadTooLong {
            kind,
            len: payload.len(),
            max: MAX_PAYLOAD,
        });
    }
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len() + CRC_LEN);
    bytes.extend_from_slice(&START);
    bytes.push(payload.len() as u8);
    bytes.push(kind);
    bytes.push(seq);
    bytes.extend_from_slice(payload);
    let crc = crc16(&bytes[2..]);
    bytes.extend_from_slice(&crc.to_le_bytes());
    Ok(bytes)
}

/// What the decoder has seen, for the link statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct DecoderStats {
    /// Frames delivered.
    pub frames: u64,
    /// Incomplete candidate frames given up after an idle line (`line_idle`).
    pub idle_discards: u64,
    /// Candidate frames (marker and plausible header) whose CRC did not check.
    pub crc_errors: u64,
    /// Markers followed by a length not allowed for the message type.
    pub bad_headers: u64,
    /// Times the decoder lost the frame boundary and had to search for a marker.
    pub resyncs: u64,
    /// Bytes thrown away while searching.
    pub bytes_discarded: u64,
}

/// A streaming frame decoder: push bytes as they arrive, take frames as they complete.
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    in_sync: bool,
    stats: DecoderStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Decoder::new()
    }
}

impl Decoder {
    /// A decoder holding no bytes.
    pub fn new() -> Self {
        Decoder {
            buf: Vec::with_capacity(2 * MAX_FRAME),
            in_sync: true,
            stats: DecoderStats::default(),
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Bytes held waiting for the rest of a frame.
    pub fn pending_len(&self) -> usize {
        self.buf.len()
    }

    /// Forget any partial frame (counted as discarded), e.g. before a new handshake.
    pub fn clear(&mut self) {
        let n = self.buf.len();
        self.discard(n);
    }

    /// Append bytes received from the line; frames are taken by [`Decoder::next_frame`].
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete frame with a good CRC, or `None` until more bytes arrive.
    pub fn next_frame(&mut self) -> Option<Frame> {
        loop {
            let start = find_start(&self.buf);
            self.discard(start);
            if self.buf.len() < HEADER_LEN {
                return None;
            }
            let len = self.buf[2] as usize;
            let kind = self.buf[3];
            if !payload_len_allowed(kind, len) {
                self.stats.bad_headers += 1;
                self.discard(1);
                continue;
            }
            let total = HEADER_LEN + len + CRC_LEN;
            if self.buf.len() < total {
                return None;
            }
            let sent = u16::from_le_bytes([self.buf[total - 2], self.buf[total - 1]]);
            if crc16(&self.buf[2..total - CRC_LEN]) != sent {
                self.stats.crc_errors += 1;
                // Only the marker's first byte goes: a real frame may start inside this one.
                self.discard(1);
                continue;
            }
            let frame = Frame {
                kind,
                seq: self.buf[4],
                payload: self.buf[HEADER_LEN..HEADER_LEN + len].to_vec(),
            };
            self.buf.drain(..total);
            self.in_sync = true;
            self.stats.frames += 1;
            return Some(frame);
        }
    }

    /// The line has been quiet for the idle gap ([`IDLE_GAP_MS`]) after `next_frame` returned
    /// `None`: the bytes held are all there is, so an incomplete candidate frame at the front
    /// is false. Drop one byte at a time, as for a bad CRC, and return the good frames found
    /// behind it, until nothing is held.
    pub fn line_idle(&mut self) -> Vec<Frame> {
        let mut frames = Vec::new();
        while !self.buf.is_empty() {
            self.stats.idle_discards += 1;
            self.discard(1);
            while let Some(frame) = self.next_frame() {
                frames.push(frame);
            }
        }
        frames
    }

    fn discard(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        if self.in_sync {
            self.stats.resyncs += 1;
            self.in_sync = false;
        }
        self.stats.bytes_discarded += n as u64;
        self.buf.drain(..n);
    }
}

/// Index of the first complete start marker; a lone first marker byte at the very end is kept
/// (its second byte may be on its way); otherwise the whole buffer's length.
fn find_start(buf: &[u8]) -> usize {
    match buf.windows(2).position(|w| w == START) {
        Some(i) => i,
        None if buf.last() == Some(&START[0]) => buf.len() - 1,
        None => buf.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kind::MessageKind;

    fn ping(seq: u8) -> Vec<u8> {
        encode_frame(MessageKind::Ping.as_byte(), seq, &[]).unwrap()
    }

    #[test]
    fn a_frame_round_trips_byte_by_byte() {
        let bytes = encode_frame(MessageKind::Torque.as_byte(), 9, &[1]).unwrap();
        let mut d = Decoder::new();
        for (i, b) in bytes.iter().enumerate() {
            assert_eq!(
                d.next_frame(),
                None,
                "frame complete too early, at byte {i}"
            );
            d.push(&[*b]);
        }
        assert_eq!(
            d.next_frame(),
            Some(Frame {
                kind: MessageKind::Torque.as_byte(),
                seq: 9,
                payload: vec![1]
            })
        );
        assert_eq!(d.stats().bytes_discarded, 0);
        assert_eq!(d.pending_len(), 0);
    }

    #[test]
    fn a_corrupted_frame_is_dropped_and_the_next_one_found() {
        let mut bad = ping(1);
        bad[4] ^= 0x10;
        let mut d = Decoder::new();
        d.push(&bad);
        d.push(&ping(2));
        let f = d.next_frame().expect("the good frame after the bad one");
        assert_eq!(f.seq, 2);
        assert_eq!(d.stats().crc_errors, 1);
        assert_eq!(d.stats().bytes_discarded, bad.len() as u64);
        assert_eq!(d.stats().resyncs, 1);
    }

    #[test]
    fn a_truncated_frame_does_not_swallow_the_next() {
        let full = encode_frame(MessageKind::Targets.as_byte(), 3, &[7; 24]).unwrap();
        let mut d = Decoder::new();
        d.push(&full[..10]);
        d.push(&ping(4));
        assert_eq!(
            d.next_frame(),
            None,
            "the truncated frame waits for its length"
        );
        // The stream goes on (the next exchange): the CRC of the false frame fails and the
        // search backs up to the marker of the ping inside it.
        d.push(&[0u8; MAX_FRAME]);
        assert_eq!(d.next_frame().map(|f| f.seq), Some(4));
        assert!(d.stats().crc_errors >= 1);
    }

    #[test]
    fn a_length_not_allowed_for_the_type_is_rejected_without_waiting() {
        let mut d = Decoder::new();
        d.push(&[0xA5, 0x5A, 60, MessageKind::Ping.as_byte(), 0]);
        d.push(&ping(5));
        assert_eq!(d.next_frame().map(|f| f.seq), Some(5));
        assert_eq!(d.stats().bad_headers, 1);
    }

    #[test]
    fn a_false_header_does_not_hold_back_a_good_frame_once_the_line_is_idle() {
        // A false marker with a plausible header of an unknown type promising 80 bytes,
        // then a complete PING: the decoder cannot know the first is false until the line
        // goes quiet.
        let mut d = Decoder::new();
        d.push(&[0xA5, 0x5A, 80, 0x7F, 0]);
        d.push(&ping(8));
        assert_eq!(d.next_frame(), None, "the false frame waits for its length");
        let found = d.line_idle();
        assert_eq!(found.iter().map(|f| f.seq).collect::<Vec<_>>(), [8]);
        assert_eq!(d.pending_len(), 0);
        assert!(d.stats().idle_discards >= 1);
        // Nothing held: an idle line changes nothing.
        assert!(d.line_idle().is_empty());
    }

    #[test]
    fn an_oversized_payload_is_refused() {
        let e = encode_frame(0x7F, 0, &[0; MAX_PAYLOAD + 1]).unwrap_err();
        assert!(e.to_string().contains("81 bytes"), "{e}");
    }
}
