//! The `biped` command line, end to end: what a user runs, what it writes, and how it refuses
//! bad input (a one-line error naming what and where, a non-zero exit, nothing half-written).

mod util;

use util::*;

#[test]
fn help_lists_the_commands() {
    let o = biped().arg("--help").output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for c in [
        "sim", "pretrain", "learn", "eval", "figures", "emulate", "ablate", "bench", "export",
    ] {
        assert!(text.contains(c), "--help mentions {c}");
    }
}

#[test]
fn sim_writes_its_outputs_and_is_deterministic() {
    let dir = scratch("sim");
    for out in ["a", "b"] {
        let o = run(
            &dir,
            &[
                "sim",
                "--controller",
                "sway",
                "--duration",
                "3",
                "--seed",
                "5",
                "--out",
                out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = std::fs::read(dir.join("a/trajectory.csv")).unwrap();
    let b = std::fs::read(dir.join("b/trajectory.csv")).unwrap();
    assert_eq!(a, b, "same scenario and seed, same bytes");
    let header = String::from_utf8_lossy(&a)
        .lines()
        .next()
        .unwrap()
        .to_string();
    for col in [
        "t_s",
        "right_hip_rad",
        "shoulder_rad",
        "hand_rad",
        "posture_rad",
        "body_height_m",
        "right_foot_x_m",
        "left_foot_y_m",
        "support_leg_left",
        "energy_j",
        "true_hip_x_m",
        "true_hand_force_y_n",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "trajectory.csv has {col}"
        );
    }
    let s = json(&dir.join("a/summary.json"));
    assert_eq!(s["fell"], false);
    assert!(s["failure_reason"].is_null());
    assert!((s["sim_seconds"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    for key in [
        "wall_seconds",
        "real_time_factor",
        "max_abs_posture_rad",
        "min_body_height_m",
        "energy_j",
    ] {
        assert!(s[key].as_f64().is_some(), "summary has {key}");
    }
    assert_eq!(json(&dir.join("a/scenario.json"))["seed"], 5);
}

#[test]
fn export_writes_mjcf_and_refuses_what_it_cannot_write() {
    let dir = scratch("export");
    let o = run(&dir, &["export", "--mjcf", "model/biped.xml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(dir.join("model/biped.xml")).unwrap();
    assert!(xml.starts_with("<?xml") && xml.trim_end().ends_with("</mujoco>"));
    for part in [
        "<connect name=\"hand\" body1=\"arm\" body2=\"cart\"",
        "name=\"right_knee\" type=\"hinge\" axis=\"0 -1 0\" limited=\"true\" range=\"-2 0\"",
        "<motor name=\"left_hip\" joint=\"left_hip\" gear=\"50\"",
        "timestep=\"0.002\"",
    ] {
        assert!(xml.contains(part), "the model has {part}");
    }
    // An existing file is kept unless --force.
    let o = run(&dir, &["export", "--mjcf", "model/biped.xml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    let o = run(&dir, &["export", "--mjcf", "model/biped.xml", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The sprung cart bars of the hardware scenario add the handle body.
    let hw = biped().args(["scenario", "--hardware"]).output().unwrap();
    std::fs::write(dir.join("hw.json"), &hw.stdout).unwrap();
    let o = run(
        &dir,
        &["export", "--mjcf", "hw.xml", "--scenario", "hw.json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(dir.join("hw.xml")).unwrap();
    assert!(xml.contains("body2=\"handle\""));
    // Bad input: exit 2, the field named, nothing written.
    let rough = edited_scenario(&dir, "rough.json", |v| {
        v["sim"]["world"] = serde_json::json!({"ground_roughness_m": 0.01})
    });
    let bad_mass = edited_scenario(&dir, "mass.json", |v| {
        v["robot"]["thigh"]["mass_kg"] = (-1.0).into()
    });
    for (scenario, named) in [
        (&rough, "sim.world.ground_roughness_m"),
        (&bad_mass, "robot.thigh.mass_kg"),
    ] {
        let o = run(
            &dir,
            &[
                "export",
                "--mjcf",
                "bad.xml",
                "--scenario",
                &scenario.display().to_string(),
            ],
        );
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(stderr(&o).contains(named), "{}", stderr(&o));
        assert!(!dir.join("bad.xml").exists());
    }
    // A path that cannot be written (its directory is a file): exit 3, the path named.
    std::fs::write(dir.join("blocker"), "").unwrap();
    let o = run(&dir, &["export", "--mjcf", "blocker/biped.xml"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("blocker"), "{}", stderr(&o));
}

#[test]
fn with_the_motors_off_the_robot_falls_and_says_when() {
    let dir = scratch("fall");
    let o = run(
        &dir,
        &["sim", "--motors-off", "--duration", "10", "--out", "o"],
    );
    // The run went as asked, but the robot did not stay up: exit 1, as for any fall.
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let s = json(&dir.join("o/summary.json"));
    assert_eq!(s["fell"], true);
    assert!(["posture", "height"].contains(&s["failure_reason"].as_str().unwrap()));
    let t = s["failure_time_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 10.0, "{t}");
}

#[test]
fn bad_input_is_refused_with_one_line_and_writes_nothing() {
    let dir = scratch("bad");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "--scenario".into(),
                edited_scenario(&dir, "unknown.json", |v| {
                    v["robot"]["torso"]["colour"] = "red".into()
                })
                .display()
                .to_string(),
            ],
            "robot.torso.colour",
        ),
        (
            vec![
                "--scenario".into(),
                edited_scenario(&dir, "mass.json", |v| {
                    v["robot"]["torso"]["mass_kg"] = (-1.0).into()
                })
                .display()
                .to_string(),
            ],
            "robot.torso.mass_kg",
        ),
        (
            vec![
                "--scenario".into(),
                edited_scenario(&dir, "dt.json", |v| v["sim"]["physics_dt_s"] = 0.0.into())
                    .display()
                    .to_string(),
            ],
            "sim.physics_dt_s",
        ),
        (
            vec![
                "--scenario".into(),
                dir.join("missing.json").display().to_string(),
            ],
            "missing.json",
        ),
        (vec!["--duration".into(), "-1".into()], "duration"),
        (vec!["--duration".into(), "NaN".into()], "duration"),
    ];
    for (args, named) in cases {
        let (o, out) = run_sim_into_out(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(named),
            "{args:?}: the error names {named}: {err}"
        );
        assert!(files(&out).is_empty(), "{args:?}: nothing written to --out");
    }
}

#[test]
fn figures_25_26_27_and_11() {
    let dir = scratch("figures");
    let o = run(&dir, &["figures", "--only", "25,26,27,11", "--out", "f"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let head = |n: &str| {
        std::fs::read_to_string(dir.join("f").join(n))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert!(head("fig25.csv").starts_with("r,r_hat_range_"));
    assert_eq!(
        head("fig26.csv").split(',').skip(1).collect::<Vec<_>>(),
        ["rmax", "rmin", "r"]
    );
    assert!(head("fig27.csv").starts_with("x,"));
    assert!(head("fig11.csv").starts_with("t_s,right_x_m"));
    for f in ["fig25.png", "fig26.png", "fig27.png", "fig11.png"] {
        let bytes = std::fs::read(dir.join("f").join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f} is a PNG");
    }
    let o = run(&dir, &["figures", "--only", "12", "--out", "g"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Pre-training, a short learning run, a resume, an evaluation, and a damaged checkpoint.
#[test]
fn pretrain_learn_resume_eval() {
    let dir = scratch("learn");
    let o = run(&dir, &["pretrain", "--out", "p"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&dir.join("p/summary.json"));
    assert!(s["cpg_rms_error_rad"].as_f64().unwrap() < 0.05, "{s}");
    for phase in ["cpg", "posture", "critics"] {
        assert!(
            s["phases"][phase]["samples"].as_u64().unwrap() > 0,
            "{phase}"
        );
    }
    for f in [
        "checkpoint.json",
        "fig11.csv",
        "fig19.csv",
        "fig20.csv",
        "fig21.csv",
        "fig19.png",
    ] {
        assert!(dir.join("p").join(f).exists(), "pretrain wrote {f}");
    }
    // A short learning run from the pre-trained checkpoint, then a resume.
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--from",
            "p/checkpoint.json",
            "--max-sim-hours",
            "0.01",
            "--out",
            "l",
        ],
    );
    assert_finished(&o);
    let s = json(&dir.join("l/summary.json"));
    for key in [
        "learned",
        "sim_hours_to_learn",
        "wall_seconds",
        "episodes",
        "longest_walk_s",
        "seed",
    ] {
        assert!(s.get(key).is_some(), "summary has {key}");
    }
    let episodes = s["episodes"].as_u64().unwrap();
    assert!(episodes > 0);
    let curve = std::fs::read_to_string(dir.join("l/fig13.csv")).unwrap();
    assert!(curve.starts_with("learning_time_h,average_walk_s,longest_walk_s"));
    assert_eq!(curve.lines().count() as u64, episodes + 1);
    assert!(std::fs::read_to_string(dir.join("l/fig24.csv"))
        .unwrap()
        .starts_with("learning_time_h,posture_intervention_fraction"));
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--from",
            "l/checkpoint.json",
            "--max-sim-hours",
            "0.02",
            "--out",
            "r",
        ],
    );
    assert_finished(&o);
    assert!(
        json(&dir.join("r/summary.json"))["episodes"]
            .as_u64()
            .unwrap()
            >= episodes,
        "the resumed run counts on"
    );
    // Evaluation of what was learned: it may fall (exit 1), but it measures and draws.
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            "r/checkpoint.json",
            "--duration",
            "6",
            "--out",
            "e",
        ],
    );
    assert_finished(&o);
    let s = json(&dir.join("e/summary.json"));
    for key in [
        "fell",
        "failure_reason",
        "walk_seconds",
        "distance_m",
        "mean_speed_m_s",
        "steps",
        "step_length_m",
        "period_s",
        "max_step_height_m",
        "leg_support_fraction",
        "obstacle_hits",
        "posture_intervention_fraction",
    ] {
        assert!(s.get(key).is_some(), "eval summary has {key}");
    }
    for f in [
        "fig15.csv",
        "fig16.csv",
        "fig17.csv",
        "fig18.csv",
        "fig22.csv",
        "fig23.csv",
        "walk.png",
        "walk.gif",
    ] {
        assert!(dir.join("e").join(f).exists(), "eval wrote {f}");
    }
    // A damaged checkpoint is refused with its name, and nothing is written.
    let text = std::fs::read_to_string(dir.join("r/checkpoint.json")).unwrap();
    std::fs::write(dir.join("cut.json"), &text[..text.len() / 3]).unwrap();
    let o = run(&dir, &["eval", "--checkpoint", "cut.json", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cut.json") && stderr(&o).contains("damaged"),
        "{}",
        stderr(&o)
    );
    assert!(files(&dir.join("x")).is_empty());
}

/// The real serial path through the CLI: `biped emulate` behind a pseudo-terminal, and
/// `biped eval --hw` walking on it.
#[test]
fn emulate_and_walk_over_a_pseudo_terminal() {
    let dir = scratch("hw");
    let o = run(&dir, &["pretrain", "--out", "p"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (mut emulator, port) = spawn_emulator(&dir, &["--seed", "2"]);
    assert!(
        port.starts_with("/dev/"),
        "the first line is the port: {port}"
    );
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            "p/checkpoint.json",
            "--hw",
            &port,
            "--no-pacing",
            "--auto-reset",
            "--duration",
            "3",
            "--episodes",
            "2",
            "--out",
            "e",
        ],
    );
    let _ = emulator.kill();
    let _ = emulator.wait();
    assert_finished(&o);
    let s = json(&dir.join("e/summary.json"));
    assert_eq!(s["episodes"], 2);
    assert!(s["packets_sent"].as_u64().unwrap() > 100);
    // A port that does not exist.
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            "p/checkpoint.json",
            "--hw",
            "/dev/does-not-exist",
            "--out",
            "z",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/dev/does-not-exist"), "{}", stderr(&o));
}
