//! A robot emulator: it answers the wire protocol exactly as PROTOCOL.md says the robot's
//! firmware does, with `biped_sim::Simulator` in place of the hardware.
//!
//! Each `TARGETS` packet advances the simulation one control period and is answered with the
//! state at its end; nothing else advances it, so the emulator never depends on the wall
//! clock, except for its watchdog (torque off after `watchdog_ms` without a valid command,
//! as on the robot). `STAND_UP` resets the simulation to standing and reports the dead time a
//! human restart would have taken (section 4.3: the restarts added about 3 hours to 3 hours
//! of walking), without waiting for it.
//!
//! The emulated robot may differ from the learner's model through `SimParams.imperfections`
//! (encoder noise, latency, backlash, asymmetry, bending cart bars). For testing the link,
//! `fault_rate` corrupts (one bit flipped), drops or delays each byte sent or received with
//! that probability, drawn from a seeded ChaCha8 generator.
//!
//! PID gains (`GAINS`) are checked, recorded and acknowledged, but the simulated PID loops keep
//! the gains of the emulator's `RobotParams`: `biped_sim::Simulator` offers no way to change
//! them. `EmulatorStats::gains_differing` counts gains that differ from those.

use crate::error::HwError;
use crate::frame::{Decoder, Frame, IDLE_GAP_MS};
use crate::kind::MessageKind;
use crate::message::{
    current_to_wire, energy_to_wire, AckResult, HelloReply, HostMessage, ProtocolError,
    RobotMessage, StateReport, WireGains, MAX_MODEL_NAME, PROTOCOL_VERSION,
};
use crate::port::{Port, Received};
use crate::safety::TargetFilter;
use biped_robot::kinematics::angle_from_count;
use biped_robot::{
    joint_at, Check, JointTargets, Readings, Robot, RobotParams, SimParams, Status, ENCODERS,
    LEG_JOINTS,
};
use biped_sim::Simulator;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often the run loop looks at its watchdog and the stop flag while the line is quiet.
const POLL_INTERVAL: Duration = Duration::from_millis(2);

/// Settings of the emulator. The defaults are those of PROTOCOL.md.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorOptions {
    /// Torque off after this long without a valid command while torque is on (100 ms: ten
    /// control periods, short enough that a robot whose host died falls limp at once).
    pub watchdog_ms: u16,
    /// Mean dead time of a restart by a human (30 s to notice the fall, lift the robot, set its
    /// feet and hands and press Enter; the paper's 3 hours of dead time over its hardware run).
    pub restart_dead_time_s: f64,
    /// Each restart's dead time is the mean times a factor uniform in [1 - spread, 1 + spread].
    pub restart_dead_time_spread: f64,
    /// Probability that each byte sent or received is corrupted, dropped or delayed.
    pub fault_rate: f64,
    /// A delayed byte waits between 1 ms and this long.
    pub max_fault_delay_ms: u64,
}

impl Default for EmulatorOptions {
    fn default() -> Self {
        EmulatorOptions {
            watchdog_ms: 100,
            restart_dead_time_s: 30.0,
            restart_dead_time_spread: 0.5,
            fault_rate: 0.0,
            max_fault_delay_ms: 5,
        }
    }
}

