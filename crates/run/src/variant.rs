//! The ablation variants of `biped ablate`: the architecture's claim (sections 1 and 5),
//! tested one switch at a time. Each variant is a change of a base scenario; every name below
//! is the one `--variants` takes and the tables print.
//!
//! - `paper`: the scenario as given, pre-trained as its `pretrain.scope` says;
//! - `no_guardian_pretraining`: `pretrain.scope = cpg` from a base of `all` (the posture CMAC
//!   and the critics start untrained; the CPG is still pre-trained on the ideal gait, as in
//!   the paper's Figure 13 experiment); from a base of `cpg` or `none`, the base itself;
//! - `no_cpg_pretraining`: `pretrain.scope = none`: nothing is pre-trained, the CPG starts
//!   from zero, no gait at all;
//! - `no_posture`, `no_height`, `no_step`, `no_energy`: one guardian switched off;
//! - `srv`: SRV instead of SSR;
//! - `reinforcement_only`: the CPG learns from the guardians only through its eq. (1), not
//!   also by supervised LMS. Under the per-period strategy (`actor.search = step`) that is
//!   eq. (1) alone; under the episode search the CPG has no per-period eq. (1), so there it
//!   does not learn the guardians' corrections at all (see `biped_control::controller`);
//! - `no_reinforcement`: eq. (1) and the search off: no exploration, no reinforcement update
//!   of the CPG or of a guardian, so the CPG changes only by the supervised copy of the
//!   guardians' corrections; the critics still learn, with nothing to act on;
//! - `no_trust_region`: the episode search's moves after a confirmation unbounded
//!   (`actor.episode_search.trust_region_rad` = 0);
//! - `per_period_search`: no episode search: the paper's per-period search and eq. (1) every
//!   period, the learning strategy of `scenarios/per-period-search.json`;
//! - `no_guardian_reinforcement`: the posture and height guardians' eq. (1) off
//!   (`posture.alpha` = `height.alpha` = 0): they keep what pre-training taught them;
//! - `randomised` (beyond the paper): the learning episodes walk changed robots and worlds
//!   (`learning.randomised`, see `biped_control::randomise`);
//! - `foot_placement` (beyond the paper): foot placement from the body's lean with its gains
//!   learned, as `scenarios/foot-placement.json` learns it, randomised learning included
//!   (see `biped_control::foot_placement`);
//! - `no_foot_placement`: foot placement off, everything else as given: from the foot
//!   placement scenario, what the feedback itself adds.
//!
//! Switching off a learning critic (posture or height) raises the predefined critics' share of
//! the total; a variant scales them back to the share they had, under 5 % (section 3.3).

use crate::RunError;
use biped_control::scenario::{ExplorationKind, GuardianLearning, PretrainScope, SearchScope};
use biped_control::Scenario;
use std::fmt;
use std::str::FromStr;

/// One ablation variant (see the module docs for what each changes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variant {
    /// The scenario as given.
    Paper,
    /// The CPG pre-trained alone.
    NoGuardianPretraining,
    /// Nothing pre-trained.
    NoCpgPretraining,
    /// The posture guardian off.
    NoPosture,
    /// The body height guardian off.
    NoHeight,
    /// The step obstacle guardian off.
    NoStep,
    /// The energy guardian off.
    NoEnergy,
    /// SRV instead of SSR.
    Srv,
    /// The CPG learns from the guardians by eq. (1) only.
    ReinforcementOnly,
    /// Eq. (1) and the search off.
    NoReinforcement,
    /// The episode search unbounded after a confirmation.
    NoTrustRegion,
    /// The paper's per-period search instead of the episode search.
    PerPeriodSearch,
    /// The guardians' eq. (1) off.
    NoGuardianReinforcement,
    /// Learning on changed robots and worlds.
    Randomised,
    /// Foot placement on, learned.
    FootPlacement,
    /// Foot placement off.
    NoFootPlacement,
}

impl Variant {
    /// Every variant, in the order `biped ablate` runs them by default.
    pub const ALL: [Variant; 16] = [
        Variant::Paper,
        Variant::NoGuardianPretraining,
        Variant::NoCpgPretraining,
        Variant::NoPosture,
        Variant::NoHeight,
        Variant::NoStep,
        Variant::NoEnergy,
        Variant::Srv,
        Variant::ReinforcementOnly,
        Variant::NoReinforcement,
        Variant::NoTrustRegion,
        Variant::PerPeriodSearch,
        Variant::NoGuardianReinforcement,
        Variant::Randomised,
        Variant::FootPlacement,
        Variant::NoFootPlacement,
    ];

