//! The encoders and the knee stop, as section 2 and 4.3 describe them: the eight readings are
//! whole counts of a 2000-count encoder, each the nearest count to the true joint angle, and
//! the angles the kinematics compute with are exactly count * 2 pi / 2000; the knee's
//! mechanical stop holds (the knee angle never above 0 by more than 0.01 rad) even when the
//! knees are commanded to +0.5 rad, standing and while moving into the stop. The learner's
//! state is built from these readings, and the paper's walking relies on the stop.

mod common;

use biped_robot::{joint_index, JointKind, Leg, Robot, Sensors, LEG_JOINTS};
use biped_sim::{controllers, Simulator};
use std::f64::consts::TAU;

/// How far past the stop the knee may go: rapier's joint limit is a soft constraint solved
/// with the rest, so it gives a little under load.
const KNEE_STOP_SLACK_RAD: f64 = 0.01;

#[test]
fn readings_are_the_nearest_whole_counts_and_the_kinematics_use_count_times_resolution() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let robot = sim.params().clone();
    let resolution = TAU / robot.encoder_counts_per_rev as f64;
    assert_eq!(
        robot.encoder_counts_per_rev, 2000,
        "section 2: 2000 counts per revolution"
    );
    let mut counts_seen = [
        std::collections::BTreeSet::new(),
        std::collections::BTreeSet::new(),
    ];
    for k in 0..common::periods(&sim, 8.0) {
        let t = (k + 1) as f64 * sim.control_period_s();
        let readings = sim.step(&controllers::sway(&standing, t)).unwrap();
        let exact = sim.joint_angles_rad();
        let sensors = Sensors::from_counts(&robot, &readings.encoder_counts);
        for (i, (&count, &angle)) in readings.encoder_counts.iter().zip(&exact).enumerate() {
            // Nearest count: within half a count of the true angle (plus f32 rounding of
            // the body angles it was computed from).
            let off = (count as f64 * resolution - angle).abs();
            assert!(
                off <= 0.5 * resolution + 1e-6,
                "encoder {i}: count {count} is {off} rad from the angle {angle}"
            );
            if i < LEG_JOINTS {
                // The kinematics' joint angle is the count times the resolution.
                let in_counts = sensors.joints_rad[i] / resolution;
                assert!(
                    (in_counts - count as f64).abs() < 1e-9,
                    "joint {i}: {} rad is {in_counts} counts, read {count}",
                    sensors.joints_rad[i]
                );
            }
        }
        counts_seen[0].insert(readings.encoder_counts[joint_index(Leg::Right, JointKind::Knee)]);
        counts_seen[1].insert(readings.encoder_counts[biped_robot::HAND]);
    }
    // The sway moves the joints through many counts (the knee over 0.4 rad, 127 counts; the
    // hand as the body rises and sinks 16 mm), so the test saw real quantisation.
    let distinct = counts_seen.map(|s| s.len());
    assert!(
        distinct[0] > 100 && distinct[1] > 10,
        "too few distinct counts (knee, hand): {distinct:?}"
    );
}

/// Both knee angles, exact, and the worst so far.
fn knee_angles(sim: &Simulator, worst: &mut f64) -> [f64; 2] {
    let a = sim.joint_angles_rad();
    let knees = Leg::BOTH.map(|leg| a[joint_index(leg, JointKind::Knee)]);
    *worst = worst.max(knees[0]).max(knees[1]);
    knees
}

#[test]
fn the_knee_stop_holds_when_standing_commanded_past_it() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let mut targets = standing;
    for leg in Leg::BOTH {
        targets[joint_index(leg, JointKind::Knee)] = 0.5;
    }
    // One control period hands the targets to the PID loops; then every physics step is
    // checked, so no overshoot between readings goes unseen.
    sim.step(&targets).unwrap();
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..(3.0 / sim.sim_params().physics_dt_s) as usize {
        sim.physics_step();
        knee_angles(&sim, &mut worst);
    }
    eprintln!("standing, knees commanded +0.5 rad: knee angle at most {worst:+.5} rad");
    assert!(
        worst <= KNEE_STOP_SLACK_RAD,
        "the knee passed its stop: {worst} rad"
    );
    // The motors really push into the stop (the test would be empty otherwise).
    let readings = sim.step(&targets).unwrap();
    let knee_current = readings.motor_current_a[joint_index(Leg::Right, JointKind::Knee)];
    assert!(
        knee_current > 1.0,
        "the knee motor pushes into the stop: {knee_current} A"
    );
}

