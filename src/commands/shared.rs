//! Not a command: what several commands share, so that no command module imports another.
//! Reading the scenario and seed a command runs, the world flags, checkpoints and the
//! scenario a checkpoint is run with (`eval` in simulation and on the robot, `learn`,
//! `robustness`), pre-training with progress bars (section 4.1: `pretrain`, `learn`,
//! `figures`), a case of the robustness grid (`robustness`), and writing the learning
//! figures that `biped_eval` builds (Figures 13, 14 and 24 of section 4.3). What a run is
//! and how it learns is `biped_run`'s; the interrupt flag every command hands to the
//! libraries is `crate::signal`'s.

use crate::cli::Common;
use crate::output::OutDir;
use crate::summary::{self, InterruptedPretrainingSummary};
use anyhow::{bail, Context, Result};
use biped_control::checkpoint::Checkpoint;
use biped_control::learning::Progress;
use biped_control::pretrain::PretrainReport;
use biped_control::robustness::{CaseResult, Learned};
use biped_control::{Controller, Scenario};
use std::path::Path;
use std::time::Instant;

/// Load the scenario a command was given (or the embedded default) and pick the seed.
pub fn scenario_and_seed(common: &crate::cli::Common) -> Result<(Scenario, u64)> {
    let scenario = Scenario::load(common.scenario.as_deref())?;
    let seed = common.seed.unwrap_or(scenario.seed);
    Ok((scenario, seed))
}

/// Apply `--push`, `--slope-deg`, `--ground-roughness-m` and `--ankle-encoder-zero-rad` to a
/// scenario and check the result as the scenario's own values are checked: the imperfections'
/// and the world's ranges, and every push inside a run of `duration_s`.
pub fn apply_world(
    scenario: &mut Scenario,
    world: &crate::cli::WorldArgs,
    duration_s: f64,
) -> Result<()> {
    let label =
        "the command line (--push, --slope-deg, --ground-roughness-m, --ankle-encoder-zero-rad)";
    world.apply(&mut scenario.sim);
    let check = biped_robot::Check::new(label).at("sim");
    scenario
        .sim
        .imperfections
        .validate(&check.at("imperfections"))?;
    let check = check.at("world");
    scenario.sim.world.validate(&check)?;
    scenario.sim.world.check_pushes_within(&check, duration_s)?;
    Ok(())
}

/// Load a checkpoint file (a regular file within `biped_robot::input::MAX_CHECKPOINT_BYTES`),
/// every value range-checked, with errors naming it.
pub fn load_checkpoint(path: &Path) -> Result<Checkpoint> {
    Ok(Checkpoint::load(path)?)
}

/// The scenario to run a checkpoint with: its own, or `override_path`'s if given, which must
/// describe the same robot design and build a controller the checkpoint's state loads into
/// (CMACs of the same sizes). `checkpoint_path` names the checkpoint in errors.
pub fn scenario_for(
    checkpoint: &Checkpoint,
    checkpoint_path: &Path,
    override_path: Option<&Path>,
) -> Result<Scenario> {
    match override_path {
        None => Ok(checkpoint.scenario.clone()),
        Some(p) => {
            let s = Scenario::load(Some(p))?;
            same_robot(checkpoint, p, &s)?;
            let mut controller = Controller::new(&s, checkpoint.seed)?;
            controller.load(&checkpoint.controller).with_context(|| {
                format!(
                    "{}: the controller of this scenario does not fit checkpoint {}",
                    p.display(),
                    checkpoint_path.display()
                )
            })?;
            Ok(s)
        }
    }
}

/// Refuse the scenario `s`, read from `path`, unless it describes the robot design the
/// checkpoint was trained for.
fn same_robot(checkpoint: &Checkpoint, path: &Path, s: &Scenario) -> Result<()> {
    if s.robot.model != checkpoint.scenario.robot.model {
        bail!(
            "{}: this scenario's robot is `{}`, but the checkpoint was trained for `{}`",
            path.display(),
            s.robot.model,
            checkpoint.scenario.robot.model
        );
    }
    Ok(())
}

