//! The messages of the wire protocol (PROTOCOL.md, section 5, "Messages"): their payload
//! layouts (all little-endian) and the conversion between payload bytes and typed values;
//! their type bytes and payload sizes are [`crate::kind`]'s.
//!
//! Host to robot: `HELLO` (version handshake), `TARGETS` (the six leg joints' position targets
//! in encoder counts, once per control period), `GAINS` (one joint's PID gains), `TORQUE`,
//! `PING` and the optional `STAND_UP`. Robot to host: `HELLO_REPLY` (protocol version, model
//! name, encoder resolution, joint counts, watchdog period), `STATE` (the eight encoders of
//! section 2, six motor currents, a timestamp, the energy drawn since the last report and four
//! status flags), `ACK` and `STOOD_UP`. Decoding checks every length and value, because bytes
//! from the line are untrusted; an error says which message and which field.

use crate::frame::{encode_frame, Frame, PayloadTooLong};
use crate::kind::{
    MessageKind, ACK_LEN, GAINS_LEN, HELLO_LEN, HELLO_REPLY_FIXED_LEN, STAND_UP_LEN, STATE_LEN,
    STOOD_UP_LEN, TARGETS_LEN, TORQUE_LEN,
};
use biped_robot::{Status, ENCODERS, LEG_JOINTS};

// The model name's limit is defined with the length rule in `kind`; it is part of the
// `HELLO_REPLY` layout, so it is named here as well.
pub use crate::kind::MAX_MODEL_NAME;

/// The protocol version this crate speaks; the handshake refuses any other.
pub const PROTOCOL_VERSION: u16 = 1;

/// A frame whose CRC checked but whose content is not a valid message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// The type byte is not one of the messages this side decodes (a newer peer's type, or a
    /// message meant for the other direction).
    #[error("message type 0x{kind:02X} is not one this side understands (protocol version {PROTOCOL_VERSION})")]
    UnknownType {
        /// The type byte received.
        kind: u8,
    },
    /// The payload's length is not the message's.
    #[error("{message} payload is {len} bytes; the protocol says {expected}")]
    BadLength {
        /// The message's name, e.g. "STATE".
        message: &'static str,
        /// The payload's length, bytes.
        len: usize,
        /// The length or range the protocol allows, as text.
        expected: String,
    },
    /// A field holds a value the protocol does not allow.
    #[error("{message} field `{field}` = {value} is not allowed: {allowed}")]
    BadValue {
        /// The message's name.
        message: &'static str,
        /// The field's name.
        field: &'static str,
        /// The value found, as text.
        value: String,
        /// The values allowed.
        allowed: &'static str,
    },
    /// The payload is longer than a frame can carry.
    #[error(transparent)]
    TooLong(#[from] PayloadTooLong),
}

/// PID gains of one joint as the wire carries them (IEEE-754 single precision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireGains {
    /// Proportional gain, V per rad of position error.
    pub kp_v_per_rad: f32,
    /// Integral gain, V per (rad s) of integrated position error.
    pub ki_v_per_rad_s: f32,
    /// Derivative gain, V per (rad/s).
    pub kd_v_s_per_rad: f32,
    /// The integral term is clamped to +- this, V.
    pub integral_limit_v: f32,
    /// Time constant of the derivative term's first-order filter, s.
    pub derivative_filter_s: f32,
}

impl WireGains {
    /// The gains of `RobotParams`, rounded to single precision.
    pub fn from_params(g: &biped_robot::params::PidGains) -> Self {
        WireGains {
            kp_v_per_rad: g.kp_v_per_rad as f32,
            ki_v_per_rad_s: g.ki_v_per_rad_s as f32,
            kd_v_s_per_rad: g.kd_v_s_per_rad as f32,
            integral_limit_v: g.integral_limit_v as f32,
            derivative_filter_s: g.derivative_filter_s as f32,
        }
    }

