//! Helpers shared by the integration tests: the paper's scenario, an emulator on a
//! pseudo-terminal in a thread, and host options for running against it.

#![allow(dead_code)]

use biped_hw::frame::{Decoder, Frame};
use biped_hw::{
    open_pty, Emulator, EmulatorOptions, EmulatorReport, HwError, Port, Received, SerialOptions,
};
use biped_robot::{Check, RobotParams, SimParams};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The `robot` and `sim` sections of scenarios/paper.json, validated.
pub fn paper() -> (RobotParams, SimParams) {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../../../../scenarios/paper.json")).unwrap();
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).unwrap();
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).unwrap();
    robot
        .validate(&Check::new("paper.json").at("robot"))
        .unwrap();
    sim.validate(
        &Check::new("paper.json").at("sim"),
        robot.control_period_s,
        robot.pid_period_s,
    )
    .unwrap();
    (robot, sim)
}

pub struct RunningEmulator {
    pub path: String,
    pub stop: Arc<AtomicBool>,
    pub handle: JoinHandle<Result<EmulatorReport, HwError>>,
}

impl RunningEmulator {
    /// Wait for the emulator to end (the host hung up); give up after 10 s.
    pub fn join(self) -> EmulatorReport {
        let deadline = Instant::now() + Duration::from_secs(10);
        while !self.handle.is_finished() {
            if Instant::now() > deadline {
                self.stop.store(true, std::sync::atomic::Ordering::SeqCst);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.handle
            .join()
            .expect("emulator thread")
            .expect("emulator run")
    }
}

/// An emulator of `robot` on a fresh pseudo-terminal, running in a thread.
pub fn spawn_emulator(
    robot: RobotParams,
    sim: SimParams,
    seed: u64,
    options: EmulatorOptions,
) -> RunningEmulator {
    let mut emulator = Emulator::with_options(robot, sim, seed, options).expect("emulator");
    let mut pty = open_pty().expect("pty");
    let path = pty.slave_path().to_string();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let handle = std::thread::spawn(move || emulator.run(&mut pty, &flag));
    RunningEmulator { path, stop, handle }
}

/// Host options for the emulator: as fast as replies come, stand-up requests for restarts.
pub fn emulator_options() -> SerialOptions {
    SerialOptions::emulator()
}

/// A scripted device on a pseudo-terminal: `respond` answers each good frame with bytes. The
/// thread returns every frame it received once the host hangs up (or after 10 s).
pub fn fake_device(
    mut respond: impl FnMut(&Frame) -> Vec<u8> + Send + 'static,
) -> (String, JoinHandle<Vec<Frame>>) {
    let mut pty = open_pty().expect("pty");
    let path = pty.slave_path().to_string();
    let handle = std::thread::spawn(move || {
        let mut decoder = Decoder::new();
        let mut frames = Vec::new();
        let mut buf = [0u8; 256];
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            match pty.read_some(&mut buf, Duration::from_millis(2)) {
                Ok(Received::Bytes(n)) => {
                    decoder.push(&buf[..n]);
                    while let Some(f) = decoder.next_frame() {
                        let reply = respond(&f);
                        frames.push(f);
                        if !reply.is_empty() && pty.write_all(&reply).is_err() {
                            return frames;
                        }
                    }
                }
                Ok(Received::TimedOut) => {}
                Ok(Received::HungUp) | Err(_) => break,
            }
        }
        frames
    });
    (path, handle)
}
