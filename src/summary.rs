//! The `summary.json` of every command, typed: one struct per command (and one per way a
//! command can stop early), each field documented once here with its meaning and unit, and
//! [`write`], which writes any of them with [`SCHEMA_VERSION`] as its first field
//! `schema_version`.
//!
//! Why here, in the binary, and not in `biped_eval`: a summary joins what only the binary has
//! together: the command line (paths, flags), the serial link's counters (`biped_hw`), the
//! simulator's physics (`biped_sim`), the learning progress (`biped_control`) and the frozen
//! walks' figures `biped_eval::summary` computes. `biped_eval` measures; this module says how
//! the measures are written.
//!
//! One name, one meaning, one type, in every summary: `walks_s` is always the list of the
//! walks' seconds (`eval` and `eval --hw` alike; `walk_seconds`, in `eval` only, is the first
//! walk's, the walk its gait and physics figures are of), `fell` always whether some walk (or
//! the robot) fell, `learned` always a yes or no, `interrupted` always whether a signal stopped
//! the run, `seed` always the run's seed, `wall_seconds` always the run's wall time. The fields
//! common to several summaries are shared structs ([`Walks`], [`LinkCounts`],
//! `biped_sim::PhysicsSummary`), flattened in.
//!
//! Units are in the names: `_s` and `_seconds` seconds, `_hours` hours (simulated or walked,
//! as the doc says), `_m` metres, `_m_s` metres per second, `_j` joules, `_w` watts, `_a`
//! amperes, `_rad` radians; `_fraction` a share in [0, 1]; counts have no unit.
//!
//! Bytes: after `schema_version`, the fields come in alphabetical order at every depth (the
//! order every `summary.json` has had since the first: serde_json's map order), so the same
//! binary, scenario and seed write the same bytes, and a summary diffs cleanly against the
//! committed ones. A number that is not finite is written `null`, as serde_json writes it;
//! `Option` fields are `null` when absent.

use crate::output::OutDir;
use anyhow::Result;
use biped_control::episode::EpisodeSummary;
use biped_control::pretrain::PhaseReport;
use biped_eval::summary::{average_walk_s, failure_reasons, falls, walk_times_s};
use biped_hw::LinkStats;
use biped_sim::PhysicsSummary;
use serde::ser::{Error as _, SerializeMap};
use serde::{Serialize, Serializer};

/// The version of the summaries' schema, `schema_version` in every `summary.json`. Raise it
/// when a field changes its name, type or meaning, or goes away (not when one is added).
/// Summaries without the field are from before version 1: there, `eval --hw` wrote the walks'
/// seconds as `walk_seconds` (a list), and `bench` wrote the number of learned runs as
/// `learned`.
pub const SCHEMA_VERSION: u32 = 1;

/// Write `summary` as the output directory's `summary.json`: `schema_version` first, then its
/// fields in alphabetical order.
pub fn write<T: Serialize>(out: &OutDir, summary: &T) -> Result<()> {
    out.json("summary.json", &Versioned(summary))
}

/// A summary as written: `schema_version`, then the summary's fields in serde_json's map
/// (alphabetical) order.
struct Versioned<'a, T>(&'a T);

impl<T: Serialize> Serialize for Versioned<'_, T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let serde_json::Value::Object(fields) =
            serde_json::to_value(self.0).map_err(S::Error::custom)?
        else {
            return Err(S::Error::custom("a summary is a JSON object"));
        };
        let mut map = serializer.serialize_map(Some(fields.len() + 1))?;
        map.serialize_entry("schema_version", &SCHEMA_VERSION)?;
        for (name, value) in &fields {
            if name != "schema_version" {
                map.serialize_entry(name, value)?;
            }
        }
        map.end()
    }
}

/// A set of frozen walks (`eval`, `eval --hw`, and an interrupted `eval`: the walks finished).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Walks {
    /// How many walks (episodes) there were.
    pub episodes: usize,
    /// How long each walk lasted, s, in walk order (the duration when it did not fall).
    pub walks_s: Vec<f64>,
    /// Why each walk fell (`posture`, `height`, ...), `null` for a walk that did not.
    pub failure_reasons: Vec<Option<&'static str>>,
    /// How many of the walks fell.
    pub falls: usize,
    /// The mean of `walks_s`, s (0 with no walks): the figure of the reality gap.
    pub average_walk_s: f64,
    /// Whether any walk fell (`falls > 0`).
    pub fell: bool,
}

