//! A scenario: everything a run needs, read from one JSON file and validated as a whole.
//!
//! `robot` and `sim` describe the machine (crate `biped-robot`); the other sections are the
//! learning architecture of sections 3-4 of the paper: the gait the CPG starts from, the CMAC
//! sizes, which guardians are on, the critic weights, the actor's filter and exploration, the
//! pre-training and the learning run. `scenarios/paper.json` is the default and is embedded in
//! the binary; every value in it says why it was chosen.
//!
//! A scenario file may instead extend another and give only what it changes:
//! `{"extends": "paper", "cpg": {"size": {"resolutions": [12, 10, 10]}}, ...}`. `"extends"`
//! names an embedded scenario ([`EMBEDDED`]: every file of `scenarios/`, by its name) or a
//! file relative to the extending file's directory; the overlay is merged onto what it
//! extends as JSON Merge Patch (objects merge, anything else replaces, `null` removes), and
//! the result is parsed and validated as a whole scenario. `biped_robot::overlay` resolves the
//! chain and says why; [`Scenario::load`] and [`Scenario::embedded`] use it. A file without
//! `"extends"` is a whole scenario, read as it always was: `{}` alone lacks every field.
//!
//! Parsing rejects unknown fields, and validation checks every value; an error names the file,
//! the field and the allowed range.

use crate::randomise::RandomisedLearning;
use biped_robot::overlay::{self, Embedded, Origin, OverlayError};
use biped_robot::validate::{parse_json, parse_value, Check, ScenarioError};
use biped_robot::{RobotParams, SimParams};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The walking pattern asked for (section 4.1, Figure 11; section 4.2's ramp).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitParams {
    /// Desired step length S.
    pub step_length_m: f64,
    /// Walking period T (one full cycle: a step of each leg).
    pub period_s: f64,
    /// Step height H of the ideal gait.
    pub step_height_m: f64,
    /// The step-length command grows from zero to S over this time at the start of an
    /// episode and shrinks back to zero over the same time before its planned end.
    pub ramp_s: f64,
}

impl GaitParams {
    /// Check this section's values (the period against the control period).
    pub(crate) fn validate(&self, c: &Check, control_period_s: f64) -> Result<(), ScenarioError> {
        c.within(
            "step_length_m",
            self.step_length_m,
            -0.1,
            0.3,
            "m (the CPG's step length range, section 4.1)",
        )?;
        c.positive(
            "period_s",
            self.period_s,
            2.0,
            "s (the CPG's period range, section 4.1)",
        )?;
        c.within("step_height_m", self.step_height_m, 0.0, 0.2, "m")?;
        c.within("ramp_s", self.ramp_s, 0.0, 60.0, "s")?;
        if self.period_s < 4.0 * control_period_s {
            return Err(c.error("period_s", "must span at least four control periods"));
        }
        Ok(())
    }
}

/// Size of one CMAC: a resolution per input and a number of layers. The inputs and their
/// ranges are fixed by the paper; the sizes are for the user to change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmacSize {
    /// Cells per input, one entry per input in the CMAC's input order (section 4.1:
    /// how many distinct values the CMAC tells apart on that input).
    pub resolutions: Vec<usize>,
    /// Number of generalisation layers, each a "boxes" network shifted against the others.
    pub layers: usize,
}

/// A TD critic (eqs. 4-6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticParams {
    /// Size of the critic's CMAC; its inputs are those of the guardian it belongs to.
    pub size: CmacSize,
    /// Discount gamma of eq. (4).
    pub gamma: f64,
    /// Learning rate beta of eq. (6).
    pub beta: f64,
}

/// How the CMAC layers of the CPG's periodic phase input are shifted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseShifts {
    /// Layer i shifted by i cells, the paper's "box size / layers" rule as on a line. With
    /// a resolution that the layer count does not divide (10 cells, 4 layers), every layer's
    /// short box at the seam falls in the same part of the period.
    Uniform,
    /// Layer i shifted by round(i R / L) cells, spreading the short boxes evenly round the
    /// period (the paper's "irregular shifting distances"): both halves of the period, and
    /// so both legs, are represented alike.
    Balanced,
}

/// The central pattern generator (section 3.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpgParams {
    /// Phase, walking period, step length.
    pub size: CmacSize,
    /// Layer shifts of the phase input.
    pub phase_shifts: PhaseShifts,
    /// Learning rate alpha of eq. (1).
    pub alpha: f64,
    /// How the CPG learns from the guardians' corrective actions (section 3.1 offers both):
    /// `reinforcement` folds them into eq. (1) only; `supervised` also moves the CPG towards
    /// the corrected action by LMS while a guardian intervenes.
    pub learn_from_guardians: GuardianLearning,
    /// LMS rate for `supervised`.
    pub supervised_alpha: f64,
    /// With `supervised`, a guardian's correction is learned only once the episode has gone on
    /// this long after it without failing: section 3.1 makes the choice of learning from a
    /// teacher depend on "the reliability and accuracy of each peripheral controller", and a
    /// correction made while the robot was falling anyway taught the CPG nothing right. 0
    /// learns every correction at once. Required: the field's old default, 0, was not the
    /// shipped 2 s, and every checkpoint this program reads was written with the field.
    pub teacher_trust_delay_s: f64,
}

impl CpgParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        size_ok(&c.at("size"), &self.size, 3)?;
        c.within("alpha", self.alpha, 0.0, 1.0, "")?;
        c.within("supervised_alpha", self.supervised_alpha, 0.0, 1.0, "")?;
        c.within(
            "teacher_trust_delay_s",
            self.teacher_trust_delay_s,
            0.0,
            10.0,
            "s",
        )?;
        Ok(())
    }
}

/// How the CPG learns from the guardians' corrective actions (`CpgParams::learn_from_guardians`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GuardianLearning {
    /// Through eq. (1) alone: the corrections are part of the action y the CPG is moved towards.
    Reinforcement,
    /// Also by LMS towards the guardians' mean action while they intervene; eq. (1) then
    /// reinforces only the exploration, y - mu.
    Supervised,
}

