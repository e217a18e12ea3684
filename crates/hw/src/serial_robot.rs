//! The real robot of the paper's section 2 behind the `Robot` trait, over a serial link.
//!
//! `SerialRobot::open` opens the port, performs the version handshake of PROTOCOL.md (and
//! refuses a robot of another model than `RobotParams::model`, so that a checkpoint learned for
//! one robot never drives another), switches torque off, sends the PID gains and reads where
//! the joints are. Each `step` then sends one `TARGETS` packet, filtered by
//! [`crate::safety::TargetFilter`] (limits, rate, NaN), and waits for the matching `STATE`.
//! A lost exchange is sent again; too many in a row stop the run.
//!
//! `reset` is the paper's restart after a fall (section 4.3: "the time it takes to restart the
//! biped after each failure" nearly doubled the hardware experiment): torque off, a human
//! stands the robot up and presses Enter (an [`Operator`]), or the emulator is asked to
//! (`STAND_UP`), then torque on. The time that took is `Reset::dead_time_s`, apart from the
//! walking time.
//!
//! Safety: every error and a stop request send torque off before they are returned, and so
//! does dropping the robot (best effort: the link may be gone). A state report that shows the
//! robot's watchdog tripped is returned as it is (`status.watchdog_tripped`, torque off): the
//! robot then falls, the learner's failure signal follows, and `reset` switches torque on
//! again. A fault or an e-stop ends the run with `RobotError::Fault`.

use crate::error::HwError;
use crate::frame::{Decoder, DecoderStats, Frame, IDLE_GAP_MS};
use crate::kind::MessageKind;
use crate::message::{
    current_from_wire, energy_from_wire, AckResult, HelloReply, HostMessage, RobotMessage,
    StateReport, WireGains, PROTOCOL_VERSION,
};
use crate::port::{Port, Received, SerialLink};
use crate::safety::TargetFilter;
use biped_robot::{
    joint_at, JointTargets, Readings, Reset, Robot, RobotError, RobotParams, Status, ENCODERS,
    LEG_JOINTS,
};
use serde::Serialize;
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How `step` is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// One step per control period of wall time: a real robot moves in real time, and the
    /// learner's control period must be what it was trained at.
    RealTime,
    /// As fast as replies come. Only for the emulator, which advances its simulation one
    /// control period per `TARGETS` packet whatever the wall clock says, so learning on it is
    /// not held to real time.
    AsFastAsReplies,
}

/// The person who stands the robot up after a fall.
pub trait Operator: Send {
    /// Torque is off. Return once the robot stands on its feet, hands on the cart's handle;
    /// an error aborts the run.
    fn stand_up(&mut self, port: &str) -> io::Result<()>;
}

/// Asks on stderr and waits for Enter on stdin.
#[derive(Debug, Clone, Copy, Default)]
pub struct ConsoleOperator;

impl Operator for ConsoleOperator {
    fn stand_up(&mut self, port: &str) -> io::Result<()> {
        eprintln!("robot on {port}: torque is off. Stand the robot up, hands on the handle, then press Enter (Ctrl-D ends the run).");
        let mut line = String::new();
        if io::stdin().read_line(&mut line)? == 0 {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "standard input closed: no operator to stand the robot up",
            ));
        }
        Ok(())
    }
}

/// How `reset` gets the robot standing again.
pub enum Restart {
    /// A person does it (real hardware).
    Operator(Box<dyn Operator>),
    /// The robot does it on a `STAND_UP` request: the emulator only (real firmware answers
    /// "unsupported", which `reset` reports as an error).
    StandUpRequest,
}

impl std::fmt::Debug for Restart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Restart::Operator(_) => f.write_str("Restart::Operator(..)"),
            Restart::StandUpRequest => f.write_str("Restart::StandUpRequest"),
        }
    }
}

