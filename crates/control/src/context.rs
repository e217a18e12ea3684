//! What every controller sees at a control period: the sensors (computed from encoders), the
//! posture history the posture CMAC reads (p(t), p(t-1), p(t-2), section 4.1), the gait clock
//! and the commands of the moment.

use biped_robot::{Leg, Sensors, LEG_JOINTS};

/// The state of one control period, shared by the CPG, the guardians and the critics.
#[derive(Debug, Clone, Copy)]
pub struct StepContext {
    /// What the encoders say: joint angles, posture, body height, feet and lower foot.
    pub sensors: Sensors,
    /// p(t), p(t-1), p(t-2).
    pub posture_history_rad: [f64; 3],
    /// Time since the episode started.
    pub time_s: f64,
    /// Gait phase in [0, 1): 0 is the right foot's touch-down (see `gait`).
    pub phase: f64,
    /// The step-length command of the moment (ramped, section 4.2).
    pub step_length_m: f64,
    /// The walking period T commanded, s.
    pub period_s: f64,
    /// The leg the gait clock says supports the body now. The guardians act on this leg's
    /// ankle and knee: it changes once per half period, where the encoder-derived lower foot
    /// (`sensors.support_leg`) flickers between legs through every double support.
    pub support_leg: Leg,
    /// Electrical energy drawn during the last control period.
    pub energy_j: f64,
    /// The CPG's output at this state: the base the guardians' relative corrections add to.
    pub cpg_rad: [f64; LEG_JOINTS],
}

/// p(t), p(t-1), p(t-2) across control periods.
#[derive(Debug, Clone, Copy, Default)]
pub struct PostureHistory {
    values: [f64; 3],
}

impl PostureHistory {
    /// A history as if the robot had been still at `posture_rad`.
    pub fn new(posture_rad: f64) -> Self {
        PostureHistory {
            values: [posture_rad; 3],
        }
    }

    /// Shift in a new reading as p(t), rad; the oldest is dropped.
    pub fn push(&mut self, posture_rad: f64) {
        self.values = [posture_rad, self.values[0], self.values[1]];
    }

    /// p(t), p(t-1), p(t-2), rad.
    pub fn values(&self) -> [f64; 3] {
        self.values
    }
}
