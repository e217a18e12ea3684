//! The central pattern generator (section 3.1, Figure 4): a CMAC of time t (periodic in the
//! walking period T), step length S and T, giving the six joint positions; 4 layers and a
//! resolution of 10 per input by default. The CMAC reads the phase (t mod T)/T on [0, 1),
//! since t is periodic with a period that is itself an input.
//!
//! The phase input's layer shifts (`cpg.phase_shifts`): 10 cells cannot be tiled by boxes of
//! 4 cells, so each layer has one short box at the seam. With the paper's rule of shifting
//! layer i by i cells, all four short boxes fall in the second half of the period, the left
//! leg's stance, so the two legs are not represented alike (with 12 cells, a multiple of the
//! 4 layers, a half-period shift maps the layers onto one another). Measured with
//! examples/cpg_probe.rs, the pre-trained 10-cell CPG's gait, driven open loop (no guardians,
//! a constant ankle offset), walks 120 s at one of the offsets 0, 0.02, 0.03, 0.04 and
//! 0.05 rad (0.03), the 12-cell one at four (all but 0). `balanced` spreads the short boxes
//! evenly round the period, the paper's "irregular shifting distances", and the two legs
//! are represented alike.
//!
//! Pre-training visits the (S, T, phase) grid in order, phases last. That order itself
//! favours the phases seen last in each sweep, the left leg's stance: measured with
//! examples/cpg_probe.rs, the stance knee ends 0.065 rad off the ideal on the right and
//! 0.021 rad on the left (0.062 and 0.002 with 12 phase cells). Visiting the grid in a
//! fresh random order each epoch fits both legs better (0.026 and 0.010 rad), but the gaits
//! then learned from it were worse in our trials (steps of 1.4 cm and 7 cm instead of 6 and
//! 11 cm, obstacles hit more often than stepped over), so the order is kept.
//!
//! It is pre-trained by LMS on the ideal gaits of section 4.1 over a grid of S and T (unless
//! `pretrain.scope = none`), then learns by reinforcement as the learning strategy says
//! (`crate::controller`): by eq. (1) towards the actions taken every period (`actor.search =
//! step`), or by the episode search's perturbations of its weights (`episode`,
//! `crate::search`); and, with `learn_from_guardians = supervised`, under both, also by LMS
//! towards the guardians' corrected action while they intervene.

use crate::error::ControlError;
use crate::gait::ideal_joints;
use crate::scenario::{CmacSize, PhaseShifts, PretrainParams};
use biped_learn::{balanced_periodic_shifts, Activation, Cmac, CmacConfig, InputSpec, Memory};
use biped_robot::{RobotParams, LEG_JOINTS};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Ranges of the CPG's inputs (section 4.1): phase, walking period, step length.
pub const PERIOD_RANGE_S: [f64; 2] = [0.0, 2.0];
/// Range of the CPG's step-length input (section 4.1), m; the period range is above.
pub const STEP_LENGTH_RANGE_M: [f64; 2] = [-0.1, 0.3];

/// The CPG: its CMAC and learning rates.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cpg {
    /// The CMAC of (phase, walking period, step length), six joint positions out, rad.
    pub cmac: Cmac,
    /// Learning rate alpha of eq. (1).
    pub alpha: f64,
    #[serde(skip)]
    pending: Option<Activation>,
    /// Supervised steps waiting for the teacher to prove reliable (see `supervise`).
    #[serde(skip)]
    untrusted: std::collections::VecDeque<(f64, Activation, [f64; LEG_JOINTS], f64)>,
    /// A perturbation of every weight (the episode search, `crate::search`), added to the
    /// output while set; empty when none.
    #[serde(skip)]
    perturbation: Vec<f64>,
    /// What the perturbation added to the last output, per joint.
    #[serde(skip)]
    perturbed_by: [f64; LEG_JOINTS],
}

/// What CPG pre-training measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CpgPretrainReport {
    /// LMS steps taken, all epochs.
    pub samples: u64,
    /// RMS joint error on the training grid after the last epoch.
    pub train_rms_error_rad: f64,
    /// RMS joint error against the ideal gait at random (S, T) points off the grid.
    pub held_out_rms_error_rad: f64,
    /// Number of off-grid points the held-out error is measured at.
    pub held_out_points: usize,
}

