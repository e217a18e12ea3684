//! `biped eval`: walk a learned controller with learning off and sigma = 0, and
//! measure and draw the walk: the foot positions of Figures 15-18, the body height and
//! posture of Figures 22-23, the learned joint commands of Figures 19-21, a chronophotograph
//! and an animated GIF, and a summary of the gait (speed, steps, step length, period, step
//! height, how much of the weight the legs carry, obstacle hits, posture interventions).
//!
//! Gait measurements come from ground truth (the simulator's), not from the learner's
//! sensors: `biped_sim::gait` says how steps, their length and period are found. What is
//! measured and drawn is `biped_eval`'s; this module parses, wires and writes.
//!
//! With `--episodes N` every walk counts: the exit code is 1 if any of them fell. The
//! controller and the walk's schedule are always the checkpoint's; `--scenario` changes only
//! the world walked in (its `robot` and `sim`), and `scenario.json` records exactly that mix.

use super::shared::{apply_world, eval_scenario, load_checkpoint};
use crate::cli::EvalArgs;
use crate::output::OutDir;
use crate::summary::{self, EvalSummary, InterruptedEvalSummary, Walks};
use anyhow::Result;
use biped_control::checkpoint::Checkpoint;
use biped_control::episode::{run_episode, EpisodeSummary, Schedule};
use biped_control::{Controller, Scenario, StepRecord};
use biped_eval::pictures::walk_pictures;
use biped_eval::recording::SKELETON_EVERY;
use biped_eval::summary::{falls, obstacle_hits_per_step, posture_intervention_fraction};
use biped_eval::{
    checkpoint_controller, checkpoint_schedule, learned_command_figures, walk_figures,
    walk_recorded, weight_n, RecordingSim,
};
use biped_robot::Stoppable;
use biped_sim::gait::GaitMeasures;
use biped_sim::{PhysicsSummary, Simulator, Skeleton};
use std::process::ExitCode;

