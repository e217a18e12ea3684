//! Learning on a randomised robot: a named option (`learning.randomised`), not the paper's.
//! The paper learns on one robot; a controller learned so knows nothing of the robot next to
//! it (a heavier torso, a weaker motor, a slope). With this option each learning episode may
//! walk a changed robot or world instead of the scenario's own: the learning is the same
//! (eq. 1, the search, the guardians' supervision), only the physics it learns on varies, as
//! in domain randomisation (Tobin et al., IROS 2017; Peng et al., ICRA 2018). The controller
//! is never told what changed: its model of the robot stays the scenario's.
//!
//! An episode changes one thing at a time, as the robustness grid does
//! (`crate::robustness`): with probability `nominal_share` nothing, otherwise one of the
//! thirteen kinds below, drawn uniformly, with a magnitude uniform between none and the
//! setting's largest (either sign where the setting is two-sided). One change at a time keeps
//! a fall attributable and the walks learnable; every change at once at its full size is a
//! robot no one builds. One exception, off by default: `ankle_encoder_zero_rad` miscalibrates
//! the ankles of every changed episode on top of its one change (results/archive/README.md measured
//! that the learned gait falls with its ankles 0.02 rad off, and tried teaching it this way).
//!
//! The draw is seeded by the episode's start seed, so the two episodes of an episode-search
//! pair (which share that seed) walk the same changed robot and differ by the search's sign
//! alone. Confirmation walks, which decide `learned`, are always on the scenario's own robot.

use crate::robustness::{scale_masses, scale_torque_constants};
use crate::scenario::Scenario;
use biped_robot::validate::{Check, ScenarioError};
use biped_robot::Push;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// When learning episodes are randomised, and by how much at most.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomisedLearning {
    /// Off (the paper): every episode on the scenario's robot.
    pub enabled: bool,
    /// Only in the continued learning after the first confirmed walk
    /// (`learning.continue_sim_hours`); otherwise from the first learning episode.
    pub only_when_continuing: bool,
    /// Share of randomised-phase episodes on the scenario's own robot.
    pub nominal_share: f64,
    /// Every link's mass times 1 +- up to this.
    pub mass_scale: f64,
    /// The torso's mass times 1 + up to this.
    pub torso_mass_scale: f64,
    /// Every motor's torque constant times 1 +- up to this.
    pub torque_constant_scale: f64,
    /// The left leg's lengths times 1 - up to this.
    pub left_leg_short: f64,
    /// The left leg's masses times 1 + up to this.
    pub left_leg_heavy: f64,
    /// Gearbox backlash, up to this.
    pub backlash_rad: f64,
    /// Encoder noise (standard deviation in counts), up to this.
    pub encoder_noise_counts: f64,
    /// Command latency, up to this.
    pub latency_s: f64,
    /// The cart's axle friction times 1 + up to this.
    pub cart_drag_scale: f64,
    /// The feet's friction times 1 - up to this.
    pub foot_friction_scale: f64,
    /// A push at a random time of the walk, changing the robot's speed by +- up to this.
    pub push_speed_change_m_s: f64,
    /// Ground slope, +- up to this.
    pub slope_deg: f64,
    /// Uneven ground amplitude, up to this.
    pub ground_roughness_m: f64,
    /// Ankle encoders miscalibrated by a draw uniform in +- this, in every changed episode
    /// on top of its one change (an independent draw; 0, the default, draws nothing). It
    /// teaches the gait the ankle window results/archive/README.md measures; off unless set.
    #[serde(default, skip_serializing_if = "biped_robot::validate::is_zero")]
    pub ankle_encoder_zero_rad: f64,
}

impl Default for RandomisedLearning {
    /// Off; when switched on, changes of the robustness grid's sizes.
    fn default() -> Self {
        RandomisedLearning {
            enabled: false,
            only_when_continuing: true,
            nominal_share: 0.25,
            mass_scale: 0.05,
            torso_mass_scale: 0.10,
            torque_constant_scale: 0.10,
            left_leg_short: 0.01,
            left_leg_heavy: 0.05,
            backlash_rad: 0.006,
            encoder_noise_counts: 2.0,
            latency_s: 0.010,
            cart_drag_scale: 1.5,
            foot_friction_scale: 0.5,
            push_speed_change_m_s: 0.1,
            slope_deg: 2.0,
            ground_roughness_m: 0.005,
            ankle_encoder_zero_rad: 0.0,
        }
    }
}

