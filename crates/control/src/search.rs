//! The episode search: the Gaussian unit, SSR and eq. (1) of section 3.3 applied once per
//! learning episode to the CPG's weights, instead of once per control period to its output.
//! A named improvement, `actor.search = episode` (the controller's
//! `LearningStrategy::PerEpisode`), chosen by every shipped scenario but
//! `scenarios/per-period-search.json`, which runs the paper's per-period search
//! (`actor.search = step`, `LearningStrategy::PerPeriod`). The scenario must name one: there
//! is no default.
//!
//! What learns under it (`crate::controller` lists both strategies): the CPG by this search,
//! at `actor.episode_search.alpha`, once per pair of episodes; no per-period eq. (1) for the
//! CPG (sigma is 0 in every period, so its exploration y - mu would be zero: `cpg.alpha` is
//! unused). In every period, as under the per-period strategy: the TD critics, the
//! exploration rule's state and r_hat, the supervised LMS copy of the guardians' corrections
//! into the CPG (`cpg.learn_from_guardians = supervised`), and each guardian's own eq. (1) at
//! its rate, which with sigma 0 is section 3.3's eq. (3) (learning from the other controllers'
//! share of the action; a guardian whose corrections are zero has nothing to learn from).
//!
//! Why: on the current-limited robot the per-period search cannot learn. A perturbation of
//! one or two encoder counts, drawn afresh every 10 ms, already shortens the walks it is
//! meant to improve, and the total critic of one period (TD errors of critics that see
//! posture and height only, plus that period's energy) judges it by what happens in the
//! next few tenths of a second: measured, it drove the stance knee further bent, the cheap
//! direction for that period's current and the one that folds the knee's amplifier back
//! twenty seconds later. A walk's fate is decided over tens of seconds.
//!
//! How: at the start of a learning episode every CPG weight is perturbed by a draw of the
//! Gaussian unit, `eps ~ N(0, (k sigma)^2)` (so the CPG's output moves smoothly, box by box,
//! and the same way every gait period), and the episode is walked with `w + eps`. Its
//! reinforcement `r` is the paper's total critic averaged over the target walk's control
//! periods, each period after a failure counting as a failure (-1): the same critics,
//! judging the whole walk. Episodes come in antithetic pairs, `+eps` then `-eps`, both from
//! the same start (the second episode reuses the first's seed), so that the pair differs by
//! the sign of the perturbation alone. SSR turns each `r` into
//! `r_hat` against the range of recent episodes' reinforcements (eqs. 9-13) and sets sigma
//! (eq. 15); eq. (1), `w += alpha r_hat (y - a)`, with `y - a` the perturbation the episode
//! walked, becomes `w += alpha (r_hat+ - r_hat-) / 2 eps` for the pair. As in the paper,
//! the search narrows as the reinforcements converge (every walk reaching the target: then
//! the range is set by energy and obstacle hits, which SSR's self-scaling resolves) and
//! widens again when they spread.
//!
//! Frozen evaluations (the confirmation walks) use the weights without perturbation.
//!
//! A trust region (`actor.episode_search.trust_region_rad`, a named option beyond the paper;
//! 0.01 rad in the shipped scenarios, chosen on seeds 1-9; 0 is the paper's unbounded search,
//! as in `biped ablate`'s `no_trust_region`; a scenario must give it):
//! once a controller has been confirmed, the search's own updates may move each CPG weight at
//! most that far from where the confirmation left it. Why: after the first confirmed walk
//! the pairs still differ mostly by falls the perturbation itself provokes, and
//! each such pair moves the weights by a whole perturbation; over half an hour of continued
//! learning (`learning.continue_sim_hours`) those moves add up to a drift that, measured on
//! seeds 1-6, tripled the obstacle hits of the frozen walks and raised their cost of
//! transport. The bound keeps what the search found before the confirmation and lets
//! it refine within a few encoder counts. Corrections the guardians copy into the CPG
//! are not the search's and are not bounded.

use crate::cpg::Cpg;
use crate::error::ControlError;
use crate::foot_placement::FootPlacement;
use crate::scenario::EpisodeSearchSettings;
use biped_learn::{Exploration, GaussianUnit, Ssr, SsrParams};
use serde::{Deserialize, Serialize};

