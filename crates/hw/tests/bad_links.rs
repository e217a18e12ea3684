//! Bad links: a port that does not exist, a device that does not answer the handshake, one
//! that answers with noise, one that speaks another protocol version, and a robot of another
//! model. Each error names the port (and, for the model, both names), and
//! wherever a link exists the host has sent torque off before giving up.

mod common;

use biped_hw::frame::Frame;
use biped_hw::message::{AckResult, HelloReply, RobotMessage};
use biped_hw::MessageKind;
use biped_hw::{EmulatorOptions, HwError, SerialOptions, SerialRobot};
use common::{emulator_options, fake_device, paper, spawn_emulator};
use std::time::{Duration, Instant};

fn quick() -> SerialOptions {
    SerialOptions {
        handshake_timeout_ms: 300,
        ..emulator_options()
    }
}

fn saw_torque_off(frames: &[Frame]) -> bool {
    frames
        .iter()
        .any(|f| f.kind == MessageKind::Torque.as_byte() && f.payload == [0])
}

#[test]
fn a_port_that_does_not_exist_is_named() {
    let (robot, _) = paper();
    let path = "/dev/biped-no-such-serial-port";
    let e = SerialRobot::open(path, robot, quick())
        .err()
        .expect("no such port");
    assert!(matches!(e, HwError::Open { .. }), "{e:?}");
    assert!(e.to_string().contains(path), "{e}");
}

#[test]
fn a_silent_device_times_out_naming_the_port() {
    let (robot, _) = paper();
    let (path, device) = fake_device(|_| Vec::new());
    let started = Instant::now();
    let e = SerialRobot::open(&path, robot, quick())
        .err()
        .expect("no handshake");
    assert!(started.elapsed() < Duration::from_secs(3));
    assert!(matches!(e, HwError::Timeout { .. }), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains(&path) && text.contains("HELLO_REPLY") && text.contains("300 ms"),
        "{text}"
    );
    let frames = device.join().unwrap();
    assert!(
        frames
            .iter()
            .filter(|f| f.kind == MessageKind::Hello.as_byte())
            .count()
            >= 2,
        "HELLO is repeated"
    );
    assert!(saw_torque_off(&frames), "no torque off was sent");
}

#[test]
fn a_device_answering_noise_times_out() {
    let (robot, _) = paper();
    let mut x: u32 = 12345;
    let (path, device) = fake_device(move |_| {
        (0..40)
            .map(|_| {
                x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
                (x >> 16) as u8
            })
            .chain([0xA5, 0x5A, 0x27, 0x81])
            .collect()
    });
    let e = SerialRobot::open(&path, robot, quick())
        .err()
        .expect("no handshake");
    let text = e.to_string();
    assert!(matches!(e, HwError::Timeout { .. }), "{e:?}");
    assert!(
        text.contains(&path) && text.contains("bytes that were not frames"),
        "{text}"
    );
    assert!(saw_torque_off(&device.join().unwrap()));
}

/// A device that answers the handshake correctly except for `change`, and acknowledges
/// everything else.
fn device_replying(
    change: impl Fn(&mut HelloReply) + Send + 'static,
) -> (String, std::thread::JoinHandle<Vec<Frame>>) {
    let (robot, _) = paper();
    fake_device(move |f| {
        let reply = if f.kind == MessageKind::Hello.as_byte() {
            let mut h = HelloReply {
                version: 1,
                encoder_counts_per_rev: robot.encoder_counts_per_rev,
                leg_joints: 6,
                encoders: 8,
                watchdog_ms: 100,
                model: robot.model.clone(),
            };
            change(&mut h);
            RobotMessage::HelloReply(h)
        } else {
            RobotMessage::Ack {
                acked_kind: f.kind,
                result: AckResult::Ok,
            }
        };
        reply.encode(f.seq).unwrap()
    })
}

#[test]
fn another_protocol_version_is_refused() {
    let (robot, _) = paper();
    let (path, device) = device_replying(|h| h.version = 2);
    let e = SerialRobot::open(&path, robot, quick())
        .err()
        .expect("version mismatch");
    assert!(
        matches!(
            e,
            HwError::VersionMismatch {
                robot: 2,
                host: 1,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains(&path), "{e}");
    assert!(saw_torque_off(&device.join().unwrap()));
}

#[test]
fn another_encoder_resolution_is_refused() {
    let (robot, _) = paper();
    let (path, device) = device_replying(|h| h.encoder_counts_per_rev = 4096);
    let e = SerialRobot::open(&path, robot, quick())
        .err()
        .expect("mismatch");
    let text = e.to_string();
    assert!(
        text.contains("4096") && text.contains("2000") && text.contains(&path),
        "{text}"
    );
    assert!(saw_torque_off(&device.join().unwrap()));
}

#[test]
fn a_robot_of_another_model_is_refused_with_both_names() {
    let (mut robot, sim) = paper();
    let host_params = robot.clone();
    robot.model = "another-biped-2024".into();
    let emu = spawn_emulator(robot, sim, 21, EmulatorOptions::default());
    let e = SerialRobot::open(&emu.path, host_params.clone(), quick())
        .err()
        .expect("model mismatch");
    let text = e.to_string();
    assert!(matches!(e, HwError::ModelMismatch { .. }), "{e:?}");
    assert!(
        text.contains("another-biped-2024")
            && text.contains(&host_params.model)
            && text.contains(&emu.path),
        "{text}"
    );
    let report = emu.join();
    assert!(!report.torque_on);
    assert!(report.stats.torque_off_commands >= 1, "{:?}", report.stats);
    assert_eq!(report.stats.torque_on_commands, 0);
}

#[test]
fn a_robot_that_refuses_stand_up_needs_an_operator() {
    // Real firmware answers STAND_UP "unsupported"; with `Restart::StandUpRequest` that is an
    // error naming the port, and torque stays off.
    let (robot, _) = paper();
    let (path, device) = fake_device(move |f| {
        let reply = match MessageKind::from_byte(f.kind) {
            Some(MessageKind::Hello) => RobotMessage::HelloReply(HelloReply {
                version: 1,
                encoder_counts_per_rev: 2000,
                leg_joints: 6,
                encoders: 8,
                watchdog_ms: 100,
                model: "benbrahim-franklin-1997-biped".into(),
            }),
            Some(MessageKind::Ping | MessageKind::Targets) => {
                RobotMessage::State(biped_hw::message::StateReport {
                    time_us: 0,
                    encoder_counts: [0; 8],
                    motor_current_10ma: [0; 6],
                    energy_uj: 0,
                    status: Default::default(),
                })
            }
            Some(MessageKind::StandUp) => RobotMessage::Ack {
                acked_kind: MessageKind::StandUp.as_byte(),
                result: AckResult::Unsupported,
            },
            _ => RobotMessage::Ack {
                acked_kind: f.kind,
                result: AckResult::Ok,
            },
        };
        reply.encode(f.seq).unwrap()
    });
    let mut host = SerialRobot::open(&path, robot, quick()).expect("connect");
    let e = biped_robot::Robot::reset(&mut host, Some(1)).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("STAND_UP") && text.contains("unsupported") && text.contains(&path),
        "{text}"
    );
    drop(host);
    let frames = device.join().unwrap();
    assert!(
        !frames
            .iter()
            .any(|f| f.kind == MessageKind::Torque.as_byte() && f.payload == [1]),
        "torque was switched on"
    );
}
