//! TD prediction for the critics, eqs. (4)–(6) of sections 3.3 and 7 (Sutton 1988;
//! Barto, Sutton & Anderson 1983), with a one-output CMAC as the predictor `p(x)`.
//!
//! On every step from state `x_{k−1}` to `x_k` with raw reinforcement `r`, eq. (4)/(5)
//! gives the developed reinforcement
//! `r̂ = r + γ p(x_k) − p(x_{k−1})`,
//! and the prediction is updated by eq. (6).
//!
//! **Reading of eq. (6).** The paper writes `p(x_k, t) = p(x_k, t_l) + β r̂`, "t_l the time
//! when state x_k was last visited": the second argument of `p` is the time at which a
//! stored prediction was made, and the prediction being corrected is the one made when
//! the state was last visited. Since `r̂` is only known after leaving a state, the state
//! whose prediction it corrects is the one just left, `x_{k−1}`; that is standard TD(0),
//! and we implement it so: `p(x_{k−1}) ← p(x_{k−1}) + β r̂`, both predictions in `r̂` taken
//! with the weights before the update. With this crate's CMAC normalisation (see
//! [`crate::cmac`]) every active weight of `x_{k−1}` moves by `β r̂`, so the prediction
//! there moves by exactly `β r̂`.
//!
//! **Episodes.** The first [`TdCritic::step`] of an episode has no previous state: it
//! remembers `x_0` and returns `r` unchanged, with no update. A failure is terminal: the
//! failed state has no future, its prediction counts as 0, so [`TdCritic::terminal`]
//! returns `r̂ = r − p(x_{k−1})`, updates `p(x_{k−1})`, and forgets the previous state, so
//! the next episode starts afresh. [`TdCritic::reset_episode`] forgets it without an
//! update (an episode cut short without a failure, e.g. a time limit).
//!
//! **Evaluation.** With `set_learning(false)` the critic computes the same `r̂` and
//! tracks states, but never changes its weights.
//!
//! Parameter ranges: the paper states `0 < γ < 1` and `0 < β < 1`; we also accept the
//! meaningful ends `γ = 0` (myopic), `γ = 1` (undiscounted, episodic) and `β = 1`.

use crate::cmac::Cmac;
use crate::error::{check_finite_scalar, LearnError};
use serde::{Deserialize, Serialize};

/// Serialised form of [`TdCritic`], validated on load.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct TdState {
    cmac: Cmac,
    gamma: f64,
    beta: f64,
    learning: bool,
    previous: Option<Vec<f64>>,
}

/// A TD(0) critic: see the module docs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "TdState", into = "TdState")]
pub struct TdCritic {
    cmac: Cmac,
    gamma: f64,
    beta: f64,
    learning: bool,
    /// The previous state's input, `x_{k−1}`, if inside an episode.
    previous: Option<Vec<f64>>,
    /// Buffer kept between episodes so that steps do not allocate.
    buffer: Vec<f64>,
}

impl PartialEq for TdCritic {
    fn eq(&self, other: &Self) -> bool {
        // `buffer` is scratch space, not state.
        self.cmac == other.cmac
            && self.gamma == other.gamma
            && self.beta == other.beta
            && self.learning == other.learning
            && self.previous == other.previous
    }
}

impl From<TdCritic> for TdState {
    fn from(c: TdCritic) -> Self {
        TdState {
            cmac: c.cmac,
            gamma: c.gamma,
            beta: c.beta,
            learning: c.learning,
            previous: c.previous,
        }
    }
}

impl TryFrom<TdState> for TdCritic {
    type Error = LearnError;
    fn try_from(s: TdState) -> Result<Self, LearnError> {
        let mut critic = TdCritic::new(s.cmac, s.gamma, s.beta)?;
        critic.learning = s.learning;
        if let Some(x) = s.previous {
            critic.cmac.activate(&x)?;
            critic.previous = Some(x);
        }
        Ok(critic)
    }
}

impl TdCritic {
    /// A critic predicting with `cmac` (which must have exactly one output), discount
    /// `gamma` in [0, 1] and learning rate `beta` in (0, 1]. Learning is on.
    pub fn new(cmac: Cmac, gamma: f64, beta: f64) -> Result<Self, LearnError> {
        if cmac.outputs() != 1 {
            return Err(LearnError::invalid(
                "cmac.outputs",
                format!(
                    "a critic predicts one value, the CMAC has {} outputs",
                    cmac.outputs()
                ),
            ));
        }
        if !(0.0..=1.0).contains(&gamma) {
            return Err(LearnError::invalid(
                "gamma",
                format!("must lie in [0, 1], got {gamma}"),
            ));
        }
        if !(beta > 0.0 && beta <= 1.0) {
            return Err(LearnError::invalid(
                "beta",
                format!("must lie in (0, 1], got {beta}"),
            ));
        }
        Ok(TdCritic {
            buffer: Vec::with_capacity(cmac.inputs()),
            cmac,
            gamma,
            beta,
            learning: true,
            previous: None,
        })
    }

    /// The predictor.
    pub fn cmac(&self) -> &Cmac {
        &self.cmac
    }

