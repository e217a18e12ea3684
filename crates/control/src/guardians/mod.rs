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

use biped_learn::{Cmac, TdCritic};

/// A raw reinforcement for a constraint violated by `excess` beyond its threshold, scaled by
/// `span` (the excess at which it reaches -1); 0 inside the constraint. Section 4.2: "a
/// negative reinforcement is, however, always generated for every constraint that gets
/// violated".
pub fn violation_reinforcement(excess: f64, span: f64) -> f64 {
    if excess <= 0.0 {
        0.0
    } else {
        -(excess / span).min(1.0)
    }
}

/// Save a TD critic and a CMAC as JSON.
pub(crate) fn to_json<T: serde::Serialize>(value: &T) -> serde_json::Value {
    serde_json::to_value(value).unwrap_or(serde_json::Value::Null)
}

pub(crate) fn from_json<T: serde::de::DeserializeOwned>(
    value: &serde_json::Value,
    what: &str,
) -> Result<T, crate::ControlError> {
    serde_json::from_value(value.clone())
        .map_err(|e| crate::ControlError::Checkpoint(format!("{what}: {e}")))
}

/// A critic and an actor CMAC with the same input layout must stay the same shape across a
/// checkpoint: refuse a checkpoint whose CMACs were sized differently.
pub(crate) fn same_shape(
    saved: &Cmac,
    current: &Cmac,
    what: &str,
) -> Result<(), crate::ControlError> {
    if saved.config() != current.config() {
        return Err(crate::ControlError::Checkpoint(format!(
            "{what}: the checkpoint's CMAC is configured differently from the scenario's (resized?)"
        )));
    }
    Ok(())
}

/// The saved state of a guardian with an action CMAC and a TD critic (posture, height).
#[derive(serde::Serialize, serde::Deserialize)]
struct ActorCriticState {
    actor: Cmac,
    critic: TdCritic,
}

pub(crate) fn save_actor_critic(
    actor: &crate::correction::CorrectionCmac,
    critic: &TdCritic,
) -> serde_json::Value {
    to_json(&ActorCriticState {
        actor: actor.cmac.clone(),
        critic: critic.clone(),
    })
}

/// Restore what `save_actor_critic` wrote, refusing CMACs of another shape.
pub(crate) fn load_actor_critic(
    state: &serde_json::Value,
    actor: &mut crate::correction::CorrectionCmac,
    critic: &mut TdCritic,
    what: &str,
) -> Result<(), crate::ControlError> {
    let saved: ActorCriticState = from_json(state, what)?;
    same_shape(&saved.actor, &actor.cmac, &format!("{what} actor"))?;
    same_shape(
        saved.critic.cmac(),
        critic.cmac(),
        &format!("{what} critic"),
    )?;
    actor.cmac = saved.actor;
    *critic = saved.critic;
    Ok(())
}