/// The posture guardian (section 3.2, Figure 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureParams {
    /// Whether the posture guardian is registered (its action CMAC and its critic).
    pub enabled: bool,
    /// Intervenes when |posture| exceeds this (section 4.2: pi/20).
    pub threshold_rad: f64,
    /// Inputs p(t), p(t-1), p(t-2) are truncated at +- this (section 4.1: pi/5).
    pub clip_rad: f64,
    /// Size of the posture action CMAC.
    pub size: CmacSize,
    /// Learning rate alpha of eq. (1) for the posture CMAC's corrections.
    pub alpha: f64,
    /// The posture TD critic (Figure 10), on the same inputs as the action CMAC.
    pub critic: CriticParams,
}

impl PostureParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.positive("clip_rad", self.clip_rad, 1.5, "rad")?;
        c.positive(
            "threshold_rad",
            self.threshold_rad,
            self.clip_rad,
            "rad (below clip_rad)",
        )?;
        size_ok(&c.at("size"), &self.size, 3)?;
        c.within("alpha", self.alpha, 0.0, 1.0, "")?;
        critic_ok(&c.at("critic"), &self.critic, 3)?;
        Ok(())
    }
}

/// The body height guardian (section 3.2, Figure 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightParams {
    /// Whether the height guardian is registered (its action CMAC and its critic).
    pub enabled: bool,
    /// Intervenes when the height leaves this band around its running average (section 4.2).
    pub band_m: f64,
    /// Time constant of the running average of the height.
    pub average_time_s: f64,
    /// Range of the CMAC's body height input.
    pub height_range_m: [f64; 2],
    /// Size of the height action CMAC.
    pub size: CmacSize,
    /// Learning rate alpha of eq. (1) for the height CMAC's corrections.
    pub alpha: f64,
    /// The height TD critic (Figure 10), on the same inputs as the action CMAC.
    pub critic: CriticParams,
}

impl HeightParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.positive("band_m", self.band_m, 0.5, "m")?;
        c.positive("average_time_s", self.average_time_s, 600.0, "s")?;
        let [lo, hi] = self.height_range_m;
        c.within("height_range_m[0]", lo, 0.0, 5.0, "m")?;
        if !(hi.is_finite() && hi > lo && hi <= 5.0) {
            return Err(c.error(
                "height_range_m[1]",
                format!("= {hi}: must exceed height_range_m[0] = {lo} and be at most 5 m"),
            ));
        }
        size_ok(&c.at("size"), &self.size, 2)?;
        c.within("alpha", self.alpha, 0.0, 1.0, "")?;
        critic_ok(&c.at("critic"), &self.critic, 2)?;
        Ok(())
    }
}

/// The step constraint (section 3.2, Figure 7): imaginary obstacles moving at the desired
/// walking speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepParams {
    /// Whether the step critic is registered.
    pub enabled: bool,
    /// Height of the imaginary obstacles, m: a foot at or above it clears them.
    pub obstacle_height_m: f64,
    /// Obstacle length = `obstacle_length_per_step` x S + `obstacle_length_offset_m`.
    pub obstacle_length_per_step: f64,
    /// Constant part of the obstacle length, m.
    pub obstacle_length_offset_m: f64,
    /// No obstacles while they would be shorter than this (small step-length commands).
    /// Required: the field's old default, 0, was not the shipped 0.01 m, and every checkpoint
    /// this program reads was written with the field.
    pub min_obstacle_length_m: f64,
}

impl StepParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.within("obstacle_height_m", self.obstacle_height_m, 0.0, 0.2, "m")?;
        c.within(
            "obstacle_length_per_step",
            self.obstacle_length_per_step,
            0.0,
            0.95,
            "(a fraction of S; the gaps must stay open)",
        )?;
        c.within(
            "obstacle_length_offset_m",
            self.obstacle_length_offset_m,
            0.0,
            0.2,
            "m",
        )?;
        c.within(
            "min_obstacle_length_m",
            self.min_obstacle_length_m,
            0.0,
            0.2,
            "m",
        )?;
        Ok(())
    }
}

/// The energy constraint (section 3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergyParams {
    /// Whether the energy critic is registered.
    pub enabled: bool,
    /// Reinforcement = -(energy in the control period) / this.
    pub energy_scale_j: f64,
}

impl EnergyParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        c.positive("energy_scale_j", self.energy_scale_j, 1e6, "J")?;
        Ok(())
    }
}

/// Foot placement from the body's lean, a controller beyond the paper's (see
/// `crate::foot_placement`); off when the section is absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootPlacementParams {
    /// Whether it acts (off: the paper's architecture).
    pub enabled: bool,
    /// The gains before learning: [b, m; g_p, m/rad; g_d, m s/rad].
    pub initial_gains: [f64; 3],
    /// How far the episode search perturbs each gain per unit of its sigma, in the gains'
    /// units.
    pub search_scale: [f64; 3],
    /// Largest |gain| the search may reach, per gain.
    pub gain_limits: [f64; 3],
    /// Largest change of the CPG's step-length input, m.
    pub max_change_m: f64,
    /// Time constant of the posture rate's low-pass filter, s.
    pub rate_filter_s: f64,
    /// The LMS rate, a control period, of the posture reference `p_0` while learning (0: the
    /// reference stays 0). Absent means 0, the default section's value and what a checkpoint
    /// written before the reference existed ran with.
    #[serde(default)]
    pub reference_rate: f64,
}

impl Default for FootPlacementParams {
    /// Off, as `scenarios/paper.json` has it by leaving the section out. The other values are
    /// not the shipped option's (`scenarios/foot-placement.json` searches other scales and
    /// learns the posture reference): a scenario that switches foot placement on gives the
    /// whole section. They stay as they are because `is_default` leaves a section equal to
    /// them out of the scenarios a run writes: changed, a run of `biped ablate`'s
    /// `no_foot_placement` (the shipped section, switched off) would no longer write it.
    fn default() -> Self {
        FootPlacementParams {
            enabled: false,
            initial_gains: [0.0; 3],
            search_scale: [0.01, 1.0, 0.05],
            gain_limits: [0.1, 5.0, 0.5],
            max_change_m: 0.15,
            rate_filter_s: 0.05,
            reference_rate: 0.0,
        }
    }
}

