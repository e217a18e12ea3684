//! The learning architecture of Benbrahim & Franklin (1997), sections 3 and 4, generic over
//! the `Robot` trait: nothing here knows whether the robot is simulated or real.
//!
//! - [`scenario`]: the scenario file, validated.
//! - [`gait`]: the ideal gait of section 4.1 (Figure 11).
//! - [`cpg`]: the central pattern generator (section 3.1).
//! - [`guardian`], [`guardians`]: the peripheral controllers (section 3.2) behind one trait.
//! - [`actor`]: the Gaussian unit and the joint-level output stage (Figure 8, section 4).
//! - [`controller`]: one control period of the whole architecture (Figures 3, 8-10).
//! - [`episode`]: an episode on a robot, the step-length ramp of section 4.2.
//! - [`pretrain`]: pre-training (section 4.1).
//! - [`learning`]: the learning run and its statistics (section 4.3, Figures 13 and 24).
//! - [`search`]: the episode search, a named improvement on the per-period search.
//! - [`checkpoint`]: everything learned, versioned.
//! - [`robustness`]: the frozen controller on robots and worlds it did not learn on.

pub mod actor;
pub mod checkpoint;
pub mod context;
pub mod controller;
pub mod correction;
pub mod cpg;
pub mod episode;
pub mod error;
pub mod figures;
pub mod foot_placement;
pub mod gait;
pub mod guardian;
pub mod guardians;
pub mod learning;
pub mod pretrain;
pub mod randomise;
pub mod robustness;
pub mod scenario;
pub mod search;

pub use checkpoint::Checkpoint;
pub use context::StepContext;
pub use controller::{Controller, Critiques, Judgement, Mode, StepRecord};
pub use error::ControlError;
pub use guardian::{Guardian, GuardianRole, Proposal};
pub use scenario::Scenario;
