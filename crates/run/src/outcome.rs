//! One learning run, start to end, as `bench` and `ablate` run and tabulate it: pre-training,
//! learning (with continued learning if the scenario asks for it), then what the final
//! controller does frozen: its confirmation walks re-walked on the simulator with every
//! joule and step counted (cost of transport, obstacle hits per step), and, unless told not
//! to, the robustness grid (`biped_control::robustness`).
//!
//! The frozen walks start from the confirmation stream (`learning::confirmation_seed`): from
//! the very starts of the confirmation that made the controller learned, when it was learned
//! (the same walks again: the run is deterministic), otherwise from the next starts that
//! stream would have given (`biped_eval::frozen::confirmation_walks` walks and measures them).
//! A controller that never learned is walked all the same, so two variants can be compared
//! seed by seed.

use crate::grid::run_grid;
use crate::{pretrain_in_sim, RunBuilder, RunError};
use biped_control::learning::Flow;
use biped_control::robustness::{pass_fraction, Learned};
use biped_control::Scenario;
use biped_eval::first_average;
use biped_eval::frozen::confirmation_walks;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// One learning run's outcome (no NaN: it must come back from a shard's JSON exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunResult {
    /// The variant the run learned (`bench`: the scenario's name).
    pub variant: String,
    /// The run's seed.
    pub seed: u64,
    /// The controller the run ended with is confirmed: its confirmation walks all walked the
    /// target (after the continued learning too, when there was any).
    pub learned: bool,
    /// The first confirmation passed (before any continued learning).
    pub learned_first: bool,
    /// Simulated hours of walking to the first confirmed walk, if there was one.
    pub sim_hours_to_learn: Option<f64>,
    /// Learning went on this long after the first confirmed walk.
    pub continue_sim_hours: f64,
    /// Simulated hours of walking in all.
    pub sim_hours: f64,
    /// Pre-training and learning, on the wall clock (the frozen walks after are not in it).
    pub wall_seconds: f64,
    /// Pre-training's part of `wall_seconds`.
    pub pretrain_wall_seconds: f64,
    /// Learning episodes (walks), confirmations not counted.
    pub episodes: u64,
    /// The longest learning walk.
    pub longest_walk_s: f64,
    /// The average walk over the first `learning.average_episodes` episodes (Figure 13's first point).
    pub first_episodes_average_walk_s: f64,
    /// The final controller's frozen walks from confirmation starts (see the module docs).
    pub confirmation_walks_s: Vec<f64>,
    /// Electrical energy of those walks over (robot mass x g x distance), all walks together;
    /// `None` if they went less than 1 cm.
    pub cost_of_transport: Option<f64>,
    /// Step obstacles hit per step taken (ground-truth touch-downs) in those walks.
    pub obstacle_hits_per_step: Option<f64>,
    /// The largest winding current of any joint in those walks.
    pub peak_current_a: f64,
    /// The robustness grid's pass fraction, `None` when the grid was not walked.
    pub robustness_pass_fraction: Option<f64>,
    /// The robustness grid on the wall clock.
    pub robustness_wall_seconds: f64,
}

/// Pre-train (what `pretrain.scope` says), learn for at most `max_sim_hours`, and walk the
/// result frozen: `robustness_episodes` walks a case on the robustness grid (0: no grid).
/// `name` labels the run (its variant). `stop` stops it at the next control period.
pub fn learn_once(
    name: &str,
    scenario: &Scenario,
    seed: u64,
    max_sim_hours: f64,
    robustness_episodes: u64,
    stop: Arc<AtomicBool>,
) -> Result<RunResult, RunError> {
    let started = Instant::now();
    let (pretrained, _) = pretrain_in_sim(scenario, seed, stop.clone(), &mut |_, _| {})?;
    let pretrain_wall = started.elapsed().as_secs_f64();
    let mut run = RunBuilder::new(scenario, seed, &pretrained)
        .stop_flag(stop.clone())
        .build_in_sim()?;
    run.learn(max_sim_hours * 3600.0, &mut |_, _| Ok(Flow::Continue))?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let learned = run.learned();
    let progress = run.progress().clone();
    let state = run.controller().save();
    let walks = confirmation_walks(scenario, &state, seed, &progress, learned, stop.clone())?;
    let grid_started = Instant::now();
    let robustness_pass_fraction = if robustness_episodes > 0 {
        let learned = Learned {
            scenario,
            controller: &state,
            seed,
        };
        Some(pass_fraction(&run_grid(
            learned,
            robustness_episodes,
            &stop,
        )?))
    } else {
        None
    };
    Ok(RunResult {
        variant: name.to_string(),
        seed,
        learned,
        learned_first: progress.learned,
        sim_hours_to_learn: progress.walking_s_to_learn.map(|s| s / 3600.0),
        continue_sim_hours: scenario.learning.continue_sim_hours,
        sim_hours: progress.walking_s / 3600.0,
        wall_seconds,
        pretrain_wall_seconds: pretrain_wall,
        episodes: progress.episodes,
        longest_walk_s: progress.longest_walk_s,
        first_episodes_average_walk_s: first_average(&progress, scenario.learning.average_episodes),
        confirmation_walks_s: walks.walks_s,
        cost_of_transport: walks.cost_of_transport,
        obstacle_hits_per_step: walks.obstacle_hits_per_step,
        peak_current_a: walks.peak_current_a,
        robustness_pass_fraction,
        robustness_wall_seconds: grid_started.elapsed().as_secs_f64(),
    })
}
