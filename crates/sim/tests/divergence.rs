//! Non-finite physics is reported, not panicked on: a deliberately broken configuration makes
//! rapier's state non-finite (rapier quarantines such bodies rather than failing), and `step`
//! must then return `RobotError::Diverged` naming the time, on that step and every step after,
//! while the simulator's other accessors still answer. A long learning run must be able to
//! count such an episode as a failure with reason `nan` and carry on after a reset.
//!
//! The broken configurations bypass validation on purpose (`Simulator::new` trusts its
//! caller): a motor whose torque constant is not a number, so that the winding's no-load
//! speed handed to rapier is not one, and a gravity that is not a number.

mod common;

use biped_robot::{JointTargets, Robot, RobotError, RobotParams, SimParams};
use biped_sim::{controllers, Simulator};

/// Step until `step` reports a divergence (at most 10 control periods); its time.
fn first_divergence(sim: &mut Simulator, standing: &JointTargets) -> Option<f64> {
    for _ in 0..10 {
        match sim.step(&controllers::stand(standing)) {
            Err(RobotError::Diverged { time_s, what }) => {
                assert!(
                    what.contains("quarantined") || what.contains("not finite"),
                    "says what happened: {what}"
                );
                return Some(time_s);
            }
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => {}
        }
    }
    None
}

/// A simulator of these parameters diverges; the time it did.
fn diverges(robot: RobotParams, sim: SimParams) -> f64 {
    let (mut sim, _, standing) = common::standing_with(robot, sim, common::SEED);
    let time_s = first_divergence(&mut sim, &standing)
        .expect("the broken simulator diverges within 10 control periods");
    // Stays an error, and what is left of the state can still be read without a panic.
    assert!(
        matches!(sim.step(&standing), Err(RobotError::Diverged { .. })),
        "a diverged simulator keeps saying so"
    );
    let _ = (sim.ground_truth(), sim.skeleton(), sim.joint_angles_rad());
    // A reset starts a new episode from scratch: time from zero, and (the configuration
    // being still broken) a fresh divergence at the same time, not a stale verdict.
    sim.reset(Some(common::SEED)).unwrap();
    assert_eq!(sim.time_s(), 0.0);
    assert_eq!(
        first_divergence(&mut sim, &standing),
        Some(time_s),
        "the reset episode diverges as the first did"
    );
    time_s
}

#[test]
fn a_nan_torque_constant_diverges_into_an_error() {
    let (mut robot, sim) = common::paper_params();
    robot.knee.motor.torque_constant_nm_per_a = f64::NAN;
    let t = diverges(robot, sim);
    assert!(
        t <= 0.02,
        "a NaN motor on the first physics step: diverged at {t} s"
    );
}

#[test]
fn a_nan_gravity_diverges_into_an_error() {
    let (robot, mut sim) = common::paper_params();
    sim.gravity_m_s2 = f64::NAN;
    diverges(robot, sim);
}

#[test]
fn non_finite_targets_are_refused() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let mut targets = standing;
    targets[4] = f64::NAN;
    assert!(matches!(sim.step(&targets), Err(RobotError::Link(_))));
    // Refused before anything moved: the simulator carries on.
    assert_eq!(sim.time_s(), 0.0);
    sim.step(&standing).expect("good targets still work");
}
