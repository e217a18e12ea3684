//! `biped learn --hw PORT` and `biped eval --hw PORT` (section 4.3): the controller
//! learned in simulation moves to a robot on a serial port and, with the help of the
//! bang-bang posture controller (switched on here whatever the scenario says), learns on it.
//! Walking time and dead time (the restarts after falls) are counted apart, as in Figure 14.
//!
//! Safety: the serial link clamps and rate-limits every target before it is sent; on SIGINT,
//! SIGTERM or any error it sends torque off first, and only then is the checkpoint written
//! (exit 130 after a signal).

use super::learn::{load_checkpoint, scenario_for, write_learning_figures};
use crate::cli::{EvalArgs, LearnArgs};
use crate::output::OutDir;
use anyhow::{bail, Result};
use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::episode::run_episode;
use biped_control::learning::{self, Flow};
use biped_control::{ControlError, Controller};
use biped_hw::{ConsoleOperator, Pacing, Restart, SerialOptions, SerialRobot};
use biped_report::{Panel, PlotSpec, Table};
use serde_json::json;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// The serial baud rate when --baud is not given (PROTOCOL.md, section 1).
const DEFAULT_BAUD: u32 = 115_200;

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
            Restart::Operator(Box::new(ConsoleOperator))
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

pub fn run(args: LearnArgs, quiet: bool) -> Result<ExitCode> {
    let port = args.hw.clone().expect("--hw given");
    let Some(from) = &args.from else {
        bail!("--hw needs --from CHECKPOINT: the robot learns from a controller trained in simulation (section 4.3)");
    };
    let checkpoint = load_checkpoint(from)?;
    // The bang-bang controller on (a checkpoint from the hardware phase has it already).
    let scenario = scenario_for(&checkpoint, args.common.scenario.as_deref())?;
    let scenario = if checkpoint.stage == Stage::LearnedHardware {
        scenario
    } else {
        scenario.for_hardware_phase()
    };
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out = OutDir::prepare(
        args.common.out.as_deref(),
        "learn-hw",
        &scenario.name,
        seed,
        args.common.force,
        Some(from),
    )?;
    let mut robot = open(&port, &scenario, args.baud, args.no_pacing, args.auto_reset)?;
    out.scenario(&scenario, seed)?;
    let started = Instant::now();
    let mut controller = Controller::new(&scenario, seed)?;
    controller.load(&checkpoint.controller)?;
    // The hardware phase starts its own learning curve (Figure 14).
    let mut progress = if checkpoint.stage == Stage::LearnedHardware {
        checkpoint.progress.clone()
    } else {
        Default::default()
    };
    let max_s = args.max_hours.unwrap_or(scenario.learning.max_sim_hours) * 3600.0;
    let n_avg = scenario.learning.average_episodes;
    let pb = crate::progress::bar(
        (max_s / 60.0).ceil() as u64,
        "learn --hw [{bar:30}] {msg} {elapsed}",
        quiet,
    );
    let result = learning::learn(
        &mut robot,
        &mut controller,
        &scenario,
        seed,
        &mut progress,
        max_s,
        // A real robot is the robot it is (`learn --hw` refuses `learning.randomised`).
        &mut |_, _| Ok(()),
        &mut |p, _| {
            pb.set_position((p.walking_s / 60.0) as u64);
            pb.set_message(format!(
                "{:.3} h walking, {:.3} h dead, {} episodes, average walk {:.1} s",
                p.walking_s / 3600.0,
                p.dead_s / 3600.0,
                p.episodes,
                p.average_walk_s(n_avg)
            ));
            Ok(if crate::signal::stop_requested() {
                Flow::Stop
            } else {
                Flow::Continue
            })
        },
    );
    pb.finish_and_clear();
    // Torque off before anything else, whatever happened.
    let stopped = robot.emergency_stop();
    let stats = robot.stats();
    let interrupted = crate::signal::stop_requested()
        || matches!(
            result,
            Err(ControlError::Robot(biped_robot::RobotError::Interrupted(_)))
        );
    let c = Checkpoint::new(
        Stage::LearnedHardware,
        &scenario,
        seed,
        controller.save(),
        progress.clone(),
        checkpoint.pretrain.clone(),
    );
    out.json("checkpoint.json", &c)?;
    write_learning_figures(&out, &progress, n_avg, true)?;
    let summary = json!({
        "command": "learn",
        "robot": port.display().to_string(),
        "seed": seed,
        "learned": progress.learned,
        "walking_hours": progress.walking_s / 3600.0,
        "dead_hours": progress.dead_s / 3600.0,
        "walking_hours_to_learn": progress.walking_s_to_learn.map(|s| s / 3600.0),
        "episodes": progress.episodes,
        "longest_walk_s": progress.longest_walk_s,
        "average_walk_s": progress.average_walk_s(n_avg),
        "first_episodes_average_walk_s": super::learn::first_average(&progress, n_avg),
        "wall_seconds": started.elapsed().as_secs_f64(),
        "packets_sent": stats.packets_sent,
        "packets_lost": stats.packets_lost,
        "crc_errors": stats.crc_errors,
        "link": stats,
        "interrupted": interrupted,
    });
    out.json("summary.json", &summary)?;
    if let Err(e) = result {
        if !interrupted {
            return Err(e.into());
        }
    }
    stopped?;
    if interrupted {
        return Err(crate::exit::Interrupted {
            outputs: format!(
                "torque off; checkpoint saved after {} episodes; {}",
                progress.episodes,
                out.outputs_in()
            ),
        }
        .into());
    }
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
    Ok(if progress.learned {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `biped eval --hw PORT`: walks on the robot with learning off and sigma 0, `episodes` times;
/// reports each walk and their average (the reality gap), and the sensor figures of the first.
pub fn eval(args: EvalArgs, checkpoint: Checkpoint, _quiet: bool) -> Result<ExitCode> {
    let port = args.hw.clone().expect("--hw given");
    let scenario = super::eval::eval_scenario(&checkpoint, args.common.scenario.as_deref())?;
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out = OutDir::prepare(
        args.common.out.as_deref(),
        "eval-hw",
        &scenario.name,
        seed,
        args.common.force,
        None,
    )?;
    let mut robot = open(&port, &scenario, args.baud, args.no_pacing, args.auto_reset)?;
    out.scenario(&scenario, seed)?;
    let mut controller = super::eval::checkpoint_controller(&checkpoint, args.keep_learning)?;
    let schedule = super::eval::checkpoint_schedule(&checkpoint, args.duration);
    let mut walks = Vec::new();
    let mut posture = Table::new(
        [
            "t_s",
            "posture_rad",
            "body_height_m",
            "right_x_m",
            "right_y_m",
            "left_x_m",
            "left_y_m",
        ],
        Vec::new(),
    )?;
    let result = (|| -> Result<()> {
        for episode in 0..args.episodes {
            let mut rows = Vec::new();
            let s = run_episode(
                &mut robot,
                &mut controller,
                &schedule,
                biped_control::learning::episode_seed(seed, episode as u64),
                &mut |r, _| {
                    let x = &r.ctx.sensors;
                    rows.push(vec![
                        r.ctx.time_s,
                        x.posture_rad,
                        x.body_height_m,
                        x.feet[0].x_m,
                        x.feet[0].y_m,
                        x.feet[1].x_m,
                        x.feet[1].y_m,
                    ]);
                },
            )?;
            if episode == 0 {
                for row in rows {
                    posture.push_row(row)?;
                }
            }
            walks.push(s);
        }
        Ok(())
    })();
    let stopped = robot.emergency_stop();
    let stats = robot.stats();
    let interrupted = crate::signal::stop_requested()
        || matches!(&result, Err(e) if crate::exit::code_for(e) == crate::exit::INTERRUPTED);
    if let Err(e) = result {
        if !interrupted {
            return Err(e);
        }
    }
    stopped?;
    let spec = PlotSpec::new(
        "Walk on the robot (from its encoders)",
        "t (s)",
        vec![
            Panel::new("posture (rad)").series(&["posture_rad"]),
            Panel::new("feet (m)").series(&["right_x_m", "left_x_m", "right_y_m", "left_y_m"]),
        ],
    );
    out.figure("walk", &posture, &spec)?;
    let average = walks.iter().map(|w| w.walk_s).sum::<f64>() / walks.len().max(1) as f64;
    let fell = walks.iter().any(|w| w.failure.is_some());
    out.json(
        "summary.json",
        &json!({
            "command": "eval",
            "keep_learning": args.keep_learning,
            "robot": port.display().to_string(),
            "episodes": walks.len(),
            "walk_seconds": walks.iter().map(|w| w.walk_s).collect::<Vec<_>>(),
            "average_walk_s": average,
            "fell": fell,
            "failure_reasons": walks.iter().map(|w| w.failure.map(|f| f.as_str())).collect::<Vec<_>>(),
            "dead_time_s": walks.iter().map(|w| w.dead_time_s).sum::<f64>(),
            "packets_sent": stats.packets_sent,
            "packets_lost": stats.packets_lost,
            "crc_errors": stats.crc_errors,
            "interrupted": interrupted,
        }),
    )?;
    if interrupted {
        return Err(crate::exit::Interrupted {
            outputs: format!(
                "torque off after {} finished walks; {}",
                walks.len(),
                out.outputs_in()
            ),
        }
        .into());
    }
    eprintln!(
        "{} walks on {}: average {:.1} s, {} fell; {}",
        walks.len(),
        port.display(),
        average,
        walks.iter().filter(|w| w.failure.is_some()).count(),
        out.outputs_in()
    );
    Ok(if fell {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
