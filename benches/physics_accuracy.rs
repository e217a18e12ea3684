//! The physics step's accuracy benchmark: a learned controller, frozen, walks
//! the 80 s target walk at the default physics step (2 ms) and at finer ones down to a 0.25 ms
//! reference, and the walk's gait, contact forces and energy are compared against the
//! reference's. Figures in results/BENCHMARKS.md ("Accuracy of the 2 ms step").
//!
//! ```sh
//! cargo bench --bench physics_accuracy
//! BIPED_ACCURACY_CHECKPOINT=path/checkpoint.json BIPED_ACCURACY_WALKS=5 cargo bench --bench physics_accuracy
//! BIPED_ACCURACY_SOLVER=1x10 cargo bench --bench physics_accuracy
//! ```
//!
//! `BIPED_ACCURACY_SOLVER=SxP` walks the steps compared with rapier at `S` substeps of `P`
//! Gauss-Seidel passes (`sim.solver_iterations`, `sim.solver_pgs_iterations`) instead of the
//! checkpoint scenario's, the reference keeping the scenario's: a candidate solver setting
//! measured against the same reference as the default.
//!
//! A bench target rather than a `biped` command: it is a measurement of the simulator for its
//! developers, not something a user of the robot runs, and `cargo bench` builds and runs it
//! on a fresh clone with nothing else to set up. With no checkpoint given it learns one first
//! with the `biped` binary of the same build (`biped learn --sim`: the embedded default
//! scenario, seed 1, about 15 s), into cargo's scratch directory for benches.
//!
//! Only the physics step changes: the PID loops still run every `robot.pid_period_s` (2 ms,
//! the controller's electronics) and the controller every 10 ms, so the finer steps hold each
//! PID voltage for 2, 4 or 8 physics steps. A long walk is chaotic: two steps part company
//! within seconds, so trajectories are not compared, walk statistics are. To tell a bias of
//! the step from that chaos, each step walks `BIPED_ACCURACY_WALKS` walks (default 3) from
//! the start states `biped eval --episodes N` uses, and the table gives, beside each
//! difference, the walk-to-walk spread of the reference (the standard error of its mean).
//!
//! Forces are the ledger's: the contact impulses of every physics step summed over each 10 ms
//! control period and divided by it, so every step is measured over the same window (a single
//! physics step's force, which `GroundTruth` gives, is a shorter and noisier average at a
//! finer step). Steps are found from these period forces by `biped_sim::gait`.

use biped_control::checkpoint::Checkpoint;
use biped_control::episode::{run_episode, Schedule};
use biped_control::learning::episode_seed;
use biped_control::{Controller, Mode};
use biped_robot::{JointTargets, Readings, Reset, Robot, RobotError, RobotParams};
use biped_sim::gait::measure_gait;
use biped_sim::{GroundTruth, Simulator};
use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

/// The physics steps walked; the last is the reference.
const STEPS_S: [f64; 4] = [0.002, 0.001, 0.0005, 0.00025];
/// The accuracy the issue asks of the default step against the reference.
const TOLERANCE: f64 = 0.02;

/// The simulator, recording after every control period the ground truth with its foot forces
/// replaced by the period's mean (see the module docs).
struct PeriodRecorder {
    sim: Simulator,
    truths: Vec<GroundTruth>,
    last_feet_impulse_n_s: [f64; 2],
    last_time_s: f64,
}

impl PeriodRecorder {
    fn record(&mut self) {
        let mut truth = self.sim.ground_truth();
        let impulse = self.sim.ledger().feet_normal_impulse_n_s;
        let dt = truth.time_s - self.last_time_s;
        for ((force, now), before) in truth
            .foot_normal_force_n
            .iter_mut()
            .zip(impulse)
            .zip(self.last_feet_impulse_n_s)
        {
            *force = if dt > 0.0 { (now - before) / dt } else { 0.0 };
        }
        self.last_feet_impulse_n_s = impulse;
        self.last_time_s = truth.time_s;
        self.truths.push(truth);
    }
}

