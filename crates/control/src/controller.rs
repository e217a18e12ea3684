//! The whole architecture at one control period (Figure 3): the CPG and the guardians
//! propose, the actor averages and explores, the critics judge the transition, SSR (or SRV)
//! scales the total critic, and the CMACs learn by the rules of the chosen learning strategy.
//!
//! Order within a period, for the state x_k just read:
//! 1. the critics judge the transition x_{k-1} -> x_k (TD errors, eq. 4; the predefined energy
//!    and step critics); the total critic is their weighted average (Figure 10);
//! 2. the exploration rule turns it into the scaled reinforcement r_hat and the next sigma
//!    (eqs. 9-15, or SRV's eqs. 7-8);
//! 3. the CMACs that acted at x_{k-1} learn from the action y_{k-1} (below);
//! 4. the CPG and the guardians propose at x_k, the actor averages and draws y_k.
//!
//! # What learns, under each learning strategy
//!
//! The scenario's `actor.search` chooses one [`LearningStrategy`]; only its search runs.
//!
//! [`LearningStrategy::PerPeriod`] (`step`, the paper's, section 3.3): every period the
//! Gaussian unit draws y around the mean action mu with the exploration rule's sigma, and
//! - the CPG learns by eq. (1), `w += alpha r_hat (y - a)` at `cpg.alpha`; with `supervised`
//!   guardian learning only the exploration is reinforced, `y - mu`, and the guardians'
//!   corrections are learned by LMS (below);
//! - every guardian that acted learns by eq. (1) at its own rate (`posture.alpha`,
//!   `height.alpha`, `bang_bang.alpha`).
//!
//! [`LearningStrategy::PerEpisode`] (`episode`, ours, `crate::search`): sigma is 0 in every
//! period; the CPG's weights are perturbed once per learning episode and learn by eq. (1) once
//! per antithetic pair of episodes, from the whole walks' total critics, at
//! `actor.episode_search.alpha`. The CPG's per-period eq. (1) does not run (its exploration,
//! y - mu, is zero in every period: the search lives in the weights); `cpg.alpha` is unused.
//! Every guardian that acted still learns by eq. (1) at its own rate: with sigma 0 its y - a
//! is the other controllers' share of the action, section 3.3's eq. (3), learning from their
//! example weighted by r_hat. A guardian whose corrections are all zero (not pre-trained:
//! `pretrain.scope = cpg` or `none`) proposes exactly the action the average then takes, so
//! it has nothing to learn from, whatever its rate, unless another controller acts on its
//! joints. In the shipped scenarios `posture.alpha` = `height.alpha` = 0, so of the guardians
//! only the bang-bang controller of the hardware phase (section 4.3, `bang_bang.alpha` 0.3)
//! learns so.
//!
//! Under both:
//! - the posture and height TD critics learn (eqs. 4-6, at their `critic.beta`);
//! - the exploration rule's state (SSR's rmax, rmin and sigma; SRV's average) follows the
//!   total critic every period, and its r_hat is what the guardians' eq. (1) learns from
//!   (under `PerEpisode` its sigma draws nothing);
//! - with `cpg.learn_from_guardians = supervised` (the shipped scenarios), the CPG takes an
//!   LMS step at `cpg.supervised_alpha` towards the mean action while a guardian intervened,
//!   held back until the walk has gone on `cpg.teacher_trust_delay_s` without failing
//!   ([`Cpg::supervise`]). With `reinforcement` the CPG takes the guardians' corrections only
//!   through its own eq. (1), so under `PerEpisode` it does not take them at all.
//!
//! What learns also depends on the run's phase, [`Mode`]: nothing in evaluation, one part at
//! a time in pre-training (`crate::pretrain`).

use crate::actor::{mean_action, Actor};
use crate::context::{PostureHistory, StepContext};
use crate::cpg::{Cpg, CpgPretrainReport};
use crate::error::ControlError;
use crate::foot_placement::{FootPlacement, FootPlacementGains};
use crate::gait::ideal_support;
use crate::guardian::{Guardian, GuardianRole, Proposal};
use crate::guardians::{
    check_weights, BangBangGuardian, EnergyGuardian, HeightGuardian, PostureGuardian, StepGuardian,
};
pub use crate::guardians::{MAX_ANGLE_WEIGHT_RAD, MAX_CRITIC_WEIGHT};
use crate::scenario::{ExplorationKind, GuardianLearning, Scenario, SearchScope};
use crate::search::EpisodeSearch;
use biped_learn::{Exploration, ExplorationRule, SrvParams, SsrParams};
use biped_robot::{FailureReason, Leg, Sensors, LEG_JOINTS};
use serde::{Deserialize, Serialize};

/// What learns in the current phase of a run (see the module docs for what learns under
/// each learning strategy). Changed through [`Controller::set_mode`] only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The CPG's per-period learning: its eq. (1) (under `LearningStrategy::PerPeriod`) and
    /// the supervised copy of the guardians' corrections. The episode search is run by the
    /// learning loop (`crate::learning`), not in a period.
    pub cpg_learns: bool,
    /// The guardians' action CMACs' eq. (1) updates.
    pub guardians_learn: bool,
    /// The TD critics.
    pub critics_learn: bool,
    /// The exploration rule's state (SSR's rmax, rmin, sigma).
    pub exploration_learns: bool,
    /// Use this standard deviation instead of the rule's (pre-training).
    pub sigma_override_rad: Option<f64>,
    /// Use this scaled reinforcement for the guardians instead of the rule's (pre-training
    /// with a trusted teacher: "the reinforcement is always equal to 1", eq. 3).
    pub guardian_r_hat_override: Option<f64>,
}

