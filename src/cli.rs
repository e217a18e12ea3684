//! Command-line flags (clap). Every value is checked here or by the scenario's validation
//! before anything runs or anything is written.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "biped",
    version,
    about = "A seven-link biped learns to walk by reinforcement learning (Benbrahim & Franklin 1997)",
    long_about = "A seven-link biped robot pushing a cart learns to walk by reinforcement learning, \
as in Benbrahim & Franklin, \"Biped dynamic walking using reinforcement learning\" (1997): \
a CMAC central pattern generator, constraint guardians (posture, body height, step obstacles, \
energy), a Gaussian actor and TD critics with Self-Scaling Reinforcement.\n\n\
Start with `biped learn --sim`: it pre-trains, learns in the rapier2d simulator until one \
walk lasts 80 s, and writes the learning curve, a checkpoint and a summary. Then \
`biped eval --checkpoint <DIR>/checkpoint.json` walks the learned controller and draws the walk.\n\n\
Every command runs the embedded paper scenario unless given --scenario FILE \
(see scenarios/ for the file format; `biped scenario` prints the default)."
)]
pub struct Cli {
    /// Print no progress bars (warnings, errors and the one-line result still print).
    #[arg(long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the simulated robot under a fixed controller (stand or sway) and record it.
    Sim(SimArgs),
    /// Pre-train the CPG, the posture CMAC and the critics (section 4.1) and save a checkpoint.
    Pretrain(PretrainArgs),
    /// Learn to walk, in simulation (--sim) or on a robot over a serial port (--hw PORT).
    Learn(LearnArgs),
    /// Walk a learned controller with learning off and draw and measure the walk.
    Eval(EvalArgs),
    /// Regenerate every data figure of the paper (11, 13-27) from one scenario and seed, as CSV
    /// and PNG with an index.md beside the paper's captions, and ours beside them (28: the
    /// posture on a +2 degree slope); `--only` picks some.
    Figures(FiguresArgs),
    /// Emulate a robot behind a pseudo-terminal: prints the port path, then serves the wire
    /// protocol to one host (with --serve, to host after host).
    Emulate(EmulateArgs),
    /// Run the ablations (no pre-training, no guardian, SRV instead of SSR) over seeds and write a table.
    Ablate(AblateArgs),
    /// Measure how long learning takes (wall and simulated time) over seeds.
    Bench(BenchArgs),
    /// Walk a learned controller, frozen, on a grid of changed robots and worlds (masses,
    /// motors, an asymmetric leg, backlash, noise, latency, cart drag, friction, pushes,
    /// slopes, an uneven floor) and write how often it walks the target.
    Robustness(RobustnessArgs),
    /// Join the partial tables of a sweep's shards (`--shard K/N`) into the sweep's table.
    Merge(MergeArgs),
    /// Print the embedded default scenario (to start a new scenario file from), or with
    /// `--resolved FILE` a scenario file whole, with what it extends merged in.
    Scenario(ScenarioArgs),
    /// Write the scenario's robot and cart as a model for another simulator: `--mjcf FILE`
    /// writes MuJoCo's MJCF (planar links, joints and stops, the cart, the arms pinned to the
    /// handle, the six motors as torque actuators with their gear ratios).
    Export(ExportArgs),
}

/// Flags every command that runs a scenario shares.
#[derive(Args, Debug, Clone)]
pub struct Common {
    /// Scenario file (JSON). Default: the checkpoint's scenario for a command that starts from
    /// one (eval --checkpoint, learn --from), else the embedded scenarios/paper.json.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Random seed. Default: the checkpoint's seed for a command that starts from one, else
    /// the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory. Default: results/runs/<command>-<scenario>-seed<N>. A directory
    /// that holds an earlier run is refused unless --force is given; one that holds files but
    /// no run manifest (.biped-run.json), or that another run is using, is refused always.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the earlier run in the output directory: the files its manifest lists are
    /// removed first, and nothing else (never a file this command reads, such as --from's
    /// checkpoint, which the new run replaces only when it saves its own).
    #[arg(long)]
    pub force: bool,
}

