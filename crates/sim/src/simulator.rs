//! The simulated robot behind the `Robot` trait: the rapier world of [`crate::model`], driven
//! by the PID loops and DC motors of [`crate::motor`], read through quantised encoders.
//!
//! One `step` is one learning control period: the targets are handed to the PID loops, which
//! run every `robot.pid_period_s`, the motors' torques are recomputed at every physics step
//! (`sim.physics_dt_s`) from the loops' voltages and the joints' speeds, and at the end the
//! eight encoders are read. Ground truth (body pose, contact forces, the force through the
//! hands, the cart) is kept apart in [`GroundTruth`], for evaluation and tests only.
//!
//! Determinism: rapier is deterministic on one thread, the world is rebuilt on every reset,
//! and every random draw (start jitter, encoder noise) comes from a ChaCha8 generator seeded
//! from the reset's seed, so the same scenario and seed give the same readings bit for bit.

use crate::model::{self, Model, StandingPose};
use crate::motor::{motor_output, Pid};
use biped_robot::kinematics::{count_from_angle, FootPose};
use biped_robot::params::RobotParams;
use biped_robot::sim_params::SimParams;
use biped_robot::{joint_at, JointTargets, Readings, Reset, Robot, RobotError, Status, ENCODERS, HAND, LEG_JOINTS, SHOULDER};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier2d::prelude::*;
use std::collections::VecDeque;

/// The gear's free play being crossed after the motor torque reversed (only with
/// `imperfections.backlash_rad > 0`): the motor turns alone, accelerating its reflected rotor
/// inertia, and transmits nothing until the gap is closed.
#[derive(Debug, Clone, Copy, Default)]
struct Backlash {
    engaged_sign: f64,
    gap_left_rad: f64,
    rotor_speed_rad_s: f64,
}

/// Everything the simulator knows that a real robot's sensors do not tell: for evaluation and
/// tests only, never for the learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    pub time_s: f64,
    /// Hip axis position in the world.
    pub hip_x_m: f64,
    pub hip_y_m: f64,
    /// The torso's true angle from vertical (positive leaning back).
    pub posture_rad: f64,
    /// The eight joint angles, unquantised.
    pub joint_angles_rad: [f64; ENCODERS],
    /// Right and left sole points under the ankles, world coordinates.
    pub soles: [FootPose; 2],
    /// Vertical ground reaction on each foot over the last physics step.
    pub foot_normal_force_n: [f64; 2],
    /// Force the cart exerts on the robot through the hands, world x and y.
    pub hand_force_n: [f64; 2],
    /// Handle axis position and the cart frame's pitch.
    pub handle_x_m: f64,
    pub handle_y_m: f64,
    pub cart_pitch_rad: f64,
}

/// Line segments and wheels of the robot and cart in world coordinates, for drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// (part name, from, to).
    pub segments: Vec<(&'static str, [f64; 2], [f64; 2])>,
    /// Wheel centre and radius.
    pub wheels: [([f64; 2], f64); 2],
}

/// Simulator construction failed.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("simulator parameters: {0}")]
    Params(String),
}

/// The simulated biped and cart.
pub struct Simulator {
    robot: RobotParams,
    sim: SimParams,
    world: PhysicsWorld,
    model: Model,
    pids: [Pid; LEG_JOINTS],
    backlash: [Backlash; LEG_JOINTS],
    voltages_v: [f64; LEG_JOINTS],
    currents_a: [f64; LEG_JOINTS],
    targets_rad: JointTargets,
    pending: VecDeque<(u64, JointTargets)>,
    torque_on: bool,
    physics_steps: u64,
    pid_every: u64,
    steps_per_control: u64,
    latency_steps: u64,
    energy_j: f64,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    diverged: Option<String>,
}

fn wrap(angle: f64) -> f64 {
    let a = (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if a == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        a
    }
}

