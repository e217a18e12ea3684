//! The rules of PROTOCOL.md that an outside implementer found unclear, each checked against
//! the emulator or the host, and the numbers of its section 12 checked against the embedded
//! scenario and the host's code, so that the document stays complete on its own.

mod common;

use biped_hw::frame::{encode_frame, Decoder, Frame, IDLE_GAP_MS};
use biped_hw::message::{
    current_from_wire, AckResult, HelloReply, HostMessage, RobotMessage, StateReport,
};
use biped_hw::{Emulator, EmulatorOptions, Port, Received, SerialLink, SerialOptions};
use biped_hw::{MessageKind, SerialRobot, TargetFilter};
use biped_robot::kinematics::angle_from_count;
use biped_robot::{JointKind, Status};
use common::{fake_device, paper, spawn_emulator};
use std::time::{Duration, Instant};

fn bytes(hex: &str) -> Vec<u8> {
    hex.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("hex byte"))
        .collect()
}

fn emulator() -> Emulator {
    let (robot, sim) = paper();
    Emulator::with_options(robot, sim, 3, EmulatorOptions::default()).unwrap()
}

fn frames(bytes: &[u8]) -> Vec<Frame> {
    let mut d = Decoder::new();
    d.push(bytes);
    std::iter::from_fn(|| d.next_frame()).collect()
}

fn reply(bytes: &[u8]) -> RobotMessage {
    let f = frames(bytes);
    assert_eq!(f.len(), 1, "one reply");
    RobotMessage::decode(&f[0]).unwrap()
}

fn state(bytes: &[u8]) -> StateReport {
    match reply(bytes) {
        RobotMessage::State(s) => s,
        other => panic!("expected STATE, got {other:?}"),
    }
}

fn send(e: &mut Emulator, m: HostMessage, seq: u8, at: Instant) -> Vec<u8> {
    e.process(&m.encode(seq).unwrap(), at)
}

#[test]
fn the_golden_exchanges_are_the_emulators_answers_and_protocol_md_lists_them() {
    let doc = include_str!("../PROTOCOL.md");
    let listed: Vec<(String, Vec<u8>, Vec<u8>)> = doc
        .lines()
        .filter_map(|l| l.trim().strip_prefix("exchange "))
        .map(|l| {
            let (name, rest) = l.split_once(':').expect("`exchange NAME: hex -> hex`");
            let (request, answer) = rest.split_once("->").expect("`->`");
            (name.trim().to_string(), bytes(request), bytes(answer))
        })
        .collect();
    let names: Vec<&str> = listed.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "STAND_UP_BAD_FLAG",
            "GAINS_NEGATIVE_ZERO",
            "UNKNOWN_TYPE",
            "TORQUE_BAD_VALUE"
        ]
    );
    for (name, request, answer) in &listed {
        let mut e = emulator();
        assert_eq!(
            &e.process(request, Instant::now()),
            answer,
            "{name}: the emulator answers otherwise"
        );
    }
    // What they mean, decoded.
    let results: Vec<AckResult> = listed
        .iter()
        .map(|(_, _, a)| match reply(a) {
            RobotMessage::Ack { result, .. } => result,
            other => panic!("{other:?}"),
        })
        .collect();
    use AckResult::*;
    assert_eq!(results, [Invalid, Ok, Unsupported, Invalid]);
    // -0.0 is a valid gain, decoded as itself (it is 0).
    let gains = HostMessage::decode(&frames(&listed[1].1)[0]).unwrap();
    let HostMessage::Gains { gains, .. } = gains else {
        panic!("{gains:?}")
    };
    assert_eq!(gains.kp_v_per_rad, 0.0);
}

