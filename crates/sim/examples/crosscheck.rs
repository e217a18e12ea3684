//! Our side of `bench/mujoco/crosscheck.py` where `biped sim` does not measure what the
//! cross-check compares with MuJoCo. Prints one JSON object on stdout.
//!
//! ```text
//! cargo run -p biped-sim --release --example crosscheck -- stand SCENARIO.json SETTLE_S MEASURE_S
//! cargo run -p biped-sim --release --example crosscheck -- pendulum SCENARIO.json RIGHT_HIP_RAD LEFT_HIP_RAD SECONDS [frictionless] [rigid]
//! ```
//!
//! - `stand`: the simulator of `biped sim --controller stand` (the same `Simulator`, reset with
//!   the scenario's seed, the standing targets held), settled for SETTLE_S, then the ground's
//!   vertical force on each foot and each wheel and the cart's force on the robot through the
//!   hands over MEASURE_S, one sample at the end of every control period (as `trajectory.csv`
//!   samples the feet and hands); with the weights, so the reader can check that the forces
//!   carry them.
//! - `pendulum`: the legs as passive pendulums with the torso held: the rapier world of
//!   `model::build`, its torso made a fixed body, the feet's colliders switched off (the legs
//!   swing clear of the ground), each leg turned rigidly about its hip to the given hip angle
//!   and let go. Every leg joint gets what `Simulator::physics_step` gives it with the motors
//!   off: the gear's friction from `motor::motor_output` with the winding open (none with
//!   `frictionless`). `rigid` locks the knees and ankles (their limits set to [0, 0]), so that
//!   each leg is one compound pendulum. Prints every physics step's hip and knee angles.

use biped_robot::params::RobotParams;
use biped_robot::sim_params::SimParams;
use biped_robot::{joint_index, JointKind, Leg, Robot, LEG_JOINTS};
use biped_sim::model::{self, StandingPose};
use biped_sim::motor::motor_output;
use biped_sim::{controllers, Simulator};
use rapier2d::prelude::*;
use std::process::exit;

fn usage() -> ! {
    eprintln!(
        "usage: crosscheck stand SCENARIO SETTLE_S MEASURE_S\n       \
         crosscheck pendulum SCENARIO RIGHT_HIP_RAD LEFT_HIP_RAD SECONDS [frictionless] [rigid]"
    );
    exit(2)
}

/// The scenario's robot and simulator sections, validated as `biped` validates them, and its
/// seed.
fn load(path: &str) -> (RobotParams, SimParams, u64) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("cannot read {path}: {e}");
        exit(2)
    });
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| {
        eprintln!("{path}: {e}");
        exit(2)
    });
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).unwrap_or_else(|e| {
        eprintln!("{path}: robot: {e}");
        exit(2)
    });
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).unwrap_or_else(|e| {
        eprintln!("{path}: sim: {e}");
        exit(2)
    });
    let check = biped_robot::Check::new(path);
    if let Err(e) = robot
        .validate(&check.at("robot"))
        .and_then(|()| sim.validate(&check.at("sim"), robot.control_period_s, robot.pid_period_s))
    {
        eprintln!("{e}");
        exit(2)
    }
    (robot, sim, v["seed"].as_u64().unwrap_or(1))
}

fn number(s: Option<String>) -> f64 {
    s.and_then(|s| s.parse().ok()).unwrap_or_else(|| usage())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let case = args.next().unwrap_or_else(|| usage());
    let path = args.next().unwrap_or_else(|| usage());
    let (robot, sim, seed) = load(&path);
    match case.as_str() {
        "stand" => {
            let settle = number(args.next());
            let measure = number(args.next());
            stand(robot, sim, seed, settle, measure);
        }
        "pendulum" => {
            let right = number(args.next());
            let left = number(args.next());
            let seconds = number(args.next());
            let (mut frictionless, mut rigid) = (false, false);
            for flag in args {
                match flag.as_str() {
                    "frictionless" => frictionless = true,
                    "rigid" => rigid = true,
                    _ => usage(),
                }
            }
            let mut robot = robot;
            if rigid {
                for j in [&mut robot.knee, &mut robot.ankle] {
                    j.lower_limit_rad = 0.0;
                    j.upper_limit_rad = 0.0;
                }
            }
            pendulum(&robot, &sim, [right, left], seconds, frictionless);
        }
        _ => usage(),
    }
}

