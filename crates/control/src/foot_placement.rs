//! Foot placement from the body's lean: a peripheral controller beyond the paper's four
//! (section 3.2), acting every control period on the CPG's step-length input, whose gains
//! the episode search learns (`crate::search`). A named option, `foot_placement`.
//!
//! Why: the CPG is a function of t, S and T only (section 3.1), so the walk it learns is an
//! open-loop limit cycle, and section 4.3 warns that a posture intervention of zero "would
//! mean that an open loop solution to biped dynamic walking has been found, which is very
//! unlikely". Measured, our learned walks fall within 2-4 s when both ankles are held 0.02 rad
//! off (their encoders miscalibrated): the torso drifts steadily forward or back, at
//! 0.05-0.1 rad/s, long before the posture guardian's pi/20 threshold, and the ankles, whose
//! centre of pressure can move only between heel and toe, cannot stop it. What stops a
//! falling walker is where it puts its next foot: Raibert's hoppers servo their lean and speed
//! through foot placement, and the capture point is the same idea. The paper itself teaches
//! foot placement from posture during pre-training ("the second controller's action is added
//! to the CPG's step length command thus controlling foot positions", section 4.1, Figure 12)
//! but keeps it only as a teacher of the posture CMAC; here it stays, inside the band, as a
//! controller of its own.
//!
//! The law, every period: the CPG reads the step length `S + dS` instead of `S`, with
//! `dS = b - g_p p - g_d dp/dt`, clamped to `+-max_change_m`, where `p` is the posture read
//! from the hand and shoulder encoders (positive leaning back) and `dp/dt` its rate, low-pass
//! filtered. Leaning forward (p < 0) lengthens the step, so the swing foot lands further ahead
//! and catches the body; leaning back shortens it. Only the CPG's input changes: the guardians,
//! the step obstacles and the odometry keep the commanded S. The gains `(b, g_p, g_d)` start at
//! `initial_gains` (zero in the shipped scenario: nothing is hand-set) and are learned by the
//! episode search, which perturbs them with the CPG's weights in each antithetic pair, each by
//! `search_scale` per unit of the search's sigma, and moves them by eq. (1) as it moves the
//! weights. Under the per-period search nothing learns them. Its perturbations come from a
//! random stream of its own, so the CPG's perturbations are those of the same run without it.

use crate::error::ControlError;
use crate::scenario::FootPlacementParams;
use biped_learn::GaussianUnit;
use serde::{Deserialize, Serialize};

/// A change of the step length at least this large counts as the controller acting (Figure
/// 24's share for it): 5 mm, 4 % of the default walk's 0.13 m steps.
pub const ACTING_M: f64 = 0.005;

/// The controller's learned state: its gains (saved in checkpoints).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FootPlacementGains {
    /// b: a constant change of the step length, m.
    pub offset_m: f64,
    /// g_p: step length per rad of posture, m/rad (positive: leaning forward lengthens it).
    pub posture_m_per_rad: f64,
    /// g_d: step length per rad/s of posture rate, m s/rad.
    pub rate_m_s_per_rad: f64,
    /// p_0: the posture the walk leans at, rad, learned as the mean of the postures read while
    /// learning; the law acts on `p - p_0`.
    #[serde(default)]
    pub posture_reference_rad: f64,
}

impl FootPlacementGains {
    /// The gains as a vector, in the order of `FootPlacementParams::search_scale`.
    pub fn to_array(self) -> [f64; 3] {
        [self.offset_m, self.posture_m_per_rad, self.rate_m_s_per_rad]
    }

    /// These gains with the searched ones replaced by a vector in that order.
    pub fn with_array(self, a: [f64; 3]) -> Self {
        FootPlacementGains {
            offset_m: a[0],
            posture_m_per_rad: a[1],
            rate_m_s_per_rad: a[2],
            ..self
        }
    }
}