/// Settings of the serial link. Every default says why in PROTOCOL.md, "Host options".
#[derive(Debug)]
pub struct SerialOptions {
    /// 115200: the target and state exchange takes 7.9 ms of a 10 ms period at this rate.
    pub baud_rate: u32,
    /// Real-time steps for a real robot, as fast as replies come for the emulator.
    pub pacing: Pacing,
    /// Who stands the robot up in `reset`: a human operator, or the emulator on request.
    pub restart: Restart,
    /// How long to wait for the reply to one packet before sending it again (25 ms: three
    /// times the exchange's transmission time at 115200 baud).
    pub reply_timeout_ms: u64,
    /// How long the handshake may take in all (1000 ms: a robot that was just powered may
    /// still be booting); `HELLO` is repeated every 250 ms meanwhile.
    pub handshake_timeout_ms: u64,
    /// How long a `STAND_UP` may take to be answered (the emulator rebuilds its world).
    pub stand_up_timeout_ms: u64,
    /// Lost exchanges in a row that end the run (20: 0.2 s at 100 Hz without a word from the
    /// robot, twice its watchdog period, is a broken link, not noise).
    pub max_consecutive_losses: u32,
    /// The largest change of any joint target between two control periods (0.1 rad, 10 rad/s
    /// at 100 Hz, below the hip's no-load speed of 16 rad/s).
    pub max_target_change_rad: f64,
    /// Send the PID gains of `RobotParams` at connection.
    pub send_gains: bool,
    /// Set (by a Ctrl-C handler) to stop: the next `step` or `reset` sends torque off and
    /// returns `RobotError::Interrupted`.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for SerialOptions {
    fn default() -> Self {
        SerialOptions {
            baud_rate: 115_200,
            pacing: Pacing::RealTime,
            restart: Restart::Operator(Box::new(ConsoleOperator)),
            reply_timeout_ms: 25,
            handshake_timeout_ms: 1000,
            stand_up_timeout_ms: 5000,
            max_consecutive_losses: 20,
            max_target_change_rad: 0.1,
            send_gains: true,
            stop: None,
        }
    }
}

impl SerialOptions {
    /// The defaults, for the emulator: as fast as replies come, restarts by `STAND_UP`.
    pub fn emulator() -> Self {
        SerialOptions {
            pacing: Pacing::AsFastAsReplies,
            restart: Restart::StandUpRequest,
            ..SerialOptions::default()
        }
    }
}

/// How often `HELLO` is repeated during the handshake.
const HELLO_RETRY: Duration = Duration::from_millis(250);
/// Attempts at a torque-off that must get through (emergency stop, drop).
const TORQUE_OFF_ATTEMPTS: u32 = 3;

/// Counters of the link, for `summary.json` and the operator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LinkStats {
    /// Frames written.
    pub packets_sent: u64,
    /// Frames read whose CRC checked.
    pub packets_received: u64,
    /// Exchanges whose reply did not come in time (each was sent again, or ended the run).
    pub packets_lost: u64,
    /// Candidate frames whose CRC failed.
    pub crc_errors: u64,
    /// Start markers followed by an impossible header.
    pub bad_headers: u64,
    /// Times the decoder lost the frame boundary.
    pub resyncs: u64,
    /// Bytes thrown away while searching for a start marker.
    pub bytes_discarded: u64,
    /// Good frames that were not the awaited reply (late replies to a lost exchange).
    pub stale_replies: u64,
    /// Good frames whose content was invalid.
    pub invalid_replies: u64,
    /// Joint targets that were NaN or infinite and were replaced by the last one sent.
    pub nonfinite_targets: u64,
    /// Joint targets beyond a limit, clamped.
    pub clamped_targets: u64,
    /// Joint targets moved closer to the last one by the rate limit.
    pub rate_limited_targets: u64,
    /// State reports that newly showed the robot's watchdog tripped.
    pub watchdog_trips: u64,
    /// Robot time stepped through, all episodes (walking time).
    pub robot_time_s: f64,
    /// Time spent getting the robot standing again, all resets.
    pub dead_time_s: f64,
}

/// The hardware robot over a serial link.
pub struct SerialRobot {
    port: Box<dyn Port>,
    params: RobotParams,
    options: SerialOptions,
    control_period: Duration,
    decoder: Decoder,
    filter: TargetFilter,
    robot: Option<HelloReply>,
    seq: u8,
    stats: LinkStats,
    consecutive_losses: u32,
    next_deadline: Option<Instant>,
    last_time_us: u32,
    episode_time_us: u64,
    last_status: Status,
    last_readings: Option<Readings>,
    read_buf: [u8; 256],
}