impl Mode {
    /// The learning run of section 4.2: everything learns.
    pub fn learning() -> Mode {
        Mode {
            cpg_learns: true,
            guardians_learn: true,
            critics_learn: true,
            exploration_learns: true,
            sigma_override_rad: None,
            guardian_r_hat_override: None,
        }
    }

    /// Evaluation: nothing learns and sigma is zero.
    pub fn evaluation() -> Mode {
        Mode {
            cpg_learns: false,
            guardians_learn: false,
            critics_learn: false,
            exploration_learns: false,
            sigma_override_rad: Some(0.0),
            guardian_r_hat_override: None,
        }
    }
}

/// A registered guardian and the weight of its critic in the total critic.
struct Registered {
    guardian: Box<dyn Guardian>,
    /// Its critic's weight in the total critic (Figure 10); 0 leaves it out.
    critic_weight: f64,
    /// Whether it proposed at the last state, so learns from the action that followed.
    acted: bool,
}

/// How the CPG searches and learns by reinforcement: the one choice the scenario's
/// `actor.search` makes (the module docs list what learns under each). Only the chosen
/// strategy's search runs.
#[derive(Debug, Clone, PartialEq)]
pub enum LearningStrategy {
    /// `actor.search = step`, the paper's (section 3.3, Figures 8-9): the Gaussian unit
    /// explores every control period with the exploration rule's sigma, and the CPG learns by
    /// eq. (1) every period from that period's r_hat.
    PerPeriod,
    /// `actor.search = episode`, ours (`crate::search`): the search perturbs the CPG's
    /// weights once per learning episode and learns once per antithetic pair; no per-period
    /// exploration, and no per-period eq. (1) for the CPG.
    PerEpisode(EpisodeSearch),
}

impl LearningStrategy {
    /// The strategy a scenario chooses; the episode search's Gaussian unit is seeded from
    /// `seed`.
    pub fn new(s: &Scenario, seed: u64) -> Result<LearningStrategy, ControlError> {
        Ok(match s.actor.search {
            SearchScope::Step => LearningStrategy::PerPeriod,
            SearchScope::Episode => {
                LearningStrategy::PerEpisode(EpisodeSearch::new(&s.actor.episode_search, seed)?)
            }
        })
    }

    /// The scenario's name for it.
    pub fn scope(&self) -> SearchScope {
        match self {
            LearningStrategy::PerPeriod => SearchScope::Step,
            LearningStrategy::PerEpisode(_) => SearchScope::Episode,
        }
    }

    /// The episode search, under `PerEpisode`.
    pub fn episode_search(&self) -> Option<&EpisodeSearch> {
        match self {
            LearningStrategy::PerPeriod => None,
            LearningStrategy::PerEpisode(search) => Some(search),
        }
    }

    /// Whether the CPG learns by eq. (1) in every control period.
    pub fn cpg_learns_per_period(&self) -> bool {
        matches!(self, LearningStrategy::PerPeriod)
    }
}

/// What happened in one control period, for figures and statistics.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord {
    /// The state the action was chosen at.
    pub ctx: StepContext,
    /// The action y drawn by the Gaussian unit, and the filtered joint targets sent.
    pub action_rad: [f64; LEG_JOINTS],
    /// The joint targets sent, rad: y clamped to the command limits, rate-limited and
    /// low-pass filtered.
    pub targets_rad: [f64; LEG_JOINTS],
    /// How the transition into this state was judged: each critic, the total critic and its
    /// scaled value r_hat (eq. 9 for SSR, (r - r_bar) / sigma for SRV) the previous action
    /// learned from (0 at an episode's first period).
    pub judgement: Judgement,
    /// The standard deviation y was drawn with, rad.
    pub sigma_rad: f64,
    /// Whether the posture guardian intervened at this state.
    pub posture_acting: bool,
    /// Whether the free foot hit an obstacle in the transition into this state.
    pub obstacle_hit: bool,
    /// The foot placement controller's change of the CPG's step-length input, m (0 without
    /// it; `crate::foot_placement`).
    pub step_length_change_m: f64,
}

/// How the last transition was judged (failures included): the critics, the total critic,
/// and the scaled reinforcement eq. (1) learned from. See [`Controller::last_judgement`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Judgement {
    /// What each of the paper's critics said.
    pub critiques: Critiques,
    /// The total critic (Figure 10).
    pub total_critic: f64,
    /// The scaled total critic; 0 when there was no previous action to learn from.
    pub r_hat: f64,
    /// SSR's range after this judgement (rmin, rmax); both 0 under SRV.
    pub ssr_range: (f64, f64),
}

/// What each of the paper's four critics (section 3.2) said of one transition, before the
/// weighting of Figure 10; `None` where the guardian is not registered or gave no critique.
/// A guardian of role `Other` is not listed (its weight still counts in the total critic).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Critiques {
    /// The posture critic's TD error (eq. 4).
    pub posture: Option<f64>,
    /// The height critic's TD error (eq. 4).
    pub height: Option<f64>,
    /// The step-obstacle critic's reinforcement.
    pub step: Option<f64>,
    /// The energy critic's reinforcement.
    pub energy: Option<f64>,
}

