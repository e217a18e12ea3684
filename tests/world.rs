//! A world that pushes back, through the command line: `biped sim --controller stand`
//! rides out a small shove at the torso and falls, saying why, under a large one, forward or
//! back; and the honest robot's bad input (a negative current limit, a slope past 15 degrees,
//! a push after the run ends, a physics step that would never finish) is refused with exit 2
//! and a message naming the field.
//!
//! Measured with the embedded scenario and seed 1 (10 s runs, push at 2 s): the standing robot
//! survives forward pushes up to 4.5 N s and falls (posture) from 5 N s; backward it survives
//! 3 N s and falls from 4 N s. The test uses 2 N s, 10 N s and -5 N s, clear of both edges.

mod util;

use util::*;

/// `biped sim --controller stand --push 2:J` for 10 s: its summary.json and exit code.
fn stand_pushed(dir: &std::path::Path, impulse_n_s: &str) -> (serde_json::Value, Option<i32>) {
    let out = format!("push{impulse_n_s}");
    let push = format!("2:{impulse_n_s}");
    let o = run(
        dir,
        &[
            "sim",
            "--controller",
            "stand",
            "--duration",
            "10",
            "--push",
            &push,
            "--out",
            &out,
        ],
    );
    assert_finished(&o);
    (json(&dir.join(out).join("summary.json")), o.status.code())
}

#[test]
fn the_standing_robot_survives_a_small_push_and_falls_under_a_large_one() {
    let dir = scratch("push");
    let (s, code) = stand_pushed(&dir, "2");
    assert_eq!(code, Some(0), "a 2 N s push is ridden out: {s}");
    assert_eq!(s["fell"], false);
    assert!(s["failure_reason"].is_null());
    // The push happened and moved the robot: it leaned further than standing still does.
    assert!(
        s["max_abs_posture_rad"].as_f64().unwrap() > 0.015,
        "the push was felt: {s}"
    );

    for impulse in ["10", "-5"] {
        let (s, code) = stand_pushed(&dir, impulse);
        assert_eq!(code, Some(1), "a {impulse} N s push throws it: {s}");
        assert_eq!(s["fell"], true);
        assert_eq!(s["failure_reason"], "posture", "{impulse} N s: {s}");
        let t = s["failure_time_s"].as_f64().unwrap();
        assert!(
            t > 2.0 && t < 10.0,
            "{impulse} N s: falls after the push: {t}"
        );
        let scenario = json(&dir.join(format!("push{impulse}")).join("scenario.json"));
        assert_eq!(
            scenario["sim"]["world"]["pushes"][0]["impulse_n_s"].as_f64(),
            impulse.parse().ok(),
            "scenario.json records the push"
        );
    }
}

#[test]
fn bad_world_and_motor_input_is_refused_naming_the_field() {
    let dir = scratch("bad-world");
    let scenario = |name: &str, edit: fn(&mut serde_json::Value)| -> Vec<String> {
        vec![
            "--scenario".into(),
            edited_scenario(&dir, name, edit).display().to_string(),
        ]
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            scenario("limit.json", |v| {
                v["robot"]["knee"]["amplifier"]["continuous_current_a"] = (-1.0).into()
            }),
            "robot.knee.amplifier.continuous_current_a",
        ),
        (
            scenario("peak.json", |v| {
                v["robot"]["hip"]["amplifier"]["peak_current_a"] = (-15.0).into()
            }),
            "robot.hip.amplifier.peak_current_a",
        ),
        (
            vec!["--slope-deg".into(), "16".into()],
            "sim.world.slope_deg",
        ),
        (
            vec!["--slope-deg".into(), "-15.5".into()],
            "sim.world.slope_deg",
        ),
        (
            vec!["--ankle-encoder-zero-rad".into(), "0.25".into()],
            "sim.imperfections.ankle_encoder_zero_rad",
        ),
        (
            scenario("slope.json", |v| {
                v["sim"]["world"]["slope_deg"] = 20.0.into()
            }),
            "sim.world.slope_deg",
        ),
        (
            vec![
                "--duration".into(),
                "10".into(),
                "--push".into(),
                "500:1".into(),
            ],
            "sim.world.pushes[0].time_s",
        ),
        (
            scenario("dt.json", |v| v["sim"]["physics_dt_s"] = 1e-9.into()),
            "sim.physics_dt_s",
        ),
    ];
    for (args, named) in cases {
        let started = std::time::Instant::now();
        let (o, out) = run_sim_into_out(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(named),
            "{args:?}: the error names {named}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert!(files(&out).is_empty(), "{args:?}: nothing written to --out");
        // Refused before anything runs (1e-9 s steps used to be accepted and hang).
        assert!(
            started.elapsed().as_secs_f64() < 5.0,
            "{args:?}: refused at once"
        );
    }
}