impl Robot for PeriodRecorder {
    fn params(&self) -> &RobotParams {
        self.sim.params()
    }
    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        let r = self.sim.reset(seed)?;
        self.truths.clear();
        self.last_feet_impulse_n_s = [0.0; 2];
        self.last_time_s = self.sim.time_s();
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

/// The figures compared, in table order: (name, unit).
const QUANTITIES: [(&str, &str); 14] = [
    ("distance", "m"),
    ("mean speed", "m/s"),
    ("steps", ""),
    ("mean step length", "m"),
    ("mean period", "s"),
    ("feet: mean vertical force", "N"),
    ("feet: mean of each stance's peak force", "N"),
    ("feet: largest period force", "N"),
    ("wheels: mean vertical force", "N"),
    ("electrical energy", "J"),
    ("mean electrical power", "W"),
    ("winding heat", "J"),
    ("cost of transport", ""),
    ("foot slip", "m"),
];

/// One walk's figures, in `QUANTITIES` order, and how long it took.
struct Walk {
    values: [f64; QUANTITIES.len()],
    walk_s: f64,
    fell: bool,
    wall_s: f64,
    weight_balance_error: f64,
}

/// `BIPED_ACCURACY_SOLVER`'s substeps and passes, if it is set.
fn candidate_solver() -> Result<Option<(u32, u32)>, String> {
    let Ok(v) = std::env::var("BIPED_ACCURACY_SOLVER") else {
        return Ok(None);
    };
    let parsed = v
        .split_once('x')
        .and_then(|(s, p)| Some((s.parse().ok()?, p.parse().ok()?)));
    match parsed {
        Some(sp) => Ok(Some(sp)),
        None => Err(format!(
            "BIPED_ACCURACY_SOLVER={v}: expected SUBSTEPSxPASSES, e.g. 1x10"
        )),
    }
}

/// One walk at `physics_dt_s`; `solver`, if given, overrides the scenario's substeps and
/// passes.
fn walk(
    checkpoint: &Checkpoint,
    physics_dt_s: f64,
    solver: Option<(u32, u32)>,
    seed: u64,
) -> Result<Walk, String> {
    let mut scenario = checkpoint.scenario.clone();
    scenario.sim.physics_dt_s = physics_dt_s;
    if let Some((substeps, passes)) = solver {
        scenario.sim.solver_iterations = substeps;
        scenario.sim.solver_pgs_iterations = passes;
    }
    scenario
        .validate(&format!("the scenario at a {physics_dt_s} s step"))
        .map_err(|e| e.to_string())?;
    // The checkpoint's controller, as `biped eval` builds it: only the world's step differs.
    let mut controller =
        Controller::new(&checkpoint.scenario, checkpoint.seed).map_err(|e| e.to_string())?;
    controller
        .load(&checkpoint.controller)
        .map_err(|e| e.to_string())?;
    controller.set_mode(Mode::evaluation());
    let duration_s = scenario.learning.target_walk_s;
    let g = &scenario.gait;
    let schedule = Schedule {
        duration_s,
        step_length_m: g.step_length_m,
        period_s: g.period_s,
        ramp_s: g.ramp_s.min(duration_s / 2.0),
    };
    let sim = Simulator::new(scenario.robot.clone(), scenario.sim.clone(), seed)
        .map_err(|e| e.to_string())?;
    let mut robot = PeriodRecorder {
        sim,
        truths: Vec::new(),
        last_feet_impulse_n_s: [0.0; 2],
        last_time_s: 0.0,
    };
    let started = Instant::now();
    let summary = run_episode(&mut robot, &mut controller, &schedule, seed, &mut |_, _| {})
        .map_err(|e| e.to_string())?;
    let wall_s = started.elapsed().as_secs_f64();

    let physics = robot.sim.physics_summary();
    let weight_n = scenario.robot.robot_mass_kg() * scenario.sim.gravity_m_s2;
    let gait = measure_gait(&robot.truths, weight_n, summary.walk_s);
    let ledger = robot.sim.ledger();
    let sim_s = ledger.sim_s;
    // Each stance's peak: the largest period force between a foot's rise above 30 % of the
    // weight and its fall below 5 % (the touch-down thresholds of `biped_sim::gait`).
    let mut stance_peaks = Vec::new();
    let mut largest = 0.0f64;
    for leg in 0..2 {
        let mut peak: Option<f64> = None;
        for t in &robot.truths {
            let f = t.foot_normal_force_n[leg];
            largest = largest.max(f);
            match peak {
                Some(p) if f < 0.05 * weight_n => {
                    stance_peaks.push(p);
                    peak = None;
                }
                Some(p) => peak = Some(p.max(f)),
                None if f > 0.3 * weight_n => peak = Some(f),
                None => {}
            }
        }
    }
    let mean_peak = stance_peaks.iter().sum::<f64>() / stance_peaks.len().max(1) as f64;
    let feet_impulse = ledger.feet_normal_impulse_n_s[0] + ledger.feet_normal_impulse_n_s[1];
    Ok(Walk {
        values: [
            gait.distance_m,
            gait.mean_speed_m_s,
            gait.steps as f64,
            gait.step_length_m,
            gait.period_s,
            feet_impulse / sim_s,
            mean_peak,
            largest,
            ledger.wheels_normal_impulse_n_s / sim_s,
            physics.energy_j,
            physics.mean_electrical_power_w,
            physics.winding_heat_j,
            physics.cost_of_transport.unwrap_or(f64::NAN),
            physics.foot_slip_m,
        ],
        walk_s: summary.walk_s,
        fell: summary.failure.is_some(),
        wall_s,
        weight_balance_error: physics.weight_balance_error.unwrap_or(f64::NAN),
    })
}

/// The checkpoint to walk: `BIPED_ACCURACY_CHECKPOINT`, or one learned now by `biped learn
/// --sim` (embedded default scenario, seed 1) into cargo's scratch directory.
fn checkpoint() -> Result<(PathBuf, Checkpoint), String> {
    let path = match std::env::var_os("BIPED_ACCURACY_CHECKPOINT") {
        Some(p) => PathBuf::from(p),
        None => {
            let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("physics-accuracy-learn");
            eprintln!(
                "learning a controller: biped learn --sim --out {}",
                dir.display()
            );
            let status = Command::new(env!("CARGO_BIN_EXE_biped"))
                .args([
                    "--quiet", "learn", "--sim", "--seed", "1", "--force", "--out",
                ])
                .arg(&dir)
                .status()
                .map_err(|e| format!("cannot run biped: {e}"))?;
            if !status.success() {
                return Err(format!("biped learn --sim did not learn ({status})"));
            }
            dir.join("checkpoint.json")
        }
    };
    let label = path.display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{label}: {e}"))?;
    let checkpoint = Checkpoint::from_json(&label, &text).map_err(|e| e.to_string())?;
    Ok((path, checkpoint))
}

/// A figure with five significant digits, as the table prints it.
fn figure(x: f64) -> String {
    let digits = if x == 0.0 || !x.is_finite() {
        0
    } else {
        (4 - x.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{x:.digits$}")
}

/// The machine's load average over the last minute (Linux), to say how shared it was.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into())
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Standard error of the mean (0 for a single walk).
fn standard_error(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (var / v.len() as f64).sqrt()
}

fn main() -> ExitCode {
    let walks: u64 = std::env::var("BIPED_ACCURACY_WALKS")
        .ok()
        .and_then(|w| w.parse().ok())
        .filter(|&w| w >= 1)
        .unwrap_or(3);
    let (path, checkpoint) = match checkpoint() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!(
        "checkpoint {} (scenario `{}`, seed {}), {walks} walk(s) of {} s at each physics step",
        path.display(),
        checkpoint.scenario.name,
        checkpoint.seed,
        checkpoint.scenario.learning.target_walk_s
    );
    let candidate = match candidate_solver() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let sim = &checkpoint.scenario.sim;
    println!(
        "rapier: {} substeps of {} Gauss-Seidel passes at the reference, {} at the steps compared",
        sim.solver_iterations,
        sim.solver_pgs_iterations,
        match candidate {
            Some((s, p)) => format!("{s} substeps of {p} passes (BIPED_ACCURACY_SOLVER)"),
            None => "the same".to_string(),
        }
    );
    println!("load average before: {}", load_average());
    // runs[step][walk]
    let mut runs: Vec<Vec<Walk>> = Vec::new();
    let mut any_fell = false;
    for (step, &dt) in STEPS_S.iter().enumerate() {
        let solver = candidate.filter(|_| step + 1 < STEPS_S.len());
        let mut at_dt = Vec::new();
        for n in 0..walks {
            let seed = if n == 0 {
                checkpoint.seed
            } else {
                episode_seed(checkpoint.seed, n)
            };
            match walk(&checkpoint, dt, solver, seed) {
                Ok(w) => {
                    println!(
                        "  step {:.2} ms, walk {n} (seed {seed}): {} {:.1} s in {:.2} s of wall time \
                         (real-time factor {:.1}), weight balance error {:.2e}",
                        dt * 1e3,
                        if w.fell { "FELL after" } else { "walked" },
                        w.walk_s,
                        w.wall_s,
                        w.walk_s / w.wall_s,
                        w.weight_balance_error
                    );
                    any_fell |= w.fell;
                    at_dt.push(w);
                }
                Err(e) => {
                    eprintln!("error: step {dt} s: {e}");
                    return ExitCode::FAILURE;
                }
            }
        }
        runs.push(at_dt);
    }

    let column =
        |step: usize, q: usize| -> Vec<f64> { runs[step].iter().map(|w| w.values[q]).collect() };
    let reference = STEPS_S.len() - 1;
    println!();
    print!(
        "| quantity | {:.2} ms (reference) |",
        STEPS_S[reference] * 1e3
    );
    for &dt in &STEPS_S[..reference] {
        print!(" {:.2} ms | difference |", dt * 1e3);
    }
    println!(" reference's standard error |");
    println!("|---{}|---|", "|---".repeat(1 + 2 * reference));
    let mut missed = Vec::new();
    for (q, (name, unit)) in QUANTITIES.iter().enumerate() {
        let r = column(reference, q);
        let rm = mean(&r);
        let label = if unit.is_empty() {
            name.to_string()
        } else {
            format!("{name} ({unit})")
        };
        print!("| {label} | {} |", figure(rm));
        for step in 0..reference {
            let m = mean(&column(step, q));
            let rel = (m - rm) / rm.abs();
            print!(" {} | {:+.2} % |", figure(m), 100.0 * rel);
            // A NaN (no reference figure) counts as missed.
            if step == 0 && (rel.is_nan() || rel.abs() > TOLERANCE) {
                missed.push(format!("{name} ({:+.2} %)", 100.0 * rel));
            }
        }
        println!(" {:.2} % |", 100.0 * standard_error(&r) / rm.abs());
    }
    // Simulated seconds over wall seconds, over all the walks at a step: the whole loop,
    // controller and recording included.
    let rtf = |step: usize| -> f64 {
        let w = &runs[step];
        w.iter().map(|w| w.walk_s).sum::<f64>() / w.iter().map(|w| w.wall_s).sum::<f64>()
    };
    print!("| real-time factor | {:.1} |", rtf(reference));
    for step in 0..reference {
        print!(" {:.1} | |", rtf(step));
    }
    println!(" |");
    println!();
    if missed.is_empty() {
        println!(
            "every quantity at the {:.0} ms step is within {:.0} % of the {:.2} ms reference",
            STEPS_S[0] * 1e3,
            TOLERANCE * 100.0,
            STEPS_S[reference] * 1e3
        );
    } else {
        println!(
            "outside {:.0} % at the {:.0} ms step: {}",
            TOLERANCE * 100.0,
            STEPS_S[0] * 1e3,
            missed.join(", ")
        );
    }
    if any_fell {
        println!("a walk fell: its statistics cover a shorter walk");
    }
    ExitCode::SUCCESS
}