/// The first episode of a pair, waiting for its antithetic partner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct HalfPair {
    eps: Vec<f64>,
    /// The perturbation of the foot placement gains, when that controller is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    foot_placement_eps: Option<[f64; 3]>,
    /// The first episode's reinforcement, once it has been walked.
    r_plus: Option<f64>,
}

/// The episode search's state (saved in checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSearch {
    ssr: Ssr,
    alpha: f64,
    gaussian: GaussianUnit,
    pair: Option<HalfPair>,
    /// Pairs judged so far.
    pub pairs: u64,
    /// With a trust region: how far the search's own updates have moved each CPG weight
    /// since the controller was last confirmed (`None` before the first confirmation).
    #[serde(default)]
    displacement_rad: Option<Vec<f64>>,
    /// `actor.episode_search.trust_region_rad` (0: none). A setting: saved only when set, so
    /// that a checkpoint reads back equal to what was saved; on loading, the scenario's value
    /// wins (`restored`).
    #[serde(default, skip_serializing_if = "biped_robot::validate::is_zero")]
    trust_region_rad: f64,
}

impl EpisodeSearch {
    /// A fresh search: no pair under way, SSR at its initial range and sigma, and a
    /// Gaussian unit of its own seeded from `seed`.
    pub fn new(p: &EpisodeSearchSettings, seed: u64) -> Result<Self, ControlError> {
        Ok(EpisodeSearch {
            ssr: Ssr::new(SsrParams {
                lambda: p.lambda,
                gamma: p.gamma,
                k: p.k,
                r_max_init: 0.0,
                r_min_init: 0.0,
                sigma_init: p.sigma_init,
            })?,
            alpha: p.alpha,
            gaussian: GaussianUnit::new(seed ^ 0x5EA2_C4E5),
            pair: None,
            pairs: 0,
            displacement_rad: None,
            trust_region_rad: p.trust_region_rad,
        })
    }

    /// This search's state restored from `saved`, its settings kept.
    pub fn restored(&self, saved: &EpisodeSearch) -> EpisodeSearch {
        EpisodeSearch {
            trust_region_rad: self.trust_region_rad,
            ..saved.clone()
        }
    }

    /// Check a loaded search (`what` is its field path) for a CPG of `weights` weights: the
    /// rate within the scenario's range (`actor.episode_search.alpha`, [0, 10]), a perturbation
    /// under way and the trust region's displacements of the CPG's length, each finite and
    /// within [`crate::controller::MAX_ANGLE_WEIGHT_RAD`], the reinforcement finite.
    pub fn validate(&self, what: &str, weights: usize) -> Result<(), ControlError> {
        let bad = |field: &str, problem: String| {
            ControlError::Checkpoint(format!("field `{what}.{field}` {problem}"))
        };
        if !(0.0..=10.0).contains(&self.alpha) {
            return Err(bad(
                "alpha",
                format!("= {}: allowed range is [0, 10]", self.alpha),
            ));
        }
        let bound = crate::controller::MAX_ANGLE_WEIGHT_RAD;
        let angles = |field: &str, v: &[f64]| -> Result<(), ControlError> {
            if v.len() != weights {
                return Err(bad(
                    field,
                    format!("has {} values, the CPG {weights} weights", v.len()),
                ));
            }
            match v.iter().position(|x| !(x.abs() <= bound)) {
                None => Ok(()),
                Some(i) => Err(bad(
                    &format!("{field}[{i}]"),
                    format!("= {:?}: allowed range is [-{bound}, {bound}] rad", v[i]),
                )),
            }
        };
        if let Some(half) = &self.pair {
            angles("pair.eps", &half.eps)?;
            if let Some(r) = half.r_plus {
                if !r.is_finite() {
                    return Err(bad("pair.r_plus", format!("= {r}: must be finite")));
                }
            }
        }
        if let Some(d) = &self.displacement_rad {
            angles("displacement_rad", d)?;
        }
        Ok(())
    }

    /// The controller has just been confirmed: with a trust region, the search's updates
    /// are bounded from here on to `trust_region_rad` per weight around these weights.
    pub fn anchor(&mut self, cpg: &Cpg) {
        if self.trust_region_rad > 0.0 {
            self.displacement_rad = Some(vec![0.0; cpg.cmac.weights().len()]);
        }
    }

