//! `biped learn --hw PORT` and `biped eval --hw PORT` (section 4.3): the controller
//! learned in simulation moves to a robot on a serial port and, with the help of the
//! bang-bang posture controller (switched on here whatever the scenario says), learns on it.
//! Walking time and dead time (the restarts after falls) are counted apart, as in Figure 14.
//!
//! Safety: the serial link clamps and rate-limits every target before it is sent; on SIGINT,
//! SIGTERM or any error it sends torque off first, and only then are the checkpoint and the
//! summary written (exit 130 after a signal). A run that fails on the way (the link hangs up,
//! the robot faults, no operator answers) writes what it had, its summary naming the
//! `failure`, and says whether the robot acknowledged torque off or why it could not (exit 3).

use super::shared::{
    eval_scenario, load_checkpoint, prepare_out_dir, scenario_for, write_learning_figures,
};
use crate::cli::{EvalArgs, LearnArgs};
use crate::output::OutDir;
use crate::summary::{self, EvalHwSummary, LearnHwSummary, Walks};
use anyhow::{bail, Result};
use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::episode::{EpisodeSummary, Schedule};
use biped_control::learning::{self, Progress};
use biped_control::{ControlError, Controller, Scenario, StepRecord};
use biped_eval::summary::{average_walk_s, falls};
use biped_eval::walk::robot_walk_figure;
use biped_eval::{checkpoint_controller, checkpoint_schedule, first_average, walk_recorded};
use biped_hw::{ConsoleOperator, LinkStats, Operator, Pacing, Restart, SerialOptions, SerialRobot};
use biped_run::{Run, RunBuilder};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// The serial baud rate when --baud is not given (PROTOCOL.md, section 1).
const DEFAULT_BAUD: u32 = 115_200;

/// The console operator (Enter on standard input once the robot stands), whose closed input
/// also says what to do about it: a script without an operator needs `--auto-reset` and a
/// robot that stands itself up, which only the emulator does.
struct StdinOperator;

impl Operator for StdinOperator {
    fn stand_up(&mut self, port: &str) -> std::io::Result<()> {
        ConsoleOperator.stand_up(port).map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                std::io::Error::new(e.kind(), format!("{e} (use --auto-reset with an emulator)"))
            } else {
                e
            }
        })
    }
}

fn open(
    port: &Path,
    scenario: &biped_control::Scenario,
    baud: Option<u32>,
    no_pacing: bool,
    auto_reset: bool,
) -> Result<SerialRobot> {
    let options = SerialOptions {
        baud_rate: baud.unwrap_or(DEFAULT_BAUD),
        pacing: if no_pacing {
            Pacing::AsFastAsReplies
        } else {
            Pacing::RealTime
        },
        restart: if auto_reset {
            Restart::StandUpRequest
        } else {
            Restart::Operator(Box::new(StdinOperator))
        },
        stop: Some(crate::signal::flag()),
        ..SerialOptions::default()
    };
    Ok(SerialRobot::open(
        &port.display().to_string(),
        scenario.robot.clone(),
        options,
    )?)
}

