//! Frozen walks (section 4.3: the learned controller walking with learning off, whose feet,
//! height, posture and commands Figures 15-23 show): the checkpoint's controller and the walk
//! it learned, a walk on any [`Robot`] recording the controller's record of every control
//! period, and the confirmation walks that `biped bench` and `biped ablate` measure a run's
//! final controller by.

use crate::recording::RecordingSim;
use crate::summary::weight_n;
use crate::EvalError;
use biped_control::checkpoint::Checkpoint;
use biped_control::controller::ControllerState;
use biped_control::episode::{run_episode, EpisodeSummary, Schedule};
use biped_control::learning::{self, confirmation_seed, Progress};
use biped_control::{ControlError, Controller, Mode, Scenario, StepRecord};
use biped_report::{Panel, PlotSpec, Table};
use biped_robot::{Robot, Stoppable};
use biped_sim::Simulator;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The checkpoint's controller (its architecture and the robot model it believes in), with
/// learning off and sigma 0 unless `keep_learning`: what `biped eval` walks, in simulation or
/// on the robot.
pub fn checkpoint_controller(
    checkpoint: &Checkpoint,
    keep_learning: bool,
) -> Result<Controller, EvalError> {
    let mut controller = Controller::new(&checkpoint.scenario, checkpoint.seed)?;
    controller.load(&checkpoint.controller)?;
    controller.set_mode(if keep_learning {
        Mode::learning()
    } else {
        Mode::evaluation()
    });
    Ok(controller)
}

/// The walk the checkpoint learned (its step length and period), for `duration_s`.
pub fn checkpoint_schedule(checkpoint: &Checkpoint, duration_s: f64) -> Schedule {
    let g = &checkpoint.scenario.gait;
    Schedule {
        duration_s,
        step_length_m: g.step_length_m,
        period_s: g.period_s,
        ramp_s: g.ramp_s.min(duration_s / 2.0),
    }
}

/// One walk on any robot, in simulation or not: its summary and the controller's record of
/// every control period (what the walk figures are drawn from). `on_period` is called after
/// each period (a progress bar).
pub fn walk_recorded<R: Robot + ?Sized>(
    robot: &mut R,
    controller: &mut Controller,
    schedule: &Schedule,
    seed: u64,
    on_period: &mut dyn FnMut(),
) -> Result<(EpisodeSummary, Vec<StepRecord>), ControlError> {
    let mut records: Vec<StepRecord> = Vec::new();
    let summary = run_episode(robot, controller, schedule, seed, &mut |r, _| {
        records.push(*r);
        on_period();
    })?;
    Ok((summary, records))
}

/// What a run's final controller did, frozen, on its confirmation walks.
#[derive(Debug, Clone, Default)]
pub struct ConfirmationWalks {
    /// How long each walk lasted.
    pub walks_s: Vec<f64>,
    /// Electrical energy over weight times distance, over all the walks; `None` when they
    /// went less than 1 cm.
    pub cost_of_transport: Option<f64>,
    /// Obstacle hits over steps, over all the walks; `None` without a step.
    pub obstacle_hits_per_step: Option<f64>,
    /// The largest motor current of any walk.
    pub peak_current_a: f64,
}

/// The controller `state`, frozen, on the confirmation walks of `learning.confirmation_walks`
/// starts: from the very starts of the confirmation that made it learned when it was
/// `learned` (the same walks again: the run is deterministic), otherwise from the next starts
/// that stream would have given. `stop` stops a walk at the next control period.
pub fn confirmation_walks(
    scenario: &Scenario,
    state: &ControllerState,
    seed: u64,
    progress: &Progress,
    learned: bool,
    stop: Arc<AtomicBool>,
) -> Result<ConfirmationWalks, EvalError> {
    let k = scenario.learning.confirmation_walks as u64;
    let first = if learned {
        progress.confirmations_run - k
    } else {
        progress.confirmations_run
    };
    let mut controller = Controller::new(scenario, seed)?;
    controller.load(state)?;
    controller.set_mode(Mode::evaluation());
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    let mut robot = Stoppable::new(RecordingSim::new(sim, usize::MAX), stop);
    let schedule = learning::learning_schedule(scenario);
    let weight_n = weight_n(scenario);
    let (mut energy_j, mut distance_m, mut hits, mut steps) = (0.0, 0.0, 0u64, 0u64);
    let mut walks = ConfirmationWalks::default();
    for n in first..first + k {
        let summary = run_episode(
            &mut robot,
            &mut controller,
            &schedule,
            confirmation_seed(seed, n),
            &mut |_, _| {},
        )?;
        let recorded = robot.inner();
        let physics = recorded.robot.physics_summary();
        let gait = recorded.gait(weight_n, summary.walk_s);
        walks.walks_s.push(summary.walk_s);
        walks.peak_current_a = walks.peak_current_a.max(physics.peak_current_a);
        energy_j += physics.energy_j;
        distance_m += physics.distance_m;
        hits += summary.obstacle_hits;
        steps += gait.steps;
    }
    walks.cost_of_transport = (distance_m >= 0.01).then(|| energy_j / (weight_n * distance_m));
    walks.obstacle_hits_per_step = (steps > 0).then(|| hits as f64 / steps as f64);
    Ok(walks)
}

