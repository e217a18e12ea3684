//! The biped as a reinforcement-learning environment, one control period per step, in the
//! shape of Gymnasium's `reset`/`step`. Everything here is pure Rust; the Python
//! module (`crate::python`, feature `python`) only converts values.
//!
//! What it shares with `biped learn --sim`, by calling the same code:
//! - the physics: `biped_sim::Simulator` built from the scenario's `robot` and `sim`;
//! - the sensors: `biped_robot::Sensors::from_counts` on the encoder counts, nothing else
//!   (no ground truth reaches the observation or the reward);
//! - the host's target filter: `biped_hw::TargetFilter` with `SerialOptions::default()`'s
//!   `max_target_change_rad`, which clamps to the joint limits and rate-limits in whole counts;
//! - the failure rule: `Sensors::failure` (and a diverged simulation, `nan`);
//! - the episode: `learning_schedule` (the 80 s target, the step-length ramps, the gait
//!   clock), `episode_seed` for the starts, and `EpisodeSummary::walked` (half the commanded
//!   distance by encoder odometry) for a walk;
//! - the critics' raw reinforcements: `violation_reinforcement` for posture and height (with
//!   the scenario's thresholds and the critics' gammas), `StepGuardian` for the obstacles, the
//!   energy guardian's `-E / energy_scale_j`, and the total critic's weighted average with the
//!   scenario's `critic` weights (Figure 10).

use biped_control::context::PostureHistory;
use biped_control::episode::{EpisodeSummary, Schedule};
use biped_control::gait::ideal_support;
use biped_control::guardians::height::HEIGHT_SPAN_M;
use biped_control::guardians::{violation_reinforcement, EnergyGuardian, StepGuardian};
use biped_control::learning::{episode_seed, learning_schedule};
use biped_control::{Guardian, Scenario, StepContext};
use biped_hw::{FilterReport, SerialOptions, TargetFilter};
use biped_robot::kinematics::angle_from_count;
use biped_robot::{
    joint_at, FailureReason, Leg, Readings, Robot, RobotError, RobotParams, Sensors, LEG_JOINTS,
};
use biped_sim::model::{standing_targets, StandingPose};
use biped_sim::Simulator;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// What went wrong, named for the Python exception it becomes.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// A bad argument (a NaN action, a wrong length, a bad weight): Python `ValueError`.
    #[error("{0}")]
    Value(String),
    /// Called out of order (step before reset, after the end): Python `RuntimeError`.
    #[error("{0}")]
    State(String),
    /// The scenario could not be read or is invalid: Python `ValueError`, naming file and field.
    #[error("{0}")]
    Scenario(String),
    /// The simulator or the filter failed: Python `RuntimeError`.
    #[error("{0}")]
    Internal(String),
}

/// One observation element: its name, unit and bounds (the Box space's low and high; values
/// are clipped into them, see `OBSERVATION`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsField {
    /// Identifier of the element, e.g. "right_hip_rad".
    pub name: &'static str,
    /// Its unit, or for a flag what its values mean.
    pub unit: &'static str,
    /// Lower bound, in `unit`.
    pub low: f64,
    /// Upper bound, in `unit`.
    pub high: f64,
}

const fn field(name: &'static str, unit: &'static str, low: f64, high: f64) -> ObsField {
    ObsField {
        name,
        unit,
        low,
        high,
    }
}

/// Joint rate bound: 100 rad/s is far beyond what the motors can do (the hip's no-load speed
/// is about 16 rad/s); one encoder count per control period is 0.31 rad/s.
const RATE: f64 = 100.0;

