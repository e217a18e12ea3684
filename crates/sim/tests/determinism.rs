//! Determinism (every random draw from a seeded generator): the same scenario and
//! seed give the same trajectory bit for bit, whether from a fresh simulator or from one reset
//! after another run, and a different seed gives a different one (the seed reaches the start
//! perturbation and, on the emulated hardware, the encoder noise). Compared over 10 s of the sway controller: every control period's readings
//! (time, counts, currents, energy, status) and ground truth, as raw bits. Learning results
//! and the paper's figures are only reproducible if this holds.

mod common;

use biped_robot::{Readings, Robot};
use biped_sim::{controllers, GroundTruth, Simulator};

/// Everything a run produced, as bits, one entry per control period.
fn bits(readings: &Readings, truth: &GroundTruth) -> Vec<u64> {
    let mut v = vec![readings.time_s.to_bits(), readings.energy_j.to_bits()];
    v.extend(readings.encoder_counts.iter().map(|&c| c as u32 as u64));
    v.extend(readings.motor_current_a.iter().map(|c| c.to_bits()));
    let s = readings.status;
    v.push(
        u64::from(s.torque_on)
            | u64::from(s.fault) << 1
            | u64::from(s.watchdog_tripped) << 2
            | u64::from(s.estop) << 3,
    );
    v.extend(
        [
            truth.time_s,
            truth.hip_x_m,
            truth.hip_y_m,
            truth.posture_rad,
            truth.handle_x_m,
            truth.handle_y_m,
            truth.cart_pitch_rad,
        ]
        .map(f64::to_bits),
    );
    v.extend(truth.joint_angles_rad.iter().map(|a| a.to_bits()));
    for sole in truth.soles {
        v.extend([sole.x_m, sole.y_m, sole.pitch_rad].map(f64::to_bits));
    }
    v.extend(
        truth
            .foot_normal_force_n
            .iter()
            .chain(&truth.hand_force_n)
            .map(|f| f.to_bits()),
    );
    v
}

/// Reset `sim` with `seed` and sway it for 10 s.
fn sway_run(sim: &mut Simulator, seed: u64) -> Vec<Vec<u64>> {
    let reset = sim.reset(Some(seed)).unwrap();
    let standing = sim.current_targets();
    let mut run = vec![bits(&reset.readings, &sim.ground_truth())];
    for k in 0..common::periods(sim, 10.0) {
        let t = (k + 1) as f64 * sim.control_period_s();
        let readings = sim.step(&controllers::sway(&standing, t)).unwrap();
        run.push(bits(&readings, &sim.ground_truth()));
    }
    run
}

fn first_difference(a: &[Vec<u64>], b: &[Vec<u64>]) -> Option<usize> {
    a.iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .or(if a.len() == b.len() {
            None
        } else {
            Some(a.len().min(b.len()))
        })
}

#[test]
fn same_seed_same_bits_different_seed_different_run() {
    let (robot, sim) = common::paper_params();
    let mut first = Simulator::new(robot.clone(), sim.clone(), common::SEED).unwrap();
    let a = sway_run(&mut first, common::SEED);
    // The same simulator again, after a run (a reset must leave nothing behind) ...
    let b = sway_run(&mut first, common::SEED);
    // ... and a fresh one, built with a different construction seed, which reset overrides.
    let mut second = Simulator::new(robot, sim, 99).unwrap();
    let c = sway_run(&mut second, common::SEED);
    assert_eq!(
        first_difference(&a, &b),
        None,
        "a reset simulator repeats its run"
    );
    assert_eq!(
        first_difference(&a, &c),
        None,
        "a fresh simulator repeats the run"
    );
    let d = sway_run(&mut second, common::SEED + 1);
    assert_eq!(
        first_difference(&a, &d),
        Some(0),
        "another seed starts from another lean"
    );
}

/// The emulated hardware draws encoder noise from the seeded generator every period, and
/// carries latency and backlash state: still the same bits from the same seed.
#[test]
fn the_noisy_emulated_hardware_is_deterministic_too() {
    let (robot, sim) = common::hardware_params();
    assert!(sim.imperfections.encoder_noise_counts > 0.0);
    let mut first = Simulator::new(robot.clone(), sim.clone(), common::SEED).unwrap();
    let a = sway_run(&mut first, common::SEED);
    let mut second = Simulator::new(robot, sim, common::SEED).unwrap();
    let b = sway_run(&mut second, common::SEED);
    assert_eq!(first_difference(&a, &b), None, "same seed, same noisy run");
    let c = sway_run(&mut second, common::SEED + 1);
    assert_eq!(
        first_difference(&a, &c),
        Some(0),
        "another seed, other noise"
    );
}