impl Cpg {
    /// An untrained CPG (all weights zero) of this size, with the phase input's layers shifted
    /// as `phase_shifts` says.
    pub fn new(
        size: &CmacSize,
        phase_shifts: PhaseShifts,
        alpha: f64,
    ) -> Result<Self, ControlError> {
        let inputs = vec![
            InputSpec::periodic("phase", 0.0, 1.0, size.resolutions[0]),
            InputSpec::clipped(
                "period_s",
                PERIOD_RANGE_S[0],
                PERIOD_RANGE_S[1],
                size.resolutions[1],
            ),
            InputSpec::clipped(
                "step_length_m",
                STEP_LENGTH_RANGE_M[0],
                STEP_LENGTH_RANGE_M[1],
                size.resolutions[2],
            ),
        ];
        let mut config = CmacConfig::new(inputs, LEG_JOINTS, size.layers).with_memory(Memory::Auto);
        if phase_shifts == PhaseShifts::Balanced {
            let phase = balanced_periodic_shifts(size.resolutions[0], size.layers);
            config = config.with_shifts((0..size.layers).map(|i| vec![phase[i], i, i]).collect());
        }
        let cmac = Cmac::new(config)?;
        Ok(Cpg {
            cmac,
            alpha,
            pending: None,
            untrusted: std::collections::VecDeque::new(),
            perturbation: Vec::new(),
            perturbed_by: [0.0; LEG_JOINTS],
        })
    }

    /// Joint positions at a gait state, remembered for the update that follows.
    pub fn output(
        &mut self,
        phase: f64,
        period_s: f64,
        step_length_m: f64,
    ) -> Result<[f64; LEG_JOINTS], ControlError> {
        let act = self.cmac.activate(&[phase, period_s, step_length_m])?;
        let mut out = [0.0; LEG_JOINTS];
        self.cmac.output_at(&act, &mut out)?;
        self.perturbed_by = [0.0; LEG_JOINTS];
        if !self.perturbation.is_empty() {
            // The CMAC's output is the mean of its active weights; so is the perturbation's.
            let layers = act.layers() as f64;
            for &cell in act.cells() {
                for (j, by) in self.perturbed_by.iter_mut().enumerate() {
                    *by += self.perturbation[cell as usize * LEG_JOINTS + j] / layers;
                }
            }
            for (o, by) in out.iter_mut().zip(&self.perturbed_by) {
                *o += by;
            }
        }
        self.pending = Some(act);
        Ok(out)
    }

    /// Joint positions at a gait state, without remembering it.
    pub fn peek(
        &self,
        phase: f64,
        period_s: f64,
        step_length_m: f64,
    ) -> Result<[f64; LEG_JOINTS], ControlError> {
        let mut out = [0.0; LEG_JOINTS];
        self.cmac
            .output(&[phase, period_s, step_length_m], &mut out)?;
        Ok(out)
    }

    /// Eq. (1) at the last output: w += alpha r_hat (y - a). With `mean_rad` given (the
    /// actor's mean, when the guardians' corrections are learned separately by supervision),
    /// only the exploration part of the action is reinforced: w += alpha r_hat (y - mu).
    /// A safeguard keeps the outputs within `limits_rad`: a joint whose update would carry
    /// its output further outside is not updated (with a negative r_hat, eq. (1) pushes a
    /// away from y, and nothing in the rule itself stops it).
    pub fn learn(
        &mut self,
        applied_rad: &[f64; LEG_JOINTS],
        mean_rad: Option<&[f64; LEG_JOINTS]>,
        r_hat: f64,
        limits_rad: &[[f64; 2]; LEG_JOINTS],
    ) -> Result<(), ControlError> {
        if let Some(act) = &self.pending {
            let mut a = [0.0; LEG_JOINTS];
            self.cmac.output_at(act, &mut a)?;
            let mut target: [f64; LEG_JOINTS] = match mean_rad {
                Some(mu) => std::array::from_fn(|j| a[j] + applied_rad[j] - mu[j]),
                None => *applied_rad,
            };
            let wanted = target;
            for j in 0..LEG_JOINTS {
                let next = a[j] + self.alpha * r_hat * (wanted[j] - a[j]);
                let [lo, hi] = limits_rad[j];
                if (next > hi && next > a[j]) || (next < lo && next < a[j]) {
                    target[j] = a[j];
                }
            }
            self.cmac.reinforce(act, &target, r_hat, self.alpha)?;
        }
        Ok(())
    }

    /// LMS towards `target_rad` at the last output (learning from a teaching guardian), the
    /// targets clamped to `limits_rad`. A guardian's proposal is relative to the CPG, so each
    /// step moves the CPG by a share of the correction again: while the guardian keeps
    /// intervening the CPG integrates its correction, and the clamp bounds the integral.
    ///
    /// The step is held back until time `now_s + trust_delay_s` of the episode and taken by
    /// [`Cpg::trust_until`] if the episode is still going then; [`Cpg::distrust`] drops the
    /// held steps (a failure). With `trust_delay_s = 0` it is taken at once.
    pub fn supervise(
        &mut self,
        target_rad: &[f64; LEG_JOINTS],
        alpha: f64,
        limits_rad: &[[f64; 2]; LEG_JOINTS],
        now_s: f64,
        trust_delay_s: f64,
    ) -> Result<(), ControlError> {
        if let Some(act) = self.pending {
            // The target was built on the perturbed output; the weights learn it without the
            // perturbation, which belongs to the search, not to the teacher.
            let target: [f64; LEG_JOINTS] = std::array::from_fn(|j| {
                (target_rad[j] - self.perturbed_by[j]).clamp(limits_rad[j][0], limits_rad[j][1])
            });
            if trust_delay_s > 0.0 {
                self.untrusted
                    .push_back((now_s + trust_delay_s, act, target, alpha));
            } else {
                self.cmac.reinforce(&act, &target, 1.0, alpha)?;
            }
        }
        Ok(())
    }

