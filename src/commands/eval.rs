//! `biped eval`: walk a learned controller with learning off and sigma = 0, and
//! measure and draw the walk: the foot positions of Figures 15-18, the body height and
//! posture of Figures 22-23, the learned joint commands of Figures 19-21, a chronophotograph
//! and an animated GIF, and a summary of the gait (speed, steps, step length, period, step
//! height, how much of the weight the legs carry, obstacle hits, posture interventions).
//!
//! Gait measurements come from ground truth (the simulator's), not from the learner's
//! sensors: `biped_sim::gait` says how steps, their length and period are found.
//!
//! With `--episodes N` every walk counts: the exit code is 1 if any of them fell. The
//! controller and the walk's schedule are always the checkpoint's; `--scenario` changes only
//! the world walked in (its `robot` and `sim`), and `scenario.json` records exactly that mix.

use crate::cli::EvalArgs;
use crate::output::OutDir;
use anyhow::Result;
use biped_control::checkpoint::Checkpoint;
use biped_control::episode::{run_episode, Schedule};
use biped_control::{Controller, Mode, StepRecord};
use biped_report::{Dot, Frame, Panel, PictureSpec, PlotSpec, Segment, Table};
use biped_robot::{
    joint_index, JointKind, JointTargets, Leg, Readings, Reset, Robot, RobotError, RobotParams,
    Stoppable,
};
use biped_sim::gait::measure_gait;
use biped_sim::{GroundTruth, Simulator, Skeleton};
use serde_json::json;
use std::process::ExitCode;

/// The walk figures are plotted over this first stretch of the walk (the paper's Figures 22
/// and 23 show an 18 s walk); their CSV files hold the whole walk.
const PLOT_WINDOW_S: f64 = 18.0;

/// The simulator, recording ground truth after every step and a skeleton every
/// `skeleton_every` steps (evaluation only: the learner never sees these).
pub struct RecordingSim {
    pub sim: Simulator,
    pub truths: Vec<GroundTruth>,
    pub skeletons: Vec<(f64, Skeleton)>,
    skeleton_every: usize,
    steps: usize,
}

impl RecordingSim {
    pub fn new(sim: Simulator, skeleton_every: usize) -> Self {
        RecordingSim {
            sim,
            truths: Vec::new(),
            skeletons: Vec::new(),
            skeleton_every: skeleton_every.max(1),
            steps: 0,
        }
    }

    fn record(&mut self) {
        let truth = self.sim.ground_truth();
        if self.skeleton_every != usize::MAX && self.steps.is_multiple_of(self.skeleton_every) {
            self.skeletons.push((truth.time_s, self.sim.skeleton()));
        }
        self.truths.push(truth);
        self.steps += 1;
    }
}

impl Robot for RecordingSim {
    fn params(&self) -> &RobotParams {
        self.sim.params()
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        let r = self.sim.reset(seed)?;
        self.truths.clear();
        self.skeletons.clear();
        self.steps = 0;
        self.record();
        Ok(r)
    }
    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        let r = self.sim.step(targets)?;
        self.record();
        Ok(r)
    }
    fn set_torque(&mut self, on: bool) -> Result<(), RobotError> {
        self.sim.set_torque(on)
    }
}

fn frame(t_s: f64, skeleton: &Skeleton) -> Frame {
    let color = |name: &str| -> (u8, u8, u8) {
        if name.starts_with("right") {
            (200, 40, 40)
        } else if name.starts_with("left") {
            (40, 70, 200)
        } else if name == "cart" {
            (120, 120, 120)
        } else {
            (20, 20, 20)
        }
    };
    let segments = skeleton
        .segments
        .iter()
        .map(|(name, a, b)| Segment {
            a: (a[0], a[1]),
            b: (b[0], b[1]),
            width_px: if *name == "torso" { 5 } else { 3 },
            color: color(name),
        })
        .collect();
    let dots = skeleton
        .wheels
        .iter()
        .map(|(c, _r)| Dot {
            at: (c[0], c[1]),
            radius_px: 6,
            color: (90, 90, 90),
        })
        .collect();
    Frame {
        t_s,
        segments,
        dots,
    }
}

