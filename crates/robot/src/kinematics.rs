//! Kinematics from encoders, shared by the simulator and the hardware link (section 2).
//!
//! The paper's robot reads its posture, body height and foot positions from encoders alone:
//! "Since the cart's handle is always at a constant height, and the wheels are on the floor,
//! the robot's height, posture and foot positions can be easily determined from optical
//! encoders that measure the hand and shoulder joint angles." This module is that computation,
//! plus the leg's forward and inverse kinematics used by the ideal gait of section 4.1.
//!
//! Geometry (x forward, y up, angles counter-clockwise): a link's absolute angle is its
//! rotation from its standing direction (the torso points up, thighs, shanks and the arm hang
//! down). The hand encoder reads the cart's angle minus the arm's, the shoulder encoder the
//! arm's minus the torso's. The cart does not pitch, so the arm's absolute angle is minus the
//! hand reading and the torso's (the posture) is the arm's minus the shoulder reading. The
//! handle is at a known height, so the shoulder's height follows from the arm, and the hip's
//! from the torso. A foot's position is that of its sole point under the ankle, relative to
//! the hip horizontally and above the ground vertically.

use crate::joints::{joint_index, JointKind, Leg, ENCODERS, HAND, LEG_JOINTS, SHOULDER};
use crate::params::RobotParams;
use serde::{Deserialize, Serialize};

/// Feet whose soles differ in height by less than this are both on the ground.
pub const DOUBLE_SUPPORT_TOLERANCE_M: f64 = 0.005;

/// Angle of an encoder reading.
pub fn angle_from_count(count: i32, counts_per_rev: u32) -> f64 {
    count as f64 * std::f64::consts::TAU / counts_per_rev as f64
}

/// The reading an ideal quantising encoder gives for an angle (nearest count).
pub fn count_from_angle(angle_rad: f64, counts_per_rev: u32) -> i32 {
    (angle_rad * counts_per_rev as f64 / std::f64::consts::TAU).round() as i32
}

/// All eight encoder readings as angles.
pub fn angles_from_counts(counts: &[i32; ENCODERS], counts_per_rev: u32) -> [f64; ENCODERS] {
    std::array::from_fn(|i| angle_from_count(counts[i], counts_per_rev))
}

/// A foot's sole point (under the ankle) and pitch, relative to the hip axis, axes level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootPose {
    /// Horizontal position of the sole point, m, positive forward of the hip.
    pub x_m: f64,
    /// Vertical position of the sole point, m: relative to the hip axis from [`leg_fk`], height
    /// above the ground in [`Sensors::feet`].
    pub y_m: f64,
    /// The foot's absolute angle; zero is flat.
    pub pitch_rad: f64,
}

/// Direction of a link hanging down, rotated counter-clockwise by `angle_rad`.
fn down(angle_rad: f64) -> (f64, f64) {
    (angle_rad.sin(), -angle_rad.cos())
}

/// Forward kinematics of one leg: the sole point relative to the hip, given the torso's
/// absolute angle and the hip, knee and ankle joint angles.
pub fn leg_fk(params: &RobotParams, torso_rad: f64, joints_rad: [f64; 3]) -> FootPose {
    let thigh = torso_rad + joints_rad[0];
    let shank = thigh + joints_rad[1];
    let foot = shank + joints_rad[2];
    let (tx, ty) = down(thigh);
    let (sx, sy) = down(shank);
    let (fx, fy) = down(foot);
    let h = params.foot.ankle_height_m;
    FootPose {
        x_m: params.thigh.length_m * tx + params.shank.length_m * sx + h * fx,
        y_m: params.thigh.length_m * ty + params.shank.length_m * sy + h * fy,
        pitch_rad: foot,
    }
}

/// The target of `leg_ik` is out of reach.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("foot target ({x_m:.4}, {y_m:.4}) m from the hip is out of reach: hip to ankle {reach_m:.4} m, the leg is {leg_m:.4} m")]
pub struct IkError {
    /// Horizontal coordinate of the requested sole point relative to the hip, m.
    pub x_m: f64,
    /// Vertical coordinate of the requested sole point relative to the hip, m.
    pub y_m: f64,
    /// Distance from the hip to the ankle the target asks for, m.
    pub reach_m: f64,
    /// The leg's full length, thigh plus shank, m: the longest hip-to-ankle reach.
    pub leg_m: f64,
}

