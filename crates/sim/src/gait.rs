//! Gait figures measured from ground truth, for `biped eval` and the physics-accuracy
//! benchmark (the learner never sees them): distance, speed, steps, step length, period, step
//! height and how much of the weight the legs carry.
//!
//! A touch-down is a foot's vertical ground force rising above 30 % of the robot's weight
//! after staying below 5 % for at least 50 ms; steps are touch-downs alternating between the
//! feet; the step length is the forward distance between a touch-down and the other foot's
//! previous one; the period is the time between touch-downs of the same foot.

use crate::simulator::GroundTruth;

/// Gait figures measured from ground truth.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct GaitMeasures {
    /// How far the hip went forward from the first sample to the last, m.
    pub distance_m: f64,
    /// `distance_m` over the walking time `walk_s`, m/s (0 when no time was walked).
    pub mean_speed_m_s: f64,
    /// Number of touch-downs that alternate feet (a touch-down by the same foot again does not
    /// count).
    pub steps: u64,
    /// Mean forward distance between a touch-down and the other foot's previous one, m (0 when
    /// there is none).
    pub step_length_m: f64,
    /// Mean time between two touch-downs of the same foot, s (0 when there is none).
    pub period_s: f64,
    /// Highest a sole rose above the world's y = 0 while its foot carried less than 5 % of the
    /// weight, m.
    pub max_step_height_m: f64,
    /// Mean over the samples of the feet's vertical ground force divided by the robot's weight (1
    /// when the legs carry it all; the rest goes through the hands to the cart).
    pub leg_support_fraction: f64,
}

/// Measure the gait from the ground truth of a walk (see the module docs).
pub fn measure_gait(truths: &[GroundTruth], weight_n: f64, walk_s: f64) -> GaitMeasures {
    let Some(first) = truths.first() else {
        return GaitMeasures::default();
    };
    let last = truths.last().unwrap_or(first);
    let distance = last.hip_x_m - first.hip_x_m;
    let dt = if truths.len() > 1 {
        (last.time_s - first.time_s) / (truths.len() - 1) as f64
    } else {
        0.01
    };
    let quiet_needed = (0.05 / dt).ceil() as usize;
    let mut below = [0usize; 2];
    let mut touchdowns: Vec<(usize, f64, f64)> = Vec::new();
    let mut max_height = 0.0f64;
    let mut support = 0.0;
    for t in truths {
        for (leg, quiet) in below.iter_mut().enumerate() {
            let f = t.foot_normal_force_n[leg];
            if f < 0.05 * weight_n {
                *quiet += 1;
                max_height = max_height.max(t.soles[leg].y_m);
            } else {
                if f > 0.3 * weight_n && *quiet >= quiet_needed {
                    touchdowns.push((leg, t.time_s, t.soles[leg].x_m));
                }
                if f > 0.3 * weight_n {
                    *quiet = 0;
                }
            }
        }
        support += (t.foot_normal_force_n[0] + t.foot_normal_force_n[1]) / weight_n;
    }
    let mut steps = 0u64;
    let mut lengths = Vec::new();
    let mut last_leg: Option<usize> = None;
    let mut last_x = [None::<f64>; 2];
    let mut last_t = [None::<f64>; 2];
    let mut periods = Vec::new();
    for &(leg, t, x) in &touchdowns {
        if last_leg != Some(leg) {
            steps += 1;
            if let Some(other_x) = last_x[1 - leg] {
                lengths.push(x - other_x);
            }
        }
        if let Some(prev) = last_t[leg] {
            periods.push(t - prev);
        }
        last_leg = Some(leg);
        last_x[leg] = Some(x);
        last_t[leg] = Some(t);
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    GaitMeasures {
        distance_m: distance,
        mean_speed_m_s: if walk_s > 0.0 { distance / walk_s } else { 0.0 },
        steps,
        step_length_m: mean(&lengths),
        period_s: mean(&periods),
        max_step_height_m: max_height,
        leg_support_fraction: support / truths.len() as f64,
    }
}
