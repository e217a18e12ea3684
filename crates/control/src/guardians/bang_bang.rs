//! The bang-bang posture controller of the hardware phase (section 4.3): "a posture
//! controller that uses bang-bang control. This controller intervenes at the hip joint level
//! ... has the same inputs and outputs as the posture CMAC and is used in parallel. It uses a
//! one-layer CMAC with low resolution inputs. The bang-bang action is activated only when the
//! posture deviation exceeds +-pi/10."
//!
//! Its CMAC starts as a bang-bang law: in the cells beyond +-pi/10 both hip corrections are
//! `+- hip_action_rad` in the direction that rights the torso (a backward lean, positive
//! posture, is met by flexing both hips, which tips the torso forward over the supporting
//! leg), the ankle correction zero; from there it learns by eq. (1) like every controller.
//! With one layer and four cells per input its output is piecewise constant: still bang-bang.

use super::{from_json, same_shape, to_json};
use crate::context::StepContext;
use crate::correction::{build_cmac, proposal_for, support_ankle_and_hips, CorrectionCmac};
use crate::error::ControlError;
use crate::guardian::{Guardian, Proposal};
use crate::scenario::BangBangParams;
use biped_robot::LEG_JOINTS;

/// The bang-bang posture controller (section 4.3): while |posture| exceeds its threshold it
/// proposes corrections of the supporting ankle and both hips (at first the hips only), and
/// learns them by eq. (1); it has no critic.
pub struct BangBangGuardian {
    threshold_rad: f64,
    actor: CorrectionCmac,
    acting: bool,
}

impl BangBangGuardian {
    /// `clip_rad`: the posture CMAC's input truncation, shared by this one's inputs.
    pub fn new(params: &BangBangParams, clip_rad: f64) -> Result<Self, ControlError> {
        let c = clip_rad;
        let inputs = [
            ("posture_rad", -c, c),
            ("posture_prev_rad", -c, c),
            ("posture_prev2_rad", -c, c),
        ];
        let mut cmac = build_cmac(&inputs, &params.size, 3)?;
        // Write the bang-bang law at the centre of every cell of the first input (one layer:
        // one LMS step with alpha 1 sets a cell exactly), whatever the history inputs read.
        let cells = params.size.resolutions[0];
        let history_cells = [params.size.resolutions[1], params.size.resolutions[2]];
        for i in 0..cells {
            let p = -c + (i as f64 + 0.5) * 2.0 * c / cells as f64;
            let action = if p > params.threshold_rad {
                params.hip_action_rad
            } else if p < -params.threshold_rad {
                -params.hip_action_rad
            } else {
                0.0
            };
            for j in 0..history_cells[0] {
                for k in 0..history_cells[1] {
                    let p1 = -c + (j as f64 + 0.5) * 2.0 * c / history_cells[0] as f64;
                    let p2 = -c + (k as f64 + 0.5) * 2.0 * c / history_cells[1] as f64;
                    cmac.lms(&[p, p1, p2], &[0.0, action, action], 1.0)?;
                }
            }
        }
        Ok(BangBangGuardian {
            threshold_rad: params.threshold_rad,
            actor: CorrectionCmac::new(cmac, params.alpha),
            acting: false,
        })
    }
}

impl Guardian for BangBangGuardian {
    fn name(&self) -> &'static str {
        "bang_bang"
    }

    fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        self.acting = ctx.sensors.posture_rad.abs() > self.threshold_rad;
        if !self.acting {
            self.actor.clear();
            return Ok(None);
        }
        let joints = support_ankle_and_hips(ctx.support_leg);
        let values = self
            .actor
            .propose(&ctx.posture_history_rad, &joints, &ctx.cpg_rad)?;
        Ok(Some(proposal_for(&joints, &values)))
    }

    fn acting(&self) -> bool {
        self.acting
    }

    fn learn(&mut self, applied_rad: &[f64; LEG_JOINTS], r_hat: f64) -> Result<(), ControlError> {
        self.actor.learn(applied_rad, r_hat)
    }

    fn begin_episode(&mut self, _ctx: &StepContext) {
        self.actor.clear();
        self.acting = false;
    }

    fn save(&self) -> serde_json::Value {
        to_json(&self.actor.cmac)
    }

    fn load(&mut self, state: &serde_json::Value) -> Result<(), ControlError> {
        let what = "controller.guardians.bang_bang";
        let cmac: biped_learn::Cmac = from_json(state, what)?;
        same_shape(&cmac, &self.actor.cmac, what)?;
        super::check_weights(&cmac, what, super::MAX_ANGLE_WEIGHT_RAD, " rad")?;
        self.actor.cmac = cmac;
        Ok(())
    }
}
