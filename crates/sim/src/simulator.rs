//! The simulated robot behind the `Robot` trait: the rapier world of [`crate::model`], driven
//! by the PID loops and DC motors of [`crate::motor`], read through quantised encoders.
//!
//! One `step` is one learning control period: the targets are handed to the PID loops, which
//! run every `robot.pid_period_s`, the motors' torques are recomputed at every physics step
//! (`sim.physics_dt_s`) from the loops' voltages and the joints' speeds, and at the end the
//! eight encoders are read. Ground truth (body pose, contact forces, the force through the
//! hands, the cart) is kept apart in [`GroundTruth`], for evaluation and tests only. Contact
//! forces are the step's contact impulses (rapier sums them over its substeps) over the step;
//! the hand force is what changed the cart side's momentum beyond gravity and its wheels'
//! contacts, because rapier keeps only the last substep's joint impulses.
//!
//! The [`Ledger`] sums, since the last reset, what the amplifiers drew and the windings heated,
//! what the ground carried through the feet and the wheels (the contact impulses along the
//! ground normal, from every contact pair, every physics step) and how far the feet slid
//! while touching it (the speed of each foot contact point along the ground, weighted by the
//! point's normal impulse). With the bodies' momenta it checks Newton: over a run, the ground's
//! impulses must equal the weight times the time plus the change of the momentum along the
//! normal (`Simulator::weight_balance_error`).
//!
//! Determinism: rapier is deterministic on one thread, the world is rebuilt on every reset,
//! and every random draw (start jitter, encoder noise) comes from a ChaCha8 generator seeded
//! from the reset's seed, so the same scenario and seed give the same readings bit for bit.

use crate::ledger::{Ledger, PhysicsSummary, WeightBalance};
use crate::model::{self, Model, StandingPose};
use crate::motor::{Pid, StepDrive, WindingDamper, WindingHeat};
use biped_robot::kinematics::{angle_from_count, count_from_angle, FootPose};
use biped_robot::params::{AmplifierParams, MotorParams, RobotParams};
use biped_robot::sim_params::SimParams;
use biped_robot::{
    joint_at, JointKind, JointTargets, Readings, Reset, Robot, RobotError, Status, ENCODERS, HAND,
    LEG_JOINTS, SHOULDER,
};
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

/// The angles (rad) of the bodies the encoders and the ground truth read, for one state of the
/// world: taken with the readings at the end of a control period (an `atan2` each), and used
/// again by the ground truth and by the next physics step's PID until the world moves.
#[derive(Debug, Clone, Copy)]
struct BodyAngles {
    /// The powered bodies, in [`LegChain::bodies`] order (the torso first).
    chain: [f64; CHAIN_BODIES],
    arm: f64,
    /// The body the hand holds (the cart frame itself when the bars are rigid).
    handle: f64,
    cart: f64,
}

impl BodyAngles {
    /// The eight joint angles: each leg joint's child less its parent, the shoulder's arm
    /// less torso, the hand's handle less arm, wrapped.
    fn joint_angles_rad(&self) -> [f64; ENCODERS] {
        let mut a = [0.0; ENCODERS];
        for (angle, &(p, c)) in a.iter_mut().zip(&CHAIN_JOINTS) {
            *angle = wrap(self.chain[c] - self.chain[p]);
        }
        a[SHOULDER] = wrap(self.arm - self.chain[0]);
        a[HAND] = wrap(self.handle - self.arm);
        a
    }
}

/// The ground's impulse (normal and friction, world x and y, N s) on each foot (right, left)
/// and each wheel (rear, front) over the last physics step: read once from rapier's contacts
/// after the step, for the ledger, and kept for the ground truth's forces. Zero before the
/// first step.
#[derive(Debug, Clone, Copy, Default)]
struct StepContacts {
    feet_n_s: [[f64; 2]; 2],
    wheels_n_s: [[f64; 2]; 2],
}

/// Everything the simulator knows that a real robot's sensors do not tell: for evaluation and
/// tests only, never for the learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    /// Simulated time since the last reset, s.
    pub time_s: f64,
    /// Hip axis position in the world.
    pub hip_x_m: f64,
    /// Hip axis height in the world, m (y along the ground's normal; the flat ground is at 0).
    pub hip_y_m: f64,
    /// The torso's true angle from vertical (positive leaning back).
    pub posture_rad: f64,
    /// The eight joint angles, unquantised.
    pub joint_angles_rad: [f64; ENCODERS],
    /// Right and left sole points under the ankles, world coordinates.
    pub soles: [FootPose; 2],
    /// Vertical ground reaction on each foot over the last physics step.
    pub foot_normal_force_n: [f64; 2],
    /// Force the cart exerts on the robot through the hands over the last physics step, world x
    /// and y (positive y holds the robot up). Zero before the first step; not defined after a
    /// control period that the simulation's divergence cut short.
    pub hand_force_n: [f64; 2],
    /// Handle axis position and the cart frame's pitch.
    pub handle_x_m: f64,
    /// Handle axis height in the world, m.
    pub handle_y_m: f64,
    /// The cart frame's pitch, rad (zero while the cart stands level).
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
    /// The simulator parameters cannot be used: `imperfections.encoder_noise_counts` gives no
    /// valid normal distribution for the encoder noise.
    #[error("simulator parameters: {0}")]
    Params(String),
}