/// What the emulator has seen and done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct EmulatorStats {
    /// Frames from the host whose CRC checked.
    pub frames_received: u64,
    /// Replies sent to the host.
    pub frames_sent: u64,
    /// Candidate frames from the host whose CRC did not check.
    pub crc_errors: u64,
    /// Start markers from the host followed by a length not allowed for the message type.
    pub bad_headers: u64,
    /// Times the decoder lost the frame boundary and searched for a marker.
    pub resyncs: u64,
    /// Bytes from the host thrown away while searching.
    pub bytes_discarded: u64,
    /// Frames with a good CRC but an invalid payload (answered `ACK invalid`).
    pub invalid_commands: u64,
    /// Frames of a type this robot does not know (answered `ACK unsupported`).
    pub unsupported_commands: u64,
    /// `TARGETS` packets, each one control period of simulation.
    pub control_periods: u64,
    /// Target counts beyond the robot's own joint limits, clamped by the robot (the host's
    /// filter should make this zero).
    pub targets_out_of_limits: u64,
    /// `PING` messages answered.
    pub pings: u64,
    /// `STAND_UP` requests.
    pub stand_ups: u64,
    /// `TORQUE` on requests, refused ones included.
    pub torque_on_commands: u64,
    /// `TORQUE` off requests.
    pub torque_off_commands: u64,
    /// Valid `GAINS` messages.
    pub gains_received: u64,
    /// Gains received that differ from the emulated robot's own (they are not applied).
    pub gains_differing: u64,
    /// Times the watchdog switched torque off.
    pub watchdog_trips: u64,
    /// Times the simulation diverged (reported as a fault until the next stand-up).
    pub faults: u64,
    /// Bytes, either direction, with one bit flipped by the fault injector.
    pub bytes_corrupted: u64,
    /// Bytes, either direction, dropped by the fault injector.
    pub bytes_dropped: u64,
    /// Bytes, either direction, held back 1 ms to `max_fault_delay_ms` by the fault injector.
    pub bytes_delayed: u64,
}

/// Why `run` returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The host closed its end of the link.
    HostHungUp,
    /// The stop flag was set (Ctrl-C).
    Stopped,
}

/// The outcome of `run`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmulatorReport {
    /// Why it returned.
    pub ended: Ended,
    /// The counts at the end.
    pub stats: EmulatorStats,
    /// Whether the emulated robot's torque was on at the end (the host should leave it off).
    pub torque_on: bool,
}

/// The emulated robot: protocol engine, simulation and fault injection.
pub struct Emulator {
    robot: RobotParams,
    options: EmulatorOptions,
    sim: Simulator,
    /// Start seeds of stand-ups and dead-time factors.
    seeds: ChaCha8Rng,
    /// Byte faults, on a stream of their own so that faults do not change the physics.
    faults: ChaCha8Rng,
    decoder: Decoder,
    lower_counts: [i32; LEG_JOINTS],
    upper_counts: [i32; LEG_JOINTS],
    torque_on: bool,
    watchdog_tripped: bool,
    fault: bool,
    last_command: Option<Instant>,
    clock_us: u64,
    period_us: u64,
    energy_since_report_j: f64,
    last: Readings,
    gains: [Option<WireGains>; LEG_JOINTS],
    stats: EmulatorStats,
}

/// Check the emulator's options, then that the robot's model name fits in the handshake.
fn validate_options(options: &EmulatorOptions, robot: &RobotParams) -> Result<(), HwError> {
    let bad =
        |field: &str, problem: String| HwError::Emulator(format!("option `{field}` {problem}"));
    if !(0.0..=1.0).contains(&options.fault_rate) {
        return Err(bad(
            "fault_rate",
            format!("= {}: must be a probability in [0, 1]", options.fault_rate),
        ));
    }
    if options.watchdog_ms == 0 {
        return Err(bad("watchdog_ms", "= 0: must be at least 1 ms".into()));
    }
    if !(options.restart_dead_time_s.is_finite()
        && options.restart_dead_time_s >= 0.0
        && options.restart_dead_time_s < 3600.0)
    {
        return Err(bad(
            "restart_dead_time_s",
            format!("= {}: must be in [0, 3600) s", options.restart_dead_time_s),
        ));
    }
    if !(0.0..=1.0).contains(&options.restart_dead_time_spread) {
        return Err(bad(
            "restart_dead_time_spread",
            format!("= {}: must be in [0, 1]", options.restart_dead_time_spread),
        ));
    }
    if options.max_fault_delay_ms == 0 || options.max_fault_delay_ms > 1000 {
        return Err(bad(
            "max_fault_delay_ms",
            format!("= {}: must be in [1, 1000] ms", options.max_fault_delay_ms),
        ));
    }
    if robot.model.len() > MAX_MODEL_NAME {
        return Err(bad(
            "robot.model",
            format!(
                "is {} bytes: the handshake carries at most {MAX_MODEL_NAME}",
                robot.model.len()
            ),
        ));
    }
    Ok(())
}