    /// Take the held supervised steps due by `now_s` (the episode went on without failing).
    pub fn trust_until(&mut self, now_s: f64) -> Result<(), ControlError> {
        while let Some(&(due, act, target, alpha)) = self.untrusted.front() {
            if due > now_s {
                break;
            }
            self.cmac.reinforce(&act, &target, 1.0, alpha)?;
            self.untrusted.pop_front();
        }
        Ok(())
    }

    /// Drop the held supervised steps: the episode failed before they proved reliable.
    pub fn distrust(&mut self) {
        self.untrusted.clear();
    }

    /// Add `eps` (one value per weight, the layout of `Cmac::weights`) to every output until
    /// `clear_perturbation`.
    pub fn set_perturbation(&mut self, eps: Vec<f64>) {
        debug_assert_eq!(eps.len(), self.cmac.weights().len());
        self.perturbation = eps;
    }

    /// Remove the episode search's perturbation: the output is the weights' own again.
    pub fn clear_perturbation(&mut self) {
        self.perturbation.clear();
        self.perturbed_by = [0.0; LEG_JOINTS];
    }

    /// Forget the last output, so that no update follows it (a new episode).
    pub fn clear(&mut self) {
        self.pending = None;
    }

    /// Section 4.1: LMS on the ideal gaits over a grid of S and T, then the RMS error on
    /// held-out points. `progress` is told the fraction done.
    pub fn pretrain(
        &mut self,
        robot: &RobotParams,
        step_height_m: f64,
        p: &PretrainParams,
        seed: u64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<CpgPretrainReport, ControlError> {
        let n = p.cpg_grid_points;
        let lerp = |[a, b]: [f64; 2], i: usize| a + (b - a) * i as f64 / (n - 1) as f64;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut samples = 0u64;
        let mut last_sq = 0.0;
        let mut last_count = 0usize;
        for epoch in 0..p.cpg_epochs {
            let final_epoch = epoch + 1 == p.cpg_epochs;
            for i in 0..n {
                for j in 0..n {
                    let s = lerp(p.cpg_step_lengths_m, i);
                    let t = lerp(p.cpg_periods_s, j);
                    for k in 0..p.cpg_phase_samples {
                        // Jitter within each phase sample so the whole period is covered.
                        let phase =
                            (k as f64 + rng.random_range(0.0..1.0)) / p.cpg_phase_samples as f64;
                        let target = ideal_joints(robot, phase, s, step_height_m)
                            .map_err(|e| ControlError::Gait(e.to_string()))?;
                        if final_epoch {
                            let out = self.peek(phase, t, s)?;
                            last_sq += out
                                .iter()
                                .zip(&target)
                                .map(|(a, b)| (a - b).powi(2))
                                .sum::<f64>();
                            last_count += LEG_JOINTS;
                        }
                        self.cmac.lms(&[phase, t, s], &target, p.cpg_alpha)?;
                        samples += 1;
                    }
                }
            }
            progress((epoch + 1) as f64 / p.cpg_epochs as f64);
        }
        let held_out_points = 2000;
        let held_out = self.rms_error(robot, step_height_m, p, held_out_points, seed ^ 0x5eed)?;
        Ok(CpgPretrainReport {
            samples,
            train_rms_error_rad: (last_sq / last_count.max(1) as f64).sqrt(),
            held_out_rms_error_rad: held_out,
            held_out_points,
        })
    }

    /// RMS joint error against the ideal gait at random (phase, S, T) inside the training
    /// ranges, drawn off the grid.
    pub fn rms_error(
        &self,
        robot: &RobotParams,
        step_height_m: f64,
        p: &PretrainParams,
        points: usize,
        seed: u64,
    ) -> Result<f64, ControlError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [s0, s1] = p.cpg_step_lengths_m;
        let [t0, t1] = p.cpg_periods_s;
        let mut sq = 0.0;
        for _ in 0..points {
            let s = rng.random_range(s0..s1);
            let t = rng.random_range(t0..t1);
            let phase = rng.random_range(0.0..1.0);
            let target = ideal_joints(robot, phase, s, step_height_m)
                .map_err(|e| ControlError::Gait(e.to_string()))?;
            let out = self.peek(phase, t, s)?;
            sq += out
                .iter()
                .zip(&target)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>();
        }
        Ok((sq / (points * LEG_JOINTS) as f64).sqrt())
    }
}
