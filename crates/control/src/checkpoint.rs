//! Checkpoints: everything learned (every CMAC's weights, the exploration rule's state, the
//! Gaussian unit's random stream), the scenario and seed it belongs to, and where the run
//! stands, under a format name and version. Files are written atomically by the caller (the
//! CLI uses `biped_report::write_json`, a temporary file renamed over the target); reading
//! refuses another format, another version, or a damaged file, with a message saying which.

use crate::controller::ControllerState;
use crate::learning::Progress;
use crate::pretrain::PretrainReport;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// The `format` field of every checkpoint file.
pub const FORMAT: &str = "biped-checkpoint";
/// The checkpoint format version this program writes and reads; any other is refused.
pub const FORMAT_VERSION: u32 = 2;

/// What stage of training a checkpoint holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// After pre-training (section 4.1), before any learning run.
    Pretrained,
    /// After learning on the simulator (sections 4.2-4.3).
    LearnedSim,
    /// After the extra learning on the hardware robot, or its emulator (section 4.3).
    LearnedHardware,
}

/// A checkpoint file: what was learned, what it was learned on, and how far learning went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`FORMAT_VERSION`] when written by this program.
    pub format_version: u32,
    /// Which stage of training it holds.
    pub stage: Stage,
    /// The scenario it was trained with, in full.
    pub scenario: Scenario,
    /// The run's seed.
    pub seed: u64,
    /// Every learning module's state.
    pub controller: ControllerState,
    /// The learning run so far (empty after pre-training).
    pub progress: Progress,
    /// What pre-training measured.
    pub pretrain: Option<PretrainReport>,
}

/// Why a checkpoint was refused.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file is JSON but its `format` is not [`FORMAT`].
    #[error("{file}: not a biped checkpoint ({detail})")]
    NotACheckpoint {
        /// The file, as the caller named it.
        file: String,
        /// The `format` found, and the one expected.
        detail: String,
    },
    /// The file's format version is not this program's.
    #[error("{file}: checkpoint format version {found}, this program reads version {expected}")]
    Version {
        /// The file, as the caller named it.
        file: String,
        /// The version in the file (0 if it has none).
        found: u64,
        /// [`FORMAT_VERSION`].
        expected: u32,
    },
    /// The file is not JSON, lacks or mistypes a field, or holds an invalid scenario.
    #[error("{file}: damaged checkpoint: {detail}")]
    Damaged {
        /// The file, as the caller named it.
        file: String,
        /// The JSON parser's or the scenario check's message.
        detail: String,
    },
}

impl Checkpoint {
    /// A checkpoint of the current format and version; the scenario is copied in.
    pub fn new(
        stage: Stage,
        scenario: &Scenario,
        seed: u64,
        controller: ControllerState,
        progress: Progress,
        pretrain: Option<PretrainReport>,
    ) -> Self {
        Checkpoint {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            stage,
            scenario: scenario.clone(),
            seed,
            controller,
            progress,
            pretrain,
        }
    }

    /// Parse a checkpoint; `file` names it in errors. The version is checked before anything
    /// else, so an old or new file gets a version message rather than a field-by-field one.
    pub fn from_json(file: &str, text: &str) -> Result<Checkpoint, CheckpointError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| CheckpointError::Damaged {
                file: file.into(),
                detail: e.to_string(),
            })?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            other => {
                return Err(CheckpointError::NotACheckpoint {
                    file: file.into(),
                    detail: format!("format is {other:?}, expected {FORMAT:?}"),
                });
            }
        }
        let found = value
            .get("format_version")
            .and_then(|v| v.as_u64())
            .unwrap_or(0);
        if found != FORMAT_VERSION as u64 {
            return Err(CheckpointError::Version {
                file: file.into(),
                found,
                expected: FORMAT_VERSION,
            });
        }
        let checkpoint: Checkpoint =
            serde_json::from_value(value).map_err(|e| CheckpointError::Damaged {
                file: file.into(),
                detail: e.to_string(),
            })?;
        checkpoint
            .scenario
            .validate(&format!("{file} (its scenario)"))
            .map_err(|e| CheckpointError::Damaged {
                file: file.into(),
                detail: e.to_string(),
            })?;
        Ok(checkpoint)
    }

    /// The checkpoint as compact JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a checkpoint serialises")
    }
}