    /// The variant's name, as `--variants` takes it and the tables print it.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::NoGuardianPretraining => "no_guardian_pretraining",
            Variant::NoCpgPretraining => "no_cpg_pretraining",
            Variant::NoPosture => "no_posture",
            Variant::NoHeight => "no_height",
            Variant::NoStep => "no_step",
            Variant::NoEnergy => "no_energy",
            Variant::Srv => "srv",
            Variant::ReinforcementOnly => "reinforcement_only",
            Variant::NoReinforcement => "no_reinforcement",
            Variant::NoTrustRegion => "no_trust_region",
            Variant::PerPeriodSearch => "per_period_search",
            Variant::NoGuardianReinforcement => "no_guardian_reinforcement",
            Variant::Randomised => "randomised",
            Variant::FootPlacement => "foot_placement",
            Variant::NoFootPlacement => "no_foot_placement",
        }
    }

    /// The variant's scenario: `base` changed as the module docs say, checked.
    pub fn apply(self, base: &Scenario) -> Result<Scenario, RunError> {
        let mut s = base.clone();
        match self {
            Variant::Paper => {}
            // From a base that pre-trains everything, the CPG only; a base that starts from
            // the CPG alone or from nothing already leaves the guardians and critics untrained.
            Variant::NoGuardianPretraining => {
                if s.pretrain.scope == PretrainScope::All {
                    s.pretrain.scope = PretrainScope::Cpg;
                }
            }
            Variant::NoCpgPretraining => s.pretrain.scope = PretrainScope::Nothing,
            Variant::NoPosture => s.posture.enabled = false,
            Variant::NoHeight => s.height.enabled = false,
            Variant::NoStep => s.step.enabled = false,
            Variant::NoEnergy => s.energy.enabled = false,
            Variant::Srv => s.actor.exploration = ExplorationKind::Srv,
            Variant::ReinforcementOnly => {
                s.cpg.learn_from_guardians = GuardianLearning::Reinforcement
            }
            Variant::NoReinforcement => {
                s.actor.search = SearchScope::Step;
                s.actor.ssr.k = 0.0;
                s.actor.srv.k = 0.0;
                s.cpg.alpha = 0.0;
                s.posture.alpha = 0.0;
                s.height.alpha = 0.0;
            }
            Variant::NoTrustRegion => s.actor.episode_search.trust_region_rad = 0.0,
            // As `scenarios/per-period-search.json` sets it (a test checks they agree).
            Variant::PerPeriodSearch => {
                s.actor.search = SearchScope::Step;
                s.actor.episode_search.trust_region_rad = 0.0;
            }
            Variant::NoGuardianReinforcement => {
                s.posture.alpha = 0.0;
                s.height.alpha = 0.0;
            }
            Variant::Randomised => s.learning.randomised.enabled = true,
            Variant::FootPlacement => s = s.with_foot_placement(),
            Variant::NoFootPlacement => s.foot_placement.enabled = false,
        }
        keep_minor_critic_share(base, &mut s);
        s.validate(&format!("variant {} of {}", self.name(), base.name))?;
        Ok(s)
    }
}

/// Switching off a learning critic (posture or height) raises the predefined critics' share
/// of the total; scale them back to the share they had in `base` (section 3.3: under 5 %).
fn keep_minor_critic_share(base: &Scenario, s: &mut Scenario) {
    let share = |s: &Scenario| {
        let minor = if s.energy.enabled {
            s.critic.energy
        } else {
            0.0
        } + if s.step.enabled { s.critic.step } else { 0.0 };
        minor / s.critic_weight_total()
    };
    let (before, after) = (share(base), share(s));
    if after > before && after < 1.0 && before > 0.0 {
        let major = s.critic_weight_total() * (1.0 - after);
        let scale = before / (1.0 - before) * major / (s.critic_weight_total() * after);
        s.critic.energy *= scale;
        s.critic.step *= scale;
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Variant {
    type Err = RunError;

    fn from_str(name: &str) -> Result<Variant, RunError> {
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == name)
            .ok_or_else(|| RunError::UnknownVariant {
                name: name.to_string(),
                known: Variant::ALL.map(Variant::name).join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_of_the_paper_scenario_is_valid_and_keeps_the_minor_critics_under_5_percent() {
        let base = Scenario::paper();
        for v in Variant::ALL {
            let s = v.apply(&base).unwrap();
            let scope = match v {
                Variant::NoGuardianPretraining => PretrainScope::Cpg,
                Variant::NoCpgPretraining => PretrainScope::Nothing,
                _ => PretrainScope::All,
            };
            assert_eq!(s.pretrain.scope, scope, "{v}");
            let minor = if s.energy.enabled {
                s.critic.energy
            } else {
                0.0
            } + if s.step.enabled { s.critic.step } else { 0.0 };
            assert!(minor / s.critic_weight_total() < 0.05, "{v}");
        }
    }

    #[test]
    fn every_name_reads_back_as_its_variant_and_an_unknown_one_lists_them_all() {
        for v in Variant::ALL {
            assert_eq!(v.name().parse::<Variant>().unwrap(), v);
        }
        let e = "no_such_thing".parse::<Variant>().unwrap_err().to_string();
        assert!(
            e.contains("`no_such_thing`") && e.contains("no_foot_placement"),
            "{e}"
        );
    }

    #[test]
    fn per_period_search_is_the_shipped_per_period_search_scenario() {
        let mut shipped = Scenario::embedded("per-period-search").unwrap();
        let s = Variant::PerPeriodSearch.apply(&Scenario::paper()).unwrap();
        shipped.name = s.name.clone();
        shipped.description = s.description.clone();
        shipped.why = s.why.clone();
        assert_eq!(s, shipped);
    }

    #[test]
    fn no_guardian_reinforcement_switches_off_only_the_guardians_eq_1() {
        let mut base = Scenario::paper();
        base.posture.alpha = 0.3;
        base.height.alpha = 0.3;
        let s = Variant::NoGuardianReinforcement.apply(&base).unwrap();
        assert_eq!((s.posture.alpha, s.height.alpha), (0.0, 0.0));
        let mut back = s.clone();
        back.posture.alpha = 0.3;
        back.height.alpha = 0.3;
        assert_eq!(back, base, "nothing else changes");
    }
}
