//! `biped figures`: every figure of Benbrahim & Franklin (1997) that plots data,
//! from one scenario and one seed, into one directory, with an `index.md` that puts each
//! picture beside the paper's caption and what the paper says it shows, then what ours shows
//! in numbers computed from this run's tables.
//!
//! The stages are the project's own commands, run in this process on the same objects:
//! - the algorithm figures need no run: 11 (section 4.1's ideal foot positions), 25-27
//!   (SSR, eqs. 9-13, and the CMAC example of section 7.1);
//! - pre-training (section 4.1, `biped pretrain`), whose CPG is the "pre-trained" curve of
//!   Figures 19-21;
//! - learning in simulation (section 4.2, `biped learn --sim`): Figures 13 and 24;
//! - the frozen evaluation walk (learning off, sigma 0, `biped eval`): Figures 15-23, and our
//!   Figure 28 beside them (the frozen walk's posture on a +2 degree slope, with and, for a
//!   controller with foot placement, without its feedback);
//! - the hardware phase (section 4.3, `biped learn --hw`) on the emulated robot of
//!   `scenarios/hardware.json` (`biped emulate`), here in this process: `SerialRobot` speaks
//!   the wire protocol to an `Emulator` through `biped_hw::EmulatorLink` instead of a pty,
//!   operator dead time on every restart included: Figure 14. Its CSV has the bytes of
//!   `learn --hw PORT --from <the learn --sim checkpoint> --auto-reset --no-pacing` against
//!   `biped emulate --seed <seed>` over a pty (`tests/figures.rs` checks this).
//!
//! `--only` runs just the stages its figures need. Figure 12 is a block diagram (the posture
//! CMAC's teaching architecture), not data, so there is none. Every random draw comes from
//! the seed, and nothing reads the wall clock, so the same seed gives the same CSV bytes.

use super::shared::{pretrain_in_sim, scenario_and_seed};
use crate::cli::FiguresArgs;
use crate::output::OutDir;
use anyhow::{bail, Result};
use biped_control::checkpoint::{Checkpoint, Stage};
use biped_control::learning::Progress;
use biped_control::scenario::PretrainScope;
use biped_control::{Controller, Scenario};
use biped_eval::columns::{column, max, mean, min};
use biped_eval::{
    checkpoint_controller, checkpoint_schedule, learned_command_figures, learning_figures,
    slope_posture_figure, walk_recorded, weight_n, RecordingSim, PLOT_WINDOW_S, SLOPE_FIGURE_DEG,
};
use biped_hw::{Emulator, EmulatorLink, EmulatorOptions, SerialOptions, SerialRobot};
use biped_report::{PlotSpec, Table};
use biped_robot::Stoppable;
use biped_run::RunBuilder;
use biped_sim::Simulator;
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

/// The paper's figures that plot data: 11 and 13-27.
pub const DATA_FIGURES: [u32; 16] = [
    11, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27,
];

/// Our figure beside the paper's, numbered after them: 28, the frozen walk's posture on a +2
/// degree slope, with and (for a controller with foot placement) without its feedback.
pub const SLOPE_FIGURE: u32 = 28;

