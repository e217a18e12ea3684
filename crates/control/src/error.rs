//! Errors of the learning architecture.

use biped_learn::LearnError;
use biped_robot::RobotError;

#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("learning: {0}")]
    Learn(#[from] LearnError),
    #[error("{0}")]
    Robot(#[from] RobotError),
    #[error("ideal gait: {0}")]
    Gait(String),
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("scenario: {0}")]
    Scenario(String),
}
