//! Pre-training (section 4.1), in three phases, each reported with its sample count and
//! final error:
//!
//! 1. The CPG CMAC by LMS on the ideal gaits over a grid of step lengths and periods.
//! 2. The posture CMAC in the simulator with two parallel PD teachers (Figure 12): the first
//!    one's action is added to the posture CMAC's ankle output; the second one's is added to
//!    the CPG's step-length command. As the paper explains, the second teacher is really in
//!    parallel: it proposes the CPG's joint positions with the foot placement of the
//!    corrected step length (see `StepLengthTeacher`). The standard deviation is zero, and the posture CMAC
//!    learns by eq. (1) with a reinforcement of 1, the case of eq. (3) where "the other
//!    controller is perfect" and eq. (1) becomes LMS: it converges to the teachers' action.
//!    The critics learn by TD meanwhile. The height guardian acts here too and learns at its
//!    own `height.alpha` (0 in the shipped scenarios: its action CMAC stays at zero).
//! 3. The critics, with a standard deviation that starts at zero and switches on and off at
//!    random (exponentially distributed) times, "to scan as many states as possible" and
//!    find the failure regions. The actors do not learn in this phase.
//!
//! The scenario's `pretrain.scope` (`--pretrain`) says which phases run: `all` the three;
//! `cpg` the first only, the starting point of the paper's Figure 13 (section 4.3: "before
//! this experiment only the CPG is pre-trained with reasonable joint positions"), so the
//! guardians' action CMACs and the critics start at zero and learn online, by the rules
//! `crate::controller` lists (the critics by TD at their `critic.beta`, the guardians' actions
//! by eq. (1) at `posture.alpha` and `height.alpha`, which are 0 in the shipped scenarios:
//! there they stay at zero); `none` none of them, every CMAC at zero.

use crate::context::StepContext;
use crate::controller::{Controller, ControllerState, Mode};
use crate::cpg::CpgPretrainReport;
use crate::episode::{run_episode, Schedule};
use crate::error::ControlError;
use crate::guardian::{Guardian, GuardianRole, Proposal};
use crate::guardians::PostureGuardian;
use crate::learning::{episode_seed, learning_schedule};
use crate::scenario::{PretrainScope, Scenario};
use biped_robot::{Check, Robot, ScenarioError};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What a simulated pre-training phase did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseReport {
    /// Control periods (samples) run.
    pub samples: u64,
    /// Simulated time walked, s.
    pub sim_s: f64,
    /// Episodes run.
    pub episodes: u64,
    /// Phase-specific final error (see `error_name`), over the last fifth of the samples.
    pub final_error: f64,
    /// What `final_error` measures: `mean_abs_posture_rad` for the posture phase,
    /// `mean_abs_td_error` (the mean |total critic|) for the critics.
    pub error_name: String,
}

/// What the three phases of pre-training measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PretrainReport {
    /// Which phases ran (`pretrain.scope`); absent, and left out when written, for `all`.
    #[serde(default, skip_serializing_if = "PretrainScope::is_all")]
    pub scope: PretrainScope,
    /// The CPG's LMS phase; `None` when it did not run (scope `none`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpg: Option<CpgPretrainReport>,
    /// The posture CMAC with its two teachers (zero counts if the phase was skipped).
    pub posture: PhaseReport,
    /// The critics (zero counts if the phase was skipped).
    pub critics: PhaseReport,
}

