//! Errors of the hardware link and the emulator. Each names the port (device path) and what
//! was going on, so that a message on the operator's terminal says where to look.
//! They convert into `biped_robot::RobotError` for the `Robot` trait: a robot-reported fault
//! becomes `Fault`, a stop request or an operator abort `Interrupted`, the rest `Link`.

use crate::message::ProtocolError;
use biped_robot::{RobotError, ScenarioError};
use std::io;

#[derive(Debug, thiserror::Error)]
pub enum HwError {
    #[error("cannot open serial port {path}: {source}")]
    Open {
        path: String,
        source: serialport::Error,
    },

    #[error("serial link {port}: cannot {what}: {source}")]
    Io {
        port: String,
        what: String,
        source: io::Error,
    },

    #[error("robot on {port} hung up (the link was closed) while {during}")]
    HungUp { port: String, during: String },

    #[error("no {expected} from the robot on {port} within {timeout_ms} ms ({detail})")]
    Timeout {
        port: String,
        expected: String,
        timeout_ms: u64,
        detail: String,
    },

    #[error("robot on {port} speaks protocol version {robot}, this host speaks version {host}")]
    VersionMismatch { port: String, host: u16, robot: u16 },

    #[error(
        "robot on {port} is model \"{robot}\", but the robot parameters (scenario or checkpoint) are for model \
         \"{expected}\": refusing to drive one robot with another's parameters"
    )]
    ModelMismatch {
        port: String,
        expected: String,
        robot: String,
    },

    #[error("robot on {port} reports {what} = {robot}, but the robot parameters say {expected}")]
    Mismatch {
        port: String,
        what: &'static str,
        robot: String,
        expected: String,
    },

    #[error("robot on {port} answered {request} with {answer}")]
    Rejected {
        port: String,
        request: String,
        answer: String,
    },

    #[error(
        "{consecutive} consecutive exchanges with the robot on {port} were lost \
         (the limit set by max_consecutive_losses); last: {last}; torque off was sent"
    )]
    TooManyLosses {
        port: String,
        consecutive: u32,
        last: String,
    },

    #[error("robot on {port} reports {what}; torque off was sent")]
    RobotFault { port: String, what: String },

    #[error("stop requested (Ctrl-C) while driving the robot on {port}; torque off was sent")]
    Stopped { port: String },

    #[error("operator restart of the robot on {port} failed: {source}")]
    Operator { port: String, source: io::Error },

    #[error("serial options: `{field}` {problem}")]
    Options {
        field: &'static str,
        problem: String,
    },

    #[error("emulator parameters: {0}")]
    Params(#[from] ScenarioError),

    #[error("emulator: {0}")]
    Emulator(String),

    #[error("pseudo-terminal: cannot {what}: {source}")]
    Pty { what: String, source: io::Error },

    #[error("protocol: {0}")]
    Protocol(#[from] ProtocolError),
}

impl From<HwError> for RobotError {
    fn from(e: HwError) -> Self {
        match e {
            HwError::RobotFault { .. } => RobotError::Fault(e.to_string()),
            HwError::Stopped { .. } | HwError::Operator { .. } => {
                RobotError::Interrupted(e.to_string())
            }
            other => RobotError::Link(other.to_string()),
        }
    }
}
