//! The posture guardian (section 3.2, Figure 5; thresholds of sections 4.1-4.2).
//!
//! A CMAC of the posture at the current and two previous control periods, p(t), p(t-1),
//! p(t-2) (resolutions 20, 20, 5, four layers, inputs truncated at +-pi/5), outputs three
//! corrections: the supporting ankle and the two hips. It intervenes when |posture| exceeds
//! pi/20. Interpretation: the two hip outputs are the supporting and the free hip (not right
//! and left), so that one learned correction serves both legs alike.
//!
//! Its critic is a TD critic CMAC on the same inputs (Figure 10). The raw reinforcement is 0
//! while |posture| is within pi/20, falls linearly to -1 as it approaches pi/5, and is -1 at
//! any failure (terminal).

use super::ActorCritic;
use crate::context::StepContext;
use crate::correction::{build_cmac, proposal_for, support_ankle_and_hips, CorrectionCmac};
use crate::error::ControlError;
use crate::guardian::{Guardian, GuardianRole, Proposal};
use crate::scenario::PostureParams;
use biped_learn::TdCritic;
use biped_robot::{FailureReason, LEG_JOINTS};

/// The posture guardian (Figure 5): corrects the supporting ankle and both hips while the
/// posture is beyond its threshold, and critiques by TD.
pub struct PostureGuardian {
    params: PostureParams,
    core: ActorCritic,
    /// The first PD teacher of Figure 12 (pre-training only): gains on posture and its rate,
    /// and the control period for the rate.
    ankle_teacher: Option<(f64, f64, f64)>,
}

impl PostureGuardian {
    /// A posture guardian with untrained CMACs and no teacher.
    pub fn new(params: &PostureParams) -> Result<Self, ControlError> {
        let c = params.clip_rad;
        let inputs = [
            ("posture_rad", -c, c),
            ("posture_prev_rad", -c, c),
            ("posture_prev2_rad", -c, c),
        ];
        let actor = CorrectionCmac::new(build_cmac(&inputs, &params.size, 3)?, params.alpha);
        let critic = TdCritic::new(
            build_cmac(&inputs, &params.critic.size, 1)?,
            params.critic.gamma,
            params.critic.beta,
        )?;
        Ok(PostureGuardian {
            params: params.clone(),
            core: ActorCritic::new(actor, critic),
            ankle_teacher: None,
        })
    }

    /// Pre-training (Figure 12): a PD teacher on posture whose action is added to this
    /// CMAC's ankle output, `kp p + kd dp/dt`; a backward lean (positive posture) is met by a
    /// positive ankle angle, which tips the shank and body forward over the foot.
    pub fn with_ankle_teacher(mut self, kp: f64, kd: f64, control_period_s: f64) -> Self {
        self.ankle_teacher = Some((kp, kd, control_period_s));
        self
    }

    /// Whether |posture| is beyond the intervention threshold.
    pub fn violated(&self, ctx: &StepContext) -> bool {
        ctx.sensors.posture_rad.abs() > self.params.threshold_rad
    }
}

impl Guardian for PostureGuardian {
    fn name(&self) -> &'static str {
        "posture"
    }

    fn role(&self) -> GuardianRole {
        GuardianRole::Posture
    }

    fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        if !self.violated(ctx) {
            self.core.stand_down();
            return Ok(None);
        }
        self.core.acting = true;
        let joints = support_ankle_and_hips(ctx.support_leg);
        let values = self
            .core
            .actor
            .propose(&ctx.posture_history_rad, &joints, &ctx.cpg_rad)?;
        let mut p = proposal_for(&joints, &values);
        if let (Some(ankle), Some((kp, kd, dt))) =
            (&mut p.joints_rad[joints[0]], self.ankle_teacher)
        {
            let [p0, p1, _] = ctx.posture_history_rad;
            *ankle += kp * p0 + kd * (p0 - p1) / dt;
        }
        Ok(Some(p))
    }

    fn acting(&self) -> bool {
        self.core.acting
    }

    fn critique(
        &mut self,
        ctx: &StepContext,
        failure: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        let excess = ctx.sensors.posture_rad.abs() - self.params.threshold_rad;
        let span = self.params.clip_rad - self.params.threshold_rad;
        let td = self
            .core
            .critique(&ctx.posture_history_rad, excess, span, failure)?;
        Ok(Some(td))
    }

    fn learn(&mut self, applied_rad: &[f64; LEG_JOINTS], r_hat: f64) -> Result<(), ControlError> {
        self.core.learn(applied_rad, r_hat)
    }

    fn set_learning(&mut self, on: bool) {
        self.core.set_learning(on);
    }

    fn begin_episode(&mut self, _ctx: &StepContext) {
        self.core.begin_episode();
    }

    fn save(&self) -> serde_json::Value {
        self.core.save()
    }

    fn load(&mut self, state: &serde_json::Value) -> Result<(), ControlError> {
        self.core.load(state, "controller.guardians.posture")
    }
}