/// The scenario an evaluation runs: the checkpoint's, with the world (`robot`, `sim`, and the
/// name and description) of `override_path` if given. The sections it does not use are named
/// on stderr, so that a scenario whose controller settings differ is not ignored silently.
pub fn eval_scenario(checkpoint: &Checkpoint, override_path: Option<&Path>) -> Result<Scenario> {
    let Some(path) = override_path else {
        return Ok(checkpoint.scenario.clone());
    };
    let given = Scenario::load(Some(path))?;
    same_robot(checkpoint, path, &given)?;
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

/// Figure 13 (or 14 on hardware) and Figure 24 from a run's episodes.
pub fn write_learning_figures(
    out: &OutDir,
    p: &Progress,
    n_avg: usize,
    hardware: bool,
) -> Result<()> {
    for (name, table, spec) in biped_eval::learning_figures(p, n_avg, hardware)? {
        out.figure(name, &table, &spec)?;
    }
    Ok(())
}

/// All three pre-training phases (section 4.1) on a fresh simulator (`biped_run`), with
/// progress bars; the checkpoint they produce. A signal stops them at the next control period.
pub fn pretrain_in_sim(
    scenario: &Scenario,
    seed: u64,
    quiet: bool,
) -> Result<(Checkpoint, PretrainReport)> {
    let mut bars = crate::progress::PhaseBars::new(quiet);
    let result =
        biped_run::pretrain_in_sim(scenario, seed, crate::signal::flag(), &mut |name, f| {
            bars.update(name, f)
        });
    bars.finish();
    Ok(result?)
}

/// The error to return when pre-training failed with `e`: if a signal stopped it, the
/// summary says so (there is no checkpoint yet) and the error is an interruption.
pub fn interrupted_pretraining(
    out: &OutDir,
    command: &'static str,
    seed: u64,
    started: Instant,
    e: anyhow::Error,
) -> anyhow::Error {
    if crate::exit::code_for(&e) != crate::exit::INTERRUPTED {
        return e;
    }
    let summary = InterruptedPretrainingSummary {
        command,
        seed,
        interrupted: true,
        interrupted_while: "pretraining",
        checkpoint: None,
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    if let Err(write) = summary::write(out, &summary) {
        return write;
    }
    crate::exit::Interrupted {
        outputs: format!(
            "pre-training was not finished, so there is no checkpoint; {}",
            out.outputs_in()
        ),
    }
    .into()
}

/// One case of the robustness grid, `episodes` walks on the simulator (`biped_run::grid`),
/// stopped by SIGINT or SIGTERM at the next control period.
pub fn run_case(learned: Learned, case: usize, episodes: u64) -> Result<CaseResult> {
    Ok(biped_run::grid::run_case(
        learned,
        case,
        episodes,
        &crate::signal::flag(),
    )?)
}

/// The output directory of a run of `command` from the common flags (`--out`, `--force`),
/// prepared, with the scenario and seed the run uses written as `scenario.json`. `--force`
/// never removes the files the command reads: `--scenario`'s and `inputs` (a checkpoint).
pub fn prepare_run_dir(
    common: &Common,
    command: &str,
    scenario: &Scenario,
    seed: u64,
    inputs: &[&Path],
) -> Result<OutDir> {
    let out = prepare_out_dir(common, command, scenario, seed, inputs)?;
    out.scenario(scenario, seed)?;
    Ok(out)
}

/// [`prepare_run_dir`] without writing `scenario.json` (a run on a robot writes it once the
/// robot answered).
pub fn prepare_out_dir(
    common: &Common,
    command: &str,
    scenario: &Scenario,
    seed: u64,
    inputs: &[&Path],
) -> Result<OutDir> {
    let mut read: Vec<&Path> = inputs.to_vec();
    read.extend(common.scenario.as_deref());
    OutDir::prepare(
        common.out.as_deref(),
        command,
        &scenario.name,
        seed,
        common.force,
        &read,
    )
}