fn expected_reply(sent: MessageKind) -> MessageKind {
    match sent {
        MessageKind::Hello => MessageKind::HelloReply,
        MessageKind::Targets | MessageKind::Ping => MessageKind::State,
        MessageKind::StandUp => MessageKind::StoodUp,
        _ => MessageKind::Ack,
    }
}

/// The longest wait any option may ask for: an hour is already far past any sane timeout,
/// and a bound keeps deadline arithmetic from overflowing.
const MAX_TIMEOUT_MS: u64 = 3_600_000;

fn positive_ms(field: &'static str, ms: u64) -> Result<Duration, HwError> {
    if ms == 0 || ms > MAX_TIMEOUT_MS {
        return Err(HwError::Options {
            field,
            problem: format!("= {ms}: must be between 1 and {MAX_TIMEOUT_MS} ms"),
        });
    }
    Ok(Duration::from_millis(ms))
}

impl SerialRobot {
    /// Open the serial device at `path` and connect to the robot on it.
    pub fn open(
        path: &str,
        params: RobotParams,
        options: SerialOptions,
    ) -> Result<SerialRobot, HwError> {
        if options.baud_rate == 0 {
            return Err(HwError::Options {
                field: "baud_rate",
                problem: "= 0: must be positive (115200 by default)".into(),
            });
        }
        let link = SerialLink::open(path, options.baud_rate).map_err(|source| HwError::Open {
            path: path.to_string(),
            source,
        })?;
        SerialRobot::connect(Box::new(link), params, options)
    }

    /// Connect to the robot over an already open link: handshake, torque off, gains, and a
    /// first reading of where the joints are.
    pub fn connect(
        port: Box<dyn Port>,
        params: RobotParams,
        options: SerialOptions,
    ) -> Result<SerialRobot, HwError> {
        positive_ms("reply_timeout_ms", options.reply_timeout_ms)?;
        positive_ms("handshake_timeout_ms", options.handshake_timeout_ms)?;
        positive_ms("stand_up_timeout_ms", options.stand_up_timeout_ms)?;
        if options.max_consecutive_losses == 0 {
            return Err(HwError::Options {
                field: "max_consecutive_losses",
                problem: "= 0: must be at least 1".into(),
            });
        }
        let control_period = Duration::try_from_secs_f64(params.control_period_s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| HwError::Options {
                field: "robot.control_period_s",
                problem: format!(
                    "= {}: must be a positive number of seconds",
                    params.control_period_s
                ),
            })?;
        let filter = TargetFilter::new(&params, options.max_target_change_rad)?;
        let mut robot = SerialRobot {
            port,
            params,
            options,
            control_period,
            decoder: Decoder::new(),
            filter,
            robot: None,
            seq: 0,
            stats: LinkStats::default(),
            consecutive_losses: 0,
            next_deadline: None,
            last_time_us: 0,
            episode_time_us: 0,
            last_status: Status::default(),
            last_readings: None,
            read_buf: [0; 256],
        };
        // On an error `robot` is dropped here, and its Drop sends torque off.
        robot.handshake()?;
        robot.request(
            &HostMessage::Torque { on: false },
            "switching torque off at connection",
        )?;
        if robot.options.send_gains {
            for i in 0..LEG_JOINTS {
                let gains = WireGains::from_params(&robot.params.joint(joint_at(i).1).pid);
                robot.request(
                    &HostMessage::Gains {
                        joint: i as u8,
                        gains,
                    },
                    "sending PID gains",
                )?;
            }
        }
        let state = robot.state(&HostMessage::Ping, "reading the joints at connection")?;
        robot.filter.hold(&state.encoder_counts[..LEG_JOINTS]);
        robot.start_episode_clock(&state);
        Ok(robot)
    }

    /// The device path.
    pub fn port_name(&self) -> &str {
        self.port.name()
    }

    /// What the robot said in the handshake.
    pub fn robot_info(&self) -> Option<&HelloReply> {
        self.robot.as_ref()
    }

