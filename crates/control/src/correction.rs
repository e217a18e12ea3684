//! A CMAC that outputs corrections relative to the CPG, shared by the posture, body height
//! and bang-bang controllers.
//!
//! Interpretation (section 4: "only relative actions are generated and accumulated over time
//! instead of absolute actions, assuming that the nominal action is a continuous function"):
//! a guardian's CMAC does not output absolute joint positions, which would be meaningless
//! from a posture reading alone while the gait swings the legs; it outputs a correction that
//! adds to the CPG's output at the same instant. Its proposal for a joint is CPG + correction,
//! so averaging it with the CPG (Figure 8) applies half the correction, and eq. (1), moving the
//! CMAC towards the action taken, reads `w += alpha r_hat ((y - cpg) - correction)`.

use crate::error::ControlError;
use crate::scenario::CmacSize;
use biped_learn::{Activation, Cmac, CmacConfig, InputSpec, Memory};
use biped_robot::LEG_JOINTS;
use serde::{Deserialize, Serialize};

/// Most joints one correction CMAC drives.
pub const MAX_CORRECTED_JOINTS: usize = 3;

/// Largest correction a guardian may learn, a safeguard: eq. (1) with a negative
/// reinforcement moves a CMAC away from the action taken, and a correction that is half of
/// that action keeps growing while the reinforcement stays negative.
pub const MAX_CORRECTION_RAD: f64 = 0.5;

/// Build a CMAC with one clipped input per `(name, min, max)`, sized by `size`.
pub fn build_cmac(
    inputs: &[(&str, f64, f64)],
    size: &CmacSize,
    outputs: usize,
) -> Result<Cmac, ControlError> {
    let specs = inputs
        .iter()
        .zip(&size.resolutions)
        .map(|(&(name, lo, hi), &res)| InputSpec::clipped(name, lo, hi, res))
        .collect();
    Ok(Cmac::new(
        CmacConfig::new(specs, outputs, size.layers).with_memory(Memory::Auto),
    )?)
}

/// The joints of the posture-type guardians' three outputs (section 3.2: "supporting ankle
/// joint, and two hip joints"): the supporting ankle, the supporting hip, the free hip.
pub fn support_ankle_and_hips(support: biped_robot::Leg) -> [usize; 3] {
    use biped_robot::{joint_index, JointKind};
    [
        joint_index(support, JointKind::Ankle),
        joint_index(support, JointKind::Hip),
        joint_index(support.other(), JointKind::Hip),
    ]
}

/// A proposal naming `joints` with `values`.
pub fn proposal_for(joints: &[usize], values: &[f64]) -> crate::guardian::Proposal {
    let mut p = crate::guardian::Proposal::default();
    for (&j, &v) in joints.iter().zip(values) {
        p.joints_rad[j] = Some(v);
    }
    p
}

/// The last proposal, remembered for the update that follows it.
#[derive(Debug, Clone)]
struct Pending {
    activation: Activation,
    joints: [usize; MAX_CORRECTED_JOINTS],
    base_rad: [f64; MAX_CORRECTED_JOINTS],
    correction_rad: [f64; MAX_CORRECTED_JOINTS],
}

/// A correction CMAC and its learning rate.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CorrectionCmac {
    /// The CMAC; its outputs are corrections, rad, added to the CPG's joint positions.
    pub cmac: Cmac,
    /// Learning rate alpha of eq. (1).
    pub alpha: f64,
    #[serde(skip)]
    pending: Option<Pending>,
}

impl CorrectionCmac {
    /// A correction CMAC with these weights and rate and no pending proposal.
    pub fn new(cmac: Cmac, alpha: f64) -> Self {
        CorrectionCmac {
            cmac,
            alpha,
            pending: None,
        }
    }

    /// The correction at input `x` for the CMAC's outputs, mapped to `joints`, with the CPG's
    /// values `cpg_rad`; returns the absolute proposal per joint and remembers it for `learn`.
    pub fn propose(
        &mut self,
        x: &[f64],
        joints: &[usize],
        cpg_rad: &[f64; LEG_JOINTS],
    ) -> Result<[f64; MAX_CORRECTED_JOINTS], ControlError> {
        let n = self.cmac.outputs();
        let activation = self.cmac.activate(x)?;
        let mut correction = [0.0; MAX_CORRECTED_JOINTS];
        self.cmac.output_at(&activation, &mut correction[..n])?;
        let mut pending = Pending {
            activation,
            joints: [0; MAX_CORRECTED_JOINTS],
            base_rad: [0.0; MAX_CORRECTED_JOINTS],
            correction_rad: correction,
        };
        let mut proposal = [0.0; MAX_CORRECTED_JOINTS];
        for k in 0..n {
            pending.joints[k] = joints[k];
            pending.base_rad[k] = cpg_rad[joints[k]];
            proposal[k] = cpg_rad[joints[k]] + correction[k];
        }
        self.pending = Some(pending);
        Ok(proposal)
    }

    /// Eq. (1) on the last proposal: move the correction towards (y - cpg) by alpha r_hat.
    pub fn learn(
        &mut self,
        applied_rad: &[f64; LEG_JOINTS],
        r_hat: f64,
    ) -> Result<(), ControlError> {
        if let Some(p) = self.pending.take() {
            let n = self.cmac.outputs();
            let mut target = [0.0; MAX_CORRECTED_JOINTS];
            for k in 0..n {
                // Aim no further than the safeguard: the update then cannot carry the
                // correction past it.
                let limit = MAX_CORRECTION_RAD;
                let wanted = applied_rad[p.joints[k]] - p.base_rad[k];
                let step = self.alpha * r_hat * (wanted - p.correction_rad[k]);
                target[k] = if (p.correction_rad[k] + step).abs() > limit
                    && step.signum() == p.correction_rad[k].signum()
                {
                    p.correction_rad[k]
                } else {
                    wanted
                };
            }
            self.cmac
                .reinforce(&p.activation, &target[..n], r_hat, self.alpha)?;
        }
        Ok(())
    }

    /// Forget the pending proposal (a new episode, or the guardian fell silent).
    pub fn clear(&mut self) {
        self.pending = None;
    }
}