/// Foot placement from posture (see the module docs).
#[derive(Debug, Clone)]
pub struct FootPlacement {
    params: FootPlacementParams,
    gains: FootPlacementGains,
    /// The episode search's perturbation of the gains, walked with while set.
    perturbation: [f64; 3],
    /// The search's own Gaussian unit for the gains' perturbations.
    gaussian: GaussianUnit,
    previous_posture_rad: Option<f64>,
    rate_rad_s: f64,
    last_change_m: f64,
}

impl FootPlacement {
    /// A controller at its initial gains; `seed` seeds its perturbations' random stream.
    pub fn new(params: &FootPlacementParams, seed: u64) -> Self {
        FootPlacement {
            params: params.clone(),
            gains: FootPlacementGains::default().with_array(params.initial_gains),
            perturbation: [0.0; 3],
            gaussian: GaussianUnit::new(seed ^ 0xF007_F007),
            previous_posture_rad: None,
            rate_rad_s: 0.0,
            last_change_m: 0.0,
        }
    }

    /// The gains learned so far (without the search's perturbation).
    pub fn gains(&self) -> FootPlacementGains {
        self.gains
    }

    /// Restore learned gains (from a checkpoint).
    pub fn set_gains(&mut self, gains: FootPlacementGains) {
        self.gains = gains;
    }

    /// A new episode: forget the posture rate's history.
    pub fn begin_episode(&mut self) {
        self.previous_posture_rad = None;
        self.rate_rad_s = 0.0;
        self.last_change_m = 0.0;
    }

    /// The change of the CPG's step-length input at this posture, m; `dt_s` is the control
    /// period. While `learning`, the posture reference takes an LMS step towards the posture
    /// (rate `reference_rate` a period).
    pub fn step_length_change_m(&mut self, posture_rad: f64, dt_s: f64, learning: bool) -> f64 {
        if learning {
            let p0 = &mut self.gains.posture_reference_rad;
            *p0 += self.params.reference_rate * (posture_rad - *p0);
        }
        if let Some(previous) = self.previous_posture_rad {
            let raw = (posture_rad - previous) / dt_s;
            let blend = dt_s / (self.params.rate_filter_s + dt_s);
            self.rate_rad_s += blend * (raw - self.rate_rad_s);
        }
        self.previous_posture_rad = Some(posture_rad);
        let g = self.walked_gains();
        let lean = posture_rad - self.gains.posture_reference_rad;
        let change = g[0] - g[1] * lean - g[2] * self.rate_rad_s;
        let m = self.params.max_change_m;
        self.last_change_m = change.clamp(-m, m);
        self.last_change_m
    }

    /// The last change given, m (0 before the first period of an episode).
    pub fn last_change_m(&self) -> f64 {
        self.last_change_m
    }

    /// The gains an episode walks with: the learned ones plus the search's perturbation.
    fn walked_gains(&self) -> [f64; 3] {
        let g = self.gains.to_array();
        std::array::from_fn(|i| g[i] + self.perturbation[i])
    }

    /// A fresh perturbation for the first episode of a pair, of standard deviation
    /// `sigma * search_scale` per gain; returns it.
    pub fn draw_perturbation(&mut self, sigma: f64) -> Result<[f64; 3], ControlError> {
        let mut unit = [0.0; 3];
        self.gaussian.sample(&[0.0; 3], 1.0, &mut unit)?;
        let eps = std::array::from_fn(|i| sigma * self.params.search_scale[i] * unit[i]);
        self.perturbation = eps;
        Ok(eps)
    }

    /// Walk the next episode with this perturbation (the antithetic partner's).
    pub fn set_perturbation(&mut self, eps: [f64; 3]) {
        self.perturbation = eps;
    }

    /// Walk without a perturbation.
    pub fn clear_perturbation(&mut self) {
        self.perturbation = [0.0; 3];
    }

