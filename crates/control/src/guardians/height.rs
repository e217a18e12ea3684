//! The body height guardian (section 3.2, Figure 6; section 4.2).
//!
//! A CMAC of (step length, body height) gives a correction to the supporting knee. It
//! intervenes when the body height leaves a +-2 cm band around its running average ("the
//! target height is determined by computing the running average of the height"); the
//! average is an exponential one with a scenario time constant, restarted at the standing
//! height each episode. Its TD critic CMAC reads the same inputs. Raw reinforcement: 0 inside
//! the band, falling linearly to -1 at 10 cm outside it, -1 at any failure.

use super::ActorCritic;
use crate::context::StepContext;
use crate::correction::{build_cmac, CorrectionCmac};
use crate::error::ControlError;
use crate::guardian::{Guardian, GuardianRole, Proposal};
use crate::scenario::HeightParams;
use biped_learn::TdCritic;
use biped_robot::{joint_index, FailureReason, JointKind, LEG_JOINTS};

/// Excess over the band at which the raw reinforcement reaches -1.
pub const HEIGHT_SPAN_M: f64 = 0.1;

/// The body height guardian (Figure 6): corrects the supporting knee while the height is
/// outside its band, and critiques by TD.
pub struct HeightGuardian {
    params: HeightParams,
    control_period_s: f64,
    core: ActorCritic,
    average_m: f64,
}

impl HeightGuardian {
    /// A height guardian with untrained CMACs; `control_period_s` (s) sets the running
    /// average's step.
    pub fn new(params: &HeightParams, control_period_s: f64) -> Result<Self, ControlError> {
        let [lo, hi] = params.height_range_m;
        let inputs = [("step_length_m", -0.1, 0.3), ("body_height_m", lo, hi)];
        let actor = CorrectionCmac::new(build_cmac(&inputs, &params.size, 1)?, params.alpha);
        let critic = TdCritic::new(
            build_cmac(&inputs, &params.critic.size, 1)?,
            params.critic.gamma,
            params.critic.beta,
        )?;
        Ok(HeightGuardian {
            params: params.clone(),
            control_period_s,
            core: ActorCritic::new(actor, critic),
            average_m: 0.0,
        })
    }

    /// How far the height is outside the band (negative inside).
    fn excess_m(&self, ctx: &StepContext) -> f64 {
        (ctx.sensors.body_height_m - self.average_m).abs() - self.params.band_m
    }
}

impl Guardian for HeightGuardian {
    fn name(&self) -> &'static str {
        "height"
    }

    fn role(&self) -> GuardianRole {
        GuardianRole::Height
    }

    fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        let violated = self.excess_m(ctx) > 0.0;
        // The average follows the height after the check, so a sudden drop is seen as one.
        let blend = (self.control_period_s / self.params.average_time_s).min(1.0);
        self.average_m += blend * (ctx.sensors.body_height_m - self.average_m);
        if !violated {
            self.core.stand_down();
            return Ok(None);
        }
        self.core.acting = true;
        let knee = joint_index(ctx.support_leg, JointKind::Knee);
        let x = [ctx.step_length_m, ctx.sensors.body_height_m];
        let value = self.core.actor.propose(&x, &[knee], &ctx.cpg_rad)?;
        Ok(Some(Proposal::single(knee, value[0])))
    }

    fn acting(&self) -> bool {
        self.core.acting
    }

    fn critique(
        &mut self,
        ctx: &StepContext,
        failure: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        let x = [ctx.step_length_m, ctx.sensors.body_height_m];
        let td = self
            .core
            .critique(&x, self.excess_m(ctx), HEIGHT_SPAN_M, failure)?;
        Ok(Some(td))
    }

    fn learn(&mut self, applied_rad: &[f64; LEG_JOINTS], r_hat: f64) -> Result<(), ControlError> {
        self.core.learn(applied_rad, r_hat)
    }

    fn set_learning(&mut self, on: bool) {
        self.core.set_learning(on);
    }

    fn begin_episode(&mut self, ctx: &StepContext) {
        self.average_m = ctx.sensors.body_height_m;
        self.core.begin_episode();
    }

    fn save(&self) -> serde_json::Value {
        self.core.save()
    }

    fn load(&mut self, state: &serde_json::Value) -> Result<(), ControlError> {
        self.core.load(state, "controller.guardians.height")
    }
}
