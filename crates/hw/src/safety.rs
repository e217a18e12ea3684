//! Host-side safety of joint targets: what the learner asks for is turned into encoder counts
//! that are always within the joint limits of `RobotParams` and never move more than a set
//! amount per control period, before anything is sent.
//!
//! The paper's hardware learner drives a real robot whose knee has a mechanical stop (section
//! 4.3) and whose motors, at gears of 1:17 to 1:50, can break a link; a learner's exploration
//! noise, a diverging weight or a NaN must not reach them. Everything is done in whole counts,
//! because that is what goes on the wire: the limits are the innermost counts whose angles lie
//! within the limits in radians, so rounding can never step outside them.

use crate::error::HwError;
use biped_robot::kinematics::angle_from_count;
use biped_robot::{joint_at, JointTargets, RobotParams, LEG_JOINTS};
use serde::Serialize;

/// What the filter changed in one call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FilterReport {
    /// Targets that were NaN or infinite, replaced by the last target sent.
    pub nonfinite: u32,
    /// Targets beyond a joint limit, clamped to it.
    pub clamped: u32,
    /// Targets further than the allowed change from the last one, moved closer.
    pub rate_limited: u32,
}

/// Joint limits and the last targets sent, in encoder counts.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetFilter {
    lower_rad: [f64; LEG_JOINTS],
    upper_rad: [f64; LEG_JOINTS],
    lower_counts: [i32; LEG_JOINTS],
    upper_counts: [i32; LEG_JOINTS],
    max_step_counts: i32,
    last_counts: [i32; LEG_JOINTS],
    counts_per_rad: f64,
}

impl TargetFilter {
    /// A filter for `params`' joint limits allowing `max_change_rad` per control period (at
    /// least one encoder count). The last targets start at the middle of each joint's range
    /// until [`TargetFilter::hold`] says where the joints are.
    pub fn new(params: &RobotParams, max_change_rad: f64) -> Result<TargetFilter, HwError> {
        let cpr = params.encoder_counts_per_rev;
        let counts_per_rad = cpr as f64 / std::f64::consts::TAU;
        let count_rad = params.encoder_resolution_rad();
        if !(max_change_rad.is_finite() && max_change_rad >= count_rad) {
            return Err(HwError::Options {
                field: "max_target_change_rad",
                problem: format!("= {max_change_rad}: must be finite and at least one encoder count ({count_rad:.6} rad)"),
            });
        }
        let mut lower_rad = [0.0; LEG_JOINTS];
        let mut upper_rad = [0.0; LEG_JOINTS];
        let mut lower_counts = [0; LEG_JOINTS];
        let mut upper_counts = [0; LEG_JOINTS];
        for i in 0..LEG_JOINTS {
            let (leg, kind) = joint_at(i);
            let j = params.joint(kind);
            if !(j.lower_limit_rad.is_finite()
                && j.upper_limit_rad.is_finite()
                && j.lower_limit_rad <= j.upper_limit_rad)
            {
                return Err(HwError::Options {
                    field: "robot joint limits",
                    problem: format!(
                        "of the {} {} are not a finite range",
                        leg.name(),
                        kind.name()
                    ),
                });
            }
            // Start from the rounded-in count, then step inwards until the angle that count
            // stands for is truly inside, whatever the floating-point rounding did.
            let mut lo = (j.lower_limit_rad * counts_per_rad).ceil() as i32;
            while angle_from_count(lo, cpr) < j.lower_limit_rad {
                lo += 1;
            }
            let mut hi = (j.upper_limit_rad * counts_per_rad).floor() as i32;
            while angle_from_count(hi, cpr) > j.upper_limit_rad {
                hi -= 1;
            }
            if lo > hi {
                return Err(HwError::Options {
                    field: "robot joint limits",
                    problem: format!(
                        "of the {} {} contain no whole encoder count",
                        leg.name(),
                        kind.name()
                    ),
                });
            }
            lower_rad[i] = j.lower_limit_rad;
            upper_rad[i] = j.upper_limit_rad;
            lower_counts[i] = lo;
            upper_counts[i] = hi;
        }
        let max_step_counts = ((max_change_rad * counts_per_rad).floor() as i32).max(1);
        let last_counts =
            std::array::from_fn(|i| lower_counts[i] + (upper_counts[i] - lower_counts[i]) / 2);
        Ok(TargetFilter {
            lower_rad,
            upper_rad,
            lower_counts,
            upper_counts,
            max_step_counts,
            last_counts,
            counts_per_rad,
        })
    }

    /// The lowest and highest count each joint may be sent.
    pub fn limits_counts(&self) -> ([i32; LEG_JOINTS], [i32; LEG_JOINTS]) {
        (self.lower_counts, self.upper_counts)
    }

    /// The largest change of a joint's target between two control periods, counts.
    pub fn max_step_counts(&self) -> i32 {
        self.max_step_counts
    }