/// Inverse kinematics of one leg: hip, knee and ankle angles that put the sole point at
/// `foot` (relative to the hip) with the foot at `foot.pitch_rad`, the knee bending backwards
/// (negative), given the torso's absolute angle. A target beyond full extension by less than
/// 0.1 mm is treated as fully extended (the ideal gait of section 4.1 is built to reach full
/// extension exactly, and rounding must not make it fail).
pub fn leg_ik(params: &RobotParams, torso_rad: f64, foot: FootPose) -> Result<[f64; 3], IkError> {
    let l1 = params.thigh.length_m;
    let l2 = params.shank.length_m;
    let (fx, fy) = down(foot.pitch_rad);
    let h = params.foot.ankle_height_m;
    let ax = foot.x_m - h * fx;
    let ay = foot.y_m - h * fy;
    let reach = (ax * ax + ay * ay).sqrt();
    let err = IkError {
        x_m: foot.x_m,
        y_m: foot.y_m,
        reach_m: reach,
        leg_m: l1 + l2,
    };
    if reach > l1 + l2 + 1e-4 || reach < (l1 - l2).abs() + 1e-6 || !reach.is_finite() {
        return Err(err);
    }
    let reach = reach.min(l1 + l2);
    let cos_knee = ((reach * reach - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let knee = -cos_knee.acos();
    // Angle of the hip-to-ankle line from hanging down; the thigh leans forward of it by the
    // angle the bent knee opens.
    let line = ax.atan2(-ay);
    let lean = (l2 * (-knee).sin()).atan2(l1 + l2 * knee.cos());
    let thigh = line + lean;
    let shank = thigh + knee;
    Ok([thigh - torso_rad, knee, foot.pitch_rad - shank])
}

/// Torso angle, hip height and the hip's horizontal offset from the handle, from the shoulder
/// and hand encoder angles (the cart level, the handle at its constant height).
pub fn body_from_arm(params: &RobotParams, shoulder_rad: f64, hand_rad: f64) -> (f64, f64, f64) {
    let arm = -hand_rad;
    let torso = arm - shoulder_rad;
    let (arm_x, arm_y) = down(arm);
    let shoulder_x = -params.arm.length_m * arm_x;
    let shoulder_y = params.cart.handle_height_m - params.arm.length_m * arm_y;
    let hip_x = shoulder_x + params.torso.length_m * torso.sin();
    let hip_y = shoulder_y - params.torso.length_m * torso.cos();
    (torso, hip_y, hip_x)
}

/// Encoder angles of the shoulder and hand for a body pose (the inverse of `body_from_arm`
/// at the arm's given absolute angle), used to set up a standing robot.
pub fn arm_joint_angles(torso_rad: f64, arm_rad: f64) -> (f64, f64) {
    (arm_rad - torso_rad, -arm_rad)
}

/// What the controller knows of the robot's state, all computed from encoder readings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sensors {
    /// The six leg joint angles.
    pub joints_rad: [f64; LEG_JOINTS],
    /// The torso's angle from vertical, positive leaning back.
    pub posture_rad: f64,
    /// Hip axis height above the ground.
    pub body_height_m: f64,
    /// The hip's horizontal position relative to the handle (negative: behind it).
    pub hip_behind_handle_m: f64,
    /// Right and left feet, relative to the hip horizontally; `y_m` is the sole point's height
    /// above the ground.
    pub feet: [FootPose; 2],
    /// The leg whose foot is lower.
    pub support_leg: Leg,
    /// Both feet within `DOUBLE_SUPPORT_TOLERANCE_M` of each other in height.
    pub double_support: bool,
}

impl Sensors {
    /// Sensors from the eight encoder counts.
    pub fn from_counts(params: &RobotParams, counts: &[i32; ENCODERS]) -> Sensors {
        Sensors::from_angles(
            params,
            &angles_from_counts(counts, params.encoder_counts_per_rev),
        )
    }

    /// Sensors from the eight encoder angles.
    pub fn from_angles(params: &RobotParams, angles: &[f64; ENCODERS]) -> Sensors {
        let (posture, height, hip_x) = body_from_arm(params, angles[SHOULDER], angles[HAND]);
        let feet = Leg::BOTH.map(|leg| {
            let j = |k| angles[joint_index(leg, k)];
            let mut f = leg_fk(
                params,
                posture,
                [j(JointKind::Hip), j(JointKind::Knee), j(JointKind::Ankle)],
            );
            f.y_m += height;
            f
        });
        let support_leg = if feet[0].y_m <= feet[1].y_m {
            Leg::Right
        } else {
            Leg::Left
        };
        Sensors {
            joints_rad: std::array::from_fn(|i| angles[i]),
            posture_rad: posture,
            body_height_m: height,
            hip_behind_handle_m: hip_x,
            feet,
            support_leg,
            double_support: (feet[0].y_m - feet[1].y_m).abs() < DOUBLE_SUPPORT_TOLERANCE_M,
        }
    }

    /// The paper's failure signal (section 4.2), or `None` while the robot is up.
    pub fn failure(&self, params: &RobotParams) -> Option<crate::robot::FailureReason> {
        use crate::robot::FailureReason;
        if !self.posture_rad.is_finite() || !self.body_height_m.is_finite() {
            Some(FailureReason::Nan)
        } else if self.posture_rad.abs() > params.failure.max_abs_posture_rad {
            Some(FailureReason::Posture)
        } else if self.body_height_m < params.failure.min_body_height_m {
            Some(FailureReason::Height)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn params() -> RobotParams {
        let v: serde_json::Value =
            serde_json::from_str(include_str!("../../../scenarios/paper.json")).unwrap();
        serde_json::from_value(v["robot"].clone()).unwrap()
    }

    #[test]
    fn inverse_kinematics_inverts_forward_kinematics() {
        let p = params();
        for &torso in &[-0.2, 0.0, 0.15] {
            for &(x, y, pitch) in &[
                (0.0, -0.8, 0.0),
                (0.05, -0.84, 0.0),
                (-0.12, -0.78, 0.1),
                (0.2, -0.7, -0.2),
                (0.0, -0.5, 0.0),
            ] {
                let q = leg_ik(
                    &p,
                    torso,
                    FootPose {
                        x_m: x,
                        y_m: y,
                        pitch_rad: pitch,
                    },
                )
                .unwrap();
                assert!(q[1] <= 0.0, "the knee bends backwards");
                let f = leg_fk(&p, torso, q);
                assert!(
                    (f.x_m - x).abs() < 1e-9
                        && (f.y_m - y).abs() < 1e-9
                        && (f.pitch_rad - pitch).abs() < 1e-9,
                    "{f:?} vs ({x}, {y}, {pitch})"
                );
            }
        }
    }

    #[test]
    fn full_extension_and_out_of_reach() {
        let p = params();
        let straight = -(p.leg_length_m() + p.foot.ankle_height_m);
        let q = leg_ik(
            &p,
            0.0,
            FootPose {
                x_m: 0.0,
                y_m: straight,
                pitch_rad: 0.0,
            },
        )
        .unwrap();
        assert!(q.iter().all(|a| a.abs() < 1e-6), "{q:?}");
        assert!(leg_ik(
            &p,
            0.0,
            FootPose {
                x_m: 0.0,
                y_m: straight - 0.01,
                pitch_rad: 0.0
            }
        )
        .is_err());
    }

    #[test]
    fn standing_encoders_give_the_standing_body() {
        let p = params();
        let (shoulder, hand) = arm_joint_angles(0.0, p.arm.standing_angle_rad);
        let mut angles = [0.0; ENCODERS];
        angles[SHOULDER] = shoulder;
        angles[HAND] = hand;
        let s = Sensors::from_angles(&p, &angles);
        assert!(s.posture_rad.abs() < 1e-12);
        assert!(
            (s.body_height_m - p.standing_hip_height_m()).abs() < 2e-4,
            "{}",
            s.body_height_m
        );
        for f in s.feet {
            assert!(f.x_m.abs() < 1e-12 && f.y_m.abs() < 2e-4);
        }
        assert!(s.double_support);
        assert_eq!(s.failure(&p), None);
    }

    #[test]
    fn a_leaning_torso_is_seen_and_fails_beyond_pi_over_5() {
        let p = params();
        for &lean in &[0.1, -0.1, 0.7] {
            // Torso leaning by `lean`, arm still reaching the handle.
            let shoulder_y = p.standing_hip_height_m() + p.torso.length_m * f64::cos(lean);
            let arm = ((shoulder_y - p.cart.handle_height_m) / p.arm.length_m).acos();
            let (shoulder, hand) = arm_joint_angles(lean, arm);
            let mut angles = [0.0; ENCODERS];
            angles[SHOULDER] = shoulder;
            angles[HAND] = hand;
            let s = Sensors::from_angles(&p, &angles);
            assert!((s.posture_rad - lean).abs() < 1e-12);
            assert!((s.body_height_m - p.standing_hip_height_m()).abs() < 1e-9);
            let fails = lean.abs() > p.failure.max_abs_posture_rad;
            assert_eq!(s.failure(&p).is_some(), fails);
        }
    }

    #[test]
    fn encoder_quantisation_is_to_the_nearest_count() {
        let res = std::f64::consts::TAU / 2000.0;
        assert_eq!(count_from_angle(0.4 * res, 2000), 0);
        assert_eq!(count_from_angle(0.6 * res, 2000), 1);
        assert_eq!(count_from_angle(-1.6 * res, 2000), -2);
        assert!((angle_from_count(500, 2000) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
