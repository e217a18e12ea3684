//! One module per subcommand (`learn_hw` holds both `learn --hw` and `eval --hw`; `main`
//! picks it when `--hw` is given), and two modules that are not commands: `shared`, the
//! pieces several commands use (scenario and seed, checkpoints and the scenario they are run
//! with, the simulator's randomised worlds, pre-training, the robustness grid), and
//! `outcome`, one learning run start to end as `bench` and `ablate` tabulate it. No command
//! module imports another command module; what is measured and drawn of a walk or a learning
//! run is `biped_eval`'s, and the commands parse, wire, and write or print it.

pub mod ablate;
pub mod bench;
pub mod emulate;
pub mod eval;
pub mod export;
pub mod figures;
pub mod learn;
pub mod learn_hw;
pub mod merge;
pub mod outcome;
pub mod pretrain;
pub mod robustness;
pub mod scenario;
pub mod shared;
pub mod sim;