    /// The link's counts so far, its decoder's included.
    pub fn stats(&self) -> LinkStats {
        let d: DecoderStats = self.decoder.stats();
        LinkStats {
            crc_errors: d.crc_errors,
            bad_headers: d.bad_headers,
            resyncs: d.resyncs,
            bytes_discarded: d.bytes_discarded,
            ..self.stats
        }
    }

    /// The readings of the last state report.
    pub fn last_readings(&self) -> Option<&Readings> {
        self.last_readings.as_ref()
    }

    /// The targets last sent, encoder counts.
    pub fn last_sent_counts(&self) -> [i32; LEG_JOINTS] {
        self.filter.last_counts()
    }

    /// Switch torque off now, trying a few times until the robot acknowledges it.
    pub fn emergency_stop(&mut self) -> Result<(), HwError> {
        let timeout = Duration::from_millis(self.options.reply_timeout_ms);
        let mut last = String::from("no attempt");
        for _ in 0..TORQUE_OFF_ATTEMPTS {
            match self.exchange(
                &HostMessage::Torque { on: false },
                timeout,
                "emergency stop",
            ) {
                Ok(Some(RobotMessage::Ack {
                    result: AckResult::Ok,
                    ..
                })) => return Ok(()),
                Ok(Some(other)) => last = format!("answered {other:?}"),
                Ok(None) => {
                    self.stats.packets_lost += 1;
                    last = "no reply".into();
                }
                Err(e) => return Err(e),
            }
        }
        Err(HwError::Timeout {
            port: self.port.name().to_string(),
            expected: "acknowledgement of torque off".into(),
            timeout_ms: self.options.reply_timeout_ms * TORQUE_OFF_ATTEMPTS as u64,
            detail: format!("{TORQUE_OFF_ATTEMPTS} attempts, last: {last}"),
        })
    }