/// The observation vector, in order. Every value comes from the encoder counts (through
/// `Sensors`), from the commands of the moment, or from what the host last sent.
pub const OBSERVATION: [ObsField; 32] = [
    field("right_hip_rad", "rad", -PI, PI),
    field("right_knee_rad", "rad", -PI, PI),
    field("right_ankle_rad", "rad", -PI, PI),
    field("left_hip_rad", "rad", -PI, PI),
    field("left_knee_rad", "rad", -PI, PI),
    field("left_ankle_rad", "rad", -PI, PI),
    field("right_hip_rate", "rad/s", -RATE, RATE),
    field("right_knee_rate", "rad/s", -RATE, RATE),
    field("right_ankle_rate", "rad/s", -RATE, RATE),
    field("left_hip_rate", "rad/s", -RATE, RATE),
    field("left_knee_rate", "rad/s", -RATE, RATE),
    field("left_ankle_rate", "rad/s", -RATE, RATE),
    field("posture_rad", "rad", -FRAC_PI_2, FRAC_PI_2),
    field("posture_rate", "rad/s", -RATE, RATE),
    field("body_height_m", "m", 0.0, 2.0),
    field("body_height_rate", "m/s", -10.0, 10.0),
    field("support_leg", "+1 right, -1 left", -1.0, 1.0),
    field("double_support", "1 or 0", 0.0, 1.0),
    field("right_foot_x_m", "m", -2.0, 2.0),
    field("right_foot_y_m", "m", -1.0, 2.0),
    field("left_foot_x_m", "m", -2.0, 2.0),
    field("left_foot_y_m", "m", -1.0, 2.0),
    field("step_length_cmd_m", "m", -1.0, 1.0),
    field("period_cmd_s", "s", 0.0, 10.0),
    field("phase_sin", "1", -1.0, 1.0),
    field("phase_cos", "1", -1.0, 1.0),
    field("right_hip_target_rad", "rad", -PI, PI),
    field("right_knee_target_rad", "rad", -PI, PI),
    field("right_ankle_target_rad", "rad", -PI, PI),
    field("left_hip_target_rad", "rad", -PI, PI),
    field("left_knee_target_rad", "rad", -PI, PI),
    field("left_ankle_target_rad", "rad", -PI, PI),
];

/// Length of the observation vector.
pub const OBS_LEN: usize = OBSERVATION.len();

/// The reward's named terms, in the order of `Step::terms`.
pub const TERMS: [&str; 7] = [
    "alive", "progress", "posture", "height", "energy", "step", "failure",
];

/// Weights of the reward terms. The reward is
/// `alive w_alive + progress w_progress + paper w_paper`, where `paper` is the total critic of
/// Figure 10 on the raw reinforcements: `sum_i c_i r_i / sum_i c_i` over the enabled critics
/// (posture, height, energy, step) with the scenario's `critic` weights `c_i`, the failure's
/// -1 taken by the posture and height critics as in the paper (section 4.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// +1 per control period survived (our addition, as Gymnasium's Walker2d `healthy_reward`:
    /// without it, every paper critic is <= 0 and falling at once is the best return).
    pub alive: f64,
    /// Per unit of `progress`: encoder odometry over the period divided by what the full
    /// commanded speed 2 S / T would cover in it, clipped to [-1, 1] (1 when walking at the
    /// commanded speed or faster).
    pub progress: f64,
    /// The paper's total critic.
    pub paper: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            alive: 1.0,
            progress: 1.0,
            paper: 1.0,
        }
    }
}

/// What one step returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The observation at the end of the period, laid out as `OBSERVATION`, clipped to its
    /// bounds.
    pub observation: [f64; OBS_LEN],
    /// The weighted reward of the period (see `RewardWeights`).
    pub reward: f64,
    /// The raw value of each term of `TERMS` (before its weight).
    pub terms: [f64; TERMS.len()],
    /// The robot failed (fell, or the simulation diverged): the episode is over.
    pub terminated: bool,
    /// The episode reached its planned length without failing.
    pub truncated: bool,
    /// Why the robot failed, if it did.
    pub failure: Option<FailureReason>,
    /// What the host's filter changed in this step's targets.
    pub filter: FilterReport,
    /// The free foot entered one of the step critic's imaginary obstacles this period (its -1).
    pub obstacle_hit: bool,
}

/// The environment's configuration.
#[derive(Debug, Clone)]
pub struct EnvConfig {
    /// The scenario: robot, simulation, schedule and critics.
    pub scenario: Scenario,
    /// Weights of the reward terms.
    pub weights: RewardWeights,
}

/// The biped and its episode state.
pub struct BipedEnv {
    scenario: Scenario,
    params: RobotParams,
    weights: RewardWeights,
    /// The total critic's weights (0 for a disabled critic), normalised to sum 1.
    critic_share: [f64; 4],
    sim: Simulator,
    filter: TargetFilter,
    schedule: Schedule,
    dt: f64,
    /// The action's centre (the standing pose) and reach (to the farther limit), per joint.
    centre_rad: [f64; LEG_JOINTS],
    reach_rad: [f64; LEG_JOINTS],
    step_guardian: StepGuardian,
    energy_guardian: EnergyGuardian,
    // The episode.
    seed_base: u64,
    episode: u64,
    started: bool,
    done: bool,
    k: u64,
    sensors: Sensors,
    last_angles: [f64; LEG_JOINTS],
    history: PostureHistory,
    height_average_m: f64,
    last_targets_rad: [f64; LEG_JOINTS],
    summary: EpisodeSummary,
    episode_seed: u64,
}