    fn fields(&self) -> [(&'static str, f32); 5] {
        [
            ("kp_v_per_rad", self.kp_v_per_rad),
            ("ki_v_per_rad_s", self.ki_v_per_rad_s),
            ("kd_v_s_per_rad", self.kd_v_s_per_rad),
            ("integral_limit_v", self.integral_limit_v),
            ("derivative_filter_s", self.derivative_filter_s),
        ]
    }
}

/// What the host sends.
#[derive(Debug, Clone, PartialEq)]
pub enum HostMessage {
    /// Start of the handshake: the version the host speaks.
    Hello {
        /// The protocol version, [`PROTOCOL_VERSION`] for this crate.
        version: u16,
    },
    /// Position targets of the six leg joints, encoder counts, in the order of `joints`.
    Targets {
        /// One target per leg joint, encoder counts.
        counts: [i32; LEG_JOINTS],
    },
    /// PID gains of leg joint `joint` (0..6).
    Gains {
        /// Leg joint index: right hip, knee, ankle, then left hip, knee, ankle.
        joint: u8,
        /// The gains.
        gains: WireGains,
    },
    /// Switch the motors on or off.
    Torque {
        /// On: hold the joints where they are and follow later targets. Off: windings open,
        /// joints free.
        on: bool,
    },
    /// Ask for a state report without new targets.
    Ping,
    /// Emulator only: stand the robot up, with this start seed if given.
    StandUp {
        /// Seed of the start pose's random perturbation; `None` lets the emulator draw one.
        seed: Option<u64>,
    },
}

/// The robot's answer to `HELLO`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HelloReply {
    /// The protocol version the robot speaks.
    pub version: u16,
    /// Encoder counts per revolution of a joint (2000 on the paper's robot).
    pub encoder_counts_per_rev: u32,
    /// Number of powered leg joints (6).
    pub leg_joints: u8,
    /// Number of encoders (8: the leg joints, shoulder and hand).
    pub encoders: u8,
    /// The robot's watchdog period, ms: torque goes off after this long without a valid
    /// message.
    pub watchdog_ms: u16,
    /// Compared with `RobotParams::model`.
    pub model: String,
}

/// Status flag bits of `STATE`.
pub mod flag {
    /// Bit 0: the motors are powered.
    pub const TORQUE_ON: u8 = 1 << 0;
    /// Bit 1: the robot cannot drive its motors.
    pub const FAULT: u8 = 1 << 1;
    /// Bit 2: the watchdog switched torque off.
    pub const WATCHDOG_TRIPPED: u8 = 1 << 2;
    /// Bit 3: the emergency stop is pressed.
    pub const ESTOP: u8 = 1 << 3;
}

/// One state report, in the wire's units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateReport {
    /// The robot's clock, microseconds, wrapping at 2^32 (about 71.6 minutes).
    pub time_us: u32,
    /// Six leg joints, then shoulder and hand.
    pub encoder_counts: [i32; ENCODERS],
    /// Winding currents in units of 10 mA, saturating at the i16 range (+-327.67 A).
    pub motor_current_10ma: [i16; LEG_JOINTS],
    /// Electrical energy drawn from the supply since the previous state report, microjoules.
    pub energy_uj: u32,
    /// The four status flags.
    pub status: Status,
}

impl StateReport {
    /// The status as the flag byte of the wire (reserved bits 0).
    pub fn flags(&self) -> u8 {
        let s = &self.status;
        [
            (s.torque_on, flag::TORQUE_ON),
            (s.fault, flag::FAULT),
            (s.watchdog_tripped, flag::WATCHDOG_TRIPPED),
            (s.estop, flag::ESTOP),
        ]
        .iter()
        .filter(|(set, _)| *set)
        .fold(0, |bits, (_, bit)| bits | bit)
    }

    /// Reserved bits are ignored, so a newer robot's extra flags do not break an older host.
    pub fn status_from_flags(flags: u8) -> Status {
        Status {
            torque_on: flags & flag::TORQUE_ON != 0,
            fault: flags & flag::FAULT != 0,
            watchdog_tripped: flags & flag::WATCHDOG_TRIPPED != 0,
            estop: flags & flag::ESTOP != 0,
        }
    }
}

/// Result code of `ACK`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AckResult {
    /// Done.
    Ok,
    /// The robot does not implement this message (real firmware answers so to `STAND_UP`).
    Unsupported,
    /// The payload had a value out of range.
    Invalid,
    /// Valid but not possible now (torque on during a fault or e-stop).
    Refused,
}

impl AckResult {
    /// The result byte on the wire (0 to 3).
    pub fn code(self) -> u8 {
        match self {
            AckResult::Ok => 0,
            AckResult::Unsupported => 1,
            AckResult::Invalid => 2,
            AckResult::Refused => 3,
        }
    }