    /// Run `f`; if it fails, switch torque off (best effort) before returning its error.
    fn guarded<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, HwError>,
    ) -> Result<T, HwError> {
        let result = f(self);
        if result.is_err() {
            let _ = self.emergency_stop();
        }
        result
    }

    fn check_stop(&self) -> Result<(), HwError> {
        match &self.options.stop {
            Some(flag) if flag.load(Ordering::SeqCst) => Err(HwError::Stopped {
                port: self.port.name().to_string(),
            }),
            _ => Ok(()),
        }
    }

    fn io_error(&self, what: &str, source: io::Error) -> HwError {
        HwError::Io {
            port: self.port.name().to_string(),
            what: what.to_string(),
            source,
        }
    }

    /// Send `msg` with a fresh sequence number and wait up to `timeout` for its reply: a frame
    /// with the same sequence number that is the reply to `msg`'s type, or an `ACK` of it.
    /// `None` if none came in time.
    fn exchange(
        &mut self,
        msg: &HostMessage,
        timeout: Duration,
        during: &str,
    ) -> Result<Option<RobotMessage>, HwError> {
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        let bytes = msg.encode(seq)?;
        if let Err(e) = self.port.write_all(&bytes) {
            return Err(if e.kind() == io::ErrorKind::BrokenPipe {
                HwError::HungUp {
                    port: self.port.name().to_string(),
                    during: during.to_string(),
                }
            } else {
                self.io_error(&format!("write {} while {during}", msg.kind().name()), e)
            });
        }
        self.stats.packets_sent += 1;
        let sent = msg.kind();
        let deadline = Instant::now() + timeout;
        let idle_gap = Duration::from_millis(IDLE_GAP_MS);
        let mut last_byte = Instant::now();
        let mut looked_at_deadline = false;
        loop {
            while let Some(frame) = self.decoder.next_frame() {
                if let Some(reply) = self.reply_in(&frame, seq, sent) {
                    return Ok(Some(reply));
                }
            }
            let now = Instant::now();
            // At the deadline, one last look at what the line already holds: a reply that
            // came in time is not lost because this thread was descheduled past the deadline
            // (a loaded machine), which would make a run depend on the wall clock.
            // Only one: a line that keeps sending cannot hold the exchange open.
            let at_deadline = now >= deadline;
            if at_deadline && looked_at_deadline {
                return Ok(None);
            }
            looked_at_deadline |= at_deadline;
            // Wake after the idle gap at the latest, so that a false header cannot hold a
            // reply back until the deadline (PROTOCOL.md, section 3).
            let wait = if at_deadline {
                Duration::ZERO
            } else {
                (deadline - now).min(idle_gap)
            };
            match self.port.read_some(&mut self.read_buf, wait) {
                Ok(Received::TimedOut) if at_deadline => return Ok(None),
                Ok(Received::Bytes(n)) => {
                    last_byte = Instant::now();
                    self.decoder
                        .push(&self.read_buf[..n.min(self.read_buf.len())])
                }
                Ok(Received::TimedOut) => {
                    if self.decoder.pending_len() > 0 && last_byte.elapsed() >= idle_gap {
                        for frame in self.decoder.line_idle() {
                            if let Some(reply) = self.reply_in(&frame, seq, sent) {
                                return Ok(Some(reply));
                            }
                        }
                    }
                }
                Ok(Received::HungUp) => {
                    return Err(HwError::HungUp {
                        port: self.port.name().to_string(),
                        during: during.to_string(),
                    })
                }
                Err(e) => return Err(self.io_error(&format!("read while {during}"), e)),
            }
        }
    }

    /// The reply to the message of type `sent` numbered `seq` if `frame` is it; any other good
    /// frame is a late reply to an earlier exchange (or not a valid message) and is counted.
    fn reply_in(&mut self, frame: &Frame, seq: u8, sent: MessageKind) -> Option<RobotMessage> {
        self.stats.packets_received += 1;
        let kind = MessageKind::from_byte(frame.kind);
        if frame.seq != seq
            || (kind != Some(expected_reply(sent)) && kind != Some(MessageKind::Ack))
        {
            self.stats.stale_replies += 1;
            return None;
        }
        match RobotMessage::decode(frame) {
            Ok(RobotMessage::Ack { acked_kind, .. }) if acked_kind != sent.as_byte() => {
                self.stats.stale_replies += 1;
                None
            }
            Ok(reply) => Some(reply),
            Err(_) => {
                self.stats.invalid_replies += 1;
                None
            }
        }
    }

    /// `exchange` with the loss policy: a lost exchange is sent again, up to
    /// `max_consecutive_losses` in a row.
    fn request(&mut self, msg: &HostMessage, during: &str) -> Result<RobotMessage, HwError> {
        let timeout = Duration::from_millis(self.options.reply_timeout_ms);
        self.request_with_timeout(msg, timeout, during)
    }

    fn request_with_timeout(
        &mut self,
        msg: &HostMessage,
        timeout: Duration,
        during: &str,
    ) -> Result<RobotMessage, HwError> {
        loop {
            if let Some(reply) = self.exchange(msg, timeout, during)? {
                self.consecutive_losses = 0;
                if let RobotMessage::Ack { result, .. } = &reply {
                    // An ACK that is not "ok" is only a valid answer where ACK is the reply.
                    if *result != AckResult::Ok || expected_reply(msg.kind()) != MessageKind::Ack {
                        return Err(HwError::Rejected {
                            port: self.port.name().to_string(),
                            request: format!("{} while {during}", msg.kind().name()),
                            answer: format!("ACK {}", result.name()),
                        });
                    }
                }
                return Ok(reply);
            }
            self.stats.packets_lost += 1;
            self.consecutive_losses += 1;
            if self.consecutive_losses >= self.options.max_consecutive_losses {
                return Err(HwError::TooManyLosses {
                    port: self.port.name().to_string(),
                    consecutive: self.consecutive_losses,
                    last: format!(
                        "no reply to {} within {} ms while {during}",
                        msg.kind().name(),
                        timeout.as_millis()
                    ),
                });
            }
        }
    }

    /// A request whose reply is a state report.
    fn state(&mut self, msg: &HostMessage, during: &str) -> Result<StateReport, HwError> {
        match self.request(msg, during)? {
            RobotMessage::State(s) => Ok(s),
            other => Err(HwError::Rejected {
                port: self.port.name().to_string(),
                request: format!("{} while {during}", msg.kind().name()),
                answer: format!("{other:?}"),
            }),
        }
    }

    fn handshake(&mut self) -> Result<(), HwError> {
        let total = positive_ms("handshake_timeout_ms", self.options.handshake_timeout_ms)?;
        let start = Instant::now();
        let port = self.port.name().to_string();
        let reply = loop {
            let left = total.saturating_sub(start.elapsed());
            if left.is_zero() {
                let s = self.stats();
                return Err(HwError::Timeout {
                    port,
                    expected: "handshake reply (HELLO_REPLY)".into(),
                    timeout_ms: self.options.handshake_timeout_ms,
                    detail: format!(
                        "sent {} HELLO, got {} other frames and {} bytes that were not frames",
                        s.packets_sent, s.packets_received, s.bytes_discarded
                    ),
                });
            }
            let hello = HostMessage::Hello {
                version: PROTOCOL_VERSION,
            };
            match self.exchange(&hello, left.min(HELLO_RETRY), "handshaking")? {
                Some(RobotMessage::HelloReply(h)) => break h,
                Some(other) => {
                    return Err(HwError::Rejected {
                        port,
                        request: "HELLO".into(),
                        answer: format!("{other:?}"),
                    })
                }
                None => continue,
            }
        };
        if reply.version != PROTOCOL_VERSION {
            return Err(HwError::VersionMismatch {
                port,
                host: PROTOCOL_VERSION,
                robot: reply.version,
            });
        }
        if reply.model != self.params.model {
            return Err(HwError::ModelMismatch {
                port,
                expected: self.params.model.clone(),
                robot: reply.model,
            });
        }
        if reply.encoder_counts_per_rev != self.params.encoder_counts_per_rev {
            return Err(HwError::Mismatch {
                port,
                what: "encoder counts per revolution",
                robot: reply.encoder_counts_per_rev.to_string(),
                expected: self.params.encoder_counts_per_rev.to_string(),
            });
        }
        if reply.leg_joints as usize != LEG_JOINTS || reply.encoders as usize != ENCODERS {
            return Err(HwError::Mismatch {
                port,
                what: "leg joints and encoders",
                robot: format!("{} and {}", reply.leg_joints, reply.encoders),
                expected: format!("{LEG_JOINTS} and {ENCODERS}"),
            });
        }
        self.robot = Some(reply);
        Ok(())
    }

    fn start_episode_clock(&mut self, state: &StateReport) {
        self.last_time_us = state.time_us;
        self.episode_time_us = 0;
        self.next_deadline = None;
        self.last_status = state.status;
    }

    /// Turn a state report into `Readings`, advancing the episode clock (the robot's clock
    /// wraps at 2^32 us, so only differences of it are used).
    fn readings(&mut self, s: &StateReport) -> Readings {
        let dt_us = s.time_us.wrapping_sub(self.last_time_us) as u64;
        self.last_time_us = s.time_us;
        self.episode_time_us += dt_us;
        if s.status.watchdog_tripped && !self.last_status.watchdog_tripped {
            self.stats.watchdog_trips += 1;
        }
        self.last_status = s.status;
        let r = Readings {
            time_s: self.episode_time_us as f64 * 1e-6,
            encoder_counts: s.encoder_counts,
            motor_current_a: s.motor_current_10ma.map(current_from_wire),
            energy_j: energy_from_wire(s.energy_uj),
            status: s.status,
        };
        self.last_readings = Some(r);
        r
    }

    /// A fault or an emergency stop ends the run; the caller's guard then sends torque off.
    fn check_fault(&self, s: &StateReport) -> Result<(), HwError> {
        let what = if s.status.estop {
            "its emergency stop pressed"
        } else if s.status.fault {
            "a fault (on the emulator: its physics diverged)"
        } else {
            return Ok(());
        };
        Err(HwError::RobotFault {
            port: self.port.name().to_string(),
            what: what.to_string(),
        })
    }

    /// Wait for the next control period's start (real-time pacing), on a fixed grid unless we
    /// fell a whole period behind, when the grid restarts rather than sending a burst.
    fn pace(&mut self) {
        if self.options.pacing != Pacing::RealTime {
            return;
        }
        if let Some(deadline) = self.next_deadline {
            let now = Instant::now();
            if deadline > now {
                std::thread::sleep(deadline - now);
            }
        }
        let now = Instant::now();
        self.next_deadline = Some(match self.next_deadline {
            Some(d) if now < d + self.control_period => d + self.control_period,
            _ => now + self.control_period,
        });
    }

    fn step_inner(&mut self, targets: &JointTargets) -> Result<Readings, HwError> {
        self.check_stop()?;
        let (counts, report) = self.filter.filter(targets);
        self.stats.nonfinite_targets += report.nonfinite as u64;
        self.stats.clamped_targets += report.clamped as u64;
        self.stats.rate_limited_targets += report.rate_limited as u64;
        self.pace();
        let s = self.state(&HostMessage::Targets { counts }, "stepping")?;
        self.check_fault(&s)?;
        let before_s = self.episode_time_us as f64 * 1e-6;
        let r = self.readings(&s);
        self.stats.robot_time_s += r.time_s - before_s;
        Ok(r)
    }

    fn reset_inner(&mut self, seed: Option<u64>) -> Result<Reset, HwError> {
        self.check_stop()?;
        self.request(
            &HostMessage::Torque { on: false },
            "switching torque off for a restart",
        )?;
        let started = Instant::now();
        let port = self.port.name().to_string();
        let dead_time_s = match &mut self.options.restart {
            Restart::Operator(op) => {
                op.stand_up(&port).map_err(|source| HwError::Operator {
                    port: port.clone(),
                    source,
                })?;
                started.elapsed().as_secs_f64()
            }
            Restart::StandUpRequest => {
                let timeout = Duration::from_millis(self.options.stand_up_timeout_ms);
                match self.request_with_timeout(
                    &HostMessage::StandUp { seed },
                    timeout,
                    "asking the robot to stand up",
                )? {
                    RobotMessage::StoodUp { dead_time_ms } => dead_time_ms as f64 / 1000.0,
                    other => {
                        return Err(HwError::Rejected {
                            port,
                            request: "STAND_UP".into(),
                            answer: format!("{other:?}"),
                        })
                    }
                }
            }
        };
        self.check_stop()?;
        self.request(
            &HostMessage::Torque { on: true },
            "switching torque on after a restart",
        )?;
        let s = self.state(&HostMessage::Ping, "reading the robot after a restart")?;
        self.check_fault(&s)?;
        if !s.status.torque_on {
            return Err(HwError::RobotFault {
                port: self.port.name().to_string(),
                what: "torque still off after it was switched on".into(),
            });
        }
        self.start_episode_clock(&s);
        let readings = self.readings(&s);
        self.filter.hold(&s.encoder_counts[..LEG_JOINTS]);
        self.consecutive_losses = 0;
        self.stats.dead_time_s += dead_time_s;
        Ok(Reset {
            readings,
            dead_time_s,
        })
    }

    fn set_torque_inner(&mut self, on: bool) -> Result<(), HwError> {
        self.check_stop()?;
        self.request(
            &HostMessage::Torque { on },
            if on {
                "switching torque on"
            } else {
                "switching torque off"
            },
        )?;
        if on {
            // The robot holds where the joints are when torque comes on; the rate limit must
            // start from there too, not from a target sent before the joints moved freely.
            let s = self.state(&HostMessage::Ping, "reading the joints after torque on")?;
            self.check_fault(&s)?;
            self.filter.hold(&s.encoder_counts[..LEG_JOINTS]);
            self.readings(&s);
        }
        Ok(())
    }
}

impl Robot for SerialRobot {
    fn params(&self) -> &RobotParams {
        &self.params
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        Ok(self.guarded(|r| r.reset_inner(seed))?)
    }

    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        Ok(self.guarded(|r| r.step_inner(targets))?)
    }

    fn set_torque(&mut self, on: bool) -> Result<(), RobotError> {
        Ok(self.guarded(|r| r.set_torque_inner(on))?)
    }
}

impl Drop for SerialRobot {
    fn drop(&mut self) {
        // Best effort: the link may already be gone, and there is no one to tell.
        let _ = self.emergency_stop();
    }
}