/// The paper's caption of each figure, and what its text says the figure shows (short
/// quotations of Benbrahim & Franklin 1997).
fn paper_words(n: u32) -> (&'static str, &'static str) {
    match n {
        11 => ("Pre-training foot positions", "\"desired foot positions where T is the walking period, S is the step length and H is the step height\" (section 4.1)."),
        13 => ("CPG learning curve", "\"the average successful walking time of the simulated biped. The walker learns to walk after 5 hours approximately\"; the experiment stops after an 80 s walk."),
        14 => ("Extra learning curve", "the hardware biped \"learns after approximately 3 hours of walking time. The dead time caused by failure adds about 3 more hours\"."),
        15 => ("Real foot positions: x_r, y_r", "the right foot on the hardware, \"similar to the pre-training foot positions shown in Figure 11\"; \"the x foot trajectory averages are less than zero\" (the feet lag behind: the robot leans to push the cart)."),
        16 => ("Real foot positions: x_l, y_l", "the left foot, as Figure 15: x averages below zero."),
        17 => ("Real foot positions: x_r, x_l", "\"the biped moves the legs forward much faster than backwards\" (the rising part of x is the shorter)."),
        18 => ("Real foot positions: y_r, y_l", "the two feet's heights \"do not have the same magnitude because the biped is not perfectly symmetrical\" (and the cart's bars bend)."),
        19 => ("Ideal vs CPG joint positions: hip", "\"the learned trajectory is much smoother than the ideal one\"."),
        20 => ("Ideal vs CPG joint positions: knees", "\"the knee joint command becomes positive during the support phase\", locking the knee against its stop."),
        21 => ("Ideal vs CPG joint positions: ankles", "the foot stays flat \"while exerting slight pressures to attenuate posture perturbations\", changing smoothly."),
        22 => ("Body height", "over an 18 s walk the height \"is not constant because the supporting knee is constantly locked\"; a slow start while the step-length command ramps up, \"about 2 seconds\"."),
        23 => ("Body posture", "over an 18 s walk \"the posture is slightly negative\" (leaning forward); the -pi/20 line is where the posture controller intervenes."),
        24 => ("Posture constraint intervention frequency", "before the CPG has learned, the posture controller \"intervenes almost 100% of the time\"; after, \"only about 15% of the time\"."),
        25 => ("Self Scaling Reinforcement", "SSR against r for a large, medium and small rmax - rmin: \"epsilon increases as rmax-rmin decreases\" and the function becomes more linear."),
        26 => ("SSR convergence", "\"the expected behaviour of rmax and rmin as the system learns\": they converge towards each other."),
        SLOPE_FIGURE => ("Posture on a +2 degree slope", "no such figure: the paper's robot walked level ground. Section 4.3 says a posture controller that never intervenes \"would mean that an open loop solution to biped dynamic walking has been found, which is very unlikely\"; a slope is where an open-loop walk shows."),
        27 => ("CMAC neural network input/output representation", "(b): the output of a three-layer CMAC \"where a0,3=a1,2=a2,2=1 and the rest of the weights are equal to zero\": learning at x2 generalises to its neighbours."),
        _ => ("", ""),
    }
}

/// One figure made: its number, table, plot, how much of x the plot shows, and what our
/// data shows, in numbers, for `index.md`.
struct Made {
    number: u32,
    table: Table,
    spec: PlotSpec,
    x_max: f64,
    ours: String,
}

impl Made {
    fn new(number: u32, table: Table, mut spec: PlotSpec, ours: String) -> Made {
        // The paper's number and caption head every plot (short enough to fit its width);
        // what ours is, in detail, is in index.md.
        let (caption, _) = paper_words(number);
        let label = match number {
            13 => "ours, simulator",
            14 => "ours, emulated robot",
            15..=18 | 22 | 23 => "ours, simulated, first 18 s",
            19..=21 => "ours, simulated walk",
            27 => "(b), ours",
            SLOPE_FIGURE => "ours, not in the paper; simulated, frozen",
            _ => "ours",
        };
        spec.title = format!("Figure {number}: {caption} ({label})");
        Made {
            number,
            table,
            spec,
            x_max: f64::INFINITY,
            ours,
        }
    }
}

/// The figure numbers asked for, checked, in order and without repeats.
fn wanted(only: &Option<Vec<u32>>) -> Result<Vec<u32>> {
    let Some(list) = only else {
        let mut all = DATA_FIGURES.to_vec();
        all.push(SLOPE_FIGURE);
        return Ok(all);
    };
    for &n in list {
        if n == 12 {
            bail!("--only: Figure 12 is a block diagram (the posture CMAC's teaching architecture), not data, so there is no figure 12 to make; the figures are 11 and 13-27");
        }
        if !DATA_FIGURES.contains(&n) && n != SLOPE_FIGURE {
            bail!("--only: the paper has no data figure {n}; the figures are 11 and 13-27, and ours beside them, {SLOPE_FIGURE}");
        }
    }
    let mut list = list.clone();
    list.sort_unstable();
    list.dedup();
    if list.is_empty() {
        bail!("--only: give at least one figure number (11, 13-27, {SLOPE_FIGURE})");
    }
    Ok(list)
}