fn blank_summary() -> EpisodeSummary {
    EpisodeSummary {
        walk_s: 0.0,
        failure: None,
        control_periods: 0,
        posture_periods: 0,
        foot_placement_periods: 0,
        foot_placement_abs_sum_m: 0.0,
        obstacle_hits: 0,
        energy_j: 0.0,
        dead_time_s: 0.0,
        odometry_m: 0.0,
        desired_distance_m: 0.0,
    }
}

/// `x` rounded to the nearest f32 inside `[lo, hi]` (the bounds are f32 in Python).
fn as_f32_bound(x: f64) -> f64 {
    x as f32 as f64
}

impl BipedEnv {
    /// The scenario from a file, or the embedded paper scenario for `None`.
    pub fn load_scenario(path: Option<&std::path::Path>) -> Result<Scenario, EnvError> {
        Scenario::load(path).map_err(|e| EnvError::Scenario(e.to_string()))
    }

    /// Build the environment: the simulator, the host's target filter and the critics of the
    /// scenario. Fails on a reward weight that is not finite. Call `reset` before `step`.
    pub fn new(config: EnvConfig) -> Result<BipedEnv, EnvError> {
        let EnvConfig { scenario, weights } = config;
        for (name, w) in [
            ("alive", weights.alive),
            ("progress", weights.progress),
            ("paper", weights.paper),
        ] {
            if !w.is_finite() {
                return Err(EnvError::Value(format!(
                    "reward weight {name} = {w} is not finite"
                )));
            }
        }
        let params = scenario.robot.clone();
        let sim = Simulator::new(params.clone(), scenario.sim.clone(), scenario.seed)
            .map_err(|e| EnvError::Internal(format!("simulator: {e}")))?;
        let filter = TargetFilter::new(&params, SerialOptions::default().max_target_change_rad)
            .map_err(|e| EnvError::Internal(format!("target filter: {e}")))?;
        let centre_rad = standing_targets(StandingPose { torso_rad: 0.0 });
        let reach_rad = std::array::from_fn(|i| {
            let j = params.joint(joint_at(i).1);
            (centre_rad[i] - j.lower_limit_rad).max(j.upper_limit_rad - centre_rad[i])
        });
        let c = &scenario.critic;
        let raw = [
            if scenario.posture.enabled {
                c.posture
            } else {
                0.0
            },
            if scenario.height.enabled {
                c.height
            } else {
                0.0
            },
            if scenario.energy.enabled {
                c.energy
            } else {
                0.0
            },
            if scenario.step.enabled { c.step } else { 0.0 },
        ]
        .map(|w| w.max(0.0));
        let sum: f64 = raw.iter().sum();
        let critic_share = raw.map(|w| if sum > 0.0 { w / sum } else { 0.0 });
        let schedule = learning_schedule(&scenario);
        let dt = params.control_period_s;
        let step_guardian = StepGuardian::new(&scenario.step);
        let energy_guardian = EnergyGuardian::new(scenario.energy.energy_scale_j);
        let sensors = Sensors::from_angles(&params, &[0.0; biped_robot::ENCODERS]);
        Ok(BipedEnv {
            seed_base: scenario.seed,
            scenario,
            params,
            weights,
            critic_share,
            sim,
            filter,
            schedule,
            dt,
            centre_rad,
            reach_rad,
            step_guardian,
            energy_guardian,
            episode: 0,
            started: false,
            done: false,
            k: 0,
            sensors,
            last_angles: [0.0; LEG_JOINTS],
            history: PostureHistory::new(0.0),
            height_average_m: 0.0,
            last_targets_rad: [0.0; LEG_JOINTS],
            summary: blank_summary(),
            episode_seed: 0,
        })
    }

    /// The scenario the environment was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The reward weights.
    pub fn weights(&self) -> RewardWeights {
        self.weights
    }

    /// The total critic's shares of posture, height, energy and step (sum 1).
    pub fn critic_shares(&self) -> [f64; 4] {
        self.critic_share
    }