impl PretrainReport {
    /// Check a loaded report (`c` names the file and the section): every figure finite, not
    /// negative and at most 1e9 (errors of rad, or of critics within [-1, 0], that large are no
    /// measurement).
    pub fn validate(&self, c: &Check) -> Result<(), ScenarioError> {
        let big = 1e9;
        if self.cpg.is_some() != self.scope.trains_cpg() {
            return Err(c.error(
                "cpg",
                format!(
                    "is {} but `scope` = {}: the CPG's phase runs unless the scope is `none`",
                    if self.cpg.is_some() {
                        "given"
                    } else {
                        "missing"
                    },
                    self.scope
                ),
            ));
        }
        if let Some(report) = &self.cpg {
            let cpg = c.at("cpg");
            cpg.within(
                "train_rms_error_rad",
                report.train_rms_error_rad,
                0.0,
                big,
                "rad",
            )?;
            cpg.within(
                "held_out_rms_error_rad",
                report.held_out_rms_error_rad,
                0.0,
                big,
                "rad",
            )?;
        }
        for (name, phase) in [("posture", &self.posture), ("critics", &self.critics)] {
            let p = c.at(name);
            p.within(
                "sim_s",
                phase.sim_s,
                0.0,
                crate::learning::MAX_PROGRESS_S,
                "s",
            )?;
            p.within("final_error", phase.final_error, 0.0, big, "")?;
        }
        Ok(())
    }
}

/// Reports progress of a phase: its name and the fraction done.
pub type ProgressFn<'a> = dyn FnMut(&str, f64) + 'a;

/// The second teacher of Figure 12: while the posture is beyond the threshold, a PD action
/// on the step length, `dS = -(kp p + kd dp/dt)` (a backward lean, positive posture, shortens
/// the step; a forward lean lengthens it, moving the feet under the falling body), "added to
/// the CPG's step-length command thus controlling foot positions".
///
/// Interpretation: the step-length change is applied as the foot placement it stands for,
/// not by feeding S + dS to the CPG's input. A longer step puts the free foot dS/2 further
/// forward and the supporting foot dS/2 further back under the hip, which for a leg of length
/// L is a change of +dS/(2L) at the free hip and -dS/(2L) at the supporting hip; so this
/// teacher proposes the CPG's joints with those two hip changes. Feeding S + dS to the CPG
/// instead changes the hips by amounts whose sign depends on the gait phase (the step-length
/// input scales a triangle wave), which the posture CMAC, reading posture alone, cannot
/// learn: in our trials it learned hip corrections of the wrong sign for half the period,
/// which then drove the CPG's hips to their limits.
struct StepLengthTeacher {
    kp: f64,
    kd: f64,
    leg_length_m: f64,
    control_period_s: f64,
    threshold_rad: f64,
    acting: bool,
}

impl Guardian for StepLengthTeacher {
    fn name(&self) -> &'static str {
        "step_length_teacher"
    }

    fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        self.acting = ctx.sensors.posture_rad.abs() > self.threshold_rad;
        if !self.acting {
            return Ok(None);
        }
        let [p0, p1, _] = ctx.posture_history_rad;
        let step_change_m = -(self.kp * p0 + self.kd * (p0 - p1) / self.control_period_s);
        let hip_change_rad = step_change_m / (2.0 * self.leg_length_m);
        let support = biped_robot::joint_index(ctx.support_leg, biped_robot::JointKind::Hip);
        let free = biped_robot::joint_index(ctx.support_leg.other(), biped_robot::JointKind::Hip);
        let mut p = Proposal::default();
        p.joints_rad[support] = Some(ctx.cpg_rad[support] - hip_change_rad);
        p.joints_rad[free] = Some(ctx.cpg_rad[free] + hip_change_rad);
        Ok(Some(p))
    }

    fn acting(&self) -> bool {
        self.acting
    }
}

/// A disturbance for posture pre-training: every episode adds a constant offset, drawn
/// uniformly in +-`max_rad`, to both ankles, so the robot leans and falls forwards as well as
/// backwards and the teachers teach the posture CMAC both halves of its input space (the
/// ideal gait alone only ever falls backwards).
struct AnkleDisturbance {
    max_rad: f64,
    offset_rad: f64,
    rng: ChaCha8Rng,
}