/// `biped eval` in simulation (`main` sends `eval --hw PORT` to `learn_hw::eval`).
pub fn run(args: EvalArgs, quiet: bool) -> Result<ExitCode> {
    let checkpoint = load_checkpoint(&args.checkpoint)?;
    let mut scenario = eval_scenario(&checkpoint, args.common.scenario.as_deref())?;
    apply_world(&mut scenario, &args.world, args.duration)?;
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out =
        super::shared::prepare_run_dir(&args.common, "eval", &scenario, seed, &[&args.checkpoint])?;
    let mut controller = checkpoint_controller(&checkpoint, args.keep_learning)?;
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    // A skeleton every 0.1 s for the pictures; none when there are no pictures to draw.
    let skeleton_every = if args.no_pictures {
        usize::MAX
    } else {
        SKELETON_EVERY
    };
    let mut robot = Stoppable::new(
        RecordingSim::new(sim, skeleton_every),
        crate::signal::flag(),
    );
    let schedule = checkpoint_schedule(&checkpoint, args.duration);
    let (summary, records) = match first_walk(
        &mut robot,
        &mut controller,
        &schedule,
        &scenario,
        seed,
        quiet,
    ) {
        Ok(walk) => walk,
        Err(e) => return Err(interrupted_eval(&out, &[], e)),
    };
    let recorded = robot.inner();
    let physics = recorded.robot.physics_summary();
    let gait = recorded.gait(weight_n(&scenario), summary.walk_s);
    write_figures(&out, &checkpoint, &records)?;
    if !args.no_pictures && !recorded.skeletons.is_empty() {
        write_pictures(&out, &recorded.skeletons, schedule.period_s, summary.walk_s)?;
    }
    // Further walks, for the average walk time (the reality gap on scenarios/hardware.json).
    let mut walks = vec![summary];
    for episode in 1..args.episodes {
        let seed_e = biped_control::learning::episode_seed(seed, episode as u64);
        match run_episode(
            &mut robot,
            &mut controller,
            &schedule,
            seed_e,
            &mut |_, _| {},
        ) {
            Ok(w) => walks.push(w),
            Err(e) => return Err(interrupted_eval(&out, &walks, e.into())),
        }
    }
    summary::write(&out, &eval_summary(&args, seed, &walks, &gait, physics))?;
    report(&walks, &gait, &out);
    // Every walk counts: one fall among them misses the goal.
    Ok(if falls(&walks) > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The first walk, with a progress bar: its summary and the controller's record of every
/// control period.
fn first_walk(
    robot: &mut Stoppable<RecordingSim>,
    controller: &mut Controller,
    schedule: &Schedule,
    scenario: &Scenario,
    seed: u64,
    quiet: bool,
) -> Result<(EpisodeSummary, Vec<StepRecord>)> {
    let pb = crate::progress::bar(
        (schedule.duration_s / scenario.robot.control_period_s) as u64,
        "eval [{bar:40}] {pos}/{len} periods {elapsed}",
        quiet,
    );
    let first = walk_recorded(robot, controller, schedule, seed, &mut || pb.inc(1));
    pb.finish_and_clear();
    Ok(first?)
}

/// Figures 15-18 (feet, from encoders, as the paper's hardware plots) and 22-23; then
/// Figures 19-21, learned side: the commands issued over one gait period in the middle of
/// the walk, beside the ideal gait and the CPG's own output.
fn write_figures(out: &OutDir, checkpoint: &Checkpoint, records: &[StepRecord]) -> Result<()> {
    for f in walk_figures(checkpoint, records)? {
        out.figure_window(f.name, &f.table, &f.spec, f.x_max)?;
    }
    for (name, table, spec) in learned_command_figures(&checkpoint.scenario, records, None)? {
        out.figure(&name, &table, &spec)?;
    }
    Ok(())
}

/// The walk's pictures (`biped_eval::pictures::walk_pictures`), each with a warning on stderr
/// when it could be drawn only without its text.
fn write_pictures(
    out: &OutDir,
    skeletons: &[(f64, Skeleton)],
    period_s: f64,
    walk_s: f64,
) -> Result<()> {
    for picture in walk_pictures(skeletons, period_s, walk_s) {
        let path = out.new_file(picture.file)?;
        let warning = match picture.animation_delay_ms {
            None => biped_report::chronophotograph(path, &picture.frames, &picture.spec)?,
            Some(delay_ms) => {
                biped_report::animation_gif(path, &picture.frames, &picture.spec, delay_ms)?
            }
        };
        if let Some(w) = warning {
            eprintln!("warning: {} has no text: {w}", picture.file);
        }
    }
    Ok(())
}

/// `summary.json`: every walk, and the first walk's gait and `physics` (the simulator's energy
/// and force figures, `energy_j` and `distance_m` among them).
fn eval_summary(
    args: &EvalArgs,
    seed: u64,
    walks: &[EpisodeSummary],
    gait: &GaitMeasures,
    physics: PhysicsSummary,
) -> EvalSummary {
    let first = &walks[0];
    EvalSummary {
        command: "eval",
        walks: Walks::of(walks),
        keep_learning: args.keep_learning,
        checkpoint: args.checkpoint.display().to_string(),
        seed,
        duration_s: args.duration,
        first_walk_fell: first.failure.is_some(),
        failure_reason: first.failure.map(|f| f.as_str()),
        walk_seconds: first.walk_s,
        mean_speed_m_s: gait.mean_speed_m_s,
        steps: gait.steps,
        step_length_m: gait.step_length_m,
        period_s: gait.period_s,
        max_step_height_m: gait.max_step_height_m,
        leg_support_fraction: gait.leg_support_fraction,
        obstacle_hits: first.obstacle_hits,
        obstacle_hits_per_step: obstacle_hits_per_step(first, gait),
        posture_intervention_fraction: posture_intervention_fraction(first),
        odometry_m: first.odometry_m,
        desired_distance_m: first.desired_distance_m,
        interrupted: false,
        physics,
    }
}

/// The one-line result on stderr.
fn report(walks: &[EpisodeSummary], gait: &GaitMeasures, out: &OutDir) {
    let summary = &walks[0];
    eprintln!(
        "{} after {:.1} s: {:.2} m at {:.3} m/s, {} steps of {:.3} m{}; {}",
        if summary.failure.is_some() {
            "fell"
        } else {
            "walked"
        },
        summary.walk_s,
        gait.distance_m,
        gait.mean_speed_m_s,
        gait.steps,
        gait.step_length_m,
        if walks.len() > 1 {
            format!("; {} of {} walks fell", falls(walks), walks.len())
        } else {
            String::new()
        },
        out.outputs_in()
    );
}

/// The error to return when a walk failed with `e`: if a signal stopped it, a summary of the
/// walks finished before it, and an interruption.
fn interrupted_eval(out: &OutDir, walks: &[EpisodeSummary], e: anyhow::Error) -> anyhow::Error {
    if crate::exit::code_for(&e) != crate::exit::INTERRUPTED {
        return e;
    }
    let summary = InterruptedEvalSummary {
        command: "eval",
        interrupted: true,
        walks: Walks::of(walks),
    };
    if let Err(write) = summary::write(out, &summary) {
        return write;
    }
    crate::exit::Interrupted {
        outputs: format!("{} walks finished; {}", walks.len(), out.outputs_in()),
    }
    .into()
}