    /// The search's update, eq. (1) for the pair: the gains move by `gain * eps`, the offset
    /// kept within +-its limit and the posture and rate gains within [0, limit]: a foot
    /// placed against the lean (a negative gain) only hastens the fall, and a search that
    /// wanders there finds walks so short that both halves of its pairs fall alike and it
    /// cannot climb back (seen once on seeds 1-9).
    pub fn learn(&mut self, gain: f64, eps: &[f64; 3]) {
        let g = self.gains.to_array();
        let lim = self.params.gain_limits;
        self.gains = self.gains.with_array(std::array::from_fn(|i| {
            let lowest = if i == 0 { -lim[i] } else { 0.0 };
            (g[i] + gain * eps[i]).clamp(lowest, lim[i])
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> FootPlacementParams {
        FootPlacementParams {
            enabled: true,
            initial_gains: [0.0, 1.0, 0.0],
            ..FootPlacementParams::default()
        }
    }

    #[test]
    fn leaning_forward_lengthens_the_step_and_the_change_is_bounded() {
        let mut fp = FootPlacement::new(&params(), 1);
        fp.begin_episode();
        let forward = fp.step_length_change_m(-0.05, 0.01, false);
        assert!((forward - 0.05).abs() < 1e-12, "{forward}");
        fp.begin_episode();
        let back = fp.step_length_change_m(0.05, 0.01, false);
        assert!((back + 0.05).abs() < 1e-12);
        fp.begin_episode();
        let far = fp.step_length_change_m(-1.0, 0.01, false);
        assert_eq!(far, fp.params.max_change_m);
        assert_eq!(fp.last_change_m(), far);
    }

    #[test]
    fn the_rate_term_damps_a_lean_that_is_growing() {
        let p = FootPlacementParams {
            initial_gains: [0.0, 0.0, 0.1],
            ..params()
        };
        let mut fp = FootPlacement::new(&p, 1);
        fp.begin_episode();
        assert_eq!(
            fp.step_length_change_m(0.0, 0.01, false),
            0.0,
            "no rate yet"
        );
        // Tipping forward at 1 rad/s: the filtered rate grows towards -1 and the step with it.
        let mut last = 0.0;
        for k in 1..50 {
            let change = fp.step_length_change_m(-0.01 * k as f64, 0.01, false);
            assert!(change > last - 1e-12);
            last = change;
        }
        assert!(last > 0.09 && last < 0.1, "{last}");
    }

    #[test]
    fn the_search_perturbs_walks_and_learns_within_the_limits() {
        let mut fp = FootPlacement::new(&params(), 7);
        let eps = fp.draw_perturbation(1.0).unwrap();
        assert!(eps.iter().all(|e| e.is_finite()));
        fp.begin_episode();
        let walked = fp.step_length_change_m(-0.05, 0.01, false);
        let expected = eps[0] + (1.0 + eps[1]) * 0.05;
        assert!((walked - expected).abs() < 1e-12);
        fp.clear_perturbation();
        assert_eq!(
            fp.gains().to_array(),
            [0.0, 1.0, 0.0],
            "perturbing learns nothing"
        );
        fp.learn(2.0, &[0.01, 0.5, 0.0]);
        assert_eq!(fp.gains().to_array(), [0.02, 2.0, 0.0]);
        fp.learn(1e6, &[1.0, 1.0, 1.0]);
        assert_eq!(fp.gains().to_array(), fp.params.gain_limits);
        // The posture and rate gains never turn against the lean; the offset may go either way.
        fp.learn(1e6, &[-1.0, -1.0, -1.0]);
        let lim = fp.params.gain_limits;
        assert_eq!(fp.gains().to_array(), [-lim[0], 0.0, 0.0]);
    }

    #[test]
    fn the_posture_reference_is_learned_as_the_mean_lean_and_frozen_otherwise() {
        let p = FootPlacementParams {
            reference_rate: 0.1,
            ..params()
        };
        let mut fp = FootPlacement::new(&p, 1);
        fp.begin_episode();
        for _ in 0..200 {
            fp.step_length_change_m(-0.08, 0.01, true);
        }
        let p0 = fp.gains().posture_reference_rad;
        assert!((p0 + 0.08).abs() < 1e-6, "{p0}");
        // At the learned lean the step is the commanded one; frozen, the reference stays.
        assert!(fp.step_length_change_m(-0.08, 0.01, false).abs() < 1e-6);
        fp.step_length_change_m(0.0, 0.01, false);
        assert_eq!(fp.gains().posture_reference_rad, p0);
    }
}
