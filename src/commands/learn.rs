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

use crate::cli::LearnArgs;
use crate::output::OutDir;
use anyhow::{bail, Context, Result};
use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::learning::{self, Flow, Progress};
use biped_control::{Controller, Scenario};
use biped_report::{Panel, PlotSpec, Table};
use biped_robot::Stoppable;
use biped_sim::Simulator;
use serde_json::json;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Load a checkpoint file, with errors naming it.
pub fn load_checkpoint(path: &Path) -> Result<Checkpoint> {
    let label = path.display().to_string();
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read checkpoint {label}"))?;
    Ok(Checkpoint::from_json(&label, &text)?)
}

/// The scenario to run a checkpoint with: its own, or `override_path`'s if given, which must
/// describe the same robot design.
pub fn scenario_for(checkpoint: &Checkpoint, override_path: Option<&Path>) -> Result<Scenario> {
    match override_path {
        None => Ok(checkpoint.scenario.clone()),
        Some(p) => {
            let s = Scenario::load(Some(p))?;
            if s.robot.model != checkpoint.scenario.robot.model {
                bail!(
                    "{}: this scenario's robot is `{}`, but the checkpoint was trained for `{}`",
                    p.display(),
                    s.robot.model,
                    checkpoint.scenario.robot.model
                );
            }
            Ok(s)
        }
    }
}

