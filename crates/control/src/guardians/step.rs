//! The step constraint (section 3.2, Figure 7): imaginary obstacles on the ground that the
//! free foot must clear. A predefined critic: -1 when the free foot hits an obstacle, 0
//! otherwise (section 3.3). It never acts ("there is no peripheral controller that handles
//! this task in particular because it is relatively complex").
//!
//! The obstacles: "The distance between these obstacles is equal to the desired step length
//! minus the obstacle length. The obstacles also move at a speed equal to the desired walking
//! speed, functioning as a tread-mill. The height of the obstacles is a predefined constant
//! with a reasonable value. The length is a simple linear function of the desired step
//! length." So, relative to the hip, a pattern repeating every S (one obstacle and one gap)
//! moves backwards at the desired walking speed, which is the speed at which the ideal gait's
//! supporting foot moves back under the hip; the pattern is anchored with a gap centred on
//! that ideal supporting foot, so footholds of the desired gait are always in gaps and every
//! swing must pass over obstacles. A hit is counted once, when the free foot's sole point
//! (from encoders) enters an obstacle below its top; the free foot is the leg the gait clock
//! has in swing.

use crate::context::StepContext;
use crate::error::ControlError;
use crate::gait::{ideal_foot, leg_phase};
use crate::guardian::Guardian;
use crate::scenario::StepParams;
use biped_robot::FailureReason;

pub struct StepGuardian {
    params: StepParams,
    inside: bool,
    hits: u64,
}

impl StepGuardian {
    pub fn new(params: &StepParams) -> Self {
        StepGuardian { params: params.clone(), inside: false, hits: 0 }
    }

    /// Obstacle length for a step length (a linear function of S).
    pub fn obstacle_length_m(&self, step_length_m: f64) -> f64 {
        self.params.obstacle_length_per_step * step_length_m.abs() + self.params.obstacle_length_offset_m
    }

    /// Whether a foot at `x_m` relative to the hip and `y_m` above the ground is inside an
    /// obstacle, for the gait state of `ctx`.
    pub fn in_obstacle(&self, ctx: &StepContext, x_m: f64, y_m: f64) -> bool {
        let s = ctx.step_length_m.abs();
        let length = self.obstacle_length_m(s);
        if s < 1e-6 || length <= 0.0 || y_m >= self.params.obstacle_height_m {
            return false;
        }
        let support_phase = leg_phase(ctx.phase, ctx.support_leg);
        let (foothold_x, _) = ideal_foot(support_phase, ctx.step_length_m, 0.0);
        // Distance ahead of a gap centre, folded into one period of the pattern; obstacles
        // are centred half a step from each gap centre.
        let d = (x_m - foothold_x).rem_euclid(s);
        (d - s / 2.0).abs() < length / 2.0
    }

    /// Obstacles hit since the guardian was made.
    pub fn hits(&self) -> u64 {
        self.hits
    }
}

impl Guardian for StepGuardian {
    fn name(&self) -> &'static str {
        "step"
    }

    fn critique(&mut self, ctx: &StepContext, _failure: Option<FailureReason>) -> Result<Option<f64>, ControlError> {
        let free = ctx.support_leg.other();
        let foot = ctx.sensors.feet[free.index()];
        let inside = self.in_obstacle(ctx, foot.x_m, foot.y_m);
        let hit = inside && !self.inside;
        self.inside = inside;
        if hit {
            self.hits += 1;
        }
        Ok(Some(if hit { -1.0 } else { 0.0 }))
    }

    fn begin_episode(&mut self, _ctx: &StepContext) {
        self.inside = false;
    }
}
