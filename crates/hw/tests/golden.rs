//! Golden packets (PROTOCOL.md section 11): a fixed byte string for every message of
//! PROTOCOL.md, encoded from its value and decoded back to it, and the same strings listed in
//! PROTOCOL.md, so that the document a firmware author works from cannot drift from the code.

use biped_hw::frame::Decoder;
use biped_hw::message::{AckResult, HelloReply, HostMessage, RobotMessage, StateReport, WireGains};
use biped_robot::Status;
use std::collections::BTreeMap;

fn bytes(hex: &str) -> Vec<u8> {
    hex.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("hex byte"))
        .collect()
}

enum Golden {
    Host(u8, HostMessage),
    Robot(u8, RobotMessage),
}

fn goldens() -> Vec<(&'static str, Golden, &'static str)> {
    use Golden::*;
    vec![
        ("HELLO", Host(1, HostMessage::Hello { version: 1 }), "a5 5a 02 01 01 01 00 3a 27"),
        (
            "TARGETS",
            Host(2, HostMessage::Targets { counts: [64, -127, 32, -1, 0, 300] }),
            "a5 5a 18 02 02 40 00 00 00 81 ff ff ff 20 00 00 00 ff ff ff ff 00 00 00 00 2c 01 00 00 c4 98",
        ),
        (
            "GAINS",
            Host(
                3,
                HostMessage::Gains {
                    joint: 1,
                    gains: WireGains {
                        kp_v_per_rad: 360.0,
                        ki_v_per_rad_s: 0.5,
                        kd_v_s_per_rad: 2.0,
                        integral_limit_v: 12.0,
                        derivative_filter_s: 0.00390625,
                    },
                },
            ),
            "a5 5a 15 03 03 01 00 00 b4 43 00 00 00 3f 00 00 00 40 00 00 40 41 00 00 80 3b 31 39",
        ),
        ("TORQUE_ON", Host(4, HostMessage::Torque { on: true }), "a5 5a 01 04 04 01 51 f2"),
        ("TORQUE_OFF", Host(5, HostMessage::Torque { on: false }), "a5 5a 01 04 05 00 41 d1"),
        ("PING", Host(6, HostMessage::Ping), "a5 5a 00 05 06 af 53"),
        (
            "STAND_UP",
            Host(7, HostMessage::StandUp { seed: Some(42) }),
            "a5 5a 09 06 07 01 2a 00 00 00 00 00 00 00 1d 70",
        ),
        (
            "HELLO_REPLY",
            Robot(
                1,
                RobotMessage::HelloReply(HelloReply {
                    version: 1,
                    encoder_counts_per_rev: 2000,
                    leg_joints: 6,
                    encoders: 8,
                    watchdog_ms: 100,
                    model: "benbrahim-franklin-1997-biped".into(),
                }),
            ),
            "a5 5a 27 81 01 01 00 d0 07 00 00 06 08 64 00 62 65 6e 62 72 61 68 69 6d 2d 66 72 61 6e 6b 6c \
             69 6e 2d 31 39 39 37 2d 62 69 70 65 64 2b c4",
        ),
        (
            "STATE",
            Robot(
                2,
                RobotMessage::State(StateReport {
                    time_us: 1_000_000,
                    encoder_counts: [64, -127, 32, -1, 0, 300, 273, -273],
                    motor_current_10ma: [150, -20, 5, 0, -1, 1200],
                    energy_uj: 123_456,
                    status: Status { torque_on: true, ..Status::default() },
                }),
            ),
            "a5 5a 35 82 02 40 42 0f 00 40 00 00 00 81 ff ff ff 20 00 00 00 ff ff ff ff 00 00 00 00 2c 01 \
             00 00 11 01 00 00 ef fe ff ff 96 00 ec ff 05 00 00 00 ff ff b0 04 40 e2 01 00 01 5b 39",
        ),
        (
            "ACK",
            Robot(4, RobotMessage::Ack { acked_kind: 0x04, result: AckResult::Ok }),
            "a5 5a 02 83 04 04 00 6f 03",
        ),
        (
            "STATE_SATURATED",
            Robot(
                11,
                RobotMessage::State(StateReport {
                    time_us: 1_000_000,
                    encoder_counts: [64, -127, 32, -1, 0, 300, 273, -273],
                    motor_current_10ma: [i16::MIN, i16::MAX, 0, 0, 0, 0],
                    energy_uj: 0,
                    status: Status { torque_on: true, ..Status::default() },
                }),
            ),
            "a5 5a 35 82 0b 40 42 0f 00 40 00 00 00 81 ff ff ff 20 00 00 00 ff ff ff ff 00 00 00 00 2c 01 \
             00 00 11 01 00 00 ef fe ff ff 00 80 ff 7f 00 00 00 00 00 00 00 00 00 00 00 00 01 d6 9b",
        ),
        ("STOOD_UP", Robot(7, RobotMessage::StoodUp { dead_time_ms: 30_000 }), "a5 5a 04 84 07 30 75 00 00 4c 9a"),
        (
            "ACK_UNSUPPORTED",
            Robot(7, RobotMessage::Ack { acked_kind: 0x06, result: AckResult::Unsupported }),
            "a5 5a 02 83 07 06 01 7c 2c",
        ),
    ]
}