/// The learning architecture. Its state is reached through methods that keep it whole: the
/// mode only through [`Controller::set_mode`] (which tells every guardian whether its critic
/// learns), the CPG's weights only through learning, pre-training and [`Controller::load`]
/// (so an episode search's perturbation under way stays the one it drew), the guardians only
/// through [`Controller::register`] and [`Controller::unregister`].
pub struct Controller {
    /// The central pattern generator.
    cpg: Cpg,
    /// The registered guardians, in registration order.
    guardians: Vec<Registered>,
    /// The exploration rule (SSR or SRV) that scales the total critic.
    exploration: ExplorationRule,
    /// The learning strategy (`actor.search`).
    strategy: LearningStrategy,
    /// The Gaussian unit and the joint-level output stage.
    actor: Actor,
    /// Foot placement from the body's lean, when `foot_placement.enabled` (beyond the
    /// paper; `crate::foot_placement`).
    foot_placement: Option<FootPlacement>,
    control_period_s: f64,
    /// What learns at present.
    mode: Mode,
    supervised: Option<f64>,
    teacher_trust_delay_s: f64,
    period_s: f64,
    limits_rad: [[f64; 2]; LEG_JOINTS],
    history: PostureHistory,
    previous_action: Option<[f64; LEG_JOINTS]>,
    previous_mean: [f64; LEG_JOINTS],
    previous_guarded: bool,
    obstacle_hit: bool,
    judgement: Judgement,
    last_record: Option<StepRecord>,
    /// Reused every period for the guardians' proposals.
    proposals: Vec<Proposal>,
}

/// Build the exploration rule a scenario asks for.
pub fn exploration_rule(s: &Scenario) -> Result<ExplorationRule, ControlError> {
    Ok(match s.actor.exploration {
        ExplorationKind::Ssr => ExplorationRule::ssr(SsrParams {
            lambda: s.actor.ssr.lambda,
            gamma: s.actor.ssr.gamma,
            k: s.actor.ssr.k,
            r_max_init: 0.0,
            r_min_init: 0.0,
            sigma_init: 0.0,
        })?,
        ExplorationKind::Srv => ExplorationRule::srv(SrvParams {
            rho: s.actor.srv.rho,
            k: s.actor.srv.k,
            r_max_init: 0.0,
            r_bar_init: 0.0,
            sigma_floor: s.actor.srv.sigma_floor,
        })?,
    })
}

impl Controller {
    /// The architecture of a scenario: the CPG (untrained) and the enabled guardians.
    pub fn new(s: &Scenario, seed: u64) -> Result<Controller, ControlError> {
        let cpg = Cpg::new(&s.cpg.size, s.cpg.phase_shifts, s.cpg.alpha)?;
        let mut c = Controller {
            cpg,
            guardians: Vec::new(),
            exploration: exploration_rule(s)?,
            strategy: LearningStrategy::new(s, seed)?,
            actor: Actor::new(&s.actor, s.robot.control_period_s, seed),
            foot_placement: s
                .foot_placement
                .enabled
                .then(|| FootPlacement::new(&s.foot_placement, seed)),
            control_period_s: s.robot.control_period_s,
            mode: Mode::learning(),
            supervised: (s.cpg.learn_from_guardians == GuardianLearning::Supervised)
                .then_some(s.cpg.supervised_alpha),
            teacher_trust_delay_s: s.cpg.teacher_trust_delay_s,
            period_s: s.gait.period_s,
            limits_rad: std::array::from_fn(|i| {
                let j = s.robot.joint(biped_robot::joint_at(i).1);
                [
                    j.lower_limit_rad - crate::actor::COMMAND_MARGIN_RAD,
                    j.upper_limit_rad + crate::actor::COMMAND_MARGIN_RAD,
                ]
            }),
            history: PostureHistory::default(),
            previous_action: None,
            previous_mean: [0.0; LEG_JOINTS],
            previous_guarded: false,
            obstacle_hit: false,
            judgement: Judgement::default(),
            last_record: None,
            proposals: Vec::new(),
        };
        if s.posture.enabled {
            c.register(
                Box::new(PostureGuardian::new(&s.posture)?),
                s.critic.posture,
            );
        }
        if s.height.enabled {
            c.register(
                Box::new(HeightGuardian::new(&s.height, s.robot.control_period_s)?),
                s.critic.height,
            );
        }
        if s.step.enabled {
            c.register(Box::new(StepGuardian::new(&s.step)), s.critic.step);
        }
        if s.energy.enabled {
            c.register(
                Box::new(EnergyGuardian::new(s.energy.energy_scale_j)),
                s.critic.energy,
            );
        }
        if s.bang_bang.enabled {
            c.register(
                Box::new(BangBangGuardian::new(&s.bang_bang, s.posture.clip_rad)?),
                0.0,
            );
        }
        Ok(c)
    }

    /// Add a guardian; `critic_weight` is its share of the total critic (0 for none).
    pub fn register(&mut self, guardian: Box<dyn Guardian>, critic_weight: f64) {
        self.guardians.push(Registered {
            guardian,
            critic_weight,
            acted: false,
        });
    }

    /// Remove the first guardian of this role (pre-training replaces the posture guardian
    /// with one that has a teacher), if registered.
    pub fn unregister(&mut self, role: GuardianRole) -> Option<Box<dyn Guardian>> {
        let i = self
            .guardians
            .iter()
            .position(|g| g.guardian.role() == role)?;
        Some(self.guardians.remove(i).guardian)
    }

