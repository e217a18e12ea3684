//! One learning run, start to end, as `bench` and `ablate` run and tabulate it: pre-training,
//! learning (with continued learning if the scenario asks for it), then what the final
//! controller does frozen: its confirmation walks re-walked on the simulator with every
//! joule and step counted (cost of transport, obstacle hits per step), and, unless told not
//! to, the robustness grid (`biped_control::robustness`).
//!
//! Not a command: `bench` and `ablate` share it, and it imports no command module.
//!
//! The frozen walks start from the confirmation stream (`learning::confirmation_seed`): from
//! the very starts of the confirmation that made the controller learned, when it was learned
//! (the same walks again: the run is deterministic), otherwise from the next starts that
//! stream would have given (`biped_eval::frozen::confirmation_walks` walks and measures them).
//! A controller that never learned is walked all the same, so two variants can be compared
//! seed by seed.

use super::shared::{run_grid, run_learned, sim_worlds};
use crate::output::OutDir;
use anyhow::Result;
use biped_control::learning::{self, Flow, Progress};
use biped_control::pretrain::pretrain;
use biped_control::robustness::{pass_fraction, Learned};
use biped_control::{Controller, Scenario};
use biped_eval::first_average;
use biped_eval::frozen::confirmation_walks;
use biped_report::Table;
use biped_robot::Stoppable;
use biped_sim::Simulator;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One learning run's outcome (no NaN: it must come back from a shard's JSON exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunResult {
    pub variant: String,
    pub seed: u64,
    /// The controller the run ended with is confirmed: its confirmation walks all walked the
    /// target (after the continued learning too, when there was any).
    pub learned: bool,
    /// The first confirmation passed (before any continued learning).
    pub learned_first: bool,
    pub sim_hours_to_learn: Option<f64>,
    /// Learning went on this long after the first confirmed walk.
    pub continue_sim_hours: f64,
    pub sim_hours: f64,
    /// Pre-training and learning, on the wall clock (the frozen walks after are not in it).
    pub wall_seconds: f64,
    pub pretrain_wall_seconds: f64,
    pub episodes: u64,
    pub longest_walk_s: f64,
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
    pub robustness_wall_seconds: f64,
}

/// Pre-train (what `pretrain.scope` says), learn, and walk the result frozen:
/// `robustness_episodes` walks a case on the robustness grid (0: no grid).
pub fn learn_once(
    name: &str,
    scenario: &Scenario,
    seed: u64,
    max_sim_hours: f64,
    robustness_episodes: u64,
) -> Result<RunResult> {
    let started = Instant::now();
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    // A signal stops the run at the next control period (the caller keeps the finished runs).
    let mut sim = Stoppable::new(sim, crate::signal::flag());
    let mut controller = Controller::new(scenario, seed)?;
    let (state, _) = pretrain(scenario, &mut sim, seed, &mut |_, _| {})?;
    controller.load(&state)?;
    let pretrain_wall = started.elapsed().as_secs_f64();
    let mut progress = Progress::default();
    learning::learn(
        &mut sim,
        &mut controller,
        scenario,
        seed,
        &mut progress,
        max_sim_hours * 3600.0,
        &mut sim_worlds(scenario, seed),
        &mut |_, _| Ok(Flow::Continue),
    )?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let learned = run_learned(scenario, &progress);
    let state = controller.save();
    // A signal stops the walks at the next control period.
    let walks = confirmation_walks(
        scenario,
        &state,
        seed,
        &progress,
        learned,
        crate::signal::flag(),
    )?;
    let grid_started = Instant::now();
    let robustness_pass_fraction = if robustness_episodes > 0 {
        let learned = Learned {
            scenario,
            controller: &state,
            seed,
        };
        Some(pass_fraction(&run_grid(learned, robustness_episodes)?))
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

/// The table of runs, as CSV columns (booleans as 0/1, missing values as NaN) and markdown.
pub fn write_runs(out: &OutDir, name: &str, runs: &[RunResult]) -> Result<()> {
    let mut table = Table::new(
        [
            "run",
            "seed",
            "learned",
            "learned_first",
            "sim_hours_to_learn",
            "continue_sim_hours",
            "sim_hours",
            "wall_seconds",
            "pretrain_wall_seconds",
            "episodes",
            "longest_walk_s",
            "first_episodes_average_walk_s",
            "shortest_confirmation_walk_s",
            "cost_of_transport",
            "obstacle_hits_per_step",
            "peak_current_a",
            "robustness_pass_fraction",
        ],
        Vec::new(),
    )?;
    let mut md = String::from(
        "| variant | seed | learned | sim hours to learn | wall s | episodes | longest walk s | \
         confirmation walks s | cost of transport | obstacle hits per step | robustness |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let or_nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let or_dash =
        |x: Option<f64>, digits: usize| x.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    for (i, r) in runs.iter().enumerate() {
        let shortest = r.confirmation_walks_s.iter().copied().reduce(f64::min);
        table.push_row(vec![
            i as f64,
            r.seed as f64,
            r.learned as u8 as f64,
            r.learned_first as u8 as f64,
            or_nan(r.sim_hours_to_learn),
            r.continue_sim_hours,
            r.sim_hours,
            r.wall_seconds,
            r.pretrain_wall_seconds,
            r.episodes as f64,
            r.longest_walk_s,
            r.first_episodes_average_walk_s,
            or_nan(shortest),
            or_nan(r.cost_of_transport),
            or_nan(r.obstacle_hits_per_step),
            r.peak_current_a,
            or_nan(r.robustness_pass_fraction),
        ])?;
        let walks: Vec<String> = r
            .confirmation_walks_s
            .iter()
            .map(|w| format!("{w:.1}"))
            .collect();
        md.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} | {} | {:.1} | {} | {} | {} | {} |\n",
            r.variant,
            r.seed,
            match (r.learned, r.learned_first) {
                (true, _) => "yes",
                (false, true) => "first only",
                (false, false) => "no",
            },
            or_dash(r.sim_hours_to_learn, 3),
            r.wall_seconds,
            r.episodes,
            r.longest_walk_s,
            walks.join(", "),
            or_dash(r.cost_of_transport, 2),
            or_dash(r.obstacle_hits_per_step, 3),
            or_dash(r.robustness_pass_fraction, 3),
        ));
    }
    out.csv(&format!("{name}.csv"), &table)?;
    out.write(&format!("{name}.md"), md.as_bytes())?;
    out.json(&format!("{name}.json"), runs)?;
    Ok(())
}
