//! `biped ablate`: the architecture's claim (sections 1 and 5), tested: do the guardians and the
//! pre-training make learning faster? Each variant of the scenario is learned from the same
//! seeds, and a table gives, per run, whether it learned, the simulated hours and wall time
//! it took, its episodes and its longest walk.
//!
//! The variants, and what each changes, are `biped_run::Variant`'s (`paper`, the scenario
//! as given, first; then one switch each: a guardian off, SRV for SSR, no search, no
//! pre-training, ...).
//!
//! Every run's final controller is walked frozen afterwards (`biped_run::outcome`): cost of
//! transport, obstacle hits per step and, with `--robustness-episodes`, the robustness
//! grid. Each variant is compared with the first one, paired by seed (`crate::stats`), in
//! `comparison.md` and `comparison.json`: learned runs, cost of transport and robustness
//! pass fraction, with 95 % bootstrap intervals.
//!
//! The variants times the seeds are a sweep (`crate::sweep`), variant by variant in table
//! order: run on `--jobs` threads, or as `--shard K/N` slices joined by `biped merge`.

use super::outcome::{learn_once, write_runs, RunResult};
use crate::cli::AblateArgs;
use crate::output::OutDir;
use crate::stats::{self, PairedComparison};
use crate::sweep::{self, Plan};
use anyhow::{bail, Result};
use biped_control::Scenario;
use biped_run::Variant;
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

/// The sweep: every variant of the scenario, each with every seed.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AblatePlan {
    base: Scenario,
    /// The command's `--seed`: it only names the default directory and `scenario.json`.
    seed: u64,
    variants: Vec<String>,
    seeds: Vec<u64>,
    max_sim_hours: f64,
    robustness_episodes: u64,
}

impl AblatePlan {
    /// The plan, or an error for an unknown or repeated variant.
    pub fn new(
        base: Scenario,
        seed: u64,
        variants: Vec<String>,
        seeds: Vec<u64>,
        max_sim_hours: f64,
        robustness_episodes: u64,
    ) -> Result<AblatePlan> {
        for (i, name) in variants.iter().enumerate() {
            name.parse::<Variant>()?.apply(&base)?;
            if variants[..i].contains(name) {
                bail!("--variants: `{name}` is given twice");
            }
        }
        Ok(AblatePlan {
            base,
            seed,
            variants,
            seeds,
            max_sim_hours,
            robustness_episodes,
        })
    }
}

impl Plan for AblatePlan {
    const COMMAND: &'static str = "ablate";
    type Run = RunResult;

    fn scenario(&self) -> (&Scenario, u64) {
        (&self.base, self.seed)
    }

    fn keys(&self) -> Vec<String> {
        self.variants
            .iter()
            .flat_map(|v| self.seeds.iter().map(move |s| format!("{v} seed {s}")))
            .collect()
    }

    fn run(&self, job: usize) -> Result<RunResult> {
        let name = &self.variants[job / self.seeds.len()];
        let seed = self.seeds[job % self.seeds.len()];
        let scenario = name.parse::<Variant>()?.apply(&self.base)?;
        learn_once(
            name,
            &scenario,
            seed,
            self.max_sim_hours,
            self.robustness_episodes,
        )
    }

    fn write_table(&self, out: &OutDir, runs: &[RunResult]) -> Result<()> {
        write_runs(out, "ablation", runs)?;
        write_comparison(out, &self.variants, &self.seeds, runs)
    }