    /// Change what learns; each guardian is told whether its critic learns.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
        for g in &mut self.guardians {
            g.guardian.set_learning(mode.critics_learn);
        }
    }

    /// What learns at present.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The learning strategy the scenario chose.
    pub fn strategy(&self) -> &LearningStrategy {
        &self.strategy
    }

    /// The central pattern generator.
    pub fn cpg(&self) -> &Cpg {
        &self.cpg
    }

    /// The exploration rule that scales the total critic, and its state.
    pub fn exploration(&self) -> &ExplorationRule {
        &self.exploration
    }

    /// The registered guardians, in registration order, each with its critic's weight in the
    /// total critic.
    pub fn guardians(&self) -> impl Iterator<Item = (&dyn Guardian, f64)> + '_ {
        self.guardians
            .iter()
            .map(|g| (g.guardian.as_ref(), g.critic_weight))
    }

    /// Pre-train the CPG by LMS on the ideal gaits of the scenario (section 4.1, phase 1 of
    /// `crate::pretrain`); `progress` is told the fraction done.
    pub fn pretrain_cpg(
        &mut self,
        s: &Scenario,
        seed: u64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<CpgPretrainReport, ControlError> {
        self.cpg
            .pretrain(&s.robot, s.gait.step_height_m, &s.pretrain, seed, progress)
    }

    /// The standard deviation of the next action: the mode's override, else the exploration
    /// rule's under `PerPeriod` and 0 under `PerEpisode` (whose search is in the weights).
    pub fn sigma_rad(&self) -> f64 {
        self.mode
            .sigma_override_rad
            .unwrap_or_else(|| match &self.strategy {
                LearningStrategy::PerPeriod => self.exploration.sigma(),
                LearningStrategy::PerEpisode(_) => 0.0,
            })
    }

    /// Whether the episode search is half-way through a pair (see `EpisodeSearch::mid_pair`);
    /// never under `PerPeriod`.
    pub fn search_mid_pair(&self) -> bool {
        self.strategy.episode_search().is_some_and(|s| s.mid_pair())
    }

    /// Before a learning episode: under `PerEpisode`, the episode search's perturbation;
    /// nothing under `PerPeriod`.
    pub fn begin_search_episode(&mut self) -> Result<(), ControlError> {
        if let LearningStrategy::PerEpisode(search) = &mut self.strategy {
            search.begin(&mut self.cpg, self.foot_placement.as_mut())?;
        }
        Ok(())
    }

    /// The controller has just been confirmed (see `EpisodeSearch::anchor`; nothing under
    /// `PerPeriod`).
    pub fn anchor_search(&mut self) {
        if let LearningStrategy::PerEpisode(search) = &mut self.strategy {
            search.anchor(&self.cpg);
        }
    }

    /// After a learning episode, under `PerEpisode`: judge it (`r`, see
    /// `crate::search::episode_reinforcement`) and, at the end of a pair, learn; `None`
    /// abandons it (an interrupted episode). Nothing under `PerPeriod`.
    pub fn end_search_episode(&mut self, r: Option<f64>) -> Result<(), ControlError> {
        if let LearningStrategy::PerEpisode(search) = &mut self.strategy {
            let fp = self.foot_placement.as_mut();
            match r {
                Some(r) => search.end(&mut self.cpg, fp, r)?,
                None => search.abandon(&mut self.cpg, fp),
            }
        }
        Ok(())
    }

    fn context(
        &self,
        sensors: Sensors,
        time_s: f64,
        phase: f64,
        step_length_m: f64,
        energy_j: f64,
    ) -> StepContext {
        let support_leg = if ideal_support(phase, Leg::Right) {
            Leg::Right
        } else {
            Leg::Left
        };
        StepContext {
            sensors,
            posture_history_rad: self.history.values(),
            time_s,
            phase,
            step_length_m,
            period_s: self.period_s,
            support_leg,
            energy_j,
            cpg_rad: [0.0; LEG_JOINTS],
        }
    }

    /// Start an episode from the sensors of a robot standing with `targets_rad`.
    pub fn begin_episode(&mut self, sensors: &Sensors, targets_rad: &[f64; LEG_JOINTS]) {
        let sensors = *sensors;
        self.history = PostureHistory::new(sensors.posture_rad);
        let ctx = self.context(sensors, 0.0, 0.0, 0.0, 0.0);
        for g in &mut self.guardians {
            g.guardian.begin_episode(&ctx);
            g.acted = false;
        }
        if let Some(fp) = &mut self.foot_placement {
            fp.begin_episode();
        }
        // Supervision still held from an episode that ended without failing is trusted.
        let _ = self.cpg.trust_until(f64::INFINITY);
        self.cpg.clear();
        self.actor.begin_episode(targets_rad);
        self.previous_action = None;
        self.previous_guarded = false;
        self.last_record = None;
    }

    /// Judge the transition into `ctx` and learn from the previous action.
    fn judge_and_learn(
        &mut self,
        ctx: &StepContext,
        failure: Option<FailureReason>,
    ) -> Result<(), ControlError> {
        let mut weighted = 0.0;
        let mut weights = 0.0;
        self.obstacle_hit = false;
        let mut critiques = Critiques::default();
        for g in &mut self.guardians {
            let critique = g.guardian.critique(ctx, failure)?;
            match g.guardian.role() {
                GuardianRole::Posture => critiques.posture = critique,
                GuardianRole::Height => critiques.height = critique,
                GuardianRole::StepObstacles => critiques.step = critique,
                GuardianRole::Energy => critiques.energy = critique,
                GuardianRole::Other => {}
            }
            if let Some(c) = critique {
                if g.guardian.role() == GuardianRole::StepObstacles && c < 0.0 {
                    self.obstacle_hit = true;
                }
                if g.critic_weight > 0.0 {
                    weighted += g.critic_weight * c;
                    weights += g.critic_weight;
                }
            }
        }
        let total = if weights > 0.0 {
            weighted / weights
        } else {
            0.0
        };
        self.judgement = Judgement {
            critiques,
            total_critic: total,
            r_hat: 0.0,
            ssr_range: (0.0, 0.0),
        };
        let Some(y) = self.previous_action else {
            return Ok(());
        };
        let r_hat = if self.mode.exploration_learns {
            self.exploration.observe(total)?
        } else {
            match &self.exploration {
                ExplorationRule::Ssr(s) => s.scale(total),
                ExplorationRule::Srv(_) => 0.0,
            }
        };
        self.judgement.r_hat = r_hat;
        if let ExplorationRule::Ssr(s) = &self.exploration {
            self.judgement.ssr_range = (s.r_min(), s.r_max());
        }
        if self.mode.cpg_learns {
            // The CPG's eq. (1) is the per-period strategy's; under the episode search the
            // CPG learns by reinforcement once per pair of episodes instead (`crate::search`).
            if self.strategy.cpg_learns_per_period() {
                // With supervised learning from the guardians, their corrections are learned
                // by LMS below, and eq. (1) reinforces only the exploration (y - mu);
                // otherwise eq. (1) as written, with y - a carrying the corrections too.
                let mean = self.supervised.map(|_| &self.previous_mean);
                self.cpg.learn(&y, mean, r_hat, &self.limits_rad)?;
            }
            if let (Some(alpha), true) = (self.supervised, self.previous_guarded) {
                self.cpg.supervise(
                    &self.previous_mean,
                    alpha,
                    &self.limits_rad,
                    ctx.time_s,
                    self.teacher_trust_delay_s,
                )?;
            }
            if failure.is_some() {
                self.cpg.distrust();
            } else {
                self.cpg.trust_until(ctx.time_s)?;
            }
        }
        // The guardians' own eq. (1), under both strategies (under the episode search, with
        // sigma 0, it is eq. (3): learning from the other controllers' share of the action).
        if self.mode.guardians_learn {
            let guardian_r_hat = self.mode.guardian_r_hat_override.unwrap_or(r_hat);
            for g in &mut self.guardians {
                if g.acted {
                    g.guardian.learn(&y, guardian_r_hat)?;
                }
            }
        }
        Ok(())
    }

    /// One control period: read (the sensors computed from the readings, and the energy
    /// drawn in the last period), judge, learn, act. Returns the joint targets to send.
    pub fn step(
        &mut self,
        sensors: &Sensors,
        energy_j: f64,
        time_s: f64,
        phase: f64,
        step_length_m: f64,
    ) -> Result<[f64; LEG_JOINTS], ControlError> {
        self.history.push(sensors.posture_rad);
        let mut ctx = self.context(*sensors, time_s, phase, step_length_m, energy_j);
        self.judge_and_learn(&ctx, None)?;
        let step_length_change_m = match &mut self.foot_placement {
            Some(fp) => fp.step_length_change_m(
                sensors.posture_rad,
                self.control_period_s,
                self.mode.cpg_learns,
            ),
            None => 0.0,
        };
        ctx.cpg_rad =
            self.cpg
                .output(phase, self.period_s, step_length_m + step_length_change_m)?;
        let mut proposals = std::mem::take(&mut self.proposals);
        proposals.clear();
        let mut posture_acting = false;
        let mut guarded = false;
        for g in &mut self.guardians {
            let p = g.guardian.act(&ctx)?;
            g.acted = p.is_some();
            if let Some(p) = p {
                guarded = true;
                if g.guardian.role() == GuardianRole::Posture {
                    posture_acting = true;
                }
                proposals.push(p);
            }
        }
        let mu = mean_action(&ctx.cpg_rad, &proposals);
        self.proposals = proposals;
        let sigma = self.sigma_rad();
        let (y, targets) = self.actor.act(&mu, sigma, &self.limits_rad)?;
        self.previous_action = Some(y);
        self.previous_mean = mu;
        self.previous_guarded = guarded;
        self.last_record = Some(StepRecord {
            ctx,
            action_rad: y,
            targets_rad: targets,
            judgement: self.judgement,
            sigma_rad: sigma,
            posture_acting,
            obstacle_hit: self.obstacle_hit,
            step_length_change_m,
        });
        Ok(targets)
    }

    /// How the last transition was judged, the terminal one of a failure included (a
    /// diagnostic: `crates/control/examples/reinforcement_trace.rs`).
    pub fn last_judgement(&self) -> &Judgement {
        &self.judgement
    }

    /// The last period's record.
    pub fn last_record(&self) -> Option<&StepRecord> {
        self.last_record.as_ref()
    }

    /// The episode failed with these sensors (none when the simulation diverged): the
    /// terminal critique and the last update.
    pub fn fail(
        &mut self,
        sensors: Option<&Sensors>,
        energy_j: f64,
        time_s: f64,
        phase: f64,
        step_length_m: f64,
        failure: FailureReason,
    ) -> Result<(), ControlError> {
        let sensors = match sensors {
            Some(s) => *s,
            None => self
                .last_record
                .map(|r| r.ctx.sensors)
                .ok_or_else(|| ControlError::Scenario("failure before the first step".into()))?,
        };
        let ctx = self.context(sensors, time_s, phase, step_length_m, energy_j);
        self.judge_and_learn(&ctx, Some(failure))?;
        self.previous_action = None;
        Ok(())
    }
}