#[test]
fn every_golden_packet_encodes_and_decodes() {
    for (name, golden, hex) in goldens() {
        let want = bytes(hex);
        let mut d = Decoder::new();
        d.push(&want);
        let frame = d
            .next_frame()
            .unwrap_or_else(|| panic!("{name}: the decoder found no frame"));
        assert_eq!(d.pending_len(), 0, "{name}: bytes left over");
        match golden {
            Golden::Host(seq, m) => {
                assert_eq!(m.encode(seq).unwrap(), want, "{name} encodes differently");
                assert_eq!(frame.seq, seq, "{name}");
                assert_eq!(
                    HostMessage::decode(&frame).unwrap(),
                    m,
                    "{name} decodes differently"
                );
            }
            Golden::Robot(seq, m) => {
                assert_eq!(m.encode(seq).unwrap(), want, "{name} encodes differently");
                assert_eq!(frame.seq, seq, "{name}");
                assert_eq!(
                    RobotMessage::decode(&frame).unwrap(),
                    m,
                    "{name} decodes differently"
                );
            }
        }
    }
}

#[test]
fn every_message_type_has_a_golden_packet() {
    let mut kinds: Vec<u8> = goldens().iter().map(|(_, _, hex)| bytes(hex)[3]).collect();
    kinds.sort();
    kinds.dedup();
    assert_eq!(
        kinds,
        vec![0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x81, 0x82, 0x83, 0x84]
    );
}

#[test]
fn a_corrupted_golden_packet_is_rejected() {
    for (name, _, hex) in goldens() {
        let good = bytes(hex);
        for i in 2..good.len() {
            let mut bad = good.clone();
            bad[i] ^= 0x01;
            let mut d = Decoder::new();
            d.push(&bad);
            // A following idle line lets a false length run out.
            d.push(&[0u8; biped_hw::frame::MAX_FRAME]);
            assert_eq!(
                d.next_frame(),
                None,
                "{name} with byte {i} flipped was accepted"
            );
        }
    }
}

#[test]
fn protocol_md_lists_exactly_these_packets() {
    let doc = include_str!("../PROTOCOL.md");
    let listed: BTreeMap<String, Vec<u8>> = doc
        .lines()
        .filter_map(|l| l.trim().strip_prefix("golden "))
        .map(|l| {
            let (name, hex) = l.split_once(':').expect("`golden NAME: hex`");
            (name.trim().to_string(), bytes(hex))
        })
        .collect();
    let ours: BTreeMap<String, Vec<u8>> = goldens()
        .into_iter()
        .map(|(n, _, h)| (n.to_string(), bytes(h)))
        .collect();
    assert_eq!(listed, ours);
}
