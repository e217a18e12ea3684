//! The figures of frozen walks that the evaluation summaries report (section 4.3: how long
//! the learned controller walks, and how; the paper's reality gap between simulation and the
//! robot is the difference of two average walks): the average walk and the falls of a set of
//! walks, and, of one walk, its obstacle hits per step and how often the posture controller
//! intervened (Figure 24's fraction, for a single walk).

use biped_control::episode::EpisodeSummary;
use biped_control::Scenario;
use biped_sim::gait::GaitMeasures;

/// The robot's weight in N (its mass under the scenario's gravity): the scale of the foot
/// forces a gait is measured by, and of the cost of transport.
pub fn weight_n(scenario: &Scenario) -> f64 {
    scenario.robot.robot_mass_kg() * scenario.sim.gravity_m_s2
}

/// The mean walk time (0 with no walks).
pub fn average_walk_s(walks: &[EpisodeSummary]) -> f64 {
    walks.iter().map(|w| w.walk_s).sum::<f64>() / walks.len().max(1) as f64
}

/// How many of the walks fell.
pub fn falls(walks: &[EpisodeSummary]) -> usize {
    walks.iter().filter(|w| w.failure.is_some()).count()
}

/// How long each walk lasted.
pub fn walk_times_s(walks: &[EpisodeSummary]) -> Vec<f64> {
    walks.iter().map(|w| w.walk_s).collect()
}

/// Why each walk fell (`None` for a walk that did not).
pub fn failure_reasons(walks: &[EpisodeSummary]) -> Vec<Option<&'static str>> {
    walks
        .iter()
        .map(|w| w.failure.map(|f| f.as_str()))
        .collect()
}

/// A walk's obstacle hits per step of its gait (0 without a step).
pub fn obstacle_hits_per_step(walk: &EpisodeSummary, gait: &GaitMeasures) -> f64 {
    if gait.steps > 0 {
        walk.obstacle_hits as f64 / gait.steps as f64
    } else {
        0.0
    }
}

/// The fraction of a walk's control periods in which the posture controller intervened.
pub fn posture_intervention_fraction(walk: &EpisodeSummary) -> f64 {
    walk.posture_periods as f64 / walk.control_periods.max(1) as f64
}
