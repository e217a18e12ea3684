//! `biped sim`: the simulated robot under a fixed controller: hold the standing
//! pose, or sway the joints slowly, recording every control period. Exit 0 when the robot
//! stayed up for the whole duration, 1 when it fell (with `--motors-off` too: the run shows
//! the fall, the robot did not stand).

use super::shared::{apply_world, scenario_and_seed};
use crate::cli::{FixedController, SimArgs};
use crate::summary::{self, SimSummary};
use anyhow::Result;
use biped_report::Table;
use biped_robot::kinematics::angle_from_count;
use biped_robot::{joints::encoder_names, JointTargets, Readings, Robot, RobotParams, Sensors};
use biped_sim::{controllers, GroundTruth, Simulator};
use std::process::ExitCode;
use std::time::Instant;

/// What the run under the fixed controller did.
struct Stand {
    /// The last readings.
    readings: Readings,
    /// Why and when it fell (`nan` when the simulation diverged).
    fell: Option<(&'static str, f64)>,
    max_posture: f64,
    min_height: f64,
    /// A signal stopped it.
    interrupted: bool,
}

/// `biped sim`.
pub fn run(args: SimArgs, quiet: bool) -> Result<ExitCode> {
    let (mut scenario, seed) = scenario_and_seed(&args.common)?;
    apply_world(&mut scenario, &args.world, args.duration)?;
    let out = super::shared::prepare_out_dir(&args.common, "sim", &scenario, seed, &[])?;
    let robot_params = scenario.robot.clone();
    let mut sim = Simulator::new(robot_params.clone(), scenario.sim.clone(), seed)?;
    let reset = sim.reset(Some(seed))?;
    let standing = sim.current_targets();
    if args.motors_off {
        sim.set_torque(false)?;
    }
    let dt = sim.control_period_s();
    let steps = (args.duration / dt).round().max(1.0) as u64;
    let mut table = Table::new(trajectory_columns(), Vec::new())?;
    let pb = crate::progress::bar(steps, "sim [{bar:40}] {pos}/{len} periods {elapsed}", quiet);
    let started = Instant::now();
    let mut targets = |k: u64| {
        let t = (k + 1) as f64 * dt;
        match args.controller {
            FixedController::Stand => controllers::stand(&standing),
            FixedController::Sway => controllers::sway(&standing, t),
        }
    };
    let stand = stand(
        &mut sim,
        &robot_params,
        reset.readings,
        steps,
        &mut targets,
        &mut table,
        // A hidden bar's `inc` still costs a clock read and its bookkeeping, every period.
        &mut || {
            if !quiet {
                pb.inc(1)
            }
        },
    )?;
    pb.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let sim_s = stand.readings.time_s;
    out.csv("trajectory.csv", &table)?;
    out.scenario(&scenario, seed)?;
    summary::write(
        &out,
        &sim_summary(&args, seed, &stand, wall, sim.physics_summary()),
    )?;
    if stand.interrupted {
        return Err(crate::exit::Interrupted {
            outputs: format!("{sim_s:.2} s simulated; {}", out.outputs_in()),
        }
        .into());
    }
    match stand.fell {
        Some((reason, t)) => {
            eprintln!("fell ({reason}) at t = {t:.2} s; {}", out.outputs_in());
            Ok(ExitCode::from(crate::exit::MISSED))
        }
        None => {
            eprintln!(
                "{sim_s:.1} s simulated in {wall:.2} s; {}",
                out.outputs_in()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Step the simulator `steps` control periods from `readings` with the targets
/// `targets(k)` gives after period `k`, a row of `table` every period (the first from
/// `readings`), until the robot falls, the simulation diverges or a signal asks to stop
/// (torque off then). `on_period` is called after every step.
fn stand(
    sim: &mut Simulator,
    robot_params: &RobotParams,
    mut readings: Readings,
    steps: u64,
    targets: &mut dyn FnMut(u64) -> JointTargets,
    table: &mut Table,
    on_period: &mut dyn FnMut(),
) -> Result<Stand> {
    let mut fell = None;
    let (mut max_posture, mut min_height) = (0.0f64, f64::INFINITY);
    let mut interrupted = false;
    for k in 0..=steps {
        let sensors = Sensors::from_counts(robot_params, &readings.encoder_counts);
        let truth = sim.ground_truth();
        table.push_row(trajectory_row(robot_params, &readings, &sensors, &truth))?;
        max_posture = max_posture.max(sensors.posture_rad.abs());
        min_height = min_height.min(sensors.body_height_m);
        if let Some(f) = sensors.failure(robot_params) {
            fell = Some((f.as_str(), readings.time_s));
            break;
        }
        if k == steps {
            break;
        }
        if crate::signal::stop_requested() {
            interrupted = true;
            sim.set_torque(false)?;
            break;
        }
        match sim.step(&targets(k)) {
            Ok(r) => readings = r,
            Err(biped_robot::RobotError::Diverged { time_s, what }) => {
                fell = Some(("nan", time_s));
                eprintln!("the simulation diverged at t = {time_s:.3} s: {what}");
                break;
            }
            Err(e) => return Err(e.into()),
        }
        on_period();
    }
    Ok(Stand {
        readings,
        fell,
        max_posture,
        min_height,
        interrupted,
    })
}

/// The columns of `trajectory.csv`: the encoders' angles, what the sensors make of them, and
/// the simulator's ground truth.
fn trajectory_columns() -> Vec<String> {
    let mut columns = vec!["t_s".to_string()];
    columns.extend(encoder_names().iter().map(|n| format!("{n}_rad")));
    columns.extend(
        [
            "posture_rad",
            "body_height_m",
            "right_foot_x_m",
            "right_foot_y_m",
            "left_foot_x_m",
            "left_foot_y_m",
            "support_leg_left",
            "energy_j",
            "true_posture_rad",
            "true_hip_x_m",
            "true_hip_y_m",
            "true_right_foot_force_n",
            "true_left_foot_force_n",
            "true_hand_force_x_n",
            "true_hand_force_y_n",
            "true_handle_x_m",
            "true_handle_y_m",
            "true_cart_pitch_rad",
        ]
        .map(String::from),
    );
    columns
}

/// One row of `trajectory.csv` ([`trajectory_columns`]).
fn trajectory_row(
    robot_params: &RobotParams,
    readings: &Readings,
    sensors: &Sensors,
    truth: &GroundTruth,
) -> Vec<f64> {
    let cpr = robot_params.encoder_counts_per_rev;
    let mut row = vec![readings.time_s];
    row.extend(
        readings
            .encoder_counts
            .iter()
            .map(|&c| angle_from_count(c, cpr)),
    );
    let [r, l] = sensors.feet;
    row.extend([
        sensors.posture_rad,
        sensors.body_height_m,
        r.x_m,
        r.y_m,
        l.x_m,
        l.y_m,
        sensors.support_leg.index() as f64,
        readings.energy_j,
        truth.posture_rad,
        truth.hip_x_m,
        truth.hip_y_m,
        truth.foot_normal_force_n[0],
        truth.foot_normal_force_n[1],
        truth.hand_force_n[0],
        truth.hand_force_n[1],
        truth.handle_x_m,
        truth.handle_y_m,
        truth.cart_pitch_rad,
    ]);
    row
}

/// `summary.json`; `physics` the simulator's energy and force figures.
fn sim_summary(
    args: &SimArgs,
    seed: u64,
    stand: &Stand,
    wall: f64,
    physics: biped_sim::PhysicsSummary,
) -> SimSummary {
    let sim_s = stand.readings.time_s;
    SimSummary {
        command: "sim",
        controller: format!("{:?}", args.controller).to_lowercase(),
        motors_off: args.motors_off,
        seed,
        sim_seconds: sim_s,
        wall_seconds: wall,
        real_time_factor: if wall > 0.0 { sim_s / wall } else { 0.0 },
        fell: stand.fell.is_some(),
        failure_reason: stand.fell.map(|f| f.0),
        failure_time_s: stand.fell.map(|f| f.1),
        max_abs_posture_rad: stand.max_posture,
        min_body_height_m: stand.min_height,
        interrupted: stand.interrupted,
        physics,
    }
}