#[test]
fn the_knee_stop_holds_when_swaying_into_it() {
    // A control period of one physics step, so every physics step's knee angle is checked.
    let (mut robot, sim_params) = common::paper_params();
    robot.control_period_s = sim_params.physics_dt_s;
    let (mut sim, _, standing) = common::standing_with(robot, sim_params, common::SEED);
    let mut worst = f64::NEG_INFINITY;
    let mut deepest = 0.0f64;
    for k in 0..common::periods(&sim, 10.0) {
        let t = (k + 1) as f64 * sim.control_period_s();
        // A squat whose knee command swings from -0.7 rad to +0.3 rad, past the stop for a
        // third of each cycle, so the knee runs into the stop at speed; hip and ankle follow
        // the part of the bend the stop allows, keeping the torso upright.
        let knee_command = -0.2 + 0.5 * (TAU * controllers::SWAY_SQUAT_HZ * t).sin();
        let bend = -knee_command.min(0.0);
        let mut targets = standing;
        for leg in Leg::BOTH {
            targets[joint_index(leg, JointKind::Hip)] += bend / 2.0;
            targets[joint_index(leg, JointKind::Knee)] = knee_command;
            targets[joint_index(leg, JointKind::Ankle)] += bend / 2.0;
        }
        sim.step(&targets).unwrap();
        let knees = knee_angles(&sim, &mut worst);
        deepest = deepest.min(knees[0]);
    }
    eprintln!(
        "swaying into the stop: knee angle at most {worst:+.5} rad, deepest {deepest:.3} rad"
    );
    assert!(
        worst <= KNEE_STOP_SLACK_RAD,
        "the knee passed its stop: {worst} rad"
    );
    assert!(
        deepest < -0.5,
        "the knees really moved: deepest {deepest} rad"
    );
}

#[test]
fn an_ankle_zero_error_offsets_the_ankle_readings_and_the_held_ankle_angle_and_nothing_else() {
    let zero_rad = 0.02;
    let (robot, mut sim_params) = common::paper_params();
    sim_params.imperfections.ankle_encoder_zero_rad = zero_rad;
    let (mut sim, _, standing) = common::standing_with(robot.clone(), sim_params, common::SEED);
    let resolution = TAU / robot.encoder_counts_per_rev as f64;
    let mut readings = sim.step(&standing).unwrap();
    for _ in 0..common::periods(&sim, 2.0) {
        readings = sim.step(&standing).unwrap();
    }
    let exact = sim.joint_angles_rad();
    for (i, (&count, &angle)) in readings.encoder_counts.iter().zip(&exact).enumerate() {
        let ankle = i < LEG_JOINTS && biped_robot::joint_at(i).1 == JointKind::Ankle;
        let expected_rad = if ankle { angle - zero_rad } else { angle };
        let off = (count as f64 * resolution - expected_rad).abs();
        assert!(
            off <= 0.5 * resolution + 1e-6,
            "encoder {i}: count {count} is {off} rad from {expected_rad} (ankle: {ankle})"
        );
    }
    // The PID holds what its encoder reads at the command, so each ankle stands `zero_rad`
    // away from the standing command (within a few counts of servo error under load).
    for leg in Leg::BOTH {
        let j = joint_index(leg, JointKind::Ankle);
        let held_rad = exact[j] - standing[j];
        assert!(
            (held_rad - zero_rad).abs() < 4.0 * resolution,
            "{leg:?} ankle held {held_rad} rad from its command, expected about {zero_rad}"
        );
    }
}
