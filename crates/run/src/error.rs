//! The one error type of this crate: what can go wrong while a run is built, learns or is
//! walked frozen afterwards.

use biped_control::ControlError;
use biped_eval::EvalError;
use biped_sim::SimError;

/// Why a run could not be built, learn or be measured. Each variant keeps the library error it
/// wraps as its source, so a caller can still tell an interruption by a signal from a failure.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The controller could not be built or loaded, or learning or pre-training failed.
    #[error("{0}")]
    Control(#[from] ControlError),
    /// The simulator could not be built from the scenario.
    #[error("{0}")]
    Sim(#[from] SimError),
    /// The frozen walks after learning failed.
    #[error("{0}")]
    Eval(#[from] EvalError),
    /// A name that is not one of [`crate::Variant`]'s.
    #[error("unknown variant `{name}`; the variants are {known}")]
    UnknownVariant {
        /// The name given.
        name: String,
        /// Every variant's name, comma-separated.
        known: String,
    },
    /// A variant's scenario is out of range.
    #[error("{0}")]
    Scenario(#[from] biped_robot::validate::ScenarioError),
}
