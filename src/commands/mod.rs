//! One module per subcommand.

pub mod ablate;
pub mod bench;
pub mod emulate;
pub mod eval;
pub mod figures;
pub mod learn;
pub mod learn_hw;
pub mod pretrain;
pub mod scenario;
pub mod sim;

use anyhow::Result;
use biped_control::Scenario;

/// Load the scenario a command was given (or the embedded default) and pick the seed.
pub fn scenario_and_seed(common: &crate::cli::Common) -> Result<(Scenario, u64)> {
    let scenario = Scenario::load(common.scenario.as_deref())?;
    let seed = common.seed.unwrap_or(scenario.seed);
    Ok((scenario, seed))
}
