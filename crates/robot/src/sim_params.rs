//! What the simulator needs beyond the robot itself: the physics step, contact friction, the
//! start-of-episode perturbation, and the imperfections that make an emulated "hardware"
//! robot differ from the model the learner was trained on (section 4.3: asymmetry, thin cart
//! bars that bend, and everything a real robot has that a model lacks).
//!
//! The learning simulator runs with no imperfections; `scenarios/hardware.json` switches
//! them on for `biped emulate`.

use crate::validate::{Check, ScenarioError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Ways a real robot differs from its model. All zero (or one, for scales) means none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Imperfections {
    /// Standard deviation of Gaussian noise added to every encoder reading, in counts.
    pub encoder_noise_counts: f64,
    /// Delay between a joint target being issued and the PID loop seeing it.
    pub command_latency_s: f64,
    /// Gear backlash: total free play at each leg joint.
    pub backlash_rad: f64,
    /// The left leg's link lengths relative to the right's (the paper's robot "is not
    /// perfectly symmetrical").
    pub left_leg_length_scale: f64,
    /// The left leg's link masses relative to the right's.
    pub left_leg_mass_scale: f64,
    /// Stiffness of the cart's thin bars at the handle, horizontally and vertically; 0 means
    /// rigid. The bending moves the handle off its nominal height, which the encoder
    /// kinematics assume constant.
    pub handle_stiffness_n_per_m: f64,
}

impl Default for Imperfections {
    fn default() -> Self {
        Imperfections {
            encoder_noise_counts: 0.0,
            command_latency_s: 0.0,
            backlash_rad: 0.0,
            left_leg_length_scale: 1.0,
            left_leg_mass_scale: 1.0,
            handle_stiffness_n_per_m: 0.0,
        }
    }
}

impl Imperfections {
    pub fn is_none(&self) -> bool {
        *self == Imperfections::default()
    }
}

/// Simulator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimParams {
    /// The physics step.
    pub physics_dt_s: f64,
    /// rapier's velocity solver iterations per step.
    pub solver_iterations: u32,
    pub gravity_m_s2: f64,
    /// Coulomb friction coefficient between feet and ground.
    pub foot_friction: f64,
    /// Coulomb friction coefficient between the cart's wheels and the ground.
    pub wheel_friction: f64,
    /// A seeded reset tilts the standing robot's torso by a uniform random angle in
    /// +- this, so episodes do not all start identically.
    pub start_posture_jitter_rad: f64,
    #[serde(default, skip_serializing_if = "Imperfections::is_none")]
    pub imperfections: Imperfections,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub why: BTreeMap<String, String>,
}

impl SimParams {
    pub fn validate(
        &self,
        check: &Check,
        control_period_s: f64,
        pid_period_s: f64,
    ) -> Result<(), ScenarioError> {
        check.positive("physics_dt_s", self.physics_dt_s, 0.01, "s")?;
        if pid_period_s + 1e-12 < self.physics_dt_s {
            return Err(check.error(
                "physics_dt_s",
                format!(
                    "= {}: must not exceed robot.pid_period_s = {pid_period_s}",
                    self.physics_dt_s
                ),
            ));
        }
        for (name, period) in [
            ("robot.pid_period_s", pid_period_s),
            ("robot.control_period_s", control_period_s),
        ] {
            let ratio = period / self.physics_dt_s;
            if (ratio - ratio.round()).abs() > 1e-6 {
                return Err(check.error(
                    "physics_dt_s",
                    format!(
                        "= {}: {name} = {period} must be a whole number of physics steps",
                        self.physics_dt_s
                    ),
                ));
            }
        }
        check.count("solver_iterations", self.solver_iterations as u64, 1, 100)?;
        check.positive("gravity_m_s2", self.gravity_m_s2, 100.0, "m/s^2")?;
        check.positive("foot_friction", self.foot_friction, 10.0, "")?;
        check.positive("wheel_friction", self.wheel_friction, 10.0, "")?;
        check.within(
            "start_posture_jitter_rad",
            self.start_posture_jitter_rad,
            0.0,
            0.3,
            "rad",
        )?;
        let c = check.at("imperfections");
        let i = &self.imperfections;
        c.within(
            "encoder_noise_counts",
            i.encoder_noise_counts,
            0.0,
            100.0,
            "counts",
        )?;
        c.within("command_latency_s", i.command_latency_s, 0.0, 0.5, "s")?;
        c.within("backlash_rad", i.backlash_rad, 0.0, 0.2, "rad")?;
        c.within(
            "left_leg_length_scale",
            i.left_leg_length_scale,
            0.8,
            1.2,
            "",
        )?;
        c.within("left_leg_mass_scale", i.left_leg_mass_scale, 0.5, 2.0, "")?;
        c.within(
            "handle_stiffness_n_per_m",
            i.handle_stiffness_n_per_m,
            0.0,
            1e7,
            "N/m",
        )?;
        if i.handle_stiffness_n_per_m > 0.0 && i.handle_stiffness_n_per_m < 100.0 {
            return Err(c.error(
                "handle_stiffness_n_per_m",
                "is below 100 N/m: the cart would fold; use 0 for rigid bars",
            ));
        }
        check.why(self, &self.why)
    }
}
