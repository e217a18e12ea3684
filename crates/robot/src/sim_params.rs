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
    /// Zero error of both ankle encoders: they read 0 where the ankle is at this angle (a
    /// calibration error, signed like the joint angle). The PID then holds each ankle this
    /// far from its commanded angle, and the controller reads the ankle this much short.
    /// Posture and height, read at the hand and shoulder, are untouched. Not in the paper; a
    /// measure of how much ankle error a learned gait tolerates (results/README.md).
    #[serde(default, skip_serializing_if = "crate::validate::is_zero")]
    pub ankle_encoder_zero_rad: f64,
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
            ankle_encoder_zero_rad: 0.0,
        }
    }
}

impl Imperfections {
    /// Checks each imperfection's range; `c` is the imperfections section. The handle
    /// stiffness's lower bound for non-rigid bars is checked by `SimParams::validate`, after
    /// the world section.
    pub fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.within(
            "encoder_noise_counts",
            self.encoder_noise_counts,
            0.0,
            100.0,
            "counts",
        )?;
        c.within("command_latency_s", self.command_latency_s, 0.0, 0.5, "s")?;
        c.within("backlash_rad", self.backlash_rad, 0.0, 0.2, "rad")?;
        c.within(
            "ankle_encoder_zero_rad",
            self.ankle_encoder_zero_rad,
            -0.2,
            0.2,
            "rad",
        )?;
        c.within(
            "left_leg_length_scale",
            self.left_leg_length_scale,
            0.8,
            1.2,
            "",
        )?;
        c.within(
            "left_leg_mass_scale",
            self.left_leg_mass_scale,
            0.5,
            2.0,
            "",
        )?;
        c.within(
            "handle_stiffness_n_per_m",
            self.handle_stiffness_n_per_m,
            0.0,
            1e7,
            "N/m",
        )?;
        Ok(())
    }

    /// True when every imperfection is at its default (zero, or one for the scales): the model
    /// robot.
    pub fn is_none(&self) -> bool {
        *self == Imperfections::default()
    }
}

/// A shove: a horizontal impulse at the torso's centre of mass at one instant of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// When, in seconds since the episode started.
    pub time_s: f64,
    /// The impulse, along the ground, positive forward (the walking direction).
    pub impulse_n_s: f64,
}

/// The world the robot walks in, beyond a flat, still floor. All zero (and no pushes) is the
/// flat lab floor of the paper.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// The ground's and the cart's path's incline, degrees, positive uphill in the walking
    /// direction. Simulated by tilting gravity: the world frame stays on the ground.
    #[serde(default)]
    pub slope_deg: f64,
    /// Amplitude of a seeded uneven ground under the feet and the wheels: heights drawn
    /// uniformly in +- this every `ROUGHNESS_SPACING_M`, straight in between; each episode
    /// (each seeded reset) draws its own ground.
    #[serde(default)]
    pub ground_roughness_m: f64,
    /// Shoves at the torso, in time order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pushes: Vec<Push>,
}

/// Horizontal spacing of the uneven ground's drawn heights.
pub const ROUGHNESS_SPACING_M: f64 = 0.05;
/// Largest slope the simulator accepts, degrees either way.
pub const MAX_SLOPE_DEG: f64 = 15.0;

impl World {
    /// True for the paper's flat, level floor with no pushes (the default world).
    pub fn is_flat_and_still(&self) -> bool {
        *self == World::default()
    }

    /// The slope in radians.
    pub fn slope_rad(&self) -> f64 {
        self.slope_deg.to_radians()
    }

    /// Checks the slope (within +- `MAX_SLOPE_DEG`), the roughness (0 to 0.05 m) and each push
    /// (time 0 to 1e6 s, in time order; impulse within +- 100 N s).
    pub fn validate(&self, check: &Check) -> Result<(), ScenarioError> {
        check.within(
            "slope_deg",
            self.slope_deg,
            -MAX_SLOPE_DEG,
            MAX_SLOPE_DEG,
            "degrees (positive uphill)",
        )?;
        check.within(
            "ground_roughness_m",
            self.ground_roughness_m,
            0.0,
            0.05,
            "m",
        )?;
        let mut last = 0.0;
        for (i, push) in self.pushes.iter().enumerate() {
            let c = check.at(&format!("pushes[{i}]"));
            c.within("time_s", push.time_s, 0.0, 1.0e6, "s")?;
            if push.time_s < last {
                return Err(c.error("time_s", "must not come before the previous push's"));
            }
            last = push.time_s;
            c.within("impulse_n_s", push.impulse_n_s, -100.0, 100.0, "N s")?;
        }
        Ok(())
    }

