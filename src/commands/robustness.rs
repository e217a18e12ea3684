//! `biped robustness --checkpoint C`: the checkpoint's controller, frozen, walked on the grid
//! of `biped_control::robustness` (17 changed robots and worlds, `--episodes` walks each). The
//! cases are a sweep (`crate::sweep`): `--jobs` threads, or `--shard K/N` slices joined by
//! `biped merge`. Writes `robustness.csv` (one row a case), `robustness.json` (the pass
//! fraction and every case's walks) and `summary.json`.

use super::shared::{load_checkpoint, run_case};
use crate::cli::RobustnessArgs;
use crate::output::OutDir;
use crate::summary::{self, RobustnessSummary};
use crate::sweep::{self, Plan};
use anyhow::Result;
use biped_control::checkpoint::Checkpoint;
use biped_control::robustness::{self, CaseResult, CASES};
use biped_control::Scenario;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::process::ExitCode;

/// The sweep: one job a case. The checkpoint itself is not part of the plan written into
/// partial tables (only its file and scenario are); `merge` needs only the results.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustnessPlan {
    checkpoint_file: String,
    scenario: Scenario,
    seed: u64,
    episodes: u64,
    #[serde(skip)]
    checkpoint: Option<Checkpoint>,
}

impl RobustnessPlan {
    pub fn new(checkpoint_file: String, checkpoint: Checkpoint, episodes: u64) -> Self {
        RobustnessPlan {
            checkpoint_file,
            scenario: checkpoint.scenario.clone(),
            seed: checkpoint.seed,
            episodes,
            checkpoint: Some(checkpoint),
        }
    }
}

impl Plan for RobustnessPlan {
    const COMMAND: &'static str = "robustness";
    type Run = CaseResult;

    fn scenario(&self) -> (&Scenario, u64) {
        (&self.scenario, self.seed)
    }

    fn keys(&self) -> Vec<String> {
        CASES.iter().map(|c| c.name.to_string()).collect()
    }

    fn run(&self, job: usize) -> Result<CaseResult> {
        let checkpoint = self
            .checkpoint
            .as_ref()
            .expect("the plan of a running sweep holds its checkpoint");
        run_case(checkpoint.into(), job, self.episodes)
    }

    fn write_table(&self, out: &OutDir, runs: &[CaseResult]) -> Result<()> {
        let n = self.episodes as usize;
        // A text column (the case) in front of the numbers, so written by hand; numbers in
        // Rust's shortest round-trip form, as `biped_report::Table` writes them.
        let mut csv = String::from("case,passed_walks");
        for i in 0..n {
            csv.push_str(&format!(",walk{}_s", i + 1));
        }
        csv.push('\n');
        for r in runs {
            csv.push_str(&format!(
                "{},{}",
                r.case,
                r.passed.iter().filter(|&&p| p).count()
            ));
            for w in &r.walks_s {
                csv.push_str(&format!(",{w}"));
            }
            csv.push('\n');
        }
        out.write("robustness.csv", csv.as_bytes())?;
        self.write_json(out, runs, false)
    }

    fn finish(&self, out: &OutDir, runs: &[CaseResult]) -> Result<ExitCode> {
        let summary = self.summary(runs, false);
        summary::write(out, &summary)?;
        let (fraction, passed) = (summary.pass_fraction, summary.cases_passed);
        eprintln!(
            "pass fraction {fraction:.3}: {passed} of {} cases walked every walk; {}",
            runs.len(),
            out.outputs_in()
        );
        Ok(if passed == runs.len() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(crate::exit::MISSED)
        })
    }

    /// An interrupted grid says so, and scores only the cases that finished.
    fn interrupted(&self, out: &OutDir, runs: &[CaseResult]) -> Result<()> {
        self.write_json(out, runs, true)?;
        summary::write(out, &self.summary(runs, true))
    }
}

impl RobustnessPlan {
    /// `robustness.json`: the pass fraction of the cases in `runs` (those finished), and every
    /// one of them with its walks; `interrupted` when a signal stopped the grid.
    fn write_json(&self, out: &OutDir, runs: &[CaseResult], interrupted: bool) -> Result<()> {
        out.json(
            "robustness.json",
            &json!({
                "checkpoint": self.checkpoint_file,
                "episodes_per_case": self.episodes,
                "pass_fraction": robustness::pass_fraction(runs),
                "cases_passed": runs.iter().filter(|r| r.all_passed()).count(),
                "cases_finished": runs.len(),
                "cases_in_grid": CASES.len(),
                "interrupted": interrupted,
                "cases": runs,
            }),
        )
    }

    /// `summary.json` of the cases in `runs` (those finished).
    fn summary(&self, runs: &[CaseResult], interrupted: bool) -> RobustnessSummary {
        RobustnessSummary {
            command: "robustness",
            checkpoint: self.checkpoint_file.clone(),
            seed: self.seed,
            episodes_per_case: self.episodes,
            cases: runs.len(),
            cases_in_grid: CASES.len(),
            cases_passed: runs.iter().filter(|r| r.all_passed()).count(),
            pass_fraction: robustness::pass_fraction(runs),
            interrupted,
        }
    }
}

pub fn run(args: RobustnessArgs, quiet: bool) -> Result<ExitCode> {
    let checkpoint = load_checkpoint(&args.checkpoint)?;
    let plan = RobustnessPlan::new(
        args.checkpoint.display().to_string(),
        checkpoint,
        args.episodes,
    );
    sweep::run(
        &plan,
        args.out.as_deref(),
        args.force,
        &args.sweep.options(quiet),
        &[&args.checkpoint],
    )
}