impl Guardian for AnkleDisturbance {
    fn name(&self) -> &'static str {
        "ankle_disturbance"
    }

    fn act(&mut self, ctx: &StepContext) -> Result<Option<Proposal>, ControlError> {
        let mut p = Proposal::default();
        for leg in biped_robot::Leg::BOTH {
            let j = biped_robot::joint_index(leg, biped_robot::JointKind::Ankle);
            p.joints_rad[j] = Some(ctx.cpg_rad[j] + self.offset_rad);
        }
        Ok(Some(p))
    }

    fn acting(&self) -> bool {
        true
    }

    fn begin_episode(&mut self, _ctx: &StepContext) {
        self.offset_rad = if self.max_rad > 0.0 {
            self.rng.random_range(-self.max_rad..=self.max_rad)
        } else {
            0.0
        };
    }
}

/// Run whole-walk episodes until `sim_s` of simulated time has passed; `each` sees every
/// record. Returns (samples, episodes, simulated seconds).
fn run_for<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    sim_s: f64,
    name: &str,
    progress: &mut ProgressFn,
    each: &mut dyn FnMut(&mut Controller, &crate::controller::StepRecord, f64),
) -> Result<(u64, u64, f64), ControlError> {
    let (mut samples, mut episodes, mut t) = (0u64, 0u64, 0.0f64);
    while t < sim_s {
        let mut records = Vec::new();
        let summary = run_episode(
            robot,
            controller,
            schedule,
            episode_seed(seed, episodes),
            &mut |r, _| records.push(*r),
        )?;
        episodes += 1;
        for r in &records {
            samples += 1;
            each(controller, r, (t + r.ctx.time_s) / sim_s);
        }
        t += summary.walk_s.max(robot.control_period_s());
        progress(name, (t / sim_s).min(1.0));
    }
    Ok((samples, episodes, t))
}

/// The phases `pretrain.scope` asks for on `robot` (a simulator), from an untrained
/// architecture; with scope `none`, the untrained architecture itself (nothing runs on the
/// robot).
pub fn pretrain<R: Robot + ?Sized>(
    scenario: &Scenario,
    robot: &mut R,
    seed: u64,
    progress: &mut ProgressFn,
) -> Result<(ControllerState, PretrainReport), ControlError> {
    let p = &scenario.pretrain;
    let scope = p.scope;

    // 1. The CPG by LMS.
    let mut controller = Controller::new(scenario, seed)?;
    let cpg = if scope.trains_cpg() {
        Some(controller.pretrain_cpg(scenario, seed, &mut |f| progress("cpg", f))?)
    } else {
        None
    };
    let schedule = learning_schedule(scenario);
    let guardians_and_critics = scope.trains_guardians_and_critics();

    // 2. The posture CMAC with its two teachers, sigma 0, the teachers trusted (r_hat = 1).
    let mut posture = PhaseReport {
        samples: 0,
        sim_s: 0.0,
        episodes: 0,
        final_error: 0.0,
        error_name: "mean_abs_posture_rad".into(),
    };
    if guardians_and_critics && scenario.posture.enabled && p.posture_sim_s > 0.0 {
        posture = pretrain_posture(scenario, robot, &mut controller, &schedule, seed, progress)?;
    }

    // 3. The critics, sigma switching on and off at random times.
    let mut critics = PhaseReport {
        samples: 0,
        sim_s: 0.0,
        episodes: 0,
        final_error: 0.0,
        error_name: "mean_abs_td_error".into(),
    };
    if guardians_and_critics && p.critic_sim_s > 0.0 {
        critics = pretrain_critics(scenario, robot, &mut controller, &schedule, seed, progress)?;
    }
    controller.set_mode(Mode::learning());
    Ok((
        controller.save(),
        PretrainReport {
            scope,
            cpg,
            posture,
            critics,
        },
    ))
}

