//! A host that is late to read is not a robot that is late to answer: when the host's thread
//! is held up past the reply timeout (a loaded machine) while the robot's reply is already on
//! the line, the reply is taken, not counted lost. Otherwise a run would depend on the wall
//! clock, and the same seed would not give the same bytes.

mod common;

use biped_hw::{Emulator, EmulatorOptions, Port, Received, SerialOptions, SerialRobot};
use biped_robot::Robot;
use common::{emulator_options, paper};
use std::collections::VecDeque;
use std::io;
use std::time::{Duration, Instant};

/// A link into an emulator whose first read after each write comes back empty only after
/// the whole reply timeout and more has passed, with the reply already waiting: the host
/// thread descheduled right after writing.
struct LateReader {
    emulator: Emulator,
    inbox: VecDeque<u8>,
    held_up: Duration,
    just_wrote: bool,
}

impl Port for LateReader {
    fn name(&self) -> &str {
        "late reader"
    }

    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received> {
        if self.just_wrote && !timeout.is_zero() {
            self.just_wrote = false;
            std::thread::sleep(self.held_up);
            return Ok(Received::TimedOut);
        }
        if self.inbox.is_empty() {
            return Ok(Received::TimedOut);
        }
        let n = buf.len().min(self.inbox.len());
        for b in buf.iter_mut().take(n) {
            *b = self.inbox.pop_front().unwrap_or(0);
        }
        Ok(Received::Bytes(n))
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let reply = self.emulator.process(bytes, Instant::now());
        self.inbox.extend(reply);
        self.just_wrote = true;
        Ok(())
    }
}

#[test]
fn a_reply_waiting_on_the_line_at_the_deadline_is_taken_not_lost() {
    let (robot_params, sim) = paper();
    let emulator =
        Emulator::with_options(robot_params.clone(), sim, 3, EmulatorOptions::default()).unwrap();
    let options = SerialOptions {
        reply_timeout_ms: 5,
        ..emulator_options()
    };
    let port = LateReader {
        emulator,
        inbox: VecDeque::new(),
        held_up: Duration::from_millis(3 * options.reply_timeout_ms),
        just_wrote: false,
    };
    let mut robot = SerialRobot::connect(Box::new(port), robot_params, options).unwrap();
    robot.reset(Some(1)).unwrap();
    for _ in 0..5 {
        robot.step(&[0.0; 6]).unwrap();
    }
    let stats = robot.stats();
    assert_eq!(stats.packets_lost, 0, "{stats:?}");
    assert_eq!(stats.stale_replies, 0, "{stats:?}");
}