impl Emulator {
    /// An emulator with the default options and the given byte fault rate.
    pub fn new(
        robot: RobotParams,
        sim: SimParams,
        seed: u64,
        fault_rate: f64,
    ) -> Result<Emulator, HwError> {
        Emulator::with_options(
            robot,
            sim,
            seed,
            EmulatorOptions {
                fault_rate,
                ..EmulatorOptions::default()
            },
        )
    }

    /// An emulator with these options. The robot and simulation parameters and the options are
    /// checked first; the simulated robot starts standing, with torque off, and `seed` seeds
    /// the simulation, the stand-ups and the byte faults.
    pub fn with_options(
        robot: RobotParams,
        sim: SimParams,
        seed: u64,
        options: EmulatorOptions,
    ) -> Result<Emulator, HwError> {
        let check = Check::new("emulator");
        robot.validate(&check.at("robot"))?;
        sim.validate(&check.at("sim"), robot.control_period_s, robot.pid_period_s)?;
        validate_options(&options, &robot)?;
        // The robot's own limits in counts, computed as the host's filter does: the firmware
        // clamps too and never trusts the host.
        let (lower_counts, upper_counts) =
            TargetFilter::new(&robot, robot.encoder_resolution_rad())?.limits_counts();
        let mut seeds = ChaCha8Rng::seed_from_u64(seed);
        let mut faults = ChaCha8Rng::seed_from_u64(seed);
        faults.set_stream(1);
        let mut simulator = Simulator::new(robot.clone(), sim, seed)
            .map_err(|e| HwError::Emulator(e.to_string()))?;
        let first = simulator
            .reset(Some(seeds.random()))
            .map_err(|e| HwError::Emulator(e.to_string()))?;
        // A robot boots with its motors unpowered.
        simulator
            .set_torque(false)
            .map_err(|e| HwError::Emulator(e.to_string()))?;
        let period_us = (robot.control_period_s * 1e6).round() as u64;
        Ok(Emulator {
            robot,
            options,
            sim: simulator,
            seeds,
            faults,
            decoder: Decoder::new(),
            lower_counts,
            upper_counts,
            torque_on: false,
            watchdog_tripped: false,
            fault: false,
            last_command: None,
            clock_us: 0,
            period_us,
            energy_since_report_j: 0.0,
            last: first.readings,
            gains: [None; LEG_JOINTS],
            stats: EmulatorStats::default(),
        })
    }

    /// What the emulator has seen and done so far, its decoder's counts included.
    pub fn stats(&self) -> EmulatorStats {
        let d = self.decoder.stats();
        EmulatorStats {
            crc_errors: d.crc_errors,
            bad_headers: d.bad_headers,
            resyncs: d.resyncs,
            bytes_discarded: d.bytes_discarded,
            ..self.stats
        }
    }

    /// The status flags the next state report would carry (`estop` is never set).
    pub fn status(&self) -> Status {
        Status {
            torque_on: self.torque_on,
            fault: self.fault,
            watchdog_tripped: self.watchdog_tripped,
            estop: false,
        }
    }

    /// The simulation behind the emulator (its ground truth is for tests and evaluation).
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The gains last received for each leg joint.
    pub fn gains_received(&self) -> [Option<WireGains>; LEG_JOINTS] {
        self.gains
    }

    /// The protocol engine without I/O or byte faults: take bytes from the host, return the
    /// bytes of the replies. `now` drives the watchdog.
    pub fn process(&mut self, bytes: &[u8], now: Instant) -> Vec<u8> {
        self.decoder.push(bytes);
        let mut out = Vec::new();
        while let Some(frame) = self.decoder.next_frame() {
            self.answer(&frame, now, &mut out);
        }
        out
    }

    /// The line from the host has been quiet for the idle gap (PROTOCOL.md, section 3): an
    /// incomplete frame held is false; answer the good frames it was holding back.
    pub fn line_idle(&mut self, now: Instant) -> Vec<u8> {
        let mut out = Vec::new();
        for frame in self.decoder.line_idle() {
            self.answer(&frame, now, &mut out);
        }
        out
    }