    /// Whether the next episode is the second of a pair: it should start as the first did
    /// (common random numbers: the pair then differs only by the sign of the perturbation).
    pub fn mid_pair(&self) -> bool {
        self.pair.as_ref().is_some_and(|h| h.r_plus.is_some())
    }

    /// The standard deviation of the next perturbation of each weight.
    pub fn sigma(&self) -> f64 {
        self.ssr.sigma()
    }

    /// Perturb the CPG for the next learning episode: a fresh draw, or the antithetic
    /// partner of the last one.
    /// With foot placement on, its gains are perturbed alongside, from its own stream.
    pub fn begin(
        &mut self,
        cpg: &mut Cpg,
        foot_placement: Option<&mut FootPlacement>,
    ) -> Result<(), ControlError> {
        let (eps, fp_eps) = match &self.pair {
            Some(half) if half.r_plus.is_some() => (
                half.eps.iter().map(|e| -e).collect(),
                half.foot_placement_eps.map(|e| e.map(|x| -x)),
            ),
            _ => {
                let n = cpg.cmac.weights().len();
                let mut eps = vec![0.0; n];
                self.gaussian
                    .sample(&vec![0.0; n], self.ssr.sigma(), &mut eps)?;
                // The foot placement's draw, if any, is added below.
                self.pair = Some(HalfPair {
                    eps: eps.clone(),
                    foot_placement_eps: None,
                    r_plus: None,
                });
                (eps, None)
            }
        };
        cpg.set_perturbation(eps);
        if let Some(fp) = foot_placement {
            match fp_eps {
                Some(e) => fp.set_perturbation(e),
                None => {
                    let e = fp.draw_perturbation(self.ssr.sigma())?;
                    if let Some(half) = self.pair.as_mut() {
                        half.foot_placement_eps = Some(e);
                    }
                }
            }
        }
        Ok(())
    }

    /// The episode walked with the perturbation set by `begin` earned `r`: remove the
    /// perturbation, and after the second of a pair, learn (eq. 1).
    pub fn end(
        &mut self,
        cpg: &mut Cpg,
        mut foot_placement: Option<&mut FootPlacement>,
        r: f64,
    ) -> Result<(), ControlError> {
        cpg.clear_perturbation();
        if let Some(fp) = foot_placement.as_deref_mut() {
            fp.clear_perturbation();
        }
        let Some(half) = self.pair.as_mut() else {
            return Ok(());
        };
        match half.r_plus {
            None => half.r_plus = Some(r),
            Some(r_plus) => {
                let r_hat_plus = self.ssr.observe(r_plus)?;
                let r_hat_minus = self.ssr.observe(r)?;
                let gain = self.alpha * (r_hat_plus - r_hat_minus) / 2.0;
                let mut w = cpg.cmac.weights().to_vec();
                match self.displacement_rad.as_mut() {
                    Some(moved) => {
                        let rho = self.trust_region_rad;
                        for ((wi, e), d) in w.iter_mut().zip(&half.eps).zip(moved.iter_mut()) {
                            let bounded = (*d + gain * e).clamp(-rho, rho);
                            *wi += bounded - *d;
                            *d = bounded;
                        }
                    }
                    None => {
                        for (wi, e) in w.iter_mut().zip(&half.eps) {
                            *wi += gain * e;
                        }
                    }
                }
                cpg.cmac.set_weights(&w)?;
                if let (Some(fp), Some(e)) = (foot_placement, &half.foot_placement_eps) {
                    fp.learn(gain, e);
                }
                self.pair = None;
                self.pairs += 1;
            }
        }
        Ok(())
    }

    /// Forget a pair half-walked (an interrupted episode): the next episode draws afresh.
    pub fn abandon(&mut self, cpg: &mut Cpg, foot_placement: Option<&mut FootPlacement>) {
        cpg.clear_perturbation();
        if let Some(fp) = foot_placement {
            fp.clear_perturbation();
        }
        self.pair = None;
    }
}

/// An episode's reinforcement for the search: the total critic averaged over the target
/// walk's `target_periods` control periods, the periods after a failure counting -1 each.
pub fn episode_reinforcement(
    total_critic_sum: f64,
    walked_periods: u64,
    target_periods: u64,
) -> f64 {
    let target = target_periods.max(1) as f64;
    let missing = target_periods.saturating_sub(walked_periods) as f64;
    (total_critic_sum - missing) / target
}

