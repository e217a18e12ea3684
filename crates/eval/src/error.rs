//! The one error type of this crate: what can go wrong while the figures and walks of an
//! evaluation (sections 4.1 and 4.3) are built.

use biped_control::ControlError;
use biped_report::ReportError;
use biped_robot::kinematics::IkError;
use biped_sim::SimError;

/// Why a walk or a figure of an evaluation could not be made. Each variant keeps the library
/// error it wraps as its source, so a caller can still tell what kind of failure it was (a
/// signal's interruption of a walk, a write that failed).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A table could not be built (repeated columns, ragged rows).
    #[error("{0}")]
    Report(#[from] ReportError),
    /// The controller could not be built, loaded or queried, or a walk failed.
    #[error("{0}")]
    Control(#[from] ControlError),
    /// The ideal gait's inverse kinematics had no solution at some phase.
    #[error("{0}")]
    Ik(#[from] IkError),
    /// The simulator could not be built from the scenario.
    #[error("{0}")]
    Sim(#[from] SimError),
}