/// Saved state of the learning modules (the CPG, every guardian, exploration, the Gaussian
/// unit's random stream).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// The CPG's CMAC.
    pub cpg: biped_learn::Cmac,
    /// Each guardian's saved state, keyed by its name.
    pub guardians: std::collections::BTreeMap<String, serde_json::Value>,
    /// The exploration rule and its state (rmax, rmin, sigma for SSR).
    pub exploration: ExplorationRule,
    /// The Gaussian unit, its random stream included.
    pub gaussian: biped_learn::GaussianUnit,
    /// The episode search's state, under `LearningStrategy::PerEpisode`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episode_search: Option<EpisodeSearch>,
    /// The foot placement controller's learned gains, when it is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_placement: Option<FootPlacementGains>,
}

impl Controller {
    /// Everything learned so far, for a checkpoint.
    pub fn save(&self) -> ControllerState {
        ControllerState {
            cpg: self.cpg.cmac.clone(),
            guardians: self
                .guardians
                .iter()
                .map(|g| (g.guardian.name().to_string(), g.guardian.save()))
                .collect(),
            exploration: self.exploration.clone(),
            gaussian: self.actor.gaussian.clone(),
            episode_search: self.strategy.episode_search().cloned(),
            foot_placement: self.foot_placement.as_ref().map(|f| f.gains()),
        }
    }