impl FootPlacementParams {
    /// Whether the section is the default one (off): then it is not written.
    pub fn is_default(&self) -> bool {
        *self == FootPlacementParams::default()
    }

    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        let units = ["m", "m/rad", "m s/rad"];
        for i in 0..3 {
            c.positive(
                &format!("gain_limits[{i}]"),
                self.gain_limits[i],
                100.0,
                units[i],
            )?;
            let lim = self.gain_limits[i];
            c.within(
                &format!("initial_gains[{i}]"),
                self.initial_gains[i],
                -lim,
                lim,
                units[i],
            )?;
            c.within(
                &format!("search_scale[{i}]"),
                self.search_scale[i],
                0.0,
                1e3,
                &format!("{} per unit of the search's sigma", units[i]),
            )?;
        }
        c.positive("max_change_m", self.max_change_m, 0.4, "m")?;
        c.positive("rate_filter_s", self.rate_filter_s, 10.0, "s")?;
        c.within(
            "reference_rate",
            self.reference_rate,
            0.0,
            1.0,
            "a control period",
        )?;
        Ok(())
    }
}

/// The bang-bang posture controller added for the hardware (section 4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BangBangParams {
    /// Whether the bang-bang controller is registered (the hardware phase switches it on).
    pub enabled: bool,
    /// Acts when |posture| exceeds this (section 4.3: pi/10).
    pub threshold_rad: f64,
    /// Size of its one-layer, low-resolution CMAC.
    pub size: CmacSize,
    /// Magnitude of its initial action at the hips (it learns from there).
    pub hip_action_rad: f64,
    /// Learning rate alpha of eq. (1) for its CMAC.
    pub alpha: f64,
}

impl BangBangParams {
    /// Check this section's values (its threshold against the posture guardian's clip).
    pub(crate) fn validate(&self, c: &Check, posture_clip_rad: f64) -> Result<(), ScenarioError> {
        c.positive(
            "threshold_rad",
            self.threshold_rad,
            posture_clip_rad,
            "rad (below posture.clip_rad)",
        )?;
        size_ok(&c.at("size"), &self.size, 3)?;
        c.within("hip_action_rad", self.hip_action_rad, 0.0, 0.5, "rad")?;
        c.within("alpha", self.alpha, 0.0, 1.0, "")?;
        Ok(())
    }
}

/// Weights of the total critic (Figure 10): a weighted average of the guardians' critics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticWeights {
    /// Weight of the posture critic; only enabled critics count, and the total is their
    /// weighted average.
    pub posture: f64,
    /// Weight of the body height critic.
    pub height: f64,
    /// Weight of the energy critic.
    pub energy: f64,
    /// Weight of the step (obstacle) critic.
    pub step: f64,
}

/// The exploration rule that turns the total critic into the scaled reinforcement r_hat and,
/// with the per-period search, sets the Gaussian's standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExplorationKind {
    /// Self Scaling Reinforcement (eqs. 9-15 and eq. 2).
    Ssr,
    /// The Stochastic Real-Valued unit (eqs. 7-8).
    Srv,
}

/// SSR's constants (eqs. 9-15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SsrSettings {
    /// lambda of eqs. (12)-(13), in (0, 1): the share of rmax and rmin kept at each control
    /// period (close to 1 forgets slowly).
    pub lambda: f64,
    /// gamma of eq. (15), in (0, 1): the averaging factor of sigma.
    pub gamma: f64,
    /// Search factor k: the Gaussian's standard deviation is k sigma.
    pub k: f64,
}

/// SRV's constants (eqs. 7-8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SrvSettings {
    /// Rate of the running average of r.
    pub rho: f64,
    /// Search factor k of eq. (8): sigma = k (max(r) - r_bar).
    pub k: f64,
    /// Smallest sigma, rad, so that eq. (7) never divides by zero.
    pub sigma_floor: f64,
}

/// The actor (Figure 8) and its output stage (section 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActorParams {
    /// Which exploration rule scales the total critic.
    pub exploration: ExplorationKind,
    /// SSR's constants (used with `exploration = ssr`).
    pub ssr: SsrSettings,
    /// SRV's constants (used with `exploration = srv`).
    pub srv: SrvSettings,
    /// Exploration perturbations are generated as relative increments accumulated over time
    /// (a leaky accumulator with this time constant) rather than drawn afresh every period.
    pub exploration_time_constant_s: f64,
    /// Largest change of a joint command in one control period (relative actions).
    pub max_increment_rad: f64,
    /// Cut-off of the first-order low-pass filter at the joint level.
    pub filter_cutoff_hz: f64,
    /// The learning strategy: over what the Gaussian unit's search is drawn and judged, and so
    /// how the CPG learns by reinforcement. `step`, the paper's reading (section 3.3): a draw
    /// every control period, and the CPG's eq. (1) every period; `episode`, our improvement
    /// (`crate::search`): a draw of the CPG's weights once per learning episode, judged over
    /// the whole walk, and no per-period eq. (1) for the CPG. Required (no default): the
    /// shipped scenarios choose `episode`, `scenarios/per-period-search.json` `step`. What
    /// learns under each is listed in `crate::controller`.
    pub search: SearchScope,
    /// The episode search's settings (used with `search = episode`). Required, as `search`
    /// is: the section's old default (k 0.01, alpha 0.5) was not the shipped one, and the
    /// section came with `search`, which every checkpoint this program reads has.
    pub episode_search: EpisodeSearchSettings,
}