    /// The result with this result byte, `None` for a byte above 3.
    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(AckResult::Ok),
            1 => Some(AckResult::Unsupported),
            2 => Some(AckResult::Invalid),
            3 => Some(AckResult::Refused),
            _ => None,
        }
    }

    /// Its name in lower case, for log and error messages.
    pub fn name(self) -> &'static str {
        match self {
            AckResult::Ok => "ok",
            AckResult::Unsupported => "unsupported",
            AckResult::Invalid => "invalid",
            AckResult::Refused => "refused",
        }
    }
}

/// What the robot sends; every message answers one host message and echoes its sequence number.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotMessage {
    /// Answer to `HELLO`.
    HelloReply(HelloReply),
    /// Answer to `TARGETS` and `PING`.
    State(StateReport),
    /// Answer to `GAINS` and `TORQUE`, and to any message that is unknown, invalid or refused.
    Ack {
        /// The type byte of the message acknowledged, kept raw: an unknown type is answered
        /// with an `ACK` of its own byte (PROTOCOL.md, section 7).
        acked_kind: u8,
        /// What became of it.
        result: AckResult,
    },
    /// Emulator only: the robot stands; a human restart would have taken this long.
    StoodUp {
        /// The dead time, ms (simulated: the emulator does not wait it).
        dead_time_ms: u32,
    },
}

/// Reads a payload front to back; the length was checked first, so reads cannot run out.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        let n = N.min(self.bytes.len());
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}

fn check_len(message: &'static str, payload: &[u8], expected: usize) -> Result<(), ProtocolError> {
    if payload.len() == expected {
        Ok(())
    } else {
        Err(ProtocolError::BadLength {
            message,
            len: payload.len(),
            expected: format!("{expected} bytes"),
        })
    }
}

fn bool_byte(message: &'static str, field: &'static str, b: u8) -> Result<bool, ProtocolError> {
    match b {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(ProtocolError::BadValue {
            message,
            field,
            value: b.to_string(),
            allowed: "0 or 1",
        }),
    }
}

impl HostMessage {
    /// The message's type.
    pub fn kind(&self) -> MessageKind {
        match self {
            HostMessage::Hello { .. } => MessageKind::Hello,
            HostMessage::Targets { .. } => MessageKind::Targets,
            HostMessage::Gains { .. } => MessageKind::Gains,
            HostMessage::Torque { .. } => MessageKind::Torque,
            HostMessage::Ping => MessageKind::Ping,
            HostMessage::StandUp { .. } => MessageKind::StandUp,
        }
    }

    /// The payload bytes (PROTOCOL.md, section 5), without the frame around them.
    pub fn payload(&self) -> Vec<u8> {
        let mut p = Vec::new();
        match self {
            HostMessage::Hello { version } => p.extend_from_slice(&version.to_le_bytes()),
            HostMessage::Targets { counts } => counts
                .iter()
                .for_each(|c| p.extend_from_slice(&c.to_le_bytes())),
            HostMessage::Gains { joint, gains } => {
                p.push(*joint);
                gains
                    .fields()
                    .iter()
                    .for_each(|(_, v)| p.extend_from_slice(&v.to_le_bytes()));
            }
            HostMessage::Torque { on } => p.push(*on as u8),
            HostMessage::Ping => {}
            HostMessage::StandUp { seed } => {
                p.push(seed.is_some() as u8);
                p.extend_from_slice(&seed.unwrap_or(0).to_le_bytes());
            }
        }
        p
    }

    /// The whole frame with sequence number `seq`.
    pub fn encode(&self, seq: u8) -> Result<Vec<u8>, ProtocolError> {
        Ok(encode_frame(self.kind().as_byte(), seq, &self.payload())?)
    }

