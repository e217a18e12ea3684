//! The biped for Python reinforcement learning, to compare with today's methods: [`env::BipedEnv`], one control
//! period of the simulated robot per step, observed only through its encoders, driven through
//! the real host's target filter, rewarded from the paper's critics; and, with the `python`
//! feature, the extension module `biped_gym._biped` that `python/` wraps as the Gymnasium
//! environment `biped/Biped-v1`.

pub mod env;
#[cfg(feature = "python")]
mod python;

pub use env::{BipedEnv, EnvConfig, EnvError, RewardWeights, Step, OBSERVATION, OBS_LEN, TERMS};