impl Walks {
    pub fn of(walks: &[EpisodeSummary]) -> Walks {
        let falls = falls(walks);
        Walks {
            episodes: walks.len(),
            walks_s: walk_times_s(walks),
            failure_reasons: failure_reasons(walks),
            falls,
            average_walk_s: average_walk_s(walks),
            fell: falls > 0,
        }
    }
}

/// The serial link's counters that a summary of a run on the robot lists at its top.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkCounts {
    /// Command packets sent to the robot.
    pub packets_sent: u64,
    /// Packets whose reply never came.
    pub packets_lost: u64,
    /// Replies refused for a bad CRC.
    pub crc_errors: u64,
}

impl From<&LinkStats> for LinkCounts {
    fn from(s: &LinkStats) -> LinkCounts {
        LinkCounts {
            packets_sent: s.packets_sent,
            packets_lost: s.packets_lost,
            crc_errors: s.crc_errors,
        }
    }
}

/// `biped sim`: the simulated robot under a fixed controller.
#[derive(Debug, Clone, Serialize)]
pub struct SimSummary {
    /// `sim`.
    pub command: &'static str,
    /// The fixed controller: `stand` or `sway`.
    pub controller: String,
    /// Whether the motors were off (`--motors-off`).
    pub motors_off: bool,
    /// The run's seed.
    pub seed: u64,
    /// Simulated time, s.
    pub sim_seconds: f64,
    /// Wall time of the simulation, s.
    pub wall_seconds: f64,
    /// `sim_seconds / wall_seconds` (0 when no wall time passed).
    pub real_time_factor: f64,
    /// Whether the robot fell (or the simulation diverged).
    pub fell: bool,
    /// Why it fell (`posture`, `height`, ..., `nan` when the simulation diverged); `null` when
    /// it did not.
    pub failure_reason: Option<&'static str>,
    /// When it fell, s of simulated time; `null` when it did not.
    pub failure_time_s: Option<f64>,
    /// The largest |posture| the sensors read, rad.
    pub max_abs_posture_rad: f64,
    /// The lowest body height the sensors read, m.
    pub min_body_height_m: f64,
    /// Whether a signal stopped the run.
    pub interrupted: bool,
    /// The simulator's energy and force figures (`energy_j`, `distance_m`, currents, ...: see
    /// `biped_sim::PhysicsSummary` for each one's meaning and unit).
    #[serde(flatten)]
    pub physics: PhysicsSummary,
}

/// `biped eval` in simulation: frozen walks of a checkpoint's controller, and the gait of the
/// first.
#[derive(Debug, Clone, Serialize)]
pub struct EvalSummary {
    /// `eval`.
    pub command: &'static str,
    /// Every walk.
    #[serde(flatten)]
    pub walks: Walks,
    /// Whether learning stayed on (`--keep-learning`).
    pub keep_learning: bool,
    /// The checkpoint walked, as given on the command line.
    pub checkpoint: String,
    /// The run's seed (the first walk's; the others' derive from it).
    pub seed: u64,
    /// How long a walk may last, s (`--duration`).
    pub duration_s: f64,
    /// Whether the first walk fell.
    pub first_walk_fell: bool,
    /// Why the first walk fell; `null` when it did not.
    pub failure_reason: Option<&'static str>,
    /// How long the first walk lasted, s (the one walk the figures, the gait and the physics
    /// figures are of; every walk's is in `walks_s`).
    pub walk_seconds: f64,
    /// The first walk's mean forward speed, m/s (ground truth).
    pub mean_speed_m_s: f64,
    /// The first walk's steps.
    pub steps: u64,
    /// The first walk's mean step length, m.
    pub step_length_m: f64,
    /// The first walk's mean gait period, s.
    pub period_s: f64,
    /// The first walk's highest swing-foot lift, m.
    pub max_step_height_m: f64,
    /// Share of the robot's weight the legs carried in the first walk.
    pub leg_support_fraction: f64,
    /// Obstacles the first walk hit.
    pub obstacle_hits: u64,
    /// `obstacle_hits / steps` (0 without a step).
    pub obstacle_hits_per_step: f64,
    /// Share of the first walk's control periods in which the posture controller intervened.
    pub posture_intervention_fraction: f64,
    /// How far the first walk went by the learner's odometry, m.
    pub odometry_m: f64,
    /// How far the first walk should have gone at the gait's desired speed, m.
    pub desired_distance_m: f64,
    /// Whether a signal stopped the run (`false` here: an interrupted `eval` writes
    /// [`InterruptedEvalSummary`]).
    pub interrupted: bool,
    /// The first walk's energy and force figures (`energy_j`, `distance_m`, currents, ...:
    /// see `biped_sim::PhysicsSummary`).
    #[serde(flatten)]
    pub physics: PhysicsSummary,
}