    /// The host message in a good frame, checking its length and every value; a robot-to-host
    /// or unknown type is `UnknownType`.
    pub fn decode(frame: &Frame) -> Result<HostMessage, ProtocolError> {
        let p = frame.payload.as_slice();
        let mut r = Reader { bytes: p };
        match MessageKind::from_byte(frame.kind) {
            Some(MessageKind::Hello) => {
                check_len("HELLO", p, HELLO_LEN)?;
                Ok(HostMessage::Hello { version: r.u16() })
            }
            Some(MessageKind::Targets) => {
                check_len("TARGETS", p, TARGETS_LEN)?;
                Ok(HostMessage::Targets {
                    counts: std::array::from_fn(|_| r.i32()),
                })
            }
            Some(MessageKind::Gains) => {
                check_len("GAINS", p, GAINS_LEN)?;
                let joint = r.u8();
                if joint as usize >= LEG_JOINTS {
                    return Err(ProtocolError::BadValue {
                        message: "GAINS",
                        field: "joint",
                        value: joint.to_string(),
                        allowed: "0 to 5 (right hip, knee, ankle, left hip, knee, ankle)",
                    });
                }
                let gains = WireGains {
                    kp_v_per_rad: r.f32(),
                    ki_v_per_rad_s: r.f32(),
                    kd_v_s_per_rad: r.f32(),
                    integral_limit_v: r.f32(),
                    derivative_filter_s: r.f32(),
                };
                for (field, v) in gains.fields() {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(ProtocolError::BadValue {
                            message: "GAINS",
                            field,
                            value: v.to_string(),
                            allowed: "finite and not negative",
                        });
                    }
                }
                Ok(HostMessage::Gains { joint, gains })
            }
            Some(MessageKind::Torque) => {
                check_len("TORQUE", p, TORQUE_LEN)?;
                Ok(HostMessage::Torque {
                    on: bool_byte("TORQUE", "on", r.u8())?,
                })
            }
            Some(MessageKind::Ping) => {
                check_len("PING", p, 0)?;
                Ok(HostMessage::Ping)
            }
            Some(MessageKind::StandUp) => {
                check_len("STAND_UP", p, STAND_UP_LEN)?;
                let has_seed = bool_byte("STAND_UP", "has_seed", r.u8())?;
                let seed = r.u64();
                Ok(HostMessage::StandUp {
                    seed: has_seed.then_some(seed),
                })
            }
            _ => Err(ProtocolError::UnknownType { kind: frame.kind }),
        }
    }
}

impl RobotMessage {
    /// The message's type.
    pub fn kind(&self) -> MessageKind {
        match self {
            RobotMessage::HelloReply(_) => MessageKind::HelloReply,
            RobotMessage::State(_) => MessageKind::State,
            RobotMessage::Ack { .. } => MessageKind::Ack,
            RobotMessage::StoodUp { .. } => MessageKind::StoodUp,
        }
    }

    /// The payload bytes (PROTOCOL.md, section 5), without the frame around them.
    pub fn payload(&self) -> Vec<u8> {
        let mut p = Vec::new();
        match self {
            RobotMessage::HelloReply(h) => {
                p.extend_from_slice(&h.version.to_le_bytes());
                p.extend_from_slice(&h.encoder_counts_per_rev.to_le_bytes());
                p.push(h.leg_joints);
                p.push(h.encoders);
                p.extend_from_slice(&h.watchdog_ms.to_le_bytes());
                p.extend_from_slice(h.model.as_bytes());
            }
            RobotMessage::State(s) => {
                p.extend_from_slice(&s.time_us.to_le_bytes());
                s.encoder_counts
                    .iter()
                    .for_each(|c| p.extend_from_slice(&c.to_le_bytes()));
                s.motor_current_10ma
                    .iter()
                    .for_each(|c| p.extend_from_slice(&c.to_le_bytes()));
                p.extend_from_slice(&s.energy_uj.to_le_bytes());
                p.push(s.flags());
            }
            RobotMessage::Ack { acked_kind, result } => {
                p.push(*acked_kind);
                p.push(result.code());
            }
            RobotMessage::StoodUp { dead_time_ms } => {
                p.extend_from_slice(&dead_time_ms.to_le_bytes())
            }
        }
        p
    }

    /// The whole frame with sequence number `seq` (that of the host message it answers).
    pub fn encode(&self, seq: u8) -> Result<Vec<u8>, ProtocolError> {
        if let RobotMessage::HelloReply(h) = self {
            if h.model.is_empty() || h.model.len() > MAX_MODEL_NAME {
                return Err(ProtocolError::BadValue {
                    message: "HELLO_REPLY",
                    field: "model",
                    value: format!("{:?} ({} bytes)", h.model, h.model.len()),
                    allowed: "1 to 64 bytes of UTF-8",
                });
            }
        }
        Ok(encode_frame(self.kind().as_byte(), seq, &self.payload())?)
    }

