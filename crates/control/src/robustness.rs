//! The robustness grid: a frozen controller (learning and search off) walked on robots and
//! worlds it did not learn on. Each case changes one thing about the scenario's robot or
//! world, as a real robot differs from its model or a real floor from a flat one; each is
//! walked `episodes` times from starts drawn apart from learning's and confirmation's.
//!
//! A walk passes when it is a target walk (`EpisodeSummary::walked`, the target length with
//! no failure); the grid's `pass_fraction` is the share of all its walks that pass, and a
//! case passes when all its walks do.
//!
//! The pushes act at mid-stance of the first gait period that starts after 10 s (the step
//! length has long reached its command), with an impulse that would change the speed of the
//! whole robot by 0.1 m/s if it moved as one body: its mass times 0.1 m/s.

use crate::checkpoint::Checkpoint;
use crate::controller::{Controller, ControllerState, Mode};
use crate::episode::{run_episode, EpisodeSummary, Schedule};
use crate::error::ControlError;
use crate::learning::episode_seed;
use crate::scenario::Scenario;
use biped_robot::{Push, Robot};
use serde::{Deserialize, Serialize};

/// Speed change of a robustness push.
pub const PUSH_SPEED_CHANGE_M_S: f64 = 0.1;

/// One case of the grid: a name and what it changes.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Identifier of the case, e.g. `masses_x0.95`, used in tables.
    pub name: &'static str,
    change: fn(&mut Scenario),
}

/// Every link's mass (the torso, legs and arms) times `f`.
pub(crate) fn scale_masses(s: &mut Scenario, f: f64) {
    let r = &mut s.robot;
    r.torso.mass_kg *= f;
    r.thigh.mass_kg *= f;
    r.shank.mass_kg *= f;
    r.foot.mass_kg *= f;
    r.arm.mass_kg *= f;
}

/// Every motor's torque constant times `f`.
pub(crate) fn scale_torque_constants(s: &mut Scenario, f: f64) {
    for j in [&mut s.robot.hip, &mut s.robot.knee, &mut s.robot.ankle] {
        j.motor.torque_constant_nm_per_a *= f;
    }
}

/// The time of the first mid-stance after 10 s: phase 0.25 (the right foot's) of the first
/// period that starts at or after 10 s.
pub fn mid_stance_push_time_s(period_s: f64) -> f64 {
    (10.0 / period_s).ceil() * period_s + 0.25 * period_s
}

fn push(s: &mut Scenario, sign: f64) {
    let impulse = sign * s.robot.robot_mass_kg() * PUSH_SPEED_CHANGE_M_S;
    s.sim.world.pushes = vec![Push {
        time_s: mid_stance_push_time_s(s.gait.period_s),
        impulse_n_s: impulse,
    }];
}

/// The grid, in table order.
pub const CASES: [Case; 17] = [
    Case {
        name: "masses_x0.95",
        change: |s| scale_masses(s, 0.95),
    },
    Case {
        name: "masses_x1.05",
        change: |s| scale_masses(s, 1.05),
    },
    Case {
        name: "torso_x1.10",
        change: |s| s.robot.torso.mass_kg *= 1.10,
    },
    Case {
        name: "torque_constant_-10%",
        change: |s| scale_torque_constants(s, 0.9),
    },
    Case {
        name: "torque_constant_+10%",
        change: |s| scale_torque_constants(s, 1.1),
    },
    Case {
        name: "left_leg_1%_short",
        change: |s| s.sim.imperfections.left_leg_length_scale = 0.99,
    },
    Case {
        name: "left_leg_5%_heavy",
        change: |s| s.sim.imperfections.left_leg_mass_scale = 1.05,
    },
    Case {
        name: "backlash_0.006_rad",
        change: |s| s.sim.imperfections.backlash_rad = 0.006,
    },
    Case {
        name: "encoder_noise_2_counts",
        change: |s| s.sim.imperfections.encoder_noise_counts = 2.0,
    },
    Case {
        name: "latency_10_ms",
        change: |s| s.sim.imperfections.command_latency_s = 0.010,
    },
    Case {
        name: "cart_drag_x2.5",
        change: |s| s.robot.cart.axle_friction_n_m_s_per_rad *= 2.5,
    },
    Case {
        name: "foot_friction_x0.5",
        change: |s| s.sim.foot_friction *= 0.5,
    },
    Case {
        name: "push_forward",
        change: |s| push(s, 1.0),
    },
    Case {
        name: "push_backward",
        change: |s| push(s, -1.0),
    },
    Case {
        name: "slope_+2_deg",
        change: |s| s.sim.world.slope_deg = 2.0,
    },
    Case {
        name: "slope_-2_deg",
        change: |s| s.sim.world.slope_deg = -2.0,
    },
    Case {
        name: "ground_roughness_5_mm",
        change: |s| s.sim.world.ground_roughness_m = 0.005,
    },
];

impl Case {
    /// The scenario of this case: `base` with its one change, validated.
    pub fn scenario(&self, base: &Scenario) -> Result<Scenario, ControlError> {
        let mut s = base.clone();
        (self.change)(&mut s);
        s.validate(&format!("the robustness case {}", self.name))
            .map_err(|e| ControlError::Scenario(e.to_string()))?;
        Ok(s)
    }
}

