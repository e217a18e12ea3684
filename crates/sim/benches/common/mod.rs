//! The worlds that `benches/sim.rs` times, shared with `examples/profile.rs` (which counts
//! their instructions) so that both measure the same thing.

use biped_robot::{Check, JointTargets, Robot, RobotParams, SimParams};
use biped_sim::model::{self, Model, StandingPose};
use biped_sim::{controllers, Simulator};
use rapier2d::prelude::PhysicsWorld;

/// Physics steps per measured iteration: two simulated seconds at the 2 ms step.
pub const STEPS: u64 = 1000;

pub fn paper() -> (RobotParams, SimParams) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("paper.json")).expect("JSON");
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).expect("robot section");
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).expect("sim section");
    let check = Check::new("paper.json");
    robot.validate(&check.at("robot")).expect("valid robot");
    sim.validate(&check.at("sim"), robot.control_period_s, robot.pid_period_s)
        .expect("valid sim");
    assert_eq!(
        sim.physics_dt_s, 0.002,
        "results/BENCHMARKS.md's figures are for a 2 ms physics step"
    );
    (robot, sim)
}

/// The paper robot after a second of standing, and its standing targets.
pub fn settled() -> (Simulator, JointTargets) {
    let (robot, sim) = paper();
    let mut s = Simulator::new(robot, sim, 1).unwrap();
    s.reset(Some(1)).unwrap();
    let standing = s.current_targets();
    for _ in 0..100 {
        s.step(&controllers::stand(&standing)).unwrap();
    }
    (s, standing)
}

/// The robot of `model::build` with every leg joint locked at its standing angle (both
/// limits at 0): the same bodies, joints (with the same limit rows) and contacts as the
/// simulator's, standing still as a statue with no code of ours.
pub fn statue(robot: &RobotParams, sim: &SimParams) -> (PhysicsWorld, Model) {
    let mut locked = robot.clone();
    for joint in [&mut locked.hip, &mut locked.knee, &mut locked.ankle] {
        joint.lower_limit_rad = 0.0;
        joint.upper_limit_rad = 0.0;
    }
    let mut built = model::build(&locked, sim, StandingPose { torso_rad: 0.0 }, None);
    // Let the feet settle into contact first, as the simulator's robot has.
    for _ in 0..1000 {
        built.0.step();
    }
    built
}

pub fn assert_standing(world: &PhysicsWorld, model: &Model) {
    let torso = &world.bodies[model.torso];
    assert!(
        torso.translation().y > 0.85 && torso.rotation().angle().abs() < 0.05,
        "the statue fell"
    );
}

/// What the simulator does to rapier every physics step, with torques of no consequence:
/// reset and write a torque on each of the seven links (alternating signs of 1 mN m at step
/// `k`, so they are never zero).
pub fn write_tiny_torques(world: &mut PhysicsWorld, model: &Model, k: u64) {
    let tiny = if k.is_multiple_of(2) { 1e-3 } else { -1e-3 };
    for h in model.link_bodies() {
        let body = &mut world.bodies[h];
        body.reset_torques(false);
        body.add_torque(tiny, false);
    }
}

/// The statue with each leg joint carrying its motor's winding as a rapier joint motor, as the
/// simulator's joints do (`model::set_winding_damper`: the back-EMF's damping towards a zero
/// no-load speed, bounded by the peak current's torque), set once. Only `examples/profile.rs`
/// uses this and [`write_windings`].
#[allow(dead_code)]
pub fn statue_with_windings(robot: &RobotParams, sim: &SimParams) -> (PhysicsWorld, Model) {
    let (mut world, m) = statue(robot, sim);
    write_windings(&mut world, &m, robot, 0);
    (world, m)
}

/// Write every leg joint's winding motor, as the simulator does each physics step, with a
/// no-load speed of no consequence (alternating signs of 1 mrad/s at step `k`, so that it
/// changes at every write).
#[allow(dead_code)]
pub fn write_windings(world: &mut PhysicsWorld, model: &Model, robot: &RobotParams, k: u64) {
    let tiny = if k.is_multiple_of(2) { 1e-3 } else { -1e-3 };
    for (i, &joint) in model.leg_joints.iter().enumerate() {
        let j = robot.joint(biped_robot::joint_at(i).1);
        let damper = biped_sim::motor::WindingDamper {
            target_speed_rad_s: tiny,
            damping_nm_s_per_rad: biped_sim::motor::back_emf_damping(&j.motor),
            max_torque_nm: j.motor.gear_ratio
                * j.motor.torque_constant_nm_per_a
                * j.amplifier.peak_current_a,
        };
        model::set_winding_damper(world, joint, &damper);
    }
}