/// Where learning starts from (`learn --sim`, `figures`, `bench`, `ablate`): what pre-training
/// trains first.
#[derive(Args, Debug, Clone, Default)]
pub struct PretrainFlag {
    /// What pre-training (section 4.1) trains before learning starts: `all` (the CPG, the
    /// posture CMAC with its teachers, and the critics), `cpg` (the CPG only, the paper's
    /// start of Figure 13, section 4.3: the guardians' action CMACs and the critics start at
    /// zero and learn online) or `none` (nothing; every CMAC at zero). Overrides the
    /// scenario's `pretrain.scope`, which scenario.json records [default: the scenario's,
    /// `all` in the shipped ones].
    #[arg(long, value_name = "SCOPE", value_parser = parse_pretrain_scope)]
    pub pretrain: Option<biped_control::scenario::PretrainScope>,
}

impl PretrainFlag {
    /// Set the scenario's `pretrain.scope` if the flag was given.
    pub fn apply(&self, scenario: &mut biped_control::Scenario) {
        if let Some(scope) = self.pretrain {
            scenario.pretrain.scope = scope;
        }
    }
}

fn parse_pretrain_scope(s: &str) -> Result<biped_control::scenario::PretrainScope, String> {
    s.parse()
}

/// The world the robot walks in, overriding the scenario's `sim.world` (commands that run the
/// simulator for one walk: `sim`, `eval`).
#[derive(Args, Debug, Clone, Default)]
pub struct WorldArgs {
    /// Push the torso at T seconds with an impulse of J N s (positive forward), e.g.
    /// `--push 2:5`; repeat for more pushes. Replaces the scenario's pushes.
    #[arg(long = "push", value_name = "T:J", value_parser = parse_push)]
    pub pushes: Vec<biped_robot::Push>,
    /// Incline the ground and the cart's path by D degrees, positive uphill (at most 15).
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub slope_deg: Option<f64>,
    /// An uneven ground under the feet and wheels, heights within +- A metres (seeded).
    #[arg(long, value_name = "A")]
    pub ground_roughness_m: Option<f64>,
    /// Miscalibrate both ankle encoders: they read 0 where the ankle is at R rad (at most
    /// 0.2 either way), so the PID holds each ankle R from its command.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub ankle_encoder_zero_rad: Option<f64>,
}

impl WorldArgs {
    /// Apply the flags to a scenario's simulator section; the caller validates the result.
    pub fn apply(&self, sim: &mut biped_robot::SimParams) {
        if let Some(r) = self.ankle_encoder_zero_rad {
            sim.imperfections.ankle_encoder_zero_rad = r;
        }
        let world = &mut sim.world;
        if !self.pushes.is_empty() {
            world.pushes = self.pushes.clone();
        }
        if let Some(d) = self.slope_deg {
            world.slope_deg = d;
        }
        if let Some(a) = self.ground_roughness_m {
            world.ground_roughness_m = a;
        }
    }
}

