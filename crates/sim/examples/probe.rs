// Scratch probe: stand for a while and print sensors vs truth.
use biped_robot::{Check, RobotParams, SimParams, Robot, Sensors};
use biped_sim::Simulator;

fn main() {
    let text = std::fs::read_to_string("scenarios/paper.json").unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).unwrap();
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).unwrap();
    robot.validate(&Check::new("paper.json").at("robot")).unwrap();
    sim.validate(&Check::new("paper.json").at("sim"), robot.control_period_s, robot.pid_period_s).unwrap();
    let mut s = Simulator::new(robot.clone(), sim, 1).unwrap();
    let r = s.reset(Some(1)).unwrap();
    let targets = s.current_targets();
    let torque_on = std::env::args().nth(1).map_or(true, |a| a != "off");
    s.set_torque(torque_on).unwrap();
    let t0 = std::time::Instant::now();
    let mut last = r.readings;
    for k in 0..6000 {
        last = s.step(&targets).unwrap();
        if k % 500 == 0 || k == 5999 {
            let se = Sensors::from_counts(&robot, &last.encoder_counts);
            let gt = s.ground_truth();
            println!("t={:.2} posture={:.4} (true {:.4}) h={:.4} (true {:.4}) feet_f={:.1},{:.1} hand_f=({:.1},{:.1}) soles x {:.4} {:.4} y {:.4} {:.4} fail={:?} E={:.3}",
                last.time_s, se.posture_rad, gt.posture_rad, se.body_height_m, gt.hip_y_m, gt.foot_normal_force_n[0], gt.foot_normal_force_n[1], gt.hand_force_n[0], gt.hand_force_n[1], gt.soles[0].x_m, gt.soles[1].x_m, gt.soles[0].y_m, gt.soles[1].y_m, se.failure(&robot), last.energy_j);
            if se.failure(&robot).is_some() { break; }
        }
    }
    println!("wall {:?}, weight {:.1} N", t0.elapsed(), robot.robot_mass_kg() * 9.81);
}
