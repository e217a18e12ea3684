//! The contract between the learner and a robot, simulated or real (ARCHITECTURE.md, "One control
//! period"), after Gymnasium's reset/step.
//!
//! `Readings` hold only what a real robot measures: encoder counts of the six leg joints and of
//! the shoulder and hand, motor currents, the electrical energy drawn, a timestamp and status
//! flags. Posture, body height and foot positions are computed from them by
//! [`crate::kinematics::Sensors`], the same code for the simulator and the hardware.

use crate::joints::{ENCODERS, LEG_JOINTS};
use crate::params::RobotParams;
use serde::{Deserialize, Serialize};

/// Joint position targets for the six leg joints, radians, in the order of `joints`.
pub type JointTargets = [f64; LEG_JOINTS];

/// Robot status flags (the hardware protocol carries the same four).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status {
    /// The motors are powered and the joints follow their targets.
    pub torque_on: bool,
    /// The robot cannot drive its motors (an amplifier fault, or in simulation a diverged physics
    /// step); torque is off until the fault is cleared.
    pub fault: bool,
    /// The robot's watchdog switched torque off because no valid message arrived within its period
    /// (hardware link, crates/hw/PROTOCOL.md).
    pub watchdog_tripped: bool,
    /// The emergency-stop button is pressed; torque is off.
    pub estop: bool,
}

/// What the robot's sensors read at the end of a control period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Readings {
    /// Robot time since the episode started.
    pub time_s: f64,
    /// Six leg joints, then shoulder and hand.
    pub encoder_counts: [i32; ENCODERS],
    /// Winding current of each leg motor.
    pub motor_current_a: [f64; LEG_JOINTS],
    /// Electrical energy drawn from the supply during the last control period.
    pub energy_j: f64,
    /// The robot's status flags at the end of the period.
    pub status: Status,
}

/// The start of an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reset {
    /// The sensors' first readings, standing, at the start of the episode.
    pub readings: Readings,
    /// Wall time spent getting the robot standing again (the operator's restart on hardware;
    /// zero in simulation).
    pub dead_time_s: f64,
}

/// Why an episode ended in failure (section 4.2), by name, as Gymnasium reports termination
/// reasons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// |posture| beyond the limit (pi/5 in the paper).
    Posture,
    /// Body height below the limit (0.6 m in the paper).
    Height,
    /// The physics produced a non-finite state (NaN or a quarantined body).
    Nan,
}

impl FailureReason {
    /// The reason's snake-case name (`"posture"`, `"height"` or `"nan"`), as written in logs and
    /// tables.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureReason::Posture => "posture",
            FailureReason::Height => "height",
            FailureReason::Nan => "nan",
        }
    }
}

/// A robot could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The simulation became non-finite; the episode is a failure with reason `nan`.
    #[error("physics diverged at t = {time_s:.3} s: {what}")]
    Diverged {
        /// Robot time of the step that diverged, s.
        time_s: f64,
        /// What was found non-finite, in words (quarantined bodies, the torso position).
        what: String,
    },
    /// The link to the robot failed (serial port, protocol).
    #[error("robot link: {0}")]
    Link(String),
    /// The robot reported a fault or an emergency stop.
    #[error("robot fault: {0}")]
    Fault(String),
    /// A signal stopped the run.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// The operator could not stand the robot up after a fall (no one is there: standard
    /// input closed), so the run cannot go on.
    #[error("{0}")]
    Operator(String),
}

/// A robot that the learner can drive: the simulator, or the hardware over a serial link.
pub trait Robot {
    /// The robot's fixed parameters, for the kinematics.
    fn params(&self) -> &RobotParams;

    /// Start an episode from the standing pose. The simulator resets itself; the hardware link
    /// waits for the operator (or the emulator) and reports the dead time it took. `seed`
    /// varies the start where the robot supports it (small random perturbations).
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError>;

    /// Send joint position targets, advance one control period, return what the sensors read.
    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError>;

    /// Switch the motors' torque on or off (off: the joints are free, the motors unpowered).
    fn set_torque(&mut self, on: bool) -> Result<(), RobotError>;

    /// The learning control period, seconds: one `step`.
    fn control_period_s(&self) -> f64 {
        self.params().control_period_s
    }
}
