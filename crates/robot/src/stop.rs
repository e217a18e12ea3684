//! A robot that can be told to stop: `Stoppable` wraps any `Robot` and, once its flag is set
//! (by a signal handler, say), answers the next `reset` or `step` with
//! `RobotError::Interrupted` instead of running it. The learner's loops already end on a
//! robot error, so a long episode, pre-training included, stops at the next control period
//! without any loop of its own having to look at the flag. `set_torque` always goes through:
//! switching the motors off must work after a stop.

use crate::params::RobotParams;
use crate::robot::{JointTargets, Readings, Reset, Robot, RobotError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// `R`, stopped at the next period once `stop` is set.
pub struct Stoppable<R> {
    inner: R,
    stop: Arc<AtomicBool>,
}

impl<R: Robot> Stoppable<R> {
    /// Wraps `inner`; once `stop` is set, its `reset` and `step` return `RobotError::Interrupted`.
    pub fn new(inner: R, stop: Arc<AtomicBool>) -> Self {
        Stoppable { inner, stop }
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// Unwraps the robot.
    pub fn into_inner(self) -> R {
        self.inner
    }

    fn check(&self) -> Result<(), RobotError> {
        if self.stop.load(Ordering::SeqCst) {
            return Err(RobotError::Interrupted("stop requested".into()));
        }
        Ok(())
    }
}

impl<R: Robot> Robot for Stoppable<R> {
    fn params(&self) -> &RobotParams {
        self.inner.params()
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Reset, RobotError> {
        self.check()?;
        self.inner.reset(seed)
    }

    fn step(&mut self, targets: &JointTargets) -> Result<Readings, RobotError> {
        self.check()?;
        self.inner.step(targets)
    }

    fn set_torque(&mut self, on: bool) -> Result<(), RobotError> {
        self.inner.set_torque(on)
    }

    fn control_period_s(&self) -> f64 {
        self.inner.control_period_s()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot that counts its steps.
    struct Counter {
        params: RobotParams,
        steps: u32,
    }

    impl Robot for Counter {
        fn params(&self) -> &RobotParams {
            &self.params
        }
        fn reset(&mut self, _seed: Option<u64>) -> Result<Reset, RobotError> {
            Err(RobotError::Link("not needed".into()))
        }
        fn step(&mut self, _targets: &JointTargets) -> Result<Readings, RobotError> {
            self.steps += 1;
            Err(RobotError::Link("stepped".into()))
        }
        fn set_torque(&mut self, _on: bool) -> Result<(), RobotError> {
            Ok(())
        }
    }

    #[test]
    fn once_the_flag_is_set_no_step_runs_but_torque_off_does() {
        let params: RobotParams = serde_json::from_value(
            serde_json::from_str::<serde_json::Value>(include_str!(
                "../../../scenarios/paper.json"
            ))
            .unwrap()["robot"]
                .clone(),
        )
        .unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let mut r = Stoppable::new(Counter { params, steps: 0 }, stop.clone());
        assert!(matches!(r.step(&[0.0; 6]), Err(RobotError::Link(_))));
        stop.store(true, Ordering::SeqCst);
        assert!(matches!(r.step(&[0.0; 6]), Err(RobotError::Interrupted(_))));
        assert!(matches!(r.reset(None), Err(RobotError::Interrupted(_))));
        assert!(r.set_torque(false).is_ok());
        assert_eq!(r.inner().steps, 1);
    }
}
