//! The robustness grid (`biped_control::robustness`) of a frozen controller on the simulator:
//! each case a fresh simulator of the case's changed robot or world, seeded by the run.

use crate::RunError;
use biped_control::robustness::{self, CaseResult, Learned, CASES};
use biped_control::{ControlError, Scenario};
use biped_robot::Stoppable;
use biped_sim::Simulator;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The robustness grid of one frozen controller, in case order, `episodes` walks a case.
pub fn run_grid(
    learned: Learned,
    episodes: u64,
    stop: &Arc<AtomicBool>,
) -> Result<Vec<CaseResult>, RunError> {
    (0..CASES.len())
        .map(|case| run_case(learned, case, episodes, stop))
        .collect()
}

/// One case of the robustness grid, `episodes` walks on the simulator; `stop` stops it at the
/// next control period.
pub fn run_case(
    learned: Learned,
    case: usize,
    episodes: u64,
    stop: &Arc<AtomicBool>,
) -> Result<CaseResult, RunError> {
    let mut make = |s: &Scenario| -> Result<Stoppable<Simulator>, ControlError> {
        let sim = Simulator::new(s.robot.clone(), s.sim.clone(), learned.seed)
            .map_err(|e| ControlError::Scenario(e.to_string()))?;
        Ok(Stoppable::new(sim, stop.clone()))
    };
    Ok(robustness::run_case(
        learned,
        case,
        episodes as usize,
        &mut make,
    )?)
}