/// `biped figures`.
pub fn run(args: FiguresArgs, quiet: bool) -> Result<ExitCode> {
    let wanted = wanted(&args.only)?;
    let (mut scenario, seed) = scenario_and_seed(&args.common)?;
    args.start.apply(&mut scenario);
    let out = super::shared::prepare_run_dir(&args.common, "figures", &scenario, seed, &[])?;
    let want = |range: &[u32]| wanted.iter().any(|n| range.contains(n));
    let need_eval = want(&[15, 16, 17, 18, 19, 20, 21, 22, 23, SLOPE_FIGURE]);
    let need_hw = want(&[14]);
    let need_learn = need_eval || need_hw || want(&[13, 24]);
    let mut names = vec!["algorithm figures (11, 25-27)"];
    if need_learn {
        names.extend(["pre-training", "learning in simulation"]);
    }
    if need_eval {
        names.push("evaluation walk");
    }
    if need_hw {
        names.push("hardware phase on the emulated robot");
    }
    let pb = crate::progress::bar(
        names.len() as u64,
        "figures [{bar:20}] {pos}/{len} {msg} {elapsed}",
        quiet,
    );
    let started = Instant::now();
    let mut stages = Stages {
        out: &out,
        wanted: &wanted,
        pb,
        stage: 0,
        made: Vec::new(),
        timings: Vec::new(),
    };
    let t = stages.begin(names[0])?;
    for m in algorithm_figures(&scenario, seed)? {
        stages.keep(m)?;
    }
    stages.timings.push((names[0], t.elapsed().as_secs_f64()));
    if need_learn {
        // However deep a signal stopped it, the message says what was saved, as every
        // command's does.
        learning_stages(&mut stages, &scenario, seed, need_eval, need_hw).map_err(|e| {
            if crate::exit::code_for(&e) == crate::exit::INTERRUPTED {
                interrupted(&out)
            } else {
                e
            }
        })?;
    }
    stages.pb.set_position(names.len() as u64);
    stages.pb.finish_and_clear();
    let Stages {
        mut made, timings, ..
    } = stages;
    made.sort_by_key(|m| m.number);
    // Figures 19-21 take one gait period from the middle of the walk: a walk that fell
    // sooner has none to give.
    let missing: Vec<u32> = wanted
        .iter()
        .copied()
        .filter(|n| !made.iter().any(|m| m.number == *n))
        .collect();
    if !missing.is_empty() {
        eprintln!(
            "warning: no figure {missing:?}: the evaluation walk fell before one full gait period"
        );
    }
    let wall = started.elapsed().as_secs_f64();
    write_index(&out, &scenario, seed, &made, &missing, &timings, wall)?;
    eprintln!(
        "{} figures written in {wall:.1} s; {}",
        made.len(),
        out.outputs_in()
    );
    Ok(ExitCode::SUCCESS)
}

/// The run's stages as they go: the progress bar, the figures kept so far (those `--only`
/// asked for, each written when it is made) and how long each stage took.
struct Stages<'a> {
    out: &'a OutDir,
    wanted: &'a [u32],
    pb: indicatif::ProgressBar,
    stage: u64,
    made: Vec<Made>,
    timings: Vec<(&'static str, f64)>,
}

impl Stages<'_> {
    /// Start the stage `what` (unless a signal asked to stop): when it started.
    fn begin(&mut self, what: &str) -> Result<Instant> {
        if crate::signal::stop_requested() {
            return Err(interrupted(self.out));
        }
        self.pb.set_position(self.stage);
        self.pb.set_message(what.to_string());
        self.stage += 1;
        Ok(Instant::now())
    }

    /// Write and keep `m` if it was asked for.
    fn keep(&mut self, m: Made) -> Result<()> {
        if self.wanted.contains(&m.number) {
            self.out
                .figure_window(&format!("fig{}", m.number), &m.table, &m.spec, m.x_max)?;
            self.made.push(m);
        }
        Ok(())
    }
}

