//! One learning run of the biped as a library: the chain every command, `figures`, the sweeps
//! and the Python package build, in one place. A run is built from a scenario, a seed, a
//! robot (a fresh simulator of the scenario, or any [`Robot`], such as the serial robot of the
//! hardware phase), the checkpoint it starts from, and a stop flag; it learns by
//! `biped_control::learning::learn` (sections 4.2-4.3) with the caller's progress hook.
//!
//! - [`RunBuilder`] and [`Run`]: building and running one learning run;
//! - [`pretrain_in_sim`]: section 4.1's pre-training on a fresh simulator, as a checkpoint;
//! - [`run_learned`]: the rule for what counts as learned;
//! - [`sim_worlds`]: the simulator's side of randomised learning;
//! - [`grid`]: the robustness grid of a frozen controller on the simulator;
//! - [`variant`]: the ablation variants, a typed list beside the robustness cases;
//! - [`outcome`]: one run start to end as `bench` and `ablate` tabulate it.
//!
//! Nothing here prints, touches the file system or knows of the command line: progress
//! bars, output directories and exit codes are the binary's.

mod error;
pub mod grid;
pub mod outcome;
pub mod variant;

pub use error::RunError;
pub use outcome::{learn_once, RunResult};
pub use variant::Variant;

use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::learning::{self, Flow, Progress};
use biped_control::pretrain::{pretrain, PretrainReport};
use biped_control::{ControlError, Controller, Scenario};
use biped_robot::{Robot, Stoppable};
use biped_sim::Simulator;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The simulator a run walks: the scenario's robot and world, seeded, stopped at the next
/// control period once `stop` is set.
pub fn simulator(
    scenario: &Scenario,
    seed: u64,
    stop: Arc<AtomicBool>,
) -> Result<Stoppable<Simulator>, RunError> {
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    Ok(Stoppable::new(sim, stop))
}

/// All three pre-training phases (section 4.1, as far as `pretrain.scope` says) on a fresh
/// simulator: the checkpoint they produce and their report. `on_phase` hears each phase's
/// name and the fraction done; `stop` stops them at the next control period.
pub fn pretrain_in_sim(
    scenario: &Scenario,
    seed: u64,
    stop: Arc<AtomicBool>,
    on_phase: &mut dyn FnMut(&str, f64),
) -> Result<(Checkpoint, PretrainReport), RunError> {
    let mut sim = simulator(scenario, seed, stop)?;
    let (state, report) = pretrain(scenario, &mut sim, seed, on_phase)?;
    let checkpoint = Checkpoint::new(
        Stage::Pretrained,
        scenario,
        seed,
        state,
        Progress::default(),
        Some(report.clone()),
    );
    Ok((checkpoint, report))
}

/// Whether a learning run's controller is learned: it was confirmed (its frozen confirmation
/// walks all walked `learning.target_walk_s`), and confirmed again after the continued
/// learning if the scenario asked for any (`learning.continue_sim_hours`).
pub fn run_learned(scenario: &Scenario, progress: &Progress) -> bool {
    if scenario.learning.continue_sim_hours > 0.0 {
        progress.continued && progress.learned_after_continuing
    } else {
        progress.learned
    }
}

/// The simulator's side of `learning::WorldChange`: rebuild the simulator whenever an
/// episode's robot or world differs from the one it has (`learning.randomised`), keeping it
/// otherwise. `built` is what the simulator was built from.
pub fn sim_worlds(
    built: &Scenario,
    seed: u64,
) -> impl FnMut(&mut Stoppable<Simulator>, &Scenario) -> Result<(), ControlError> {
    let mut current = (built.robot.clone(), built.sim.clone());
    move |sim, world| {
        if current.0 != world.robot || current.1 != world.sim {
            world
                .validate("a randomised learning episode")
                .map_err(|e| ControlError::Scenario(e.to_string()))?;
            *sim.inner_mut() = Simulator::new(world.robot.clone(), world.sim.clone(), seed)
                .map_err(|e| ControlError::Scenario(e.to_string()))?;
            current = (world.robot.clone(), world.sim.clone());
        }
        Ok(())
    }
}

/// How a run changes its robot between episodes (see `learning::WorldChange`).
type Worlds<'a, R> = Box<dyn FnMut(&mut R, &Scenario) -> Result<(), ControlError> + 'a>;