impl ActorParams {
    /// Check this section's values (the filter against the control rate).
    pub(crate) fn validate(&self, c: &Check, control_period_s: f64) -> Result<(), ScenarioError> {
        let s = &self.ssr;
        c.at("ssr")
            .positive("lambda", s.lambda, 0.999_999, "(below 1)")?;
        c.at("ssr")
            .positive("gamma", s.gamma, 0.999_999, "(below 1)")?;
        c.at("ssr").within("k", s.k, 0.0, 100.0, "")?;
        let v = &self.srv;
        c.at("srv").positive("rho", v.rho, 1.0, "")?;
        c.at("srv").within("k", v.k, 0.0, 100.0, "")?;
        c.at("srv")
            .positive("sigma_floor", v.sigma_floor, 1.0, "rad")?;
        c.within(
            "exploration_time_constant_s",
            self.exploration_time_constant_s,
            0.0,
            10.0,
            "s",
        )?;
        c.positive("max_increment_rad", self.max_increment_rad, 1.0, "rad")?;
        let e = &self.episode_search;
        let ce = c.at("episode_search");
        ce.positive("lambda", e.lambda, 0.999_999, "(below 1)")?;
        ce.positive("gamma", e.gamma, 0.999_999, "(below 1)")?;
        ce.within("k", e.k, 0.0, 1.0, "rad per unit of sigma")?;
        ce.within("sigma_init", e.sigma_init, 0.0, 100.0, "")?;
        ce.within("alpha", e.alpha, 0.0, 10.0, "")?;
        ce.within(
            "cost_of_transport_weight",
            e.cost_of_transport_weight,
            0.0,
            10.0,
            "reinforcement per unit of cost of transport",
        )?;
        ce.within("trust_region_rad", e.trust_region_rad, 0.0, 0.5, "rad")?;
        let nyquist = 0.5 / control_period_s;
        c.positive(
            "filter_cutoff_hz",
            self.filter_cutoff_hz,
            nyquist,
            "Hz (up to half the control rate)",
        )?;
        Ok(())
    }
}

/// The scenario's choice of learning strategy (`ActorParams::search`); the controller holds
/// the strategy itself, `crate::controller::LearningStrategy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchScope {
    /// The paper's (section 3.3, Figures 8-9): the Gaussian unit draws a new action around the
    /// mean every control period with the exploration rule's sigma, and the CPG learns by
    /// eq. (1) every period (`LearningStrategy::PerPeriod`).
    Step,
    /// The CPG's weights are perturbed once per learning episode, in antithetic pairs, and
    /// learn by eq. (1) once per pair (`crate::search`); the per-period standard deviation is
    /// zero and the CPG has no per-period eq. (1) (`LearningStrategy::PerEpisode`).
    Episode,
}

/// SSR and eq. (1) at the scale of episodes (`crate::search`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSearchSettings {
    /// Eqs. (12)-(13), per episode.
    pub lambda: f64,
    /// Eq. (15), per episode.
    pub gamma: f64,
    /// The search factor k: each CPG weight is perturbed by k sigma (a standard deviation).
    pub k: f64,
    /// sigma of eq. (15) before any episode has been judged.
    pub sigma_init: f64,
    /// Eq. (1)'s rate for the episode's update.
    pub alpha: f64,
    /// A named option beyond the paper, off: the episode's reinforcement also pays this much
    /// per unit of the cost of transport the robot measured itself
    /// (`crate::search::sensed_cost_of_transport`). The paper keeps energy under 5 % of the
    /// total critic (section 3.3), so the search otherwise buys posture and height with
    /// energy. Absent means 0, the paper's total critic alone, which is what
    /// `scenarios/paper.json` ships by leaving it out (and what a checkpoint written before
    /// the option existed ran with).
    #[serde(default)]
    pub cost_of_transport_weight: f64,
    /// A named option beyond the paper (the shipped scenarios set 0.01, chosen on seeds 1-9;
    /// 0 is the paper's unbounded search): once the controller has been confirmed, the
    /// search's own updates may move each CPG weight at most this far from where that
    /// confirmation left it, in rad (a joint target, the sum of one weight per layer, at most
    /// the layer count times this). The guardians' corrections copied into the CPG are not
    /// bounded. See `crate::search`. Required in a scenario file: its old default, 0, was not
    /// the shipped 0.01. A checkpoint written before the option existed lacks it and ran
    /// unbounded: `crate::checkpoint` reads it as 0.
    pub trust_region_rad: f64,
}

/// Which networks pre-training (section 4.1) trains before learning starts
/// (`PretrainParams::scope`, `--pretrain`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PretrainScope {
    /// All three phases of section 4.1: the CPG by LMS on the ideal gaits, the posture CMAC
    /// with its two PD teachers (Figure 12), and the critics. The height guardian's action
    /// CMAC has no phase of its own: it learns only at `height.alpha`, in the posture phase
    /// and online.
    #[default]
    All,
    /// The CPG alone, by LMS on the ideal gaits: section 4.3's start of Figure 13 ("before
    /// this experiment only the CPG is pre-trained with reasonable joint positions"). The
    /// guardians' action CMACs and the critics start at zero and learn online.
    Cpg,
    /// Nothing: every CMAC starts at zero (the CPG too, so the robot starts by standing).
    #[serde(rename = "none")]
    Nothing,
}

impl PretrainScope {
    /// The scope's name as the scenario and `--pretrain` spell it.
    pub fn name(self) -> &'static str {
        match self {
            PretrainScope::All => "all",
            PretrainScope::Cpg => "cpg",
            PretrainScope::Nothing => "none",
        }
    }

    /// Whether the CPG is pre-trained (phase 1).
    pub fn trains_cpg(self) -> bool {
        self != PretrainScope::Nothing
    }

    /// Whether the posture CMAC and the critics are pre-trained (phases 2 and 3).
    pub fn trains_guardians_and_critics(self) -> bool {
        self == PretrainScope::All
    }

    /// The default, `all`: left out of the scenarios a run writes, so that they keep the
    /// bytes they had before the scope existed (an absent `pretrain.scope` reads as `all`).
    pub fn is_all(&self) -> bool {
        *self == PretrainScope::All
    }
}

impl std::fmt::Display for PretrainScope {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PretrainScope {
    type Err = String;

    /// `all`, `cpg` or `none`; anything else is refused in one line that lists them.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [
            PretrainScope::All,
            PretrainScope::Cpg,
            PretrainScope::Nothing,
        ]
        .into_iter()
        .find(|scope| scope.name() == s)
        .ok_or_else(|| format!("`{s}` is not a pre-training scope: all, cpg or none"))
    }
}