/// The stages after the algorithm figures: pre-training, learning in simulation (Figures 13
/// and 24), and, if asked for, the evaluation walk (15-23) and the hardware phase on the
/// emulated robot (14).
fn learning_stages(
    run: &mut Stages,
    scenario: &Scenario,
    seed: u64,
    need_eval: bool,
    need_hw: bool,
) -> Result<()> {
    let t = run.begin("pre-training")?;
    let (pretrained, _) = pretrain_in_sim(scenario, seed, true)?;
    run.timings
        .push(("pre-training", t.elapsed().as_secs_f64()));

    let t = run.begin("learning in simulation")?;
    let (learned, progress) = learn_in_sim(scenario, seed, &pretrained, &run.pb)?;
    let n_avg = scenario.learning.average_episodes;
    let [(_, curve, curve_spec), (_, posture, posture_spec)] =
        learning_figures(&progress, n_avg, false)?;
    let ours = fig13_ours(&curve, &progress, scenario);
    run.keep(Made::new(13, curve, curve_spec, ours))?;
    let ours = fig24_ours(&posture)?;
    run.keep(Made::new(24, posture, posture_spec, ours))?;
    run.timings
        .push(("learning in simulation", t.elapsed().as_secs_f64()));

    if need_eval {
        let t = run.begin("evaluation walk")?;
        let (made, frozen_fp) = walk_figures(&learned, &pretrained)?;
        for m in made {
            run.keep(m)?;
        }
        // Figure 24's entry also says what foot placement does once learning is off.
        if let (Some(words), Some(m)) = (frozen_fp, run.made.iter_mut().find(|m| m.number == 24)) {
            m.ours.push_str(&words);
        }
        if run.wanted.contains(&SLOPE_FIGURE) {
            run.keep(slope_figure(&learned)?)?;
        }
        run.timings
            .push(("evaluation walk", t.elapsed().as_secs_f64()));
    }
    if need_hw {
        let t = run.begin("hardware phase on the emulated robot")?;
        let (curve, spec, p) = hardware_phase(&learned, seed, &run.pb)?;
        let ours = fig14_ours(&curve, &p, scenario);
        run.keep(Made::new(14, curve, spec, ours))?;
        run.timings
            .push(("hardware phase", t.elapsed().as_secs_f64()));
    }
    Ok(())
}

fn interrupted(out: &OutDir) -> anyhow::Error {
    crate::exit::Interrupted {
        outputs: format!(
            "the figures of the finished stages are written (no index.md); {}",
            out.outputs_in()
        ),
    }
    .into()
}

/// Figures 11 and 25-27, which need no learning run.
fn algorithm_figures(scenario: &Scenario, seed: u64) -> Result<Vec<Made>> {
    Ok(biped_eval::algorithms::algorithm_figures(scenario, seed)?
        .into_iter()
        .map(|f| Made::new(f.number, f.table, f.spec, f.words))
        .collect())
}

/// Learning in simulation from the pre-trained checkpoint, as `biped learn --sim` runs it
/// (the same simulator, worlds and stopping rule): the learned checkpoint and the progress.
fn learn_in_sim(
    scenario: &Scenario,
    seed: u64,
    pretrained: &Checkpoint,
    pb: &indicatif::ProgressBar,
) -> Result<(Checkpoint, Progress)> {
    let mut run = RunBuilder::new(scenario, seed, pretrained)
        .stop_flag(crate::signal::flag())
        .build_in_sim()?;
    let max_s = scenario.learning.max_sim_hours * 3600.0;
    let n_avg = scenario.learning.average_episodes;
    let result = run.learn(max_s, &mut |p, _| {
        pb.set_message(format!(
            "learning in simulation: {:.3} sim h, {} episodes, average walk {:.1} s",
            p.walking_s / 3600.0,
            p.episodes,
            p.average_walk_s(n_avg)
        ));
        Ok(crate::signal::learning_flow())
    });
    if crate::signal::stop_requested() {
        return Err(crate::exit::Interrupted {
            outputs: "stopped while learning in simulation".into(),
        }
        .into());
    }
    result?;
    let learned = run.checkpoint(Stage::LearnedSim);
    let progress = run.progress().clone();
    Ok((learned, progress))
}