impl Simulator {
    /// A simulator standing upright (no jitter); call `reset` with a seed for a varied start.
    /// The parameters must have been validated (`RobotParams::validate`, `SimParams::validate`).
    pub fn new(robot: RobotParams, sim: SimParams, seed: u64) -> Result<Self, SimError> {
        let ratio = |a: f64, b: f64| (a / b).round().max(1.0) as u64;
        let pid_every = ratio(robot.pid_period_s, sim.physics_dt_s);
        let steps_per_control = ratio(robot.control_period_s, sim.physics_dt_s);
        let latency_steps = (sim.imperfections.command_latency_s / sim.physics_dt_s).round() as u64;
        let noise = if sim.imperfections.encoder_noise_counts > 0.0 {
            Some(Normal::new(0.0, sim.imperfections.encoder_noise_counts).map_err(|e| SimError::Params(e.to_string()))?)
        } else {
            None
        };
        let pose = StandingPose { torso_rad: 0.0 };
        let (world, model) = model::build(&robot, &sim, pose);
        let pids = std::array::from_fn(|i| Pid::new(robot.joint(joint_at(i).1).pid.clone()));
        Ok(Simulator {
            robot,
            sim,
            world,
            model,
            pids,
            backlash: [Backlash::default(); LEG_JOINTS],
            voltages_v: [0.0; LEG_JOINTS],
            currents_a: [0.0; LEG_JOINTS],
            targets_rad: model::standing_targets(pose),
            pending: VecDeque::new(),
            torque_on: true,
            physics_steps: 0,
            pid_every,
            steps_per_control,
            latency_steps,
            energy_j: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise,
            diverged: None,
        })
    }

    pub fn sim_params(&self) -> &SimParams {
        &self.sim
    }

    /// Simulated time since the last reset.
    pub fn time_s(&self) -> f64 {
        self.physics_steps as f64 * self.sim.physics_dt_s
    }

    fn rebuild(&mut self, pose: StandingPose) {
        let (world, model) = model::build(&self.robot, &self.sim, pose);
        self.world = world;
        self.model = model;
        for pid in &mut self.pids {
            pid.reset();
        }
        self.backlash = [Backlash::default(); LEG_JOINTS];
        self.voltages_v = [0.0; LEG_JOINTS];
        self.currents_a = [0.0; LEG_JOINTS];
        self.targets_rad = model::standing_targets(pose);
        self.pending.clear();
        self.torque_on = true;
        self.physics_steps = 0;
        self.energy_j = 0.0;
        self.diverged = None;
    }

    fn angle(&self, h: RigidBodyHandle) -> f64 {
        self.world.bodies[h].rotation().angle() as f64
    }

    /// Exact joint angle of leg joint `i` (child minus parent).
    fn leg_joint_angle(&self, i: usize) -> f64 {
        let (parent, child) = self.model.joint_bodies[i];
        wrap(self.angle(child) - self.angle(parent))
    }

    /// The eight joint angles, unquantised.
    pub fn joint_angles_rad(&self) -> [f64; ENCODERS] {
        let mut a = [0.0; ENCODERS];
        for (i, angle) in a.iter_mut().enumerate().take(LEG_JOINTS) {
            *angle = self.leg_joint_angle(i);
        }
        a[SHOULDER] = wrap(self.angle(self.model.arm) - self.angle(self.model.torso));
        a[HAND] = wrap(self.angle(self.model.handle) - self.angle(self.model.arm));
        a
    }