/// PROTOCOL.md section 3, step 5: the golden case of the idle gap, each `gap` line's bytes sent
/// with the line quiet for the gap at `|`, then without the pause.
#[test]
fn the_idle_gap_drops_a_lone_marker_as_protocol_md_says() {
    let doc = include_str!("../PROTOCOL.md");
    let cases: Vec<(String, Vec<u8>, Vec<u8>, String)> = doc
        .lines()
        .filter_map(|l| l.trim().strip_prefix("gap "))
        .map(|l| {
            let (name, rest) = l.split_once(':').expect("`gap NAME: hex | hex -> answer`");
            let (sent, answer) = rest.split_once("->").expect("`->`");
            let (before, after) = sent.split_once('|').expect("`|`, the pause");
            (
                name.trim().to_string(),
                bytes(before),
                bytes(after),
                answer.trim().to_string(),
            )
        })
        .collect();
    let names: Vec<&str> = cases.iter().map(|(n, ..)| n.as_str()).collect();
    assert_eq!(names, ["LONE_A5"]);
    for (name, before, after, answer) in &cases {
        assert_eq!(answer, "none", "{name}");
        let t0 = Instant::now();
        let quiet = t0 + Duration::from_millis(IDLE_GAP_MS);
        let mut e = emulator();
        assert!(e.process(before, t0).is_empty(), "{name}: nothing yet");
        assert!(e.line_idle(quiet).is_empty(), "{name}: nothing at the gap");
        assert!(e.process(after, quiet).is_empty(), "{name}: no answer");
        // Without the pause the same bytes are the golden PING, answered with a STATE.
        let mut e = emulator();
        let whole = [before.clone(), after.clone()].concat();
        let golden_ping = doc
            .lines()
            .find_map(|l| l.trim().strip_prefix("golden PING:"))
            .expect("PROTOCOL.md has the golden PING");
        assert_eq!(whole, bytes(golden_ping), "{name}");
        let f = frames(&e.process(&whole, t0));
        assert_eq!(f.len(), 1, "{name}: one answer without the pause");
        assert_eq!((f[0].kind, f[0].seq), (MessageKind::State.as_byte(), 6));
    }
}

#[test]
fn frames_the_robot_does_not_understand_do_not_keep_the_watchdog_from_tripping() {
    let t0 = Instant::now();
    let at = |ms| t0 + Duration::from_millis(ms);
    for feed_with_valid_pings in [true, false] {
        let mut e = emulator();
        let on = send(&mut e, HostMessage::Torque { on: true }, 1, at(0));
        assert!(matches!(
            reply(&on),
            RobotMessage::Ack {
                result: AckResult::Ok,
                ..
            }
        ));
        for (i, ms) in [40u64, 80, 120, 160].into_iter().enumerate() {
            let seq = 2 + i as u8;
            if feed_with_valid_pings {
                send(&mut e, HostMessage::Ping, seq, at(ms));
            } else {
                // An unknown type, and a known type with an invalid payload: both answered.
                let unknown = e.process(&encode_frame(0x07, seq, &[]).unwrap(), at(ms));
                assert!(matches!(
                    reply(&unknown),
                    RobotMessage::Ack {
                        result: AckResult::Unsupported,
                        ..
                    }
                ));
                let invalid = e.process(
                    &encode_frame(MessageKind::Torque.as_byte(), seq, &[9]).unwrap(),
                    at(ms),
                );
                assert!(matches!(
                    reply(&invalid),
                    RobotMessage::Ack {
                        result: AckResult::Invalid,
                        ..
                    }
                ));
            }
        }
        e.poll_watchdog(at(170));
        assert_eq!(
            e.status().watchdog_tripped,
            !feed_with_valid_pings,
            "fed with valid pings: {feed_with_valid_pings}"
        );
    }
}

