//! The learning run of sections 4.2-4.3: episodes from standing, a reset after every
//! failure, learning throughout, until the controller has learned to walk the target (80 s in
//! the paper) or the simulated-time limit is reached. Its statistics are the learning curve
//! of Figure 13 and the posture intervention frequency of Figure 24.
//!
//! Learned means frozen: the paper stops at the first 80 s walk, made while learning and
//! exploring, and such a walk can rely on the adaptation that was going on during it. Here a
//! target walk made while learning is followed at once by `learning.confirmation_walks`
//! walks with learning and the search off (sigma 0), each from a start drawn from a stream
//! of its own (other start tilts than any learning episode's), and learning ends only when
//! every one of them walks the target too; the first that falls sends learning on. Their
//! time counts as learning time (it is walking the robot does), so it is in
//! `walking_s_to_learn`.
//!
//! With `learning.continue_sim_hours`, learning goes on after the first confirmed walk for
//! that much more walking and then confirms again: the controller learned from more of its
//! own walking (what eq. (1) does once walking no longer fails) is what a user keeps.
//!
//! A walk counts as the target walk only if it lasted the target time without failure and
//! went at least half the distance the step-length command asked for, by encoder odometry:
//! standing still for 80 s is not walking (an untrained CPG does exactly that).
//!
//! What learns in a learning episode is what the scenario's learning strategy says
//! (`actor.search`; `crate::controller` lists it in full). Under the per-period strategy
//! (`step`, the paper's): in every control period the Gaussian unit explores with SSR's sigma,
//! the CPG and every guardian that acted learn by eq. (1), the TD critics by eqs. (4)-(6), and
//! the CPG copies the guardians' corrections by LMS (`supervised`). Under the episode search
//! (`episode`, ours): before each episode the search perturbs the CPG's weights, and after the
//! second of a pair it learns by eq. (1) from the two walks' reinforcements
//! ([`run_search_episode`]); in every period sigma is 0 and the CPG has no eq. (1), while the
//! guardians' eq. (1), the critics and the LMS copy learn as under `step`. The confirmation
//! walks learn nothing (`Mode::evaluation`) and run no search.
//!
//! Averaging (Figure 13's "average successful walking time"): the mean walk time of the
//! last `learning.average_episodes` episodes, every episode counted, failed or not, because a
//! walk's length up to its failure is what the curve measures.

use crate::controller::{Controller, Mode, StepRecord};
use crate::episode::{run_episode, EpisodeSummary, Schedule};
use crate::error::ControlError;
use crate::scenario::Scenario;
use crate::search::{episode_reinforcement, sensed_cost_of_transport};
use biped_robot::{Check, FailureReason, Readings, Robot, ScenarioError};
use serde::{Deserialize, Serialize};

/// One episode of the learning run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// Learning time (walking, simulated) at the end of the episode.
    pub end_s: f64,
    /// Time walked, s: up to the failure, or the whole target walk.
    pub walk_s: f64,
    /// Why it ended early, if it did.
    pub failure: Option<FailureReason>,
    /// Fraction of control periods in which the posture guardian intervened.
    pub posture_fraction: f64,
    /// With foot placement on: the fraction of control periods in which it acted
    /// (`crate::foot_placement::ACTING_M`), and its mean |dS| over the episode, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_placement: Option<(f64, f64)>,
    /// Times the free foot entered a step obstacle.
    pub obstacle_hits: u64,
    /// Restart time before the episode, s (operator dead time on hardware).
    pub dead_time_s: f64,
    /// Forward travel from the encoders (see `EpisodeSummary::odometry_m`).
    #[serde(default)]
    pub odometry_m: f64,
    /// A confirmation walk with learning off.
    #[serde(default)]
    pub frozen: bool,
}

/// The longest time a loaded `Progress` may hold, s (about 30 years: no run walks that long;
/// a larger or negative time is a damaged or edited checkpoint).
pub const MAX_PROGRESS_S: f64 = 1e9;