/// The checkpoint's controller (its architecture and the robot model it believes in), with
/// learning off and sigma 0 unless `keep_learning`: what `eval` walks, in simulation or on
/// the robot.
pub(crate) fn checkpoint_controller(
    checkpoint: &Checkpoint,
    keep_learning: bool,
) -> Result<Controller> {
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
pub(crate) fn checkpoint_schedule(checkpoint: &Checkpoint, duration_s: f64) -> Schedule {
    let g = &checkpoint.scenario.gait;
    Schedule {
        duration_s,
        step_length_m: g.step_length_m,
        period_s: g.period_s,
        ramp_s: g.ramp_s.min(duration_s / 2.0),
    }
}

/// The scenario an evaluation runs: the checkpoint's, with the world (`robot`, `sim`, and the
/// name and description) of `override_path` if given. The sections it does not use are named
/// on stderr, so that a scenario whose controller settings differ is not ignored silently.
pub(crate) fn eval_scenario(
    checkpoint: &Checkpoint,
    override_path: Option<&std::path::Path>,
) -> Result<biped_control::Scenario> {
    let Some(path) = override_path else {
        return Ok(checkpoint.scenario.clone());
    };
    let given = super::learn::scenario_for(checkpoint, Some(path))?;
    let mut used = checkpoint.scenario.clone();
    used.name = given.name.clone();
    used.description = given.description.clone();
    used.robot = given.robot.clone();
    used.sim = given.sim.clone();
    let (given_v, used_v) = (serde_json::to_value(&given)?, serde_json::to_value(&used)?);
    let differing: Vec<&str> = given_v
        .as_object()
        .map(|o| {
            o.keys()
                .filter(|k| {
                    *k != "why" && *k != "seed" && given_v[k.as_str()] != used_v[k.as_str()]
                })
                .map(|k| k.as_str())
                .collect()
        })
        .unwrap_or_default();
    if !differing.is_empty() {
        eprintln!(
            "note: {}: eval walks the checkpoint's controller and gait, so this scenario's {} \
             (which differ from the checkpoint's) are not used; only its robot and sim are \
             (scenario.json records what was run)",
            path.display(),
            differing
                .iter()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    used.validate(&path.display().to_string())?;
    Ok(used)
}

pub fn run(args: EvalArgs, quiet: bool) -> Result<ExitCode> {
    let checkpoint = super::learn::load_checkpoint(&args.checkpoint)?;
    if args.hw.is_some() {
        return super::learn_hw::eval(args, checkpoint, quiet);
    }
    let mut scenario = eval_scenario(&checkpoint, args.common.scenario.as_deref())?;
    super::apply_world(&mut scenario, &args.world, args.duration)?;
    let seed = args.common.seed.unwrap_or(checkpoint.seed);
    let out = OutDir::prepare(
        args.common.out.as_deref(),
        "eval",
        &scenario.name,
        seed,
        args.common.force,
        None,
    )?;
    out.scenario(&scenario, seed)?;
    let mut controller = checkpoint_controller(&checkpoint, args.keep_learning)?;
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    // A skeleton every 0.1 s for the pictures; none when there are no pictures to draw.
    let mut stoppable = Stoppable::new(
        RecordingSim::new(sim, if args.no_pictures { usize::MAX } else { 10 }),
        crate::signal::flag(),
    );
    let schedule = checkpoint_schedule(&checkpoint, args.duration);
    let mut records: Vec<StepRecord> = Vec::new();
    let pb = crate::progress::bar(
        (args.duration / scenario.robot.control_period_s) as u64,
        "eval [{bar:40}] {pos}/{len} periods {elapsed}",
        quiet,
    );
    let first = run_episode(
        &mut stoppable,
        &mut controller,
        &schedule,
        seed,
        &mut |r, _| {
            records.push(*r);
            pb.inc(1);
        },
    );
    pb.finish_and_clear();
    let summary = match first {
        Ok(s) => s,
        Err(e) => return Err(interrupted_eval(&out, &[], e.into())),
    };
    let robot = stoppable.inner();
    let physics = robot.sim.physics_summary();
    let weight = scenario.robot.robot_mass_kg() * scenario.sim.gravity_m_s2;
    let gait = measure_gait(&robot.truths, weight, summary.walk_s);

    // Figures 15-18 (feet, from encoders, as the paper's hardware plots), 22-23.
    for f in walk_figures(&checkpoint, &records)? {
        out.figure_window(f.name, &f.table, &f.spec, f.x_max)?;
    }
    // Figures 19-21, learned side: the commands issued over one gait period in the middle of
    // the walk, beside the ideal gait and the CPG's own output.
    for (name, table, spec) in learned_command_figures(&checkpoint.scenario, &records, None)? {
        out.figure(&name, &table, &spec)?;
    }

    if !args.no_pictures && !robot.skeletons.is_empty() {
        // A chronophotograph as gait papers show one: two gait periods from the middle of
        // the walk, a frame every 0.1 s; and an overview of the whole walk.
        let mid = robot.skeletons.len() / 2;
        let span = ((2.0 * schedule.period_s) / 0.1).round() as usize;
        let start = mid.saturating_sub(span / 2);
        let close: Vec<Frame> = robot.skeletons[start..(start + span).min(robot.skeletons.len())]
            .iter()
            .map(|(t, s)| frame(*t, s))
            .collect();
        let mut spec = PictureSpec::new(format!(
            "biped walk: two gait periods from t = {:.1} s, a frame every 0.1 s",
            robot.skeletons[start].0
        ));
        spec.px_per_m = 600.0;
        if let Some(w) = biped_report::chronophotograph(out.file("walk.png"), &close, &spec)? {
            eprintln!("warning: walk.png has no text: {w}");
        }
        let every = (robot.skeletons.len() / 40).max(1);
        let chrono: Vec<Frame> = robot
            .skeletons
            .iter()
            .step_by(every)
            .map(|(t, s)| frame(*t, s))
            .collect();
        let mut spec = PictureSpec::new(format!(
            "biped walk, {} s (a frame every {:.1} s)",
            summary.walk_s,
            every as f64 * 0.1
        ));
        spec.px_per_m = 300.0;
        if let Some(w) =
            biped_report::chronophotograph(out.file("walk-overview.png"), &chrono, &spec)?
        {
            eprintln!("warning: walk-overview.png has no text: {w}");
        }
        let gif_every = (robot.skeletons.len() / biped_report::MAX_GIF_FRAMES).max(1);
        let frames: Vec<Frame> = robot
            .skeletons
            .iter()
            .step_by(gif_every)
            .map(|(t, s)| frame(*t, s))
            .collect();
        let delay_ms = (gif_every as f64 * 100.0) as u32;
        if let Some(w) = biped_report::animation_gif(
            out.file("walk.gif"),
            &frames,
            &PictureSpec::new("biped walk"),
            delay_ms,
        )? {
            eprintln!("warning: walk.gif has no text: {w}");
        }
    }
    // Further walks, for the average walk time (the reality gap on scenarios/hardware.json).
    let mut walks = vec![summary];
    for episode in 1..args.episodes {
        let seed_e = biped_control::learning::episode_seed(seed, episode as u64);
        match run_episode(
            &mut stoppable,
            &mut controller,
            &schedule,
            seed_e,
            &mut |_, _| {},
        ) {
            Ok(w) => walks.push(w),
            Err(e) => return Err(interrupted_eval(&out, &walks, e.into())),
        }
    }
    let average_walk = walks.iter().map(|w| w.walk_s).sum::<f64>() / walks.len() as f64;
    // Every walk counts: one fall among them misses the goal.
    let falls = walks.iter().filter(|w| w.failure.is_some()).count();
    let fell = falls > 0;
    let mut json = json!({
        "episodes": walks.len(),
        "walks_s": walks.iter().map(|w| w.walk_s).collect::<Vec<_>>(),
        "failure_reasons": walks.iter().map(|w| w.failure.map(|f| f.as_str())).collect::<Vec<_>>(),
        "falls": falls,
        "average_walk_s": average_walk,
        "command": "eval",
        "keep_learning": args.keep_learning,
        "checkpoint": args.checkpoint.display().to_string(),
        "seed": seed,
        "duration_s": args.duration,
        "fell": fell,
        "first_walk_fell": summary.failure.is_some(),
        "failure_reason": summary.failure.map(|f| f.as_str()),
        "walk_seconds": summary.walk_s,
        "distance_m": gait.distance_m,
        "mean_speed_m_s": gait.mean_speed_m_s,
        "steps": gait.steps,
        "step_length_m": gait.step_length_m,
        "period_s": gait.period_s,
        "max_step_height_m": gait.max_step_height_m,
        "leg_support_fraction": gait.leg_support_fraction,
        "obstacle_hits": summary.obstacle_hits,
        "obstacle_hits_per_step": if gait.steps > 0 { summary.obstacle_hits as f64 / gait.steps as f64 } else { 0.0 },
        "posture_intervention_fraction": summary.posture_periods as f64 / summary.control_periods.max(1) as f64,
        "energy_j": summary.energy_j,
        "odometry_m": summary.odometry_m,
        "desired_distance_m": summary.desired_distance_m,
    });
    super::sim::merge_physics(&mut json, &physics)?;
    out.json("summary.json", &json)?;
    eprintln!(
        "{} after {:.1} s: {:.2} m at {:.3} m/s, {} steps of {:.3} m{}; {}",
        if summary.failure.is_some() {
            "fell"
        } else {
            "walked"
        },
        summary.walk_s,
        gait.distance_m,
        gait.mean_speed_m_s,
        gait.steps,
        gait.step_length_m,
        if walks.len() > 1 {
            format!("; {falls} of {} walks fell", walks.len())
        } else {
            String::new()
        },
        out.outputs_in()
    );
    Ok(if fell {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// One of the walk's figures: its file name, table, plot, and the stretch of x plotted.
pub(crate) struct WalkFigure {
    pub name: &'static str,
    pub table: Table,
    pub spec: PlotSpec,
    pub x_max: f64,
}

impl WalkFigure {
    fn new(name: &'static str, table: &Table, spec: &PlotSpec) -> WalkFigure {
        WalkFigure {
            name,
            table: table.clone(),
            spec: spec.clone(),
            x_max: PLOT_WINDOW_S,
        }
    }
}

/// Figures 15-18 (the feet, from the encoders, as the paper's hardware plots) and 22-23
/// (body height and posture) of a walk's records; the plots show its first 18 s.
pub(crate) fn walk_figures(
    checkpoint: &Checkpoint,
    records: &[StepRecord],
) -> Result<Vec<WalkFigure>> {
    let mut figs = Vec::new();
    let mut feet = Table::new(
        ["t_s", "right_x_m", "right_y_m", "left_x_m", "left_y_m"],
        Vec::new(),
    )?;
    let mut height = Table::new(["t_s", "body_height_m"], Vec::new())?;
    let threshold = checkpoint.scenario.posture.threshold_rad;
    let mut posture = Table::new(["t_s", "posture_rad", "minus_threshold_rad"], Vec::new())?;
    for r in records {
        let s = &r.ctx.sensors;
        feet.push_row(vec![
            r.ctx.time_s,
            s.feet[0].x_m,
            s.feet[0].y_m,
            s.feet[1].x_m,
            s.feet[1].y_m,
        ])?;
        height.push_row(vec![r.ctx.time_s, s.body_height_m])?;
        posture.push_row(vec![r.ctx.time_s, s.posture_rad, -threshold])?;
    }
    let pick = |cols: &[&str]| -> Result<Table> {
        let idx: Vec<usize> = cols
            .iter()
            .map(|c| feet.column_index(c).expect("known column"))
            .collect();
        Ok(Table::new(
            cols.iter().copied(),
            feet.rows
                .iter()
                .map(|row| idx.iter().map(|&i| row[i]).collect())
                .collect(),
        )?)
    };
    let two = |title: &str, a: &str, b: &str| {
        PlotSpec::new(
            title,
            "t (s)",
            vec![
                Panel::new("x relative to hip (m)").series(&[a]),
                Panel::new("height above ground (m)").series(&[b]),
            ],
        )
    };
    figs.push(WalkFigure::new(
        "fig15",
        &pick(&["t_s", "right_x_m", "right_y_m"])?,
        &two(
            "Figure 15: right foot (first 18 s; the CSV has the whole walk)",
            "right_x_m",
            "right_y_m",
        ),
    ));
    figs.push(WalkFigure::new(
        "fig16",
        &pick(&["t_s", "left_x_m", "left_y_m"])?,
        &two("Figure 16: left foot (first 18 s)", "left_x_m", "left_y_m"),
    ));
    figs.push(WalkFigure::new(
        "fig17",
        &pick(&["t_s", "right_x_m", "left_x_m"])?,
        &PlotSpec::new(
            "Figure 17: feet x (first 18 s)",
            "t (s)",
            vec![Panel::new("x relative to hip (m)")],
        ),
    ));
    figs.push(WalkFigure::new(
        "fig18",
        &pick(&["t_s", "right_y_m", "left_y_m"])?,
        &PlotSpec::new(
            "Figure 18: feet y (first 18 s)",
            "t (s)",
            vec![Panel::new("height above ground (m)")],
        ),
    ));
    figs.push(WalkFigure::new(
        "fig22",
        &height,
        &PlotSpec::new(
            "Figure 22: body height (first 18 s, as the paper's)",
            "t (s)",
            vec![Panel::new("hip height (m)")],
        ),
    ));
    figs.push(WalkFigure::new(
        "fig23",
        &posture,
        &PlotSpec::new(
            "Figure 23: body posture, first 18 s (the -pi/20 line: the posture guardian's threshold)",
            "t (s)",
            vec![Panel::new("posture (rad, positive leaning back)")
                .series(&["posture_rad"])
                .reference_line(-threshold, "-pi/20")],
        ),
    ));
    Ok(figs)
}

/// The error to return when a walk failed with `e`: if a signal stopped it, a summary of the
/// walks finished before it, and an interruption.
fn interrupted_eval(
    out: &OutDir,
    walks: &[biped_control::episode::EpisodeSummary],
    e: anyhow::Error,
) -> anyhow::Error {
    if crate::exit::code_for(&e) != crate::exit::INTERRUPTED {
        return e;
    }
    let summary = json!({
        "command": "eval",
        "interrupted": true,
        "episodes": walks.len(),
        "walks_s": walks.iter().map(|w| w.walk_s).collect::<Vec<_>>(),
        "failure_reasons": walks.iter().map(|w| w.failure.map(|f| f.as_str())).collect::<Vec<_>>(),
    });
    if let Err(write) = out.json("summary.json", &summary) {
        return write;
    }
    crate::exit::Interrupted {
        outputs: format!("{} walks finished; {}", walks.len(), out.outputs_in()),
    }
    .into()
}

/// The learned side of Figures 19-21: the right leg's commands over one gait period from the
/// middle of the walk (or the last full period before a fall), with the ideal gait beside.
/// Empty when the walk was shorter than one period. With `pretrained` a fourth column holds
/// that CPG's output at the same gait states (the controller before learning).
pub(crate) fn learned_command_figures(
    scenario: &biped_control::Scenario,
    records: &[StepRecord],
    pretrained: Option<&biped_control::cpg::Cpg>,
) -> Result<Vec<(String, Table, PlotSpec)>> {
    let mut figs = Vec::new();
    let g = &scenario.gait;
    let dt = scenario.robot.control_period_s;
    let per_period = (g.period_s / dt).round() as usize;
    if records.len() < per_period + 1 {
        return Ok(figs);
    }
    let mid = records.len() / 2;
    // Start at a phase-0 period boundary at or before the middle.
    let mut start = mid.saturating_sub(per_period);
    while start > 0 && records[start].ctx.phase > dt / g.period_s {
        start -= 1;
    }
    let span = &records[start..(start + per_period).min(records.len())];
    for (number, kind) in [
        (19, JointKind::Hip),
        (20, JointKind::Knee),
        (21, JointKind::Ankle),
    ] {
        let name = kind.name();
        let j = joint_index(Leg::Right, kind);
        let mut columns = vec![
            "t_s".to_string(),
            format!("ideal_{name}_rad"),
            format!("learned_{name}_rad"),
            format!("learned_cpg_{name}_rad"),
        ];
        if pretrained.is_some() {
            columns.push(format!("pretrained_cpg_{name}_rad"));
        }
        let mut table = Table::new(columns, Vec::new())?;
        for r in span {
            let ideal = biped_control::gait::ideal_joints(
                &scenario.robot,
                r.ctx.phase,
                r.ctx.step_length_m,
                g.step_height_m,
            )?;
            let mut row = vec![
                r.ctx.time_s - span[0].ctx.time_s,
                ideal[j],
                r.targets_rad[j],
                r.ctx.cpg_rad[j],
            ];
            if let Some(cpg) = pretrained {
                row.push(cpg.peek(r.ctx.phase, r.ctx.period_s, r.ctx.step_length_m)?[j]);
            }
            table.push_row(row)?;
        }
        let spec = PlotSpec::new(
            format!("Figure {number}: ideal vs learned commands, right {name}"),
            "t (s)",
            vec![Panel::new(format!("{name} (rad)"))],
        );
        figs.push((format!("fig{number}"), table, spec));
    }
    Ok(figs)
}
