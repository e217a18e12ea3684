//! The peripheral controllers ("constraint guardians", section 3.2) behind one trait.
//!
//! A guardian watches one constraint. It may act, proposing joint positions while its
//! constraint is violated (the actor averages its proposal with the CPG's, Figure 8), and it
//! may critique, giving the total critic (Figure 10) a signal for each transition. Both are
//! optional: the step constraint only critiques, the bang-bang controller only acts.
//!
//! Adding a guardian: implement [`Guardian`] and register it with
//! [`crate::Controller::register`]. A sketch of one that keeps the swing knee bent:
//!
//! ```
//! use biped_control::{Guardian, Proposal, StepContext, ControlError};
//! use biped_robot::{joint_index, JointKind};
//!
//! /// Bends the swing knee by at least 0.2 rad (a fixed rule; no learning, no critic).
//! struct KneeClearance { acting: bool }
//!
//! impl Guardian for KneeClearance {
//!     fn name(&self) -> &'static str { "knee_clearance" }
//!     fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
//!         let knee = joint_index(ctx.support_leg.other(), JointKind::Knee);
//!         self.acting = ctx.cpg_rad[knee] > -0.2;
//!         Ok(self.acting.then(|| Proposal::single(knee, -0.2)))
//!     }
//!     fn acting(&self) -> bool { self.acting }
//! }
//! ```
//! Registered with `controller.register(Box::new(KneeClearance { acting: false }), 0.0)`, its
//! proposal is averaged into the action whenever the CPG's swing knee is too straight, and
//! the CPG takes the example: by the LMS copy of the guardians' corrections (`supervised`,
//! under both learning strategies), or through its per-period eq. (1) towards the action
//! taken (`reinforcement`, under `actor.search = step` only).

use crate::context::StepContext;
use crate::error::ControlError;
use biped_robot::{FailureReason, LEG_JOINTS};

/// Joint positions a controller proposes: `Some` for the joints it controls.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Proposal {
    /// Proposed position of each leg joint, rad, in the order of `biped_robot::joint_at`;
    /// `None` for a joint the controller leaves alone.
    pub joints_rad: [Option<f64>; LEG_JOINTS],
}

impl Proposal {
    /// A proposal for one joint.
    pub fn single(joint: usize, value_rad: f64) -> Proposal {
        let mut p = Proposal::default();
        p.joints_rad[joint] = Some(value_rad);
        p
    }
}

/// Which of the paper's constraints a guardian watches, where the controller itself must
/// tell them apart: the posture guardian's interventions are Figure 24's count, and the
/// step guardian's negative critiques are the obstacle hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuardianRole {
    /// Posture (section 3.2): acts while the body leans past its threshold.
    Posture,
    /// Body height (section 3.2).
    Height,
    /// Step obstacles (section 3.2): critiques every swing foot over an obstacle.
    StepObstacles,
    /// Energy (section 3.2).
    Energy,
    /// Anything else: pre-training teachers, the bang-bang controller, a user's guardian.
    Other,
}

/// A peripheral controller.
pub trait Guardian {
    /// A short name, used in checkpoints, CSV headers and summaries.
    fn name(&self) -> &'static str;

    /// Which constraint it watches (see [`GuardianRole`]); `Other` unless it is one of the
    /// paper's four.
    fn role(&self) -> GuardianRole {
        GuardianRole::Other
    }

    /// Look at the state and propose joint positions if the constraint is violated.
    fn act(&mut self, _ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        Ok(None)
    }

    /// Whether the last `act` proposed something.
    fn acting(&self) -> bool {
        false
    }

    /// This guardian's critic signal for the transition that led to `ctx` (a TD error for a
    /// learning critic, a predefined reinforcement otherwise); `None` if it has no critic.
    /// `failure` is set on the last period of a failed episode.
    fn critique(
        &mut self,
        _ctx: &StepContext,
        _failure: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        Ok(None)
    }

    /// Learn from the action `applied_rad` (the Gaussian unit's output y) that followed the
    /// last proposal, with the scaled reinforcement `r_hat` (eq. 1). Only called when the
    /// guardian acted in that period.
    fn learn(&mut self, _applied_rad: &[f64; LEG_JOINTS], _r_hat: f64) -> Result<(), ControlError> {
        Ok(())
    }

    /// Whether its critics learn (off in evaluation).
    fn set_learning(&mut self, _on: bool) {}

    /// A new episode: forget the previous state (not the weights).
    fn begin_episode(&mut self, _ctx: &StepContext) {}

    /// Its learned state, for checkpoints.
    fn save(&self) -> serde_json::Value {
        serde_json::Value::Null
    }

    /// Restore what `save` wrote.
    fn load(&mut self, _state: &serde_json::Value) -> Result<(), ControlError> {
        Ok(())
    }
}