    /// The predictor, for pre-training or initialisation (e.g. `fill_weights`).
    pub fn cmac_mut(&mut self) -> &mut Cmac {
        &mut self.cmac
    }

    /// Discount γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// Learning rate β.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Whether steps update the prediction.
    pub fn learning(&self) -> bool {
        self.learning
    }

    /// Switch learning on or off (off: evaluation, `r̂` is computed but nothing learned).
    pub fn set_learning(&mut self, learning: bool) {
        self.learning = learning;
    }

    /// Whether an episode is under way (a previous state is remembered).
    pub fn in_episode(&self) -> bool {
        self.previous.is_some()
    }

    /// The prediction `p(x)`.
    pub fn predict(&self, x: &[f64]) -> Result<f64, LearnError> {
        let act = self.cmac.activate(x)?;
        Ok(self.cmac.output_scalar(&act))
    }

    /// One step into state `x` with raw reinforcement `r`: returns
    /// `r̂ = r + γ p(x) − p(x_{k−1})` and, when learning, moves `p(x_{k−1})` by `β r̂`.
    /// The first step of an episode returns `r` and updates nothing.
    pub fn step(&mut self, x: &[f64], r: f64) -> Result<f64, LearnError> {
        check_finite_scalar("r", r)?;
        let act = self.cmac.activate(x)?;
        let r_hat = match &self.previous {
            None => r,
            Some(prev) => {
                let prev_act = self.cmac.activate(prev)?;
                let r_hat = r + self.gamma * self.cmac.output_scalar(&act)
                    - self.cmac.output_scalar(&prev_act);
                if self.learning {
                    self.cmac.add_to_output(&prev_act, &[self.beta * r_hat])?;
                }
                r_hat
            }
        };
        // Remember x in place, reusing the buffer of the state it replaces.
        let mut stored = self
            .previous
            .take()
            .unwrap_or_else(|| std::mem::take(&mut self.buffer));
        stored.clear();
        stored.extend_from_slice(x);
        self.previous = Some(stored);
        Ok(r_hat)
    }

    /// A terminal step (failure) with raw reinforcement `r`: the failed state predicts 0,
    /// so `r̂ = r − p(x_{k−1})`; when learning, `p(x_{k−1})` moves by `β r̂`. The episode ends.
    /// Without a previous state, returns `r` and updates nothing.
    pub fn terminal(&mut self, r: f64) -> Result<f64, LearnError> {
        check_finite_scalar("r", r)?;
        let r_hat = match &self.previous {
            None => r,
            Some(prev) => {
                let prev_act = self.cmac.activate(prev)?;
                let r_hat = r - self.cmac.output_scalar(&prev_act);
                if self.learning {
                    self.cmac.add_to_output(&prev_act, &[self.beta * r_hat])?;
                }
                r_hat
            }
        };
        self.reset_episode();
        Ok(r_hat)
    }