/// The slope of the figure beside the paper's (`slope_posture_figure`): +2 degrees, uphill,
/// the robustness grid's slope case, on which the paper's open-loop walk falls.
pub const SLOPE_FIGURE_DEG: f64 = 2.0;

/// Not one of the paper's figures: the frozen walk's posture on a slope of `slope_deg`
/// (uphill positive), as the checkpoint's controller walks it and, when the controller has
/// foot placement (beyond the paper; `biped_control::foot_placement`), as the same controller
/// walks it with its foot placement switched off. A row every control period of the longer
/// walk; a column is NaN after its walk ended. The walks start as `biped eval` walks them
/// (the checkpoint's walk, `seed`'s starting draw), on the checkpoint's robot, and `stop`
/// stops them at the next control period.
pub fn slope_posture_figure(
    checkpoint: &Checkpoint,
    slope_deg: f64,
    seed: u64,
    stop: Arc<AtomicBool>,
) -> Result<(Table, PlotSpec, Vec<(String, EpisodeSummary)>), EvalError> {
    let mut variants = vec![("as_learned", checkpoint.clone())];
    if checkpoint.scenario.foot_placement.enabled {
        let mut off = checkpoint.clone();
        off.scenario.foot_placement.enabled = false;
        variants.push(("without_foot_placement", off));
    }
    let duration_s = checkpoint.scenario.learning.target_walk_s;
    // Each walk's column name, postures, times and summary; the walks share the control
    // periods' times, so the longer walk's times are the table's.
    let mut postures: Vec<(String, Vec<f64>, Vec<f64>, EpisodeSummary)> = Vec::new();
    for (name, cp) in &variants {
        let mut scenario = cp.scenario.clone();
        scenario.sim.world.slope_deg = slope_deg;
        let mut controller = checkpoint_controller(cp, false)?;
        let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
        let mut robot = Stoppable::new(sim, stop.clone());
        let schedule = checkpoint_schedule(cp, duration_s);
        let (summary, records) =
            walk_recorded(&mut robot, &mut controller, &schedule, seed, &mut || {})?;
        let times = records.iter().map(|r| r.ctx.time_s).collect();
        let posture = records.iter().map(|r| r.ctx.sensors.posture_rad).collect();
        postures.push((format!("posture_{name}_rad"), posture, times, summary));
    }
    let times = postures
        .iter()
        .map(|p| p.2.clone())
        .max_by_key(|t| t.len())
        .unwrap_or_default();
    let threshold = checkpoint.scenario.posture.threshold_rad;
    let mut columns = vec!["t_s".to_string()];
    columns.extend(postures.iter().map(|p| p.0.clone()));
    columns.extend([
        "threshold_rad".to_string(),
        "minus_threshold_rad".to_string(),
    ]);
    let mut table = Table::new(columns, Vec::new())?;
    for (i, t_s) in times.iter().enumerate() {
        let mut row = vec![*t_s];
        row.extend(
            postures
                .iter()
                .map(|p| p.1.get(i).copied().unwrap_or(f64::NAN)),
        );
        row.extend([threshold, -threshold]);
        table.push_row(row)?;
    }
    let series: Vec<&str> = postures.iter().map(|p| p.0.as_str()).collect();
    let spec = PlotSpec::new(
        format!("Posture on a {slope_deg:+} degree slope, frozen"),
        "t (s)",
        vec![Panel::new("posture (rad)")
            .series(&series)
            .reference_line(threshold, "+pi/20")
            .reference_line(-threshold, "-pi/20")],
    );
    let summaries = postures.into_iter().map(|p| (p.0, p.3)).collect();
    Ok((table, spec, summaries))
}
