//! The message types of the wire protocol (PROTOCOL.md, section 5): the type byte of each
//! message, its name, and how many payload bytes a frame of that type may carry.
//!
//! Framing ([`crate::frame`]) and the message layouts ([`crate::message`]) both build on this
//! module, and neither on the other: the decoder needs the length rule to reject a false
//! header before it waits for a payload, and the messages need the type bytes. A frame keeps
//! its type as the raw byte, because a type this side does not know (a newer peer's) is still
//! a good frame, answered "unsupported"; [`MessageKind::from_byte`] names the known ones.

use biped_robot::{ENCODERS, LEG_JOINTS};

/// The longest payload any message may carry (a handshake reply with a 64-byte model name).
pub const MAX_PAYLOAD: usize = 80;
/// The longest model name a robot may report, in UTF-8 bytes.
pub const MAX_MODEL_NAME: usize = 64;

/// Payload sizes of the fixed-size messages (PROTOCOL.md, section 5).
pub(crate) const HELLO_LEN: usize = 2;
pub(crate) const TARGETS_LEN: usize = 4 * LEG_JOINTS;
pub(crate) const GAINS_LEN: usize = 1 + 5 * 4;
pub(crate) const TORQUE_LEN: usize = 1;
pub(crate) const STAND_UP_LEN: usize = 1 + 8;
/// `HELLO_REPLY` before its model name: version, counts per revolution, joints, encoders,
/// watchdog period.
pub(crate) const HELLO_REPLY_FIXED_LEN: usize = 2 + 4 + 1 + 1 + 2;
pub(crate) const STATE_LEN: usize = 4 + 4 * ENCODERS + 2 * LEG_JOINTS + 4 + 1;
pub(crate) const ACK_LEN: usize = 2;
pub(crate) const STOOD_UP_LEN: usize = 4;

/// A message type this side knows: host to robot below 0x80, robot to host from 0x80.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum MessageKind {
    /// `HELLO`: the host's protocol version, opening the handshake.
    Hello = 0x01,
    /// `TARGETS`: position targets of the six leg joints for one control period.
    Targets = 0x02,
    /// `GAINS`: PID gains of one leg joint.
    Gains = 0x03,
    /// `TORQUE`: motors on or off.
    Torque = 0x04,
    /// `PING`: a request for a state report, with no new targets.
    Ping = 0x05,
    /// `STAND_UP`: stand the robot up (emulator only; real firmware answers "unsupported").
    StandUp = 0x06,
    /// `HELLO_REPLY`: the robot's version, model name, encoder resolution, joint counts and
    /// watchdog period.
    HelloReply = 0x81,
    /// `STATE`: encoders, motor currents, time, energy and status flags.
    State = 0x82,
    /// `ACK`: the result of a request that has no other answer, or of one that failed.
    Ack = 0x83,
    /// `STOOD_UP`: the emulated robot stands again; carries the dead time of a human restart.
    StoodUp = 0x84,
}

impl MessageKind {
    /// Every known type, in the order of PROTOCOL.md's table.
    pub const ALL: [MessageKind; 10] = [
        MessageKind::Hello,
        MessageKind::Targets,
        MessageKind::Gains,
        MessageKind::Torque,
        MessageKind::Ping,
        MessageKind::StandUp,
        MessageKind::HelloReply,
        MessageKind::State,
        MessageKind::Ack,
        MessageKind::StoodUp,
    ];

    /// The known type with this type byte, `None` for any other byte.
    pub fn from_byte(byte: u8) -> Option<MessageKind> {
        match byte {
            0x01 => Some(MessageKind::Hello),
            0x02 => Some(MessageKind::Targets),
            0x03 => Some(MessageKind::Gains),
            0x04 => Some(MessageKind::Torque),
            0x05 => Some(MessageKind::Ping),
            0x06 => Some(MessageKind::StandUp),
            0x81 => Some(MessageKind::HelloReply),
            0x82 => Some(MessageKind::State),
            0x83 => Some(MessageKind::Ack),
            0x84 => Some(MessageKind::StoodUp),
            _ => None,
        }
    }

