//! Shared by the simulator's integration tests: the paper scenario's robot and simulator
//! parameters, and a simulator standing in it.
//!
//! `scenarios/paper.json` is a whole `biped_control::Scenario`, but this crate must not depend
//! on the control crate, so only its `robot` and `sim` sections are read (as `serde_json`
//! values) and validated here, as the CLI validates them. `scenarios/hardware.json` is an
//! overlay of the paper scenario, resolved by `biped_robot::overlay` as the CLI resolves it.

// Each test file compiles this module on its own and uses only some of it.
#![allow(dead_code)]

use biped_robot::overlay::{self, Embedded};
use biped_robot::{Check, JointTargets, Readings, Robot, RobotParams, SimParams};
use biped_sim::Simulator;
use std::path::PathBuf;

/// Every test starts from this seed unless it is testing seeds.
pub const SEED: u64 = 1;

/// `scenarios/<name>.json` of the workspace.
pub fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("{name}.json"))
}

/// A scenario file's `robot` and `sim` sections, validated.
pub fn scenario_params(name: &str) -> (RobotParams, SimParams) {
    let path = scenario_path(name);
    let paper = Embedded {
        name: "paper",
        label: "<embedded scenarios/paper.json>",
        text: include_str!("../../../../scenarios/paper.json"),
    };
    let scenario = overlay::resolve_file(&path, &[paper])
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let robot: RobotParams = serde_json::from_value(scenario["robot"].clone())
        .unwrap_or_else(|e| panic!("{name}.json robot: {e}"));
    let sim: SimParams = serde_json::from_value(scenario["sim"].clone())
        .unwrap_or_else(|e| panic!("{name}.json sim: {e}"));
    let check = Check::new(&format!("{name}.json"));
    robot
        .validate(&check.at("robot"))
        .unwrap_or_else(|e| panic!("{e}"));
    sim.validate(&check.at("sim"), robot.control_period_s, robot.pid_period_s)
        .unwrap_or_else(|e| panic!("{e}"));
    (robot, sim)
}

/// The paper scenario's `robot` and `sim` sections, validated.
pub fn paper_params() -> (RobotParams, SimParams) {
    scenario_params("paper")
}

/// The emulated hardware's (`scenarios/hardware.json`): the paper robot with every
/// imperfection switched on (encoder noise, latency, backlash, an asymmetric left leg, a
/// sprung handle).
pub fn hardware_params() -> (RobotParams, SimParams) {
    scenario_params("hardware")
}

/// The robot's mass as simulated: `RobotParams::robot_mass_kg` with the left leg's links
/// scaled by `imperfections.left_leg_mass_scale`, as the model builds them.
pub fn simulated_robot_mass_kg(robot: &RobotParams, sim: &SimParams) -> f64 {
    let leg = robot.thigh.mass_kg + robot.shank.mass_kg + robot.foot.mass_kg;
    robot.robot_mass_kg() + (sim.imperfections.left_leg_mass_scale - 1.0) * leg
}

/// A simulator of the given parameters reset with `seed`, its first readings, and the targets
/// that hold it standing.
pub fn standing_with(
    robot: RobotParams,
    sim: SimParams,
    seed: u64,
) -> (Simulator, Readings, JointTargets) {
    let mut simulator = Simulator::new(robot, sim, seed).expect("simulator builds");
    let reset = simulator.reset(Some(seed)).expect("reset");
    let standing = simulator.current_targets();
    (simulator, reset.readings, standing)
}

/// The paper robot reset with `seed`, its first readings, and its standing targets.
pub fn standing(seed: u64) -> (Simulator, Readings, JointTargets) {
    let (robot, sim) = paper_params();
    standing_with(robot, sim, seed)
}

/// Number of control periods in `seconds`.
pub fn periods(simulator: &Simulator, seconds: f64) -> usize {
    (seconds / simulator.control_period_s()).round() as usize
}