/// `biped learn --hw PORT --from CHECKPOINT`: learning on the robot (section 4.3).
pub fn run(args: LearnArgs, quiet: bool) -> Result<ExitCode> {
    let port = args.hw.clone().expect("--hw given");
    let Some(from) = &args.from else {
        bail!("--hw needs --from CHECKPOINT: the robot learns from a controller trained in simulation (section 4.3)");
    };
    if let Some(scope) = args.start.pretrain {
        bail!("--pretrain {scope} is for learning in simulation (--sim): --hw starts from --from's checkpoint, which is not pre-trained again");
    }
    let checkpoint = load_checkpoint(from)?;
    let scenario = hardware_scenario(&checkpoint, from, args.common.scenario.as_deref())?;
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out = prepare_out_dir(&args.common, "learn-hw", &scenario, seed, &[from])?;
    let robot = open(&port, &scenario, args.baud, args.no_pacing, args.auto_reset)?;
    out.scenario(&scenario, seed)?;
    let started = Instant::now();
    // The hardware phase starts its own learning curve (Figure 14).
    let progress = if checkpoint.stage == Stage::LearnedHardware {
        checkpoint.progress.clone()
    } else {
        Default::default()
    };
    let mut run = RunBuilder::new(&scenario, seed, &checkpoint)
        .progress(progress)
        .build_on(robot)?;
    let max_s = args.max_hours.unwrap_or(scenario.learning.max_sim_hours) * 3600.0;
    let n_avg = scenario.learning.average_episodes;
    let result = learn_on_robot(&mut run, max_s, quiet);
    // Torque off before anything else, whatever happened.
    let ending = Ending::of(result.map_err(anyhow::Error::from), run.robot_mut());
    let stats = run.robot_mut().stats();
    let c = run.checkpoint(Stage::LearnedHardware);
    let progress = run.progress().clone();
    out.json("checkpoint.json", &c)?;
    write_learning_figures(&out, &progress, n_avg, true)?;
    let wall_s = started.elapsed().as_secs_f64();
    let summary = learn_summary(&port, seed, &progress, n_avg, wall_s, &stats, &ending);
    summary::write(&out, &summary)?;
    let saved = format!(
        "checkpoint saved after {} episodes; {}",
        progress.episodes,
        out.outputs_in()
    );
    ending.into_result(&saved)?;
    Ok(learn_report(&progress, &out))
}

/// How a run on the robot ended, once torque was switched off: stopped by a signal, failed
/// (the link hung up, the robot faulted, no operator answered, torque could not be switched
/// off), or done; and whether the robot acknowledged torque off.
struct Ending {
    interrupted: bool,
    failure: Option<anyhow::Error>,
    /// The robot acknowledged the final torque off.
    torque_off: bool,
    /// What became of torque, said in the message: switched off, or why it could not be.
    torque: String,
}

impl Ending {
    /// Switch torque off on `robot` and judge `result`, the run's outcome.
    fn of(result: Result<()>, robot: &mut SerialRobot) -> Ending {
        let stopped = robot.emergency_stop();
        let interrupted = crate::signal::stop_requested()
            || matches!(&result, Err(e) if crate::exit::code_for(e) == crate::exit::INTERRUPTED);
        let torque = match &stopped {
            Ok(()) => "torque switched off".to_string(),
            Err(e) => {
                let watchdog_ms = robot.robot_info().map_or(100, |h| h.watchdog_ms);
                format!(
                    "torque could not be switched off ({e}); the robot's own watchdog switches \
                     it off {watchdog_ms} ms after the last command it received"
                )
            }
        };
        let torque_off = stopped.is_ok();
        let failure = match (result, stopped) {
            (Err(e), _) if !interrupted => Some(e),
            (Ok(()), Err(e)) if !interrupted => Some(e.into()),
            _ => None,
        };
        Ending {
            interrupted,
            failure,
            torque_off,
            torque,
        }
    }

    /// The failure, in one line, for the summary's `failure` field.
    fn failure_text(&self) -> Option<String> {
        self.failure.as_ref().map(crate::exit::message)
    }

    /// Ok when the run is done; else the error to return, whose message says what became of
    /// torque and then `saved` (what was written, and where).
    fn into_result(self, saved: &str) -> Result<()> {
        if self.interrupted {
            return Err(crate::exit::Interrupted {
                outputs: format!("{}; {saved}", self.torque),
            }
            .into());
        }
        match self.failure {
            None => Ok(()),
            Some(e) => {
                // The cause first, then torque and the outputs; the cause stays in the chain
                // for the exit code (and `exit::message` does not say it twice).
                let line = format!("{}; {}; {saved}", crate::exit::message(&e), self.torque);
                Err(e.context(line))
            }
        }
    }
}

