//! The architecture's rules, checked one by one with hand-made states: each guardian's
//! intervention threshold (just inside: silent; just outside: it acts), the step obstacles,
//! the total critic's weighted average, and the CPG's pre-training accuracy.

use biped_control::context::StepContext;
use biped_control::guardians::{BangBangGuardian, HeightGuardian, PostureGuardian, StepGuardian};
use biped_control::{ControlError, Controller, Guardian, Scenario};
use biped_robot::{FailureReason, FootPose, Leg, Sensors};

fn context(posture_rad: f64, height_m: f64) -> StepContext {
    let foot = FootPose {
        x_m: 0.0,
        y_m: 0.0,
        pitch_rad: 0.0,
    };
    StepContext {
        sensors: Sensors {
            joints_rad: [0.0; 6],
            posture_rad,
            body_height_m: height_m,
            hip_behind_handle_m: -0.4,
            feet: [foot, foot],
            support_leg: Leg::Right,
            double_support: true,
        },
        posture_history_rad: [posture_rad; 3],
        time_s: 1.0,
        phase: 0.25,
        step_length_m: 0.1,
        period_s: 1.2,
        support_leg: Leg::Right,
        energy_j: 0.2,
        cpg_rad: [0.0; 6],
    }
}

#[test]
fn the_posture_guardian_intervenes_just_beyond_pi_over_20() {
    let s = Scenario::paper();
    let mut g = PostureGuardian::new(&s.posture).unwrap();
    let t = s.posture.threshold_rad;
    for (p, acts) in [
        (t - 1e-6, false),
        (t + 1e-6, true),
        (-t + 1e-6, false),
        (-t - 1e-6, true),
        (0.0, false),
    ] {
        let proposal = g.act(&context(p, 0.85)).unwrap();
        assert_eq!(proposal.is_some(), acts, "posture {p}");
        assert_eq!(g.acting(), acts);
        if let Some(p) = proposal {
            // Supporting ankle and both hips, nothing else.
            let named: Vec<usize> = (0..6).filter(|&j| p.joints_rad[j].is_some()).collect();
            assert_eq!(
                named,
                vec![0, 2, 3],
                "right hip, right ankle (support), left hip"
            );
        }
    }
}

#[test]
fn the_height_guardian_intervenes_outside_its_band() {
    let s = Scenario::paper();
    let band = s.height.band_m;
    let mut g = HeightGuardian::new(&s.height, s.robot.control_period_s).unwrap();
    g.begin_episode(&context(0.0, 0.85));
    assert!(
        g.act(&context(0.0, 0.85 - band + 1e-4)).unwrap().is_none(),
        "just inside the band"
    );
    let mut g = HeightGuardian::new(&s.height, s.robot.control_period_s).unwrap();
    g.begin_episode(&context(0.0, 0.85));
    let p = g
        .act(&context(0.0, 0.85 - band - 1e-4))
        .unwrap()
        .expect("just outside the band");
    assert!(p.joints_rad[1].is_some(), "the supporting (right) knee");
    assert_eq!(p.joints_rad.iter().filter(|j| j.is_some()).count(), 1);
}

#[test]
fn the_bang_bang_controller_acts_beyond_pi_over_10_at_the_hips() {
    let s = Scenario::paper();
    let mut g = BangBangGuardian::new(&s.bang_bang, s.posture.clip_rad).unwrap();
    let t = s.bang_bang.threshold_rad;
    assert!(g.act(&context(t - 1e-6, 0.85)).unwrap().is_none());
    let p = g
        .act(&context(t + 1e-3, 0.85))
        .unwrap()
        .expect("beyond pi/10");
    // A backward lean flexes both hips by the bang-bang amplitude.
    assert!((p.joints_rad[0].unwrap() - s.bang_bang.hip_action_rad).abs() < 1e-9);
    assert!((p.joints_rad[3].unwrap() - s.bang_bang.hip_action_rad).abs() < 1e-9);
    let p = g.act(&context(-t - 1e-3, 0.85)).unwrap().unwrap();
    assert!((p.joints_rad[0].unwrap() + s.bang_bang.hip_action_rad).abs() < 1e-9);
}

