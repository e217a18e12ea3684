//! How well does the pre-trained CPG walk by itself? The CPG is pre-trained by LMS on the
//! ideal gait (section 4.1), then driven open loop (no guardians, no learning) through the
//! actor's low-pass filter, with a constant offset added to both ankles (a forward lean);
//! it prints how long the robot walks. With `ideal = 1` the ideal gait itself is driven
//! instead of the CMAC. This is the measurement behind scenarios/symmetric-cpg.json: with a
//! phase resolution of 10 the pre-trained CMAC walks at one ankle offset only, with 12 (a
//! multiple of the 4 layers) over a range of offsets, as the ideal gait does.
//!
//! `cargo run --release -p biped-control --example cpg_probe -- <ankle offset rad> <ideal 0|1> <phase resolution> [balanced 0|1]`
use biped_control::{cpg::Cpg, Scenario};
use biped_robot::{Robot, Sensors};
use biped_sim::Simulator;

fn main() {
    let s = Scenario::paper();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (offset, ideal, res) = (args[0], args[1] > 0.0, args[2] as usize);
    let shifts = if args.get(3).copied().unwrap_or(0.0) > 0.0 {
        biped_control::scenario::PhaseShifts::Balanced
    } else {
        biped_control::scenario::PhaseShifts::Uniform
    };
    let mut size = s.cpg.size.clone();
    size.resolutions[0] = res;
    let mut cpg = Cpg::new(&size, shifts, 0.0).unwrap();
    let r = cpg
        .pretrain(&s.robot, s.gait.step_height_m, &s.pretrain, 1, &mut |_| {})
        .unwrap();
    // Each leg's stance-phase mean knee error against the ideal gait at the scenario's S.
    let mut knee = [0.0f64; 2];
    for i in 0..50 {
        let u = i as f64 / 100.0;
        for (leg, phase) in [(0usize, u), (1, u + 0.5)] {
            let a = cpg
                .peek(phase, s.gait.period_s, s.gait.step_length_m)
                .unwrap();
            let b = biped_control::gait::ideal_joints(
                &s.robot,
                phase,
                s.gait.step_length_m,
                s.gait.step_height_m,
            )
            .unwrap();
            knee[leg] += (a[3 * leg + 1] - b[3 * leg + 1]) / 50.0;
        }
    }
    println!(
        "stance knee error (CPG - ideal): right {:.3} rad, left {:.3} rad",
        knee[0], knee[1]
    );
    let mut sim = Simulator::new(s.robot.clone(), s.sim.clone(), 1).unwrap();
    sim.reset(Some(1)).unwrap();
    let dt = s.robot.control_period_s;
    let mut filt = sim.current_targets();
    let blend = 1.0 - (-std::f64::consts::TAU * s.actor.filter_cutoff_hz * dt).exp();
    let mut t = 0.0f64;
    let x0 = sim.ground_truth().hip_x_m;
    while t < 120.0 {
        let step = s.gait.step_length_m * (t / 2.0).min(1.0);
        let phase = (t / s.gait.period_s).rem_euclid(1.0);
        let mut q = if ideal {
            biped_control::gait::ideal_joints(&s.robot, phase, step, 0.03).unwrap()
        } else {
            cpg.peek(phase, s.gait.period_s, step).unwrap()
        };
        q[2] += offset;
        q[5] += offset;
        for i in 0..6 {
            filt[i] += blend * (q[i] - filt[i]);
        }
        let rd = sim.step(&filt).unwrap();
        t += dt;
        let se = Sensors::from_counts(&s.robot, &rd.encoder_counts);
        if let Some(f) = se.failure(&s.robot) {
            println!("offset {offset} ideal {ideal} res {res} {shifts:?} (rms {:.3}): FAIL {:?} at {:.2} s, distance {:.2}", r.held_out_rms_error_rad, f, t, sim.ground_truth().hip_x_m - x0);
            return;
        }
    }
    println!("offset {offset} ideal {ideal} res {res} {shifts:?} (rms {:.3}): SURVIVED 120 s, distance {:.2}", r.held_out_rms_error_rad, sim.ground_truth().hip_x_m - x0);
}