/// Where a learning run stands; saved in checkpoints so a run resumes where it stopped.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Episodes recorded, confirmation walks included.
    pub episodes: u64,
    /// Time spent walking (simulated, or real on hardware).
    pub walking_s: f64,
    /// Time spent restarting after falls (hardware).
    pub dead_s: f64,
    /// Longest walk so far, s.
    pub longest_walk_s: f64,
    /// A target walk has been confirmed by the frozen controller. Learning then ends, or with
    /// `learning.continue_sim_hours` goes on and confirms again.
    pub learned: bool,
    /// Walking time when the first confirmed walk ended (its confirmations included).
    pub walking_s_to_learn: Option<f64>,
    /// The confirmation walks that made it learned (each the target length).
    #[serde(default)]
    pub confirmation_walks_s: Vec<f64>,
    /// Confirmation attempts so far (each starts a fresh confirmation seed stream position).
    #[serde(default)]
    pub confirmations_run: u64,
    /// With continued learning: whether the continued stretch is over and the controller was
    /// confirmed again, and those final confirmation walks.
    #[serde(default)]
    pub continued: bool,
    /// Walk times of the confirmation after continued learning, s.
    #[serde(default)]
    pub final_confirmation_walks_s: Vec<f64>,
    /// Whether every walk of that final confirmation reached the target.
    #[serde(default)]
    pub learned_after_continuing: bool,
    /// The start seed of the last learning episode (the episode search's pairs share one).
    #[serde(default)]
    pub last_learning_seed: Option<u64>,
    /// Every episode so far, in order.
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

    /// Check a loaded progress as a scenario is checked (`c` names the file and the section):
    /// every time finite, not negative and at most [`MAX_PROGRESS_S`], every fraction in
    /// [0, 1], the time to learn within the time walked, and one row per episode.
    pub fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        let time = |c: &Check, name: &str, v: f64| c.within(name, v, 0.0, MAX_PROGRESS_S, "s");
        time(c, "walking_s", self.walking_s)?;
        time(c, "dead_s", self.dead_s)?;
        time(c, "longest_walk_s", self.longest_walk_s)?;
        if let Some(t) = self.walking_s_to_learn {
            c.within(
                "walking_s_to_learn",
                t,
                0.0,
                self.walking_s,
                "s (within walking_s)",
            )?;
        }
        for (name, walks) in [
            ("confirmation_walks_s", &self.confirmation_walks_s),
            (
                "final_confirmation_walks_s",
                &self.final_confirmation_walks_s,
            ),
        ] {
            for (i, &w) in walks.iter().enumerate() {
                time(c, &format!("{name}[{i}]"), w)?;
            }
        }
        if self.rows.len() as u64 != self.episodes {
            return Err(c.error(
                "rows",
                format!(
                    "has {} episodes, but `episodes` = {}: every episode has one row",
                    self.rows.len(),
                    self.episodes
                ),
            ));
        }
        for (i, r) in self.rows.iter().enumerate() {
            let row = c.at(&format!("rows[{i}]"));
            time(&row, "end_s", r.end_s)?;
            time(&row, "walk_s", r.walk_s)?;
            time(&row, "dead_time_s", r.dead_time_s)?;
            row.within("posture_fraction", r.posture_fraction, 0.0, 1.0, "")?;
            row.within(
                "odometry_m",
                r.odometry_m,
                -MAX_PROGRESS_S,
                MAX_PROGRESS_S,
                "m",
            )?;
        }
        Ok(())
    }

    /// Add an episode's outcome; returns whether it was a target walk (the target length,
    /// no failure, and a walk, not a stand).
    pub fn record(&mut self, e: &EpisodeSummary, target_walk_s: f64, frozen: bool) -> bool {
        self.episodes += 1;
        self.walking_s += e.walk_s;
        self.dead_s += e.dead_time_s;
        self.longest_walk_s = self.longest_walk_s.max(e.walk_s);
        self.rows.push(EpisodeRow {
            end_s: self.walking_s,
            walk_s: e.walk_s,
            failure: e.failure,
            posture_fraction: if e.control_periods > 0 {
                e.posture_periods as f64 / e.control_periods as f64
            } else {
                0.0
            },
            foot_placement: (e.foot_placement_abs_sum_m > 0.0 && e.control_periods > 0).then(
                || {
                    let n = e.control_periods as f64;
                    (
                        e.foot_placement_periods as f64 / n,
                        e.foot_placement_abs_sum_m / n,
                    )
                },
            ),
            obstacle_hits: e.obstacle_hits,
            dead_time_s: e.dead_time_s,
            odometry_m: e.odometry_m,
            frozen,
        });
        e.completed() && e.walked() && e.walk_s >= target_walk_s - 1e-6
    }
}

/// What the caller wants after an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on learning.
    Continue,
    /// Stop after this episode (the progress stays resumable).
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

/// The seed of confirmation walk `n` of a run seeded `seed`: a stream apart from the
/// learning episodes' (`episode_seed`), so confirmations start from other tilts.
pub fn confirmation_seed(seed: u64, n: u64) -> u64 {
    episode_seed(seed ^ 0xC0_4F_1E_3D_5A_7B_9C_0E, n)
}

