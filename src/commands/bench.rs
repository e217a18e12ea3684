//! `biped bench`: the headline measurement, how long learning takes and what it gives: for
//! each seed, pre-training and learning on the scenario in one process, timed on the wall
//! clock, with the simulated hours it took, then the final controller walked frozen
//! (`biped_run::outcome`: its confirmation walks, cost of transport, obstacle hits per step, the
//! robustness grid). Timing belongs here, never in tests. The seeds are a sweep
//! (`crate::sweep`): run on `--jobs` threads, or as `--shard K/N` slices joined by `biped
//! merge`.

use super::outcome::{learn_once, write_runs, RunResult};
use crate::cli::BenchArgs;
use crate::output::OutDir;
use crate::stats::median;
use crate::summary::{self, BenchSummary};
use crate::sweep::{self, Plan};
use anyhow::Result;
use biped_control::Scenario;
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

/// The sweep: one learning run per seed, on the scenario as given.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchPlan {
    scenario: Scenario,
    /// The command's `--seed`: it only names the default directory and `scenario.json`.
    seed: u64,
    seeds: Vec<u64>,
    robustness_episodes: u64,
}

impl Plan for BenchPlan {
    const COMMAND: &'static str = "bench";
    type Run = RunResult;

    fn scenario(&self) -> (&Scenario, u64) {
        (&self.scenario, self.seed)
    }

    fn keys(&self) -> Vec<String> {
        self.seeds.iter().map(|s| format!("seed {s}")).collect()
    }

    fn run(&self, job: usize) -> Result<RunResult> {
        let s = &self.scenario;
        learn_once(
            &s.name,
            s,
            self.seeds[job],
            s.learning.max_sim_hours,
            self.robustness_episodes,
        )
    }

    fn write_table(&self, out: &OutDir, runs: &[RunResult]) -> Result<()> {
        write_runs(out, "bench", runs)
    }

    fn finish(&self, out: &OutDir, runs: &[RunResult]) -> Result<ExitCode> {
        let learned: Vec<_> = runs.iter().filter(|r| r.learned).collect();
        let mut walls: Vec<f64> = learned.iter().map(|r| r.wall_seconds).collect();
        let mut hours: Vec<f64> = learned
            .iter()
            .filter_map(|r| r.sim_hours_to_learn)
            .collect();
        walls.sort_by(f64::total_cmp);
        hours.sort_by(f64::total_cmp);
        let mean = |v: &[f64]| {
            if v.is_empty() {
                None
            } else {
                Some(v.iter().sum::<f64>() / v.len() as f64)
            }
        };
        let mut costs: Vec<f64> = learned.iter().filter_map(|r| r.cost_of_transport).collect();
        costs.sort_by(f64::total_cmp);
        let hits: Vec<f64> = learned
            .iter()
            .filter_map(|r| r.obstacle_hits_per_step)
            .collect();
        let robustness: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.robustness_pass_fraction)
            .collect();
        let within_hour = learned
            .iter()
            .filter(|r| r.sim_hours_to_learn.is_some_and(|h| h <= 1.0))
            .count();
        let summary = BenchSummary {
            command: "bench",
            seeds: self.seeds.clone(),
            learned_runs: learned.len(),
            learned_within_1_sim_hour: within_hour,
            runs: runs.len(),
            continue_sim_hours: self.scenario.learning.continue_sim_hours,
            median_wall_seconds_learned: median(&walls),
            max_wall_seconds_learned: walls.last().copied(),
            median_sim_hours_to_learn: median(&hours),
            max_sim_hours_to_learn: hours.last().copied(),
            median_cost_of_transport_learned: (!costs.is_empty()).then(|| median(&costs)),
            max_obstacle_hits_per_step_learned: hits.iter().copied().reduce(f64::max),
            mean_robustness_pass_fraction: mean(&robustness),
            robustness_episodes_per_case: self.robustness_episodes,
            machine_cores: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
        };
        summary::write(out, &summary)?;
        eprintln!(
            "{} of {} seeds learned; median wall {:.1} s, median {:.3} simulated h; table in {}",
            learned.len(),
            runs.len(),
            median(&walls),
            median(&hours),
            out.path("bench.md").display()
        );
        Ok(if learned.len() == runs.len() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(crate::exit::MISSED)
        })
    }
}

pub fn run(args: BenchArgs, quiet: bool) -> Result<ExitCode> {
    let (mut scenario, seed) = super::shared::scenario_and_seed(&args.common)?;
    if let Some(h) = args.outcome.continue_sim_hours {
        scenario.learning.continue_sim_hours = h;
    }
    args.outcome.start.apply(&mut scenario);
    let plan = BenchPlan {
        scenario,
        seed,
        seeds: args.seeds.0,
        robustness_episodes: args.outcome.robustness_episodes,
    };
    sweep::run(
        &plan,
        args.common.out.as_deref(),
        args.common.force,
        &args.sweep.options(quiet),
        &args
            .common
            .scenario
            .iter()
            .map(|p| p.as_path())
            .collect::<Vec<_>>(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn learned_run(seed: u64, sim_hours: f64, wall_seconds: f64) -> RunResult {
        RunResult {
            variant: "paper".into(),
            seed,
            learned: true,
            learned_first: true,
            sim_hours_to_learn: Some(sim_hours),
            continue_sim_hours: 0.0,
            sim_hours,
            wall_seconds,
            pretrain_wall_seconds: 1.0,
            episodes: 10,
            longest_walk_s: 80.0,
            first_episodes_average_walk_s: 5.0,
            confirmation_walks_s: vec![80.0; 3],
            cost_of_transport: Some(1.0 + seed as f64),
            obstacle_hits_per_step: Some(0.0),
            peak_current_a: 10.0,
            robustness_pass_fraction: None,
            robustness_wall_seconds: 0.0,
        }
    }

    #[test]
    fn the_medians_of_two_seeds_are_the_means_of_their_values() {
        let dir = std::env::temp_dir()
            .join("biped-bench-tests")
            .join(format!("median-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plan = BenchPlan {
            scenario: Scenario::paper(),
            seed: 1,
            seeds: vec![1, 2],
            robustness_episodes: 0,
        };
        let out = OutDir::prepare(Some(&dir), "bench", "paper", 1, false, &[]).unwrap();
        let runs = [learned_run(1, 0.093, 10.0), learned_run(2, 0.140, 12.0)];
        plan.finish(&out, &runs).unwrap();
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(s["median_sim_hours_to_learn"], (0.093 + 0.140) / 2.0);
        assert_eq!(s["median_wall_seconds_learned"], 11.0);
        assert_eq!(s["median_cost_of_transport_learned"], 2.5);
        assert_eq!(s["max_sim_hours_to_learn"], 0.140);
    }
}