    /// Handle one good frame and append the reply's bytes to `out`. Only a frame that is a
    /// valid message feeds the watchdog: an unknown type or an invalid payload is answered
    /// but does not keep torque on (PROTOCOL.md, section 7).
    fn answer(&mut self, frame: &Frame, now: Instant, out: &mut Vec<u8>) {
        self.stats.frames_received += 1;
        self.poll_watchdog(now);
        let reply = match HostMessage::decode(frame) {
            Ok(msg) => {
                self.last_command = Some(now);
                self.handle(msg, now)
            }
            Err(ProtocolError::UnknownType { kind }) => {
                self.stats.unsupported_commands += 1;
                RobotMessage::Ack {
                    acked_kind: kind,
                    result: AckResult::Unsupported,
                }
            }
            Err(_) => {
                self.stats.invalid_commands += 1;
                RobotMessage::Ack {
                    acked_kind: frame.kind,
                    result: AckResult::Invalid,
                }
            }
        };
        // Our replies are all within the protocol's sizes (the model name was checked in
        // `new`), so encoding cannot fail; if it somehow did, no reply is the safe answer.
        if let Ok(bytes) = reply.encode(frame.seq) {
            out.extend_from_slice(&bytes);
            self.stats.frames_sent += 1;
        }
    }

    /// Switch torque off if it is on and no valid command came for `watchdog_ms`.
    pub fn poll_watchdog(&mut self, now: Instant) {
        let limit = Duration::from_millis(self.options.watchdog_ms as u64);
        if let (true, Some(last)) = (self.torque_on, self.last_command) {
            if now.saturating_duration_since(last) > limit {
                self.set_torque(false);
                self.watchdog_tripped = true;
                self.stats.watchdog_trips += 1;
            }
        }
    }

    fn set_torque(&mut self, on: bool) {
        self.torque_on = on;
        // The simulator's set_torque cannot fail.
        let _ = self.sim.set_torque(on);
    }

    fn handle(&mut self, msg: HostMessage, now: Instant) -> RobotMessage {
        match msg {
            // The version check is the host's: we state ours and it decides.
            HostMessage::Hello { .. } => RobotMessage::HelloReply(HelloReply {
                version: PROTOCOL_VERSION,
                encoder_counts_per_rev: self.robot.encoder_counts_per_rev,
                leg_joints: LEG_JOINTS as u8,
                encoders: ENCODERS as u8,
                watchdog_ms: self.options.watchdog_ms,
                model: self.robot.model.clone(),
            }),
            HostMessage::Targets { counts } => {
                self.advance(&counts);
                RobotMessage::State(self.report())
            }
            HostMessage::Ping => {
                self.stats.pings += 1;
                RobotMessage::State(self.report())
            }
            HostMessage::Gains { joint, gains } => {
                self.stats.gains_received += 1;
                let own = WireGains::from_params(&self.robot.joint(joint_at(joint as usize).1).pid);
                if own != gains {
                    self.stats.gains_differing += 1;
                }
                self.gains[joint as usize] = Some(gains);
                RobotMessage::Ack {
                    acked_kind: MessageKind::Gains.as_byte(),
                    result: AckResult::Ok,
                }
            }
            HostMessage::Torque { on } => {
                if on {
                    self.stats.torque_on_commands += 1;
                    if self.fault {
                        return RobotMessage::Ack {
                            acked_kind: MessageKind::Torque.as_byte(),
                            result: AckResult::Refused,
                        };
                    }
                    self.watchdog_tripped = false;
                    self.last_command = Some(now);
                } else {
                    self.stats.torque_off_commands += 1;
                }
                self.set_torque(on);
                RobotMessage::Ack {
                    acked_kind: MessageKind::Torque.as_byte(),
                    result: AckResult::Ok,
                }
            }
            HostMessage::StandUp { seed } => self.stand_up(seed),
        }
    }