/// Walk the frozen controller (learning and search off) `walks` times from confirmation
/// starts; stops at the first that misses the target. Returns the walks and whether all
/// reached it. Leaves the controller in learning mode.
fn confirm<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    scenario: &Scenario,
    seed: u64,
    progress: &mut Progress,
) -> Result<(Vec<f64>, bool), ControlError> {
    let schedule = learning_schedule(scenario);
    let target = scenario.learning.target_walk_s;
    controller.set_mode(Mode::evaluation());
    let mut walks = Vec::new();
    let mut all = true;
    let (mut hits, mut walked_s) = (0u64, 0.0);
    for _ in 0..scenario.learning.confirmation_walks {
        let n = progress.confirmations_run;
        progress.confirmations_run += 1;
        let summary = run_episode(
            robot,
            controller,
            &schedule,
            confirmation_seed(seed, n),
            &mut |_, _| {},
        );
        let summary = match summary {
            Ok(s) => s,
            Err(e) => {
                controller.set_mode(Mode::learning());
                return Err(e);
            }
        };
        walks.push(summary.walk_s);
        hits += summary.obstacle_hits;
        walked_s += summary.walk_s;
        if !progress.record(&summary, target, true) {
            all = false;
            break;
        }
    }
    all = all && clears_obstacles(hits, walked_s, scenario);
    controller.set_mode(Mode::learning());
    Ok((walks, all))
}

/// With `learning.confirmation_max_obstacle_hits_per_step` set, whether the confirmation
/// walks' free foot entered the step obstacles at most that often per step the gait commanded
/// (`hits` over all of them, two steps a period over their `walked_s`), as `biped bench`
/// reports a learned controller's hits; always true when the option is off (0).
fn clears_obstacles(hits: u64, walked_s: f64, scenario: &Scenario) -> bool {
    let limit = scenario.learning.confirmation_max_obstacle_hits_per_step;
    if limit <= 0.0 {
        return true;
    }
    let steps = (2.0 * walked_s / scenario.gait.period_s).max(1.0);
    hits as f64 / steps <= limit
}

/// Puts the robot into the world of the next episode: called before every episode with the
/// scenario it is to walk (the learning scenario itself, or with `learning.randomised` a
/// changed one; see `crate::randomise`). A robot that cannot change (the real one) is given
/// only the learning scenario.
pub type WorldChange<'a, R> = dyn FnMut(&mut R, &Scenario) -> Result<(), ControlError> + 'a;

/// Learn until the controller is learned (and, with `learning.continue_sim_hours`, has
/// learned that much longer and been confirmed again), `max_walking_s` of walking, or
/// `after_episode` says stop. Resumes where `progress` stands. `world` changes the robot
/// between episodes (see [`WorldChange`]).
#[allow(clippy::too_many_arguments)]
pub fn learn<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    scenario: &Scenario,
    seed: u64,
    progress: &mut Progress,
    max_walking_s: f64,
    world: &mut WorldChange<R>,
    after_episode: &mut dyn FnMut(&Progress, &Controller) -> Result<Flow, ControlError>,
) -> Result<(), ControlError> {
    controller.set_mode(Mode::learning());
    let schedule = learning_schedule(scenario);
    let target = scenario.learning.target_walk_s;
    let continue_s = scenario.learning.continue_sim_hours * 3600.0;
    loop {
        let continuing = progress.learned && continue_s > 0.0 && !progress.continued;
        if progress.learned && !continuing {
            break;
        }
        if continuing {
            let end = progress.walking_s_to_learn.unwrap_or(0.0) + continue_s;
            if progress.walking_s >= end {
                world(robot, scenario)?;
                let (walks, all) = confirm(robot, controller, scenario, seed, progress)?;
                progress.final_confirmation_walks_s = walks;
                progress.learned_after_continuing = all;
                progress.continued = true;
                after_episode(progress, controller)?;
                break;
            }
        } else if progress.walking_s >= max_walking_s {
            break;
        }
        let start = begin_learning_episode(
            robot, controller, scenario, seed, progress, continuing, world,
        )?;
        let summary = run_search_episode(
            robot,
            controller,
            scenario,
            &schedule,
            start,
            &mut |_, _| {},
        )?;
        let reached = progress.record(&summary, target, false);
        if reached && !progress.learned {
            world(robot, scenario)?;
            let (walks, all) = confirm(robot, controller, scenario, seed, progress)?;
            if all {
                controller.anchor_search();
                progress.learned = true;
                progress.walking_s_to_learn = Some(progress.walking_s);
                progress.confirmation_walks_s = walks;
            }
        }
        if after_episode(progress, controller)? == Flow::Stop {
            break;
        }
    }
    Ok(())
}

