//! `EmulatorLink`: `SerialRobot` driving an emulator in the same process (for the paper's
//! Figure 14 in `biped figures`).

mod common;

use biped_hw::{Emulator, EmulatorLink, EmulatorOptions, SerialOptions, SerialRobot};
use biped_robot::Robot;
use common::paper;

fn robot(seed: u64) -> SerialRobot {
    let (params, sim) = paper();
    let emulator =
        Emulator::with_options(params.clone(), sim, seed, EmulatorOptions::default()).unwrap();
    SerialRobot::connect(
        Box::new(EmulatorLink::new(emulator)),
        params,
        SerialOptions::emulator(),
    )
    .unwrap()
}

/// A restart reports the emulator's operator dead time (30 s +- 50 %), each step advances
/// one control period with no packet lost, and the same seed gives the same readings.
#[test]
fn restarts_cost_dead_time_and_runs_repeat() {
    let walk = |seed: u64| {
        let mut r = robot(seed);
        let reset = r.reset(None).unwrap();
        assert!(
            (15.0..=45.0).contains(&reset.dead_time_s),
            "{}",
            reset.dead_time_s
        );
        let mut counts = Vec::new();
        for _ in 0..50 {
            counts.push(r.step(&[0.0; 6]).unwrap().encoder_counts);
        }
        let period = r.params().control_period_s;
        assert_eq!(r.stats().packets_lost, 0);
        assert!((r.stats().robot_time_s - 50.0 * period).abs() < 1e-9);
        (reset.dead_time_s, counts)
    };
    assert_eq!(walk(7), walk(7));
    assert_ne!(walk(7).0, walk(8).0, "the dead time is drawn from the seed");
}
