//! Encoder kinematics against ground truth, while swaying: the posture, body height, the hip's
//! offset from the handle and both feet relative to the hip that `Sensors::from_counts`
//! computes from the eight encoders (as the paper's robot does, section 2) match the
//! simulator's true bodies within what the encoders' resolution allows. The learner sees the
//! robot only through these numbers, so they must be the robot's, not merely consistent.
//!
//! The tolerances, derived rather than tuned. One count is r = 2 pi / 2000 = 3.14 mrad and a
//! reading is the nearest count, so each encoder angle is off by at most r/2. The kinematics
//! also assume the cart level with its handle at its nominal height; the model's cart pitches
//! and sinks a little on its soft wheel contacts, so the measured pitch p and handle height
//! error dh (ground truth) are added where they enter. A link's absolute angle error d moves
//! its far end by at most L d in x and in y, so:
//! - posture = -(hand + shoulder): two half counts, r (3.14 mrad), plus p;
//! - arm angle (from the hand encoder) off by r/2 + p, torso by r + p: the hip's height and
//!   its offset from the handle are off by at most 0.55 (r/2 + p) + 0.5 (r + p) (2.43 mm at
//!   p = 0), plus dh for the height;
//! - a foot relative to the hip: thigh off by r + r/2 (posture and hip encoder), shank by 2 r,
//!   foot by 2.5 r: 0.4 (1.5 r) + 0.4 (2 r) + 0.06 (2.5 r) = 4.87 mm, plus 0.86 p; its pitch by
//!   2.5 r + p.
//!
//! The test checks that the cart stays close enough to level for these to be meaningful.

mod common;

use biped_robot::{Robot, Sensors};
use biped_sim::controllers;

#[test]
fn encoder_kinematics_match_the_true_bodies_while_swaying() {
    let (mut sim, _, standing) = common::standing(common::SEED);
    let robot = sim.params().clone();
    let r = robot.encoder_resolution_rad();
    let (arm_m, torso_m) = (robot.arm.length_m, robot.torso.length_m);
    let (thigh_m, shank_m, ankle_m) = (
        robot.thigh.length_m,
        robot.shank.length_m,
        robot.foot.ankle_height_m,
    );
    // f32 body poses in rapier: angles and positions carry rounding of this order.
    let rounding = 1e-5;
    let mut worst = [0.0f64; 5]; // posture, height, hip offset, foot position, foot pitch: error / tolerance
    let (mut max_pitch, mut max_dh, mut posture_range) =
        (0.0f64, 0.0f64, (f64::INFINITY, f64::NEG_INFINITY));
    for k in 0..common::periods(&sim, 20.0) {
        let t = (k + 1) as f64 * sim.control_period_s();
        let readings = sim.step(&controllers::sway(&standing, t)).unwrap();
        let s = Sensors::from_counts(&robot, &readings.encoder_counts);
        let truth = sim.ground_truth();
        assert_eq!(
            s.failure(&robot),
            None,
            "the sway is survivable (t = {t:.2} s)"
        );
        let p = truth.cart_pitch_rad.abs();
        let dh = (truth.handle_y_m - robot.cart.handle_height_m).abs();
        max_pitch = max_pitch.max(p);
        max_dh = max_dh.max(dh);
        posture_range = (
            posture_range.0.min(truth.posture_rad),
            posture_range.1.max(truth.posture_rad),
        );

        let posture_tol = r + p + rounding;
        let body_tol = arm_m * (r / 2.0 + p) + torso_m * (r + p) + rounding;
        let foot_tol = thigh_m * 1.5 * r
            + shank_m * 2.0 * r
            + ankle_m * 2.5 * r
            + (thigh_m + shank_m + ankle_m) * p
            + rounding;
        let pitch_tol = 2.5 * r + p + rounding;
        let mut check = |slot: usize, what: &str, error: f64, tol: f64| {
            assert!(
                error <= tol,
                "t = {t:.2} s: {what} off by {error:.6}, tolerance {tol:.6}"
            );
            worst[slot] = worst[slot].max(error / tol);
        };
        check(
            0,
            "posture (rad)",
            (s.posture_rad - truth.posture_rad).abs(),
            posture_tol,
        );
        check(
            1,
            "body height (m)",
            (s.body_height_m - truth.hip_y_m).abs(),
            body_tol + dh,
        );
        check(
            2,
            "hip behind handle (m)",
            (s.hip_behind_handle_m - (truth.hip_x_m - truth.handle_x_m)).abs(),
            body_tol,
        );
        for leg in 0..2 {
            let (foot, sole) = (s.feet[leg], truth.soles[leg]);
            check(
                3,
                "foot x from hip (m)",
                (foot.x_m - (sole.x_m - truth.hip_x_m)).abs(),
                foot_tol,
            );
            check(
                3,
                "foot y from hip (m)",
                ((foot.y_m - s.body_height_m) - (sole.y_m - truth.hip_y_m)).abs(),
                foot_tol,
            );
            check(
                4,
                "foot pitch (rad)",
                (foot.pitch_rad - sole.pitch_rad).abs(),
                pitch_tol,
            );
        }
    }
    eprintln!(
        "sway 20 s: worst error / tolerance: posture {:.2}, height {:.2}, hip offset {:.2}, feet {:.2}, foot pitch {:.2}; \
         cart pitch up to {max_pitch:.2e} rad, handle height off by up to {:.2} mm; posture {:.3}..{:.3} rad",
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4],
        max_dh * 1e3,
        posture_range.0,
        posture_range.1
    );
    // The cart assumption holds well enough that the encoder resolution dominates.
    assert!(
        max_pitch < r,
        "the cart pitched {max_pitch} rad, more than a count"
    );
    assert!(max_dh < 0.005, "the handle moved {max_dh} m off its height");
    // The sway really moved the body, so the comparison covered more than one pose.
    assert!(
        posture_range.1 - posture_range.0 > 0.05,
        "posture barely moved: {posture_range:?}"
    );
}
