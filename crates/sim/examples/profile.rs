//! A noise-free companion to `benches/sim.rs`: runs one of its cases for a given number of
//! physics steps so that `valgrind --tool=callgrind` can count the instructions, which do not
//! vary with the load of a shared machine as wall time does. Per-step cost is the difference
//! between a run of N steps and a run of 0 (the set-up), divided by N:
//!
//! ```text
//! cargo build -p biped-sim --release --example profile
//! valgrind --tool=callgrind target/release/examples/profile full 3000
//! valgrind --tool=callgrind target/release/examples/profile full 0
//! ```
//!
//! Cases: `full` (`Robot::step` of the standing simulator, as `full/robot_step`), `statue`
//! (bare rapier on the locked robot, as `bare/statue`), `statue_writes` (the statue with a
//! negligible torque written to the seven powered bodies each step); `windings` (the statue
//! whose leg joints carry their windings as rapier motors, set once), `windings_writes` (those
//! motors rewritten every step, as the simulator rewrites them) and `windings_all_writes` (and
//! the torques written too: what the simulator does to rapier each step, without its code). Run from the workspace
//! root or anywhere: the scenario is found from this crate's directory.

// The bench's worlds; it uses STEPS and assert_standing, this does not.
#[allow(dead_code)]
#[path = "../benches/common/mod.rs"]
mod common;

use biped_robot::Robot;
use biped_sim::controllers;
use std::hint::black_box;

fn main() {
    let usage =
        "usage: profile full|statue|statue_writes|windings|windings_writes|windings_all_writes STEPS";
    let mut args = std::env::args().skip(1);
    let case = args.next().expect(usage);
    let steps: usize = args.next().and_then(|s| s.parse().ok()).expect(usage);
    let (robot, sim) = common::paper();
    match case.as_str() {
        "full" => {
            let (mut s, standing) = common::settled();
            let per_period = (s.control_period_s() / s.sim_params().physics_dt_s).round() as usize;
            for _ in 0..steps / per_period {
                black_box(s.step(&controllers::stand(&standing)).unwrap());
            }
            println!("hip height {:.4} m", s.ground_truth().hip_y_m);
        }
        "statue" | "statue_writes" => {
            let (mut world, m) = common::statue(&robot, &sim);
            for k in 0..steps as u64 {
                if case == "statue_writes" {
                    common::write_tiny_torques(&mut world, &m, k);
                }
                world.step();
            }
            println!("hip height {:.4} m", world.bodies[m.torso].translation().y);
        }
        "windings" | "windings_writes" | "windings_all_writes" => {
            let (mut world, m) = common::statue_with_windings(&robot, &sim);
            for k in 0..steps as u64 {
                if case != "windings" {
                    common::write_windings(&mut world, &m, &robot, k);
                }
                if case == "windings_all_writes" {
                    common::write_tiny_torques(&mut world, &m, k);
                }
                world.step();
            }
            println!("hip height {:.4} m", world.bodies[m.torso].translation().y);
        }
        _ => panic!("{usage}"),
    }
}