#[test]
fn targets_while_torque_is_off_are_answered_but_neither_applied_nor_kept() {
    let t0 = Instant::now();
    let at = |ms| t0 + Duration::from_millis(ms);
    let mut e = emulator();
    // Torque on, then the host falls silent and the watchdog trips.
    send(&mut e, HostMessage::Torque { on: true }, 1, at(0));
    let held = state(&send(&mut e, HostMessage::Ping, 2, at(10))).encoder_counts;
    e.poll_watchdog(at(200));
    assert!(e.status().watchdog_tripped && !e.status().torque_on);
    // Targets far from where the joints are: answered by STATE, flags saying why.
    let mut far = [0i32; 6];
    far.copy_from_slice(&held[..6]);
    far[0] += 200;
    let s = state(&send(
        &mut e,
        HostMessage::Targets { counts: far },
        3,
        at(201),
    ));
    assert_eq!(
        s.status,
        Status {
            torque_on: false,
            watchdog_tripped: true,
            ..Status::default()
        }
    );
    assert_eq!(s.motor_current_10ma, [0; 6]);
    // Not kept: the loops hold the joints' present positions, not the far target.
    let cpr = paper().0.encoder_counts_per_rev;
    let hip = e.simulator().current_targets()[0];
    assert!(
        (hip - angle_from_count(held[0], cpr)).abs() < 1e-9,
        "the right hip's target is {hip} rad, where it was {} rad, the far target {} rad",
        angle_from_count(held[0], cpr),
        angle_from_count(far[0], cpr)
    );
    // Torque on clears the trip.
    send(&mut e, HostMessage::Torque { on: true }, 4, at(202));
    let s = state(&send(&mut e, HostMessage::Ping, 5, at(203)));
    assert!(s.status.torque_on && !s.status.watchdog_tripped);
}

#[test]
fn saturated_currents_decode_to_the_ends_of_the_range() {
    let doc = include_str!("../PROTOCOL.md");
    let hex = doc
        .lines()
        .find_map(|l| l.trim().strip_prefix("golden STATE_SATURATED:"))
        .expect("PROTOCOL.md has the golden STATE_SATURATED");
    let s = state(&bytes(hex));
    assert_eq!(current_from_wire(s.motor_current_10ma[0]), -327.68);
    assert_eq!(current_from_wire(s.motor_current_10ma[1]), 327.67);
    assert_eq!(biped_hw::message::current_to_wire(-1e6), i16::MIN);
    assert_eq!(biped_hw::message::current_to_wire(1e6), i16::MAX);
}

/// A false marker promising an 80-byte frame of an unknown type (noise can make one).
const FALSE_HEADER: [u8; 5] = [0xA5, 0x5A, 80, 0x7F, 0];

#[test]
fn a_false_header_holds_a_good_frame_back_at_most_the_idle_gap_on_the_robot_side() {
    let (robot, sim) = paper();
    let emulator = spawn_emulator(robot, sim, 4, EmulatorOptions::default());
    let mut link = SerialLink::open(&emulator.path, 115_200).unwrap();
    let mut request = FALSE_HEADER.to_vec();
    request.extend(HostMessage::Ping.encode(6).unwrap());
    let sent = Instant::now();
    link.write_all(&request).unwrap();
    let mut d = Decoder::new();
    let mut buf = [0u8; 256];
    let answer = loop {
        assert!(
            sent.elapsed() < Duration::from_millis(150),
            "no answer to the PING behind the false header"
        );
        if let Received::Bytes(n) = link.read_some(&mut buf, Duration::from_millis(5)).unwrap() {
            d.push(&buf[..n]);
        }
        if let Some(f) = d.next_frame() {
            break f;
        }
    };
    assert_eq!((answer.kind, answer.seq), (MessageKind::State.as_byte(), 6));
    assert!(sent.elapsed() >= Duration::from_millis(IDLE_GAP_MS));
    drop(link);
    emulator.join();
}

