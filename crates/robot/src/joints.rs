//! Joint and leg indexing shared by every crate.
//!
//! The robot of section 2 has six powered leg joints (hip, knee, ankle on each leg) and two
//! passive arm joints (shoulder and hand) whose encoders give posture and body height. Arrays
//! of six are always ordered right hip, right knee, right ankle, left hip, left knee, left
//! ankle; arrays of eight append shoulder and hand.
//!
//! Sign convention (x forward, y up, angles counter-clockwise positive, each joint angle is the
//! distal link's angle minus the proximal link's): hip flexion (foot forward) is positive, the
//! knee bends negative and can never be positive (its mechanical stop, section 4.3), a positive
//! ankle raises the toe. Posture, the torso's angle from vertical, is positive leaning back, so
//! the paper's "slightly negative posture" is a forward lean (Figure 23).

use serde::{Deserialize, Serialize};

/// Number of powered leg joints.
pub const LEG_JOINTS: usize = 6;
/// Number of encoders: the six leg joints, the shoulder and the hand.
pub const ENCODERS: usize = 8;
/// Index of the shoulder encoder in an eight-encoder array.
pub const SHOULDER: usize = 6;
/// Index of the hand encoder in an eight-encoder array.
pub const HAND: usize = 7;

/// One of the two legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Leg {
    /// The right leg (index 0; joints 0 to 2 of the six-joint arrays).
    Right,
    /// The left leg (index 1; joints 3 to 5 of the six-joint arrays).
    Left,
}

impl Leg {
    /// Both legs, right then left, in the order of every per-leg array.
    pub const BOTH: [Leg; 2] = [Leg::Right, Leg::Left];

    /// 0 for the right leg, 1 for the left, the order of every per-leg array.
    pub fn index(self) -> usize {
        match self {
            Leg::Right => 0,
            Leg::Left => 1,
        }
    }

    /// The opposite leg.
    pub fn other(self) -> Leg {
        match self {
            Leg::Right => Leg::Left,
            Leg::Left => Leg::Right,
        }
    }

    /// Lower-case name, `"right"` or `"left"`, as used in CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            Leg::Right => "right",
            Leg::Left => "left",
        }
    }
}

/// The kind of a leg joint; each kind has its own motor, gearbox and limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// The hip joint (gear ratio 1:50 in section 2); positive is flexion, foot forward.
    Hip,
    /// The knee joint (gear ratio 1:27 in section 2); it bends negative and its mechanical stop
    /// keeps it from going positive (section 4.3).
    Knee,
    /// The ankle joint (gear ratio 1:17 in section 2); positive raises the toe.
    Ankle,
}

impl JointKind {
    /// The three joint kinds, hip, knee, ankle, in their order within a leg's three joints.
    pub const ALL: [JointKind; 3] = [JointKind::Hip, JointKind::Knee, JointKind::Ankle];

    /// Lower-case name, `"hip"`, `"knee"` or `"ankle"`, as used in CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Hip => "hip",
            JointKind::Knee => "knee",
            JointKind::Ankle => "ankle",
        }
    }

    fn offset(self) -> usize {
        match self {
            JointKind::Hip => 0,
            JointKind::Knee => 1,
            JointKind::Ankle => 2,
        }
    }
}

/// Index of a leg joint in the six-joint arrays.
pub fn joint_index(leg: Leg, kind: JointKind) -> usize {
    leg.index() * 3 + kind.offset()
}

/// Leg and kind of the joint at index `i` of a six-joint array (`i < 6`).
pub fn joint_at(i: usize) -> (Leg, JointKind) {
    let leg = if i < 3 { Leg::Right } else { Leg::Left };
    (leg, JointKind::ALL[i % 3])
}

/// Names of the eight encoders, for CSV headers: `right_hip`, ..., `shoulder`, `hand`.
pub fn encoder_names() -> [String; ENCODERS] {
    std::array::from_fn(|i| {
        if i < LEG_JOINTS {
            let (leg, kind) = joint_at(i);
            format!("{}_{}", leg.name(), kind.name())
        } else if i == SHOULDER {
            "shoulder".to_string()
        } else {
            "hand".to_string()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip() {
        for i in 0..LEG_JOINTS {
            let (leg, kind) = joint_at(i);
            assert_eq!(joint_index(leg, kind), i);
        }
        assert_eq!(joint_index(Leg::Left, JointKind::Ankle), 5);
        assert_eq!(encoder_names()[4], "left_knee");
        assert_eq!(encoder_names()[HAND], "hand");
    }
}