fn stand(robot: RobotParams, sim: SimParams, seed: u64, settle_s: f64, measure_s: f64) {
    let mut s = Simulator::new(robot.clone(), sim.clone(), seed).unwrap();
    s.reset(Some(seed)).unwrap();
    let standing = s.current_targets();
    let dt = s.control_period_s();
    let settle = (settle_s / dt).round() as usize;
    let measure = (measure_s / dt).round().max(1.0) as usize;
    for _ in 0..settle {
        s.step(&controllers::stand(&standing)).unwrap();
    }
    let names = [
        "right_foot_n",
        "left_foot_n",
        "rear_wheel_n",
        "front_wheel_n",
        "hand_x_n",
        "hand_y_n",
    ];
    let mut samples: Vec<Vec<f64>> = vec![Vec::with_capacity(measure); names.len()];
    let mut knee = [0.0f64; 2];
    for _ in 0..measure {
        s.step(&controllers::stand(&standing)).unwrap();
        let t = s.ground_truth();
        let w = s.wheel_normal_forces_n();
        let sample = [
            t.foot_normal_force_n[0],
            t.foot_normal_force_n[1],
            w[0],
            w[1],
            t.hand_force_n[0],
            t.hand_force_n[1],
        ];
        for (series, x) in samples.iter_mut().zip(sample) {
            series.push(x);
        }
        for leg in Leg::BOTH {
            knee[leg.index()] +=
                t.joint_angles_rad[joint_index(leg, JointKind::Knee)] / measure as f64;
        }
    }
    let t = s.ground_truth();
    let g = sim.gravity_m_s2;
    let samples: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(samples)
        .map(|(n, v)| (n.to_string(), serde_json::json!(v)))
        .collect();
    let out = serde_json::json!({
        "time_s": t.time_s,
        "control_period_s": dt,
        "samples": samples,
        "robot_weight_n": robot.robot_mass_kg() * g,
        "cart_weight_n": robot.cart_mass_kg() * g,
        "hip_y_m": t.hip_y_m,
        "posture_rad": t.posture_rad,
        "knee_rad": knee,
        "handle_y_m": t.handle_y_m,
    });
    println!("{out}");
}

fn pendulum(
    robot: &RobotParams,
    sim: &SimParams,
    hip_rad: [f64; 2],
    seconds: f64,
    frictionless: bool,
) {
    let (mut world, m) = model::build(robot, sim, StandingPose { torso_rad: 0.0 }, None);
    world.bodies[m.torso].set_body_type(RigidBodyType::Fixed, true);
    let hip = world.bodies[m.torso].translation();
    for (leg, angle) in m.legs.iter().zip(hip_rad) {
        world.colliders[leg.foot_collider].set_collision_groups(InteractionGroups::none());
        let (s, c) = (angle as f32).sin_cos();
        for h in [leg.thigh, leg.shank, leg.foot] {
            let b = &mut world.bodies[h];
            let p = b.translation() - hip;
            b.set_translation(
                hip + Vector::new(c * p.x - s * p.y, s * p.x + c * p.y),
                true,
            );
            b.set_rotation(rapier2d::math::Rotation::from_angle(angle as f32), true);
        }
    }
    let motors: [_; LEG_JOINTS] = std::array::from_fn(|i| {
        let mut motor = robot.joint(biped_robot::joint_at(i).1).motor.clone();
        if frictionless {
            motor.viscous_friction_nm_s_per_rad = 0.0;
            motor.coulomb_friction_nm = 0.0;
        }
        motor
    });
    let dt = sim.physics_dt_s;
    let steps = (seconds / dt).round() as usize;
    let angle = |world: &PhysicsWorld, (p, c): (RigidBodyHandle, RigidBodyHandle)| {
        (world.bodies[c].rotation().angle() - world.bodies[p].rotation().angle()) as f64
    };
    let mut series: Vec<Vec<f64>> = vec![Vec::with_capacity(steps + 1); 5];
    for k in 0..=steps {
        series[0].push(k as f64 * dt);
        for leg in Leg::BOTH {
            let hip = m.joint_bodies[joint_index(leg, JointKind::Hip)];
            let knee = m.joint_bodies[joint_index(leg, JointKind::Knee)];
            series[1 + leg.index()].push(angle(&world, hip));
            series[3 + leg.index()].push(angle(&world, knee));
        }
        if k == steps {
            break;
        }
        // The leg joints' friction, winding open, as `Simulator::physics_step` applies it.
        let mut torque: Vec<(RigidBodyHandle, f64)> = Vec::new();
        for (i, &(p, c)) in m.joint_bodies.iter().enumerate() {
            let speed = (world.bodies[c].angvel() - world.bodies[p].angvel()) as f64;
            let out = motor_output(&motors[i], 0.0, speed, false, f64::INFINITY);
            torque.push((c, out.joint_torque_nm));
            torque.push((p, -out.joint_torque_nm));
        }
        for h in m.link_bodies() {
            world.bodies[h].reset_torques(false);
        }
        for (h, t) in torque {
            world.bodies[h].add_torque(t as f32, false);
        }
        world.step();
    }
    let out = serde_json::json!({
        "dt_s": dt,
        "frictionless": frictionless,
        "knee_limits_rad": [robot.knee.lower_limit_rad, robot.knee.upper_limit_rad],
        "t_s": series[0],
        "right_hip_rad": series[1],
        "left_hip_rad": series[2],
        "right_knee_rad": series[3],
        "left_knee_rad": series[4],
    });
    println!("{out}");
}