#[test]
fn obstacles_sit_between_the_footholds_and_move_at_the_desired_speed() {
    let s = Scenario::paper();
    let mut g = StepGuardian::new(&s.step);
    let ctx = context(0.0, 0.85);
    // The pattern is anchored on the free (left) foot as its swing begins, here under the hip:
    // a gap centre.
    g.anchor_on_support(&ctx);
    let length = g.obstacle_length_m(0.1);
    assert!((length - s.step.obstacle_length_per_step * 0.1).abs() < 1e-12);
    let low = s.step.obstacle_height_m / 2.0;
    assert!(!g.in_obstacle(&ctx, 0.0, low), "a foothold is in a gap");
    assert!(
        g.in_obstacle(&ctx, 0.05, low),
        "half a step ahead is an obstacle"
    );
    assert!(g.in_obstacle(&ctx, -0.05, low), "and half a step behind");
    assert!(
        !g.in_obstacle(&ctx, 0.05, s.step.obstacle_height_m + 1e-3),
        "above it is clear"
    );
    assert!(
        !g.in_obstacle(&ctx, 0.05 + length / 2.0 + 1e-3, low),
        "just past its end is clear"
    );
    // A hit is -1 once, when the free (left) foot enters.
    let mut hit = ctx;
    hit.sensors.feet[1] = FootPose {
        x_m: 0.05,
        y_m: low,
        pitch_rad: 0.0,
    };
    assert_eq!(g.critique(&hit, None).unwrap(), Some(-1.0));
    assert_eq!(
        g.critique(&hit, None).unwrap(),
        Some(0.0),
        "counted once per entry"
    );
    assert_eq!(g.hits(), 1);
    // 0.15 s later the pattern has moved back by 2 S / T x 0.15 s = 2.5 cm.
    let mut later = ctx;
    later.time_s += 0.15;
    assert!(
        !g.in_obstacle(&later, -0.025, low),
        "the gap moved back with the ground"
    );
    assert!(g.in_obstacle(&later, 0.025, low));
}

/// A guardian that always returns the same critique.
struct Fixed(&'static str, f64);
impl Guardian for Fixed {
    fn name(&self) -> &'static str {
        self.0
    }
    fn critique(
        &mut self,
        _: &StepContext,
        _: Option<FailureReason>,
    ) -> Result<Option<f64>, ControlError> {
        Ok(Some(self.1))
    }
}

#[test]
fn the_total_critic_is_the_weighted_average_of_the_critics() {
    let mut s = Scenario::paper();
    s.posture.enabled = false;
    s.height.enabled = false;
    s.step.enabled = false;
    s.energy.enabled = false;
    s.bang_bang.enabled = true;
    let mut c = Controller::new(&s, 1).unwrap();
    c.register(Box::new(Fixed("a", -1.0)), 3.0);
    c.register(Box::new(Fixed("b", 0.5)), 1.0);
    c.register(Box::new(Fixed("silent", 100.0)), 0.0);
    let sensors = context(0.0, 0.85).sensors;
    c.begin_episode(&sensors, &[0.0; 6]);
    c.step(&sensors, 0.0, 0.0, 0.0, 0.0).unwrap();
    let total = c.last_record().unwrap().judgement.total_critic;
    assert!(
        (total - (3.0 * -1.0 + 1.0 * 0.5) / 4.0).abs() < 1e-12,
        "{total}"
    );
}

#[test]
fn the_pretrained_cpg_follows_the_ideal_gait_off_its_grid() {
    let s = Scenario::paper();
    let mut cpg =
        biped_control::cpg::Cpg::new(&s.cpg.size, s.cpg.phase_shifts, s.cpg.alpha).unwrap();
    let report = cpg
        .pretrain(&s.robot, s.gait.step_height_m, &s.pretrain, 7, &mut |_| {})
        .unwrap();
    assert!(report.held_out_rms_error_rad < 0.05, "{report:?}");
    assert!(report.samples > 10_000);
}