    /// One control period with these targets (clamped to the robot's own limits). While
    /// torque is off they are not applied (PROTOCOL.md, `TARGETS`): the loops are given the
    /// joints' present positions, so that nothing winds up towards targets the motors never
    /// drove and torque on starts from where the joints are.
    fn advance(&mut self, counts: &[i32; LEG_JOINTS]) {
        let cpr = self.robot.encoder_counts_per_rev;
        let mut targets: JointTargets = [0.0; LEG_JOINTS];
        for (i, target) in targets.iter_mut().enumerate() {
            let c = counts[i].clamp(self.lower_counts[i], self.upper_counts[i]);
            if c != counts[i] {
                self.stats.targets_out_of_limits += 1;
            }
            *target = if self.torque_on {
                angle_from_count(c, cpr)
            } else {
                angle_from_count(self.last.encoder_counts[i], cpr)
            };
        }
        self.stats.control_periods += 1;
        self.clock_us += self.period_us;
        if self.fault {
            // Diverged physics is not stepped again; the robot reports its fault until a
            // stand-up rebuilds it.
            return;
        }
        match self.sim.step(&targets) {
            Ok(r) => {
                self.energy_since_report_j += r.energy_j;
                self.last = r;
            }
            Err(_) => {
                self.fault = true;
                self.stats.faults += 1;
                self.set_torque(false);
            }
        }
    }

    fn report(&mut self) -> StateReport {
        let currents = if self.torque_on {
            self.last.motor_current_a
        } else {
            [0.0; LEG_JOINTS]
        };
        let s = StateReport {
            // The wire's clock wraps at 2^32 us; the truncation is that wrap.
            time_us: self.clock_us as u32,
            encoder_counts: self.last.encoder_counts,
            motor_current_10ma: currents.map(current_to_wire),
            energy_uj: energy_to_wire(self.energy_since_report_j),
            status: self.status(),
        };
        self.energy_since_report_j = 0.0;
        s
    }

    fn stand_up(&mut self, seed: Option<u64>) -> RobotMessage {
        let seed = seed.unwrap_or_else(|| self.seeds.random());
        match self.sim.reset(Some(seed)) {
            Ok(r) => {
                self.last = r.readings;
                self.fault = false;
            }
            Err(_) => {
                self.fault = true;
                self.stats.faults += 1;
            }
        }
        // The simulator comes back with torque on; the robot keeps the host's setting.
        let on = self.torque_on && !self.fault;
        self.set_torque(on);
        self.energy_since_report_j = 0.0;
        let spread = self.options.restart_dead_time_spread;
        let factor = if spread > 0.0 {
            self.seeds.random_range(1.0 - spread..=1.0 + spread)
        } else {
            1.0
        };
        let dead_time_ms = (self.options.restart_dead_time_s * factor * 1000.0).round() as u32;
        self.clock_us += dead_time_ms as u64 * 1000;
        self.stats.stand_ups += 1;
        RobotMessage::StoodUp { dead_time_ms }
    }

    /// Serve `port` until the host hangs up or `stop` is set.
    pub fn run(
        &mut self,
        port: &mut dyn Port,
        stop: &AtomicBool,
    ) -> Result<EmulatorReport, HwError> {
        let mut buf = [0u8; 256];
        let idle_gap = Duration::from_millis(IDLE_GAP_MS);
        let mut last_byte = Instant::now();
        let ended = loop {
            if stop.load(Ordering::SeqCst) {
                break Ended::Stopped;
            }
            self.poll_watchdog(Instant::now());
            let n = match port.read_some(&mut buf, POLL_INTERVAL) {
                Ok(Received::Bytes(n)) => {
                    last_byte = Instant::now();
                    n.min(buf.len())
                }
                Ok(Received::TimedOut) => {
                    if self.decoder.pending_len() > 0 && last_byte.elapsed() >= idle_gap {
                        let reply = self.line_idle(Instant::now());
                        match self.send(port, &reply) {
                            Ok(()) => {}
                            Err(e) if is_hang_up(&e) => break Ended::HostHungUp,
                            Err(e) => {
                                return Err(HwError::Io {
                                    port: port.name().to_string(),
                                    what: "write to the host".into(),
                                    source: e,
                                })
                            }
                        }
                    }
                    continue;
                }
                Ok(Received::HungUp) => break Ended::HostHungUp,
                Err(e) => {
                    return Err(HwError::Io {
                        port: port.name().to_string(),
                        what: "read from the host".into(),
                        source: e,
                    })
                }
            };
            match self.receive(port, &buf[..n]) {
                Ok(()) => {}
                Err(e) if is_hang_up(&e) => break Ended::HostHungUp,
                Err(e) => {
                    return Err(HwError::Io {
                        port: port.name().to_string(),
                        what: "write to the host".into(),
                        source: e,
                    })
                }
            }
        };
        Ok(EmulatorReport {
            ended,
            stats: self.stats(),
            torque_on: self.torque_on,
        })
    }

