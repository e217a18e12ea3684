//! Exploration rules that turn a raw reinforcement into the factor multiplying `(y − a)`
//! in the weight update, and that set the Gaussian's standard deviation: Self Scaling
//! Reinforcement (SSR, eqs. 9–15 of the appendix, section 7, and eq. 2 of section 3.3)
//! and the Stochastic Real-Valued unit (SRV, eqs. 7–8), behind one trait
//! [`Exploration`] and one serialisable enum [`ExplorationRule`] so the two can be
//! swapped and compared.
//!
//! Use, once per control step: draw `y ~ N(a, sigma())` (see [`crate::GaussianUnit`]),
//! act, receive `r`, then `factor = observe(r)` and
//! `cmac.reinforce(&act, &y, factor, alpha)`, which is eq. (1)/(14) for SSR and eq. (7)
//! for SRV.
//!
//! # SSR: order of the equations
//! Each [`Ssr::observe`] does, in this order:
//! 1. eqs. (10)–(11): widen `[rmin, rmax]` to include `r`;
//! 2. eq. (9): `r̂ = exp(r − rmax) − exp(rmin − r)` with the widened range;
//! 3. eqs. (12)–(13): pull `rmax` and `rmin` towards `r` by `λ`;
//! 4. eq. (15): `σ ← γ σ + (1 − γ)(rmax − rmin)` with the range after step 3.
//!
//! Why this order: the paper numbers the equations so, and computing `r̂` between the
//! widening and the pull judges `r` against the range of reinforcements seen so far
//! *including r itself*. That keeps `r̂` in `[ε − 1, 1 − ε]` (`ε = exp(rmin − rmax)`), gives
//! exactly the paper's "if r = rmax then r̂ = 1 − ε", and lets a reinforcement outside the
//! old range score the full ±(1 − ε) at once; the pull is forgetting, which should shape
//! the scale for the next reinforcement, not shrink the one `r` is judged on. Eq. (15)
//! then uses the newest range, rmax(t+1) − rmin(t+1).
//!
//! The Gaussian's standard deviation is `k σ`, `k` being the search factor of Figure 9
//! and section 5.
//!
//! # SRV: interpretation
//! Eq. (7)'s factor is `(r − r̄)/σ`, where `σ` is the standard deviation the action was
//! drawn with, so [`Srv::observe`] uses the σ in force before it sees `r`, then updates.
//! `r̄` is an exponential running average, `r̄ ← r̄ + ρ (r − r̄)` (our choice; the paper
//! only says "the average of r"), updated after the factor is computed so that `r` is
//! compared with what was expected before it arrived, as in Gullapalli's SRV. `max(r)` in
//! eq. (8) is the running maximum of all reinforcements, starting at `r_max_init` (set it
//! to the best reinforcement possible if that is known). `σ = max(k (max(r) − r̄),
//! sigma_floor)`; the floor keeps the division in eq. (7) finite when `r̄` reaches
//! `max(r)`.

use crate::error::{check_finite_scalar, LearnError};
use serde::{Deserialize, Serialize};

/// An exploration rule: what multiplies `(y − a)` in the update, and how wide to search.
pub trait Exploration {
    /// Take the raw reinforcement `r` of the last action and return the factor that
    /// multiplies `(y − a)` in the weight update (SSR: `r̂`; SRV: `(r − r̄)/σ`). Updates the
    /// rule's state. A non-finite `r` is an error and changes nothing.
    fn observe(&mut self, r: f64) -> Result<f64, LearnError>;

    /// Standard deviation of the Gaussian for the next action (in the action's units).
    fn sigma(&self) -> f64;
}

/// Eq. (9): SSR's scaled reinforcement `exp(r − rmax) − exp(rmin − r)` for a given range,
/// with no state change. Equal to `1 − ε` at `r = rmax` and `ε − 1` at `r = rmin`, with
/// `ε = exp(rmin − rmax)`.
pub fn ssr_scale(r: f64, r_min: f64, r_max: f64) -> f64 {
    (r - r_max).exp() - (r_min - r).exp()
}