/// Pre-training (section 4.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PretrainParams {
    /// What is pre-trained: `all` (the default), `cpg` or `none` (see [`PretrainScope`]);
    /// `--pretrain` overrides it. Absent means `all`, and `all` is left out of the scenarios a
    /// run writes; `cpg` and `none` are written.
    #[serde(default, skip_serializing_if = "PretrainScope::is_all")]
    pub scope: PretrainScope,
    /// CPG by LMS on ideal gaits: step lengths and periods of the training grid.
    pub cpg_step_lengths_m: [f64; 2],
    /// Shortest and longest walking period T of the training grid, s.
    pub cpg_periods_s: [f64; 2],
    /// Points along each axis of the (S, T) grid, both ends included.
    pub cpg_grid_points: usize,
    /// Phases taken per gait period at each grid point, each jittered within its share of
    /// the period.
    pub cpg_phase_samples: usize,
    /// Passes of LMS over the whole grid.
    pub cpg_epochs: usize,
    /// LMS learning rate of the CPG's pre-training.
    pub cpg_alpha: f64,
    /// Posture CMAC with two PD teachers (Figure 12), in simulated seconds.
    pub posture_sim_s: f64,
    /// The posture CMAC's learning rate while it learns from the teachers.
    pub posture_alpha: f64,
    /// Each posture pre-training episode offsets both ankles by a constant drawn in +- this,
    /// so the robot falls forwards as well as backwards.
    pub posture_disturbance_rad: f64,
    /// PD teacher on the posture CMAC's ankle output.
    pub ankle_teacher_kp: f64,
    /// Its derivative gain, rad of ankle per rad/s of posture rate (its proportional gain,
    /// `ankle_teacher_kp`, is rad per rad).
    pub ankle_teacher_kd: f64,
    /// PD teacher on the CPG's step-length command.
    pub step_teacher_kp: f64,
    /// Its derivative gain, m of step length per rad/s of posture rate (its proportional
    /// gain, `step_teacher_kp`, is m per rad).
    pub step_teacher_kd: f64,
    /// Critics, with a standard deviation switching on at random times, in simulated seconds.
    pub critic_sim_s: f64,
    /// The standard deviation while it is switched on, rad.
    pub critic_sigma_rad: f64,
    /// Mean time between switches of the critic pre-training's standard deviation.
    pub critic_switch_mean_s: f64,
}

impl PretrainParams {
    /// Check this section's values.
    pub(crate) fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        let p = self;
        for (name, [a, b], lo, hi) in [
            ("cpg_step_lengths_m", p.cpg_step_lengths_m, -0.1, 0.3),
            ("cpg_periods_s", p.cpg_periods_s, 0.05, 2.0),
        ] {
            if !(a.is_finite() && b.is_finite() && a >= lo && b <= hi && a < b) {
                return Err(c.error(
                    name,
                    format!("= [{a}, {b}]: must be an increasing pair within [{lo}, {hi}]"),
                ));
            }
        }
        c.count("cpg_grid_points", p.cpg_grid_points as u64, 2, 1000)?;
        c.count("cpg_phase_samples", p.cpg_phase_samples as u64, 4, 10_000)?;
        c.count("cpg_epochs", p.cpg_epochs as u64, 1, 10_000)?;
        c.positive("cpg_alpha", p.cpg_alpha, 1.0, "")?;
        c.within("posture_sim_s", p.posture_sim_s, 0.0, 36_000.0, "s")?;
        c.within("posture_alpha", p.posture_alpha, 0.0, 1.0, "")?;
        c.within(
            "posture_disturbance_rad",
            p.posture_disturbance_rad,
            0.0,
            0.5,
            "rad",
        )?;
        c.within(
            "ankle_teacher_kp",
            p.ankle_teacher_kp,
            0.0,
            100.0,
            "rad/rad",
        )?;
        c.within(
            "ankle_teacher_kd",
            p.ankle_teacher_kd,
            0.0,
            10.0,
            "rad s/rad",
        )?;
        c.within("step_teacher_kp", p.step_teacher_kp, 0.0, 10.0, "m/rad")?;
        c.within("step_teacher_kd", p.step_teacher_kd, 0.0, 10.0, "m s/rad")?;
        c.within("critic_sim_s", p.critic_sim_s, 0.0, 36_000.0, "s")?;
        c.within("critic_sigma_rad", p.critic_sigma_rad, 0.0, 0.5, "rad")?;
        c.positive("critic_switch_mean_s", p.critic_switch_mean_s, 600.0, "s")?;
        Ok(())
    }
}

/// The learning run (sections 4.2-4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearningParams {
    /// Learning stops when one walk lasts this long (80 s in the paper).
    pub target_walk_s: f64,
    /// And in any case after this much simulated time.
    pub max_sim_hours: f64,
    /// fig13's average walking time is over this many most recent episodes.
    pub average_episodes: usize,
    /// Checkpoint every this much simulated time.
    pub checkpoint_every_sim_s: f64,
    /// A target walk made while learning counts only when the controller, frozen (learning
    /// and search off), then walks the target this many times in a row, from starts drawn
    /// apart from the learning episodes'.
    pub confirmation_walks: usize,
    /// After the first confirmed walk, keep learning this many simulated hours more, then
    /// confirm again (`biped learn --continue-sim-hours` sets it); 0 stops at the first.
    /// Absent means 0, as `scenarios/paper.json` ships it by leaving it out.
    #[serde(default)]
    pub continue_sim_hours: f64,
    /// Learning episodes on changed robots and worlds (a named option, off in the paper's
    /// scenario; `crate::randomise`).
    #[serde(default)]
    pub randomised: RandomisedLearning,
    /// A named option beyond the paper, off at 0: a confirmation counts only if, over its
    /// walks, the free foot entered a step obstacle at most this often per commanded step
    /// (the step critic's hits over the two steps a gait period the walks asked for), so that
    /// learning goes on until the frozen controller also clears the obstacles.
    #[serde(default, skip_serializing_if = "biped_robot::validate::is_zero")]
    pub confirmation_max_obstacle_hits_per_step: f64,
}