/// The scenario the robot learns with: the checkpoint's, or `override_path`'s, with the
/// bang-bang posture controller on (a checkpoint from the hardware phase has it already).
fn hardware_scenario(
    checkpoint: &Checkpoint,
    checkpoint_path: &Path,
    override_path: Option<&Path>,
) -> Result<Scenario> {
    let scenario = scenario_for(checkpoint, checkpoint_path, override_path)?;
    Ok(if checkpoint.stage == Stage::LearnedHardware {
        scenario
    } else {
        scenario.for_hardware_phase()
    })
}

/// The one-line result of `learn --hw` on stderr, and the exit code: 0 when it learned.
fn learn_report(progress: &Progress, out: &OutDir) -> ExitCode {
    eprintln!(
        "{} after {:.3} h walking and {:.3} h dead time ({} episodes); {}",
        if progress.learned {
            "learned"
        } else {
            "not learned"
        },
        progress.walking_s / 3600.0,
        progress.dead_s / 3600.0,
        progress.episodes,
        out.outputs_in()
    );
    if progress.learned {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The learning loop on the robot, with a progress bar, until `max_s` of walking, a confirmed
/// walk, or a signal.
fn learn_on_robot(
    run: &mut Run<'_, SerialRobot>,
    max_s: f64,
    quiet: bool,
) -> Result<(), ControlError> {
    let n_avg = run.scenario().learning.average_episodes;
    let pb = crate::progress::bar(
        (max_s / 60.0).ceil() as u64,
        "learn --hw [{bar:30}] {msg} {elapsed}",
        quiet,
    );
    // A real robot is the robot it is (`learn --hw` refuses `learning.randomised`), as a run
    // built on a robot is.
    let result = run.learn(max_s, &mut |p, _| {
        pb.set_position((p.walking_s / 60.0) as u64);
        pb.set_message(format!(
            "{:.3} h walking, {:.3} h dead, {} episodes, average walk {:.1} s",
            p.walking_s / 3600.0,
            p.dead_s / 3600.0,
            p.episodes,
            p.average_walk_s(n_avg)
        ));
        Ok(crate::signal::learning_flow())
    });
    pb.finish_and_clear();
    result
}

/// `summary.json` of `learn --hw`.
fn learn_summary(
    port: &Path,
    seed: u64,
    progress: &Progress,
    n_avg: usize,
    wall_s: f64,
    stats: &LinkStats,
    ending: &Ending,
) -> LearnHwSummary {
    LearnHwSummary {
        command: "learn",
        robot: port.display().to_string(),
        seed,
        learned: progress.learned,
        walking_hours: progress.walking_s / 3600.0,
        dead_hours: progress.dead_s / 3600.0,
        walking_hours_to_learn: progress.walking_s_to_learn.map(|s| s / 3600.0),
        episodes: progress.episodes,
        longest_walk_s: progress.longest_walk_s,
        average_walk_s: progress.average_walk_s(n_avg),
        first_episodes_average_walk_s: first_average(progress, n_avg),
        wall_seconds: wall_s,
        counts: stats.into(),
        link: *stats,
        interrupted: ending.interrupted,
        failure: ending.failure_text(),
        torque_off: ending.torque_off,
    }
}

/// `biped eval --hw PORT`: walks on the robot with learning off and sigma 0, `episodes` times;
/// reports each walk and their average (the reality gap), and the sensor figures of the first.
pub fn eval(args: EvalArgs, _quiet: bool) -> Result<ExitCode> {
    refuse_simulation_flags(&args)?;
    let checkpoint = load_checkpoint(&args.checkpoint)?;
    let port = args.hw.clone().expect("--hw given");
    let scenario = eval_scenario(&checkpoint, args.common.scenario.as_deref())?;
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out = prepare_out_dir(
        &args.common,
        "eval-hw",
        &scenario,
        seed,
        &[&args.checkpoint],
    )?;
    let mut robot = open(&port, &scenario, args.baud, args.no_pacing, args.auto_reset)?;
    out.scenario(&scenario, seed)?;
    let mut controller = checkpoint_controller(&checkpoint, args.keep_learning)?;
    let schedule = checkpoint_schedule(&checkpoint, args.duration);
    let mut walks = Vec::new();
    let mut first_walk = Vec::new();
    let result = walk_on_robot(
        &mut robot,
        &mut controller,
        &schedule,
        seed,
        args.episodes,
        &mut walks,
        &mut first_walk,
    );
    // Torque off before anything else, whatever happened.
    let ending = Ending::of(result, &mut robot);
    let stats = robot.stats();
    // The first walk's figure, if the first walk finished (a run that failed in it has none).
    if ending.failure.is_none() || !first_walk.is_empty() {
        let (table, spec) = robot_walk_figure(&first_walk)?;
        out.figure("walk", &table, &spec)?;
    }
    let summary = eval_summary(&args, &port, seed, &walks, &stats, &ending);
    summary::write(&out, &summary)?;
    ending.into_result(&format!(
        "{} walks finished; {}",
        walks.len(),
        out.outputs_in()
    ))?;
    eprintln!(
        "{} walks on {}: average {:.1} s, {} fell; {}",
        walks.len(),
        port.display(),
        average_walk_s(&walks),
        falls(&walks),
        out.outputs_in()
    );
    Ok(if falls(&walks) > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The flags of `eval` that only change the simulator (its world, the ankles' calibration,
/// the pictures drawn of its ground truth) are refused with `--hw`, not ignored: a robot
/// walks on the floor it stands on.
fn refuse_simulation_flags(args: &EvalArgs) -> Result<()> {
    let w = &args.world;
    for (given, flag) in [
        (!w.pushes.is_empty(), "--push"),
        (w.slope_deg.is_some(), "--slope-deg"),
        (w.ground_roughness_m.is_some(), "--ground-roughness-m"),
        (
            w.ankle_encoder_zero_rad.is_some(),
            "--ankle-encoder-zero-rad",
        ),
        (args.no_pictures, "--no-pictures"),
    ] {
        if given {
            bail!(
                "{flag} changes only the simulated walk and does nothing with --hw PORT (a robot \
                 walks in the world it is in, and eval --hw draws no pictures)"
            );
        }
    }
    Ok(())
}

/// `episodes` frozen walks on the robot, into `walks`; the controller's records of the first,
/// a record every control period, into `first_walk`.
fn walk_on_robot(
    robot: &mut SerialRobot,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    episodes: u32,
    walks: &mut Vec<EpisodeSummary>,
    first_walk: &mut Vec<StepRecord>,
) -> Result<()> {
    for episode in 0..episodes {
        let episode_seed = learning::episode_seed(seed, episode as u64);
        let (walk, records) = walk_recorded(robot, controller, schedule, episode_seed, &mut || {})?;
        if episode == 0 {
            *first_walk = records;
        }
        walks.push(walk);
    }
    Ok(())
}

/// `summary.json` of `eval --hw`.
fn eval_summary(
    args: &EvalArgs,
    port: &Path,
    seed: u64,
    walks: &[EpisodeSummary],
    stats: &LinkStats,
    ending: &Ending,
) -> EvalHwSummary {
    EvalHwSummary {
        command: "eval",
        walks: Walks::of(walks),
        keep_learning: args.keep_learning,
        robot: port.display().to_string(),
        checkpoint: args.checkpoint.display().to_string(),
        seed,
        duration_s: args.duration,
        dead_time_s: walks.iter().map(|w| w.dead_time_s).sum::<f64>(),
        link: stats.into(),
        interrupted: ending.interrupted,
        failure: ending.failure_text(),
        torque_off: ending.torque_off,
    }
}