/// `biped eval` stopped by a signal: the walks finished before it.
#[derive(Debug, Clone, Serialize)]
pub struct InterruptedEvalSummary {
    /// `eval`.
    pub command: &'static str,
    /// `true`.
    pub interrupted: bool,
    /// The walks finished before the signal.
    #[serde(flatten)]
    pub walks: Walks,
}

/// `biped eval --hw PORT`: frozen walks on the robot.
#[derive(Debug, Clone, Serialize)]
pub struct EvalHwSummary {
    /// `eval`.
    pub command: &'static str,
    /// Every walk finished.
    #[serde(flatten)]
    pub walks: Walks,
    /// Whether learning stayed on (`--keep-learning`).
    pub keep_learning: bool,
    /// The serial port of the robot.
    pub robot: String,
    /// The checkpoint walked, as given on the command line.
    pub checkpoint: String,
    /// The run's seed (the first walk's; the others' derive from it).
    pub seed: u64,
    /// How long a walk may last, s (`--duration`).
    pub duration_s: f64,
    /// The time spent restarting after the walks, s (the operator or the stand-up request).
    pub dead_time_s: f64,
    /// The serial link's counters.
    #[serde(flatten)]
    pub link: LinkCounts,
    /// Whether a signal stopped the run (the walks are those finished before it).
    pub interrupted: bool,
    /// Why the run failed, in one line (the link hung up, the robot faulted, no operator
    /// answered); `null` when it did not. The walks are those finished before.
    pub failure: Option<String>,
    /// Whether the robot acknowledged torque off at the end (when not, its watchdog switches
    /// torque off 100 ms after the last command).
    pub torque_off: bool,
}

/// `biped learn --sim`.
#[derive(Debug, Clone, Serialize)]
pub struct LearnSummary {
    /// `learn`.
    pub command: &'static str,
    /// `sim`.
    pub robot: &'static str,
    /// The run's seed.
    pub seed: u64,
    /// Whether the controller is learned: it was confirmed by frozen walks of the target, and
    /// confirmed again after the continued learning if the scenario asked for any.
    pub learned: bool,
    /// Whether it was confirmed the first time (before any continued learning).
    pub learned_first: bool,
    /// Simulated hours of walking until the first confirmation, h; `null` when never.
    pub sim_hours_to_learn: Option<f64>,
    /// The first confirmation's frozen walks, s each.
    pub confirmation_walks_s: Vec<f64>,
    /// Simulated hours of learning after the first confirmation the scenario asks for, h.
    pub continue_sim_hours: f64,
    /// Whether the continued learning ran.
    pub continued: bool,
    /// The frozen walks after the continued learning, s each.
    pub final_confirmation_walks_s: Vec<f64>,
    /// Simulated hours of walking, h.
    pub sim_hours: f64,
    /// Wall time of the whole run, s.
    pub wall_seconds: f64,
    /// Of `wall_seconds`, pre-training's (0 when it started from a checkpoint), s.
    pub pretrain_wall_seconds: f64,
    /// Of `wall_seconds`, learning's, s.
    pub learn_wall_seconds: f64,
    /// Learning episodes run (counted on from a resumed checkpoint's).
    pub episodes: u64,
    /// The longest learning episode's walk, s.
    pub longest_walk_s: f64,
    /// The mean walk of the last `learning.average_episodes` episodes, s.
    pub average_walk_s: f64,
    /// The mean walk of the first `learning.average_episodes` episodes, s.
    pub first_episodes_average_walk_s: f64,
    /// Whether a signal stopped the run (the checkpoint was saved).
    pub interrupted: bool,
    /// The checkpoint it resumed from (`--from`); `null` when it started afresh.
    pub resumed_from: Option<String>,
}

