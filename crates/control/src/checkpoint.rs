//! Checkpoints: everything learned (every CMAC's weights, the exploration rule's state, the
//! Gaussian unit's random stream), the scenario and seed it belongs to, and where the run
//! stands, under a format name and version. Files are written atomically by the caller (the
//! CLI uses `biped_report::write_json`, a temporary file renamed over the target); reading
//! refuses another format, another version, or a damaged file, with a message saying which,
//! and then checks every value it holds as a scenario's are checked (finite, in range, the
//! field named): its scenario, where the run stands (`Progress::validate`), what pre-training
//! measured, and the controller's state, loaded into the controller its scenario builds
//! (`Controller::load` refuses CMACs of another shape and weights out of range).
//!
//! A checkpoint holds its scenario whole, never as an overlay. A scenario field a scenario
//! file must give but an older checkpoint of this version lacks is read as what that run ran
//! with (`read_as_written`), not as the shipped value.

use crate::controller::{Controller, ControllerState};
use crate::error::ControlError;
use crate::learning::Progress;
use crate::pretrain::PretrainReport;
use crate::scenario::Scenario;
use biped_robot::Check;
use serde::{Deserialize, Serialize};
use std::path::Path;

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
        /// The `format_version` in the file as written there (`"2"` for a string, `none` when
        /// it has none).
        found: String,
        /// [`FORMAT_VERSION`].
        expected: u32,
    },
    /// The file could not be read: missing, not a regular file, too large, not text.
    #[error("{file}: cannot read the checkpoint: {problem}")]
    Unreadable {
        /// The file, as the caller named it.
        file: String,
        /// What is wrong (`biped_robot::input::InputError::problem`).
        problem: String,
    },
    /// The file is not JSON, lacks or mistypes a field, or holds an invalid scenario.
    #[error("{file}: damaged checkpoint: {detail}")]
    Damaged {
        /// The file, as the caller named it.
        file: String,
        /// The JSON parser's or the scenario check's message.
        detail: String,
    },
    /// The file parses, but a value it holds is out of range (a negative walking time, a
    /// learning rate below 0, a weight no learning produces) or its controller state does not
    /// fit its scenario.
    #[error("{file}: invalid checkpoint: {detail}")]
    Invalid {
        /// The file, as the caller named it.
        file: String,
        /// The field and what is wrong with it.
        detail: String,
    },
}

/// Fill in, in a checkpoint of this version, the scenario fields that a scenario file must now
/// give but that a checkpoint written before the field existed lacks, with what that run ran
/// with (not the shipped value a scenario file would take it to mean):
///
/// - `actor.episode_search.trust_region_rad`: 0, an unbounded search. The field came after
///   format version 2, and every checkpoint written since holds it; one without it (the
///   learned checkpoints of `results/archive/paper` and `results/archive/symmetric`, say) learned before
///   the trust region existed.
///
/// The other fields whose default was dropped (`cpg.teacher_trust_delay_s`,
/// `step.min_obstacle_length_m`, `actor.episode_search`) are in every checkpoint this program
/// reads: they are no younger than `actor.search`, which a checkpoint must hold.
fn read_as_written(value: &mut serde_json::Value) {
    if let Some(search) = value
        .pointer_mut("/scenario/actor/episode_search")
        .and_then(|s| s.as_object_mut())
    {
        search
            .entry("trust_region_rad")
            .or_insert(serde_json::Value::from(0.0));
    }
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
        match value.get("format_version") {
            Some(v) if v.as_u64() == Some(FORMAT_VERSION as u64) => {}
            found => {
                return Err(CheckpointError::Version {
                    file: file.into(),
                    // As written: a string "2" is not the version 2, and must not read as 0.
                    found: match found {
                        None => "none".to_string(),
                        Some(v) if v.is_u64() => v.to_string(),
                        Some(v) => format!("{v} (not a whole number)"),
                    },
                    expected: FORMAT_VERSION,
                });
            }
        }
        let mut value = value;
        read_as_written(&mut value);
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
        checkpoint.validate(file)?;
        Ok(checkpoint)
    }

    /// Read and parse the checkpoint file at `path` (a regular file of at most
    /// [`biped_robot::input::MAX_CHECKPOINT_BYTES`]); errors name it as given.
    pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
        let file = path.display().to_string();
        let text = biped_robot::input::read_text(
            path,
            biped_robot::input::MAX_CHECKPOINT_BYTES,
            "a checkpoint",
        )
        .map_err(|e| CheckpointError::Unreadable {
            file: file.clone(),
            problem: e.problem(),
        })?;
        Checkpoint::from_json(&file, &text)
    }

    /// Check every value beyond its scenario (which `from_json` has checked): where the run
    /// stands, what pre-training measured, and the controller's state, which must load into
    /// the controller of the checkpoint's own scenario.
    pub fn validate(&self, file: &str) -> Result<(), CheckpointError> {
        let invalid = |detail: String| CheckpointError::Invalid {
            file: file.into(),
            detail,
        };
        let field =
            |e: biped_robot::ScenarioError| invalid(format!("field `{}` {}", e.field, e.problem));
        let top = Check::new(file);
        self.progress.validate(&top.at("progress")).map_err(field)?;
        if let Some(report) = &self.pretrain {
            report.validate(&top.at("pretrain")).map_err(field)?;
        }
        let mut controller = Controller::new(&self.scenario, self.seed)
            .map_err(|e| invalid(format!("its scenario does not build a controller: {e}")))?;
        controller.load(&self.controller).map_err(|e| match e {
            ControlError::Checkpoint(detail) => invalid(detail),
            other => invalid(other.to_string()),
        })
    }

    /// The checkpoint as compact JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a checkpoint serialises")
    }
}