    /// Length of one step, s: the robot's control period.
    pub fn control_period_s(&self) -> f64 {
        self.dt
    }

    /// The episode's planned length (the target walk, 80 s in the paper).
    pub fn duration_s(&self) -> f64 {
        self.schedule.duration_s
    }

    /// Each joint's target for action -1, 0 and +1 before the filter: centre -/+ reach.
    pub fn action_centre_and_reach(&self) -> ([f64; LEG_JOINTS], [f64; LEG_JOINTS]) {
        (self.centre_rad, self.reach_rad)
    }

    /// The host filter's largest target change per control period, radians.
    pub fn max_target_change_rad(&self) -> f64 {
        self.filter.max_step_counts() as f64 * self.params.encoder_resolution_rad()
    }

    /// The seed the simulator was reset with for the current episode.
    pub fn episode_seed(&self) -> u64 {
        self.episode_seed
    }

    /// The episode so far, with `EpisodeSummary::walked` as `learn --sim` judges a walk.
    pub fn summary(&self) -> EpisodeSummary {
        self.summary
    }

    /// Whether the episode so far is a target walk as `learn --sim` counts one: the full
    /// planned time without failure, and at least half the commanded distance.
    pub fn target_walk(&self) -> bool {
        let s = &self.summary;
        s.completed() && s.walked() && s.walk_s >= self.schedule.duration_s - 1e-6
    }

