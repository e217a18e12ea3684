//! One episode on a robot (section 4.2): "The robot always starts standing up in a straight
//! posture ... Each walking experiment starts with zero step length and increases until it
//! reaches the desired value. Before stopping, the step length decreases continuously until
//! it reaches zero." A failure (|posture| > pi/5, body height < 0.6 m, or a non-finite
//! simulation) ends it; the caller resets the robot and learning goes on.

use crate::controller::{Controller, StepRecord};
use crate::error::ControlError;
use crate::foot_placement::ACTING_M;
use biped_robot::{FailureReason, Readings, Robot, RobotError, Sensors};

/// The commands of an episode over time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Planned length of the walk.
    pub duration_s: f64,
    /// Desired step length S once ramped up, m.
    pub step_length_m: f64,
    /// Walking period T, s.
    pub period_s: f64,
    /// Ramp time of the step length, up at the start and down before the end.
    pub ramp_s: f64,
}

impl Schedule {
    /// The step-length command at time t: a linear ramp from 0 up to S, S, and a ramp down
    /// to 0 at the planned end.
    pub fn step_length_at(&self, t_s: f64) -> f64 {
        if self.ramp_s <= 0.0 {
            return if t_s < self.duration_s {
                self.step_length_m
            } else {
                0.0
            };
        }
        let up = t_s / self.ramp_s;
        let down = (self.duration_s - t_s) / self.ramp_s;
        self.step_length_m * up.min(down).clamp(0.0, 1.0)
    }

    /// Gait phase at time t (phase 0 at the start).
    pub fn phase_at(&self, t_s: f64) -> f64 {
        (t_s / self.period_s).rem_euclid(1.0)
    }
}

/// How an episode went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSummary {
    /// Time walked before failure, or the planned duration.
    pub walk_s: f64,
    /// Why it ended early, if it did.
    pub failure: Option<FailureReason>,
    /// Control periods stepped.
    pub control_periods: u64,
    /// Control periods in which the posture guardian intervened.
    pub posture_periods: u64,
    /// Control periods in which the foot placement controller changed the CPG's step length
    /// by at least `crate::foot_placement::ACTING_M` (0 without it).
    pub foot_placement_periods: u64,
    /// The sum over control periods of that change's size, |dS|, m.
    pub foot_placement_abs_sum_m: f64,
    /// Times the free foot entered a step obstacle.
    pub obstacle_hits: u64,
    /// Electrical energy drawn over the episode, J.
    pub energy_j: f64,
    /// Operator dead time before it (hardware restarts).
    pub dead_time_s: f64,
    /// How far the body went forward, from the encoders alone (odometry): the sum, over
    /// control periods in which the same foot stayed the lower one, of how far that foot
    /// moved back relative to the hip.
    pub odometry_m: f64,
    /// How far the step-length command asked it to go: the integral of the desired walking
    /// speed 2 S / T.
    pub desired_distance_m: f64,
}

impl EpisodeSummary {
    /// Whether it ended without a failure.
    pub fn completed(&self) -> bool {
        self.failure.is_none()
    }

    /// A walk, not a stand: it went at least half the distance asked for. A robot that
    /// survives the planned time standing still (an untrained CPG does) has not walked.
    pub fn walked(&self) -> bool {
        self.odometry_m >= 0.5 * self.desired_distance_m
    }
}

/// Run one episode from a reset with `seed`. `observe` sees every control period's record and
/// the readings that followed its action.
pub fn run_episode<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    observe: &mut dyn FnMut(&StepRecord, &Readings),
) -> Result<EpisodeSummary, ControlError> {
    let reset = robot.reset(Some(seed))?;
    let mut readings = reset.readings;
    let params = robot.params().clone();
    let mut last_sensors = Sensors::from_counts(&params, &readings.encoder_counts);
    controller.begin_episode(&last_sensors, &last_sensors.joints_rad);
    let dt = robot.control_period_s();
    let mut summary = EpisodeSummary {
        walk_s: 0.0,
        failure: None,
        control_periods: 0,
        posture_periods: 0,
        foot_placement_periods: 0,
        foot_placement_abs_sum_m: 0.0,
        obstacle_hits: 0,
        energy_j: 0.0,
        dead_time_s: reset.dead_time_s,
        odometry_m: 0.0,
        desired_distance_m: 0.0,
    };
    let mut k: u64 = 0;
    loop {
        let t = k as f64 * dt;
        if t >= schedule.duration_s - 1e-9 {
            summary.walk_s = t;
            return Ok(summary);
        }
        let s = schedule.step_length_at(t);
        let phase = schedule.phase_at(t);
        let targets = controller.step(&last_sensors, readings.energy_j, t, phase, s)?;
        if let Some(record) = controller.last_record() {
            summary.posture_periods += record.posture_acting as u64;
            let change_m = record.step_length_change_m.abs();
            summary.foot_placement_periods += (change_m >= ACTING_M) as u64;
            summary.foot_placement_abs_sum_m += change_m;
            summary.obstacle_hits += record.obstacle_hit as u64;
        }
        k += 1;
        summary.control_periods = k;
        let t_next = k as f64 * dt;
        summary.desired_distance_m += 2.0 * s / schedule.period_s * dt;
        let (next, failure) = match robot.step(&targets) {
            Ok(r) => {
                let sensors = Sensors::from_counts(&params, &r.encoder_counts);
                let leg = sensors.support_leg;
                if leg == last_sensors.support_leg {
                    summary.odometry_m +=
                        last_sensors.feet[leg.index()].x_m - sensors.feet[leg.index()].x_m;
                }
                last_sensors = sensors;
                (Some(r), sensors.failure(&params))
            }
            Err(RobotError::Diverged { .. }) => (None, Some(FailureReason::Nan)),
            Err(e) => return Err(e.into()),
        };
        if let (Some(r), Some(record)) = (&next, controller.last_record()) {
            summary.energy_j += r.energy_j;
            observe(record, r);
        }
        if let Some(failure) = failure {
            controller.fail(
                next.as_ref().map(|_| &last_sensors),
                next.as_ref().map_or(0.0, |r| r.energy_j),
                t_next,
                schedule.phase_at(t_next),
                schedule.step_length_at(t_next),
                failure,
            )?;
            summary.walk_s = t_next;
            summary.failure = Some(failure);
            // The step-constraint critic may have seen a last hit in the terminal transition.
            return Ok(summary);
        }
        readings = next.expect("readings exist when there is no failure");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_length_ramps_up_holds_and_ramps_down() {
        let s = Schedule {
            duration_s: 80.0,
            step_length_m: 0.1,
            period_s: 1.2,
            ramp_s: 2.0,
        };
        assert_eq!(s.step_length_at(0.0), 0.0);
        assert!((s.step_length_at(1.0) - 0.05).abs() < 1e-12);
        assert_eq!(s.step_length_at(40.0), 0.1);
        assert!((s.step_length_at(79.0) - 0.05).abs() < 1e-12);
        assert_eq!(s.step_length_at(80.0), 0.0);
        assert!((s.phase_at(1.8) - 0.5).abs() < 1e-12);
    }
}
