// Scratch probe: the ideal gait with optional posture PD on hips and stance ankle.
// args: S T H kp_hip kd_hip kp_ankle threshold_rad lean_rad
use biped_control::gait;
use biped_robot::{Check, Robot, RobotParams, Sensors, SimParams};
use biped_sim::Simulator;

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (s_des, period, height, kp, kd, ka, thr, lean) = (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
    let verbose = a.get(8).copied().unwrap_or(0.0) > 0.0;
    let text = std::fs::read_to_string("scenarios/paper.json").unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let robot: RobotParams = serde_json::from_value(v["robot"].clone()).unwrap();
    let sim: SimParams = serde_json::from_value(v["sim"].clone()).unwrap();
    robot.validate(&Check::new("paper.json").at("robot")).unwrap();
    let mut s = Simulator::new(robot.clone(), sim, 1).unwrap();
    s.reset(Some(1)).unwrap();
    let dt = robot.control_period_s;
    let (mut phase, mut prev_p, mut t) = (0.0f64, 0.0f64, 0.0f64);
    let x0 = s.ground_truth().hip_x_m;
    let mut filt = s.current_targets();
    let mut p: f64 = 0.0;
    let mut se_support = 0usize;
    let mut active = 0usize;
    let mut n = 0usize;
    while t < 120.0 {
        let step = s_des * (t / 2.0).min(1.0);
        let mut q = gait::ideal_joints(&robot, phase, step, height).unwrap();
        // lean: shift the hips forward by bending the ankles (a feedforward forward lean)
        q[2] += lean; q[5] += lean;
        if p.abs() > thr {
            let corr = kp * p + kd * (p - prev_p) / dt;
            q[0] += corr; q[3] += corr;
            q[se_support * 3 + 2] += ka * p;
            active += 1;
        }
        n += 1;
        for i in 0..6 { filt[i] += 0.5 * (q[i] - filt[i]); }
        let r = s.step(&filt).unwrap();
        let se = Sensors::from_counts(&robot, &r.encoder_counts);
        prev_p = p;
        p = se.posture_rad;
        se_support = se.support_leg.index();
        t += dt;
        phase = (phase + dt / period).rem_euclid(1.0);
        let gt = s.ground_truth();
        if let Some(f) = se.failure(&robot) {
            println!("FAIL {:?} at t={:.2}, distance {:.3}, active {:.2}", f, t, gt.hip_x_m - x0, active as f64 / n as f64);
            return;
        }
        if verbose && (t * 100.0).round() as i64 % 20 == 0 {
            println!("t={:.2} ph={:.2} posture={:.3} h={:.3} x={:.3} soles=({:.3},{:.3},{:.2}),({:.3},{:.3},{:.2}) F={:.0},{:.0}", t, phase, p, se.body_height_m, gt.hip_x_m - x0, gt.soles[0].x_m - x0, gt.soles[0].y_m, gt.soles[0].pitch_rad, gt.soles[1].x_m-x0, gt.soles[1].y_m, gt.soles[1].pitch_rad, gt.foot_normal_force_n[0], gt.foot_normal_force_n[1]);
        }
    }
    let gt = s.ground_truth();
    println!("SURVIVED 120 s, distance {:.3} speed {:.3} active {:.2}", gt.hip_x_m - x0, (gt.hip_x_m - x0) / 120.0, active as f64 / n as f64);
}