fn parse_push(s: &str) -> Result<biped_robot::Push, String> {
    let (t, j) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}` is not T:J (a time in seconds and an impulse in N s)"))?;
    let number = |x: &str, what: &str| -> Result<f64, String> {
        let v: f64 = x
            .trim()
            .parse()
            .map_err(|_| format!("`{x}` in `{s}` is not a number ({what})"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{what} in `{s}` must be finite"))
        }
    };
    Ok(biped_robot::Push {
        time_s: number(t, "the push time in seconds")?,
        impulse_n_s: number(j, "the impulse in N s")?,
    })
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixedController {
    /// Hold the standing pose.
    Stand,
    /// Move the joints in slow sinusoids within their limits.
    Sway,
}

#[derive(Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    pub common: Common,
    #[arg(long, value_enum, default_value = "stand")]
    pub controller: FixedController,
    /// Simulated seconds to run (the run stops early at a failure).
    #[arg(long, default_value = "10", value_parser = parse_duration, allow_negative_numbers = true)]
    pub duration: f64,
    /// Switch the motors off (the robot should fall).
    #[arg(long)]
    pub motors_off: bool,
    #[command(flatten)]
    pub world: WorldArgs,
}

#[derive(Args, Debug)]
pub struct PretrainArgs {
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args, Debug)]
pub struct LearnArgs {
    #[command(flatten)]
    pub common: Common,
    /// Learn in the simulator.
    #[arg(long, conflicts_with = "hw", required_unless_present = "hw")]
    pub sim: bool,
    /// Learn on a robot at this serial port (e.g. /dev/ttyUSB0, or the path `biped emulate` printed).
    #[arg(long, value_name = "PORT")]
    pub hw: Option<PathBuf>,
    /// Start from this checkpoint instead of pre-training.
    #[arg(long, value_name = "CHECKPOINT")]
    pub from: Option<PathBuf>,
    #[command(flatten)]
    pub start: PretrainFlag,
    /// Stop after this many simulated hours of walking (default: the scenario's limit).
    #[arg(long, value_name = "H", value_parser = parse_hours, allow_negative_numbers = true, conflicts_with = "hw")]
    pub max_sim_hours: Option<f64>,
    /// After the first confirmed walk, keep learning this many simulated hours, then confirm
    /// again (sets the scenario's `learning.continue_sim_hours`).
    #[arg(long, value_name = "H", value_parser = parse_hours, allow_negative_numbers = true, conflicts_with = "hw")]
    pub continue_sim_hours: Option<f64>,
    /// Hardware: stop after this many hours of walking.
    // The hardware-only flags are refused with --sim by `learn::run` (clap's `requires` is
    // not checked against an argument that conflicts with a present one, here --sim).
    #[arg(long, value_name = "H", value_parser = parse_hours, allow_negative_numbers = true)]
    pub max_hours: Option<f64>,
    /// Hardware: the robot stands itself up after a fall (the emulator does); no operator prompt.
    #[arg(long)]
    pub auto_reset: bool,
    /// Hardware: serial baud rate [default: 115200].
    #[arg(long)]
    pub baud: Option<u32>,
    /// Hardware: step as fast as the robot answers instead of in real time (emulator only).
    #[arg(long)]
    pub no_pacing: bool,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The checkpoint to walk. Its controller is always the checkpoint's; --scenario only
    /// changes the world it walks in (the scenario's `robot` and `sim`).
    #[arg(long, value_name = "FILE")]
    pub checkpoint: PathBuf,
    #[command(flatten)]
    pub common: Common,
    /// Length of the walk, simulated seconds (the step length ramps up at the start and down
    /// before the end).
    #[arg(long, default_value = "80", value_parser = parse_duration, allow_negative_numbers = true)]
    pub duration: f64,
    /// Walks to run; the figures and pictures show the first, the summary gives every walk's
    /// length and their average.
    #[arg(long, default_value = "1", value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub episodes: u32,
    /// Evaluate on the robot at this serial port instead of the simulator.
    #[arg(long, value_name = "PORT")]
    pub hw: Option<PathBuf>,
    /// Hardware: serial baud rate [default: 115200].
    #[arg(long, requires = "hw")]
    pub baud: Option<u32>,
    /// Hardware: step as fast as the robot answers (emulator only).
    #[arg(long, requires = "hw")]
    pub no_pacing: bool,
    /// Hardware: the robot stands itself up (the emulator does).
    #[arg(long, requires = "hw")]
    pub auto_reset: bool,
    /// Draw no pictures (chronophotograph, GIF).
    #[arg(long)]
    pub no_pictures: bool,
    /// Keep learning during the walks (the CPG goes on adapting, as a robot's controller
    /// may in service); the checkpoint file is not changed. Default: learning off, sigma 0.
    #[arg(long)]
    pub keep_learning: bool,
    #[command(flatten)]
    pub world: WorldArgs,
}

#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// Comma-separated figure numbers to make (11, 13-27, 28); only the stages they need are
    /// run. Default: all of them (pre-training, learning in simulation, the frozen walk and
    /// the hardware phase on an in-process emulated robot), with an index.md.
    #[arg(long, value_delimiter = ',')]
    pub only: Option<Vec<u32>>,
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub start: PretrainFlag,
}

#[derive(Args, Debug)]
pub struct EmulateArgs {
    /// Scenario of the emulated robot (default: the embedded scenarios/hardware.json).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Seed of the emulated robot's start poses, restart times and byte faults. Default: the
    /// scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Probability per byte of corrupting, dropping or delaying it (for testing).
    #[arg(long, default_value = "0", value_parser = parse_probability)]
    pub fault_rate: f64,
    /// Keep serving host after host on the same port (each meets the robot as the emulator
    /// boots it) until SIGINT or SIGTERM; without it the emulator ends when the host hangs up.
    #[arg(long)]
    pub serve: bool,
}

/// What `bench` and `ablate` do with each run after its first confirmed walk, and how much
/// of the finished controller they measure.
#[derive(Args, Debug, Clone)]
pub struct OutcomeArgs {
    #[command(flatten)]
    pub start: PretrainFlag,
    /// After the first confirmed walk, keep learning this many simulated hours, then confirm
    /// again (sets the scenario's `learning.continue_sim_hours`).
    #[arg(long, value_name = "H", value_parser = parse_hours, allow_negative_numbers = true)]
    pub continue_sim_hours: Option<f64>,
    /// Walks per case of the robustness grid on each run's final controller (0: no grid).
    #[arg(long, value_name = "N", default_value = "3", value_parser = clap::value_parser!(u64).range(0..=100))]
    pub robustness_episodes: u64,
}

/// How a sweep of independent runs is run: on how many threads, and which slice of it.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Runs to run at once, one a thread [default: the number of cores]. The tables are the
    /// same bytes for every N, the wall times aside.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// Run only the K-th of N slices of the sweep (its runs K, K+N, K+2N, ... in table order)
    /// and write them as a partial table, shard.json (default directory: the sweep's, with
    /// `-shardKofN`); `biped merge` joins the N partial tables into the sweep's table.
    #[arg(long, value_name = "K/N", value_parser = crate::sweep::Shard::parse)]
    pub shard: Option<crate::sweep::Shard>,
}

impl SweepArgs {
    pub fn options(&self, quiet: bool) -> crate::sweep::Options {
        crate::sweep::Options::new(self.jobs.map(|n| n as usize), self.shard, quiet)
    }
}

/// Seeds as a list of numbers and ranges, in table order: `1-5,9`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

/// A sweep of more runs than this is a typo.
const MAX_SEEDS: u64 = 100_000;

/// `1-5,9` -> [1, 2, 3, 4, 5, 9]. A seed given twice would be one run twice in a table.
pub fn parse_seeds(s: &str) -> Result<Seeds, String> {
    let number = |x: &str| -> Result<u64, String> {
        x.trim().parse().map_err(|_| {
            format!(
                "`{}` in `{s}` is not a seed (a whole number from 0 to {}); write a list and \
                 ranges such as 1-5,9",
                x.trim(),
                u64::MAX
            )
        })
    };
    let mut seeds = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for item in s.split(',') {
        let (from, to) = match item.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => {
                let n = number(item)?;
                (n, n)
            }
        };
        if from > to {
            return Err(format!(
                "the range `{}` in `{s}` is reversed; write {to}-{from}",
                item.trim()
            ));
        }
        if to - from >= MAX_SEEDS || seeds.len() as u64 + (to - from) >= MAX_SEEDS {
            return Err(format!("`{s}` gives more than {MAX_SEEDS} seeds"));
        }
        for n in from..=to {
            if !seen.insert(n) {
                return Err(format!("seed {n} is given twice in `{s}`"));
            }
            seeds.push(n);
        }
    }
    Ok(Seeds(seeds))
}

#[derive(Args, Debug)]
pub struct AblateArgs {
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub sweep: SweepArgs,
    #[command(flatten)]
    pub outcome: OutcomeArgs,
    /// Seeds to run each variant with: numbers and ranges, e.g. 1-5,9.
    #[arg(long, default_value = "1-5", value_parser = parse_seeds)]
    pub seeds: Seeds,
    /// Variants to run (default: all).
    #[arg(long, value_delimiter = ',')]
    pub variants: Vec<String>,
    /// Simulated hours each run may take.
    #[arg(long, value_parser = parse_hours)]
    pub max_sim_hours: Option<f64>,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    pub common: Common,
    #[command(flatten)]
    pub sweep: SweepArgs,
    #[command(flatten)]
    pub outcome: OutcomeArgs,
    /// Seeds to learn with: numbers and ranges, e.g. 1-5,9 or 100-119.
    #[arg(long, default_value = "1-5", value_parser = parse_seeds)]
    pub seeds: Seeds,
}

#[derive(Args, Debug)]
pub struct RobustnessArgs {
    /// The learned controller to walk (frozen: learning and search off).
    #[arg(long, value_name = "FILE")]
    pub checkpoint: PathBuf,
    /// Output directory. Default: results/runs/robustness-<scenario>-seed<N>.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace an earlier run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Walks per case.
    #[arg(long, default_value = "3", value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub episodes: u64,
    #[command(flatten)]
    pub sweep: SweepArgs,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The output directories (or their shard.json) of every shard of one sweep, in any order.
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<PathBuf>,
    /// Output directory. Default: the one the unsharded sweep writes,
    /// results/runs/<command>-<scenario>-seed<N>. A directory that holds a run is refused
    /// unless --force is given.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the earlier run in the output directory.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Write the MuJoCo (MJCF) model to this file. An existing file is refused unless --force
    /// is given; a missing directory is created.
    #[arg(long, value_name = "FILE", required = true)]
    pub mjcf: PathBuf,
    /// Scenario file (JSON): its `robot` and `sim` sections are exported. Default: the
    /// embedded scenarios/paper.json.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Replace the file if it exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct ScenarioArgs {
    /// Print the embedded hardware-emulator scenario (an overlay of the paper's) instead of
    /// the paper's.
    #[arg(long, conflicts_with = "resolved")]
    pub hardware: bool,
    /// Print this scenario file resolved: what it extends (`"extends"`) merged in, parsed and
    /// validated, as the whole scenario a run of it records in scenario.json (with the file's
    /// own seed).
    #[arg(long, value_name = "FILE")]
    pub resolved: Option<PathBuf>,
}

fn parse_positive(s: &str, what: &str, max: f64) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if !v.is_finite() || v <= 0.0 || v > max {
        return Err(format!(
            "{what} must be a finite number in (0, {max}], got {s}"
        ));
    }
    Ok(v)
}

fn parse_duration(s: &str) -> Result<f64, String> {
    parse_positive(s, "the duration in seconds", 1.0e6)
}

fn parse_hours(s: &str) -> Result<f64, String> {
    parse_positive(s, "the number of hours", 1000.0)
}

fn parse_probability(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if !(0.0..=1.0).contains(&v) {
        return Err(format!(
            "the fault rate must be a probability in [0, 1], got {s}"
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_must_be_finite_and_positive() {
        assert!(parse_duration("10").is_ok());
        assert!(parse_duration("-1").is_err());
        assert!(parse_duration("NaN").is_err());
        assert!(parse_duration("inf").is_err());
        assert!(parse_duration("0").is_err());
        assert!(parse_probability("0.01").is_ok());
        assert!(parse_probability("1.5").is_err());
    }

    #[test]
    fn seeds_are_lists_and_ranges_mixed() {
        assert_eq!(parse_seeds("1-5,9").unwrap().0, vec![1, 2, 3, 4, 5, 9]);
        assert_eq!(parse_seeds("100-102").unwrap().0, vec![100, 101, 102]);
        assert_eq!(parse_seeds(" 7 , 3-3 ,0").unwrap().0, vec![7, 3, 0]);
        for (bad, says) in [
            ("5-1", "reversed"),
            ("1-", "`` in `1-`"),
            ("1,,2", "`` in `1,,2`"),
            ("a", "`a`"),
            ("-3", "`-3`"),
            ("1-3-5", "`3-5`"),
            ("1-5,3", "seed 3 is given twice"),
            ("0-100000", "more than"),
            ("18446744073709551615", ""),
        ] {
            match parse_seeds(bad) {
                Err(e) => assert!(e.contains(says), "{bad}: {e}"),
                Ok(s) => assert_eq!(bad, "18446744073709551615", "{bad} gave {s:?}"),
            }
        }
    }

    #[test]
    fn pushes_are_time_colon_impulse() {
        let p = parse_push("2:-5.5").unwrap();
        assert_eq!((p.time_s, p.impulse_n_s), (2.0, -5.5));
        assert!(parse_push("2").is_err());
        assert!(parse_push("a:1").is_err());
        assert!(parse_push("1:inf").is_err());
    }
}