/// `biped learn --hw PORT`: learning on the robot (Figure 14).
#[derive(Debug, Clone, Serialize)]
pub struct LearnHwSummary {
    /// `learn`.
    pub command: &'static str,
    /// The serial port of the robot.
    pub robot: String,
    /// The run's seed.
    pub seed: u64,
    /// Whether the controller is learned on the robot (confirmed by frozen walks).
    pub learned: bool,
    /// Hours walked on the robot, h.
    pub walking_hours: f64,
    /// Hours of dead time (restarts after falls), h.
    pub dead_hours: f64,
    /// Hours walked until it was learned, h; `null` when not.
    pub walking_hours_to_learn: Option<f64>,
    /// Learning episodes run.
    pub episodes: u64,
    /// The longest episode's walk, s.
    pub longest_walk_s: f64,
    /// The mean walk of the last `learning.average_episodes` episodes, s.
    pub average_walk_s: f64,
    /// The mean walk of the first `learning.average_episodes` episodes, s.
    pub first_episodes_average_walk_s: f64,
    /// Wall time of the run, s.
    pub wall_seconds: f64,
    /// The serial link's main counters.
    #[serde(flatten)]
    pub counts: LinkCounts,
    /// All of the serial link's counters (`biped_hw::LinkStats`).
    pub link: LinkStats,
    /// Whether a signal stopped the run (torque off, checkpoint saved).
    pub interrupted: bool,
    /// Why the run failed, in one line (the link hung up, the robot faulted, no operator
    /// answered); `null` when it did not. The checkpoint holds what was learned until then.
    pub failure: Option<String>,
    /// Whether the robot acknowledged torque off at the end (when not, its watchdog switches
    /// torque off 100 ms after the last command).
    pub torque_off: bool,
}

/// `biped pretrain`: the three phases of section 4.1.
#[derive(Debug, Clone, Serialize)]
pub struct PretrainSummary {
    /// `pretrain`.
    pub command: &'static str,
    /// The run's seed.
    pub seed: u64,
    /// Wall time of the pre-training, s.
    pub wall_seconds: f64,
    /// The CPG's RMS error on held-out (S, T) points, rad; absent when the CPG was not
    /// pre-trained (`pretrain.scope` = `none`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpg_rms_error_rad: Option<f64>,
    /// What each phase did.
    pub phases: PretrainPhases,
    /// Whether a signal stopped the run (`false` here: an interrupted pre-training writes
    /// [`InterruptedPretrainingSummary`]).
    pub interrupted: bool,
}

/// The phases of pre-training, in `PretrainSummary`.
#[derive(Debug, Clone, Serialize)]
pub struct PretrainPhases {
    /// The CPG's LMS phase; absent when it did not run (`pretrain.scope` = `none`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpg: Option<CpgPhase>,
    /// The posture CMAC's phase (`final_error` its `mean_abs_posture_rad`, rad; zero counts
    /// when it did not run, as with `pretrain.scope` = `cpg` or `none`).
    pub posture: PhaseReport,
    /// The critics' phase (`final_error` its `mean_abs_td_error`).
    pub critics: PhaseReport,
}

/// The CPG's LMS phase, in the shape of the other phases' `PhaseReport`.
#[derive(Debug, Clone, Serialize)]
pub struct CpgPhase {
    /// Training samples.
    pub samples: u64,
    /// The RMS error on the training samples, rad.
    pub final_error: f64,
    /// `train_rms_error_rad`: what `final_error` measures.
    pub error_name: &'static str,
    /// The RMS error on held-out (S, T) points, rad.
    pub held_out_rms_error_rad: f64,
    /// How many held-out points.
    pub held_out_points: usize,
}

/// `biped pretrain` or `biped learn` stopped by a signal while pre-training: no checkpoint.
#[derive(Debug, Clone, Serialize)]
pub struct InterruptedPretrainingSummary {
    /// `pretrain` or `learn`.
    pub command: &'static str,
    /// The run's seed.
    pub seed: u64,
    /// `true`.
    pub interrupted: bool,
    /// `pretraining`: what the signal stopped.
    pub interrupted_while: &'static str,
    /// `null`: a half pre-trained controller is no checkpoint.
    pub checkpoint: Option<String>,
    /// Wall time until the signal, s.
    pub wall_seconds: f64,
}

/// `biped robustness`: a frozen controller over the grid of perturbed worlds.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessSummary {
    /// `robustness`.
    pub command: &'static str,
    /// The checkpoint walked, as given on the command line.
    pub checkpoint: String,
    /// The checkpoint's seed, which the walks derive from.
    pub seed: u64,
    /// Walks in each case.
    pub episodes_per_case: u64,
    /// Cases walked to the end (all of the grid's, unless a signal stopped it).
    pub cases: usize,
    /// Cases in the whole grid.
    pub cases_in_grid: usize,
    /// Of `cases`, those in which every walk passed.
    pub cases_passed: usize,
    /// The share of the finished cases' walks that passed (`robustness.json` has each case
    /// and walk); 0 when no case finished.
    pub pass_fraction: f64,
    /// Whether a signal stopped the grid (then `cases` < `cases_in_grid`, and the fraction is
    /// of the finished cases only).
    pub interrupted: bool,
}