    /// The robot message in a good frame, checking its length and values (a model name must be
    /// UTF-8); a host-to-robot or unknown type is `UnknownType`.
    pub fn decode(frame: &Frame) -> Result<RobotMessage, ProtocolError> {
        let p = frame.payload.as_slice();
        let mut r = Reader { bytes: p };
        match MessageKind::from_byte(frame.kind) {
            Some(MessageKind::HelloReply) => {
                if !MessageKind::HelloReply.payload_len_allowed(p.len()) {
                    return Err(ProtocolError::BadLength {
                        message: "HELLO_REPLY",
                        len: p.len(),
                        expected: format!(
                            "{} to {} bytes (10 fixed, then a 1 to {MAX_MODEL_NAME} byte model name)",
                            HELLO_REPLY_FIXED_LEN + 1,
                            HELLO_REPLY_FIXED_LEN + MAX_MODEL_NAME
                        ),
                    });
                }
                let version = r.u16();
                let encoder_counts_per_rev = r.u32();
                let leg_joints = r.u8();
                let encoders = r.u8();
                let watchdog_ms = r.u16();
                let model = std::str::from_utf8(r.bytes)
                    .map_err(|_| ProtocolError::BadValue {
                        message: "HELLO_REPLY",
                        field: "model",
                        value: format!("{:02X?}", r.bytes),
                        allowed: "UTF-8 text",
                    })?
                    .to_string();
                Ok(RobotMessage::HelloReply(HelloReply {
                    version,
                    encoder_counts_per_rev,
                    leg_joints,
                    encoders,
                    watchdog_ms,
                    model,
                }))
            }
            Some(MessageKind::State) => {
                check_len("STATE", p, STATE_LEN)?;
                Ok(RobotMessage::State(StateReport {
                    time_us: r.u32(),
                    encoder_counts: std::array::from_fn(|_| r.i32()),
                    motor_current_10ma: std::array::from_fn(|_| r.i16()),
                    energy_uj: r.u32(),
                    status: StateReport::status_from_flags(r.u8()),
                }))
            }
            Some(MessageKind::Ack) => {
                check_len("ACK", p, ACK_LEN)?;
                let acked_kind = r.u8();
                let code = r.u8();
                let result = AckResult::from_code(code).ok_or(ProtocolError::BadValue {
                    message: "ACK",
                    field: "result",
                    value: code.to_string(),
                    allowed: "0 ok, 1 unsupported, 2 invalid, 3 refused",
                })?;
                Ok(RobotMessage::Ack { acked_kind, result })
            }
            Some(MessageKind::StoodUp) => {
                check_len("STOOD_UP", p, STOOD_UP_LEN)?;
                Ok(RobotMessage::StoodUp {
                    dead_time_ms: r.u32(),
                })
            }
            _ => Err(ProtocolError::UnknownType { kind: frame.kind }),
        }
    }
}

/// Amperes to the wire's 10 mA units, saturating (a NaN reads as 0).
pub fn current_to_wire(current_a: f64) -> i16 {
    // `as` saturates and maps NaN to 0, which is what we want for a report.
    (current_a * 100.0).round() as i16
}

/// The wire's 10 mA units to amperes.
pub fn current_from_wire(current_10ma: i16) -> f64 {
    current_10ma as f64 / 100.0
}

/// Joules to the wire's microjoules, saturating; negative or NaN energy reads as 0.
pub fn energy_to_wire(energy_j: f64) -> u32 {
    (energy_j * 1e6).round() as u32
}

