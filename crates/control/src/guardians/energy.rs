//! The energy guardian (section 3.2, "Total energy"): a predefined critic, "a reinforcement
//! value that is proportional to the negative of the energy" (section 3.3). It never acts.

use crate::context::StepContext;
use crate::error::ControlError;
use crate::guardian::{Guardian, GuardianRole};
use biped_robot::FailureReason;

/// The energy critic (section 3.2): never acts, critiques every period with the negative of
/// the energy drawn, scaled.
pub struct EnergyGuardian {
    energy_scale_j: f64,
}

impl EnergyGuardian {
    /// Reinforcement = -(energy drawn in the control period) / `energy_scale_j`.
    pub fn new(energy_scale_j: f64) -> Self {
        EnergyGuardian { energy_scale_j }
    }
}

impl Guardian for EnergyGuardian {
    fn name(&self) -> &'static str {
        "energy"
    }

    fn role(&self) -> GuardianRole {
        GuardianRole::Energy
    }

    fn critique(
        &mut self,
        ctx: &StepContext,
        _failure: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        Ok(Some(-ctx.energy_j / self.energy_scale_j))
    }
}