/// The frozen walk of the learned controller, as `biped eval --duration <target walk>`
/// walks it first: Figures 15-18 and 22-23 as `eval` draws them, and 19-21 with the
/// pre-trained CPG beside the learned commands.
/// With foot placement on, also what it did in that frozen walk, in words for Figure 24.
fn walk_figures(
    learned: &Checkpoint,
    pretrained: &Checkpoint,
) -> Result<(Vec<Made>, Option<String>)> {
    let scenario = &learned.scenario;
    let seed = learned.seed;
    let duration_s = scenario.learning.target_walk_s;
    let mut controller = checkpoint_controller(learned, false)?;
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)?;
    let mut robot = Stoppable::new(RecordingSim::new(sim, usize::MAX), crate::signal::flag());
    let schedule = checkpoint_schedule(learned, duration_s);
    let (summary, records) =
        walk_recorded(&mut robot, &mut controller, &schedule, seed, &mut || {})?;
    let gait = robot.inner().gait(weight_n(scenario), summary.walk_s);
    let walk = format!(
        "our frozen walk (simulated, learning off, sigma 0) {} after {:.1} s: {} steps of {:.3} m, period {:.2} s, highest step {:.3} m (the paper's hardware: about 0.10 m, 1.2 s, 0.03 m)",
        if summary.failure.is_some() { "fell" } else { "ended" },
        summary.walk_s,
        gait.steps,
        gait.step_length_m,
        gait.period_s,
        gait.max_step_height_m
    );
    let mut made = Vec::new();
    for f in biped_eval::walk_figures(learned, &records)? {
        let number: u32 = f.name.trim_start_matches("fig").parse()?;
        let ours = walk_words(number, &f.table, &walk, schedule.ramp_s, scenario);
        let mut m = Made::new(number, f.table, f.spec, ours);
        m.x_max = PLOT_WINDOW_S;
        made.push(m);
    }
    let mut cpg = Controller::new(&pretrained.scenario, pretrained.seed)?;
    cpg.load(&pretrained.controller)?;
    for (name, table, spec) in learned_command_figures(scenario, &records, Some(cpg.cpg()))? {
        let number: u32 = name.trim_start_matches("fig").parse()?;
        let ours = command_words(number, &table);
        made.push(Made::new(number, table, spec, ours));
    }
    let periods = summary.control_periods.max(1) as f64;
    let frozen_fp = scenario.foot_placement.enabled.then(|| {
        format!(
            " In the frozen walk of Figures 15-23 (learning off, {:.1} s) it changed the step length by 5 mm or more in {:.0} % of the control periods, by {:.1} mm on average.",
            summary.walk_s,
            100.0 * summary.foot_placement_periods as f64 / periods,
            1000.0 * summary.foot_placement_abs_sum_m / periods
        )
    });
    Ok((made, frozen_fp))
}

/// Our Figure 28: the learned controller's frozen walk on a +2 degree slope, with and (if it
/// has foot placement) without its feedback, as `biped eval --slope-deg 2` walks it.
fn slope_figure(learned: &Checkpoint) -> Result<Made> {
    let (table, spec, walks) = slope_posture_figure(
        learned,
        SLOPE_FIGURE_DEG,
        learned.seed,
        crate::signal::flag(),
    )?;
    if crate::signal::stop_requested() {
        return Err(crate::exit::Interrupted {
            outputs: "stopped during the slope walks".into(),
        }
        .into());
    }
    let said: Vec<String> = walks
        .iter()
        .map(|(column, s)| {
            format!(
                "`{column}` {} after {:.1} s",
                if s.failure.is_some() { "fell" } else { "ended" },
                s.walk_s
            )
        })
        .collect();
    let mut ours = format!(
        "the learned controller, frozen, walking uphill on {SLOPE_FIGURE_DEG:+} degrees (the robustness grid's slope case; `biped eval --slope-deg {SLOPE_FIGURE_DEG}`): {}.",
        said.join(", ")
    );
    if walks.len() == 1 {
        ours.push_str(" This controller has no feedback inside the posture band (the paper's architecture); `scenarios/foot-placement.json` adds it and this figure then shows the walk without it beside.");
    }
    Ok(Made::new(SLOPE_FIGURE, table, spec, ours))
}