    /// Serve host after host on `pty` until `stop` is set: each host is served by a fresh
    /// emulator from `boot` (the robot as it boots, so a host's run does not depend on the
    /// hosts before it), and `on_hang_up` hears each host's end with that emulator's report.
    /// Returns the last report, which ended `Stopped`.
    #[cfg(unix)]
    pub fn serve(
        pty: &mut crate::pty::Pty,
        stop: &AtomicBool,
        boot: &mut dyn FnMut() -> Result<Emulator, HwError>,
        on_hang_up: &mut dyn FnMut(&EmulatorReport),
    ) -> Result<EmulatorReport, HwError> {
        loop {
            let mut emulator = boot()?;
            let report = emulator.run(pty, stop)?;
            if report.ended == Ended::Stopped {
                return Ok(report);
            }
            on_hang_up(&report);
            if !pty.wait_for_host(stop)? {
                return Ok(EmulatorReport {
                    ended: Ended::Stopped,
                    stats: EmulatorStats::default(),
                    torque_on: false,
                });
            }
        }
    }

    /// Draw the fate of one byte on the line.
    fn byte_fault(&mut self) -> Option<ByteFault> {
        let p = self.options.fault_rate;
        if p <= 0.0 || !self.faults.random_bool(p) {
            return None;
        }
        Some(match self.faults.random_range(0..3u8) {
            0 => ByteFault::Flip(1 << self.faults.random_range(0..8u8)),
            1 => ByteFault::Drop,
            _ => ByteFault::Delay(Duration::from_millis(
                self.faults
                    .random_range(1..=self.options.max_fault_delay_ms),
            )),
        })
    }

    /// Bytes through the fault injector: those that survive, in runs, each run after the
    /// stall (zero for the first) that a delayed byte put before it.
    fn through_faults(&mut self, bytes: &[u8]) -> Vec<(Duration, Vec<u8>)> {
        let mut runs = vec![(Duration::ZERO, Vec::with_capacity(bytes.len()))];
        for &byte in bytes {
            let mut byte = byte;
            match self.byte_fault() {
                None => {}
                Some(ByteFault::Flip(mask)) => {
                    self.stats.bytes_corrupted += 1;
                    byte ^= mask;
                }
                Some(ByteFault::Drop) => {
                    self.stats.bytes_dropped += 1;
                    continue;
                }
                Some(ByteFault::Delay(stall)) => {
                    self.stats.bytes_delayed += 1;
                    runs.push((stall, Vec::new()));
                }
            }
            if let Some((_, run)) = runs.last_mut() {
                run.push(byte);
            }
        }
        runs
    }

    /// Bytes from the host, through the fault injector, into the protocol engine; replies out.
    /// What came before a stalled byte is handled (and answered) before the stall.
    fn receive(&mut self, port: &mut dyn Port, bytes: &[u8]) -> io::Result<()> {
        for (stall, run) in self.through_faults(bytes) {
            if !stall.is_zero() {
                std::thread::sleep(stall);
            }
            let reply = self.process(&run, Instant::now());
            self.send(port, &reply)?;
        }
        Ok(())
    }

    /// Reply bytes through the fault injector onto the line.
    fn send(&mut self, port: &mut dyn Port, bytes: &[u8]) -> io::Result<()> {
        if bytes.is_empty() {
            return Ok(());
        }
        for (stall, run) in self.through_faults(bytes) {
            if !stall.is_zero() {
                std::thread::sleep(stall);
            }
            port.write_all(&run)?;
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy)]
enum ByteFault {
    Flip(u8),
    Drop,
    Delay(Duration),
}

fn is_hang_up(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::BrokenPipe || e.raw_os_error() == Some(libc::EIO)
}
