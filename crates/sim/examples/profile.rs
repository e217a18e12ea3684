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
//! negligible torque written to the seven powered bodies each step). Run from the workspace
//! root or anywhere: the scenario is found from this crate's directory.

use biped_robot::{Check, Robot, RobotParams, SimParams};
use biped_sim::model::{self, StandingPose};
use biped_sim::{controllers, Simulator};
use std::hint::black_box;

fn main() {
    let usage = "usage: profile full|statue|statue_writes STEPS";
    let mut args = std::env::args().skip(1);
    let case = args.next().expect(usage);
    let steps: usize = args.next().and_then(|s| s.parse().ok()).expect(usage);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("paper.json")).expect("JSON");
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).expect("robot section");
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).expect("sim section");
    robot
        .validate(&Check::new("paper.json").at("robot"))
        .expect("valid robot");
    match case.as_str() {
        "full" => {
            let mut s = Simulator::new(robot, sim, 1).unwrap();
            s.reset(Some(1)).unwrap();
            let standing = s.current_targets();
            for _ in 0..100 {
                s.step(&controllers::stand(&standing)).unwrap();
            }
            let per_period = (s.control_period_s() / s.sim_params().physics_dt_s).round() as usize;
            for _ in 0..steps / per_period {
                black_box(s.step(&controllers::stand(&standing)).unwrap());
            }
            println!("hip height {:.4} m", s.ground_truth().hip_y_m);
        }
        "statue" | "statue_writes" => {
            // As in benches/sim.rs: every leg joint locked at 0 by its limits, settled 1 s.
            let mut locked = robot.clone();
            for joint in [&mut locked.hip, &mut locked.knee, &mut locked.ankle] {
                joint.lower_limit_rad = 0.0;
                joint.upper_limit_rad = 0.0;
            }
            let (mut world, m) = model::build(&locked, &sim, StandingPose { torso_rad: 0.0 });
            for _ in 0..1000 {
                world.step();
            }
            let powered = [
                m.torso,
                m.legs[0].thigh,
                m.legs[0].shank,
                m.legs[0].foot,
                m.legs[1].thigh,
                m.legs[1].shank,
                m.legs[1].foot,
            ];
            for k in 0..steps {
                if case == "statue_writes" {
                    let tiny = if k % 2 == 0 { 1e-3 } else { -1e-3 };
                    for &h in &powered {
                        let body = &mut world.bodies[h];
                        body.reset_torques(false);
                        body.add_torque(tiny, false);
                    }
                }
                world.step();
            }
            println!("hip height {:.4} m", world.bodies[m.torso].translation().y);
        }
        _ => panic!("{usage}"),
    }
}