/// A copy of `controller` set up to teach the posture CMAC (phase 2): its posture guardian
/// replaced by one with the ankle teacher and the pre-training rate, the step-length teacher
/// and the optional ankle disturbance registered, sigma 0 and the teachers trusted.
fn posture_teaching_controller(
    scenario: &Scenario,
    controller: &Controller,
    seed: u64,
) -> Result<Controller, ControlError> {
    let p = &scenario.pretrain;
    let dt = scenario.robot.control_period_s;
    let mut teaching = Controller::new(scenario, seed)?;
    teaching.load(&controller.save())?;
    teaching.unregister(GuardianRole::Posture);
    let weight = scenario.critic.posture;
    let mut posture_params = scenario.posture.clone();
    posture_params.alpha = p.posture_alpha;
    teaching.register(
        Box::new(PostureGuardian::new(&posture_params)?.with_ankle_teacher(
            p.ankle_teacher_kp,
            p.ankle_teacher_kd,
            dt,
        )),
        weight,
    );
    teaching.register(
        Box::new(StepLengthTeacher {
            kp: p.step_teacher_kp,
            kd: p.step_teacher_kd,
            leg_length_m: scenario.robot.leg_length_m(),
            control_period_s: dt,
            threshold_rad: scenario.posture.threshold_rad,
            acting: false,
        }),
        0.0,
    );
    if p.posture_disturbance_rad > 0.0 {
        teaching.register(
            Box::new(AnkleDisturbance {
                max_rad: p.posture_disturbance_rad,
                offset_rad: 0.0,
                rng: ChaCha8Rng::seed_from_u64(seed ^ 0xd157),
            }),
            0.0,
        );
    }
    teaching.set_mode(Mode {
        cpg_learns: false,
        guardians_learn: true,
        critics_learn: true,
        exploration_learns: false,
        sigma_override_rad: Some(0.0),
        guardian_r_hat_override: Some(1.0),
    });
    Ok(teaching)
}

/// Phase 2: teach the posture CMAC with its two teachers for `posture_sim_s`, then load what
/// was learned back into `controller`.
fn pretrain_posture<R: Robot + ?Sized>(
    scenario: &Scenario,
    robot: &mut R,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    progress: &mut ProgressFn,
) -> Result<PhaseReport, ControlError> {
    let p = &scenario.pretrain;
    let mut teaching = posture_teaching_controller(scenario, controller, seed)?;
    // Final error: the mean |posture| the teachers and the CMAC together held, over the
    // last fifth of the samples.
    let (mut abs_sum, mut n) = (0.0, 0u64);
    let (samples, episodes, sim_s) = run_for(
        robot,
        &mut teaching,
        schedule,
        seed ^ 0x1,
        p.posture_sim_s,
        "posture",
        progress,
        &mut |_, r, done| {
            if done > 0.8 {
                abs_sum += r.ctx.sensors.posture_rad.abs();
                n += 1;
            }
        },
    )?;
    controller.load(&teaching.save())?;
    Ok(PhaseReport {
        samples,
        sim_s,
        episodes,
        final_error: abs_sum / n.max(1) as f64,
        error_name: "mean_abs_posture_rad".into(),
    })
}

/// Phase 3: train the critics for `critic_sim_s`, the actors fixed, with sigma switching
/// between zero and `critic_sigma_rad` at exponentially distributed times.
fn pretrain_critics<R: Robot + ?Sized>(
    scenario: &Scenario,
    robot: &mut R,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    progress: &mut ProgressFn,
) -> Result<PhaseReport, ControlError> {
    let p = &scenario.pretrain;
    let dt = scenario.robot.control_period_s;
    controller.set_mode(Mode {
        cpg_learns: false,
        guardians_learn: false,
        critics_learn: true,
        exploration_learns: false,
        sigma_override_rad: Some(0.0),
        guardian_r_hat_override: None,
    });
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc0ffee);
    let mut next_switch = exp_sample(&mut rng, p.critic_switch_mean_s);
    let mut on = false;
    let (mut abs_sum, mut count) = (0.0, 0u64);
    let mut elapsed = 0.0;
    let (samples, episodes, sim_s) = run_for(
        robot,
        controller,
        schedule,
        seed ^ 0x2,
        p.critic_sim_s,
        "critics",
        progress,
        &mut |ctl, r, done| {
            elapsed += dt;
            if elapsed >= next_switch {
                on = !on;
                next_switch = elapsed + exp_sample(&mut rng, p.critic_switch_mean_s);
                let mut mode = ctl.mode();
                mode.sigma_override_rad = Some(if on { p.critic_sigma_rad } else { 0.0 });
                ctl.set_mode(mode);
            }
            if done > 0.8 {
                abs_sum += r.judgement.total_critic.abs();
                count += 1;
            }
        },
    )?;
    Ok(PhaseReport {
        samples,
        sim_s,
        episodes,
        final_error: abs_sum / count.max(1) as f64,
        error_name: "mean_abs_td_error".into(),
    })
}