/// Largest cost of transport an episode is charged: a fall after a few centimetres would
/// otherwise cost more than any walk, and the fall is already paid for as a failure.
pub const MAX_SENSED_COST_OF_TRANSPORT: f64 = 10.0;

/// The cost of transport as the robot measures it: the electrical energy its amplifiers
/// report over the body's weight times the encoder odometry, the distance counted as at least
/// 0.5 m and the result capped at [`MAX_SENSED_COST_OF_TRANSPORT`]. Used only with
/// `actor.episode_search.cost_of_transport_weight`.
pub fn sensed_cost_of_transport(energy_j: f64, robot_weight_n: f64, odometry_m: f64) -> f64 {
    (energy_j.max(0.0) / (robot_weight_n * odometry_m.max(0.5))).min(MAX_SENSED_COST_OF_TRANSPORT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foot_placement::FootPlacement;
    use crate::scenario::{CmacSize, PhaseShifts};

    /// Settings the tests start from (a scenario must give them all): no trust region.
    fn unbounded() -> EpisodeSearchSettings {
        EpisodeSearchSettings {
            lambda: 0.9,
            gamma: 0.9,
            k: 0.01,
            sigma_init: 1.0,
            alpha: 0.5,
            cost_of_transport_weight: 0.0,
            trust_region_rad: 0.0,
        }
    }

    fn cpg() -> Cpg {
        Cpg::new(
            &CmacSize {
                resolutions: vec![4, 4, 4],
                layers: 2,
            },
            PhaseShifts::Uniform,
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn the_sensed_cost_of_transport_is_energy_over_weight_and_distance_bounded() {
        // 1000 J over 10 m for a 100 N robot: 1.
        assert!((sensed_cost_of_transport(1000.0, 100.0, 10.0) - 1.0).abs() < 1e-12);
        // A fall after a few centimetres counts as 0.5 m, and the charge is capped.
        assert!((sensed_cost_of_transport(20.0, 100.0, 0.02) - 0.4).abs() < 1e-12);
        assert_eq!(
            sensed_cost_of_transport(1e6, 100.0, 0.02),
            MAX_SENSED_COST_OF_TRANSPORT
        );
        assert_eq!(sensed_cost_of_transport(-5.0, 100.0, 10.0), 0.0);
    }

    #[test]
    fn pairs_are_antithetic_and_the_better_side_wins() {
        let settings = EpisodeSearchSettings {
            k: 0.01,
            sigma_init: 1.0,
            alpha: 1.0,
            ..unbounded()
        };
        let mut search = EpisodeSearch::new(&settings, 3).unwrap();
        let mut c = cpg();
        let w0 = c.cmac.weights().to_vec();
        search.begin(&mut c, None).unwrap();
        let out_plus = c.output(0.3, 1.0, 0.1).unwrap();
        search.end(&mut c, None, 1.0).unwrap();
        assert_eq!(
            c.cmac.weights(),
            &w0[..],
            "nothing learned after half a pair"
        );
        search.begin(&mut c, None).unwrap();
        let out_minus = c.output(0.3, 1.0, 0.1).unwrap();
        for j in 0..6 {
            assert!((out_plus[j] + out_minus[j]).abs() < 1e-12, "antithetic");
            assert!(out_plus[j] != 0.0);
        }
        search.end(&mut c, None, -1.0).unwrap();
        assert_eq!(search.pairs, 1);
        // The +eps side was better: the weights moved towards it.
        assert!(c.cmac.weights().iter().zip(&w0).any(|(a, b)| a != b));
        let now = c.output(0.3, 1.0, 0.1).unwrap();
        for j in 0..6 {
            assert!(now[j] * out_plus[j] > 0.0, "joint {j} moved the +eps way");
        }
        // And the perturbation is gone between episodes.
        assert_eq!(c.peek(0.3, 1.0, 0.1).unwrap(), now);
    }

    #[test]
    fn foot_placement_gains_are_searched_in_the_same_pairs_from_their_own_stream() {
        use crate::scenario::FootPlacementParams;
        let settings = EpisodeSearchSettings {
            k: 0.01,
            sigma_init: 1.0,
            alpha: 1.0,
            ..unbounded()
        };
        // Started away from the posture and rate gains' floor of zero, so that the update in
        // either direction shows.
        let fp_params = FootPlacementParams {
            enabled: true,
            initial_gains: [0.0, 1.0, 0.1],
            ..FootPlacementParams::default()
        };
        let (mut with, mut without) = (
            EpisodeSearch::new(&settings, 3).unwrap(),
            EpisodeSearch::new(&settings, 3).unwrap(),
        );
        let (mut c1, mut c2) = (cpg(), cpg());
        let mut fp = FootPlacement::new(&fp_params, 3);
        with.begin(&mut c1, Some(&mut fp)).unwrap();
        without.begin(&mut c2, None).unwrap();
        // The CPG walks the same perturbation with the controller on as without it.
        assert_eq!(
            c1.peek(0.3, 1.0, 0.1).unwrap(),
            c2.peek(0.3, 1.0, 0.1).unwrap()
        );
        fp.begin_episode();
        let plus = fp.step_length_change_m(-0.1, 0.01, false);
        assert!((plus - 0.1).abs() > 1e-9, "the gains are perturbed");
        with.end(&mut c1, Some(&mut fp), 1.0).unwrap();
        with.begin(&mut c1, Some(&mut fp)).unwrap();
        fp.begin_episode();
        let minus = fp.step_length_change_m(-0.1, 0.01, false);
        // Antithetic around the gains' own change, 0.1 m (1.0 m/rad x 0.1 rad).
        assert!(
            (plus + minus - 0.2).abs() < 1e-12,
            "antithetic: {plus} {minus}"
        );
        with.end(&mut c1, Some(&mut fp), -1.0).unwrap();
        // The +eps side was better: the learned gains now move the step the +eps way.
        fp.begin_episode();
        let learned = fp.step_length_change_m(-0.1, 0.01, false);
        let before = 0.1; // the initial gains' change at this posture: 1.0 x 0.1 m
        assert!(
            (learned - before) * (plus - before) > 0.0,
            "{learned} vs {plus}"
        );
    }

    #[test]
    fn after_a_confirmation_the_trust_region_bounds_what_the_search_moves() {
        let settings = EpisodeSearchSettings {
            k: 0.5,
            sigma_init: 1.0,
            alpha: 5.0,
            trust_region_rad: 0.01,
            ..unbounded()
        };
        let mut search = EpisodeSearch::new(&settings, 3).unwrap();
        let mut c = cpg();
        let walk_pair = |search: &mut EpisodeSearch, c: &mut Cpg| {
            for r in [1.0, -1.0] {
                search.begin(c, None).unwrap();
                search.end(c, None, r).unwrap();
            }
        };
        // Before any confirmation the search is not bounded.
        walk_pair(&mut search, &mut c);
        let confirmed = c.cmac.weights().to_vec();
        assert!(confirmed.iter().any(|w| w.abs() > 0.05));
        search.anchor(&c);
        // A correction copied in from elsewhere (the guardians) is not the search's move.
        let mut w = confirmed.clone();
        w[0] += 0.5;
        c.cmac.set_weights(&w).unwrap();
        // Pairs that keep preferring one side.
        for _ in 0..20 {
            walk_pair(&mut search, &mut c);
        }
        let moved: Vec<f64> = c
            .cmac
            .weights()
            .iter()
            .zip(&confirmed)
            .map(|(a, b)| a - b)
            .collect();
        assert!((moved[0] - 0.5).abs() <= 0.01 + 1e-12);
        let moved = &moved[1..];
        assert!(moved.iter().all(|d| d.abs() <= 0.01 + 1e-12));
        assert!(moved.iter().any(|d| d.abs() > 0.009), "it does move");
        // What it saved comes back with the settings of the controller loading it.
        let unbounded = EpisodeSearch::new(&unbounded(), 3).unwrap();
        let json = serde_json::to_string(&search).unwrap();
        let saved: EpisodeSearch = serde_json::from_str(&json).unwrap();
        assert_eq!(unbounded.restored(&saved).trust_region_rad, 0.0);
        assert_eq!(search.restored(&saved), search);
    }

    #[test]
    fn a_failed_episode_counts_its_missing_periods_as_failures() {
        assert_eq!(episode_reinforcement(0.0, 100, 100), 0.0);
        assert_eq!(episode_reinforcement(-1.0, 50, 100), -0.51);
        assert!(episode_reinforcement(-0.5, 10, 100) < episode_reinforcement(-0.5, 90, 100));
    }
}