/// What our Figure `number` (15-18, 22 or 23) shows, from its table `t`: `walk` says how the
/// frozen walk went, `ramp_s` is the step-length ramp its statistics start after.
fn walk_words(number: u32, t: &Table, walk: &str, ramp_s: f64, scenario: &Scenario) -> String {
    // Statistics after the step-length ramp, where the walk is at its commanded step.
    let after = |t: &Table, name: &str| -> Vec<f64> {
        let x = column(t, name);
        t.rows
            .iter()
            .zip(x)
            .filter(|(r, _)| r[0] >= ramp_s)
            .map(|(_, v)| v)
            .collect()
    };
    match number {
        15 | 16 => {
            let side = if number == 15 { "right" } else { "left" };
            let x = after(t, &format!("{side}_x_m"));
            let y = after(t, &format!("{side}_y_m"));
            format!(
                "{walk}. After the {ramp_s:.1} s ramp the {side} foot's x averages {:+.4} m ({}) and swings {:.3} to {:+.3} m; its y peaks at {:.3} m.",
                mean(&x),
                if mean(&x) < 0.0 { "below zero: it trails the hip, as the paper's" } else { "above zero: unlike the paper's, it does not trail the hip" },
                min(&x),
                max(&x),
                max(&y)
            )
        }
        17 => {
            let x = after(t, "right_x_m");
            let d: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
            let rising = d.iter().filter(|v| **v > 0.0).count() as f64 / d.len().max(1) as f64;
            let fwd = mean(&d.iter().copied().filter(|v| *v > 0.0).collect::<Vec<_>>());
            let back = -mean(&d.iter().copied().filter(|v| *v < 0.0).collect::<Vec<_>>());
            let dt = scenario.robot.control_period_s;
            format!(
                "the right foot's x rises (the foot moves forward) {:.0} % of the time and falls {:.0} %; mean speeds {:.3} m/s forward, {:.3} m/s back ({}).",
                100.0 * rising,
                100.0 * (1.0 - rising),
                fwd / dt,
                back / dt,
                if fwd > back { "forward faster, as the paper's" } else { "not faster forward, unlike the paper's" }
            )
        }
        18 => {
            let (r, l) = (after(t, "right_y_m"), after(t, "left_y_m"));
            format!(
                "the highest step of the right foot is {:.4} m, of the left {:.4} m: a {:.0} % difference from a robot whose legs are the same (the simulated robot is symmetric).",
                max(&r),
                max(&l),
                100.0 * (max(&r) - max(&l)).abs() / max(&r).max(max(&l)).max(1e-9)
            )
        }
        22 => {
            let h = after(t, "body_height_m");
            format!(
                "after the {ramp_s:.1} s step-length ramp the hip height averages {:.4} m and varies between {:.4} and {:.4} m ({:.1} mm peak to peak).",
                mean(&h),
                min(&h),
                max(&h),
                1000.0 * (max(&h) - min(&h))
            )
        }
        23 => {
            let p = column(t, "posture_rad");
            let th = scenario.posture.threshold_rad;
            let below = p.iter().filter(|v| **v < -th).count() as f64 / p.len().max(1) as f64;
            format!(
                "the posture averages {:+.4} rad ({}), between {:+.3} and {:+.3} rad; {:.1} % of the control periods are below the -pi/20 = {:.3} rad threshold.",
                mean(&p),
                if mean(&p) < 0.0 { "leaning forward, as the paper's" } else { "leaning back, unlike the paper's" },
                min(&p),
                max(&p),
                100.0 * below,
                -th
            )
        }
        _ => String::new(),
    }
}

/// What our Figure `number` (19-21) shows, from its table: the learned command of one joint
/// over one gait period beside the ideal gait and the pre-trained CPG.
fn command_words(number: u32, table: &Table) -> String {
    let joint = table.columns[1]
        .trim_start_matches("ideal_")
        .trim_end_matches("_rad")
        .to_string();
    let ideal = column(table, &format!("ideal_{joint}_rad"));
    let learned = column(table, &format!("learned_{joint}_rad"));
    let pre = column(table, &format!("pretrained_cpg_{joint}_rad"));
    // Total variation over the period: how much a trajectory moves, steps included.
    let tv = |v: &[f64]| v.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
    let largest_step = |v: &[f64]| {
        v.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
    };
    let rms = (ideal
        .iter()
        .zip(&learned)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / ideal.len().max(1) as f64)
        .sqrt();
    match number {
        19 => format!(
            "over one period from the middle of the walk the learned hip command's largest change between control periods is {:.4} rad (the ideal's {:.4} rad), its total movement {:.3} rad (the ideal's {:.3}); RMS from the ideal {:.4} rad. The pre-trained CPG is drawn too.",
            largest_step(&learned),
            largest_step(&ideal),
            tv(&learned),
            tv(&ideal),
            rms
        ),
        20 => {
            let positive = learned.iter().filter(|v| **v > 0.0).count();
            format!(
                "the learned knee command's largest value is {:+.3} rad (the ideal's {:+.3}); it is positive in {} of {} control periods; RMS from the ideal {:.4} rad.",
                max(&learned),
                max(&ideal),
                positive,
                learned.len(),
                rms
            )
        }
        _ => format!(
            "the learned ankle command spans {:.3} rad over the period (the ideal {:.3}, the pre-trained CPG {:.3}); RMS from the ideal {:.4} rad.",
            max(&learned) - min(&learned),
            max(&ideal) - min(&ideal),
            max(&pre) - min(&pre),
            rms
        ),
    }
}

