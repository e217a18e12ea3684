//! `biped learn --sim` and `biped learn --hw PORT`: the learning run of
//! sections 4.2-4.3, with its learning curve (Figure 13 in simulation, Figure 14 on
//! hardware), the posture intervention frequency (Figure 24), checkpoints and a summary.
//!
//! Checkpoints are written at episode boundaries (every `learning.checkpoint_every_sim_s` of
//! walking, and at the end), so a run resumed with `--from` continues exactly where it
//! stopped: the robot is reset at every episode and the controller's whole state, random
//! stream included, is in the checkpoint. SIGINT or SIGTERM stops the run at the next control
//! period (pre-training included) and writes the checkpoint then: the controller as it is,
//! with what it learned in the unfinished episode, and the progress of the finished episodes
//! (the unfinished one is not counted), so nothing learned is lost; exit 130.

use super::shared::{
    interrupted_pretraining, load_checkpoint, pretrain_in_sim, scenario_and_seed, scenario_for,
    write_learning_figures,
};
use crate::cli::LearnArgs;
use crate::output::OutDir;
use crate::summary::{self, LearnSummary};
use anyhow::{bail, Result};
use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::learning::{Flow, Progress};
use biped_control::pretrain::PretrainReport;
use biped_control::{Controller, Scenario};
use biped_eval::first_average;
use biped_run::{run_learned, RunBuilder};
use std::process::ExitCode;
use std::time::Instant;