    /// Advance one physics step: PID (at its rate), motors, rapier.
    pub fn physics_step(&mut self) {
        while let Some(&(due, targets)) = self.pending.front() {
            if due > self.physics_steps {
                break;
            }
            self.targets_rad = targets;
            self.pending.pop_front();
        }
        let cpr = self.robot.encoder_counts_per_rev;
        let dt = self.sim.physics_dt_s;
        if self.physics_steps % self.pid_every == 0 {
            let pid_dt = self.pid_every as f64 * dt;
            for i in 0..LEG_JOINTS {
                // The PID reads the joint-axle encoder, quantised like every reading.
                let measured = biped_robot::kinematics::angle_from_count(count_from_angle(self.leg_joint_angle(i), cpr), cpr);
                self.voltages_v[i] = self.pids[i].update(self.targets_rad[i], measured, pid_dt);
            }
        }
        let backlash_rad = self.sim.imperfections.backlash_rad;
        let mut torques_nm = [0.0; LEG_JOINTS];
        for (i, torque_nm) in torques_nm.iter_mut().enumerate() {
            let (parent, child) = self.model.joint_bodies[i];
            let speed = (self.world.bodies[child].angvel() - self.world.bodies[parent].angvel()) as f64;
            let motor = &self.robot.joint(joint_at(i).1).motor;
            let out = motor_output(motor, self.voltages_v[i], speed, self.torque_on);
            *torque_nm = out.joint_torque_nm;
            if backlash_rad > 0.0 {
                // The motor's own drive, friction aside: it alone crosses the gap.
                let friction = out.joint_torque_nm - motor.gear_ratio * motor.torque_constant_nm_per_a * out.current_a;
                let drive = out.joint_torque_nm - friction;
                let b = &mut self.backlash[i];
                let sign = drive.signum();
                if drive.abs() > 1e-9 && sign != b.engaged_sign {
                    b.gap_left_rad = if b.engaged_sign == 0.0 { backlash_rad / 2.0 } else { backlash_rad };
                    b.engaged_sign = sign;
                    b.rotor_speed_rad_s = 0.0;
                }
                if b.gap_left_rad > 0.0 {
                    let reflected = (motor.rotor_inertia_kg_m2 * motor.gear_ratio.powi(2)).max(1e-9);
                    b.rotor_speed_rad_s += drive / reflected * dt;
                    b.gap_left_rad -= b.rotor_speed_rad_s.abs() * dt;
                    *torque_nm = friction;
                }
            }
            self.currents_a[i] = out.current_a;
            self.energy_j += out.power_w * dt;
        }
        // rapier keeps torques until reset: clear every powered body, then apply each joint's
        // torque to its distal link and the reaction to its proximal one.
        for i in 0..LEG_JOINTS {
            let (parent, child) = self.model.joint_bodies[i];
            self.world.bodies[parent].reset_torques(false);
            self.world.bodies[child].reset_torques(false);
        }
        for (i, torque_nm) in torques_nm.iter().enumerate() {
            let (parent, child) = self.model.joint_bodies[i];
            self.world.bodies[child].add_torque(*torque_nm as f32, false);
            self.world.bodies[parent].add_torque(-*torque_nm as f32, false);
        }
        let torso = self.model.torso;
        self.world.step();
        self.physics_steps += 1;
        if self.diverged.is_none() {
            if !self.world.quarantine().is_empty() {
                self.diverged = Some(format!("{} bodies quarantined by rapier (non-finite state)", self.world.quarantine().bodies().len()));
            } else if !self.world.bodies[torso].translation().is_finite() {
                self.diverged = Some("torso position is not finite".to_string());
            }
        }
    }
}

impl Simulator {
    /// What the sensors read now: quantised (and, with imperfections, noisy) encoders.
    fn readings(&mut self, energy_j: f64) -> Readings {
        let cpr = self.robot.encoder_counts_per_rev;
        let angles = self.joint_angles_rad();
        let mut counts = [0i32; ENCODERS];
        for (count, angle) in counts.iter_mut().zip(angles) {
            *count = count_from_angle(angle, cpr);
            if let Some(noise) = &self.noise {
                *count += noise.sample(&mut self.rng).round() as i32;
            }
        }
        Readings {
            time_s: self.time_s(),
            encoder_counts: counts,
            motor_current_a: self.currents_a,
            energy_j,
            status: Status { torque_on: self.torque_on, ..Status::default() },
        }
    }

    /// The joint targets that hold the robot as it was built by the last reset.
    pub fn current_targets(&self) -> JointTargets {
        self.targets_rad
    }

    /// Ground truth now, for evaluation and tests only.
    pub fn ground_truth(&self) -> GroundTruth {
        let bodies = &self.world.bodies;
        let torso = &bodies[self.model.torso];
        let hip = torso.translation();
        let dt = self.sim.physics_dt_s;
        let soles = [0, 1].map(|leg| {
            let foot = &bodies[self.model.legs[leg].foot];
            let p = foot.translation();
            model::sole_point(&self.robot, p.x as f64, p.y as f64, foot.rotation().angle() as f64)
        });
        let foot_normal_force_n = [0, 1].map(|leg| {
            self.world
                .narrow_phase
                .contact_pair(self.model.legs[leg].foot_collider, self.model.ground_collider)
                .map_or(0.0, |pair| (pair.total_impulse().y as f64).abs() / dt)
        });
        // The hand joint's impulses are along the arm body's axes; rotate them to the world.
        // They act on the second body (the cart side) positively, so the robot gets minus.
        let hand = self.world.impulse_joints.get(self.model.hand_joint).map(|j| j.impulses);
        let arm_angle = self.angle(self.model.arm);
        let hand_force_n = hand.map_or([0.0; 2], |imp| {
            let (s, c) = arm_angle.sin_cos();
            let (ix, iy) = (imp[0] as f64, imp[1] as f64);
            [-(c * ix - s * iy) / dt, -(s * ix + c * iy) / dt]
        });
        let handle = bodies[self.model.handle].translation();
        GroundTruth {
            time_s: self.time_s(),
            hip_x_m: hip.x as f64,
            hip_y_m: hip.y as f64,
            posture_rad: torso.rotation().angle() as f64,
            joint_angles_rad: self.joint_angles_rad(),
            soles,
            foot_normal_force_n,
            hand_force_n,
            handle_x_m: handle.x as f64,
            handle_y_m: handle.y as f64,
            cart_pitch_rad: self.angle(self.model.cart),
        }
    }

