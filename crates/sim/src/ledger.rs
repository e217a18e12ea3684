//! What the simulator sums over a run, from the physics itself (ground truth, for evaluation
//! and tests; the learner sees only the readings): the electrical energy the amplifiers drew
//! and the heat in the windings, the currents, the ground's impulses on the feet and wheels,
//! how far the feet slid; Newton's check that those impulses carried the weight; and the
//! summary every command that runs the simulator reports (`summary.json`: see
//! [`PhysicsSummary`]).

use biped_robot::LEG_JOINTS;
use serde::Serialize;

/// Totals since the last reset (see the module docs): ground truth, for evaluation and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ledger {
    /// Simulated time covered.
    pub sim_s: f64,
    /// Electrical energy drawn from the supply by the six amplifiers (braking not returned).
    pub electrical_energy_j: f64,
    /// Heat in the six windings, the sum of `R i^2 dt`.
    pub winding_heat_j: f64,
    /// Largest winding current of any joint, in magnitude.
    pub peak_current_a: f64,
    /// The integral of each joint's winding current squared (its RMS is the root of this over
    /// the time).
    pub current_sq_integral_a2_s: [f64; LEG_JOINTS],
    /// Time during which some joint's current was held at its amplifier's limit.
    pub current_limited_s: f64,
    /// Time during which some amplifier had folded its limit back to the continuous current.
    pub folded_back_s: f64,
    /// The ground's impulse on each foot (right, left) along the ground normal.
    pub feet_normal_impulse_n_s: [f64; 2],
    /// The ground's impulse on the two wheels along the ground normal.
    pub wheels_normal_impulse_n_s: f64,
    /// How far the feet slid while touching the ground (both feet summed).
    pub foot_slip_m: f64,
    /// Pushes applied so far.
    pub pushes_applied: usize,
}

impl Ledger {
    /// RMS winding current of each joint over the covered time.
    pub fn rms_current_a(&self) -> [f64; LEG_JOINTS] {
        self.current_sq_integral_a2_s.map(|q| {
            if self.sim_s > 0.0 {
                (q / self.sim_s).sqrt()
            } else {
                0.0
            }
        })
    }
}

/// Where the weight went over the run the ledger covers (see `Simulator::weight_balance`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightBalance {
    /// |ground impulses - (weight x time + change of normal momentum)| / (weight x time), for
    /// the robot and cart together: zero by Newton, if every contact force was counted.
    pub error: f64,
    /// Share of the robot's own weight x time carried by its feet.
    pub feet_share: f64,
    /// Share of the robot's weight x time carried through the hands by the cart (the rest of
    /// the robot's momentum balance).
    pub hands_share: f64,
}

/// The energy and force figures of a run, as `sim` and `eval` write them into `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicsSummary {
    /// Largest winding current of any joint.
    pub peak_current_a: f64,
    /// The largest peak current any amplifier allows.
    pub current_limit_a: f64,
    /// RMS winding current of each joint (right hip, knee, ankle, left hip, knee, ankle).
    pub rms_current_a: [f64; LEG_JOINTS],
    /// Share of the time some joint's current was held at its amplifier's limit.
    pub current_limited_fraction: f64,
    /// Share of the time some amplifier had folded back to its continuous current.
    pub folded_back_fraction: f64,
    /// Electrical energy drawn from the supply (braking energy is not returned).
    pub energy_j: f64,
    /// `energy_j` over the simulated time.
    pub mean_electrical_power_w: f64,
    /// Of the energy, what heated the windings (`R i^2`).
    pub winding_heat_j: f64,
    /// How far the robot's hip went forward (ground truth).
    pub distance_m: f64,
    /// `energy_j / (robot mass x g x distance_m)`; `None` when it went less than 1 cm.
    pub cost_of_transport: Option<f64>,
    /// See [`WeightBalance::error`].
    pub weight_balance_error: Option<f64>,
    /// Share of the robot's weight the feet carried, and the cart through the hands.
    pub feet_support_fraction: Option<f64>,
    /// Share of the robot's weight x time the cart carried through the hands
    /// ([`WeightBalance::hands_share`]); `None` when there was no weight balance (before the first
    /// step).
    pub hands_support_fraction: Option<f64>,
    /// Distance the feet slid while touching the ground.
    pub foot_slip_m: f64,
}

impl PhysicsSummary {
    /// The summary of a ledger: `balance` from `Simulator::weight_balance`, the robot's mass
    /// and weight for the cost of transport, the distance it went, and the largest peak.
    pub fn new(
        ledger: &Ledger,
        balance: Option<WeightBalance>,
        robot_weight_n: f64,
        distance_m: f64,
        current_limit_a: f64,
    ) -> PhysicsSummary {
        let per_time = |x: f64| {
            if ledger.sim_s > 0.0 {
                x / ledger.sim_s
            } else {
                0.0
            }
        };
        PhysicsSummary {
            peak_current_a: ledger.peak_current_a,
            current_limit_a,
            rms_current_a: ledger.rms_current_a(),
            current_limited_fraction: per_time(ledger.current_limited_s),
            folded_back_fraction: per_time(ledger.folded_back_s),
            energy_j: ledger.electrical_energy_j,
            mean_electrical_power_w: per_time(ledger.electrical_energy_j),
            winding_heat_j: ledger.winding_heat_j,
            distance_m,
            cost_of_transport: (distance_m >= 0.01)
                .then(|| ledger.electrical_energy_j / (robot_weight_n * distance_m)),
            weight_balance_error: balance.map(|b| b.error),
            feet_support_fraction: balance.map(|b| b.feet_share),
            hands_support_fraction: balance.map(|b| b.hands_share),
            foot_slip_m: ledger.foot_slip_m,
        }
    }
}