/// The seven powered bodies in the order of [`LegChain::bodies`]: torso, then thigh, shank
/// and foot of the right leg, then of the left.
const CHAIN_BODIES: usize = 7;

/// Parent and child of each leg joint as indices into [`LegChain::bodies`], in joint order
/// (right hip, knee, ankle, left hip, knee, ankle).
const CHAIN_JOINTS: [(usize, usize); LEG_JOINTS] = [(0, 1), (1, 2), (2, 3), (0, 4), (4, 5), (5, 6)];

/// The handles the physics step touches, laid out so each body is looked up once a step: the
/// seven powered bodies (read, then written), and the cart side of the hand joint (read, for
/// the hand force). Writing a body's torque marks it modified for rapier, which then
/// re-prepares its solver for the step; that is most of the simulator's cost over bare rapier
/// (results/BENCHMARKS.md), so nothing else is written.
#[derive(Debug, Clone, Copy)]
struct LegChain {
    bodies: [RigidBodyHandle; CHAIN_BODIES],
    cart: RigidBodyHandle,
    /// The sprung handle, or `None` when the hands hold the rigid cart frame itself.
    handle: Option<RigidBodyHandle>,
    wheels: [RigidBodyHandle; 2],
}

impl LegChain {
    fn of(model: &Model) -> Self {
        let chain = LegChain {
            bodies: model.link_bodies(),
            cart: model.cart,
            handle: (model.handle != model.cart).then_some(model.handle),
            wheels: model.wheels,
        };
        debug_assert!(CHAIN_JOINTS
            .iter()
            .zip(model.joint_bodies)
            .all(|(&(p, c), (hp, hc))| chain.bodies[p] == hp && chain.bodies[c] == hc));
        chain
    }
}

