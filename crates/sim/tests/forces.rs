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

/// Newton's check over a whole run (`Simulator::weight_balance`, `summary.json`'s
/// `weight_balance_error`): the ground's impulses on the feet and wheels equal the weight of
/// robot and cart times the time plus their change of vertical momentum, within 1 %,
/// standing and swaying. The sway moves the weight from foot to foot and the robot up and down,
/// so an impulse missed (a contact pair not summed, one substep's impulse kept) or the
/// momentum left out would show there first. The robot's own share: the hands (the cart)
/// hold up about half the arm, the feet the rest.
fn check_run_balance(name: &str, seconds: f64, sway: bool) {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let dt = sim.control_period_s();
    for k in 0..common::periods(&sim, seconds) {
        let targets = if sway {
            controllers::sway(&standing, (k + 1) as f64 * dt)
        } else {
            controllers::stand(&standing)
        };
        sim.step(&targets).unwrap();
    }
    let b = sim.weight_balance().expect("the run has steps");
    eprintln!(
        "{name}, {seconds} s: weight balance error {:.2e}, feet carry {:.4} of the robot's weight, hands {:.4}",
        b.error, b.feet_share, b.hands_share
    );
    assert!(
        b.error <= 0.01,
        "{name}: weight balance error {} over {seconds} s",
        b.error
    );
    assert!(
        b.feet_share > 0.9 && b.feet_share < 1.0,
        "{name}: the feet carry {} of the weight",
        b.feet_share
    );
    // The hands hold up about half the arms' weight (see the standing test above).
    let (robot, _) = common::paper_params();
    let half_arm_share = robot.arm.mass_kg / robot.robot_mass_kg() / 2.0;
    assert!(
        (b.hands_share - half_arm_share).abs() < 0.2 * half_arm_share,
        "{name}: the hands carry {} of the weight, half the arm's share is {half_arm_share}",
        b.hands_share
    );
}

#[test]
fn the_ground_carries_the_weight_over_a_stand() {
    check_run_balance("stand", 10.0, false);
}

#[test]
fn the_ground_carries_the_weight_over_a_sway() {
    check_run_balance("sway", 20.0, true);
}
