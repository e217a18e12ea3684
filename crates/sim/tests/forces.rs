//! Force balance while standing still: the ground's vertical forces on the two feet plus the
//! vertical force the cart exerts through the hands (`GroundTruth::hand_force_n[1]`) carry the
//! robot's weight, `RobotParams::robot_mass_kg() * g`, within 2 %. This checks the ground
//! truth's force readouts, which rapier does not hand over in newtons: the contact impulses
//! must be summed over the step's substeps and given the right sign, and the hand force must
//! be the cart's, not a stale joint impulse (the first version read a quarter of it, upside
//! down). Also: a free-rolling cart can push no steady horizontal force, so the pinned arm
//! carries no axial load and the hands hold up exactly half of the arm's own weight, which
//! checks the hand force's sign and size on its own.
//!
//! Checked on the paper scenario and on the emulated hardware's (sprung handle, heavier left
//! leg). The hardware cart's draggy axles (rapier velocity motors, which at rest hold like a
//! brake) can push back, so there only the total balance is checked, not the free cart's
//! half-arm share. Averaged over two seconds of physics steps after a second of settling: single contact
//! impulses are noisy, step to step, but every step's impulses add up to what held the body.

mod common;

use biped_robot::{Robot, RobotParams, SimParams};
use biped_sim::controllers;

/// Stand `seconds` after a second of settling, averaging every physics step's forces; check
/// the balance and print it.
fn check_balance(name: &str, robot: RobotParams, sim_params: SimParams, free_cart: bool) {
    let weight_n = common::simulated_robot_mass_kg(&robot, &sim_params) * sim_params.gravity_m_s2;
    let arm_weight_n = robot.arm.mass_kg * sim_params.gravity_m_s2;
    let (mut sim, _, standing) = common::standing_with(robot, sim_params, common::SEED);
    for _ in 0..common::periods(&sim, 1.0) {
        sim.step(&controllers::stand(&standing)).unwrap();
    }
    let steps = (2.0 / sim.sim_params().physics_dt_s).round() as usize;
    let (mut feet_n, mut hands_n, mut hands_x_n) = (0.0, 0.0, 0.0);
    for _ in 0..steps {
        sim.physics_step();
        let truth = sim.ground_truth();
        assert!(
            truth.foot_normal_force_n.iter().all(|&f| f >= 0.0),
            "the ground only pushes: {:?}",
            truth.foot_normal_force_n
        );
        feet_n += truth.foot_normal_force_n[0] + truth.foot_normal_force_n[1];
        hands_n += truth.hand_force_n[1];
        hands_x_n += truth.hand_force_n[0];
    }
    let (feet_n, hands_n, hands_x_n) = (
        feet_n / steps as f64,
        hands_n / steps as f64,
        hands_x_n / steps as f64,
    );
    eprintln!(
        "{name}, standing: weight {weight_n:.2} N, feet {feet_n:.2} N, hands {hands_n:.3} N up ({:.2} % of the weight; half the arm's weight is {:.3} N), hands {hands_x_n:.3} N forward",
        100.0 * hands_n / weight_n,
        arm_weight_n / 2.0
    );
    let total = feet_n + hands_n;
    assert!(
        (total - weight_n).abs() < 0.02 * weight_n,
        "{name}: feet {feet_n} N + hands {hands_n} N = {total} N against a weight of {weight_n} N"
    );
    if !free_cart {
        return;
    }
    assert!(
        (hands_n - arm_weight_n / 2.0).abs() < 0.1 * arm_weight_n / 2.0,
        "{name}: the hands carry {hands_n} N, half the arm's weight is {} N",
        arm_weight_n / 2.0
    );
    assert!(
        hands_x_n.abs() < 0.01 * weight_n,
        "{name}: a free cart cannot push steadily: {hands_x_n} N"
    );
}

#[test]
fn feet_and_hands_carry_the_robots_weight() {
    let (robot, sim) = common::paper_params();
    check_balance("paper", robot, sim, true);
}

/// The emulated hardware holds its hands on a sprung handle (a separate body on the cart side)
/// and has a heavier left leg: the same balance, through the other code path.
#[test]
fn the_balance_holds_on_the_emulated_hardware_too() {
    let (robot, sim) = common::hardware_params();
    assert!(
        sim.imperfections.handle_stiffness_n_per_m > 0.0
            && sim.imperfections.left_leg_mass_scale != 1.0
    );
    check_balance("hardware", robot, sim, false);
}