/// The simulated biped and cart.
pub struct Simulator {
    robot: RobotParams,
    sim: SimParams,
    world: PhysicsWorld,
    model: Model,
    chain: LegChain,
    /// Each leg joint's motor and amplifier, copied out of `robot` so the physics step
    /// indexes an array.
    motors: [MotorParams; LEG_JOINTS],
    amplifiers: [AmplifierParams; LEG_JOINTS],
    /// The amplifiers' I^2 t state and the last step's saturation (for the PID's anti-windup).
    heat: [WindingHeat; LEG_JOINTS],
    saturation: [f64; LEG_JOINTS],
    /// The winding each leg joint's rapier motor carries now (rewritten only when the drive
    /// changes it: see `crate::motor`, "Two rates"); `None` before the first step.
    dampers: [Option<WindingDamper>; LEG_JOINTS],
    ledger: Ledger,
    /// The next push of `sim.world.pushes` to apply.
    next_push: usize,
    /// The reset's seed, for the uneven ground.
    ground_seed: u64,
    /// Where the hip stood at the reset, for the distance walked.
    start_hip_x_m: f64,
    /// Momentum of the cart side before the last physics step, for the hand force.
    cart_side_momentum_before: [f64; 2],
    /// The ground's impulses over the last physics step, as the ledger took them.
    step_contacts: StepContacts,
    /// The bodies' angles, while the world stands where they were taken (`None` once it has
    /// moved).
    angles: Option<BodyAngles>,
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

/// The uneven ground of a reset seeded `seed`, if the world has one.
fn ground_heights(robot: &RobotParams, sim: &SimParams, seed: u64) -> Option<Vec<f64>> {
    let a = sim.world.ground_roughness_m;
    // Its own stream (the seed xor "ground" in ASCII), so that encoder noise and start
    // jitter draw as on flat ground.
    (a > 0.0).then(|| model::uneven_ground_heights(robot, a, seed ^ 0x6772_6f75_6e64))
}

/// An angle difference wrapped into (-pi, pi].
fn wrap(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let shifted = angle + PI;
    // `rem_euclid` is a floating-point remainder (a libm `fmod`), and gives back its argument
    // itself when that is already in [0, tau), as a joint angle nearly always is: skipped then,
    // the same value bit for bit.
    let a = if (0.0..TAU).contains(&shifted) {
        shifted
    } else {
        shifted.rem_euclid(TAU)
    } - PI;
    if a == -PI {
        PI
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
            Some(
                Normal::new(0.0, sim.imperfections.encoder_noise_counts)
                    .map_err(|e| SimError::Params(e.to_string()))?,
            )
        } else {
            None
        };
        let pose = StandingPose { torso_rad: 0.0 };
        let heights = ground_heights(&robot, &sim, seed);
        let (world, model) = model::build(&robot, &sim, pose, heights.as_deref());
        let pids = std::array::from_fn(|i| Pid::new(robot.joint(joint_at(i).1).pid.clone()));
        let motors: [MotorParams; LEG_JOINTS] =
            std::array::from_fn(|i| robot.joint(joint_at(i).1).motor.clone());
        let amplifiers = std::array::from_fn(|i| robot.joint(joint_at(i).1).amplifier.clone());
        let chain = LegChain::of(&model);
        Ok(Simulator {
            robot,
            sim,
            world,
            model,
            chain,
            motors,
            amplifiers,
            heat: [WindingHeat::default(); LEG_JOINTS],
            saturation: [0.0; LEG_JOINTS],
            dampers: [None; LEG_JOINTS],
            ledger: Ledger::default(),
            next_push: 0,
            ground_seed: seed,
            start_hip_x_m: 0.0,
            cart_side_momentum_before: [0.0; 2],
            step_contacts: StepContacts::default(),
            angles: None,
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

    /// Give up the simulator for its rapier world and the handles into it, as they are now
    /// (the user torques of the last physics step still applied). For benchmarks that step
    /// the same world without the motor code, and for diagnostics.
    pub fn into_world(self) -> (PhysicsWorld, Model) {
        (self.world, self.model)
    }

    /// The simulator settings it was built with.
    pub fn sim_params(&self) -> &SimParams {
        &self.sim
    }

    /// Simulated time since the last reset.
    pub fn time_s(&self) -> f64 {
        self.physics_steps as f64 * self.sim.physics_dt_s
    }

    fn rebuild(&mut self, pose: StandingPose) {
        let heights = ground_heights(&self.robot, &self.sim, self.ground_seed);
        let (world, model) = model::build(&self.robot, &self.sim, pose, heights.as_deref());
        self.world = world;
        self.model = model;
        self.chain = LegChain::of(&self.model);
        // Built at rest.
        self.cart_side_momentum_before = [0.0; 2];
        self.step_contacts = StepContacts::default();
        self.angles = None;
        for pid in &mut self.pids {
            pid.reset();
        }
        self.backlash = [Backlash::default(); LEG_JOINTS];
        self.heat = [WindingHeat::default(); LEG_JOINTS];
        self.saturation = [0.0; LEG_JOINTS];
        self.dampers = [None; LEG_JOINTS];
        self.ledger = Ledger::default();
        self.next_push = 0;
        self.start_hip_x_m = self.world.bodies[self.model.torso].translation().x as f64;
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

    /// The chain's angles, rad, as [`Self::chain_angles_and_speeds`] reads them.
    fn chain_angles(&self) -> [f64; CHAIN_BODIES] {
        self.chain.bodies.map(|h| self.angle(h))
    }

    /// The bodies' angles now: those taken with the last readings if the world has not moved
    /// since, else read from rapier.
    fn body_angles(&self) -> BodyAngles {
        self.angles.unwrap_or_else(|| BodyAngles {
            chain: self.chain_angles(),
            arm: self.angle(self.model.arm),
            handle: self.angle(self.model.handle),
            cart: self.angle(self.model.cart),
        })
    }

    /// The eight joint angles, unquantised.
    pub fn joint_angles_rad(&self) -> [f64; ENCODERS] {
        self.body_angles().joint_angles_rad()
    }

    /// The bodies on the cart's side of the hand joint: handle (if sprung), frame, wheels.
    fn cart_side_bodies(&self) -> impl Iterator<Item = RigidBodyHandle> {
        let c = self.chain;
        c.handle
            .into_iter()
            .chain([c.cart, c.wheels[0], c.wheels[1]])
    }

    /// Linear momentum of the cart side, world x and y.
    fn cart_side_momentum(&self) -> [f64; 2] {
        self.cart_side_bodies().fold([0.0; 2], |p, h| {
            let b = &self.world.bodies[h];
            let (m, v) = (b.mass() as f64, b.linvel());
            [p[0] + m * v.x as f64, p[1] + m * v.y as f64]
        })
    }

    /// Advance one physics step: PID (at its rate), motors, rapier, then the electrics along
    /// the step (see `crate::motor`, "Two rates").
    pub fn physics_step(&mut self) {
        self.advance(true);
    }

    /// [`Self::physics_step`]; `for_hand_force` takes the cart side's momentum before it, which
    /// only the ground truth's hand force reads, of the last physics step: `Robot::step` takes
    /// it only before a control period's last step.
    fn advance(&mut self, for_hand_force: bool) {
        self.take_due_targets();
        let dt = self.sim.physics_dt_s;
        let (angle, angvel) = self.chain_angles_and_speeds();
        if self.physics_steps.is_multiple_of(self.pid_every) {
            self.update_pids(&angle, dt);
        }
        let (drives, body_torque_nm) = self.motor_drives(&angvel, dt);
        // rapier keeps torques until reset: replace each powered body's torque with this step's.
        for (&h, &torque_nm) in self.chain.bodies.iter().zip(&body_torque_nm) {
            let b = &mut self.world.bodies[h];
            b.reset_torques(false);
            b.add_torque(torque_nm as f32, false);
        }
        self.apply_due_pushes();
        if for_hand_force {
            self.cart_side_momentum_before = self.cart_side_momentum();
        }
        self.world.step();
        self.angles = None;
        self.account_electrics(&drives, &angvel, dt);
        self.physics_steps += 1;
        self.ledger.sim_s += dt;
        self.account_contacts();
        self.note_divergence();
    }

    /// Make every delayed target whose step has come the PID loops' target.
    fn take_due_targets(&mut self) {
        while let Some(&(due, targets)) = self.pending.front() {
            if due > self.physics_steps {
                break;
            }
            self.targets_rad = targets;
            self.pending.pop_front();
        }
    }

    /// Angle (rad) and angular speed (rad/s) of every powered body, in chain order.
    fn chain_angles_and_speeds(&self) -> ([f64; CHAIN_BODIES], [f64; CHAIN_BODIES]) {
        // One read of every powered body: its angle (an atan2, so worth doing once, and not at
        // all when the readings just took it) and speed.
        let angle = match self.angles {
            Some(a) => a.chain,
            None => self.chain_angles(),
        };
        let angvel = self
            .chain
            .bodies
            .map(|h| self.world.bodies[h].angvel() as f64);
        (angle, angvel)
    }

    /// One update of every joint's PID loop from its quantised encoder reading, given the
    /// powered bodies' angles (rad) and the physics step `dt` (s).
    fn update_pids(&mut self, angle: &[f64; CHAIN_BODIES], dt: f64) {
        let cpr = self.robot.encoder_counts_per_rev;
        let pid_dt = self.pid_every as f64 * dt;
        for (i, &(p, c)) in CHAIN_JOINTS.iter().enumerate() {
            // The PID reads the joint-axle encoder, quantised like every reading.
            let axle_rad = wrap(angle[c] - angle[p]) - self.encoder_zero_rad(i);
            let measured = angle_from_count(count_from_angle(axle_rad, cpr), cpr);
            self.voltages_v[i] =
                self.pids[i].update(self.targets_rad[i], measured, pid_dt, self.saturation[i]);
        }
    }

    /// Every motor's drive for one physics step of `dt` (s) at the joints' speeds from the
    /// powered bodies' `angvel` (rad/s): each winding set into its joint's rapier motor, and
    /// the drives returned with the explicit (friction) torque on each powered body, N m.
    fn motor_drives(
        &mut self,
        angvel: &[f64; CHAIN_BODIES],
        dt: f64,
    ) -> ([StepDrive; LEG_JOINTS], [f64; CHAIN_BODIES]) {
        let backlash_rad = self.sim.imperfections.backlash_rad;
        // Net torque on each powered body: a joint's torque acts on its distal link and the
        // reaction on its proximal one.
        let mut body_torque_nm = [0.0f64; CHAIN_BODIES];
        let mut folded = false;
        let drives = std::array::from_fn(|i| {
            let (p, c) = CHAIN_JOINTS[i];
            let speed = angvel[c] - angvel[p];
            let motor = &self.motors[i];
            let limit_a = self.heat[i].current_limit_a(&self.amplifiers[i]);
            folded |= limit_a < self.amplifiers[i].peak_current_a;
            let mut drive =
                StepDrive::new(motor, self.voltages_v[i], speed, self.torque_on, limit_a);
            if crosses_backlash(
                &mut self.backlash[i],
                motor,
                &drive,
                speed,
                backlash_rad,
                dt,
            ) {
                drive = drive.decoupled();
            }
            body_torque_nm[c] += drive.friction_torque_nm;
            body_torque_nm[p] -= drive.friction_torque_nm;
            let damper = drive.damper(motor);
            if self.dampers[i] != Some(damper) {
                self.dampers[i] = Some(damper);
                model::set_winding_damper(&mut self.world, self.model.leg_joints[i], &damper);
            }
            drive
        });
        if folded {
            self.ledger.folded_back_s += dt;
        }
        (drives, body_torque_nm)
    }

    /// After rapier's step: integrate each winding's electrics along the step, its joint's
    /// speed going from `start` (the powered bodies' speeds before it, rad/s) to now, into the
    /// I^2 t state, the PID's anti-windup, the period's energy, the current readings and the
    /// ledger.
    fn account_electrics(
        &mut self,
        drives: &[StepDrive; LEG_JOINTS],
        start: &[f64; CHAIN_BODIES],
        dt: f64,
    ) {
        let mut end = [0.0f64; CHAIN_BODIES];
        for (k, &h) in self.chain.bodies.iter().enumerate() {
            end[k] = self.world.bodies[h].angvel() as f64;
        }
        let mut limited = false;
        for (i, &(p, c)) in CHAIN_JOINTS.iter().enumerate() {
            let motor = &self.motors[i];
            let e = drives[i].electrics(
                motor,
                start[c] - start[p],
                end[c] - end[p],
                dt,
                &mut self.heat[i],
            );
            limited |=
                drives[i].current_limit_a > 0.0 && e.peak_current_a >= drives[i].current_limit_a;
            self.saturation[i] = e.saturation;
            let ledger = &mut self.ledger;
            ledger.peak_current_a = ledger.peak_current_a.max(e.peak_current_a);
            ledger.current_sq_integral_a2_s[i] += e.current_sq_a2_s;
            ledger.winding_heat_j += e.current_sq_a2_s * motor.resistance_ohm;
            ledger.electrical_energy_j += e.energy_j;
            self.energy_j += e.energy_j;
            self.currents_a[i] = e.end_current_a;
        }
        if limited {
            self.ledger.current_limited_s += dt;
        }
    }

    /// Apply to the torso every push due at or before this step's start.
    fn apply_due_pushes(&mut self) {
        // A push due at or before this step's start is applied to the torso now.
        let now_s = self.time_s();
        while let Some(push) = self.sim.world.pushes.get(self.next_push) {
            if push.time_s > now_s + 1e-9 {
                break;
            }
            let torso = &mut self.world.bodies[self.chain.bodies[0]];
            torso.apply_impulse(Vector::new(push.impulse_n_s as f32, 0.0), true);
            self.next_push += 1;
            self.ledger.pushes_applied += 1;
        }
    }

    /// Record the first sign that the simulation diverged: bodies rapier quarantined, or a
    /// torso position that is not finite.
    fn note_divergence(&mut self) {
        if self.diverged.is_none() {
            if !self.world.quarantine().is_empty() {
                self.diverged = Some(format!(
                    "{} bodies quarantined by rapier (non-finite state)",
                    self.world.quarantine().bodies().len()
                ));
            } else if !self.world.bodies[self.chain.bodies[0]]
                .translation()
                .is_finite()
            {
                self.diverged = Some("torso position is not finite".to_string());
            }
        }
    }
}

/// Whether a gear with `backlash_rad` of free play is crossing its gap this step of `dt` (s)
/// (after the motor's torque changed sign), when the motor turns its rotor alone and drives
/// nothing. `b` is the joint's backlash state; `speed` the joint's at the step's start.
fn crosses_backlash(
    b: &mut Backlash,
    motor: &MotorParams,
    drive: &StepDrive,
    speed: f64,
    backlash_rad: f64,
    dt: f64,
) -> bool {
    if backlash_rad <= 0.0 {
        return false;
    }
    // The motor's own drive at the step's start, friction aside: it alone crosses the gap.
    let drive_nm =
        motor.gear_ratio * motor.torque_constant_nm_per_a * drive.current_at(motor, speed);
    let sign = drive_nm.signum();
    if drive_nm.abs() > 1e-9 && sign != b.engaged_sign {
        b.gap_left_rad = if b.engaged_sign == 0.0 {
            backlash_rad / 2.0
        } else {
            backlash_rad
        };
        b.engaged_sign = sign;
        b.rotor_speed_rad_s = 0.0;
    }
    if b.gap_left_rad <= 0.0 {
        return false;
    }
    let reflected = (motor.rotor_inertia_kg_m2 * motor.gear_ratio.powi(2)).max(1e-9);
    b.rotor_speed_rad_s += drive_nm / reflected * dt;
    b.gap_left_rad -= b.rotor_speed_rad_s.abs() * dt;
    true
}

impl Simulator {
    /// The angle at which encoder `i` reads zero: the ankles' calibration error
    /// (`imperfections.ankle_encoder_zero_rad`), 0 for every other encoder.
    fn encoder_zero_rad(&self, i: usize) -> f64 {
        if i < LEG_JOINTS && joint_at(i).1 == JointKind::Ankle {
            self.sim.imperfections.ankle_encoder_zero_rad
        } else {
            0.0
        }
    }

    /// What the sensors read now: quantised (and, with imperfections, noisy) encoders.
    fn readings(&mut self, energy_j: f64) -> Readings {
        let cpr = self.robot.encoder_counts_per_rev;
        let body_angles = self.body_angles();
        self.angles = Some(body_angles);
        let angles = body_angles.joint_angles_rad();
        let mut counts = [0i32; ENCODERS];
        for (i, (count, angle)) in counts.iter_mut().zip(angles).enumerate() {
            *count = count_from_angle(angle - self.encoder_zero_rad(i), cpr);
            if let Some(noise) = &self.noise {
                *count += noise.sample(&mut self.rng).round() as i32;
            }
        }
        Readings {
            time_s: self.time_s(),
            encoder_counts: counts,
            motor_current_a: self.currents_a,
            energy_j,
            status: Status {
                torque_on: self.torque_on,
                ..Status::default()
            },
        }
    }

    /// The joint targets that hold the robot as it was built by the last reset.
    pub fn current_targets(&self) -> JointTargets {
        self.targets_rad
    }

    /// The ground's impulse on a collider over the last physics step (normal and friction),
    /// world x and y, summed over every ground collider it touches. With `slip`, also the
    /// speed along the ground of its contact points (its body's velocity at each point),
    /// averaged with the points' normal impulses as weights.
    fn ground_impulse_on(&self, collider: ColliderHandle, slip: bool) -> ([f64; 2], f64) {
        let mut impulse = [0.0f64; 2];
        let (mut slip_weighted, mut normal_total) = (0.0, 0.0);
        // The collider and its body, looked up once (for the slip), not at every point.
        let own = slip.then(|| {
            let own = &self.world.colliders[collider];
            (own, own.parent().map(|b| &self.world.bodies[b]))
        });
        for &ground in &self.model.ground_colliders {
            let Some(pair) = self.world.narrow_phase.contact_pair(collider, ground) else {
                continue;
            };
            let first = pair.collider1 == collider;
            let sign = if first { 1.0 } else { -1.0 };
            for manifold in pair.solver_manifolds() {
                // rapier's convention (contact_with_coulomb_friction.rs): the force on
                // collider1 is along -normal times the normal impulse, plus the friction impulse
                // along the tangent (-normal)^perp = (normal.y, -normal.x). The impulses are
                // summed over the step's substeps.
                let n = manifold.data.normal;
                let (nx, ny) = (n.x as f64, n.y as f64);
                for point in &manifold.points {
                    let (i_n, i_t) = (
                        point.data.impulse as f64,
                        point.data.tangent_impulse.x as f64,
                    );
                    impulse[0] += sign * (-nx * i_n + ny * i_t);
                    impulse[1] += sign * (-ny * i_n - nx * i_t);
                    if let Some((own, Some(body))) = own.filter(|_| i_n > 0.0) {
                        let local = if first {
                            point.local_p1
                        } else {
                            point.local_p2
                        };
                        let vel = body.velocity_at_point(own.position().transform_point(local));
                        let along = (vel.x as f64) * ny - (vel.y as f64) * nx;
                        slip_weighted += i_n * along.abs();
                        normal_total += i_n;
                    }
                }
            }
        }
        let speed = if normal_total > 0.0 {
            slip_weighted / normal_total
        } else {
            0.0
        };
        (impulse, speed)
    }

    /// The force of an impulse over the last physics step, world x and y.
    fn force_over_step(&self, impulse_n_s: [f64; 2]) -> [f64; 2] {
        let dt = self.sim.physics_dt_s;
        [impulse_n_s[0] / dt, impulse_n_s[1] / dt]
    }

    /// The ground's force along its normal (world y) on the rear and the front wheel over the
    /// last physics step, N: ground truth, for evaluation and tests (the weight the cart's
    /// wheels carry; `GroundTruth::foot_normal_force_n` is the feet's).
    pub fn wheel_normal_forces_n(&self) -> [f64; 2] {
        self.step_contacts
            .wheels_n_s
            .map(|impulse| self.force_over_step(impulse)[1])
    }

    /// Read the last physics step's ground contacts, for the ground truth, and add them to the
    /// ledger.
    fn account_contacts(&mut self) {
        let dt = self.sim.physics_dt_s;
        for leg in 0..2 {
            let (impulse, slip_speed) =
                self.ground_impulse_on(self.model.legs[leg].foot_collider, true);
            self.step_contacts.feet_n_s[leg] = impulse;
            self.ledger.feet_normal_impulse_n_s[leg] += impulse[1];
            self.ledger.foot_slip_m += slip_speed * dt;
        }
        for (wheel, collider) in self.model.wheel_colliders.into_iter().enumerate() {
            let impulse = self.ground_impulse_on(collider, false).0;
            self.step_contacts.wheels_n_s[wheel] = impulse;
            self.ledger.wheels_normal_impulse_n_s += impulse[1];
        }
    }

    /// What the ledger has summed since the last reset.
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// The energy and force figures since the last reset (see `PhysicsSummary`).
    pub fn physics_summary(&self) -> PhysicsSummary {
        let bodies = &self.world.bodies;
        let m = &self.model;
        let robot_mass: f64 = m
            .link_bodies()
            .into_iter()
            .chain([m.arm])
            .map(|h| bodies[h].mass() as f64)
            .sum();
        let distance = bodies[m.torso].translation().x as f64 - self.start_hip_x_m;
        let limit = self
            .amplifiers
            .iter()
            .map(|a| a.peak_current_a)
            .fold(0.0, f64::max);
        PhysicsSummary::new(
            &self.ledger,
            self.weight_balance(),
            robot_mass * self.sim.gravity_m_s2,
            distance,
            limit,
        )
    }

    /// Momentum along the ground normal (world y) of the robot's bodies and of the cart's.
    fn normal_momenta(&self) -> (f64, f64) {
        let m = &self.model;
        let robot = m.link_bodies().into_iter().chain([m.arm]);
        let of = |h: RigidBodyHandle| {
            let b = &self.world.bodies[h];
            b.mass() as f64 * b.linvel().y as f64
        };
        let robot_p: f64 = robot.map(of).sum();
        let cart_p: f64 = self.cart_side_bodies().map(of).sum();
        (robot_p, cart_p)
    }

    /// Newton's check on the ledger (see `WeightBalance`): the robot and cart started at rest
    /// (every reset builds them so), so the change of momentum is the momentum now. `None`
    /// before the first step.
    pub fn weight_balance(&self) -> Option<WeightBalance> {
        let l = &self.ledger;
        if l.sim_s <= 0.0 {
            return None;
        }
        let bodies = &self.world.bodies;
        let m = &self.model;
        let robot_mass: f64 = m
            .link_bodies()
            .into_iter()
            .chain([m.arm])
            .map(|h| bodies[h].mass() as f64)
            .sum();
        let cart_mass: f64 = self
            .cart_side_bodies()
            .map(|h| bodies[h].mass() as f64)
            .sum();
        let g_normal = self.sim.gravity_m_s2 * self.sim.world.slope_rad().cos();
        let (robot_p, cart_p) = self.normal_momenta();
        let ground = l.feet_normal_impulse_n_s[0]
            + l.feet_normal_impulse_n_s[1]
            + l.wheels_normal_impulse_n_s;
        let weight_time = (robot_mass + cart_mass) * g_normal * l.sim_s;
        let robot_weight_time = robot_mass * g_normal * l.sim_s;
        let feet = l.feet_normal_impulse_n_s[0] + l.feet_normal_impulse_n_s[1];
        // The robot's own balance: feet + hands - weight x time = its momentum now.
        let hands = robot_p + robot_weight_time - feet;
        Some(WeightBalance {
            error: (ground - (weight_time + robot_p + cart_p)).abs() / weight_time,
            feet_share: feet / robot_weight_time,
            hands_share: hands / robot_weight_time,
        })
    }

    /// Ground truth now, for evaluation and tests only.
    pub fn ground_truth(&self) -> GroundTruth {
        let bodies = &self.world.bodies;
        let torso = &bodies[self.model.torso];
        let hip = torso.translation();
        let angles = self.body_angles();
        let dt = self.sim.physics_dt_s;
        let soles = [0, 1].map(|leg| {
            let foot = &bodies[self.model.legs[leg].foot];
            let p = foot.translation();
            model::sole_point(
                &self.robot,
                p.x as f64,
                p.y as f64,
                foot.rotation().angle() as f64,
            )
        });
        let foot_normal_force_n = self
            .step_contacts
            .feet_n_s
            .map(|impulse| self.force_over_step(impulse)[1]);
        // The force through the hands, from the cart side's momentum over the last physics
        // step: what changed it beyond gravity and the wheels' ground contacts came through
        // the hand joint, and the robot feels the opposite. (The joint's own `impulses` do not
        // give it directly: rapier 0.36 keeps only the last of its substeps' impulses, along
        // rows it has orthogonalised, so they read a quarter of the force, and with the wrong
        // sign as this code first used them.)
        let hand_force_n = if self.physics_steps == 0 {
            [0.0; 2]
        } else {
            let now = self.cart_side_momentum();
            let before = self.cart_side_momentum_before;
            let wheels_n = self
                .step_contacts
                .wheels_n_s
                .map(|impulse| self.force_over_step(impulse));
            let wheels_n = [
                wheels_n[0][0] + wheels_n[1][0],
                wheels_n[0][1] + wheels_n[1][1],
            ];
            // rapier's own masses (it sets them on the first step), as its momentum used.
            let mass_kg: f64 = self
                .cart_side_bodies()
                .map(|h| bodies[h].mass() as f64)
                .sum();
            let gravity_n = -mass_kg * self.sim.gravity_m_s2;
            let on_cart = [
                (now[0] - before[0]) / dt - wheels_n[0],
                (now[1] - before[1]) / dt - gravity_n - wheels_n[1],
            ];
            [-on_cart[0], -on_cart[1]]
        };
        let handle = bodies[self.model.handle].translation();
        GroundTruth {
            time_s: self.time_s(),
            hip_x_m: hip.x as f64,
            hip_y_m: hip.y as f64,
            posture_rad: angles.chain[0],
            joint_angles_rad: angles.joint_angles_rad(),
            soles,
            foot_normal_force_n,
            hand_force_n,
            handle_x_m: handle.x as f64,
            handle_y_m: handle.y as f64,
            cart_pitch_rad: angles.cart,
        }
    }

    /// The robot and cart as line segments, for stick-figure pictures.
    pub fn skeleton(&self) -> Skeleton {
        let bodies = &self.world.bodies;
        let point = |h: RigidBodyHandle, local: (f64, f64)| {
            let b = &bodies[h];
            let p = b.translation();
            let (s, c) = (b.rotation().angle() as f64).sin_cos();
            [
                p.x as f64 + c * local.0 - s * local.1,
                p.y as f64 + s * local.0 + c * local.1,
            ]
        };
        let r = &self.robot;
        let m = &self.model;
        let mut segments = Vec::with_capacity(16);
        segments.push((
            "torso",
            point(m.torso, (0.0, 0.0)),
            point(m.torso, (0.0, r.torso.length_m)),
        ));
        for (leg, name) in [
            (0usize, ["right_thigh", "right_shank", "right_foot"]),
            (1, ["left_thigh", "left_shank", "left_foot"]),
        ] {
            let (thigh_len, shank_len) = m.leg_lengths_m[leg];
            let b = m.legs[leg];
            segments.push((
                name[0],
                point(b.thigh, (0.0, 0.0)),
                point(b.thigh, (0.0, -thigh_len)),
            ));
            segments.push((
                name[1],
                point(b.shank, (0.0, 0.0)),
                point(b.shank, (0.0, -shank_len)),
            ));
            let h = r.foot.ankle_height_m;
            let heel = point(b.foot, (-r.foot.heel_m, -h));
            let toe = point(b.foot, (r.foot.length_m - r.foot.heel_m, -h));
            segments.push((name[2], heel, toe));
            segments.push((name[2], point(b.foot, (0.0, 0.0)), heel));
            segments.push((name[2], point(b.foot, (0.0, 0.0)), toe));
        }
        segments.push((
            "arm",
            point(m.arm, (0.0, 0.0)),
            point(m.arm, (0.0, -r.arm.length_m)),
        ));
        let c = &r.cart;
        let axle_y = c.wheel_radius_m - c.handle_height_m;
        let rear = (c.handle_behind_rear_axle_m, axle_y);
        let front = (c.handle_behind_rear_axle_m + c.wheelbase_m, axle_y);
        segments.push(("cart", point(m.cart, (0.0, 0.0)), point(m.cart, rear)));
        segments.push(("cart", point(m.cart, rear), point(m.cart, front)));
        segments.push((
            "cart",
            point(m.cart, (0.0, 0.0)),
            point(m.cart, (front.0, 0.0)),
        ));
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
                self.ground_seed = seed;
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
        Ok(Reset {
            readings,
            dead_time_s: 0.0,
        })
    }

    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        if let Some(bad) = targets.iter().position(|t| !t.is_finite()) {
            return Err(RobotError::Link(format!(
                "joint target {bad} is not finite"
            )));
        }
        let due = self.physics_steps + self.latency_steps;
        self.pending.push_back((due, *targets));
        self.energy_j = 0.0;
        for k in 0..self.steps_per_control {
            self.advance(k + 1 == self.steps_per_control);
            if let Some(what) = &self.diverged {
                return Err(RobotError::Diverged {
                    time_s: self.time_s(),
                    what: what.clone(),
                });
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

#[cfg(test)]
mod tests {
    use super::wrap;
    use std::f64::consts::{PI, TAU};

    /// `wrap` as it was written first, with the remainder always taken.
    fn wrap_by_remainder(angle: f64) -> f64 {
        let a = (angle + PI).rem_euclid(TAU) - PI;
        if a == -PI {
            PI
        } else {
            a
        }
    }

    #[test]
    fn wrap_gives_the_remainders_value_bit_for_bit() {
        let mut angles = vec![
            0.0,
            -0.0,
            PI,
            -PI,
            TAU,
            -TAU,
            PI - 1e-15,
            -PI + 1e-15,
            TAU - PI - 1e-16,
            3.0 * PI,
            -3.0 * PI,
            f64::NAN,
            f64::INFINITY,
            1e300,
        ];
        // A spread of joint-angle differences, in range and out of it.
        angles.extend((-40_000..=40_000).map(|k| k as f64 * 3.1e-4 + 1.7e-9));
        for a in angles {
            let (fast, slow) = (wrap(a), wrap_by_remainder(a));
            assert!(
                fast.to_bits() == slow.to_bits() || (fast.is_nan() && slow.is_nan()),
                "wrap({a:e}) = {fast:e}, the remainder gives {slow:e}"
            );
        }
    }
}
