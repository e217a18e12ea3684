//! `biped pretrain`: the three pre-training phases of section 4.1, a checkpoint, a summary,
//! and Figures 11 and 19-21 (ideal gait; ideal versus pre-trained CPG).
//!
//! A signal stops the simulated phases at the next control period. A half pre-trained
//! controller is no checkpoint to start learning from, so an interrupted run writes its
//! summary (`interrupted: true`) and no checkpoint.

use super::shared::{interrupted_pretraining, pretrain_in_sim, scenario_and_seed};
use crate::cli::PretrainArgs;
use crate::output::OutDir;
use crate::summary::{self, CpgPhase, PretrainPhases, PretrainSummary};
use anyhow::Result;
use biped_control::checkpoint::Checkpoint;
use biped_control::pretrain::PretrainReport;
use biped_control::scenario::PretrainScope;
use biped_control::Scenario;
use std::process::ExitCode;
use std::time::Instant;

pub fn run(args: PretrainArgs, quiet: bool) -> Result<ExitCode> {
    let (scenario, seed) = scenario_and_seed(&args.common)?;
    let out = super::shared::prepare_run_dir(&args.common, "pretrain", &scenario, seed, &[])?;
    let started = Instant::now();
    let (checkpoint, report) = match pretrain_in_sim(&scenario, seed, quiet) {
        Ok(done) => done,
        Err(e) => return Err(interrupted_pretraining(&out, "pretrain", seed, started, e)),
    };
    let wall = started.elapsed().as_secs_f64();
    out.json("checkpoint.json", &checkpoint)?;
    summary::write(&out, &pretrain_summary(&report, wall, seed))?;
    write_gait_figures(&out, &scenario, &checkpoint, "pretrained")?;
    match (&report.cpg, report.scope) {
        (Some(cpg), PretrainScope::All) => eprintln!(
            "pre-trained in {wall:.1} s: CPG RMS error {:.4} rad on held-out (S, T); {}",
            cpg.held_out_rms_error_rad,
            out.outputs_in()
        ),
        (Some(cpg), scope) => eprintln!(
            "pre-trained the CPG only (pretrain.scope = {scope}) in {wall:.1} s: CPG RMS error {:.4} rad on held-out (S, T); {}",
            cpg.held_out_rms_error_rad,
            out.outputs_in()
        ),
        (None, scope) => eprintln!(
            "nothing pre-trained (pretrain.scope = {scope}): the checkpoint holds the untrained architecture; {}",
            out.outputs_in()
        ),
    }
    Ok(ExitCode::SUCCESS)
}

/// `summary.json` of `biped pretrain`.
fn pretrain_summary(report: &PretrainReport, wall_seconds: f64, seed: u64) -> PretrainSummary {
    PretrainSummary {
        command: "pretrain",
        seed,
        wall_seconds,
        cpg_rms_error_rad: report.cpg.as_ref().map(|c| c.held_out_rms_error_rad),
        phases: PretrainPhases {
            cpg: report.cpg.as_ref().map(|c| CpgPhase {
                samples: c.samples,
                final_error: c.train_rms_error_rad,
                error_name: "train_rms_error_rad",
                held_out_rms_error_rad: c.held_out_rms_error_rad,
                held_out_points: c.held_out_points,
            }),
            posture: report.posture.clone(),
            critics: report.critics.clone(),
        },
        interrupted: false,
    }
}

/// Figure 11 and Figures 19-21 for a checkpoint's CPG; `label` names the CPG's curves.
fn write_gait_figures(
    out: &OutDir,
    scenario: &Scenario,
    checkpoint: &Checkpoint,
    label: &str,
) -> Result<()> {
    let (table, spec) = biped_eval::pretraining::fig11(scenario)?;
    out.figure("fig11", &table, &spec)?;
    for (name, table, spec) in biped_eval::pretraining::cpg_figures(scenario, checkpoint, label)? {
        out.figure(&name, &table, &spec)?;
    }
    Ok(())
}