    /// The targets last sent (or held), counts.
    pub fn last_counts(&self) -> [i32; LEG_JOINTS] {
        self.last_counts
    }

    /// Make the joints' measured positions the reference for the rate limit (after a reset or
    /// at connection), clamped into the limits.
    pub fn hold(&mut self, joint_counts: &[i32]) {
        for i in 0..LEG_JOINTS {
            let c = joint_counts.get(i).copied().unwrap_or(self.last_counts[i]);
            self.last_counts[i] = c.clamp(self.lower_counts[i], self.upper_counts[i]);
        }
    }

    /// The counts to send for `targets`, and what had to be changed. The result becomes the
    /// reference for the next call.
    pub fn filter(&mut self, targets: &JointTargets) -> ([i32; LEG_JOINTS], FilterReport) {
        let mut report = FilterReport::default();
        let mut out = [0i32; LEG_JOINTS];
        for i in 0..LEG_JOINTS {
            let last = self.last_counts[i];
            let t = targets[i];
            let wanted = if t.is_finite() {
                if t < self.lower_rad[i] || t > self.upper_rad[i] {
                    report.clamped += 1;
                }
                t * self.counts_per_rad
            } else {
                report.nonfinite += 1;
                last as f64
            };
            // `last` is within the limits, so clamping first to the limits and then to the
            // rate window around `last` stays within both; both bounds are whole counts, so
            // the rounding below stays within them too.
            let within = wanted.clamp(self.lower_counts[i] as f64, self.upper_counts[i] as f64);
            let step = self.max_step_counts as f64;
            let limited = within.clamp(last as f64 - step, last as f64 + step);
            if limited != within {
                report.rate_limited += 1;
            }
            out[i] = limited.round() as i32;
        }
        self.last_counts = out;
        (out, report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    pub(crate) fn paper() -> RobotParams {
        let v: serde_json::Value =
            serde_json::from_str(include_str!("../../../scenarios/paper.json")).unwrap();
        serde_json::from_value(v["robot"].clone()).unwrap()
    }

    #[test]
    fn limits_are_inside_in_radians() {
        let p = paper();
        let f = TargetFilter::new(&p, 0.1).unwrap();
        let (lo, hi) = f.limits_counts();
        for i in 0..LEG_JOINTS {
            let j = p.joint(joint_at(i).1);
            assert!(angle_from_count(lo[i], 2000) >= j.lower_limit_rad);
            assert!(angle_from_count(hi[i], 2000) <= j.upper_limit_rad);
            // ... and they are the outermost such counts.
            assert!(angle_from_count(lo[i] - 1, 2000) < j.lower_limit_rad);
            assert!(angle_from_count(hi[i] + 1, 2000) > j.upper_limit_rad);
        }
        // The knee's stop is at 0: no positive knee count can ever be sent.
        assert_eq!(hi[1], 0);
        assert_eq!(f.max_step_counts(), 31);
    }

    #[test]
    fn a_change_below_one_count_is_refused() {
        let e = TargetFilter::new(&paper(), 1e-4).unwrap_err().to_string();
        assert!(e.contains("max_target_change_rad"), "{e}");
        assert!(TargetFilter::new(&paper(), f64::NAN).is_err());
    }

    #[test]
    fn nan_holds_the_last_target_and_is_counted() {
        let mut f = TargetFilter::new(&paper(), 0.1).unwrap();
        f.hold(&[10, -20, 5, 10, -20, 5]);
        let (c, r) = f.filter(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0.0]);
        assert_eq!(&c[..3], &[10, -20, 5]);
        assert_eq!(r.nonfinite, 3);
        assert_eq!(r.rate_limited, 0);
    }

    proptest! {
        #[test]
        fn counts_stay_within_limits_and_rate(
            start in proptest::array::uniform6(-1000i32..1000),
            steps in proptest::collection::vec(proptest::array::uniform6(prop_oneof![
                Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY),
                Just(f64::MAX), Just(f64::MIN), -1e12f64..1e12, -4.0f64..4.0,
            ]), 1..40),
        ) {
            let p = paper();
            let mut f = TargetFilter::new(&p, 0.1).unwrap();
            f.hold(&start);
            let (lo, hi) = f.limits_counts();
            let mut prev = f.last_counts();
            for t in steps {
                let (c, _) = f.filter(&t);
                for i in 0..LEG_JOINTS {
                    let j = p.joint(joint_at(i).1);
                    let a = angle_from_count(c[i], 2000);
                    prop_assert!(a >= j.lower_limit_rad && a <= j.upper_limit_rad, "joint {i}: {a} rad");
                    prop_assert!(c[i] >= lo[i] && c[i] <= hi[i]);
                    prop_assert!((c[i] - prev[i]).abs() <= f.max_step_counts());
                }
                prev = c;
            }
        }
    }
}