fn check_open_unit(name: &str, value: f64) -> Result<(), LearnError> {
    if value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(LearnError::invalid(
            name,
            format!("must lie strictly between 0 and 1, got {value}"),
        ))
    }
}

fn check_non_negative(name: &str, value: f64) -> Result<(), LearnError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(LearnError::invalid(
            name,
            format!("must be finite and not negative, got {value}"),
        ))
    }
}

fn check_finite_param(name: &str, value: f64) -> Result<(), LearnError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(LearnError::invalid(
            name,
            format!("must be finite, got {value}"),
        ))
    }
}

/// Parameters of SSR.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SsrParams {
    /// λ of eqs. (12)–(13), in (0, 1): how much of the old rmax/rmin is kept each step
    /// (close to 1 forgets slowly).
    pub lambda: f64,
    /// γ of eq. (15), in (0, 1): averaging factor of σ.
    pub gamma: f64,
    /// Search factor `k ≥ 0`: the Gaussian's standard deviation is `k σ`. 0 gives
    /// deterministic actions (the paper's pre-training with zero standard deviation).
    pub k: f64,
    /// Initial rmax.
    pub r_max_init: f64,
    /// Initial rmin, at most `r_max_init`.
    pub r_min_init: f64,
    /// Initial σ of eq. (15) (before multiplying by `k`), at least 0.
    pub sigma_init: f64,
}

impl SsrParams {
    fn validate(&self) -> Result<(), LearnError> {
        check_open_unit("lambda", self.lambda)?;
        check_open_unit("gamma", self.gamma)?;
        check_non_negative("k", self.k)?;
        check_finite_param("r_max_init", self.r_max_init)?;
        check_finite_param("r_min_init", self.r_min_init)?;
        if self.r_min_init > self.r_max_init {
            return Err(LearnError::invalid(
                "r_min_init",
                format!(
                    "must not exceed r_max_init ({}), got {}",
                    self.r_max_init, self.r_min_init
                ),
            ));
        }
        check_non_negative("sigma_init", self.sigma_init)
    }
}

/// Serialised form of [`Ssr`], validated on load.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SsrState {
    params: SsrParams,
    r_max: f64,
    r_min: f64,
    spread: f64,
}

/// Self Scaling Reinforcement (eqs. 9–15); see the module docs for the order of updates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SsrState", into = "SsrState")]
pub struct Ssr {
    params: SsrParams,
    r_max: f64,
    r_min: f64,
    /// σ of eq. (15), before multiplying by `k`.
    spread: f64,
}

impl From<Ssr> for SsrState {
    fn from(s: Ssr) -> Self {
        SsrState {
            params: s.params,
            r_max: s.r_max,
            r_min: s.r_min,
            spread: s.spread,
        }
    }
}

impl TryFrom<SsrState> for Ssr {
    type Error = LearnError;
    fn try_from(s: SsrState) -> Result<Self, LearnError> {
        s.params.validate()?;
        check_finite_param("r_max", s.r_max)?;
        check_finite_param("r_min", s.r_min)?;
        if s.r_min > s.r_max {
            return Err(LearnError::invalid("r_min", "must not exceed r_max"));
        }
        check_non_negative("spread", s.spread)?;
        Ok(Ssr {
            params: s.params,
            r_max: s.r_max,
            r_min: s.r_min,
            spread: s.spread,
        })
    }
}