/// The hardware phase on the emulated robot, as `biped learn --hw PORT --from <learned>
/// --auto-reset --no-pacing` runs it against `biped emulate --seed <seed>`, in this process:
/// Figure 14's table and plot, and the progress.
fn hardware_phase(
    learned: &Checkpoint,
    seed: u64,
    pb: &indicatif::ProgressBar,
) -> Result<(Table, PlotSpec, Progress)> {
    let scenario = learned.scenario.for_hardware_phase();
    let robot_scenario = Scenario::hardware();
    let emulator = Emulator::with_options(
        robot_scenario.robot.clone(),
        robot_scenario.sim.clone(),
        seed,
        EmulatorOptions::default(),
    )?;
    let options = SerialOptions {
        stop: Some(crate::signal::flag()),
        ..SerialOptions::emulator()
    };
    let robot = SerialRobot::connect(
        Box::new(EmulatorLink::new(emulator)),
        scenario.robot.clone(),
        options,
    )?;
    let mut run = RunBuilder::new(&scenario, seed, learned)
        .progress(Progress::default())
        .build_on(robot)?;
    let max_s = scenario.learning.max_sim_hours * 3600.0;
    let n_avg = scenario.learning.average_episodes;
    let result = run.learn(max_s, &mut |p, _| {
        pb.set_message(format!(
            "hardware phase: {:.3} h walking, {:.3} h dead, {} episodes",
            p.walking_s / 3600.0,
            p.dead_s / 3600.0,
            p.episodes
        ));
        Ok(crate::signal::learning_flow())
    });
    // Torque off first, whatever happened, as `learn --hw` does.
    let stopped = run.robot_mut().emergency_stop();
    if crate::signal::stop_requested() {
        return Err(crate::exit::Interrupted {
            outputs: "torque off; stopped in the hardware phase".into(),
        }
        .into());
    }
    result?;
    stopped?;
    let progress = run.progress().clone();
    let [(_, curve, spec), _] = learning_figures(&progress, n_avg, true)?;
    Ok((curve, spec, progress))
}

fn fig13_ours(curve: &Table, p: &Progress, scenario: &Scenario) -> String {
    let avg = column(curve, "average_walk_s");
    let n = scenario.learning.average_episodes;
    let learned = match p.walking_s_to_learn {
        Some(s) => format!(
            "learned (a {:.0} s walk, confirmed with learning off) after {:.3} simulated hours",
            scenario.learning.target_walk_s,
            s / 3600.0
        ),
        None => format!(
            "did not learn within {:.2} simulated hours",
            p.walking_s / 3600.0
        ),
    };
    // The paper's curve starts from the CPG alone (section 4.3); say where ours started when
    // it is not the default, every phase of section 4.1.
    let start = match scenario.pretrain.scope {
        PretrainScope::All => "",
        PretrainScope::Cpg => {
            "from the CPG alone pre-trained (`pretrain.scope` = cpg, the paper's start): "
        }
        PretrainScope::Nothing => "from nothing pre-trained (`pretrain.scope` = none): ",
    };
    format!(
        "{start}{learned}, in {} episodes; the average walk of the last {n} episodes goes from {:.1} s to {:.1} s, the longest walk is {:.1} s.",
        p.episodes,
        avg.first().copied().unwrap_or(0.0),
        avg.last().copied().unwrap_or(0.0),
        p.longest_walk_s
    )
}

fn fig14_ours(curve: &Table, p: &Progress, scenario: &Scenario) -> String {
    let avg = column(curve, "average_walk_s");
    format!(
        "on the emulated robot of scenarios/hardware.json the sim-learned controller {}: {:.3} h of walking and {:.3} h of dead time (restarts), {} episodes; the average walk goes from {:.1} s to {:.1} s.",
        if p.learned {
            format!("learned again (a {:.0} s walk)", scenario.learning.target_walk_s)
        } else {
            format!(
                "did not learn within the {:.2} h of walking `learn --hw` allows by default (learning.max_sim_hours)",
                scenario.learning.max_sim_hours
            )
        },
        p.walking_s / 3600.0,
        p.dead_s / 3600.0,
        p.episodes,
        avg.first().copied().unwrap_or(0.0),
        avg.last().copied().unwrap_or(0.0)
    )
}

