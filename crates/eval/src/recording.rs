//! The robot as an evaluation walks it (section 4.3: the walks whose feet, height and
//! posture Figures 15-23 show). [`Recording`] wraps a robot whose true state can be read, and after
//! every step records that ground truth (`biped_sim::gait` measures steps, their length and
//! period from it), and every `skeleton_every` steps a stick figure for the pictures. The
//! simulator is such a robot ([`RecordingSim`]). Evaluation only: the learner sees the robot's
//! sensors, never these. What any [`Robot`] gives, the controller's record of every control
//! period, is recorded by [`crate::walk::walk_recorded`].

use biped_robot::{JointTargets, Readings, Reset, Robot, RobotError, RobotParams};
use biped_sim::gait::{measure_gait, GaitMeasures};
use biped_sim::{GroundTruth, Simulator, Skeleton};

/// Skeletons are recorded every this many steps (control periods of 10 ms: every 0.1 s,
/// [`crate::pictures::SKELETON_INTERVAL_S`]) for the pictures.
pub const SKELETON_EVERY: usize = 10;

/// A robot whose true state an evaluation can read besides its sensors.
pub trait Observed {
    /// The true state now (the learner never sees it).
    fn ground_truth(&self) -> GroundTruth;
    /// The robot and its cart now, as a stick figure.
    fn skeleton(&self) -> Skeleton;
}

impl Observed for Simulator {
    fn ground_truth(&self) -> GroundTruth {
        Simulator::ground_truth(self)
    }
    fn skeleton(&self) -> Skeleton {
        Simulator::skeleton(self)
    }
}

/// A robot, recording its ground truth after every step and a skeleton every
/// `skeleton_every` steps (evaluation only: the learner never sees these). A reset starts
/// the records anew.
pub struct Recording<R> {
    /// The robot walked.
    pub robot: R,
    /// The ground truth after the reset and after every step since.
    pub truths: Vec<GroundTruth>,
    /// (time in s, skeleton).
    pub skeletons: Vec<(f64, Skeleton)>,
    skeleton_every: usize,
    steps: usize,
}

/// The simulator, recording.
pub type RecordingSim = Recording<Simulator>;

impl<R: Robot + Observed> Recording<R> {
    /// `skeleton_every` = `usize::MAX` records no skeleton at all.
    pub fn new(robot: R, skeleton_every: usize) -> Self {
        Recording {
            robot,
            truths: Vec::new(),
            skeletons: Vec::new(),
            skeleton_every: skeleton_every.max(1),
            steps: 0,
        }
    }

    /// The gait of the walk recorded since the last reset (`biped_sim::gait`): `weight_n` is
    /// the robot's weight ([`crate::weight_n`]), `walk_s` how long it walked.
    pub fn gait(&self, weight_n: f64, walk_s: f64) -> GaitMeasures {
        measure_gait(&self.truths, weight_n, walk_s)
    }

    fn record(&mut self) {
        let truth = self.robot.ground_truth();
        if self.skeleton_every != usize::MAX && self.steps.is_multiple_of(self.skeleton_every) {
            self.skeletons.push((truth.time_s, self.robot.skeleton()));
        }
        self.truths.push(truth);
        self.steps += 1;
    }
}

impl<R: Robot + Observed> Robot for Recording<R> {
    fn params(&self) -> &RobotParams {
        self.robot.params()
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        let r = self.robot.reset(seed)?;
        self.truths.clear();
        self.skeletons.clear();
        self.steps = 0;
        self.record();
        Ok(r)
    }
    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        let r = self.robot.step(targets)?;
        self.record();
        Ok(r)
    }
    fn set_torque(&mut self, on: bool) -> Result<(), RobotError> {
        self.robot.set_torque(on)
    }
}