/// What a run is built from: the scenario, the seed, the checkpoint it starts from and the
/// stop flag. `build_in_sim` gives it a fresh simulator, `build_on` any robot.
pub struct RunBuilder<'a> {
    scenario: &'a Scenario,
    seed: u64,
    start: &'a Checkpoint,
    progress: Option<Progress>,
    stop: Arc<AtomicBool>,
}

impl<'a> RunBuilder<'a> {
    /// A run of `scenario` with `seed` from `start`'s controller, pre-training report and
    /// progress (a pre-trained checkpoint has none, so learning starts at zero; a learning
    /// checkpoint's run resumes where it stood). Never stopped unless given a flag.
    pub fn new(scenario: &'a Scenario, seed: u64, start: &'a Checkpoint) -> Self {
        RunBuilder {
            scenario,
            seed,
            start,
            progress: None,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Start from this progress instead of the checkpoint's (the hardware phase starts its
    /// own learning curve, Figure 14, from a controller learned in simulation).
    pub fn progress(mut self, progress: Progress) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Stop at the next control period once `stop` is set (a run on the simulator; a robot
    /// given to `build_on` brings its own).
    pub fn stop_flag(mut self, stop: Arc<AtomicBool>) -> Self {
        self.stop = stop;
        self
    }

    fn controller(&self) -> Result<Controller, RunError> {
        let mut controller = Controller::new(self.scenario, self.seed)?;
        controller.load(&self.start.controller)?;
        Ok(controller)
    }

    /// The run on a fresh simulator of the scenario, rebuilt between episodes whenever
    /// randomised learning changes the robot or the world ([`sim_worlds`]).
    pub fn build_in_sim(self) -> Result<Run<'a, Stoppable<Simulator>>, RunError> {
        let robot = simulator(self.scenario, self.seed, self.stop.clone())?;
        let worlds: Worlds<'a, Stoppable<Simulator>> =
            Box::new(sim_worlds(self.scenario, self.seed));
        self.build(robot, worlds)
    }

    /// The run on `robot`, which is the robot it is between episodes (a real robot cannot
    /// be randomised).
    pub fn build_on<R: Robot + 'a>(self, robot: R) -> Result<Run<'a, R>, RunError> {
        self.build(robot, Box::new(|_, _| Ok(())))
    }

    fn build<R: Robot + 'a>(self, robot: R, worlds: Worlds<'a, R>) -> Result<Run<'a, R>, RunError> {
        let controller = self.controller()?;
        let progress = self
            .progress
            .clone()
            .unwrap_or_else(|| self.start.progress.clone());
        Ok(Run {
            scenario: self.scenario,
            seed: self.seed,
            robot,
            controller,
            progress,
            pretrain: self.start.pretrain.clone(),
            worlds,
        })
    }
}

/// One learning run: its robot, its controller and its progress so far.
pub struct Run<'a, R> {
    scenario: &'a Scenario,
    seed: u64,
    robot: R,
    controller: Controller,
    progress: Progress,
    pretrain: Option<PretrainReport>,
    worlds: Worlds<'a, R>,
}

impl<'a, R: Robot> Run<'a, R> {
    /// Learn until the controller is learned (see [`run_learned`]), `max_walking_s` of
    /// walking in all (the progress it started from included), or `after_episode` says stop.
    /// After an error the run still holds the controller and the progress of the finished
    /// episodes, so the caller can save them.
    pub fn learn(
        &mut self,
        max_walking_s: f64,
        after_episode: &mut dyn FnMut(&Progress, &Controller) -> Result<Flow, ControlError>,
    ) -> Result<(), ControlError> {
        learning::learn(
            &mut self.robot,
            &mut self.controller,
            self.scenario,
            self.seed,
            &mut self.progress,
            max_walking_s,
            &mut self.worlds,
            after_episode,
        )
    }

    /// Whether the controller is learned now ([`run_learned`]).
    pub fn learned(&self) -> bool {
        run_learned(self.scenario, &self.progress)
    }

    /// The scenario the run learns.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// The progress of the finished episodes.
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The controller as it is.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The robot (to stop its torque, or read its link's statistics).
    pub fn robot_mut(&mut self) -> &mut R {
        &mut self.robot
    }

    /// The controller and progress as a checkpoint of `stage`, with the start's
    /// pre-training report.
    pub fn checkpoint(&self, stage: Stage) -> Checkpoint {
        Checkpoint::new(
            stage,
            self.scenario,
            self.seed,
            self.controller.save(),
            self.progress.clone(),
            self.pretrain.clone(),
        )
    }
}