    fn finish(&self, out: &OutDir, _runs: &[RunResult]) -> Result<ExitCode> {
        eprintln!(
            "ablation table in {}, paired comparisons in {}",
            out.path("ablation.md").display(),
            out.path("comparison.md").display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

/// One variant against the first, paired by seed.
#[derive(Serialize)]
struct Comparison {
    variant: String,
    against: String,
    learned: usize,
    against_learned: usize,
    /// `against` (side a) relative to `variant` (side b): negative when `against` spends
    /// less energy per metre.
    cost_of_transport: Option<PairedComparison>,
    /// `against` relative to `variant`: positive when `against` passes more of the grid.
    robustness_pass_fraction: Option<PairedComparison>,
}

/// A comparison's cell: the two means, their difference and the relative difference, with
/// their intervals; `-` when there was nothing to pair.
fn interval_cell(c: &Option<PairedComparison>) -> String {
    match c {
        None => "-".to_string(),
        Some(c) => {
            let rel = match (c.relative, c.relative_interval) {
                (Some(r), Some([lo, hi])) => format!(
                    "{:+.1} % [{:+.1}, {:+.1}]",
                    100.0 * r,
                    100.0 * lo,
                    100.0 * hi
                ),
                _ => "- (zero baseline)".to_string(),
            };
            format!(
                "{:.3} vs {:.3}: {:+.3} [{:+.3}, {:+.3}]; {rel} (n = {})",
                c.mean_a,
                c.mean_b,
                c.difference,
                c.difference_interval[0],
                c.difference_interval[1],
                c.pairs
            )
        }
    }
}

/// `comparison.md`: one row per variant against the first, `first`.
fn comparison_markdown(first: &str, comparisons: &[Comparison]) -> String {
    let mut md = format!(
        "Each variant against `{first}`, paired by seed; 95 % bootstrap intervals in brackets \
         ({} resamples of the seeds).\n\n\
         Each cell: `{first}`'s mean vs the variant's, their difference and the relative \
         difference ({first} - variant) / variant. A lower cost of transport (a negative \
         difference) and a higher pass fraction are better.\n\n\
         | variant | learned (vs {first}) | cost of transport | robustness pass fraction |\n\
         |---|---|---|---|\n",
        stats::RESAMPLES
    );
    for c in comparisons {
        md.push_str(&format!(
            "| {} | {} ({}) | {} | {} |\n",
            c.variant,
            c.learned,
            c.against_learned,
            interval_cell(&c.cost_of_transport),
            interval_cell(&c.robustness_pass_fraction)
        ));
    }
    md
}

/// `comparison.json` and `comparison.md`: every variant after the first against the first.
fn write_comparison(
    out: &OutDir,
    variants: &[String],
    seeds: &[u64],
    runs: &[RunResult],
) -> Result<()> {
    let of = |v: &str| -> Vec<&RunResult> {
        seeds
            .iter()
            .filter_map(|s| runs.iter().find(|r| r.variant == v && r.seed == *s))
            .collect()
    };
    let Some(first) = variants.first() else {
        return Ok(());
    };
    let base = of(first);
    let mut comparisons = Vec::new();
    for v in &variants[1..] {
        let other = of(v);
        // Pair by seed: only seeds both have run (a shard's partial table has fewer).
        let pairs: Vec<(&RunResult, &RunResult)> = base
            .iter()
            .filter_map(|b| other.iter().find(|o| o.seed == b.seed).map(|o| (*b, *o)))
            .collect();
        let column = |f: fn(&RunResult) -> Option<f64>, side: usize| -> Vec<Option<f64>> {
            pairs
                .iter()
                .map(|(b, o)| if side == 0 { f(b) } else { f(o) })
                .collect()
        };
        let cot = |r: &RunResult| r.cost_of_transport;
        let robust = |r: &RunResult| r.robustness_pass_fraction;
        comparisons.push(Comparison {
            variant: v.clone(),
            against: first.clone(),
            learned: pairs.iter().filter(|(_, o)| o.learned).count(),
            against_learned: pairs.iter().filter(|(b, _)| b.learned).count(),
            cost_of_transport: stats::paired(&column(cot, 0), &column(cot, 1)),
            robustness_pass_fraction: stats::paired(&column(robust, 0), &column(robust, 1)),
        });
    }
    let md = comparison_markdown(first, &comparisons);
    out.write("comparison.md", md.as_bytes())?;
    out.json("comparison.json", &comparisons)?;
    Ok(())
}

pub fn run(args: AblateArgs, quiet: bool) -> Result<ExitCode> {
    let (base, seed) = super::shared::scenario_and_seed(&args.common)?;
    let names: Vec<String> = if args.variants.is_empty() {
        Variant::ALL.iter().map(|v| v.name().to_string()).collect()
    } else {
        args.variants.clone()
    };
    let mut base = base;
    if let Some(h) = args.outcome.continue_sim_hours {
        base.learning.continue_sim_hours = h;
    }
    args.outcome.start.apply(&mut base);
    let max_h = args.max_sim_hours.unwrap_or(base.learning.max_sim_hours);
    let plan = AblatePlan::new(
        base,
        seed,
        names,
        args.seeds.0,
        max_h,
        args.outcome.robustness_episodes,
    )?;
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

    #[test]
    fn a_run_comes_back_from_json_bit_for_bit() {
        // Numbers whose shortest decimal forms are long or extreme, as a shard's partial table
        // holds them until `merge` writes the table from them.
        let run = RunResult {
            variant: "srv".into(),
            seed: u64::MAX,
            learned: false,
            sim_hours_to_learn: None,
            sim_hours: 0.1 + 0.2,
            wall_seconds: 1.0 / 3.0,
            pretrain_wall_seconds: 5e-324,
            episodes: 17,
            longest_walk_s: f64::MAX,
            first_episodes_average_walk_s: 2.225_073_858_507_201e-308,
            learned_first: true,
            continue_sim_hours: 0.5,
            confirmation_walks_s: vec![80.0, 1.0 / 7.0],
            cost_of_transport: Some(0.1 + 0.7),
            obstacle_hits_per_step: None,
            peak_current_a: 15.0,
            robustness_pass_fraction: Some(16.0 / 51.0),
            robustness_wall_seconds: 0.0,
        };
        let mut with_hours = run.clone();
        with_hours.sim_hours_to_learn = Some(std::f64::consts::PI / 7.0);
        for r in [run, with_hours] {
            let text = serde_json::to_string_pretty(&serde_json::to_value(&r).unwrap()).unwrap();
            let read: serde_json::Value = serde_json::from_str(&text).unwrap();
            let back: RunResult = serde_json::from_value(read).unwrap();
            assert_eq!(back, r);
            assert_eq!(back.sim_hours.to_bits(), r.sim_hours.to_bits());
        }
    }

    #[test]
    fn a_plan_refuses_unknown_and_repeated_variants() {
        let plan = |v: &[&str]| {
            let names = v.iter().map(|s| s.to_string()).collect();
            AblatePlan::new(Scenario::paper(), 1, names, vec![1, 2], 0.1, 0)
        };
        let keys = plan(&["paper", "srv"]).unwrap().keys();
        assert_eq!(
            keys,
            ["paper seed 1", "paper seed 2", "srv seed 1", "srv seed 2"]
        );
        assert!(plan(&["paper", "srv", "paper"]).is_err());
        assert!(plan(&["nope"]).is_err());
    }
}