    /// The robot and cart as line segments, for stick-figure pictures.
    pub fn skeleton(&self) -> Skeleton {
        let bodies = &self.world.bodies;
        let point = |h: RigidBodyHandle, local: (f64, f64)| {
            let b = &bodies[h];
            let p = b.translation();
            let (s, c) = (b.rotation().angle() as f64).sin_cos();
            [p.x as f64 + c * local.0 - s * local.1, p.y as f64 + s * local.0 + c * local.1]
        };
        let r = &self.robot;
        let m = &self.model;
        let mut segments = Vec::with_capacity(16);
        segments.push(("torso", point(m.torso, (0.0, 0.0)), point(m.torso, (0.0, r.torso.length_m))));
        for (leg, name) in [(0usize, ["right_thigh", "right_shank", "right_foot"]), (1, ["left_thigh", "left_shank", "left_foot"])] {
            let (thigh_len, shank_len) = m.leg_lengths_m[leg];
            let b = m.legs[leg];
            segments.push((name[0], point(b.thigh, (0.0, 0.0)), point(b.thigh, (0.0, -thigh_len))));
            segments.push((name[1], point(b.shank, (0.0, 0.0)), point(b.shank, (0.0, -shank_len))));
            let h = r.foot.ankle_height_m;
            let heel = point(b.foot, (-r.foot.heel_m, -h));
            let toe = point(b.foot, (r.foot.length_m - r.foot.heel_m, -h));
            segments.push((name[2], heel, toe));
            segments.push((name[2], point(b.foot, (0.0, 0.0)), heel));
            segments.push((name[2], point(b.foot, (0.0, 0.0)), toe));
        }
        segments.push(("arm", point(m.arm, (0.0, 0.0)), point(m.arm, (0.0, -r.arm.length_m))));
        let c = &r.cart;
        let axle_y = c.wheel_radius_m - c.handle_height_m;
        let rear = (c.handle_behind_rear_axle_m, axle_y);
        let front = (c.handle_behind_rear_axle_m + c.wheelbase_m, axle_y);
        segments.push(("cart", point(m.cart, (0.0, 0.0)), point(m.cart, rear)));
        segments.push(("cart", point(m.cart, rear), point(m.cart, front)));
        segments.push(("cart", point(m.cart, (0.0, 0.0)), point(m.cart, (front.0, 0.0))));
        segments.push(("cart", point(m.cart, (front.0, 0.0)), point(m.cart, front)));
        let wheels = [0, 1].map(|i| (point(m.wheels[i], (0.0, 0.0)), c.wheel_radius_m));
        Skeleton { segments, wheels }
    }
}

impl Robot for Simulator {
    fn params(&self) -> &RobotParams {
        &self.robot
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        let torso_rad = match seed {
            Some(seed) => {
                self.rng = ChaCha8Rng::seed_from_u64(seed);
                let j = self.sim.start_posture_jitter_rad;
                if j > 0.0 {
                    self.rng.random_range(-j..=j)
                } else {
                    0.0
                }
            }
            None => 0.0,
        };
        self.rebuild(StandingPose { torso_rad });
        let readings = self.readings(0.0);
        Ok(Reset { readings, dead_time_s: 0.0 })
    }

    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        if let Some(bad) = targets.iter().position(|t| !t.is_finite()) {
            return Err(RobotError::Link(format!("joint target {bad} is not finite")));
        }
        let due = self.physics_steps + self.latency_steps;
        self.pending.push_back((due, *targets));
        self.energy_j = 0.0;
        for _ in 0..self.steps_per_control {
            self.physics_step();
            if let Some(what) = &self.diverged {
                return Err(RobotError::Diverged { time_s: self.time_s(), what: what.clone() });
            }
        }
        let energy = self.energy_j;
        Ok(self.readings(energy))
    }

    fn set_torque(&mut self, on: bool) -> Result<(), RobotError> {
        self.torque_on = on;
        Ok(())
    }
}
