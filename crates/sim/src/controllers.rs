//! Two fixed (non-learning) controllers for exercising the simulator: `biped sim --controller
//! stand|sway` runs exactly these, and the crate's tests use them.
//!
//! - [`stand`] holds the standing pose the robot was built in (`Simulator::current_targets()`
//!   right after `reset`).
//! - [`sway`] moves every leg joint in slow sinusoids about that pose: a knee bend of up to
//!   0.4 rad with the hip and ankle following it by half (a squat, so the hip stays over the
//!   ankles and the torso upright) at [`SWAY_SQUAT_HZ`], plus a small hip pitch at the
//!   unrelated [`SWAY_PITCH_HZ`] so the torso's posture moves too. Both legs get the same
//!   targets: with both feet planted, legs commanded apart would fight each other through
//!   the ground and slide the feet. The offsets start at zero at `t = 0`, so the motion
//!   begins from standing without a jump, and the knee never goes past its stop (never above
//!   its standing angle, which is 0, the straight leg).
//!
//! Joint signs follow `biped_robot::joints`: hip flexion, ankle dorsiflexion positive, knee
//! bending negative. With the foot flat, the torso's angle is minus the sum of hip, knee and
//! ankle, so a squat `(+a, -2a, +a)` leaves it unchanged.

use biped_robot::{joint_index, JointKind, JointTargets, Leg};
use std::f64::consts::TAU;

/// Frequency of the squat.
pub const SWAY_SQUAT_HZ: f64 = 0.4;
/// Deepest knee bend of the squat, from standing (the knee's range of motion is -0.4..0).
pub const SWAY_KNEE_BEND_RAD: f64 = 0.4;
/// Frequency of the hip pitch that tilts the torso.
pub const SWAY_PITCH_HZ: f64 = 0.3;
/// Amplitude of that hip pitch (the torso leans by about as much, either way).
pub const SWAY_PITCH_RAD: f64 = 0.05;

/// Hold the standing pose: the targets unchanged.
pub fn stand(standing: &JointTargets) -> JointTargets {
    *standing
}

/// The sway targets at time `t_s` since the start, about the standing targets.
pub fn sway(standing: &JointTargets, t_s: f64) -> JointTargets {
    // Squat depth in 0..1, starting (and with zero slope) at 0.
    let depth = 0.5 * (1.0 - (TAU * SWAY_SQUAT_HZ * t_s).cos());
    let bend = SWAY_KNEE_BEND_RAD * depth;
    let pitch = SWAY_PITCH_RAD * (TAU * SWAY_PITCH_HZ * t_s).sin();
    let mut targets = *standing;
    for leg in Leg::BOTH {
        targets[joint_index(leg, JointKind::Hip)] += bend / 2.0 + pitch;
        targets[joint_index(leg, JointKind::Knee)] -= bend;
        targets[joint_index(leg, JointKind::Ankle)] += bend / 2.0;
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sway_starts_at_standing_and_keeps_the_knees_bent() {
        let standing = [0.01, 0.0, 0.0, 0.01, 0.0, 0.0];
        assert_eq!(sway(&standing, 0.0), standing);
        assert_eq!(stand(&standing), standing);
        let mut deepest = 0.0f64;
        for k in 0..10_000 {
            let t = sway(&standing, k as f64 * 0.01);
            for leg in Leg::BOTH {
                let knee = t[joint_index(leg, JointKind::Knee)];
                assert!(knee <= 0.0, "knee target {knee} past the stop");
                deepest = deepest.min(knee);
                // Squat: hip (less the pitch) and ankle follow the knee by half.
                let ankle = t[joint_index(leg, JointKind::Ankle)];
                assert!((ankle + knee / 2.0).abs() < 1e-12);
            }
            assert_eq!(t[0..3], t[3..6], "both legs get the same targets");
        }
        assert!(
            (deepest + SWAY_KNEE_BEND_RAD).abs() < 1e-3,
            "the squat reaches its depth: {deepest}"
        );
    }
}