    /// Restore a saved state into a controller built from the same scenario. A guardian
    /// missing from the state keeps its fresh weights (e.g. the bang-bang controller added
    /// for the hardware phase). Refused, naming the field (`controller.cpg`, ...): a CMAC of
    /// another shape, a weight out of range ([`MAX_ANGLE_WEIGHT_RAD`] for the CPG and the
    /// guardians' actions, [`MAX_CRITIC_WEIGHT`] for critics), and an episode search whose
    /// rate or state is out of range.
    pub fn load(&mut self, state: &ControllerState) -> Result<(), ControlError> {
        if state.cpg.config() != self.cpg.cmac.config() {
            return Err(ControlError::Checkpoint(
                "field `controller.cpg`: the CPG CMAC is configured differently from the \
                 scenario's (`cpg.size`)"
                    .into(),
            ));
        }
        check_weights(&state.cpg, "controller.cpg", MAX_ANGLE_WEIGHT_RAD, " rad")?;
        if let Some(saved) = &state.episode_search {
            saved.validate("controller.episode_search", state.cpg.weights().len())?;
        }
        self.cpg.cmac = state.cpg.clone();
        for g in &mut self.guardians {
            if let Some(v) = state.guardians.get(g.guardian.name()) {
                g.guardian.load(v)?;
            }
        }
        self.exploration = state.exploration.clone();
        self.actor.gaussian = state.gaussian.clone();
        // A state saved without an episode search (pre-training, or under `PerPeriod`) leaves
        // the fresh one; under `PerPeriod` a saved search has nothing to restore into.
        if let (LearningStrategy::PerEpisode(mine), Some(saved)) =
            (&mut self.strategy, &state.episode_search)
        {
            *mine = mine.restored(saved);
        }
        // A state saved without foot placement (the paper's architecture, pre-training)
        // leaves its initial gains.
        if let (Some(fp), Some(gains)) = (&mut self.foot_placement, state.foot_placement) {
            let g = gains.to_array();
            let g = [g[0], g[1], g[2], gains.posture_reference_rad];
            if let Some(i) = g.iter().position(|x| !x.is_finite() || x.abs() > 100.0) {
                return Err(ControlError::Checkpoint(format!(
                    "field `controller.foot_placement`: gain {i} = {} is not a finite number \
                     within +-100",
                    g[i]
                )));
            }
            fp.set_gains(gains);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_robot::ENCODERS;
    use std::cell::Cell;
    use std::rc::Rc;

    /// A guardian with a fixed proposal and a fixed critique, counting its eq. (1) updates:
    /// the controller seen on its own, without any real constraint.
    struct Fixed {
        role: GuardianRole,
        proposal: Option<Proposal>,
        critique: Option<f64>,
        learned: Rc<Cell<u32>>,
    }

    impl Fixed {
        fn new(role: GuardianRole, proposal: Option<Proposal>, critique: Option<f64>) -> Fixed {
            Fixed {
                role,
                proposal,
                critique,
                learned: Rc::new(Cell::new(0)),
            }
        }
    }

    impl Guardian for Fixed {
        fn name(&self) -> &'static str {
            "fixed"
        }
        fn role(&self) -> GuardianRole {
            self.role
        }
        fn act(&mut self, _ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
            Ok(self.proposal)
        }
        fn acting(&self) -> bool {
            self.proposal.is_some()
        }
        fn critique(
            &mut self,
            _ctx: &StepContext,
            _failure: Option<FailureReason>,
        ) -> Result<Option<f64>, ControlError> {
            Ok(self.critique)
        }
        fn learn(
            &mut self,
            _applied_rad: &[f64; LEG_JOINTS],
            _r_hat: f64,
        ) -> Result<(), ControlError> {
            self.learned.set(self.learned.get() + 1);
            Ok(())
        }
    }

    const PAPER_ROLES: [GuardianRole; 4] = [
        GuardianRole::Posture,
        GuardianRole::Height,
        GuardianRole::StepObstacles,
        GuardianRole::Energy,
    ];

    /// The paper scenario's controller with its guardians taken out, and sensors of the
    /// robot standing with every joint at zero.
    fn bare() -> (Controller, Sensors) {
        bare_of(&Scenario::paper())
    }

    /// [`bare`] for the scenario `s`.
    fn bare_of(s: &Scenario) -> (Controller, Sensors) {
        let mut c = Controller::new(s, 1).unwrap();
        for role in PAPER_ROLES {
            c.unregister(role).unwrap();
        }
        assert!(c.guardians.is_empty());
        (c, Sensors::from_angles(&s.robot, &[0.0; ENCODERS]))
    }

    /// One evaluation period (sigma 0) at phase 0.25; its record.
    fn one_period(c: &mut Controller, sensors: &Sensors) -> StepRecord {
        c.set_mode(Mode::evaluation());
        c.begin_episode(sensors, &[0.0; LEG_JOINTS]);
        c.step(sensors, 0.0, 0.01, 0.25, 0.1).unwrap();
        *c.last_record().unwrap()
    }

    #[test]
    fn the_paper_scenario_registers_its_four_guardians_told_apart_by_role() {
        let s = Scenario::paper();
        let mut c = Controller::new(&s, 1).unwrap();
        let roles: Vec<GuardianRole> = c.guardians.iter().map(|g| g.guardian.role()).collect();
        assert_eq!(roles, PAPER_ROLES);
        let weights: Vec<f64> = c.guardians.iter().map(|g| g.critic_weight).collect();
        assert_eq!(
            weights,
            [
                s.critic.posture,
                s.critic.height,
                s.critic.step,
                s.critic.energy
            ]
        );
        let posture = c.unregister(GuardianRole::Posture).unwrap();
        assert_eq!(posture.role(), GuardianRole::Posture);
        assert_eq!(c.guardians.len(), 3);
        assert!(c.unregister(GuardianRole::Posture).is_none());
    }

    #[test]
    fn the_action_averages_the_cpg_with_every_proposal_figure_8() {
        let (mut c, sensors) = bare();
        let mut both = Proposal::single(0, 0.3);
        both.joints_rad[1] = Some(-0.2);
        c.register(
            Box::new(Fixed::new(GuardianRole::Other, Some(both), None)),
            0.0,
        );
        c.register(
            Box::new(Fixed::new(
                GuardianRole::Other,
                Some(Proposal::single(0, 0.1)),
                None,
            )),
            0.0,
        );
        let r = one_period(&mut c, &sensors);
        let cpg = r.ctx.cpg_rad;
        assert!((r.action_rad[0] - (cpg[0] + 0.3 + 0.1) / 3.0).abs() < 1e-12);
        assert!((r.action_rad[1] - (cpg[1] - 0.2) / 2.0).abs() < 1e-12);
        for j in 2..LEG_JOINTS {
            assert!((r.action_rad[j] - cpg[j]).abs() < 1e-12, "joint {j}");
        }
    }

    #[test]
    fn the_total_critic_is_the_weighted_mean_of_the_critiques_figure_10() {
        let (mut c, sensors) = bare();
        for (critique, weight) in [(-1.0, 3.0), (0.5, 1.0), (10.0, 0.0)] {
            c.register(
                Box::new(Fixed::new(GuardianRole::Other, None, Some(critique))),
                weight,
            );
        }
        let r = one_period(&mut c, &sensors);
        // A weight of 0 leaves a critic out of the total.
        assert!(
            (r.judgement.total_critic - (-3.0 + 0.5) / 4.0).abs() < 1e-12,
            "{}",
            r.judgement.total_critic
        );
    }

    #[test]
    fn the_last_judgement_lists_each_critic_by_role_and_the_ssr_range_it_was_judged_on() {
        let (mut c, sensors) = bare();
        c.register(
            Box::new(Fixed::new(GuardianRole::Posture, None, Some(-0.5))),
            1.0,
        );
        c.register(
            Box::new(Fixed::new(GuardianRole::Energy, None, Some(0.25))),
            1.0,
        );
        c.register(
            Box::new(Fixed::new(GuardianRole::Other, None, Some(7.0))),
            0.0,
        );
        c.set_mode(Mode::learning());
        c.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
        c.step(&sensors, 0.0, 0.0, 0.25, 0.1).unwrap();
        // The first period has no action to learn from: r_hat 0.
        assert_eq!(c.last_judgement().r_hat, 0.0);
        c.step(&sensors, 0.0, 0.01, 0.26, 0.1).unwrap();
        let j = *c.last_judgement();
        let r = *c.last_record().unwrap();
        assert_eq!(j.critiques.posture, Some(-0.5));
        assert_eq!(j.critiques.energy, Some(0.25));
        assert_eq!((j.critiques.height, j.critiques.step), (None, None));
        assert_eq!(j, r.judgement, "the step's record carries its judgement");
        assert!((j.total_critic - (-0.125)).abs() < 1e-12);
        let (r_min, r_max) = j.ssr_range;
        assert!(r_min <= j.total_critic && j.total_critic <= r_max);
        // A failure's terminal transition is judged too.
        c.fail(Some(&sensors), 0.0, 0.02, 0.27, 0.1, FailureReason::Posture)
            .unwrap();
        assert_eq!(c.last_judgement().critiques.posture, Some(-0.5));
        assert_ne!(c.last_judgement().r_hat, 0.0);
    }

    #[test]
    fn posture_interventions_and_obstacle_hits_are_read_by_role_not_by_name() {
        let act = Some(Proposal::single(0, 0.1));
        let (mut c, sensors) = bare();
        c.register(
            Box::new(Fixed::new(GuardianRole::Other, act, Some(-1.0))),
            1.0,
        );
        let r = one_period(&mut c, &sensors);
        assert!(!r.posture_acting && !r.obstacle_hit);

        let (mut c, sensors) = bare();
        c.register(Box::new(Fixed::new(GuardianRole::Posture, act, None)), 0.0);
        c.register(
            Box::new(Fixed::new(GuardianRole::StepObstacles, None, Some(-0.5))),
            1.0,
        );
        let r = one_period(&mut c, &sensors);
        assert!(r.posture_acting && r.obstacle_hit);
    }

    #[test]
    fn in_evaluation_nothing_learns_and_in_learning_an_acting_guardian_does() {
        let (mut c, sensors) = bare();
        let guardian = Fixed::new(
            GuardianRole::Other,
            Some(Proposal::single(0, 0.1)),
            Some(-0.2),
        );
        let learned = guardian.learned.clone();
        c.register(Box::new(guardian), 1.0);
        let weights = c.cpg.cmac.weights().to_vec();
        c.set_mode(Mode::evaluation());
        c.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
        for i in 1..=20 {
            c.step(&sensors, 0.0, i as f64 * 0.01, i as f64 * 0.01, 0.1)
                .unwrap();
        }
        assert_eq!(learned.get(), 0);
        assert_eq!(c.cpg.cmac.weights(), &weights[..]);

        c.set_mode(Mode::learning());
        c.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
        for i in 1..=20 {
            c.step(&sensors, 0.0, i as f64 * 0.01, i as f64 * 0.01, 0.1)
                .unwrap();
        }
        // Every period after the first learns from the previous action.
        assert_eq!(learned.get(), 19);
    }

    /// Twenty learning periods of the bare controller of `s` with one guardian acting on
    /// joint 0 and critiquing: whether the CPG's weights moved, and how many times the
    /// guardian learned by eq. (1).
    fn learn_twenty_periods(s: &Scenario) -> (bool, u32) {
        let (mut c, sensors) = bare_of(s);
        let guardian = Fixed::new(
            GuardianRole::Other,
            Some(Proposal::single(0, 0.1)),
            Some(-0.2),
        );
        let learned = guardian.learned.clone();
        c.register(Box::new(guardian), 1.0);
        let before = c.cpg().cmac.weights().to_vec();
        c.set_mode(Mode::learning());
        c.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
        for i in 1..=20 {
            c.step(&sensors, 0.0, i as f64 * 0.01, i as f64 * 0.01, 0.1)
                .unwrap();
        }
        (c.cpg().cmac.weights() != &before[..], learned.get())
    }

    #[test]
    fn only_the_chosen_strategy_runs_the_cpg_learns_by_eq_1_each_period_only_per_period() {
        for (search, cpg_moves) in [(SearchScope::Step, true), (SearchScope::Episode, false)] {
            let mut s = Scenario::paper();
            s.actor.search = search;
            // No supervised copy of the corrections: only the CPG's eq. (1) can move it here
            // (its y - a is the guardian's share of the action).
            s.cpg.learn_from_guardians = GuardianLearning::Reinforcement;
            assert_eq!(Controller::new(&s, 1).unwrap().strategy().scope(), search);
            let (moved, guardian_updates) = learn_twenty_periods(&s);
            assert_eq!(moved, cpg_moves, "{search:?}: the CPG's per-period eq. (1)");
            // The guardians' own eq. (1) runs under both strategies, every period after the
            // first.
            assert_eq!(guardian_updates, 19, "{search:?}");
        }
    }

    #[test]
    fn the_strategy_sets_the_periods_sigma_and_what_a_checkpoint_holds() {
        for search in [SearchScope::Step, SearchScope::Episode] {
            let mut s = Scenario::paper();
            s.actor.search = search;
            let (mut c, sensors) = bare_of(&s);
            c.register(
                Box::new(Fixed::new(GuardianRole::Other, None, Some(-0.2))),
                1.0,
            );
            c.set_mode(Mode::learning());
            c.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
            // SSR's range starts at [0, 0]; the critique of -0.2 opens it, and sigma with it
            // (eq. 15).
            for i in 1..=50 {
                c.step(&sensors, 0.0, i as f64 * 0.01, i as f64 * 0.01, 0.1)
                    .unwrap();
            }
            let rule = c.exploration().sigma();
            assert!(rule > 0.0, "{search:?}: SSR's sigma opened up ({rule})");
            match search {
                SearchScope::Step => {
                    assert_eq!(c.sigma_rad(), rule);
                    assert!(matches!(c.strategy(), LearningStrategy::PerPeriod));
                    assert!(c.save().episode_search.is_none());
                }
                SearchScope::Episode => {
                    assert_eq!(c.sigma_rad(), 0.0, "the search is in the weights");
                    assert!(c.strategy().episode_search().is_some());
                    assert!(c.save().episode_search.is_some());
                }
            }
            // Evaluation's override wins under both.
            c.set_mode(Mode::evaluation());
            assert_eq!(c.sigma_rad(), 0.0);
            assert_eq!(c.mode(), Mode::evaluation());
        }
    }

    #[test]
    fn a_saved_state_loads_back_and_a_differently_sized_cpg_is_refused() {
        let s = Scenario::paper();
        let mut a = Controller::new(&s, 1).unwrap();
        let sensors = Sensors::from_angles(&s.robot, &[0.0; ENCODERS]);
        a.begin_episode(&sensors, &[0.0; LEG_JOINTS]);
        for i in 1..=10 {
            a.step(&sensors, 0.0, i as f64 * 0.01, i as f64 * 0.01, 0.1)
                .unwrap();
        }
        let saved = a.save();
        let mut b = Controller::new(&s, 2).unwrap();
        b.load(&saved).unwrap();
        assert_eq!(b.save(), saved);

        let mut other = s.clone();
        other.cpg.size.resolutions[0] += 2;
        let mut c = Controller::new(&other, 1).unwrap();
        assert!(matches!(c.load(&saved), Err(ControlError::Checkpoint(_))));
    }
}
