//! The learning run of sections 4.2-4.3: episodes from standing, a reset after every
//! failure, learning throughout, until one walk lasts the target (80 s in the paper) or the
//! simulated-time limit is reached. Its statistics are the learning curve of Figure 13 and
//! the posture intervention frequency of Figure 24.
//!
//! With `learning.confirm_without_learning` (our option; the paper stops at the first 80 s
//! walk), a target walk made while learning is followed at once by a walk with learning off
//! and sigma 0, and learning ends only when that one reaches the target too: a walk made
//! while the CPG was still adapting to the guardians' corrections can rely on that
//! adaptation, and the frozen controller then falls.
//!
//! A walk counts as the target walk only if it lasted the target time without failure and
//! went at least half the distance the step-length command asked for, by encoder odometry:
//! standing still for 80 s is not walking (an untrained CPG does exactly that).
//!
//! Averaging (Figure 13's "average successful walking time"): the mean walk time of the
//! last `learning.average_episodes` episodes, every episode counted, failed or not, because a
//! walk's length up to its failure is what the curve measures.

use crate::controller::{Controller, Mode};
use crate::episode::{run_episode, EpisodeSummary, Schedule};
use crate::error::ControlError;
use crate::scenario::Scenario;
use biped_robot::{FailureReason, Robot};
use serde::{Deserialize, Serialize};

/// One episode of the learning run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Learning time (walking, simulated) at the end of the episode.
    pub end_s: f64,
    pub walk_s: f64,
    pub failure: Option<FailureReason>,
    /// Fraction of control periods in which the posture guardian intervened.
    pub posture_fraction: f64,
    pub obstacle_hits: u64,
    pub dead_time_s: f64,
    /// Forward travel from the encoders (see `EpisodeSummary::odometry_m`).
    #[serde(default)]
    pub odometry_m: f64,
    /// A confirmation walk with learning off (`learning.confirm_without_learning`).
    #[serde(default)]
    pub frozen: bool,
}

/// Where a learning run stands; saved in checkpoints so a run resumes where it stopped.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub episodes: u64,
    /// Time spent walking (simulated, or real on hardware).
    pub walking_s: f64,
    /// Time spent restarting after falls (hardware).
    pub dead_s: f64,
    pub longest_walk_s: f64,
    pub learned: bool,
    /// Walking time when the target walk was first reached.
    pub walking_s_to_learn: Option<f64>,
    pub rows: Vec<EpisodeRow>,
}

impl Progress {
    /// Mean walk time of the last `n` episodes.
    pub fn average_walk_s(&self, n: usize) -> f64 {
        let tail = &self.rows[self.rows.len().saturating_sub(n)..];
        if tail.is_empty() {
            0.0
        } else {
            tail.iter().map(|r| r.walk_s).sum::<f64>() / tail.len() as f64
        }
    }

    /// Add an episode's outcome; returns whether it was a target walk. `accept`: a target
    /// walk ends learning (otherwise a confirmation must follow, see `learn`).
    pub fn record(
        &mut self,
        e: &EpisodeSummary,
        target_walk_s: f64,
        accept: bool,
        frozen: bool,
    ) -> bool {
        self.episodes += 1;
        self.walking_s += e.walk_s;
        self.dead_s += e.dead_time_s;
        self.longest_walk_s = self.longest_walk_s.max(e.walk_s);
        let reached = e.completed() && e.walked() && e.walk_s >= target_walk_s - 1e-6;
        if reached && accept && !self.learned {
            self.learned = true;
            self.walking_s_to_learn = Some(self.walking_s);
        }
        self.rows.push(EpisodeRow {
            end_s: self.walking_s,
            walk_s: e.walk_s,
            failure: e.failure,
            posture_fraction: if e.control_periods > 0 {
                e.posture_periods as f64 / e.control_periods as f64
            } else {
                0.0
            },
            obstacle_hits: e.obstacle_hits,
            dead_time_s: e.dead_time_s,
            odometry_m: e.odometry_m,
            frozen,
        });
        reached
    }
}

/// What the caller wants after an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// The seed of episode `n` of a run seeded `seed` (each episode starts differently, the run
/// is reproducible).
pub fn episode_seed(seed: u64, n: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(n.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        ^ 0x94D0_49BB_1331_11EB
}

/// The schedule of a learning episode: the scenario's gait for the target walk.
pub fn learning_schedule(s: &Scenario) -> Schedule {
    Schedule {
        duration_s: s.learning.target_walk_s,
        step_length_m: s.gait.step_length_m,
        period_s: s.gait.period_s,
        ramp_s: s.gait.ramp_s,
    }
}

/// Learn until the target walk, `max_walking_s` of walking, or `after_episode` says stop.
pub fn learn<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    scenario: &Scenario,
    seed: u64,
    progress: &mut Progress,
    max_walking_s: f64,
    after_episode: &mut dyn FnMut(&Progress, &Controller) -> Result<Flow, ControlError>,
) -> Result<(), ControlError> {
    controller.set_mode(Mode::learning());
    let schedule = learning_schedule(scenario);
    let target = scenario.learning.target_walk_s;
    let confirm = scenario.learning.confirm_without_learning;
    while !progress.learned && progress.walking_s < max_walking_s {
        let summary = run_episode(
            robot,
            controller,
            &schedule,
            episode_seed(seed, progress.episodes),
            &mut |_, _| {},
        )?;
        let reached = progress.record(&summary, target, !confirm, false);
        if confirm && reached {
            // The walk was made while learning; it counts only if the controller, frozen,
            // walks the target too.
            controller.set_mode(Mode::evaluation());
            let check = run_episode(
                robot,
                controller,
                &schedule,
                episode_seed(seed, progress.episodes),
                &mut |_, _| {},
            );
            controller.set_mode(Mode::learning());
            progress.record(&check?, target, true, true);
        }
        if after_episode(progress, controller)? == Flow::Stop {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(walk_s: f64, failure: Option<FailureReason>) -> EpisodeSummary {
        EpisodeSummary {
            walk_s,
            failure,
            control_periods: 100,
            posture_periods: 25,
            obstacle_hits: 1,
            energy_j: 0.0,
            dead_time_s: 0.0,
            odometry_m: walk_s * 0.1,
            desired_distance_m: walk_s * 0.15,
        }
    }

    #[test]
    fn progress_averages_the_last_episodes_and_notices_the_target() {
        let mut p = Progress::default();
        p.record(
            &summary(2.0, Some(FailureReason::Posture)),
            80.0,
            true,
            false,
        );
        p.record(
            &summary(4.0, Some(FailureReason::Height)),
            80.0,
            true,
            false,
        );
        assert_eq!(p.average_walk_s(1), 4.0);
        assert_eq!(p.average_walk_s(10), 3.0);
        assert!(!p.learned);
        let mut stood = summary(80.0, None);
        stood.odometry_m = 0.01;
        p.record(&stood, 80.0, true, false);
        assert!(!p.learned, "80 s standing still is not a walk");
        assert!(
            p.record(&summary(80.0, None), 80.0, false, false),
            "a target walk"
        );
        assert!(!p.learned, "not accepted without its confirmation");
        p.record(&summary(80.0, None), 80.0, true, true);
        assert!(p.learned);
        assert_eq!(p.walking_s_to_learn, Some(246.0));
        assert_eq!(p.rows[0].posture_fraction, 0.25);
        assert_eq!(p.longest_walk_s, 80.0);
    }

    #[test]
    fn episode_seeds_differ() {
        assert_ne!(episode_seed(1, 0), episode_seed(1, 1));
        assert_ne!(episode_seed(1, 0), episode_seed(2, 0));
    }
}