    /// The type byte on the wire.
    pub fn as_byte(self) -> u8 {
        self as u8
    }

    /// The name PROTOCOL.md uses, for log and error messages.
    pub fn name(self) -> &'static str {
        match self {
            MessageKind::Hello => "HELLO",
            MessageKind::Targets => "TARGETS",
            MessageKind::Gains => "GAINS",
            MessageKind::Torque => "TORQUE",
            MessageKind::Ping => "PING",
            MessageKind::StandUp => "STAND_UP",
            MessageKind::HelloReply => "HELLO_REPLY",
            MessageKind::State => "STATE",
            MessageKind::Ack => "ACK",
            MessageKind::StoodUp => "STOOD_UP",
        }
    }

    /// Whether a message of this type may carry `len` payload bytes: its exact size, or for
    /// `HELLO_REPLY` the fixed part and a 1 to 64 byte model name.
    pub fn payload_len_allowed(self, len: usize) -> bool {
        match self {
            MessageKind::Hello => len == HELLO_LEN,
            MessageKind::Targets => len == TARGETS_LEN,
            MessageKind::Gains => len == GAINS_LEN,
            MessageKind::Torque => len == TORQUE_LEN,
            MessageKind::Ping => len == 0,
            MessageKind::StandUp => len == STAND_UP_LEN,
            MessageKind::HelloReply => {
                (HELLO_REPLY_FIXED_LEN + 1..=HELLO_REPLY_FIXED_LEN + MAX_MODEL_NAME).contains(&len)
            }
            MessageKind::State => len == STATE_LEN,
            MessageKind::Ack => len == ACK_LEN,
            MessageKind::StoodUp => len == STOOD_UP_LEN,
        }
    }
}

/// Whether a frame whose type byte is `kind` may carry `len` payload bytes. Known types have
/// their exact size (a range for `HELLO_REPLY`), so a false start marker in noise is usually
/// rejected at its header; unknown types (a newer peer's) may carry up to `MAX_PAYLOAD` and are
/// answered "unsupported".
pub fn payload_len_allowed(kind: u8, len: usize) -> bool {
    match MessageKind::from_byte(kind) {
        Some(known) => known.payload_len_allowed(len),
        None => len <= MAX_PAYLOAD,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_byte_names_at_most_one_kind_and_the_known_ones_round_trip() {
        for byte in 0..=u8::MAX {
            let known = MessageKind::ALL
                .iter()
                .find(|k| k.as_byte() == byte)
                .copied();
            assert_eq!(MessageKind::from_byte(byte), known, "byte 0x{byte:02X}");
        }
    }

    #[test]
    fn the_sizes_are_those_of_protocol_md() {
        let exact = |k: MessageKind| -> Vec<usize> {
            (0..=MAX_PAYLOAD)
                .filter(|&n| k.payload_len_allowed(n))
                .collect()
        };
        assert_eq!(exact(MessageKind::Hello), [2]);
        assert_eq!(exact(MessageKind::Targets), [24]);
        assert_eq!(exact(MessageKind::Gains), [21]);
        assert_eq!(exact(MessageKind::Torque), [1]);
        assert_eq!(exact(MessageKind::Ping), [0]);
        assert_eq!(exact(MessageKind::StandUp), [9]);
        assert_eq!(
            exact(MessageKind::HelloReply),
            (11..=74).collect::<Vec<_>>()
        );
        assert_eq!(exact(MessageKind::State), [53]);
        assert_eq!(exact(MessageKind::Ack), [2]);
        assert_eq!(exact(MessageKind::StoodUp), [4]);
        // An unknown type may carry anything a frame can.
        assert!(payload_len_allowed(0x7F, 0) && payload_len_allowed(0x7F, MAX_PAYLOAD));
        assert!(!payload_len_allowed(0x7F, MAX_PAYLOAD + 1));
    }
}
