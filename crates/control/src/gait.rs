//! The ideal gait the CPG is pre-trained on (section 4.1, Figure 11).
//!
//! "The x position of each foot changes linearly back and forth, and the y position is zero
//! during half of the walking period and goes up then down during the other half. Right and
//! left feet positions are always in quadrature." Relative to the hip, each foot's x is a
//! triangle wave of amplitude S/2: during the support half it moves back from +S/2 to -S/2
//! (the body passes over it), during the swing half forward again; y is zero in support and
//! a half-sine up to the step height H in swing.
//!
//! Interpretation of "in quadrature": the two feet are half a period apart (anti-phase), not a
//! quarter. A quarter-period shift would have both feet in the air for a quarter of every
//! period, which a walking (not running) gait cannot do; half a period gives the alternation
//! of support legs that Figures 15-18 show.
//!
//! Phase convention: phase 0 is the right foot's touch-down at +S/2; the right foot supports
//! over phases [0, 0.5) and swings over [0.5, 1); the left foot is half a period behind.
//!
//! The constant body height is "chosen so that the leg is completely extended at the end of
//! each step": the hip is at ankle height plus sqrt(L^2 - (S/2)^2) for leg length L. Joint
//! angles follow by the shared inverse kinematics with the foot flat and the torso upright.

use biped_robot::kinematics::{leg_ik, FootPose, IkError};
use biped_robot::{joint_index, JointKind, Leg, RobotParams, LEG_JOINTS};

/// Foot positions of the ideal gait, relative to the hip (x) and above the ground (y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealFeet {
    /// Right and left: (x relative to the hip, sole height above the ground).
    pub feet_m: [(f64, f64); 2],
    /// Hip height above the ground.
    pub hip_height_m: f64,
}

/// Phase of a leg, in [0, 1): 0 at its touch-down.
pub fn leg_phase(phase: f64, leg: Leg) -> f64 {
    match leg {
        Leg::Right => phase.rem_euclid(1.0),
        Leg::Left => (phase + 0.5).rem_euclid(1.0),
    }
}

/// Whether a leg supports the body at a gait phase in the ideal gait.
pub fn ideal_support(phase: f64, leg: Leg) -> bool {
    leg_phase(phase, leg) < 0.5
}

/// One foot of Figure 11 at its own leg phase: x relative to the hip, y above the ground.
pub fn ideal_foot(leg_phase: f64, step_length_m: f64, step_height_m: f64) -> (f64, f64) {
    let half = step_length_m / 2.0;
    if leg_phase < 0.5 {
        let u = leg_phase / 0.5;
        (half - step_length_m * u, 0.0)
    } else {
        let u = (leg_phase - 0.5) / 0.5;
        (
            -half + step_length_m * u,
            step_height_m * (std::f64::consts::PI * u).sin(),
        )
    }
}

/// Hip height at which the leg is fully extended with the foot S/2 ahead or behind.
pub fn ideal_hip_height_m(params: &RobotParams, step_length_m: f64) -> f64 {
    let l = params.leg_length_m();
    let half = (step_length_m / 2.0).min(l);
    params.foot.ankle_height_m + (l * l - half * half).sqrt()
}

/// Both feet of the ideal gait at a gait phase.
pub fn ideal_feet(
    params: &RobotParams,
    phase: f64,
    step_length_m: f64,
    step_height_m: f64,
) -> IdealFeet {
    IdealFeet {
        feet_m: Leg::BOTH
            .map(|leg| ideal_foot(leg_phase(phase, leg), step_length_m, step_height_m)),
        hip_height_m: ideal_hip_height_m(params, step_length_m),
    }
}

/// The six joint angles of the ideal gait at a phase, by inverse kinematics with the feet
/// flat and the torso upright.
pub fn ideal_joints(
    params: &RobotParams,
    phase: f64,
    step_length_m: f64,
    step_height_m: f64,
) -> Result<[f64; LEG_JOINTS], IkError> {
    let feet = ideal_feet(params, phase, step_length_m, step_height_m);
    let mut joints = [0.0; LEG_JOINTS];
    for leg in Leg::BOTH {
        let (x, y) = feet.feet_m[leg.index()];
        let q = leg_ik(
            params,
            0.0,
            FootPose {
                x_m: x,
                y_m: y - feet.hip_height_m,
                pitch_rad: 0.0,
            },
        )?;
        joints[joint_index(leg, JointKind::Hip)] = q[0];
        joints[joint_index(leg, JointKind::Knee)] = q[1];
        joints[joint_index(leg, JointKind::Ankle)] = q[2];
    }
    Ok(joints)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> RobotParams {
        crate::Scenario::paper().robot
    }

    #[test]
    fn figure_11_triangle_waves_and_half_period_lifts() {
        let (s, h) = (0.1, 0.03);
        let mut max_y: f64 = 0.0;
        for i in 0..1000 {
            let phase = i as f64 / 1000.0;
            let f = ideal_feet(&robot(), phase, s, h);
            let (xr, yr) = f.feet_m[0];
            let (xl, yl) = f.feet_m[1];
            assert!(
                xr.abs() <= s / 2.0 + 1e-12 && xl.abs() <= s / 2.0 + 1e-12,
                "amplitude S/2"
            );
            if phase < 0.5 {
                assert_eq!(yr, 0.0, "the right foot supports in the first half");
            } else {
                assert_eq!(yl, 0.0, "the left foot supports in the second half");
            }
            assert!((xr + xl).abs() < 1e-12, "the feet are half a period apart");
            max_y = max_y.max(yr);
        }
        assert!((max_y - h).abs() < 1e-4, "peak at H: {max_y}");
    }

    #[test]
    fn the_leg_is_fully_extended_at_the_end_of_each_step() {
        let r = robot();
        let q = ideal_joints(&r, 0.0, 0.1, 0.03).unwrap();
        assert!(
            q[1].abs() < 1e-6,
            "the right knee is straight at touch-down: {}",
            q[1]
        );
        let q = ideal_joints(&r, 0.25, 0.1, 0.03).unwrap();
        assert!(
            q[1] < -1e-4,
            "and bends under the hip, at constant hip height"
        );
    }
}
