//! Nothing sent to the robot can ever be outside the joint limits (the host's `TargetFilter`):
//! random controller outputs, NaN, infinities and huge values included, go through
//! `SerialRobot` to an in-process emulator, and every `TARGETS` packet on the wire is decoded
//! and checked: within the limits of `RobotParams` in radians, and within the rate limit of
//! the previous one.

mod common;

use biped_hw::frame::Decoder;
use biped_hw::message::HostMessage;
use biped_hw::{
    Emulator, EmulatorOptions, MessageKind, Port, Received, SerialOptions, SerialRobot,
    TargetFilter,
};
use biped_robot::kinematics::angle_from_count;
use biped_robot::{joint_at, Robot, LEG_JOINTS};
use common::{emulator_options, paper};
use proptest::prelude::*;
use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A link straight into an emulator's protocol engine, recording every byte the host writes.
struct Loopback {
    emulator: Emulator,
    inbox: VecDeque<u8>,
    wire: Arc<Mutex<Vec<u8>>>,
}

impl Port for Loopback {
    fn name(&self) -> &str {
        "loopback"
    }

    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received> {
        if self.inbox.is_empty() {
            std::thread::sleep(timeout.min(Duration::from_millis(1)));
            return Ok(Received::TimedOut);
        }
        let n = buf.len().min(self.inbox.len());
        for b in buf.iter_mut().take(n) {
            *b = self.inbox.pop_front().unwrap_or(0);
        }
        Ok(Received::Bytes(n))
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.wire.lock().unwrap().extend_from_slice(bytes);
        let reply = self.emulator.process(bytes, Instant::now());
        self.inbox.extend(reply);
        Ok(())
    }
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN),
        1 => Just(f64::MIN_POSITIVE),
        2 => -1e30f64..1e30,
        6 => -3.5f64..3.5,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn targets_on_the_wire_are_within_limits_and_rate(
        outputs in proptest::collection::vec(proptest::array::uniform6(wild()), 1..40),
        max_change_rad in 0.01f64..0.5,
    ) {
        let (robot_params, sim) = paper();
        let emulator = Emulator::with_options(robot_params.clone(), sim, 3, EmulatorOptions::default()).unwrap();
        let wire = Arc::new(Mutex::new(Vec::new()));
        let port = Loopback { emulator, inbox: VecDeque::new(), wire: wire.clone() };
        let options = SerialOptions { max_target_change_rad: max_change_rad, ..emulator_options() };
        let mut robot = SerialRobot::connect(Box::new(port), robot_params.clone(), options).unwrap();
        let reset = robot.reset(Some(1)).unwrap();
        let mut nonfinite = 0;
        for t in &outputs {
            nonfinite += t.iter().filter(|x| !x.is_finite()).count() as u64;
            // A wild enough output may make the physics diverge: the error is fine, the bytes
            // already sent are what is checked.
            if robot.step(t).is_err() {
                break;
            }
        }
        let stats = robot.stats();
        prop_assert!(stats.nonfinite_targets <= nonfinite);
        drop(robot);

        let filter = TargetFilter::new(&robot_params, max_change_rad).unwrap();
        let (lo, hi) = filter.limits_counts();
        let mut prev: [i32; LEG_JOINTS] = std::array::from_fn(|i| reset.readings.encoder_counts[i].clamp(lo[i], hi[i]));
        let mut decoder = Decoder::new();
        decoder.push(&wire.lock().unwrap());
        let mut sent = 0;
        while let Some(frame) = decoder.next_frame() {
            if frame.kind != MessageKind::Targets.as_byte() {
                continue;
            }
            let HostMessage::Targets { counts } = HostMessage::decode(&frame).unwrap() else { unreachable!() };
            sent += 1;
            for i in 0..LEG_JOINTS {
                let j = robot_params.joint(joint_at(i).1);
                let a = angle_from_count(counts[i], robot_params.encoder_counts_per_rev);
                prop_assert!(a >= j.lower_limit_rad && a <= j.upper_limit_rad, "joint {} sent {} rad", i, a);
                prop_assert!((counts[i] - prev[i]).abs() <= filter.max_step_counts(), "joint {} jumped {} -> {}", i, prev[i], counts[i]);
            }
            prev = counts;
        }
        prop_assert!(sent >= 1);
        prop_assert_eq!(decoder.stats().crc_errors, 0);
    }
}

#[test]
fn nan_targets_are_counted_and_never_sent() {
    let (robot_params, sim) = paper();
    let emulator =
        Emulator::with_options(robot_params.clone(), sim, 4, EmulatorOptions::default()).unwrap();
    let wire = Arc::new(Mutex::new(Vec::new()));
    let port = Loopback {
        emulator,
        inbox: VecDeque::new(),
        wire: wire.clone(),
    };
    let mut robot = SerialRobot::connect(Box::new(port), robot_params, emulator_options()).unwrap();
    robot.reset(Some(1)).unwrap();
    let held = robot.last_sent_counts();
    robot.step(&[f64::NAN; LEG_JOINTS]).unwrap();
    assert_eq!(robot.stats().nonfinite_targets, LEG_JOINTS as u64);
    assert_eq!(
        robot.last_sent_counts(),
        held,
        "NaN must hold the last target"
    );
    robot.step(&[0.0, 5.0, 0.0, 0.0, -5.0, 0.0]).unwrap();
    let s = robot.stats();
    assert_eq!(s.clamped_targets, 2);
    assert!(s.rate_limited_targets >= 1);
}