/// `biped learn --sim` (`main` sends `learn --hw PORT` to `learn_hw::run`).
pub fn run(args: LearnArgs, quiet: bool) -> Result<ExitCode> {
    refuse_hardware_flags(&args)?;
    let started = Instant::now();
    let from = match &args.from {
        Some(p) => Some((load_checkpoint(p)?, p)),
        None => None,
    };
    let (mut scenario, seed) = match &from {
        Some((c, path)) => (
            scenario_for(c, path, args.common.scenario.as_deref())?,
            args.common.seed.unwrap_or(c.seed),
        ),
        None => scenario_and_seed(&args.common)?,
    };
    if let Some(h) = args.continue_sim_hours {
        scenario.learning.continue_sim_hours = h;
    }
    args.start.apply(&mut scenario);
    let inputs: Vec<&std::path::Path> = args.from.as_deref().into_iter().collect();
    let out = super::shared::prepare_run_dir(&args.common, "learn", &scenario, seed, &inputs)?;

    let (checkpoint, pretrain_wall) = match from {
        Some((c, _)) => (c, 0.0),
        None => {
            let t = Instant::now();
            let (c, _) = pretrain_in_sim(&scenario, seed, quiet)
                .map_err(|e| interrupted_pretraining(&out, "learn", seed, started, e))?;
            (c, t.elapsed().as_secs_f64())
        }
    };
    let max_s = args
        .max_sim_hours
        .unwrap_or(scenario.learning.max_sim_hours)
        * 3600.0;
    let (progress, interrupted) = learn_and_save(&out, &scenario, seed, &checkpoint, max_s, quiet)?;
    let wall = started.elapsed().as_secs_f64();
    let n_avg = scenario.learning.average_episodes;
    write_learning_figures(&out, &progress, n_avg, false)?;
    let learned = run_learned(&scenario, &progress);
    let walls_s = (wall, pretrain_wall);
    let summary = learn_summary(&args, &scenario, seed, &progress, walls_s, interrupted);
    summary::write(&out, &summary)?;
    if interrupted {
        return Err(crate::exit::Interrupted {
            outputs: format!(
                "checkpoint saved after {} episodes ({:.3} simulated hours); resume with --from {}",
                progress.episodes,
                progress.walking_s / 3600.0,
                out.path("checkpoint.json").display()
            ),
        }
        .into());
    }
    report(&scenario, &progress, learned, wall, &out);
    Ok(if learned {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The flags that only `learn --hw` uses are refused with `--sim`, not ignored; so is
/// `--pretrain` with `--from`, which starts from a checkpoint instead of pre-training.
fn refuse_hardware_flags(args: &LearnArgs) -> Result<()> {
    if let (Some(scope), Some(from)) = (args.start.pretrain, &args.from) {
        bail!(
            "--pretrain {scope} does nothing with --from {}: a run from a checkpoint is not pre-trained (its scenario records the pre-training it had, `pretrain.scope`)",
            from.display()
        );
    }
    for (given, flag) in [
        (args.max_hours.is_some(), "--max-hours"),
        (args.auto_reset, "--auto-reset"),
        (args.baud.is_some(), "--baud"),
        (args.no_pacing, "--no-pacing"),
    ] {
        if given {
            // Only --max-hours has a simulated counterpart worth naming.
            let hint = if flag == "--max-hours" {
                " (the simulated limit is --max-sim-hours)"
            } else {
                ""
            };
            bail!(
                "{flag} is for learning on a robot (--hw PORT) and does nothing with --sim{hint}"
            );
        }
    }
    Ok(())
}

/// Learn from `checkpoint` for at most `max_s` of simulated walking, writing a checkpoint
/// every `learning.checkpoint_every_sim_s` and at the end (after a signal too): the progress,
/// and whether a signal stopped the run.
fn learn_and_save(
    out: &OutDir,
    scenario: &Scenario,
    seed: u64,
    checkpoint: &Checkpoint,
    max_s: f64,
    quiet: bool,
) -> Result<(Progress, bool)> {
    let mut run = RunBuilder::new(scenario, seed, checkpoint)
        .stop_flag(crate::signal::flag())
        .build_in_sim()?;
    let pb = crate::progress::bar(
        (max_s / 60.0).ceil() as u64,
        "learn [{bar:30}] {msg} {elapsed}",
        quiet,
    );
    let every = scenario.learning.checkpoint_every_sim_s;
    let mut next_checkpoint = run.progress().walking_s + every;
    let pretrain_report = &checkpoint.pretrain;
    let save = |progress: &Progress, controller: &Controller| -> Result<()> {
        save_checkpoint(out, scenario, seed, progress, controller, pretrain_report)
    };
    let n_avg = scenario.learning.average_episodes;
    let mut save_error = None;
    let result = run.learn(max_s, &mut |p, c| {
        pb.set_position((p.walking_s / 60.0) as u64);
        pb.set_message(format!(
            "{:.3} sim h, {} episodes, average walk {:.1} s, longest {:.1} s",
            p.walking_s / 3600.0,
            p.episodes,
            p.average_walk_s(n_avg),
            p.longest_walk_s
        ));
        if p.walking_s >= next_checkpoint {
            next_checkpoint = p.walking_s + every;
            if let Err(e) = save(p, c) {
                save_error = Some(e);
                return Ok(Flow::Stop);
            }
        }
        Ok(crate::signal::learning_flow())
    });
    pb.finish_and_clear();
    if let Some(e) = save_error {
        return Err(e);
    }
    // An interruption (by the flag after an episode, or by the robot in one) saves below.
    let interrupted = crate::signal::stop_requested();
    if let Err(e) = result {
        if !interrupted {
            return Err(e.into());
        }
    }
    save(run.progress(), run.controller())?;
    Ok((run.progress().clone(), interrupted))
}

/// `checkpoint.json`: the controller as it is and the progress of the finished episodes.
fn save_checkpoint(
    out: &OutDir,
    scenario: &Scenario,
    seed: u64,
    progress: &Progress,
    controller: &Controller,
    pretrain_report: &Option<PretrainReport>,
) -> Result<()> {
    let c = Checkpoint::new(
        Stage::LearnedSim,
        scenario,
        seed,
        controller.save(),
        progress.clone(),
        pretrain_report.clone(),
    );
    out.json("checkpoint.json", &c)
}

/// `summary.json`; `walls_s` is the whole run's wall time and pre-training's part of it.
fn learn_summary(
    args: &LearnArgs,
    scenario: &Scenario,
    seed: u64,
    progress: &Progress,
    walls_s: (f64, f64),
    interrupted: bool,
) -> LearnSummary {
    let (wall, pretrain_wall) = walls_s;
    let n_avg = scenario.learning.average_episodes;
    LearnSummary {
        command: "learn",
        robot: "sim",
        seed,
        learned: run_learned(scenario, progress),
        learned_first: progress.learned,
        sim_hours_to_learn: progress.walking_s_to_learn.map(|s| s / 3600.0),
        confirmation_walks_s: progress.confirmation_walks_s.clone(),
        continue_sim_hours: scenario.learning.continue_sim_hours,
        continued: progress.continued,
        final_confirmation_walks_s: progress.final_confirmation_walks_s.clone(),
        sim_hours: progress.walking_s / 3600.0,
        wall_seconds: wall,
        pretrain_wall_seconds: pretrain_wall,
        learn_wall_seconds: wall - pretrain_wall,
        episodes: progress.episodes,
        longest_walk_s: progress.longest_walk_s,
        average_walk_s: progress.average_walk_s(n_avg),
        first_episodes_average_walk_s: first_average(progress, n_avg),
        interrupted,
        resumed_from: args.from.as_ref().map(|p| p.display().to_string()),
    }
}

/// The one-line result on stderr.
fn report(scenario: &Scenario, progress: &Progress, learned: bool, wall: f64, out: &OutDir) {
    if learned {
        eprintln!(
            "learned: {} frozen walks of {:.0} s after {:.3} simulated hours ({} episodes), {wall:.1} s wall; {}",
            scenario.learning.confirmation_walks,
            scenario.learning.target_walk_s,
            progress.walking_s_to_learn.unwrap_or(0.0) / 3600.0,
            progress.episodes,
            out.outputs_in()
        );
    } else if progress.learned {
        eprintln!(
            "learned after {:.3} simulated hours, but after {:.2} more hours of learning the frozen controller no longer walked the target (walks {:?}); {}",
            progress.walking_s_to_learn.unwrap_or(0.0) / 3600.0,
            scenario.learning.continue_sim_hours,
            progress.final_confirmation_walks_s,
            out.outputs_in()
        );
    } else {
        eprintln!(
            "not learned after {:.3} simulated hours; longest walk {:.1} s; {}",
            progress.walking_s / 3600.0,
            progress.longest_walk_s,
            out.outputs_in()
        );
    }
}
