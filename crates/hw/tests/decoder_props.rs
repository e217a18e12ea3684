//! Property tests of the frame decoder (PROTOCOL.md section 3).
//!
//! The guarantee tested is the one PROTOCOL.md states, no more: the streaming decoder, fed
//! bytes in any chunking, delivers exactly the frames of a reference scan of the whole stream
//! (at each position, take a complete frame with a good CRC if one starts there, else move on
//! one byte), given that the stream is followed by one frame's length of idle line. Hence
//! valid packets embedded in noise are all recovered whenever the noise does not itself contain
//! a frame that passes the CRC, overlapping one of them; the second test generates such
//! streams (noise full of start markers, truncated and corrupted frames) and rejects, by
//! brute-force check, the rare ones where a false frame passes by chance.

use biped_hw::crc::crc16;
use biped_hw::frame::{encode_frame, Decoder, Frame, MAX_FRAME, MAX_PAYLOAD};
use biped_hw::kind::{payload_len_allowed, MessageKind};
use biped_hw::message::{HostMessage, RobotMessage};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::sample::Index;

/// The reference scan.
fn reference_frames(stream: &[u8]) -> Vec<Frame> {
    let mut out = Vec::new();
    let mut p = 0;
    while p + 7 <= stream.len() {
        if stream[p] == 0xA5 && stream[p + 1] == 0x5A {
            let len = stream[p + 2] as usize;
            let k = stream[p + 3];
            let end = p + 7 + len;
            if payload_len_allowed(k, len) && end <= stream.len() {
                let sent = u16::from_le_bytes([stream[end - 2], stream[end - 1]]);
                if crc16(&stream[p + 2..end - 2]) == sent {
                    out.push(Frame {
                        kind: k,
                        seq: stream[p + 4],
                        payload: stream[p + 5..p + 5 + len].to_vec(),
                    });
                    p = end;
                    continue;
                }
            }
        }
        p += 1;
    }
    out
}

/// Feed `stream` to a decoder in chunks of the given sizes (cycled), collecting frames.
fn decode_chunked(stream: &[u8], chunks: &[usize]) -> (Vec<Frame>, Decoder) {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    let mut at = 0;
    let mut i = 0;
    while at < stream.len() {
        let n = chunks[i % chunks.len()].clamp(1, stream.len() - at);
        d.push(&stream[at..at + n]);
        at += n;
        i += 1;
        while let Some(f) = d.next_frame() {
            out.push(f);
        }
    }
    (out, d)
}

/// One of the payload lengths allowed for type `k`, picked by `pick`.
fn payload_len_for(k: u8, pick: Index) -> usize {
    let allowed: Vec<usize> = (0..=MAX_PAYLOAD)
        .filter(|&n| payload_len_allowed(k, n))
        .collect();
    allowed[pick.index(allowed.len())]
}

/// A frame that passes the CRC and the header check (its payload need not be a valid message).
fn valid_frame() -> impl Strategy<Value = Vec<u8>> {
    let known = MessageKind::ALL.map(MessageKind::as_byte);
    (
        prop_oneof![4 => proptest::sample::select(known.to_vec()), 1 => any::<u8>()],
        any::<Index>(),
        any::<u8>(),
        vec(any::<u8>(), MAX_PAYLOAD),
    )
        .prop_map(|(k, pick, seq, bytes)| {
            let len = payload_len_for(k, pick);
            encode_frame(k, seq, &bytes[..len]).unwrap()
        })
}

/// Line noise that is hard for a decoder: random bytes, lone and paired start markers, headers
/// with impossible lengths, truncated frames and frames with one bit flipped.
fn noise() -> impl Strategy<Value = Vec<u8>> {
    vec(
        prop_oneof![
            4 => vec(any::<u8>(), 0..24),
            2 => Just(vec![0xA5, 0x5A]),
            1 => Just(vec![0xA5]),
            1 => (any::<u8>(), any::<u8>()).prop_map(|(k, seq)| vec![0xA5, 0x5A, 200, k, seq]),
            2 => (valid_frame(), any::<Index>()).prop_map(|(f, i)| f[..i.index(f.len())].to_vec()),
            2 => (valid_frame(), any::<Index>(), 0..8u8).prop_map(|(mut f, i, bit)| {
                let at = i.index(f.len());
                f[at] ^= 1 << bit;
                f
            }),
        ],
        0..8,
    )
    .prop_map(|parts| parts.concat())
}

fn chunk_sizes() -> impl Strategy<Value = Vec<usize>> {
    vec(1usize..70, 1..8)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Arbitrary bytes never panic the decoder or the message decoders, every byte is
    /// accounted for, and the frames are exactly the reference scan's.
    #[test]
    fn decoder_equals_the_reference_scan(
        raw in vec(any::<u8>(), 0..600),
        mixed in vec(prop_oneof![noise(), valid_frame()], 0..12),
        chunks in chunk_sizes(),
    ) {
        let mut stream = raw;
        stream.extend_from_slice(&mixed.concat());
        stream.extend_from_slice(&[0u8; MAX_FRAME]);
        let (frames, d) = decode_chunked(&stream, &chunks);
        for f in &frames {
            let _ = HostMessage::decode(f);
            let _ = RobotMessage::decode(f);
        }
        prop_assert_eq!(&frames, &reference_frames(&stream));
        let framed: usize = frames.iter().map(|f| f.payload.len() + 7).sum();
        let s = d.stats();
        prop_assert_eq!(framed as u64 + s.bytes_discarded + d.pending_len() as u64, stream.len() as u64);
        prop_assert_eq!(s.frames, frames.len() as u64);
    }

    /// Valid packets embedded in noise are all recovered, in order, whatever the chunking,
    /// provided the noise holds no frame of its own that passes the CRC.
    #[test]
    fn packets_in_noise_are_all_recovered(
        parts in vec((noise(), valid_frame()), 1..10),
        tail in noise(),
        chunks in chunk_sizes(),
    ) {
        let mut stream = Vec::new();
        let mut packets = Vec::new();
        for (n, p) in &parts {
            stream.extend_from_slice(n);
            stream.extend_from_slice(p);
            let mut d = Decoder::new();
            d.push(p);
            packets.push(d.next_frame().expect("a valid frame decodes alone"));
        }
        stream.extend_from_slice(&tail);
        stream.extend_from_slice(&[0u8; MAX_FRAME]);
        // Rejects the rare stream where noise forms a frame that passes the CRC by chance.
        prop_assume!(reference_frames(&stream) == packets);
        let (frames, _) = decode_chunked(&stream, &chunks);
        prop_assert_eq!(frames, packets);
    }
}

/// Pure random noise with no start marker in it: nothing comes out and nothing stays pending.
#[test]
fn noise_without_markers_is_all_discarded() {
    let noise: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .map(|b| if b == 0xA5 { 0 } else { b })
        .collect();
    let (frames, d) = decode_chunked(&noise, &[17]);
    assert!(frames.is_empty());
    assert_eq!(d.pending_len(), 0);
    assert_eq!(d.stats().bytes_discarded, 5000);
}