impl RandomisedLearning {
    /// Every setting within the range the simulator accepts after one change of it (the
    /// robustness grid's sizes are well inside).
    pub fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.within("nominal_share", self.nominal_share, 0.0, 1.0, "")?;
        c.within("mass_scale", self.mass_scale, 0.0, 0.5, "")?;
        c.within("torso_mass_scale", self.torso_mass_scale, 0.0, 1.0, "")?;
        c.within(
            "torque_constant_scale",
            self.torque_constant_scale,
            0.0,
            0.5,
            "",
        )?;
        c.within("left_leg_short", self.left_leg_short, 0.0, 0.1, "")?;
        c.within("left_leg_heavy", self.left_leg_heavy, 0.0, 1.0, "")?;
        c.within("backlash_rad", self.backlash_rad, 0.0, 0.05, "rad")?;
        c.within(
            "encoder_noise_counts",
            self.encoder_noise_counts,
            0.0,
            20.0,
            "counts",
        )?;
        c.within("latency_s", self.latency_s, 0.0, 0.05, "s")?;
        c.within("cart_drag_scale", self.cart_drag_scale, 0.0, 10.0, "")?;
        c.within(
            "foot_friction_scale",
            self.foot_friction_scale,
            0.0,
            0.9,
            "",
        )?;
        c.within(
            "push_speed_change_m_s",
            self.push_speed_change_m_s,
            0.0,
            1.0,
            "m/s",
        )?;
        c.within("slope_deg", self.slope_deg, 0.0, 5.0, "degrees")?;
        c.within(
            "ground_roughness_m",
            self.ground_roughness_m,
            0.0,
            0.02,
            "m",
        )?;
        c.within(
            "ankle_encoder_zero_rad",
            self.ankle_encoder_zero_rad,
            0.0,
            0.1,
            "rad",
        )
    }

    /// Whether a learning episode is randomised, given whether learning is continuing.
    pub fn applies(&self, continuing: bool) -> bool {
        self.enabled && (continuing || !self.only_when_continuing)
    }

    /// The scenario a learning episode starting from `start_seed` walks on: `base` itself
    /// or `base` with one change (see the module docs). The result is not validated: every
    /// change stays within the ranges validation allows when the settings do.
    pub fn draw(&self, base: &Scenario, start_seed: u64) -> Scenario {
        let mut s = base.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(start_seed ^ 0x7A_4D_0B_15_ED_5C_A1_E5);
        if rng.random::<f64>() < self.nominal_share {
            return s;
        }
        if self.ankle_encoder_zero_rad > 0.0 {
            // Its own stream, so that the one change drawn below is the same with it or without.
            let mut ankle = ChaCha8Rng::seed_from_u64(start_seed ^ 0x0A_2C_1E_5E_ED_0F_F5_E7);
            s.sim.imperfections.ankle_encoder_zero_rad =
                (2.0 * ankle.random::<f64>() - 1.0) * self.ankle_encoder_zero_rad;
        }
        let kind = rng.random_range(0..13u32);
        let u: f64 = rng.random();
        let signed = if rng.random::<bool>() { u } else { -u };
        match kind {
            0 => scale_masses(&mut s, 1.0 + signed * self.mass_scale),
            1 => s.robot.torso.mass_kg *= 1.0 + u * self.torso_mass_scale,
            2 => scale_torque_constants(&mut s, 1.0 + signed * self.torque_constant_scale),
            3 => s.sim.imperfections.left_leg_length_scale *= 1.0 - u * self.left_leg_short,
            4 => s.sim.imperfections.left_leg_mass_scale *= 1.0 + u * self.left_leg_heavy,
            5 => {
                s.sim.imperfections.backlash_rad =
                    s.sim.imperfections.backlash_rad.max(u * self.backlash_rad)
            }
            6 => {
                s.sim.imperfections.encoder_noise_counts = s
                    .sim
                    .imperfections
                    .encoder_noise_counts
                    .max(u * self.encoder_noise_counts)
            }
            7 => {
                s.sim.imperfections.command_latency_s = s
                    .sim
                    .imperfections
                    .command_latency_s
                    .max(u * self.latency_s)
            }
            8 => s.robot.cart.axle_friction_n_m_s_per_rad *= 1.0 + u * self.cart_drag_scale,
            9 => s.sim.foot_friction *= 1.0 - u * self.foot_friction_scale,
            10 => {
                // Anywhere in the walk after the step-length ramp, before its end.
                let (from, to) = (base.gait.ramp_s, base.learning.target_walk_s - 1.0);
                let time_s = from + rng.random::<f64>() * (to - from).max(0.0);
                s.sim.world.pushes.push(Push {
                    time_s,
                    impulse_n_s: signed * self.push_speed_change_m_s * base.robot.robot_mass_kg(),
                });
                s.sim
                    .world
                    .pushes
                    .sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
            }
            11 => s.sim.world.slope_deg += signed * self.slope_deg,
            _ => {
                s.sim.world.ground_roughness_m = s
                    .sim
                    .world
                    .ground_roughness_m
                    .max(u * self.ground_roughness_m)
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_seeded_valid_and_mostly_one_change() {
        let base = Scenario::paper();
        let settings = RandomisedLearning {
            enabled: true,
            ..RandomisedLearning::default()
        };
        let mut nominal = 0;
        let mut changed_kinds = std::collections::BTreeSet::new();
        for seed in 0..400u64 {
            let s = settings.draw(&base, seed);
            assert_eq!(
                s,
                settings.draw(&base, seed),
                "the same seed, the same robot"
            );
            s.validate("a randomised episode").unwrap();
            if s == base {
                nominal += 1;
            } else {
                // Which part changed: the robot, the imperfections or the world.
                let parts = [
                    s.robot != base.robot,
                    s.sim.imperfections != base.sim.imperfections,
                    s.sim.world != base.sim.world,
                    s.sim.foot_friction != base.sim.foot_friction,
                ];
                assert_eq!(parts.iter().filter(|&&p| p).count(), 1, "seed {seed}");
                changed_kinds.insert(format!("{parts:?}"));
            }
        }
        // About a quarter nominal (binomial, 400 draws: 100 +- 9 standard deviation).
        assert!((60..140).contains(&nominal), "{nominal}");
        assert_eq!(changed_kinds.len(), 4);
        assert!(settings.applies(true) && !settings.applies(false));
        assert!(!RandomisedLearning::default().applies(true));
    }

    #[test]
    fn an_ankle_range_miscalibrates_every_changed_episode_and_leaves_its_one_change_alone() {
        let base = Scenario::paper();
        let without = RandomisedLearning {
            enabled: true,
            ..RandomisedLearning::default()
        };
        let with = RandomisedLearning {
            ankle_encoder_zero_rad: 0.015,
            ..without.clone()
        };
        let (mut changed, mut negative) = (0, 0);
        for seed in 0..200u64 {
            let (a, mut b) = (without.draw(&base, seed), with.draw(&base, seed));
            let zero = b.sim.imperfections.ankle_encoder_zero_rad;
            if a == base {
                assert_eq!(b, base, "seed {seed}: a nominal episode stays nominal");
                continue;
            }
            changed += 1;
            negative += (zero < 0.0) as u32;
            assert!(zero != 0.0 && zero.abs() <= 0.015, "seed {seed}: {zero}");
            b.validate("an ankle-randomised episode").unwrap();
            b.sim.imperfections.ankle_encoder_zero_rad = 0.0;
            assert_eq!(a, b, "seed {seed}: the same one change besides the ankles");
        }
        // Both signs drawn (binomial, about 150 changed draws).
        assert!(changed > 100 && negative > changed / 4 && negative < 3 * changed / 4);
    }
}
