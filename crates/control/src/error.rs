//! Errors of the learning architecture.

use biped_learn::LearnError;
use biped_robot::RobotError;

/// What can go wrong in the learning architecture.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// A CMAC, critic or exploration rule refused its input or parameters.
    #[error("learning: {0}")]
    Learn(#[from] LearnError),
    /// The robot (simulated or real) reported an error: a broken link, a fault, an interruption,
    /// or diverged physics (which a step of an episode turns into a failure instead).
    #[error("{0}")]
    Robot(#[from] RobotError),
    /// The ideal gait could not be computed (a foot position the leg cannot reach).
    #[error("ideal gait: {0}")]
    Gait(String),
    /// A saved state does not fit the controller: a CMAC of another shape, or a guardian's
    /// state that does not parse.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A scenario derived from another (a robustness case, a randomised episode), or the robot
    /// built from it, is not usable; also a failure reported before the first control period.
    #[error("scenario: {0}")]
    Scenario(String),
}