/// The wire's microjoules to joules.
pub fn energy_from_wire(energy_uj: u32) -> f64 {
    energy_uj as f64 * 1e-6
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame_of(bytes: &[u8]) -> Frame {
        let mut d = crate::frame::Decoder::new();
        d.push(bytes);
        d.next_frame().expect("a frame")
    }

    #[test]
    fn reserved_flag_bits_are_ignored() {
        let s = StateReport::status_from_flags(0xF0 | flag::ESTOP);
        assert_eq!(
            s,
            Status {
                estop: true,
                ..Status::default()
            }
        );
    }

    #[test]
    fn bad_values_are_errors_naming_the_field() {
        let f = Frame {
            kind: MessageKind::Torque.as_byte(),
            seq: 0,
            payload: vec![2],
        };
        let e = HostMessage::decode(&f).unwrap_err().to_string();
        assert!(
            e.contains("TORQUE") && e.contains("`on`") && e.contains("= 2"),
            "{e}"
        );
        let mut p = vec![6u8];
        p.extend_from_slice(&[0; 20]);
        let e = HostMessage::decode(&Frame {
            kind: MessageKind::Gains.as_byte(),
            seq: 0,
            payload: p,
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("joint") && e.contains("= 6"), "{e}");
        let mut p = vec![0u8];
        p.extend_from_slice(&f32::NAN.to_le_bytes());
        p.extend_from_slice(&[0; 16]);
        let e = HostMessage::decode(&Frame {
            kind: MessageKind::Gains.as_byte(),
            seq: 0,
            payload: p,
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("kp_v_per_rad"), "{e}");
        let e = RobotMessage::decode(&Frame {
            kind: MessageKind::Ack.as_byte(),
            seq: 0,
            payload: vec![4, 9],
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("result") && e.contains("= 9"), "{e}");
        let e = RobotMessage::decode(&Frame {
            kind: MessageKind::State.as_byte(),
            seq: 0,
            payload: vec![0; 3],
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("STATE payload is 3 bytes"), "{e}");
    }

    #[test]
    fn a_model_name_that_is_not_utf8_is_an_error() {
        let mut p = RobotMessage::HelloReply(HelloReply {
            version: 1,
            encoder_counts_per_rev: 2000,
            leg_joints: 6,
            encoders: 8,
            watchdog_ms: 100,
            model: "x".into(),
        })
        .payload();
        *p.last_mut().unwrap() = 0xFF;
        let e = RobotMessage::decode(&Frame {
            kind: MessageKind::HelloReply.as_byte(),
            seq: 0,
            payload: p,
        })
        .unwrap_err();
        assert!(e.to_string().contains("UTF-8"), "{e}");
    }

    #[test]
    fn too_long_a_model_name_is_refused_when_encoding() {
        let h = HelloReply {
            version: 1,
            encoder_counts_per_rev: 2000,
            leg_joints: 6,
            encoders: 8,
            watchdog_ms: 100,
            model: "m".repeat(65),
        };
        assert!(RobotMessage::HelloReply(h).encode(0).is_err());
    }

    #[test]
    fn every_message_round_trips() {
        let host = [
            HostMessage::Hello { version: 7 },
            HostMessage::Targets {
                counts: [1, -2, 3, -4, i32::MAX, i32::MIN],
            },
            HostMessage::Gains {
                joint: 5,
                gains: WireGains {
                    kp_v_per_rad: 1.0,
                    ki_v_per_rad_s: 2.0,
                    kd_v_s_per_rad: 3.0,
                    integral_limit_v: 4.0,
                    derivative_filter_s: 0.5,
                },
            },
            HostMessage::Torque { on: true },
            HostMessage::Ping,
            HostMessage::StandUp { seed: None },
            HostMessage::StandUp {
                seed: Some(u64::MAX),
            },
        ];
        for m in host {
            assert_eq!(
                HostMessage::decode(&frame_of(&m.encode(200).unwrap())).unwrap(),
                m
            );
        }
        let robot = [
            RobotMessage::State(StateReport {
                time_us: u32::MAX,
                encoder_counts: [9, 8, 7, 6, 5, 4, -3, -2],
                motor_current_10ma: [i16::MIN, -1, 0, 1, 2, i16::MAX],
                energy_uj: 17,
                status: Status {
                    torque_on: true,
                    fault: false,
                    watchdog_tripped: true,
                    estop: false,
                },
            }),
            RobotMessage::Ack {
                acked_kind: MessageKind::Gains.as_byte(),
                result: AckResult::Refused,
            },
            RobotMessage::StoodUp { dead_time_ms: 1 },
        ];
        for m in robot {
            assert_eq!(
                RobotMessage::decode(&frame_of(&m.encode(1).unwrap())).unwrap(),
                m
            );
        }
    }

    #[test]
    fn unit_conversions_saturate() {
        assert_eq!(current_to_wire(1e9), i16::MAX);
        assert_eq!(current_to_wire(-1e9), i16::MIN);
        assert_eq!(current_to_wire(f64::NAN), 0);
        assert_eq!(current_to_wire(-1.234), -123);
        assert_eq!(energy_to_wire(-1.0), 0);
        assert_eq!(energy_to_wire(0.5), 500_000);
        assert!((current_from_wire(-123) + 1.23).abs() < 1e-12);
    }
}