/// Choose the next learning episode's seed (the same one again while the episode search
/// compares the two halves of a mid pair), record it in `progress`, and put the robot into
/// that episode's world: randomised if `learning.randomised` applies, else the scenario's.
fn begin_learning_episode<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &Controller,
    scenario: &Scenario,
    seed: u64,
    progress: &mut Progress,
    continuing: bool,
    world: &mut WorldChange<R>,
) -> Result<u64, ControlError> {
    let start = match (controller.search_mid_pair(), progress.last_learning_seed) {
        (true, Some(same)) => same,
        _ => episode_seed(seed, progress.episodes),
    };
    progress.last_learning_seed = Some(start);
    let randomised = &scenario.learning.randomised;
    if randomised.applies(continuing) {
        world(robot, &randomised.draw(scenario, start))?;
    } else {
        world(robot, scenario)?;
    }
    Ok(start)
}

/// Run one learning episode from seed `start` as a trial of the episode search, and end the
/// trial with the episode's reinforcement (less the cost-of-transport charge, if weighted).
/// `observe` sees every control period's record, as in [`run_episode`].
pub fn run_search_episode<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    scenario: &Scenario,
    schedule: &Schedule,
    start: u64,
    observe: &mut dyn FnMut(&StepRecord, &Readings),
) -> Result<EpisodeSummary, ControlError> {
    let target = scenario.learning.target_walk_s;
    controller.begin_search_episode()?;
    let mut critic_sum = 0.0;
    let result = run_episode(
        robot,
        controller,
        schedule,
        start,
        &mut |record, readings| {
            critic_sum += record.judgement.total_critic;
            observe(record, readings);
        },
    );
    let summary = match result {
        Ok(s) => s,
        Err(e) => {
            controller.end_search_episode(None)?;
            return Err(e);
        }
    };
    let target_periods = (target / robot.control_period_s()).round() as u64;
    let cot_weight = scenario.actor.episode_search.cost_of_transport_weight;
    let cot_charge = if cot_weight > 0.0 {
        let weight_n = scenario.robot.robot_mass_kg() * scenario.sim.gravity_m_s2;
        cot_weight * sensed_cost_of_transport(summary.energy_j, weight_n, summary.odometry_m)
    } else {
        0.0
    };
    controller.end_search_episode(Some(
        episode_reinforcement(critic_sum, summary.control_periods, target_periods) - cot_charge,
    ))?;
    Ok(summary)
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
            foot_placement_periods: 0,
            foot_placement_abs_sum_m: 0.0,
            obstacle_hits: 1,
            energy_j: 0.0,
            dead_time_s: 0.0,
            odometry_m: walk_s * 0.1,
            desired_distance_m: walk_s * 0.15,
        }
    }

    #[test]
    fn the_clearance_option_counts_hits_per_commanded_step_and_is_off_at_zero() {
        let mut s = Scenario::paper();
        // Three 80 s walks at a 1.2 s period: 400 commanded steps.
        assert!(clears_obstacles(21, 240.0, &s), "off by default");
        s.learning.confirmation_max_obstacle_hits_per_step = 0.05;
        assert!(
            !clears_obstacles(21, 240.0, &s),
            "21 hits in 400 steps: 5.25 %"
        );
        assert!(clears_obstacles(20, 240.0, &s), "20 in 400: 5 %");
    }

    #[test]
    fn progress_averages_the_last_episodes_and_notices_the_target() {
        let mut p = Progress::default();
        p.record(&summary(2.0, Some(FailureReason::Posture)), 80.0, false);
        p.record(&summary(4.0, Some(FailureReason::Height)), 80.0, false);
        assert_eq!(p.average_walk_s(1), 4.0);
        assert_eq!(p.average_walk_s(10), 3.0);
        let mut stood = summary(80.0, None);
        stood.odometry_m = 0.01;
        assert!(
            !p.record(&stood, 80.0, false),
            "80 s standing still is not a walk"
        );
        assert!(p.record(&summary(80.0, None), 80.0, false), "a target walk");
        assert!(
            !p.learned,
            "recording never decides learned: confirmation does"
        );
        assert!(p.record(&summary(80.0, None), 80.0, true));
        assert!(p.rows.last().unwrap().frozen);
        assert_eq!(p.rows[0].posture_fraction, 0.25);
        assert_eq!(p.longest_walk_s, 80.0);
        assert_eq!(p.walking_s, 246.0);
    }

    #[test]
    fn episode_seeds_differ() {
        assert_ne!(episode_seed(1, 0), episode_seed(1, 1));
        assert_ne!(episode_seed(1, 0), episode_seed(2, 0));
        // Confirmations draw from a stream of their own.
        let learning: Vec<u64> = (0..1000).map(|n| episode_seed(1, n)).collect();
        assert!((0..100).all(|n| !learning.contains(&confirmation_seed(1, n))));
    }
}
