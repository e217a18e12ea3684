//! The actor (section 3.3, Figure 8) and its output stage (section 4).
//!
//! "The mean of the unit is determined using the average of the outputs from all
//! controllers. Peripheral controller contributions are zero, and are not taken into
//! consideration while computing the average, unless their respective constraints are
//! violated." The mean is taken joint by joint over the controllers that propose that joint
//! (the CPG proposes all six), then the Gaussian unit draws the action y around it with the
//! standard deviation of the exploration rule.
//!
//! Section 4: "A low pass filter is placed at the robot joint level to minimise jerkiness, and
//! only relative actions are generated and accumulated over time instead of absolute
//! actions, assuming that the nominal action is a continuous function." Our reading, in three
//! parts: (1) the guardians' outputs are corrections relative to the CPG (see `correction`);
//! (2) the exploration perturbation y - mu is itself accumulated from relative increments, a
//! leaky sum with time constant `exploration_time_constant_s`, so the search wanders smoothly
//! instead of jumping every 10 ms (its spread is still the rule's sigma); (3) the command
//! sent moves from its last value towards y by at most `max_increment_rad` per period, and
//! then passes through a first-order low-pass filter of cut-off `filter_cutoff_hz`.

use crate::error::ControlError;
use crate::guardian::Proposal;
use crate::scenario::ActorParams;
use biped_learn::GaussianUnit;
use biped_robot::LEG_JOINTS;
use serde::{Deserialize, Serialize};

/// How far beyond a joint's mechanical limits a command may go. Figure 20: the learned knee
/// command "becomes positive during the support phase. Because of the mechanical stop on the
/// knees the real joint position can never be positive. Issuing a positive command ensures
/// that the knee is tightly locked." The hardware link clamps to the limits themselves.
pub const COMMAND_MARGIN_RAD: f64 = 0.15;

/// Per-joint mean of the proposals that name the joint; `cpg` names all.
pub fn mean_action(cpg_rad: &[f64; LEG_JOINTS], proposals: &[Proposal]) -> [f64; LEG_JOINTS] {
    let mut mu = [0.0; LEG_JOINTS];
    for j in 0..LEG_JOINTS {
        let mut sum = cpg_rad[j];
        let mut n = 1.0;
        for p in proposals {
            if let Some(v) = p.joints_rad[j] {
                sum += v;
                n += 1.0;
            }
        }
        mu[j] = sum / n;
    }
    mu
}

/// The Gaussian unit and the joint-level output stage.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Actor {
    params: ActorParams,
    control_period_s: f64,
    /// The Gaussian unit, whose random stream is saved in checkpoints.
    pub gaussian: GaussianUnit,
    perturbation_rad: [f64; LEG_JOINTS],
    command_rad: [f64; LEG_JOINTS],
    filtered_rad: [f64; LEG_JOINTS],
}

impl Actor {
    /// An actor with these settings for this control period, s; `seed` seeds the Gaussian
    /// unit.
    pub fn new(params: &ActorParams, control_period_s: f64, seed: u64) -> Self {
        Actor {
            params: params.clone(),
            control_period_s,
            gaussian: GaussianUnit::new(seed),
            perturbation_rad: [0.0; LEG_JOINTS],
            command_rad: [0.0; LEG_JOINTS],
            filtered_rad: [0.0; LEG_JOINTS],
        }
    }

    /// Start an episode with the robot holding `targets_rad`.
    pub fn begin_episode(&mut self, targets_rad: &[f64; LEG_JOINTS]) {
        self.perturbation_rad = [0.0; LEG_JOINTS];
        self.command_rad = *targets_rad;
        self.filtered_rad = *targets_rad;
    }

    /// Draw y around `mu` with standard deviation `sigma_rad`; returns (y, joint targets).
    /// The targets are kept within `limits_rad`, the joint limits widened by
    /// `COMMAND_MARGIN_RAD`; y itself is not clamped, so that the exploration stays symmetric
    /// around the mean (a one-sided clamp would bias every update that uses y - a).
    pub fn act(
        &mut self,
        mu: &[f64; LEG_JOINTS],
        sigma_rad: f64,
        limits_rad: &[[f64; 2]; LEG_JOINTS],
    ) -> Result<([f64; LEG_JOINTS], [f64; LEG_JOINTS]), ControlError> {
        let tau = self.params.exploration_time_constant_s;
        let mut unit = [0.0; LEG_JOINTS];
        self.gaussian.sample(&[0.0; LEG_JOINTS], 1.0, &mut unit)?;
        let (keep, fresh) = if tau > 0.0 {
            let keep = (-self.control_period_s / tau).exp();
            (keep, (1.0 - keep * keep).sqrt())
        } else {
            (0.0, 1.0)
        };
        let mut y = [0.0; LEG_JOINTS];
        let max_step = self.params.max_increment_rad;
        let blend = 1.0
            - (-std::f64::consts::TAU * self.params.filter_cutoff_hz * self.control_period_s).exp();
        for j in 0..LEG_JOINTS {
            self.perturbation_rad[j] =
                keep * self.perturbation_rad[j] + fresh * sigma_rad * unit[j];
            let [lo, hi] = limits_rad[j];
            y[j] = mu[j] + self.perturbation_rad[j];
            let wanted = y[j].clamp(lo, hi);
            self.command_rad[j] += (wanted - self.command_rad[j]).clamp(-max_step, max_step);
            self.filtered_rad[j] += blend * (self.command_rad[j] - self.filtered_rad[j]);
        }
        Ok((y, self.filtered_rad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_cpg_when_no_constraint_is_violated() {
        let cpg = [0.1, -0.2, 0.3, -0.1, 0.0, 0.05];
        assert_eq!(mean_action(&cpg, &[]), cpg);
    }

    #[test]
    fn the_plain_mean_of_those_that_intervene() {
        let cpg = [0.0; LEG_JOINTS];
        let mut a = Proposal::default();
        a.joints_rad[0] = Some(0.3);
        a.joints_rad[2] = Some(0.6);
        let mut b = Proposal::default();
        b.joints_rad[0] = Some(0.6);
        let mu = mean_action(&cpg, &[a, b]);
        assert!((mu[0] - 0.3).abs() < 1e-12, "(0 + 0.3 + 0.6) / 3");
        assert!((mu[2] - 0.3).abs() < 1e-12, "(0 + 0.6) / 2");
        assert_eq!(
            mu[1], 0.0,
            "a joint nobody else names keeps the CPG's value"
        );
    }
}