/// How one case went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// The case's name.
    pub case: String,
    /// Time of each walk, s.
    pub walks_s: Vec<f64>,
    /// Per walk: a target walk (the target length, no failure, the distance walked).
    pub passed: Vec<bool>,
    /// Per walk: why it failed, as the failure's name, or `None`.
    pub failure_reasons: Vec<Option<String>>,
}

impl CaseResult {
    /// Whether every walk of the case passed.
    pub fn all_passed(&self) -> bool {
        self.passed.iter().all(|&p| p)
    }
}

/// The seed of walk `n` of a robustness case `case`: its own stream, apart from learning's
/// and confirmation's.
pub fn robustness_seed(seed: u64, case: usize, n: u64) -> u64 {
    episode_seed(seed ^ 0x0B_05_7E_55_u64.wrapping_mul(case as u64 + 1), n)
}

/// A frozen controller to walk on the grid: the scenario it learned on, its state and the
/// run's seed (a checkpoint's, or a learning run's end).
#[derive(Debug, Clone, Copy)]
pub struct Learned<'a> {
    /// The scenario it learned on.
    pub scenario: &'a Scenario,
    /// Its learned state.
    pub controller: &'a ControllerState,
    /// The run's seed, from which the grid's starts are drawn.
    pub seed: u64,
}

impl<'a> From<&'a Checkpoint> for Learned<'a> {
    fn from(c: &'a Checkpoint) -> Self {
        Learned {
            scenario: &c.scenario,
            controller: &c.controller,
            seed: c.seed,
        }
    }
}

/// Walk the frozen controller on case `case`, `episodes` times, on the robot `make` builds
/// for the case's scenario (the simulator, for this grid).
pub fn run_case<R: Robot>(
    learned: Learned,
    case: usize,
    episodes: usize,
    make: &mut dyn FnMut(&Scenario) -> Result<R, ControlError>,
) -> Result<CaseResult, ControlError> {
    let c = CASES[case];
    let scenario = c.scenario(learned.scenario)?;
    let mut robot = make(&scenario)?;
    let mut controller = Controller::new(learned.scenario, learned.seed)?;
    controller.load(learned.controller)?;
    controller.set_mode(Mode::evaluation());
    let g = &learned.scenario.gait;
    let target = learned.scenario.learning.target_walk_s;
    let schedule = Schedule {
        duration_s: target,
        step_length_m: g.step_length_m,
        period_s: g.period_s,
        ramp_s: g.ramp_s,
    };
    let mut result = CaseResult {
        case: c.name.to_string(),
        walks_s: Vec::new(),
        passed: Vec::new(),
        failure_reasons: Vec::new(),
    };
    for n in 0..episodes {
        let seed = robustness_seed(learned.seed, case, n as u64);
        let summary: EpisodeSummary =
            run_episode(&mut robot, &mut controller, &schedule, seed, &mut |_, _| {})?;
        result.walks_s.push(summary.walk_s);
        result
            .passed
            .push(summary.completed() && summary.walked() && summary.walk_s >= target - 1e-6);
        result
            .failure_reasons
            .push(summary.failure.map(|f| f.as_str().to_string()));
    }
    Ok(result)
}

/// The grid's pass fraction: the share of all walks that passed.
pub fn pass_fraction(results: &[CaseResult]) -> f64 {
    let walks: usize = results.iter().map(|r| r.passed.len()).sum();
    let passed: usize = results
        .iter()
        .map(|r| r.passed.iter().filter(|&&p| p).count())
        .sum();
    if walks == 0 {
        0.0
    } else {
        passed as f64 / walks as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_changes_one_thing_and_stays_valid() {
        let base = Scenario::paper();
        let names: Vec<_> = CASES.iter().map(|c| c.name).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "case names are unique");
        for c in CASES {
            let s = c.scenario(&base).unwrap();
            assert_ne!(s, base, "{} changes something", c.name);
        }
        let push = CASES.iter().find(|c| c.name == "push_forward").unwrap();
        let s = push.scenario(&base).unwrap();
        let p = s.sim.world.pushes[0];
        assert!((p.impulse_n_s - base.robot.robot_mass_kg() * 0.1).abs() < 1e-12);
        // Mid-stance of the right foot: phase 0.25 after a whole number of periods.
        let phase = (p.time_s / base.gait.period_s).rem_euclid(1.0);
        assert!(
            (phase - 0.25).abs() < 1e-9 && p.time_s >= 10.0,
            "{}",
            p.time_s
        );
    }

    #[test]
    fn the_pass_fraction_counts_walks() {
        let r = |passed: Vec<bool>| CaseResult {
            case: "x".into(),
            walks_s: vec![80.0; passed.len()],
            failure_reasons: vec![None; passed.len()],
            passed,
        };
        let results = [r(vec![true, true, true]), r(vec![true, false, false])];
        assert!((pass_fraction(&results) - 4.0 / 6.0).abs() < 1e-12);
        assert!(results[0].all_passed() && !results[1].all_passed());
        assert_eq!(pass_fraction(&[]), 0.0);
    }

    #[test]
    fn robustness_seeds_are_their_own_stream() {
        let learning: Vec<u64> = (0..1000).map(|n| episode_seed(1, n)).collect();
        for case in 0..CASES.len() {
            for n in 0..3 {
                assert!(!learning.contains(&robustness_seed(1, case, n)));
            }
        }
        assert_ne!(robustness_seed(1, 0, 0), robustness_seed(1, 1, 0));
    }
}