    /// Forget the previous state without learning; the next step starts an episode.
    pub fn reset_episode(&mut self) {
        if let Some(prev) = self.previous.take() {
            self.buffer = prev;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmac::{CmacConfig, InputSpec};

    /// One input, 6 cells, one layer: a table, so each state has its own prediction.
    fn chain_critic(gamma: f64, beta: f64) -> TdCritic {
        let cmac = Cmac::new(CmacConfig::new(
            vec![InputSpec::clipped("s", 0.0, 6.0, 6)],
            1,
            1,
        ))
        .unwrap();
        TdCritic::new(cmac, gamma, beta).unwrap()
    }

    #[test]
    fn first_step_returns_r_without_update() {
        let mut critic = chain_critic(0.9, 0.5);
        assert_eq!(critic.step(&[0.5], 0.7).unwrap(), 0.7);
        assert!(critic.cmac().weights().iter().all(|&w| w == 0.0));
        assert!(critic.in_episode());
    }

    #[test]
    fn step_is_eq5_and_updates_the_state_just_left() {
        let mut critic = chain_critic(0.9, 0.5);
        let mut w = vec![0.0; 6];
        w[1] = 2.0; // p(cell 1) = 2
        w[2] = 1.0; // p(cell 2) = 1
        critic.cmac_mut().set_weights(&w).unwrap();
        critic.step(&[1.5], 0.0).unwrap();
        let r_hat = critic.step(&[2.5], 0.3).unwrap();
        assert_eq!(r_hat, 0.3 + 0.9 * 1.0 - 2.0);
        assert_eq!(critic.predict(&[1.5]).unwrap(), 2.0 + 0.5 * r_hat);
        assert_eq!(critic.predict(&[2.5]).unwrap(), 1.0);
    }

    #[test]
    fn terminal_is_r_minus_prediction_and_ends_the_episode() {
        let mut critic = chain_critic(0.9, 0.5);
        critic.cmac_mut().fill_weights(0.4).unwrap();
        critic.step(&[3.5], 0.0).unwrap();
        let r_hat = critic.terminal(-1.0).unwrap();
        assert_eq!(r_hat, -1.0 - 0.4);
        assert_eq!(critic.predict(&[3.5]).unwrap(), 0.4 + 0.5 * r_hat);
        assert!(!critic.in_episode());
        // The next episode starts without a previous state: no update on its first step.
        let before = critic.cmac().weights().to_vec();
        assert_eq!(critic.step(&[0.5], 0.25).unwrap(), 0.25);
        assert_eq!(critic.cmac().weights(), before.as_slice());
        // A terminal without a previous state likewise.
        critic.reset_episode();
        assert_eq!(critic.terminal(-1.0).unwrap(), -1.0);
        assert_eq!(critic.cmac().weights(), before.as_slice());
    }

    #[test]
    fn learns_discounted_predictions_along_a_chain() {
        // Walk cells 0 → 5, reward 0 each step, then succeed with r = 1 at the end. TD(0)
        // converges to p(cell c) = γ^(5 − c).
        let gamma = 0.8;
        let mut critic = chain_critic(gamma, 0.3);
        for _ in 0..500 {
            for c in 0..6 {
                critic.step(&[c as f64 + 0.5], 0.0).unwrap();
            }
            critic.terminal(1.0).unwrap();
        }
        for c in 0..6 {
            let p = critic.predict(&[c as f64 + 0.5]).unwrap();
            let expected = gamma.powi(5 - c);
            assert!((p - expected).abs() < 1e-6, "cell {c}: {p} vs {expected}");
        }
    }

    #[test]
    fn failure_zone_is_learned_as_negative() {
        // Episodes that end in failure after state 4 give negative predictions that grow
        // in size towards the failure, as a critic should "locate failure zones".
        let mut critic = chain_critic(0.9, 0.5);
        for _ in 0..300 {
            for c in 2..5 {
                critic.step(&[c as f64 + 0.5], 0.0).unwrap();
            }
            critic.terminal(-1.0).unwrap();
        }
        let p: Vec<f64> = (2..5)
            .map(|c| critic.predict(&[c as f64 + 0.5]).unwrap())
            .collect();
        assert!(p[0] > p[1] && p[1] > p[2] && p[2] < -0.99, "{p:?}");
    }

    #[test]
    fn evaluation_computes_r_hat_without_learning() {
        let mut learning = chain_critic(0.9, 0.5);
        learning
            .cmac_mut()
            .set_weights(&[0.0, 1.0, 0.5, 0.0, 0.0, 0.0])
            .unwrap();
        let mut frozen = learning.clone();
        frozen.set_learning(false);
        for (x, r) in [(1.5, 0.0), (2.5, 0.2), (3.5, -0.1)] {
            // The first two steps see the same weights, so r̂ agrees.
            let a = learning.step(&[x], r).unwrap();
            let b = frozen.step(&[x], r).unwrap();
            if x < 3.0 {
                assert_eq!(a, b);
            }
        }
        assert_eq!(frozen.cmac().weights(), &[0.0, 1.0, 0.5, 0.0, 0.0, 0.0]);
        assert_ne!(learning.cmac().weights(), frozen.cmac().weights());
    }

    #[test]
    fn bad_input_is_an_error_and_changes_nothing() {
        let cmac = Cmac::new(crate::cmac::test_shapes::cpg()).unwrap();
        assert!(matches!(
            TdCritic::new(cmac, 0.9, 0.5),
            Err(LearnError::InvalidParameter { ref parameter, .. }) if parameter == "cmac.outputs"
        ));
        let cmac = Cmac::new(crate::cmac::test_shapes::posture(1)).unwrap();
        for (g, b, name) in [
            (1.1, 0.5, "gamma"),
            (f64::NAN, 0.5, "gamma"),
            (0.9, 0.0, "beta"),
            (0.9, 1.5, "beta"),
        ] {
            assert!(matches!(
                TdCritic::new(cmac.clone(), g, b),
                Err(LearnError::InvalidParameter { ref parameter, .. }) if parameter == name
            ));
        }
        let mut critic = TdCritic::new(cmac, 0.9, 0.5).unwrap();
        critic.step(&[0.1, 0.0, 0.0], 0.0).unwrap();
        let before = critic.clone();
        assert!(critic.step(&[0.1, f64::NAN, 0.0], 0.0).is_err());
        assert!(critic.step(&[0.1, 0.0], 0.0).is_err());
        assert!(critic.step(&[0.1, 0.0, 0.0], f64::NAN).is_err());
        assert!(critic.terminal(f64::INFINITY).is_err());
        assert_eq!(critic, before);
    }

    #[test]
    fn serde_round_trip_mid_episode() {
        let mut critic = chain_critic(0.9, 0.5);
        critic.step(&[0.5], 0.0).unwrap();
        critic.step(&[1.5], 0.1).unwrap();
        let json = serde_json::to_string(&critic).unwrap();
        let mut back: TdCritic = serde_json::from_str(&json).unwrap();
        assert_eq!(back, critic);
        assert_eq!(
            back.step(&[2.5], 0.3).unwrap().to_bits(),
            critic.step(&[2.5], 0.3).unwrap().to_bits()
        );
        assert_eq!(back, critic);
    }
}