fn exp_sample(rng: &mut ChaCha8Rng, mean_s: f64) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    -mean_s * u.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_learn::{Cmac, TdCritic};
    use biped_sim::Simulator;

    /// The paper scenario pre-trained as `scope` says, each phase short.
    fn pretrained(scope: PretrainScope) -> (Scenario, ControllerState, PretrainReport) {
        let mut s = Scenario::paper();
        s.pretrain.scope = scope;
        s.pretrain.cpg_epochs = 2;
        s.pretrain.posture_sim_s = 10.0;
        s.pretrain.critic_sim_s = 10.0;
        let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), 1).unwrap();
        let (state, report) = pretrain(&s, &mut sim, 1, &mut |_, _| {}).unwrap();
        (s, state, report)
    }

    /// Whether each CMAC of a state holds a non-zero weight: the CPG, then the posture and
    /// height guardians' action CMACs and TD critics.
    fn trained(state: &ControllerState) -> [bool; 5] {
        let any = |w: &[f64]| w.iter().any(|&x| x != 0.0);
        let actor = |g: &str| -> Cmac {
            serde_json::from_value(state.guardians[g]["actor"].clone()).unwrap()
        };
        let critic = |g: &str| -> TdCritic {
            serde_json::from_value(state.guardians[g]["critic"].clone()).unwrap()
        };
        [
            any(state.cpg.weights()),
            any(actor("posture").weights()),
            any(critic("posture").cmac().weights()),
            any(actor("height").weights()),
            any(critic("height").cmac().weights()),
        ]
    }

    #[test]
    fn all_pretrains_the_cpg_the_posture_cmac_and_the_critics() {
        let (_, state, report) = pretrained(PretrainScope::All);
        // The height guardian's action CMAC has no phase of its own, and learns at
        // `height.alpha` (0 in the paper scenario) when it acts in the posture phase.
        assert_eq!(trained(&state), [true, true, true, false, true]);
        assert_eq!(report.scope, PretrainScope::All);
        assert!(report.cpg.is_some_and(|c| c.samples > 0));
        assert!(report.posture.samples > 0 && report.critics.samples > 0);
    }

    #[test]
    fn cpg_pretrains_the_cpg_alone() {
        let (s, state, report) = pretrained(PretrainScope::Cpg);
        assert_eq!(trained(&state), [true, false, false, false, false]);
        let fresh = Controller::new(&s, 1).unwrap().save();
        assert_eq!(
            state.guardians, fresh.guardians,
            "guardians and critics untouched"
        );
        assert_eq!(state.exploration, fresh.exploration);
        assert!(report.cpg.is_some_and(|c| c.samples > 0));
        assert_eq!((report.posture.samples, report.critics.samples), (0, 0));
    }

    #[test]
    fn none_pretrains_nothing() {
        let (s, state, report) = pretrained(PretrainScope::Nothing);
        assert_eq!(trained(&state), [false; 5]);
        assert_eq!(
            state,
            Controller::new(&s, 1).unwrap().save(),
            "the fresh architecture"
        );
        assert!(report.cpg.is_none());
        assert_eq!((report.posture.samples, report.critics.samples), (0, 0));
    }

    #[test]
    fn a_report_must_say_whether_the_cpg_was_pretrained_as_its_scope_does() {
        let (_, _, report) = pretrained(PretrainScope::Cpg);
        let check = Check::new("checkpoint.json").at("pretrain");
        assert!(report.validate(&check).is_ok());
        let mut wrong = report.clone();
        wrong.scope = PretrainScope::Nothing;
        let e = wrong.validate(&check).unwrap_err();
        assert_eq!(e.field, "pretrain.cpg", "{e}");
    }
}