    /// Start an episode. `Some(seed)` restarts the episode sequence: episode n after it
    /// starts from `episode_seed(seed, n)`, as episode n of `learn --sim --seed SEED` does.
    /// `None` goes on with the sequence (the scenario's seed before any seed was given).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<[f64; OBS_LEN], EnvError> {
        if let Some(s) = seed {
            self.seed_base = s;
            self.episode = 0;
        }
        self.episode_seed = episode_seed(self.seed_base, self.episode);
        self.episode += 1;
        let reset = self
            .sim
            .reset(Some(self.episode_seed))
            .map_err(|e| EnvError::Internal(format!("reset: {e}")))?;
        let readings = reset.readings;
        self.sensors = Sensors::from_counts(&self.params, &readings.encoder_counts);
        self.last_angles = self.sensors.joints_rad;
        // The host holds the measured positions as the rate limit's reference.
        self.filter.hold(&readings.encoder_counts[..LEG_JOINTS]);
        let cpr = self.params.encoder_counts_per_rev;
        self.last_targets_rad = self.filter.last_counts().map(|c| angle_from_count(c, cpr));
        self.history = PostureHistory::new(self.sensors.posture_rad);
        self.height_average_m = self.sensors.body_height_m;
        self.summary = blank_summary();
        self.summary.dead_time_s = reset.dead_time_s;
        self.k = 0;
        self.started = true;
        self.done = false;
        // As the controller does at t = 0: a new episode, then a first critique (which
        // anchors the obstacles on the foot about to swing); its value belongs to no action.
        let ctx = self.context(0.0, readings.energy_j);
        self.step_guardian.begin_episode(&ctx);
        self.step_guardian
            .critique(&ctx, None)
            .map_err(|e| EnvError::Internal(e.to_string()))?;
        Ok(self.observation(0.0))
    }

    fn context(&self, t_s: f64, energy_j: f64) -> StepContext {
        let phase = self.schedule.phase_at(t_s);
        StepContext {
            sensors: self.sensors,
            posture_history_rad: self.history.values(),
            time_s: t_s,
            phase,
            step_length_m: self.schedule.step_length_at(t_s),
            period_s: self.schedule.period_s,
            support_leg: if ideal_support(phase, Leg::Right) {
                Leg::Right
            } else {
                Leg::Left
            },
            energy_j,
            cpg_rad: [0.0; LEG_JOINTS],
        }
    }

    /// The joint targets (radians, before the host's filter) that an action asks for.
    pub fn targets_for(&self, action: &[f64; LEG_JOINTS]) -> [f64; LEG_JOINTS] {
        std::array::from_fn(|i| self.centre_rad[i] + action[i].clamp(-1.0, 1.0) * self.reach_rad[i])
    }

    /// One control period. `action[i]` in [-1, 1] (values beyond are clipped) asks joint i for
    /// `centre + action reach`; the host's filter then clamps that to the joint limits and to
    /// `max_target_change_rad` from the last target, in whole encoder counts.
    pub fn step(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        let action = self.checked_action(action)?;
        let wanted = self.targets_for(&action);
        let (counts, filter) = self.filter.filter(&wanted);
        let cpr = self.params.encoder_counts_per_rev;
        let targets = counts.map(|c| angle_from_count(c, cpr));
        self.last_targets_rad = targets;

        let t_prev = self.k as f64 * self.dt;
        let s_prev = self.schedule.step_length_at(t_prev);
        self.summary.desired_distance_m += 2.0 * s_prev / self.schedule.period_s * self.dt;
        self.k += 1;
        self.summary.control_periods = self.k;
        let t = self.k as f64 * self.dt;

        let previous = self.sensors;
        let (readings, failure) = self.step_simulator(&targets)?;

        // Odometry, as run_episode counts it.
        let mut progress_m = 0.0;
        if readings.is_some() {
            let leg = self.sensors.support_leg;
            if leg == previous.support_leg {
                progress_m = previous.feet[leg.index()].x_m - self.sensors.feet[leg.index()].x_m;
            }
        }
        self.summary.odometry_m += progress_m;
        let energy_j = readings.map_or(0.0, |r| r.energy_j);
        self.summary.energy_j += energy_j;

        let (terms, obstacle_hit) =
            self.reward_terms(t, energy_j, progress_m, failure, readings.is_some())?;
        if obstacle_hit {
            self.summary.obstacle_hits += 1;
        }
        let reward = self.reward(&terms);

        let terminated = failure.is_some();
        let truncated = !terminated && t >= self.schedule.duration_s - 1e-9;
        self.summary.walk_s = t;
        self.summary.failure = failure;
        self.done = terminated || truncated;
        let observation = self.observation_after(t, &previous, readings.is_some());
        Ok(Step {
            observation,
            reward,
            terms,
            terminated,
            truncated,
            failure,
            filter,
            obstacle_hit,
        })
    }

    /// The action as an array, after checking that an episode is running and that the action
    /// has one finite value per leg joint.
    fn checked_action(&self, action: &[f64]) -> Result<[f64; LEG_JOINTS], EnvError> {
        if !self.started {
            return Err(EnvError::State("step() before reset()".into()));
        }
        if self.done {
            return Err(EnvError::State(
                "step() after the episode ended (terminated or truncated): call reset()".into(),
            ));
        }
        if action.len() != LEG_JOINTS {
            return Err(EnvError::Value(format!(
                "action has {} values, expected {LEG_JOINTS} (right hip, knee, ankle, left hip, knee, ankle)",
                action.len()
            )));
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            let (leg, kind) = joint_at(i);
            return Err(EnvError::Value(format!(
                "action[{i}] ({} {}) is {}: every action must be finite",
                leg.name(),
                kind.name(),
                action[i]
            )));
        }
        Ok(std::array::from_fn(|i| action[i]))
    }

    /// Step the simulator to `targets` (rad) and read the sensors: the readings (none if the
    /// simulation diverged, which is a failure) and the failure, if any.
    fn step_simulator(
        &mut self,
        targets: &[f64; LEG_JOINTS],
    ) -> Result<(Option<Readings>, Option<FailureReason>), EnvError> {
        Ok(match self.sim.step(targets) {
            Ok(r) => {
                self.sensors = Sensors::from_counts(&self.params, &r.encoder_counts);
                (Some(r), self.sensors.failure(&self.params))
            }
            Err(RobotError::Diverged { .. }) => (None, Some(FailureReason::Nan)),
            Err(e) => return Err(EnvError::Internal(format!("simulator: {e}"))),
        })
    }

    /// The reward terms (see [`TERMS`]) of the period ending at `t` (s), in which the robot
    /// made `progress_m` of odometry and used `energy_j`; `fresh` says there are new readings.
    /// Updates the posture history, the height average and the guardians' critics. Also
    /// returns whether the step guardian's critic reported an obstacle hit.
    fn reward_terms(
        &mut self,
        t: f64,
        energy_j: f64,
        progress_m: f64,
        failure: Option<FailureReason>,
        fresh: bool,
    ) -> Result<([f64; TERMS.len()], bool), EnvError> {
        let mut terms = [0.0; TERMS.len()];
        terms[0] = 1.0;
        let full_speed = 2.0 * self.schedule.step_length_m.abs() / self.schedule.period_s;
        // Clipped to the commanded speed either way: as the body falls, the feet swing back
        // under the hip and the odometry counts metres in a few periods (measured: a PPO
        // policy on the unclipped term learned to dive, 0.8 m of "progress" in 0.4 s).
        terms[1] = if full_speed > 0.0 {
            (progress_m / (full_speed * self.dt)).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let mut obstacle_hit = false;
        if fresh {
            self.history.push(self.sensors.posture_rad);
            let ctx = self.context(t, energy_j);
            if failure.is_none() {
                let p = &self.scenario.posture;
                terms[2] = violation_reinforcement(
                    self.sensors.posture_rad.abs() - p.threshold_rad,
                    p.clip_rad - p.threshold_rad,
                    p.critic.gamma,
                );
                let h = &self.scenario.height;
                let excess = (self.sensors.body_height_m - self.height_average_m).abs() - h.band_m;
                terms[3] = violation_reinforcement(excess, HEIGHT_SPAN_M, h.critic.gamma);
            }
            let blend = (self.dt / self.scenario.height.average_time_s).min(1.0);
            self.height_average_m += blend * (self.sensors.body_height_m - self.height_average_m);
            terms[4] = self
                .energy_guardian
                .critique(&ctx, failure)
                .map_err(|e| EnvError::Internal(e.to_string()))?
                .unwrap_or(0.0);
            terms[5] = self
                .step_guardian
                .critique(&ctx, failure)
                .map_err(|e| EnvError::Internal(e.to_string()))?
                .unwrap_or(0.0);
            obstacle_hit = terms[5] < 0.0;
        }
        if failure.is_some() {
            terms[0] = 0.0;
            terms[6] = -1.0;
        }
        Ok((terms, obstacle_hit))
    }

    /// The reward: the weighted alive, progress and paper terms, the paper term being the
    /// critics' reinforcements weighted by their shares.
    fn reward(&self, terms: &[f64; TERMS.len()]) -> f64 {
        let [wp, wh, we, ws] = self.critic_share;
        // The failure's -1 is the posture and height critics' terminal reinforcement.
        let paper =
            wp * (terms[2] + terms[6]) + wh * (terms[3] + terms[6]) + we * terms[4] + ws * terms[5];
        self.weights.alive * terms[0]
            + self.weights.progress * terms[1]
            + self.weights.paper * paper
    }

    fn observation_after(&mut self, t: f64, previous: &Sensors, fresh: bool) -> [f64; OBS_LEN] {
        let mut o = self.observation(t);
        if fresh {
            let s = &self.sensors;
            for i in 0..LEG_JOINTS {
                o[6 + i] = (s.joints_rad[i] - self.last_angles[i]) / self.dt;
            }
            o[13] = (s.posture_rad - previous.posture_rad) / self.dt;
            o[15] = (s.body_height_m - previous.body_height_m) / self.dt;
            self.last_angles = s.joints_rad;
        }
        clip(&mut o);
        o
    }

    /// The observation at time t with zero rates (the rates are filled in by `step`).
    fn observation(&self, t: f64) -> [f64; OBS_LEN] {
        let s = &self.sensors;
        let mut o = [0.0; OBS_LEN];
        o[..LEG_JOINTS].copy_from_slice(&s.joints_rad);
        o[12] = s.posture_rad;
        o[14] = s.body_height_m;
        o[16] = match s.support_leg {
            Leg::Right => 1.0,
            Leg::Left => -1.0,
        };
        o[17] = if s.double_support { 1.0 } else { 0.0 };
        o[18] = s.feet[0].x_m;
        o[19] = s.feet[0].y_m;
        o[20] = s.feet[1].x_m;
        o[21] = s.feet[1].y_m;
        o[22] = self.schedule.step_length_at(t);
        o[23] = self.schedule.period_s;
        let phase = self.schedule.phase_at(t);
        o[24] = (TAU * phase).sin();
        o[25] = (TAU * phase).cos();
        o[26..32].copy_from_slice(&self.last_targets_rad);
        clip(&mut o);
        o
    }
}

/// Clip into the observation bounds (as f32); a NaN (a diverged simulation's last reading)
/// becomes 0, so the space always contains the observation.
fn clip(o: &mut [f64; OBS_LEN]) {
    for (v, f) in o.iter_mut().zip(OBSERVATION.iter()) {
        let (lo, hi) = (as_f32_bound(f.low), as_f32_bound(f.high));
        *v = if v.is_nan() { 0.0 } else { v.clamp(lo, hi) };
    }
}

#[cfg(test)]
mod tests;
