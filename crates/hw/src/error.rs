//! Errors of the hardware link and the emulator. Each names the port (device path) and what
//! was going on, so that a message on the operator's terminal says where to look.
//! They convert into `biped_robot::RobotError` for the `Robot` trait: a robot-reported fault
//! becomes `Fault`, a stop request `Interrupted`, an operator who cannot restart the robot
//! `Operator`, the rest `Link`.

use crate::message::ProtocolError;
use biped_robot::{RobotError, ScenarioError};
use std::io;

/// Everything that can go wrong on the host side of the link or in the emulator.
#[derive(Debug, thiserror::Error)]
pub enum HwError {
    /// The serial device could not be opened.
    #[error("cannot open serial port {path}: {source}")]
    Open {
        /// The device path given.
        path: String,
        /// The serial-port library's error.
        source: serialport::Error,
    },

    /// Reading from or writing to the link failed.
    #[error("serial link {port}: cannot {what}: {source}")]
    Io {
        /// The link's name (device path).
        port: String,
        /// The operation that failed, e.g. "write TARGETS while stepping".
        what: String,
        /// The operating system's error.
        source: io::Error,
    },

    /// The other end closed the link.
    #[error("robot on {port} hung up (the link was closed) while {during}")]
    HungUp {
        /// The link's name (device path).
        port: String,
        /// What the host was doing at the time.
        during: String,
    },

    /// A reply that the host cannot go on without (handshake, torque off) did not come in time.
    #[error("no {expected} from the robot on {port} within {timeout_ms} ms ({detail})")]
    Timeout {
        /// The link's name (device path).
        port: String,
        /// The reply that did not come, e.g. "handshake reply (HELLO_REPLY)".
        expected: String,
        /// How long the host waited in all, ms.
        timeout_ms: u64,
        /// What was sent and received meanwhile.
        detail: String,
    },

    /// The robot's `HELLO_REPLY` states another protocol version than this host's.
    #[error("robot on {port} speaks protocol version {robot}, this host speaks version {host}")]
    VersionMismatch {
        /// The link's name (device path).
        port: String,
        /// The version this host speaks ([`crate::PROTOCOL_VERSION`]).
        host: u16,
        /// The version the robot stated.
        robot: u16,
    },

    /// The robot's model name is not `RobotParams::model` of the parameters the host runs.
    #[error(
        "robot on {port} is model \"{robot}\", but the robot parameters (scenario or checkpoint) are for model \
         \"{expected}\": refusing to drive one robot with another's parameters"
    )]
    ModelMismatch {
        /// The link's name (device path).
        port: String,
        /// The model named by the host's robot parameters.
        expected: String,
        /// The model the robot stated.
        robot: String,
    },

    /// The robot's handshake states a quantity (encoder resolution, joint counts) that differs
    /// from the host's robot parameters.
    #[error("robot on {port} reports {what} = {robot}, but the robot parameters say {expected}")]
    Mismatch {
        /// The link's name (device path).
        port: String,
        /// The quantity that differs.
        what: &'static str,
        /// The robot's value, as text.
        robot: String,
        /// The parameters' value, as text.
        expected: String,
    },

    /// The robot answered a request with an `ACK` other than ok, or with a message of the wrong
    /// type.
    #[error("robot on {port} answered {request} with {answer}")]
    Rejected {
        /// The link's name (device path).
        port: String,
        /// The request, and what the host was doing when it sent it.
        request: String,
        /// The robot's answer, e.g. "ACK refused".
        answer: String,
    },

    /// `SerialOptions::max_consecutive_losses` exchanges in a row got no reply in time.
    #[error(
        "{consecutive} consecutive exchanges with the robot on {port} were lost \
         (the limit set by max_consecutive_losses); last: {last}; torque off was sent"
    )]
    TooManyLosses {
        /// The link's name (device path).
        port: String,
        /// Exchanges lost in a row.
        consecutive: u32,
        /// The last exchange lost: the message, the timeout and what the host was doing.
        last: String,
    },

    /// The robot reports a fault or a pressed emergency stop, or its torque stayed off after it
    /// was switched on.
    #[error("robot on {port} reports {what}; torque off was sent")]
    RobotFault {
        /// The link's name (device path).
        port: String,
        /// What the robot reports.
        what: String,
    },

    /// The stop flag (`SerialOptions::stop`) was set.
    #[error("stop requested (Ctrl-C) while driving the robot on {port}; torque off was sent")]
    Stopped {
        /// The link's name (device path).
        port: String,
    },

    /// The human operator's restart was aborted (for the console operator: standard input
    /// closed or could not be read).
    #[error("operator restart of the robot on {port} failed: {source}")]
    Operator {
        /// The link's name (device path).
        port: String,
        /// The [`crate::Operator`]'s error.
        source: io::Error,
    },

    /// A host option (`SerialOptions`, or a robot parameter the link needs) is out of range.
    #[error("serial options: `{field}` {problem}")]
    Options {
        /// The option's name.
        field: &'static str,
        /// Its value and the range it must be in.
        problem: String,
    },

    /// The robot or simulation parameters given to the emulator are not valid.
    #[error("emulator parameters: {0}")]
    Params(#[from] ScenarioError),

    /// The emulator could not be built: a bad option, or the simulator failed to start.
    #[error("emulator: {0}")]
    Emulator(String),

    /// The pseudo-terminal pair could not be set up.
    #[error("pseudo-terminal: cannot {what}: {source}")]
    Pty {
        /// The step that failed.
        what: String,
        /// The operating system's error.
        source: io::Error,
    },

    /// A message that breaks the protocol's rules: the host raises it when a message of its own
    /// cannot be encoded (invalid replies from the robot are counted and dropped instead).
    #[error("protocol: {0}")]
    Protocol(#[from] ProtocolError),
}

impl From<HwError> for RobotError {
    fn from(e: HwError) -> Self {
        match e {
            HwError::RobotFault { .. } => RobotError::Fault(e.to_string()),
            HwError::Stopped { .. } => RobotError::Interrupted(e.to_string()),
            HwError::Operator { .. } => RobotError::Operator(e.to_string()),
            other => RobotError::Link(other.to_string()),
        }
    }
}