impl LearningParams {
    /// Check this section's values (the target walk against the gait's ramp).
    pub(crate) fn validate(&self, c: &Check, ramp_s: f64) -> Result<(), ScenarioError> {
        let l = self;
        c.positive("target_walk_s", l.target_walk_s, 36_000.0, "s")?;
        if l.target_walk_s < 2.0 * ramp_s {
            return Err(c.error(
                "target_walk_s",
                format!(
                    "must allow the step-length ramp up and down (2 x gait.ramp_s = {} s)",
                    2.0 * ramp_s
                ),
            ));
        }
        c.positive("max_sim_hours", l.max_sim_hours, 1000.0, "h")?;
        c.count("average_episodes", l.average_episodes as u64, 1, 100_000)?;
        c.positive("checkpoint_every_sim_s", l.checkpoint_every_sim_s, 1e6, "s")?;
        c.count("confirmation_walks", l.confirmation_walks as u64, 1, 1000)?;
        c.within("continue_sim_hours", l.continue_sim_hours, 0.0, 1000.0, "h")?;
        c.within(
            "confirmation_max_obstacle_hits_per_step",
            l.confirmation_max_obstacle_hits_per_step,
            0.0,
            1.0,
            "hits per step",
        )?;
        l.randomised.validate(&c.at("randomised"))?;
        Ok(())
    }
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name of the scenario; it is part of the default output directory, so it is 1 to 64
    /// letters, digits, `-`, `_` or `.`, not starting with `.`.
    pub name: String,
    /// What the scenario is for, in words.
    pub description: String,
    /// The default seed of every run of this scenario.
    pub seed: u64,
    /// The robot: links, cart, motors, PID loops, encoders and failure thresholds.
    pub robot: RobotParams,
    /// The simulator: physics settings, the world and the imperfections that make the simulated
    /// robot differ from the model.
    pub sim: SimParams,
    /// The walking pattern asked for.
    pub gait: GaitParams,
    /// The central pattern generator.
    pub cpg: CpgParams,
    /// The posture guardian.
    pub posture: PostureParams,
    /// The body height guardian.
    pub height: HeightParams,
    /// The step constraint.
    pub step: StepParams,
    /// The energy constraint.
    pub energy: EnergyParams,
    /// The bang-bang posture controller of the hardware phase.
    pub bang_bang: BangBangParams,
    /// Foot placement from the body's lean (beyond the paper; off when absent).
    #[serde(default, skip_serializing_if = "FootPlacementParams::is_default")]
    pub foot_placement: FootPlacementParams,
    /// Weights of the total critic.
    pub critic: CriticWeights,
    /// The actor, its exploration and its output stage.
    pub actor: ActorParams,
    /// Pre-training.
    pub pretrain: PretrainParams,
    /// The learning run.
    pub learning: LearningParams,
    /// Reasons for the values of the learning sections, keyed by dotted path.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub why: BTreeMap<String, String>,
}

/// The embedded default scenario, `scenarios/paper.json`.
pub const PAPER_JSON: &str = include_str!("../../../scenarios/paper.json");
/// How errors name the embedded default.
pub const PAPER_LABEL: &str = "<embedded scenarios/paper.json>";
/// The embedded robot of the hardware emulator, `scenarios/hardware.json` (an overlay of the
/// paper scenario).
pub const HARDWARE_JSON: &str = include_str!("../../../scenarios/hardware.json");
/// How errors name the embedded hardware scenario.
pub const HARDWARE_LABEL: &str = "<embedded scenarios/hardware.json>";
/// The shipped foot placement option, `scenarios/foot-placement.json` (for `biped ablate`'s
/// `foot_placement` variant; an overlay of the paper scenario).
pub const FOOT_PLACEMENT_JSON: &str = include_str!("../../../scenarios/foot-placement.json");
/// How errors name it.
pub const FOOT_PLACEMENT_LABEL: &str = "<embedded scenarios/foot-placement.json>";

/// Every scenario of `scenarios/`, embedded so that an overlay anywhere can extend it by name
/// (`"extends": "paper"`). Its name is the file's, and the scenario's own `name`.
pub const EMBEDDED: &[Embedded] = &[
    Embedded {
        name: "paper",
        label: PAPER_LABEL,
        text: PAPER_JSON,
    },
    Embedded {
        name: "hardware",
        label: HARDWARE_LABEL,
        text: HARDWARE_JSON,
    },
    Embedded {
        name: "foot-placement",
        label: FOOT_PLACEMENT_LABEL,
        text: FOOT_PLACEMENT_JSON,
    },
    Embedded {
        name: "symmetric-cpg",
        label: "<embedded scenarios/symmetric-cpg.json>",
        text: include_str!("../../../scenarios/symmetric-cpg.json"),
    },
    Embedded {
        name: "hardware-foot-placement",
        label: "<embedded scenarios/hardware-foot-placement.json>",
        text: include_str!("../../../scenarios/hardware-foot-placement.json"),
    },
    Embedded {
        name: "per-period-search",
        label: "<embedded scenarios/per-period-search.json>",
        text: include_str!("../../../scenarios/per-period-search.json"),
    },
];

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// A value is missing, malformed or out of range, or the file could not be read.
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
    /// What the scenario extends could not be resolved (no such embedded scenario, a file
    /// that cannot be read, a cycle, a base that is not a JSON object).
    #[error(transparent)]
    Overlay(#[from] OverlayError),
    /// No embedded scenario has this name.
    #[error("no embedded scenario is named `{name}` (embedded: {known})")]
    NoSuchEmbedded {
        /// The name asked for.
        name: String,
        /// The embedded scenarios' names.
        known: String,
    },
}

impl Scenario {
    /// Parse and validate a whole scenario (one that extends nothing); `label` names the file
    /// in errors.
    pub fn from_json(label: &str, text: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = parse_json(label, text)?;
        scenario.validate(label)?;
        Ok(scenario)
    }

    /// Parse and validate a scenario read from `origin`, resolving what it extends; `label`
    /// names it in errors. One that extends nothing is parsed as [`Scenario::from_json`]
    /// parses it; an overlay's errors name it with what it extends.
    pub fn from_text(label: &str, origin: Origin<'_>, text: &str) -> Result<Scenario, LoadError> {
        let Some(resolved) = overlay::resolve(label, origin, text, EMBEDDED)? else {
            return Ok(Scenario::from_json(label, text)?);
        };
        // A value out of range may come from any file of the chain: say which files they are.
        let label = format!("{label} (over {})", resolved.bases.join(" over "));
        let scenario: Scenario = parse_value(&label, resolved.value)?;
        scenario.validate(&label)?;
        Ok(scenario)
    }

