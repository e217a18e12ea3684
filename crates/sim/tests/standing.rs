//! Standing (section 2's robot, section 4.2's failure signal): under the hold-the-standing-pose controller the paper robot stands a
//! full minute, its posture small, its body height steady and its feet where they were put;
//! with the motors switched off it falls, and the paper's failure signal (section 4.2,
//! computed from the encoders as the learner sees it) goes up when the true body crosses the
//! thresholds. A learner can only start from a robot that stands, and can only be punished
//! for falls the failure signal actually catches.

mod common;

use biped_robot::{Robot, Sensors};
use biped_sim::controllers;
use std::f64::consts::PI;

#[test]
fn stands_a_minute_still_and_upright() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let robot = sim.params().clone();
    let start = sim.ground_truth();
    let (mut min_hip_y, mut max_hip_y) = (start.hip_y_m, start.hip_y_m);
    let (mut max_posture, mut max_slide) = (0.0f64, 0.0f64);
    for _ in 0..common::periods(&sim, 60.0) {
        let readings = sim
            .step(&controllers::stand(&standing))
            .expect("no divergence");
        let sensors = Sensors::from_counts(&robot, &readings.encoder_counts);
        assert_eq!(
            sensors.failure(&robot),
            None,
            "failure while standing at t = {:.2} s: {sensors:?}",
            readings.time_s
        );
        let truth = sim.ground_truth();
        max_posture = max_posture
            .max(sensors.posture_rad.abs())
            .max(truth.posture_rad.abs());
        min_hip_y = min_hip_y.min(truth.hip_y_m);
        max_hip_y = max_hip_y.max(truth.hip_y_m);
        for leg in 0..2 {
            max_slide = max_slide.max((truth.soles[leg].x_m - start.soles[leg].x_m).abs());
        }
    }
    eprintln!(
        "standing 60 s: max |posture| {max_posture:.4} rad, hip height {min_hip_y:.4}..{max_hip_y:.4} m, max foot slide {:.2} mm",
        max_slide * 1e3
    );
    assert!(max_posture < PI / 20.0, "posture reached {max_posture} rad");
    assert!(
        max_hip_y - min_hip_y < 0.01,
        "body height varied by {} m",
        max_hip_y - min_hip_y
    );
    assert!(max_slide < 0.005, "a foot slid {} m", max_slide);
}

#[test]
fn with_the_motors_off_it_falls_and_the_failure_signal_says_when() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let robot = sim.params().clone();
    sim.set_torque(false).unwrap();
    let limits = &robot.failure;
    let (mut sensed, mut truth_crossed) = (None, None);
    for _ in 0..common::periods(&sim, 10.0) {
        let readings = sim
            .step(&controllers::stand(&standing))
            .expect("no divergence while falling");
        assert!(!readings.status.torque_on);
        assert!(
            readings.motor_current_a.iter().all(|&i| i == 0.0),
            "an open winding carries no current"
        );
        let truth = sim.ground_truth();
        if truth_crossed.is_none()
            && (truth.posture_rad.abs() > limits.max_abs_posture_rad
                || truth.hip_y_m < limits.min_body_height_m)
        {
            truth_crossed = Some(readings.time_s);
        }
        if let Some(reason) = Sensors::from_counts(&robot, &readings.encoder_counts).failure(&robot)
        {
            sensed = Some((reason, readings.time_s));
            break;
        }
    }
    let (reason, t_fail) = sensed.expect("an unpowered robot falls within 10 s");
    let t_truth = truth_crossed.expect("the true body crossed a failure threshold");
    eprintln!("motors off: failure '{}' signalled at {t_fail:.2} s; the true body crossed at {t_truth:.2} s", reason.as_str());
    // Not instantly (the robot starts upright and balanced), and not late: the encoders see
    // the crossing within a control period of when it happened (a count of error is 3 mrad,
    // a fall moves faster than that in a period).
    assert!(
        t_fail > 0.2,
        "failure at {t_fail} s is before any fall could happen"
    );
    assert!(
        (t_fail - t_truth).abs() <= 1.5 * sim.control_period_s(),
        "signalled at {t_fail} s, true crossing at {t_truth} s"
    );
}
