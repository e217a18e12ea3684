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
//! moves backwards at the desired walking speed 2S/T (the speed at which the ideal gait's
//! supporting foot moves back under the hip). Interpretation of where the obstacles are: on
//! the ground, starting from the foot that is about to swing. Each time the gait clock
//! starts a swing, the pattern is anchored with a gap centred on that foot's position as the
//! encoders give it, and then moves back with the ground at the desired speed. The swinging
//! foot passes over two obstacles, half a step and a step and a half ahead, and lands in the
//! gap two steps ahead of where it left (a stride of 2S relative to the ground); a foot that
//! drags, or a stride far from 2S, meets an obstacle. (Anchoring on the ideal gait's
//! footholds, or on the supporting foot, put the learned gaits' trailing foot inside an
//! obstacle at lift-off: they stand with their feet further apart than S, as the paper's
//! hardware did, Figures 15-16.) A hit is
//! counted once, when the free foot's sole point (from encoders) enters an obstacle below
//! its top; the free foot is the leg the gait clock has in swing. While the step-length
//! command is small (the ramps of section 4.2) the obstacles, whose length is a fraction of
//! S, would shrink to millimetres and a standing foot would "hit" them; obstacles shorter
//! than `step.min_obstacle_length_m` are not put on the ground.

use crate::context::StepContext;
use crate::error::ControlError;
use crate::gait::{ideal_foot, leg_phase};
use crate::guardian::{Guardian, GuardianRole};
use crate::scenario::StepParams;
use biped_robot::{FailureReason, Leg};

/// The step critic (Figure 7): -1 for each entry of the free foot into an obstacle, 0
/// otherwise; never acts.
pub struct StepGuardian {
    params: StepParams,
    inside: bool,
    hits: u64,
    /// The swinging leg the pattern was anchored on, where its foot was, and when.
    anchor: Option<(Leg, f64, f64)>,
}

impl StepGuardian {
    /// A step critic with no obstacle pattern anchored yet.
    pub fn new(params: &StepParams) -> Self {
        StepGuardian {
            params: params.clone(),
            inside: false,
            hits: 0,
            anchor: None,
        }
    }

    /// Obstacle length for a step length (a linear function of S).
    pub fn obstacle_length_m(&self, step_length_m: f64) -> f64 {
        self.params.obstacle_length_per_step * step_length_m.abs()
            + self.params.obstacle_length_offset_m
    }

    /// Whether a foot at `x_m` relative to the hip and `y_m` above the ground is inside an
    /// obstacle, for the gait state of `ctx`.
    pub fn in_obstacle(&self, ctx: &StepContext, x_m: f64, y_m: f64) -> bool {
        let s = ctx.step_length_m.abs();
        let length = self.obstacle_length_m(s);
        if s < 1e-6
            || length < self.params.min_obstacle_length_m
            || length <= 0.0
            || y_m >= self.params.obstacle_height_m
        {
            return false;
        }
        let foothold_x = match self.anchor {
            Some((_, x, t)) => x - 2.0 * s / ctx.period_s * (ctx.time_s - t),
            None => {
                ideal_foot(
                    leg_phase(ctx.phase, ctx.support_leg),
                    ctx.step_length_m,
                    0.0,
                )
                .0
            }
        };
        // Distance ahead of a gap centre, folded into one period of the pattern; obstacles
        // are centred half a step from each gap centre.
        let d = (x_m - foothold_x).rem_euclid(s);
        (d - s / 2.0).abs() < length / 2.0
    }

    /// Re-anchor the pattern on the free foot when a swing begins (the gait clock has
    /// changed the supporting leg): the foot leaves from a gap.
    pub fn anchor_on_support(&mut self, ctx: &StepContext) {
        let free = ctx.support_leg.other();
        if self.anchor.map(|(leg, _, _)| leg) != Some(free) {
            self.anchor = Some((free, ctx.sensors.feet[free.index()].x_m, ctx.time_s));
        }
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

    fn role(&self) -> GuardianRole {
        GuardianRole::StepObstacles
    }

    fn critique(
        &mut self,
        ctx: &StepContext,
        _failure: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        self.anchor_on_support(ctx);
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
        self.anchor = None;
    }
}