    /// The embedded scenario `name` ([`EMBEDDED`]), resolved.
    pub fn embedded(name: &str) -> Result<Scenario, LoadError> {
        let Some(e) = EMBEDDED.iter().find(|e| e.name == name) else {
            return Err(LoadError::NoSuchEmbedded {
                name: name.to_string(),
                known: EMBEDDED
                    .iter()
                    .map(|e| e.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        Scenario::from_text(e.label, Origin::Embedded(e.name), e.text)
    }

    /// The embedded paper scenario.
    pub fn paper() -> Scenario {
        Scenario::embedded("paper")
            .expect("the embedded paper scenario is valid (a test checks it)")
    }

    /// This scenario as the hardware phase runs it (section 4.3): the bang-bang posture
    /// controller switched on, no randomised episodes, and foot placement's posture reference
    /// `p_0` kept as simulation learned it.
    pub fn for_hardware_phase(&self) -> Scenario {
        let mut s = self.clone();
        s.bang_bang.enabled = true;
        // The real robot is the one robot it is: no randomised episodes.
        s.learning.randomised.enabled = false;
        // `p_0` is the walk's own lean, learned as the mean posture while learning. The
        // hardware phase starts with walks that fall within seconds, whose mean posture is
        // the fall's, not the walk's: learned there it moved to 0.18 rad (seed 1, past
        // the posture band) and the walks shortened from 3.9 to 2.7 s over the hour; kept,
        // they started at 16.9 s and rose to 26 s (results/archive/README.md, "Declared before the hardware
        // phase was run on the report seeds with foot placement"). The gains go on being learned.
        s.foot_placement.reference_rate = 0.0;
        s
    }

    /// This scenario with foot placement learned as `scenarios/foot-placement.json` learns
    /// it: that scenario's `foot_placement` section and its randomised learning.
    pub fn with_foot_placement(&self) -> Scenario {
        let shipped = Scenario::embedded("foot-placement")
            .expect("the shipped foot placement scenario is valid (a test checks it)");
        let mut s = self.clone();
        s.foot_placement = shipped.foot_placement;
        s.learning.randomised = shipped.learning.randomised;
        s
    }

    /// The embedded hardware-emulator scenario.
    pub fn hardware() -> Scenario {
        Scenario::embedded("hardware")
            .expect("the embedded hardware scenario is valid (a test checks it)")
    }

    /// Read a scenario file (a regular file of at most
    /// [`biped_robot::input::MAX_SCENARIO_BYTES`], as is every file it extends), resolving
    /// what it extends; the embedded default for `None`.
    pub fn load(path: Option<&std::path::Path>) -> Result<Scenario, LoadError> {
        match path {
            None => Ok(Scenario::paper()),
            Some(p) => {
                let label = p.display().to_string();
                let text = biped_robot::input::read_text(
                    p,
                    biped_robot::input::MAX_SCENARIO_BYTES,
                    "a scenario",
                )
                .map_err(|e| ScenarioError {
                    file: label.clone(),
                    field: String::new(),
                    problem: e.problem(),
                })?;
                Scenario::from_text(&label, Origin::File(p), &text)
            }
        }
    }

    /// Check every value.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let top = Check::new(file);
        if self.name.trim().is_empty() {
            return Err(top.error("name", "is empty"));
        }
        // The name becomes part of the default output directory, results/runs/<command>-<name>-
        // seed<N>: a separator or `..` would put a run's files elsewhere.
        let plain = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
        if self.name.len() > 64 || !self.name.chars().all(plain) || self.name.starts_with('.') {
            return Err(top.error(
                "name",
                format!(
                    "= {:?}: must be 1 to 64 letters, digits, `-`, `_` or `.`, not starting with `.` \
                     (it names the default output directory)",
                    self.name
                ),
            ));
        }
        self.robot.validate(&top.at("robot"))?;
        self.sim.validate(
            &top.at("sim"),
            self.robot.control_period_s,
            self.robot.pid_period_s,
        )?;
        self.gait
            .validate(&top.at("gait"), self.robot.control_period_s)?;
        self.cpg.validate(&top.at("cpg"))?;
        self.posture.validate(&top.at("posture"))?;
        self.height.validate(&top.at("height"))?;
        self.step.validate(&top.at("step"))?;
        self.energy.validate(&top.at("energy"))?;
        self.bang_bang
            .validate(&top.at("bang_bang"), self.posture.clip_rad)?;
        self.foot_placement.validate(&top.at("foot_placement"))?;
        if !self.any_guardian_or_learning() {
            return Err(top.error("posture.enabled", "every peripheral controller is switched off, or nothing can learn (every learning rate is 0): refused"));
        }
        self.validate_critic_weights(&top.at("critic"))?;
        self.actor
            .validate(&top.at("actor"), self.robot.control_period_s)?;
        self.pretrain.validate(&top.at("pretrain"))?;
        self.learning
            .validate(&top.at("learning"), self.gait.ramp_s)?;
        top.why(self, &self.why)
    }

    /// The critic weights (section 3.3), against which guardians are enabled.
    fn validate_critic_weights(&self, c: &Check) -> Result<(), ScenarioError> {
        for (name, w) in [
            ("posture", self.critic.posture),
            ("height", self.critic.height),
            ("energy", self.critic.energy),
            ("step", self.critic.step),
        ] {
            c.within(name, w, 0.0, 1e3, "")?;
        }
        let total = self.critic_weight_total();
        if total <= 0.0 {
            return Err(c.error(
                "posture",
                "every enabled critic has weight 0: the total critic would be undefined",
            ));
        }
        let minor = (if self.energy.enabled {
            self.critic.energy
        } else {
            0.0
        }) + (if self.step.enabled {
            self.critic.step
        } else {
            0.0
        });
        let major = total - minor;
        if major > 0.0 && minor / total >= 0.05 {
            return Err(c.error(
                "energy",
                format!("energy and step weigh {:.1} % of the total critic: section 3.3 keeps them under 5 %", 100.0 * minor / total),
            ));
        }
        Ok(())
    }

    /// Sum of the weights of the enabled critics.
    pub fn critic_weight_total(&self) -> f64 {
        let mut total = 0.0;
        if self.posture.enabled {
            total += self.critic.posture;
        }
        if self.height.enabled {
            total += self.critic.height;
        }
        if self.energy.enabled {
            total += self.critic.energy;
        }
        if self.step.enabled {
            total += self.critic.step;
        }
        total
    }

    fn any_guardian_or_learning(&self) -> bool {
        let guardians = self.posture.enabled
            || self.height.enabled
            || self.step.enabled
            || self.energy.enabled
            || self.bang_bang.enabled;
        let supervised = self.cpg.learn_from_guardians == GuardianLearning::Supervised
            && self.cpg.supervised_alpha > 0.0;
        guardians
            && (self.cpg.alpha > 0.0
                || supervised
                || self.posture.alpha > 0.0
                || self.height.alpha > 0.0)
    }
}

fn size_ok(c: &Check, size: &CmacSize, inputs: usize) -> Result<(), ScenarioError> {
    if size.resolutions.len() != inputs {
        return Err(c.error(
            "resolutions",
            format!(
                "has {} entries: this CMAC has {inputs} inputs",
                size.resolutions.len()
            ),
        ));
    }
    for (i, r) in size.resolutions.iter().enumerate() {
        c.count(&format!("resolutions[{i}]"), *r as u64, 1, 10_000)?;
    }
    c.count("layers", size.layers as u64, 1, 32)
}

fn critic_ok(c: &Check, critic: &CriticParams, inputs: usize) -> Result<(), ScenarioError> {
    size_ok(&c.at("size"), &critic.size, inputs)?;
    c.within("gamma", critic.gamma, 0.0, 1.0, "")?;
    c.positive("beta", critic.beta, 1.0, "")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> Result<Scenario, ScenarioError> {
        let mut v: serde_json::Value = serde_json::from_str(PAPER_JSON).unwrap();
        edit(&mut v);
        Scenario::from_json("test.json", &v.to_string())
    }

    #[test]
    fn the_foot_placement_option_is_the_paper_with_its_two_sections() {
        let paper = Scenario::paper();
        assert!(
            !paper.foot_placement.enabled,
            "off in the paper's architecture"
        );
        let shipped = Scenario::embedded("foot-placement").unwrap();
        assert!(shipped.foot_placement.enabled);
        assert_eq!(
            shipped.foot_placement.initial_gains, [0.0; 3],
            "nothing hand-set"
        );
        assert!(shipped.learning.randomised.enabled);
        let mut variant = paper.with_foot_placement();
        assert_eq!(variant.foot_placement, shipped.foot_placement);
        assert_eq!(variant.learning.randomised, shipped.learning.randomised);
        // Apart from those two sections (and its name and words), the shipped file is the
        // paper scenario.
        variant.name = shipped.name.clone();
        variant.description = shipped.description.clone();
        variant.why = shipped.why.clone();
        assert_eq!(variant, shipped);
    }

    #[test]
    fn the_hardware_phase_keeps_the_posture_reference_and_learns_the_gains() {
        let shipped = Scenario::embedded("foot-placement").unwrap();
        assert!(shipped.foot_placement.reference_rate > 0.0);
        let hw = shipped.for_hardware_phase();
        assert_eq!(hw.foot_placement.reference_rate, 0.0, "p_0 kept");
        assert!(hw.bang_bang.enabled && !hw.learning.randomised.enabled);
        // Everything else of foot placement as learned in simulation: the search goes on.
        let mut back = hw.foot_placement.clone();
        back.reference_rate = shipped.foot_placement.reference_rate;
        assert_eq!(back, shipped.foot_placement);
    }

    #[test]
    fn the_embedded_scenarios_are_valid() {
        let paper = Scenario::paper();
        assert_eq!(paper.name, "paper");
        assert_eq!(paper.posture.threshold_rad, std::f64::consts::PI / 20.0);
        assert_eq!(paper.posture.clip_rad, std::f64::consts::PI / 5.0);
        assert_eq!(paper.posture.size.resolutions, vec![20, 20, 5]);
        assert_eq!(paper.cpg.size.resolutions, vec![10, 10, 10]);
        assert_eq!(paper.cpg.size.layers, 4);
        let hardware = Scenario::hardware();
        assert_eq!(
            hardware.robot.model, paper.robot.model,
            "the emulated robot is an instance of the same design"
        );
        assert_ne!(hardware.robot, paper.robot, "but not the model itself");
        assert!(!hardware.sim.imperfections.is_none());
    }

    #[test]
    fn an_unknown_field_is_refused_by_name() {
        let e = edited(|v| v["gait"]["speed"] = 1.0.into()).unwrap_err();
        assert_eq!(e.file, "test.json");
        assert_eq!(e.field, "gait.speed");
    }

    #[test]
    fn out_of_range_values_name_field_and_range() {
        let e = edited(|v| v["robot"]["thigh"]["mass_kg"] = (-2.0).into()).unwrap_err();
        assert_eq!(e.field, "robot.thigh.mass_kg");
        assert!(e.to_string().contains("allowed range"), "{e}");
        let e = edited(|v| v["sim"]["physics_dt_s"] = 0.0.into()).unwrap_err();
        assert_eq!(e.field, "sim.physics_dt_s");
        let e = edited(|v| v["gait"]["step_length_m"] = 0.5.into()).unwrap_err();
        assert_eq!(e.field, "gait.step_length_m");
        let e =
            edited(|v| v["cpg"]["size"]["resolutions"] = serde_json::json!([10, 10])).unwrap_err();
        assert_eq!(e.field, "cpg.size.resolutions");
    }

    #[test]
    fn a_name_that_is_not_a_plain_file_name_is_refused() {
        for bad in ["../../x", "a/b", "..", ".hidden", "x y", "a\\b"] {
            let e = edited(|v| v["name"] = bad.into()).unwrap_err();
            assert_eq!(e.field, "name", "{bad}");
        }
        assert!(edited(|v| v["name"] = "symmetric-cpg_2.1".into()).is_ok());
    }

    #[test]
    fn switching_off_every_controller_is_refused() {
        let e = edited(|v| {
            for g in ["posture", "height", "step", "energy", "bang_bang"] {
                v[g]["enabled"] = false.into();
            }
        })
        .unwrap_err();
        assert!(e.to_string().contains("switched off"), "{e}");
    }

    #[test]
    fn energy_and_step_stay_under_five_percent_of_the_critic() {
        assert!(edited(|v| v["critic"]["energy"] = 0.05.into()).is_err());
        let s = Scenario::paper();
        let minor = s.critic.energy + s.critic.step;
        assert!(minor / s.critic_weight_total() < 0.05);
    }
}