    /// Refuse pushes after the end of a run of `duration_s` (they would never happen).
    pub fn check_pushes_within(&self, check: &Check, duration_s: f64) -> Result<(), ScenarioError> {
        for (i, push) in self.pushes.iter().enumerate() {
            if push.time_s >= duration_s {
                return Err(check.at(&format!("pushes[{i}]")).error(
                    "time_s",
                    format!(
                        "= {}: the run lasts {duration_s} s, so this push would never happen",
                        push.time_s
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The shipped scenarios' `solver_pgs_iterations`, for a scenario written before the field
/// existed (its reason is in `scenarios/paper.json`).
fn default_solver_pgs_iterations() -> u32 {
    5
}

/// Simulator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimParams {
    /// The physics step.
    pub physics_dt_s: f64,
    /// rapier's velocity solver iterations per step (its substeps).
    pub solver_iterations: u32,
    /// rapier's Gauss-Seidel passes per substep (`num_internal_pgs_iterations`).
    #[serde(default = "default_solver_pgs_iterations")]
    pub solver_pgs_iterations: u32,
    /// Magnitude of gravity, m/s^2 (tilted by `world.slope_deg`).
    pub gravity_m_s2: f64,
    /// Coulomb friction coefficient between feet and ground.
    pub foot_friction: f64,
    /// Coulomb friction coefficient between the cart's wheels and the ground.
    pub wheel_friction: f64,
    /// The ground contacts' stiffness and damping, as rapier's soft-constraint natural
    /// frequency and damping ratio (the contact behaves as a spring and damper of this
    /// frequency and ratio on the mass it holds).
    pub contact_natural_frequency_hz: f64,
    /// Damping ratio of the ground contacts' soft constraint (dimensionless, 1 is critical).
    pub contact_damping_ratio: f64,
    /// A seeded reset tilts the standing robot's torso by a uniform random angle in
    /// +- this, so episodes do not all start identically.
    pub start_posture_jitter_rad: f64,
    /// How the emulated "hardware" robot differs from the model; none by default.
    #[serde(default, skip_serializing_if = "Imperfections::is_none")]
    pub imperfections: Imperfections,
    /// Slope, uneven ground and pushes; the paper's flat, still floor by default.
    #[serde(default, skip_serializing_if = "World::is_flat_and_still")]
    pub world: World,
    /// Reasons for the values above, keyed by dotted field path.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub why: BTreeMap<String, String>,
}

impl SimParams {
    /// Checks every value, that the physics step is no longer than `pid_period_s`, and that
    /// `pid_period_s` and `control_period_s` (the robot's, s) are whole numbers of physics
    /// steps; `check` says which file and section we are in.
    pub fn validate(
        &self,
        check: &Check,
        control_period_s: f64,
        pid_period_s: f64,
    ) -> Result<(), ScenarioError> {
        self.validate_physics_dt(check, control_period_s, pid_period_s)?;
        self.validate_solver_and_contacts(check)?;
        let c = check.at("imperfections");
        let i = &self.imperfections;
        i.validate(&c)?;
        self.world.validate(&check.at("world"))?;
        if i.handle_stiffness_n_per_m > 0.0 && i.handle_stiffness_n_per_m < 100.0 {
            return Err(c.error(
                "handle_stiffness_n_per_m",
                "is below 100 N/m: the cart would fold; use 0 for rigid bars",
            ));
        }
        check.why(self, &self.why)
    }

    /// Check the physics step's range, that it is no longer than `pid_period_s`, and that
    /// both periods (s) are whole numbers of it.
    fn validate_physics_dt(
        &self,
        check: &Check,
        control_period_s: f64,
        pid_period_s: f64,
    ) -> Result<(), ScenarioError> {
        // Bounded below so a typo cannot make a run take forever (1e-9 s would be ten million
        // steps per simulated millisecond), above so contacts and the stiff joint loops stay
        // stable (results/BENCHMARKS.md measures the step against a 0.25 ms reference).
        check.within("physics_dt_s", self.physics_dt_s, 1.0e-4, 0.005, "s")?;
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
        Ok(())
    }

    /// Check the solver iterations, gravity, friction, contact softness and start jitter.
    fn validate_solver_and_contacts(&self, check: &Check) -> Result<(), ScenarioError> {
        check.count("solver_iterations", self.solver_iterations as u64, 1, 100)?;
        check.count(
            "solver_pgs_iterations",
            self.solver_pgs_iterations as u64,
            1,
            100,
        )?;
        check.positive("gravity_m_s2", self.gravity_m_s2, 100.0, "m/s^2")?;
        check.positive("foot_friction", self.foot_friction, 10.0, "")?;
        check.positive("wheel_friction", self.wheel_friction, 10.0, "")?;
        check.within(
            "contact_natural_frequency_hz",
            self.contact_natural_frequency_hz,
            10.0,
            10_000.0,
            "Hz",
        )?;
        check.within(
            "contact_damping_ratio",
            self.contact_damping_ratio,
            0.1,
            20.0,
            "",
        )?;
        check.within(
            "start_posture_jitter_rad",
            self.start_posture_jitter_rad,
            0.0,
            0.3,
            "rad",
        )?;
        Ok(())
    }
}