fn fig24_ours(posture: &Table) -> Result<String> {
    let f = column(posture, "posture_intervention_fraction");
    let Some((first, last)) = f.first().zip(f.last()) else {
        bail!("Figure 24: the learning run had no episodes");
    };
    let mut words = format!(
        "the posture guardian intervenes in {:.0} % of the control periods at the start (the average over the first episodes) and {:.0} % at the end; at most {:.0} %.",
        100.0 * first,
        100.0 * last,
        100.0 * max(&f)
    );
    // With foot placement on (a controller beyond the paper's), what it does inside the band.
    if posture
        .column_index("episode_foot_placement_fraction")
        .is_some()
    {
        let share = column(posture, "episode_foot_placement_fraction");
        let size = column(posture, "episode_foot_placement_mean_abs_change_m");
        if let (Some(s), Some(m)) = (share.last(), size.last()) {
            write!(
                words,
                " Foot placement (not the paper's) changed the CPG's step length by 5 mm or more in {:.0} % of the last episode's control periods, by {:.1} mm on average.",
                100.0 * s,
                1000.0 * m
            )?;
        }
    }
    Ok(words)
}

/// `index.md`: each figure beside the paper's caption and words, then ours; the command,
/// the versions and the wall time of each stage.
fn write_index(
    out: &OutDir,
    scenario: &Scenario,
    seed: u64,
    made: &[Made],
    missing: &[u32],
    timings: &[(&str, f64)],
    wall_s: f64,
) -> Result<()> {
    let mut s = String::new();
    let command: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--quiet" && a != "-q")
        .collect();
    writeln!(s, "# The paper's figures, regenerated\n")?;
    writeln!(
        s,
        "Benbrahim & Franklin (1997), \"Biped dynamic walking using reinforcement learning\": \
         each figure of the paper that plots data, beside the paper's caption and what its \
         text says the figure shows, then what ours shows, in numbers computed from this \
         run. Scenario `{}`, seed {seed}. The CSV beside each picture has every row (the \
         walk figures' pictures show the first {PLOT_WINDOW_S} s).\n",
        scenario.name
    )?;
    writeln!(
        s,
        "Figure 12 is not here: it is a block diagram (\"Posture CMAC pre-training\", the \
         teaching architecture of the posture CMAC), not data. Figures 15-18 are the \
         paper's hardware walk; ours come from the simulated frozen walk (learning off, \
         sigma 0) after learning in simulation. Figure 14 comes from the hardware phase \
         (section 4.3) on the emulated robot of `scenarios/hardware.json` (masses, motors \
         and cart off from the learner's model, backlash, noise, latency, 30 s +- 50 % of \
         operator dead time per restart), driven in this process over the wire protocol \
         (`biped_hw::EmulatorLink`, no pty), starting from the controller learned in \
         simulation: the run `biped learn --hw PORT --from <learned checkpoint> \
         --auto-reset --no-pacing` makes against `biped emulate --seed {seed}`, whose \
         fig14.csv has the same bytes (`tests/figures.rs` checks that on a short run). \
         Figures 13, 15-18 and 22-24 have the bytes of `biped learn --sim` and of `biped \
         eval --checkpoint <its checkpoint>` with the same seed; Figures 19-21 add the \
         pre-trained CPG's column to eval's. Figure 28 is ours, not the paper's: the frozen \
         walk's posture on a +2 degree slope (`biped eval --slope-deg 2`).\n"
    )?;
    if !missing.is_empty() {
        writeln!(
            s,
            "Not made in this run: figures {missing:?} (the evaluation walk fell before one \
             full gait period, so there were no learned commands of a period to draw).\n"
        )?;
    }
    for m in made {
        let (caption, says) = paper_words(m.number);
        writeln!(s, "## Figure {}: {caption}\n", m.number)?;
        writeln!(
            s,
            "![Figure {n}](fig{n}.png)\n\n[fig{n}.csv](fig{n}.csv)\n",
            n = m.number
        )?;
        writeln!(s, "- **The paper**: {says}")?;
        writeln!(s, "- **Ours**: {}\n", m.ours)?;
    }
    writeln!(s, "## How this was made\n")?;
    writeln!(s, "```sh\nbiped {}\n```\n", command.join(" "))?;
    writeln!(
        s,
        "biped {} ({} build). Wall time {wall_s:.1} s: {}.",
        env!("CARGO_PKG_VERSION"),
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        timings
            .iter()
            .map(|(what, t)| format!("{what} {t:.1} s"))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    out.write("index.md", s.as_bytes())?;
    Ok(())
}