#[test]
fn a_false_header_before_each_reply_does_not_lose_the_exchanges_on_the_host_side() {
    let (robot, _) = paper();
    let model = robot.model.clone();
    let cpr = robot.encoder_counts_per_rev;
    let (path, device) = fake_device(move |f| {
        let answer = match MessageKind::from_byte(f.kind) {
            Some(MessageKind::Hello) => RobotMessage::HelloReply(HelloReply {
                version: 1,
                encoder_counts_per_rev: cpr,
                leg_joints: 6,
                encoders: 8,
                watchdog_ms: 100,
                model: model.clone(),
            }),
            Some(MessageKind::Ping | MessageKind::Targets) => RobotMessage::State(StateReport {
                time_us: 0,
                encoder_counts: [0; 8],
                motor_current_10ma: [0; 6],
                energy_uj: 0,
                status: Status::default(),
            }),
            _ => RobotMessage::Ack {
                acked_kind: f.kind,
                result: AckResult::Ok,
            },
        };
        let mut bytes = FALSE_HEADER.to_vec();
        bytes.extend(answer.encode(f.seq).unwrap());
        bytes
    });
    let options = SerialOptions {
        handshake_timeout_ms: 2000,
        ..common::emulator_options()
    };
    let started = Instant::now();
    let host = SerialRobot::open(&path, robot, options).expect("connects despite the noise");
    assert!(started.elapsed() < Duration::from_millis(1500));
    assert_eq!(host.stats().packets_lost, 0, "{:?}", host.stats());
    drop(host);
    let seen = device.join().unwrap();
    assert_eq!(
        seen.iter()
            .filter(|f| f.kind == MessageKind::Hello.as_byte())
            .count(),
        1,
        "the first HELLO_REPLY was found, not waited out"
    );
}

/// The table rows of PROTOCOL.md section 12 whose first cell is `first`.
fn row(doc: &str, first: &str) -> Vec<String> {
    let section = doc
        .split("## 12.")
        .nth(1)
        .expect("PROTOCOL.md has section 12");
    section
        .lines()
        .map(|l| {
            l.trim()
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>()
        })
        .find(|cells| cells[0] == first)
        .unwrap_or_else(|| panic!("section 12 has a row `{first}`"))
}

fn number(cell: &str) -> f64 {
    cell.split_whitespace()
        .next()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("`{cell}` starts with a number"))
}

#[test]
fn section_12_gives_the_numbers_the_host_uses() {
    let doc = include_str!("../PROTOCOL.md");
    let (robot, _) = paper();
    let options = SerialOptions::default();
    assert_eq!(
        number(&row(doc, "`control_period_s`")[1]),
        robot.control_period_s
    );
    assert_eq!(number(&row(doc, "`pid_period_s`")[1]), robot.pid_period_s);
    assert_eq!(
        number(&row(doc, "`encoder_counts_per_rev`")[1]),
        robot.encoder_counts_per_rev as f64
    );
    assert_eq!(
        number(&row(doc, "`watchdog_ms`")[1]),
        EmulatorOptions::default().watchdog_ms as f64
    );
    let change = row(doc, "`max_target_change_rad`");
    assert_eq!(number(&change[1]), options.max_target_change_rad);
    let filter = TargetFilter::new(&robot, options.max_target_change_rad).unwrap();
    assert!(
        change[1].contains(&format!("({} counts", filter.max_step_counts())),
        "{change:?}"
    );
    let (lower, upper) = filter.limits_counts();
    let standing = biped_sim::Simulator::new(robot.clone(), paper().1, 0)
        .unwrap()
        .current_targets();
    for (name, kind, i) in [
        ("hip", JointKind::Hip, 0),
        ("knee", JointKind::Knee, 1),
        ("ankle", JointKind::Ankle, 2),
    ] {
        let cells = row(doc, name);
        let j = robot.joint(kind);
        assert_eq!(cells[1], format!("{i}, {}", i + 3), "{name}");
        let want = [
            j.lower_limit_rad,
            j.upper_limit_rad,
            lower[i] as f64,
            upper[i] as f64,
            j.pid.kp_v_per_rad,
            j.pid.ki_v_per_rad_s,
            j.pid.kd_v_s_per_rad,
            j.pid.integral_limit_v,
            j.pid.derivative_filter_s,
            (standing[i] * cpr_per_rad(&robot)).round(),
        ];
        let got: Vec<f64> = cells[2..].iter().map(|c| number(c)).collect();
        assert_eq!(got, want, "{name}");
        assert_eq!(lower[i], lower[i + 3]);
        assert_eq!(standing[i], standing[i + 3]);
    }
}

fn cpr_per_rad(robot: &biped_robot::RobotParams) -> f64 {
    robot.encoder_counts_per_rev as f64 / std::f64::consts::TAU
}