pub fn run(args: LearnArgs, quiet: bool) -> Result<ExitCode> {
    if args.hw.is_some() {
        return super::learn_hw::run(args, quiet);
    }
    for (given, flag) in [
        (args.max_hours.is_some(), "--max-hours"),
        (args.auto_reset, "--auto-reset"),
        (args.baud.is_some(), "--baud"),
        (args.no_pacing, "--no-pacing"),
    ] {
        if given {
            bail!(
                "{flag} is for learning on a robot (--hw PORT) and does nothing with --sim \
                 (the simulated limit is --max-sim-hours)"
            );
        }
    }
    let started = Instant::now();
    let from = match &args.from {
        Some(p) => Some(load_checkpoint(p)?),
        None => None,
    };
    let (mut scenario, seed) = match &from {
        Some(c) => (
            scenario_for(c, args.common.scenario.as_deref())?,
            args.common.seed.unwrap_or(c.seed),
        ),
        None => super::scenario_and_seed(&args.common)?,
    };
    if let Some(h) = args.continue_sim_hours {
        scenario.learning.continue_sim_hours = h;
    }
    let out = OutDir::prepare(
        args.common.out.as_deref(),
        "learn",
        &scenario.name,
        seed,
        args.common.force,
        args.from.as_deref(),
    )?;
    out.scenario(&scenario, seed)?;

    let (checkpoint, pretrain_wall) = match from {
        Some(c) => (c, 0.0),
        None => {
            let t = Instant::now();
            let (c, _) = super::pretrain::pretrain_in_sim(&scenario, seed, quiet).map_err(|e| {
                super::pretrain::interrupted_pretraining(&out, "learn", seed, started, e)
            })?;
            (c, t.elapsed().as_secs_f64())
        }
    };
    let pretrain_report = checkpoint.pretrain.clone();
    let mut controller = Controller::new(&scenario, seed)?;
    controller.load(&checkpoint.controller)?;
    let mut progress = checkpoint.progress.clone();
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    let mut sim = Stoppable::new(sim, crate::signal::flag());
    let max_s = args
        .max_sim_hours
        .unwrap_or(scenario.learning.max_sim_hours)
        * 3600.0;

    let pb = crate::progress::bar(
        (max_s / 60.0).ceil() as u64,
        "learn [{bar:30}] {msg} {elapsed}",
        quiet,
    );
    let every = scenario.learning.checkpoint_every_sim_s;
    let mut next_checkpoint = progress.walking_s + every;
    let save = |progress: &Progress, controller: &Controller, stage: Stage| -> Result<()> {
        let c = Checkpoint::new(
            stage,
            &scenario,
            seed,
            controller.save(),
            progress.clone(),
            pretrain_report.clone(),
        );
        out.json("checkpoint.json", &c)
    };
    let n_avg = scenario.learning.average_episodes;
    let mut save_error = None;
    let result = learning::learn(
        &mut sim,
        &mut controller,
        &scenario,
        seed,
        &mut progress,
        max_s,
        &mut super::outcome::sim_worlds(&scenario, seed),
        &mut |p, c| {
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
                if let Err(e) = save(p, c, Stage::LearnedSim) {
                    save_error = Some(e);
                    return Ok(Flow::Stop);
                }
            }
            Ok(if crate::signal::stop_requested() {
                Flow::Stop
            } else {
                Flow::Continue
            })
        },
    );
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
    save(&progress, &controller, Stage::LearnedSim)?;
    let wall = started.elapsed().as_secs_f64();
    write_learning_figures(&out, &progress, n_avg, false)?;
    // The saved controller is learned when it was confirmed, and confirmed again after the
    // continued learning if there was any.
    let learned = if scenario.learning.continue_sim_hours > 0.0 {
        progress.continued && progress.learned_after_continuing
    } else {
        progress.learned
    };
    let summary = json!({
        "command": "learn",
        "robot": "sim",
        "seed": seed,
        "learned": learned,
        "learned_first": progress.learned,
        "sim_hours_to_learn": progress.walking_s_to_learn.map(|s| s / 3600.0),
        "confirmation_walks_s": progress.confirmation_walks_s,
        "continue_sim_hours": scenario.learning.continue_sim_hours,
        "continued": progress.continued,
        "final_confirmation_walks_s": progress.final_confirmation_walks_s,
        "sim_hours": progress.walking_s / 3600.0,
        "wall_seconds": wall,
        "pretrain_wall_seconds": pretrain_wall,
        "learn_wall_seconds": wall - pretrain_wall,
        "episodes": progress.episodes,
        "longest_walk_s": progress.longest_walk_s,
        "average_walk_s": progress.average_walk_s(n_avg),
        "first_episodes_average_walk_s": first_average(&progress, n_avg),
        "interrupted": interrupted,
        "resumed_from": args.from.as_ref().map(|p| p.display().to_string()),
    });
    out.json("summary.json", &summary)?;
    if interrupted {
        return Err(crate::exit::Interrupted {
            outputs: format!(
                "checkpoint saved after {} episodes ({:.3} simulated hours); resume with --from {}",
                progress.episodes,
                progress.walking_s / 3600.0,
                out.file("checkpoint.json").display()
            ),
        }
        .into());
    }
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
    Ok(if learned {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Mean walk of the first `n` episodes: the pre-trained controller, before learning has had
/// much effect.
pub fn first_average(p: &Progress, n: usize) -> f64 {
    let head = &p.rows[..p.rows.len().min(n)];
    if head.is_empty() {
        0.0
    } else {
        head.iter().map(|r| r.walk_s).sum::<f64>() / head.len() as f64
    }
}

/// Figure 13 (or 14 on hardware) and Figure 24 from a run's episodes.
pub fn write_learning_figures(
    out: &OutDir,
    p: &Progress,
    n_avg: usize,
    hardware: bool,
) -> Result<()> {
    for (name, table, spec) in learning_figures(p, n_avg, hardware)? {
        out.figure(name, &table, &spec)?;
    }
    Ok(())
}

/// The tables and plots of [`write_learning_figures`]: the learning curve (`fig13`, or
/// `fig14` on hardware), then `fig24`.
pub fn learning_figures(
    p: &Progress,
    n_avg: usize,
    hardware: bool,
) -> Result<[(&'static str, Table, PlotSpec); 2]> {
    let mut curve = if hardware {
        Table::new(
            [
                "walking_time_h",
                "average_walk_s",
                "longest_walk_s",
                "dead_time_h",
            ],
            Vec::new(),
        )?
    } else {
        Table::new(
            ["learning_time_h", "average_walk_s", "longest_walk_s"],
            Vec::new(),
        )?
    };
    let mut posture = Table::new(
        [
            "learning_time_h",
            "posture_intervention_fraction",
            "episode_posture_intervention_fraction",
        ],
        Vec::new(),
    )?;
    let (mut longest, mut dead) = (0.0f64, 0.0);
    for (i, row) in p.rows.iter().enumerate() {
        longest = longest.max(row.walk_s);
        dead += row.dead_time_s;
        let tail = &p.rows[(i + 1).saturating_sub(n_avg)..=i];
        let avg = tail.iter().map(|r| r.walk_s).sum::<f64>() / tail.len() as f64;
        let frac = tail
            .iter()
            .map(|r| r.posture_fraction * r.walk_s)
            .sum::<f64>()
            / tail.iter().map(|r| r.walk_s).sum::<f64>().max(1e-9);
        let t_h = row.end_s / 3600.0;
        if hardware {
            curve.push_row(vec![t_h, avg, longest, dead / 3600.0])?;
        } else {
            curve.push_row(vec![t_h, avg, longest])?;
        }
        posture.push_row(vec![t_h, frac, row.posture_fraction])?;
    }
    let (name, title, x) = if hardware {
        (
            "fig14",
            "Figure 14: learning curve on the robot",
            "walking time (h)",
        )
    } else {
        (
            "fig13",
            "Figure 13: CPG learning curve (simulator)",
            "learning time (simulated h)",
        )
    };
    let spec = PlotSpec::new(
        title,
        x,
        vec![Panel::new("walk time (s)").series(&["average_walk_s", "longest_walk_s"])],
    );
    let curve_spec = spec;
    let spec = PlotSpec::new(
        format!("Figure 24: posture constraint intervention frequency (average of the last {n_avg} episodes)"),
        "learning time (h)",
        vec![Panel::new("fraction of control periods").series(&["posture_intervention_fraction"])],
    );
    Ok([(name, curve, curve_spec), ("fig24", posture, spec)])
}