impl Ssr {
    /// A new SSR rule; errors name the bad parameter.
    pub fn new(params: SsrParams) -> Result<Self, LearnError> {
        params.validate()?;
        Ok(Ssr {
            params,
            r_max: params.r_max_init,
            r_min: params.r_min_init,
            spread: params.sigma_init,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SsrParams {
        &self.params
    }

    /// Current rmax.
    pub fn r_max(&self) -> f64 {
        self.r_max
    }

    /// Current rmin.
    pub fn r_min(&self) -> f64 {
        self.r_min
    }

    /// Eq. (9) for `r` against the current range, without updating (for evaluation).
    pub fn scale(&self, r: f64) -> f64 {
        ssr_scale(r, self.r_min.min(r), self.r_max.max(r))
    }
}

impl Exploration for Ssr {
    fn observe(&mut self, r: f64) -> Result<f64, LearnError> {
        check_finite_scalar("r", r)?;
        let lambda = self.params.lambda;
        // Eqs. (10)-(11).
        let r_max = self.r_max.max(r);
        let r_min = self.r_min.min(r);
        // Eq. (9).
        let r_hat = ssr_scale(r, r_min, r_max);
        // Eqs. (12)-(13). Both are convex combinations of values ≥ r (resp. ≤ r), so
        // rmin ≤ r ≤ rmax still holds.
        self.r_max = lambda * r_max + (1.0 - lambda) * r;
        self.r_min = lambda * r_min + (1.0 - lambda) * r;
        // Eq. (15).
        let gamma = self.params.gamma;
        self.spread = gamma * self.spread + (1.0 - gamma) * (self.r_max - self.r_min);
        Ok(r_hat)
    }

    fn sigma(&self) -> f64 {
        self.params.k * self.spread
    }
}

/// Parameters of SRV.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SrvParams {
    /// Rate `ρ` in (0, 1] of the running average `r̄ ← r̄ + ρ (r − r̄)`.
    pub rho: f64,
    /// Search factor `k ≥ 0` of eq. (8).
    pub k: f64,
    /// Initial `max(r)`.
    pub r_max_init: f64,
    /// Initial `r̄`, at most `r_max_init`.
    pub r_bar_init: f64,
    /// Smallest σ, > 0, so that eq. (7) never divides by zero.
    pub sigma_floor: f64,
}

impl SrvParams {
    fn validate(&self) -> Result<(), LearnError> {
        if !(self.rho > 0.0 && self.rho <= 1.0) {
            return Err(LearnError::invalid(
                "rho",
                format!("must lie in (0, 1], got {}", self.rho),
            ));
        }
        check_non_negative("k", self.k)?;
        check_finite_param("r_max_init", self.r_max_init)?;
        check_finite_param("r_bar_init", self.r_bar_init)?;
        if self.r_bar_init > self.r_max_init {
            return Err(LearnError::invalid(
                "r_bar_init",
                format!(
                    "must not exceed r_max_init ({}), got {}",
                    self.r_max_init, self.r_bar_init
                ),
            ));
        }
        if !(self.sigma_floor.is_finite() && self.sigma_floor > 0.0) {
            return Err(LearnError::invalid(
                "sigma_floor",
                format!("must be finite and positive, got {}", self.sigma_floor),
            ));
        }
        Ok(())
    }
}

/// Serialised form of [`Srv`], validated on load.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SrvState {
    params: SrvParams,
    r_bar: f64,
    r_max: f64,
}

/// Stochastic Real-Valued unit (eqs. 7–8); see the module docs for the interpretation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SrvState", into = "SrvState")]
pub struct Srv {
    params: SrvParams,
    r_bar: f64,
    r_max: f64,
}

impl From<Srv> for SrvState {
    fn from(s: Srv) -> Self {
        SrvState {
            params: s.params,
            r_bar: s.r_bar,
            r_max: s.r_max,
        }
    }
}

impl TryFrom<SrvState> for Srv {
    type Error = LearnError;
    fn try_from(s: SrvState) -> Result<Self, LearnError> {
        s.params.validate()?;
        check_finite_param("r_bar", s.r_bar)?;
        check_finite_param("r_max", s.r_max)?;
        Ok(Srv {
            params: s.params,
            r_bar: s.r_bar,
            r_max: s.r_max,
        })
    }
}

impl Srv {
    /// A new SRV rule; errors name the bad parameter.
    pub fn new(params: SrvParams) -> Result<Self, LearnError> {
        params.validate()?;
        Ok(Srv {
            params,
            r_bar: params.r_bar_init,
            r_max: params.r_max_init,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SrvParams {
        &self.params
    }

    /// Current running average `r̄`.
    pub fn r_bar(&self) -> f64 {
        self.r_bar
    }

    /// Current `max(r)`.
    pub fn r_max(&self) -> f64 {
        self.r_max
    }
}

impl Exploration for Srv {
    fn observe(&mut self, r: f64) -> Result<f64, LearnError> {
        check_finite_scalar("r", r)?;
        // σ the action was drawn with, before this reinforcement updates anything.
        let factor = (r - self.r_bar) / self.sigma();
        self.r_max = self.r_max.max(r);
        self.r_bar += self.params.rho * (r - self.r_bar);
        Ok(factor)
    }

    fn sigma(&self) -> f64 {
        (self.params.k * (self.r_max - self.r_bar)).max(self.params.sigma_floor)
    }
}

/// Either rule, chosen at run time and serialisable with its state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ExplorationRule {
    /// Self Scaling Reinforcement.
    Ssr(Ssr),
    /// Stochastic Real-Valued unit.
    Srv(Srv),
}

impl ExplorationRule {
    /// An SSR rule.
    pub fn ssr(params: SsrParams) -> Result<Self, LearnError> {
        Ssr::new(params).map(ExplorationRule::Ssr)
    }

    /// An SRV rule.
    pub fn srv(params: SrvParams) -> Result<Self, LearnError> {
        Srv::new(params).map(ExplorationRule::Srv)
    }
}

impl Exploration for ExplorationRule {
    fn observe(&mut self, r: f64) -> Result<f64, LearnError> {
        match self {
            ExplorationRule::Ssr(s) => s.observe(r),
            ExplorationRule::Srv(s) => s.observe(r),
        }
    }

    fn sigma(&self) -> f64 {
        match self {
            ExplorationRule::Ssr(s) => s.sigma(),
            ExplorationRule::Srv(s) => s.sigma(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ssr_params() -> SsrParams {
        SsrParams {
            lambda: 0.9,
            gamma: 0.8,
            k: 0.5,
            r_max_init: 2.0,
            r_min_init: -1.0,
            sigma_init: 1.0,
        }
    }

    fn srv_params() -> SrvParams {
        SrvParams {
            rho: 0.1,
            k: 2.0,
            r_max_init: 1.0,
            r_bar_init: 0.0,
            sigma_floor: 1e-6,
        }
    }

    #[test]
    fn ssr_end_values_match_the_paper() {
        let (r_min, r_max) = (-1.0f64, 2.0f64);
        let eps = (r_min - r_max).exp();
        assert_eq!(ssr_scale(r_max, r_min, r_max), 1.0 - eps);
        assert_eq!(ssr_scale(r_min, r_min, r_max), eps - 1.0);
        // Through the rule: a reinforcement at rmax (or rmin) scores 1 − ε (ε − 1).
        let mut ssr = Ssr::new(ssr_params()).unwrap();
        assert_eq!(ssr.observe(2.0).unwrap(), 1.0 - eps);
        let mut ssr = Ssr::new(ssr_params()).unwrap();
        assert_eq!(ssr.observe(-1.0).unwrap(), eps - 1.0);
    }

    #[test]
    fn ssr_update_order_widen_score_pull_average() {
        let p = ssr_params();
        let mut ssr = Ssr::new(p).unwrap();
        let r = 3.0; // above rmax = 2
        let r_hat = ssr.observe(r).unwrap();
        // Scored against the widened range [-1, 3].
        assert_eq!(r_hat, ssr_scale(3.0, -1.0, 3.0));
        // Then pulled towards r.
        let (lambda, widened_max, widened_min) = (0.9, 3.0, -1.0);
        assert_eq!(ssr.r_max(), lambda * widened_max + (1.0 - lambda) * r);
        assert_eq!(ssr.r_min(), lambda * widened_min + (1.0 - lambda) * r);
        // Then eq. (15) with the pulled range, times k.
        let spread = 0.8 * 1.0 + (1.0 - 0.8) * (ssr.r_max() - ssr.r_min());
        assert_eq!(ssr.sigma(), 0.5 * spread);
    }

    #[test]
    fn ssr_flattens_and_sigma_vanishes_as_the_range_shrinks() {
        // The largest |r̂| over [rmin, rmax] is 1 − exp(rmin − rmax): it falls with the range.
        let peak = |range: f64| ssr_scale(range, 0.0, range);
        assert!(peak(8.0) > peak(2.0) && peak(2.0) > peak(0.5) && peak(0.5) > peak(0.01));
        assert!(peak(0.01) < 0.011);
        // A rule fed a constant reinforcement: the range and σ shrink towards zero, and so
        // does r̂ for any r in the range. (σ, a lagged average of the range, first rises
        // from its initial 1 towards the initial range 3, so it is checked from step 20.)
        let mut ssr = Ssr::new(ssr_params()).unwrap();
        let mut last_range = f64::INFINITY;
        let mut last_sigma = f64::INFINITY;
        for step in 0..400 {
            ssr.observe(0.5).unwrap();
            let range = ssr.r_max() - ssr.r_min();
            assert!(range <= last_range, "step {step}");
            if step > 20 {
                assert!(ssr.sigma() < last_sigma, "step {step}");
            }
            last_range = range;
            last_sigma = ssr.sigma();
        }
        assert!(
            last_range < 1e-12 && last_sigma < 1e-12,
            "{last_range} {last_sigma}"
        );
        assert!(ssr.scale(ssr.r_max()).abs() < 1e-12);
    }

    #[test]
    fn ssr_reinforcement_outside_the_range_widens_it_again() {
        let mut ssr = Ssr::new(ssr_params()).unwrap();
        for _ in 0..400 {
            ssr.observe(0.5).unwrap();
        }
        let sigma_converged = ssr.sigma();
        let r_hat = ssr.observe(5.5).unwrap();
        // Scored as the best ever: 1 − exp(−5) (the old range had shrunk to {0.5}).
        assert!((r_hat - (1.0 - (-5.0f64).exp())).abs() < 1e-12, "{r_hat}");
        assert!(ssr.r_max() - ssr.r_min() > 0.9 * 5.0 - 1e-9);
        assert!(ssr.sigma() > sigma_converged + 0.4);
        // And a low one scores near −1.
        let r_hat = ssr.observe(-10.0).unwrap();
        assert!(r_hat < -0.99, "{r_hat}");
    }

    #[test]
    fn srv_factor_and_sigma() {
        let mut srv = Srv::new(srv_params()).unwrap();
        // σ = k (max − r̄) = 2 (1 − 0) = 2.
        assert_eq!(srv.sigma(), 2.0);
        assert_eq!(srv.observe(0.5).unwrap(), (0.5 - 0.0) / 2.0);
        assert_eq!(srv.r_bar(), 0.05);
        assert_eq!(srv.sigma(), 2.0 * (1.0 - 0.05));
        // A new maximum raises max(r).
        srv.observe(3.0).unwrap();
        assert_eq!(srv.r_max(), 3.0);
        // Always at the maximum: r̄ → max(r) and σ falls to the floor, never to zero.
        for _ in 0..2000 {
            srv.observe(3.0).unwrap();
        }
        assert_eq!(srv.sigma(), 1e-6);
        assert!(srv.observe(3.0).unwrap().is_finite());
    }

    #[test]
    fn rules_are_interchangeable_and_serialise() {
        let mut rules = vec![
            ExplorationRule::ssr(ssr_params()).unwrap(),
            ExplorationRule::srv(srv_params()).unwrap(),
        ];
        for rule in &mut rules {
            for r in [0.1, -0.3, 0.7, 0.2] {
                rule.observe(r).unwrap();
            }
            let json = serde_json::to_string(rule).unwrap();
            let mut back: ExplorationRule = serde_json::from_str(&json).unwrap();
            assert_eq!(&back, rule);
            assert_eq!(
                back.observe(0.4).unwrap().to_bits(),
                rule.observe(0.4).unwrap().to_bits()
            );
            assert_eq!(back.sigma().to_bits(), rule.sigma().to_bits());
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let name = |e: LearnError| match e {
            LearnError::InvalidParameter { parameter, .. } => parameter,
            other => panic!("{other:?}"),
        };
        let p = ssr_params();
        for (params, expected) in [
            (SsrParams { lambda: 1.0, ..p }, "lambda"),
            (SsrParams { lambda: 0.0, ..p }, "lambda"),
            (
                SsrParams {
                    lambda: f64::NAN,
                    ..p
                },
                "lambda",
            ),
            (SsrParams { gamma: -0.1, ..p }, "gamma"),
            (SsrParams { k: -1.0, ..p }, "k"),
            (
                SsrParams {
                    r_max_init: f64::INFINITY,
                    ..p
                },
                "r_max_init",
            ),
            (
                SsrParams {
                    r_min_init: 3.0,
                    ..p
                },
                "r_min_init",
            ),
            (
                SsrParams {
                    sigma_init: -1.0,
                    ..p
                },
                "sigma_init",
            ),
        ] {
            assert_eq!(name(Ssr::new(params).unwrap_err()), expected);
        }
        let q = srv_params();
        for (params, expected) in [
            (SrvParams { rho: 0.0, ..q }, "rho"),
            (SrvParams { rho: 1.5, ..q }, "rho"),
            (SrvParams { k: f64::NAN, ..q }, "k"),
            (
                SrvParams {
                    r_bar_init: 2.0,
                    ..q
                },
                "r_bar_init",
            ),
            (
                SrvParams {
                    sigma_floor: 0.0,
                    ..q
                },
                "sigma_floor",
            ),
        ] {
            assert_eq!(name(Srv::new(params).unwrap_err()), expected);
        }
        // NaN reinforcement: an error, and the state is untouched.
        let mut ssr = Ssr::new(p).unwrap();
        let before = ssr.clone();
        assert!(matches!(
            ssr.observe(f64::NAN),
            Err(LearnError::NotFinite { argument: "r", .. })
        ));
        assert_eq!(ssr, before);
        let mut srv = Srv::new(q).unwrap();
        assert!(srv.observe(f64::INFINITY).is_err());
        assert_eq!(srv, Srv::new(q).unwrap());
        // Tampered state is rejected on load.
        let json = serde_json::to_string(&Ssr::new(p).unwrap())
            .unwrap()
            .replace("\"r_min\":-1.0", "\"r_min\":9.0");
        assert!(serde_json::from_str::<Ssr>(&json).is_err());
    }

    proptest! {
        #[test]
        fn ssr_scale_is_increasing_in_r(r_min in -50.0f64..50.0, width in 1e-3f64..40.0, a in 0.0f64..1.0, b in 0.0f64..1.0) {
            let r_max = r_min + width;
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assume!(hi - lo > 1e-6);
            let (r1, r2) = (r_min + lo * width, r_min + hi * width);
            prop_assert!(ssr_scale(r1, r_min, r_max) < ssr_scale(r2, r_min, r_max));
        }

        #[test]
        fn ssr_keeps_r_hat_in_bounds(rs in proptest::collection::vec(-100.0f64..100.0, 1..50)) {
            let mut ssr = Ssr::new(ssr_params()).unwrap();
            for r in rs {
                let r_hat = ssr.observe(r).unwrap();
                // [ε − 1, 1 − ε] in exact arithmetic; ε can round away for wide ranges.
                prop_assert!((-1.0..=1.0).contains(&r_hat), "{r_hat}");
                prop_assert!(ssr.r_min() <= r + 1e-9 && r <= ssr.r_max() + 1e-9);
                prop_assert!(ssr.sigma() >= 0.0);
            }
        }
    }
}