/// `biped bench`: learning runs over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct BenchSummary {
    /// `bench`.
    pub command: &'static str,
    /// The seeds run.
    pub seeds: Vec<u64>,
    /// How many runs learned (`learned` in their row of `bench.json`).
    pub learned_runs: usize,
    /// How many runs learned within 1 simulated hour.
    pub learned_within_1_sim_hour: usize,
    /// How many runs there were.
    pub runs: usize,
    /// Simulated hours of continued learning after the first confirmation, h.
    pub continue_sim_hours: f64,
    /// Median wall time of the learned runs, s; `null` when none learned.
    pub median_wall_seconds_learned: f64,
    /// Largest wall time of the learned runs, s; `null` when none learned.
    pub max_wall_seconds_learned: Option<f64>,
    /// Median simulated hours to learn of the learned runs, h; `null` when none learned.
    pub median_sim_hours_to_learn: f64,
    /// Largest simulated hours to learn, h; `null` when none learned.
    pub max_sim_hours_to_learn: Option<f64>,
    /// Median cost of transport of the learned runs' confirmation walks; `null` when none.
    pub median_cost_of_transport_learned: Option<f64>,
    /// Largest obstacle hits per step of the learned runs; `null` when none.
    pub max_obstacle_hits_per_step_learned: Option<f64>,
    /// Mean robustness pass fraction of the runs that ran the grid; `null` when none did.
    pub mean_robustness_pass_fraction: Option<f64>,
    /// Walks in each robustness case (0: no grid).
    pub robustness_episodes_per_case: u64,
    /// The machine's cores (what the wall times were measured on).
    pub machine_cores: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bench(median_wall: f64) -> BenchSummary {
        BenchSummary {
            command: "bench",
            seeds: vec![1, 2],
            learned_runs: 0,
            learned_within_1_sim_hour: 0,
            runs: 2,
            continue_sim_hours: 0.0,
            median_wall_seconds_learned: median_wall,
            max_wall_seconds_learned: None,
            median_sim_hours_to_learn: f64::NAN,
            max_sim_hours_to_learn: None,
            median_cost_of_transport_learned: None,
            max_obstacle_hits_per_step_learned: None,
            mean_robustness_pass_fraction: Some(0.5),
            robustness_episodes_per_case: 3,
            machine_cores: 2,
        }
    }

    #[test]
    fn schema_version_first_then_the_fields_in_alphabetical_order() {
        let text = serde_json::to_string_pretty(&Versioned(&bench(1.0))).unwrap();
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("  \"")?.split('"').next())
            .collect();
        assert_eq!(names[0], "schema_version");
        let mut sorted = names[1..].to_vec();
        sorted.sort();
        assert_eq!(names[1..], sorted[..]);
        assert!(text.contains("\"schema_version\": 1,"), "{text}");
        // The same summary, the same bytes.
        assert_eq!(
            text,
            serde_json::to_string_pretty(&Versioned(&bench(1.0))).unwrap()
        );
    }

    #[test]
    fn numbers_that_are_not_finite_and_absent_options_are_null() {
        let value: serde_json::Value =
            serde_json::from_str(&serde_json::to_string(&Versioned(&bench(f64::NAN))).unwrap())
                .unwrap();
        assert!(value["median_wall_seconds_learned"].is_null());
        assert!(value["median_sim_hours_to_learn"].is_null());
        assert!(value["max_sim_hours_to_learn"].is_null());
        assert_eq!(value["mean_robustness_pass_fraction"], 0.5);
    }

    #[test]
    fn the_walks_are_a_list_whatever_their_number() {
        let walk = EpisodeSummary {
            walk_s: 3.5,
            failure: None,
            control_periods: 350,
            posture_periods: 0,
            foot_placement_periods: 0,
            foot_placement_abs_sum_m: 0.0,
            obstacle_hits: 0,
            energy_j: 1.0,
            dead_time_s: 0.0,
            odometry_m: 0.1,
            desired_distance_m: 0.1,
        };
        for n in [0, 1, 2] {
            let walks = Walks::of(&vec![walk; n]);
            let value = serde_json::to_value(&walks).unwrap();
            assert_eq!(value["walks_s"].as_array().unwrap().len(), n);
            assert_eq!(value["failure_reasons"].as_array().unwrap().len(), n);
            assert_eq!(value["fell"], false);
        }
    }
}
