//! The paper's four peripheral controllers (section 3.2) and the bang-bang posture
//! controller added for the hardware (section 4.3).

pub mod bang_bang;
pub mod energy;
pub mod height;
pub mod posture;
pub mod step;

pub use bang_bang::BangBangGuardian;
pub use energy::EnergyGuardian;
pub use height::HeightGuardian;
pub use posture::PostureGuardian;
pub use step::StepGuardian;

use crate::correction::CorrectionCmac;
use crate::error::ControlError;
use biped_learn::{Cmac, TdCritic};
use biped_robot::{FailureReason, LEG_JOINTS};

/// The raw reinforcement of one control period for a constraint violated by `excess` beyond
/// its threshold: 0 inside the constraint, falling linearly with the excess to its worst at
/// `span`; a failure is -1 (section 4.2: "a negative reinforcement is, however, always
/// generated for every constraint that gets violated").
///
/// The per-period value is scaled by `1 - gamma`, the critic's discount: so its worst,
/// `-(1 - gamma)` every period forever, is worth exactly a failure's -1, and every prediction
/// stays in [-1, 0]. Unscaled, a violation held for long is worth down to -1/(1 - gamma), -20
/// at gamma = 0.95, so failing (-1, then nothing) was *better* than staying violated: every
/// failure ended on the largest positive TD error of the run (+2.5 to +4, measured), eq. (1)
/// reinforced the actions that led to it, and SSR's rmax was set by those failures, which
/// left the scaled reinforcement of every ordinary period negative (96 % of them).
pub fn violation_reinforcement(excess: f64, span: f64, gamma: f64) -> f64 {
    if excess <= 0.0 {
        0.0
    } else {
        -(1.0 - gamma) * (excess / span).min(1.0)
    }
}

/// Save a TD critic and a CMAC as JSON.
pub(crate) fn to_json<T: serde::Serialize>(value: &T) -> serde_json::Value {
    serde_json::to_value(value).unwrap_or(serde_json::Value::Null)
}

pub(crate) fn from_json<T: serde::de::DeserializeOwned>(
    value: &serde_json::Value,
    what: &str,
) -> Result<T, ControlError> {
    serde_json::from_value(value.clone())
        .map_err(|e| ControlError::Checkpoint(format!("{what}: {e}")))
}

/// A critic and an actor CMAC with the same input layout must stay the same shape across a
/// checkpoint: refuse a checkpoint whose CMACs were sized differently.
pub(crate) fn same_shape(saved: &Cmac, current: &Cmac, what: &str) -> Result<(), ControlError> {
    if saved.config() != current.config() {
        return Err(ControlError::Checkpoint(format!(
            "{what}: the checkpoint's CMAC is configured differently from the scenario's (resized?)"
        )));
    }
    Ok(())
}

/// The largest |weight| a loaded CMAC whose outputs are joint angles or corrections of them
/// (the CPG, the guardians' action CMACs) may hold, rad: a whole turn. Every joint's limits are
/// within 2.2 rad of zero and the weights of such a CMAC learn towards actions within them, so
/// a larger weight is a damaged or edited checkpoint (one of 1e308 turns the sum of the layers
/// into infinity, and the action into NaN).
pub const MAX_ANGLE_WEIGHT_RAD: f64 = std::f64::consts::TAU;

/// The largest |weight| a loaded critic CMAC may hold. Its predictions stay within [-1, 0]
/// (see [`violation_reinforcement`]) and checkpoints of earlier rules hold weights up to
/// about 11; the bound only keeps a prediction finite through every sum and product.
pub const MAX_CRITIC_WEIGHT: f64 = 1e6;

/// Refuse a loaded CMAC `what` (a field path, e.g. `cpg`) with a weight beyond `bound`.
pub(crate) fn check_weights(
    cmac: &Cmac,
    what: &str,
    bound: f64,
    unit: &str,
) -> Result<(), ControlError> {
    match cmac.weights().iter().position(|w| !(w.abs() <= bound)) {
        None => Ok(()),
        Some(i) => Err(ControlError::Checkpoint(format!(
            "field `{what}.weights[{i}]` = {:?}: allowed range is [-{bound}, {bound}]{unit}",
            cmac.weights()[i]
        ))),
    }
}

/// The saved state of a guardian with an action CMAC and a TD critic (posture, height).
#[derive(serde::Serialize, serde::Deserialize)]
struct ActorCriticState {
    actor: Cmac,
    critic: TdCritic,
}

/// What the posture and height guardians share (Figures 5, 6 and 10): an action CMAC that
/// proposes corrections while the constraint is violated and learns by eq. (1), and a TD
/// critic CMAC judging each transition by the constraint's raw reinforcement.
pub(crate) struct ActorCritic {
    pub actor: CorrectionCmac,
    pub critic: TdCritic,
    /// Whether the last `act` proposed a correction.
    pub acting: bool,
}

impl ActorCritic {
    pub fn new(actor: CorrectionCmac, critic: TdCritic) -> Self {
        ActorCritic {
            actor,
            critic,
            acting: false,
        }
    }

    /// The constraint holds: no proposal, and nothing for eq. (1) to learn from.
    pub fn stand_down(&mut self) {
        self.acting = false;
        self.actor.clear();
    }

    /// The TD error of the transition to the critic input `x`, whose constraint is violated
    /// by `excess` (see [`violation_reinforcement`]); -1 terminal at a failure.
    pub fn critique(
        &mut self,
        x: &[f64],
        excess: f64,
        span: f64,
        failure: Option<FailureReason>,
    ) -> Result<f64, ControlError> {
        Ok(match failure {
            Some(_) => self.critic.terminal(-1.0)?,
            None => {
                let r = violation_reinforcement(excess, span, self.critic.gamma());
                self.critic.step(x, r)?
            }
        })
    }

    pub fn learn(
        &mut self,
        applied_rad: &[f64; LEG_JOINTS],
        r_hat: f64,
    ) -> Result<(), ControlError> {
        self.actor.learn(applied_rad, r_hat)
    }

    pub fn set_learning(&mut self, on: bool) {
        self.critic.set_learning(on);
    }

    /// A new episode: the critic's trace and the last proposal are forgotten.
    pub fn begin_episode(&mut self) {
        self.critic.reset_episode();
        self.stand_down();
    }

    pub fn save(&self) -> serde_json::Value {
        to_json(&ActorCriticState {
            actor: self.actor.cmac.clone(),
            critic: self.critic.clone(),
        })
    }

    /// Restore what `save` wrote, refusing CMACs of another shape and weights out of range;
    /// `what` is the state's field path (`controller.guardians.posture`).
    pub fn load(&mut self, state: &serde_json::Value, what: &str) -> Result<(), ControlError> {
        let saved: ActorCriticState = from_json(state, what)?;
        same_shape(&saved.actor, &self.actor.cmac, &format!("{what} actor"))?;
        same_shape(
            saved.critic.cmac(),
            self.critic.cmac(),
            &format!("{what} critic"),
        )?;
        check_weights(
            &saved.actor,
            &format!("{what}.actor"),
            MAX_ANGLE_WEIGHT_RAD,
            " rad",
        )?;
        check_weights(
            saved.critic.cmac(),
            &format!("{what}.critic.cmac"),
            MAX_CRITIC_WEIGHT,
            "",
        )?;
        self.actor.cmac = saved.actor;
        self.critic = saved.critic;
        Ok(())
    }
}
