//! Our side of `bench/mujoco/crosscheck.py` where `biped sim` does not measure what the
//! cross-check compares with MuJoCo. Prints one JSON object on stdout.
//!
//! ```text
//! cargo run -p biped-sim --release --example crosscheck -- stand SCENARIO.json SETTLE_S MEASURE_S
//! cargo run -p biped-sim --release --example crosscheck -- pendulum SCENARIO.json RIGHT_HIP_RAD LEFT_HIP_RAD SECONDS [frictionless|stick] [rigid]
//! cargo run -p biped-sim --release --example crosscheck -- fall SCENARIO.json SECONDS TILT_RAD [frictionless|stick]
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
//!   `frictionless`; with `stick`, a trial of a stick-slip dry friction, see [`Friction`]).
//!   `rigid` locks the knees and ankles (their limits set to [0, 0]), so that each leg is one
//!   compound pendulum. Prints every physics step's hip and knee angles.
//! - `fall`: the motors-off fall from standing, the torso tilted TILT_RAD (positive back), in
//!   that bare world (the same bodies, joints and friction as `biped sim --motors-off`, whose
//!   upright fall it reproduces to 1e-5 rad with the default friction), to start from a given
//!   tilt and to try the `stick` friction: the torso's angle and the hip's height every
//!   control period until the paper's failure.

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
         crosscheck pendulum SCENARIO RIGHT_HIP_RAD LEFT_HIP_RAD SECONDS [frictionless|stick] [rigid]\n       \
         crosscheck fall SCENARIO SECONDS TILT_RAD [frictionless|stick]"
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
            let (mut friction, mut rigid) = (Friction::Ours, false);
            for flag in args {
                match (flag.as_str(), friction_of(&flag)) {
                    ("rigid", _) => rigid = true,
                    (_, Some(f)) => friction = f,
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
            pendulum(&robot, &sim, [right, left], seconds, friction);
        }
        "fall" => {
            let seconds = number(args.next());
            let tilt = number(args.next());
            let friction = match args.next() {
                None => Friction::Ours,
                Some(flag) => friction_of(&flag).unwrap_or_else(|| usage()),
            };
            fall(&robot, &sim, seconds, tilt, friction);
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
    let mut samples: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(measure)).collect();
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

/// How the unpowered leg joints' gear friction is simulated.
#[derive(Clone, Copy, PartialEq)]
enum Friction {
    /// As `Simulator::physics_step` with the motors off: `motor::motor_output`'s viscous and
    /// smoothed dry friction, an explicit torque.
    Ours,
    /// None at all.
    None,
    /// A trial of a stick-slip dry friction: the viscous part as ours, the dry part as a rapier
    /// velocity motor on each leg joint (target speed 0, force-based, its damping
    /// `STICK_DAMPING_NM_S_PER_RAD`, its torque capped at the gear's `coulomb_friction_nm`),
    /// which rapier solves with the joint, so the joint sticks below that torque.
    Stick,
}

/// The trial stick-slip friction's damping: a joint held by less than its dry friction creeps
/// at torque / this (3e-5 rad/s at the hip's 0.3 N m).
const STICK_DAMPING_NM_S_PER_RAD: f64 = 1.0e4;

/// The rapier world of `model::build`, unpowered, stepped with the leg joints' gear friction.
struct Unpowered {
    world: PhysicsWorld,
    m: model::Model,
    motors: [biped_robot::params::MotorParams; LEG_JOINTS],
}

impl Unpowered {
    fn new(robot: &RobotParams, sim: &SimParams, pose: StandingPose, friction: Friction) -> Self {
        let (mut world, m) = model::build(robot, sim, pose, None);
        let motors = std::array::from_fn(|i| {
            let mut motor = robot.joint(biped_robot::joint_at(i).1).motor.clone();
            if friction == Friction::None {
                motor.viscous_friction_nm_s_per_rad = 0.0;
            }
            if friction != Friction::Ours {
                // Stick: the dry part is the joint motor's; None: there is none.
                motor.coulomb_friction_nm = 0.0;
            }
            motor
        });
        if friction == Friction::Stick {
            let handles: Vec<_> = world.impulse_joints.iter().map(|(h, _)| h).collect();
            for h in handles {
                let j = world.impulse_joints.get_mut(h, false).unwrap();
                let Some(i) = m
                    .joint_bodies
                    .iter()
                    .position(|&(p, c)| (p, c) == (j.body1(), j.body2()))
                else {
                    continue;
                };
                let coulomb = robot
                    .joint(biped_robot::joint_at(i).1)
                    .motor
                    .coulomb_friction_nm;
                j.data
                    .set_motor_model(JointAxis::AngX, MotorModel::ForceBased)
                    .set_motor_velocity(JointAxis::AngX, 0.0, STICK_DAMPING_NM_S_PER_RAD as f32)
                    .set_motor_max_force(JointAxis::AngX, coulomb as f32);
            }
        }
        Unpowered { world, m, motors }
    }

    /// One physics step: the leg joints' friction, winding open, as `Simulator::physics_step`
    /// applies it, then rapier.
    fn step(&mut self) {
        let world = &mut self.world;
        let mut torque: Vec<(RigidBodyHandle, f64)> = Vec::new();
        for (i, &(p, c)) in self.m.joint_bodies.iter().enumerate() {
            let speed = (world.bodies[c].angvel() - world.bodies[p].angvel()) as f64;
            let out = motor_output(&self.motors[i], 0.0, speed, false, f64::INFINITY);
            torque.push((c, out.joint_torque_nm));
            torque.push((p, -out.joint_torque_nm));
        }
        let mut body_torque = std::collections::HashMap::new();
        for (h, t) in torque {
            *body_torque.entry(h).or_insert(0.0) += t;
        }
        for h in self.m.link_bodies() {
            let b = &mut world.bodies[h];
            b.reset_torques(false);
            b.add_torque(body_torque[&h] as f32, false);
        }
        world.step();
    }
}

fn friction_of(flag: &str) -> Option<Friction> {
    match flag {
        "frictionless" => Some(Friction::None),
        "stick" => Some(Friction::Stick),
        _ => None,
    }
}

fn pendulum(
    robot: &RobotParams,
    sim: &SimParams,
    hip_rad: [f64; 2],
    seconds: f64,
    friction: Friction,
) {
    let mut u = Unpowered::new(robot, sim, StandingPose { torso_rad: 0.0 }, friction);
    let m = u.m.clone();
    let world = &mut u.world;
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
    let dt = sim.physics_dt_s;
    let steps = (seconds / dt).round() as usize;
    let angle = |world: &PhysicsWorld, (p, c): (RigidBodyHandle, RigidBodyHandle)| {
        (world.bodies[c].rotation().angle() - world.bodies[p].rotation().angle()) as f64
    };
    let mut series: Vec<Vec<f64>> = (0..5).map(|_| Vec::with_capacity(steps + 1)).collect();
    for k in 0..=steps {
        series[0].push(k as f64 * dt);
        for leg in Leg::BOTH {
            let hip = m.joint_bodies[joint_index(leg, JointKind::Hip)];
            let knee = m.joint_bodies[joint_index(leg, JointKind::Knee)];
            series[1 + leg.index()].push(angle(&u.world, hip));
            series[3 + leg.index()].push(angle(&u.world, knee));
        }
        if k == steps {
            break;
        }
        u.step();
    }
    let out = serde_json::json!({
        "dt_s": dt,
        "knee_limits_rad": [robot.knee.lower_limit_rad, robot.knee.upper_limit_rad],
        "t_s": series[0],
        "right_hip_rad": series[1],
        "left_hip_rad": series[2],
        "right_knee_rad": series[3],
        "left_knee_rad": series[4],
    });
    println!("{out}");
}

/// The motors-off fall from the standing pose with the torso tilted `tilt_rad` (positive back,
/// legs vertical, the hand on the handle, as a seeded reset builds it) in the bare world: the
/// torso's angle and the hip's height at the end of every control period, until the paper's
/// failure or `seconds`.
fn fall(robot: &RobotParams, sim: &SimParams, seconds: f64, tilt_rad: f64, friction: Friction) {
    let pose = StandingPose {
        torso_rad: tilt_rad,
    };
    let mut u = Unpowered::new(robot, sim, pose, friction);
    let per_period = (robot.control_period_s / sim.physics_dt_s).round() as usize;
    let periods = (seconds / robot.control_period_s).round() as usize;
    let (mut t, mut posture, mut hip_y) = (vec![0.0], vec![tilt_rad], Vec::new());
    hip_y.push(u.world.bodies[u.m.torso].translation().y as f64);
    for k in 1..=periods {
        for _ in 0..per_period {
            u.step();
        }
        let torso = &u.world.bodies[u.m.torso];
        t.push(k as f64 * robot.control_period_s);
        posture.push(torso.rotation().angle() as f64);
        hip_y.push(torso.translation().y as f64);
        let f = &robot.failure;
        if posture[k].abs() > f.max_abs_posture_rad || hip_y[k] < f.min_body_height_m {
            break;
        }
    }
    println!(
        "{}",
        serde_json::json!({"t_s": t, "true_posture_rad": posture, "true_hip_y_m": hip_y})
    );
}
