//! The `biped` command line, end to end: what a user runs, what it writes, and how it refuses
//! bad input (a one-line error naming what and where, a non-zero exit, nothing half-written).

mod util;

use std::time::Duration;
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
    assert_manifest_lists_every_file(&dir.join("a"));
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

/// A scenario file may extend another (`"extends"`) and give only what it changes: a run of
/// it records the whole resolved scenario, which `biped scenario --resolved` prints; what it
/// extends that cannot be resolved is bad input (exit 2, one line, the files named).
#[test]
fn scenario_overlays_resolve_and_their_errors_name_the_files() {
    let dir = scratch("overlays");
    let shipped =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/symmetric-cpg.json");
    let shipped = shipped.display().to_string();
    let o = run(&dir, &["scenario", "--resolved", &shipped]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o2 = run(
        &dir,
        &[
            "sim",
            "--duration",
            "0.5",
            "--scenario",
            &shipped,
            "--out",
            "s",
        ],
    );
    assert!(o2.status.success(), "{}", stderr(&o2));
    assert_eq!(
        o.stdout,
        std::fs::read(dir.join("s/scenario.json")).unwrap(),
        "--resolved prints what a run records"
    );
    let resolved: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        resolved["cpg"]["size"]["resolutions"],
        serde_json::json!([12, 10, 10])
    );
    assert!(resolved.get("extends").is_none());
    // An overlay of the shipped file, by path relative to the overlay's own directory.
    std::fs::create_dir_all(dir.join("mine")).unwrap();
    std::fs::copy(&shipped, dir.join("symmetric-cpg.json")).unwrap();
    std::fs::write(
        dir.join("mine/short.json"),
        r#"{"extends": "../symmetric-cpg.json", "name": "short", "gait": {"step_length_m": 0.08}, "why": {"gait.step_length_m": "Shorter steps."}}"#,
    )
    .unwrap();
    let o = run(
        &dir,
        &["sim", "--duration", "0.5", "--scenario", "mine/short.json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let written = json(&dir.join("results/runs/sim-short-seed1/scenario.json"));
    assert_eq!(written["gait"]["step_length_m"], 0.08);
    assert_eq!(
        written["cpg"]["size"]["resolutions"],
        serde_json::json!([12, 10, 10])
    );
    // What cannot be resolved.
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
    write("typo.json", r#"{"extends": "papr"}"#);
    write("gone.json", r#"{"extends": "nowhere.json"}"#);
    write("a.json", r#"{"extends": "b.json"}"#);
    write("b.json", r#"{"extends": "a.json"}"#);
    write("list.json", "[]");
    write("on-list.json", r#"{"extends": "list.json"}"#);
    for (file, named) in [
        ("typo.json", vec!["typo.json", "papr", "embedded: paper"]),
        (
            "gone.json",
            vec!["gone.json", "nowhere.json", "cannot be read"],
        ),
        ("a.json", vec!["cycle", "a.json -> b.json -> a.json"]),
        ("on-list.json", vec!["list.json", "not an object"]),
    ] {
        for args in [
            vec!["scenario", "--resolved", file],
            vec!["sim", "--scenario", file, "--out", "bad"],
        ] {
            let o = run(&dir, &args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let err = stderr(&o);
            assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
            for n in &named {
                assert!(err.contains(n), "{args:?}: names {n}: {err}");
            }
            assert!(!dir.join("bad").exists(), "{args:?}: nothing written");
        }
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
    assert_manifest_lists_every_file(&dir.join("f"));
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
    assert_manifest_lists_every_file(&dir.join("p"));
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
    assert_manifest_lists_every_file(&dir.join("e"));
    assert_manifest_lists_every_file(&dir.join("l"));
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

/// `--force` removes only the files its run's manifest lists: files put beside a run stay.
#[test]
fn force_replaces_only_the_files_the_run_wrote() {
    let dir = scratch("force-own");
    let sim = ["sim", "--duration", "0.5", "--out", "proj"];
    let o = run(&dir, &sim);
    assert!(o.status.success(), "{}", stderr(&o));
    let mine = ["README.md", "data.csv", "config.json", "logo.png"];
    for f in mine {
        std::fs::write(dir.join("proj").join(f), f).unwrap();
    }
    // Without --force the earlier run is refused; with it, only the run's own files go.
    let o = run(&dir, &sim);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    let o = run(&dir, &[&sim[..], &["--force"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    for f in mine {
        let kept = std::fs::read_to_string(dir.join("proj").join(f));
        assert_eq!(
            kept.ok().as_deref(),
            Some(f),
            "{f} was not the run's to remove"
        );
    }
    let listed = manifest(&dir.join("proj"));
    for f in ["scenario.json", "summary.json", "trajectory.csv"] {
        assert!(listed.contains(&f.to_string()), "{f} in {listed:?}");
    }
    assert!(mine.iter().all(|f| !listed.contains(&f.to_string())));
}

/// A directory that holds files but no run manifest is no run's: refused, --force or not,
/// and left exactly as it was; an empty directory is fine.
#[test]
fn a_directory_of_files_no_run_wrote_is_refused_even_with_force() {
    let dir = scratch("force-foreign");
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("README.md"), "mine").unwrap();
    std::fs::write(foreign.join("data.csv"), "1,2").unwrap();
    for force in [false, true] {
        let mut args = vec!["sim", "--duration", "0.5", "--out", "foreign"];
        if force {
            args.push("--force");
        }
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("no biped run wrote") && stderr(&o).contains("README.md"),
            "{}",
            stderr(&o)
        );
        assert_eq!(files(&foreign), ["README.md", "data.csv"], "left as it was");
    }
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    let o = run(&dir, &["sim", "--duration", "0.5", "--out", "empty"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `--force` never removes a file the command reads, even one an earlier run in that
/// directory wrote: `eval` and `robustness` of the checkpoint in their own `--out`, `sim` of a
/// scenario kept there.
#[test]
fn force_never_removes_an_input_of_the_command() {
    let dir = scratch("force-inputs");
    let pretrained = quick_checkpoint();
    let before = std::fs::read(&pretrained).unwrap();
    for (out, command) in [
        ("cpy", vec!["eval", "--duration", "1", "--no-pictures"]),
        ("cpy2", vec!["robustness", "--episodes", "1", "--jobs", "2"]),
    ] {
        copy_dir(pretrained.parent().unwrap(), &dir.join(out));
        let checkpoint = format!("{out}/checkpoint.json");
        let mut args = command.clone();
        args.extend(["--checkpoint", &checkpoint, "--out", out, "--force"]);
        let o = run(&dir, &args);
        assert_finished(&o);
        assert_eq!(
            std::fs::read(dir.join(&checkpoint)).ok(),
            Some(before.clone()),
            "{command:?} kept its checkpoint"
        );
        assert!(dir.join(out).join("summary.json").exists());
    }
    // A learning run resumed in its own directory saves its checkpoint over the one it read.
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--from",
            "cpy/checkpoint.json",
            "--max-sim-hours",
            "0.001",
            "--out",
            "cpy",
            "--force",
        ],
    );
    assert_finished(&o);
    assert_eq!(
        json(&dir.join("cpy/checkpoint.json"))["stage"],
        "learned_sim"
    );
    // A scenario kept beside a run.
    let o = run(&dir, &["sim", "--duration", "0.5", "--out", "sd"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::copy(
        edited_scenario(&dir, "s.json", |_| {}),
        dir.join("sd/my-scenario.json"),
    )
    .unwrap();
    let o = run(
        &dir,
        &[
            "sim",
            "--duration",
            "0.5",
            "--scenario",
            "sd/my-scenario.json",
            "--out",
            "sd",
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("sd/my-scenario.json").exists());
}

/// One run at a time in a directory: a second run into it is refused with exit 2 naming the
/// process that holds it; once that run has ended, its lock is taken over.
#[test]
fn a_second_run_into_a_busy_directory_is_refused_naming_the_holder() {
    let dir = scratch("lock");
    let mut first = spawn(&dir, &["sim", "--duration", "100000", "--out", "busy"]);
    wait_for_lock(&mut first, &dir.join("busy"));
    for force in [false, true] {
        let mut args = vec!["sim", "--duration", "0.5", "--out", "busy"];
        if force {
            args.push("--force");
        }
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let holder = format!("PID {}", first.id());
        assert!(stderr(&o).contains(&holder), "{}", stderr(&o));
    }
    signal(&first, "INT");
    let (code, err) = finish_within(&mut first, Duration::from_secs(20), "the first sim");
    assert_eq!(code, Some(130), "{err}");
    let s = json(&dir.join("busy/summary.json"));
    assert_eq!(
        s["interrupted"], true,
        "the first run's outputs are its own"
    );
    // Its lock file stays, naming a process that has ended: the next run takes it over.
    let o = run(
        &dir,
        &["sim", "--duration", "0.5", "--out", "busy", "--force"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(json(&dir.join("busy/summary.json"))["interrupted"], false);
}

/// Scenarios and checkpoints are read only if they are regular files within their size
/// limits: a FIFO, a device or a directory is refused at once (exit 2), never read or waited
/// on.
#[test]
fn inputs_that_are_not_regular_files_or_too_large_are_refused_at_once() {
    let dir = scratch("inputs");
    let made = std::process::Command::new("mkfifo")
        .arg(dir.join("fifo"))
        .status()
        .unwrap();
    assert!(made.success(), "mkfifo");
    std::fs::create_dir_all(dir.join("a-dir")).unwrap();
    let big = |name: &str, bytes: u64| {
        let f = std::fs::File::create(dir.join(name)).unwrap();
        f.set_len(bytes).unwrap();
        name.to_string()
    };
    let big_scenario = big("big-scenario.json", 5 << 20);
    let big_checkpoint = big("big-checkpoint.json", 65 << 20);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["sim", "--scenario", "fifo"], "FIFO"),
        (
            vec!["sim", "--scenario", "/dev/urandom"],
            "character device",
        ),
        (vec!["sim", "--scenario", "a-dir"], "directory"),
        (vec!["sim", "--scenario", &big_scenario], "4 MiB"),
        (vec!["eval", "--checkpoint", "fifo"], "FIFO"),
        (
            vec!["eval", "--checkpoint", "/dev/zero"],
            "character device",
        ),
        (vec!["eval", "--checkpoint", &big_checkpoint], "64 MiB"),
        (vec!["robustness", "--checkpoint", "fifo"], "FIFO"),
        (vec!["learn", "--sim", "--from", "fifo"], "FIFO"),
    ];
    for (args, says) in cases {
        let mut all = args.clone();
        all.extend(["--out", "o"]);
        let mut child = spawn(&dir, &all);
        let (code, err) = finish_within(&mut child, Duration::from_secs(10), &format!("{all:?}"));
        assert_eq!(code, Some(2), "{all:?}: {err}");
        assert!(err.contains(says), "{all:?}: names {says}: {err}");
        assert!(files(&dir.join("o")).is_empty(), "{all:?}: nothing written");
    }
}

/// `eval --hw` walks a robot in the world it is in: the flags that change the simulated world
/// (or draw its pictures) are refused before any port is opened.
#[test]
fn eval_on_a_robot_refuses_the_simulated_world_flags() {
    let dir = scratch("hw-flags");
    for flag in [
        vec!["--push", "2:5"],
        vec!["--slope-deg", "5"],
        vec!["--ground-roughness-m", "0.01"],
        vec!["--ankle-encoder-zero-rad", "0.01"],
        vec!["--no-pictures"],
    ] {
        let mut args = vec![
            "eval",
            "--checkpoint",
            "c.json",
            "--hw",
            "/dev/does-not-exist",
            "--out",
            "o",
        ];
        args.extend(flag.iter().copied());
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{flag:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(flag[0]) && err.contains("--hw"),
            "{flag:?}: {err}"
        );
        assert!(
            !err.contains("does-not-exist"),
            "refused before the port: {err}"
        );
    }
}

/// A checkpoint's values are range-checked as a scenario's are, naming the file and the field.
#[test]
fn checkpoint_values_out_of_range_are_refused_naming_file_and_field() {
    let dir = scratch("checkpoint-ranges");
    let good: serde_json::Value = json(&quick_checkpoint());
    let cases: Vec<(&str, fn(&mut serde_json::Value), &str)> = vec![
        (
            "walking.json",
            |v| v["progress"]["walking_s"] = (-1e9).into(),
            "progress.walking_s",
        ),
        (
            "alpha.json",
            |v| v["controller"]["episode_search"]["alpha"] = (-5.0).into(),
            "controller.episode_search.alpha",
        ),
        (
            "weight.json",
            |v| v["controller"]["cpg"]["weights"][0] = 1e308.into(),
            "controller.cpg.weights[0]",
        ),
        (
            "critic.json",
            |v| {
                v["controller"]["guardians"]["posture"]["critic"]["cmac"]["weights"][3] =
                    (-1e300).into()
            },
            "controller.guardians.posture.critic.cmac.weights[3]",
        ),
        (
            "version.json",
            |v| v["format_version"] = "2".into(),
            "format version \"2\"",
        ),
    ];
    for (file, edit, field) in cases {
        let mut v = good.clone();
        edit(&mut v);
        std::fs::write(dir.join(file), v.to_string()).unwrap();
        for command in [
            vec!["learn", "--sim", "--max-sim-hours", "0.001", "--from", file],
            vec!["eval", "--checkpoint", file],
        ] {
            let mut args = command.clone();
            args.extend(["--out", "o"]);
            let o = run(&dir, &args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(err.contains(file) && err.contains(field), "{args:?}: {err}");
            assert!(!err.contains("version 0"), "{err}");
            assert!(
                files(&dir.join("o")).is_empty(),
                "{args:?}: nothing written"
            );
        }
    }
    // A scenario whose CPG is sized otherwise than the checkpoint's: both files named.
    let resized = edited_scenario(&dir, "resized.json", |v| {
        v["cpg"]["size"]["resolutions"] = serde_json::json!([12, 10, 10])
    });
    let checkpoint = quick_checkpoint();
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--from",
            checkpoint.to_str().unwrap(),
            "--scenario",
            resized.to_str().unwrap(),
            "--out",
            "o",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("resized.json")
            && err.contains(checkpoint.to_str().unwrap())
            && err.contains("CPG CMAC is configured differently"),
        "{err}"
    );
}

/// The hint about `--max-sim-hours` goes with `--max-hours` alone.
#[test]
fn a_hardware_flag_given_to_learn_sim_gets_only_its_own_hint() {
    let dir = scratch("hints");
    for (flag, hint) in [
        (vec!["--max-hours", "1"], true),
        (vec!["--auto-reset"], false),
        (vec!["--baud", "9600"], false),
        (vec!["--no-pacing"], false),
    ] {
        let mut args = vec!["learn", "--sim", "--out", "o"];
        args.extend(flag.iter().copied());
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{flag:?}");
        assert_eq!(
            stderr(&o).contains("--max-sim-hours"),
            hint,
            "{flag:?}: {}",
            stderr(&o)
        );
    }
}

/// `--pretrain all|cpg|none` (section 4.1's phases, or section 4.3's start from the CPG
/// alone) is taken by every command that pre-trains, overrides the scenario's
/// `pretrain.scope`, is recorded in `scenario.json`, and a bad value, as flag or field, is
/// refused in one line naming it, before anything is written.
#[test]
fn pretrain_scope_as_flag_and_field_recorded_and_bad_values_refused() {
    let dir = scratch("pretrain-scope");
    let bad_field = edited_scenario(&dir, "half.json", |v| {
        v["pretrain"]["scope"] = "half".into()
    });
    let bad_field = bad_field.display().to_string();
    let refused: Vec<(Vec<&str>, &str)> = vec![
        (vec!["learn", "--sim", "--pretrain", "half"], "--pretrain"),
        (
            vec!["bench", "--seeds", "1", "--pretrain", "CPG"],
            "--pretrain",
        ),
        (
            vec!["ablate", "--seeds", "1", "--pretrain", ""],
            "--pretrain",
        ),
        (
            vec!["figures", "--only", "25", "--pretrain", "no"],
            "--pretrain",
        ),
        (
            vec!["learn", "--sim", "--scenario", &bad_field],
            "pretrain.scope",
        ),
        (
            vec!["learn", "--sim", "--from", "x.json", "--pretrain", "cpg"],
            "--pretrain cpg does nothing with --from",
        ),
    ];
    for (args, named) in refused {
        let mut all = args.clone();
        all.extend(["--out", "refused"]);
        let o = run(&dir, &all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(named), "{args:?} names {named}: {err}");
        let first = err.lines().next().unwrap_or_default();
        assert!(
            first.contains(named),
            "{args:?}: said in its first line: {err}"
        );
        assert!(
            files(&dir.join("refused")).is_empty(),
            "{args:?}: nothing written"
        );
    }
    // The flag overrides the scenario's field, and scenario.json records what ran.
    let cpg_field = edited_scenario(&dir, "cpg.json", |v| v["pretrain"]["scope"] = "cpg".into());
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--scenario",
            &cpg_field.display().to_string(),
            "--pretrain",
            "none",
            "--max-sim-hours",
            "0.01",
            "--out",
            "none",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "nothing pre-trained: not learned");
    assert_eq!(
        json(&dir.join("none/scenario.json"))["pretrain"]["scope"],
        "none"
    );
    let checkpoint = json(&dir.join("none/checkpoint.json"));
    assert_eq!(checkpoint["pretrain"]["scope"], "none");
    assert!(checkpoint["pretrain"].get("cpg").is_none(), "no CPG phase");
    // The field alone, and the flag on a command that runs no learning.
    let o = run(
        &dir,
        &[
            "figures",
            "--only",
            "25",
            "--scenario",
            &cpg_field.display().to_string(),
            "--out",
            "f",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        json(&dir.join("f/scenario.json"))["pretrain"]["scope"],
        "cpg"
    );
    let o = run(
        &dir,
        &["figures", "--only", "25", "--pretrain", "cpg", "--out", "g"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        json(&dir.join("g/scenario.json"))["pretrain"]["scope"],
        "cpg"
    );
    // The default, `all`, is left out of what a run writes (it reads back as `all`).
    let o = run(
        &dir,
        &["figures", "--only", "25", "--pretrain", "all", "--out", "h"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(json(&dir.join("h/scenario.json"))["pretrain"]
        .get("scope")
        .is_none());
}

/// An interrupted robustness grid says so: `interrupted` in its summary and its table, and a
/// pass fraction of the finished cases only.
#[test]
fn an_interrupted_robustness_grid_says_so_and_scores_only_finished_cases() {
    let dir = scratch("robustness-interrupted");
    let checkpoint = quick_checkpoint();
    let args = [
        "robustness",
        "--checkpoint",
        checkpoint.to_str().unwrap(),
        "--episodes",
        "100",
        "--jobs",
        "1",
        "--out",
        "r",
    ];
    let err = interrupt(&dir, &args, Duration::from_millis(1500), "TERM");
    assert!(err.contains("interrupted by a signal"), "{err}");
    let s = json(&dir.join("r/summary.json"));
    assert_eq!(s["interrupted"], true, "{s}");
    assert_eq!(s["cases_in_grid"], 17);
    let finished = s["cases"].as_u64().unwrap();
    assert!(finished < 17, "{s}");
    let table = json(&dir.join("r/robustness.json"));
    assert_eq!(table["interrupted"], true);
    assert_eq!(table["cases_finished"].as_u64(), Some(finished));
    assert_eq!(table["cases"].as_array().unwrap().len() as u64, finished);
    assert_eq!(table["pass_fraction"], s["pass_fraction"]);
}

/// `figures` stopped by a signal says so as every command does.
#[test]
fn an_interrupted_figures_run_says_what_it_kept() {
    let dir = scratch("figures-interrupted");
    let long = edited_scenario(&dir, "long.json", |v| {
        v["pretrain"]["posture_sim_s"] = 36_000.0.into();
    });
    let err = interrupt(
        &dir,
        &[
            "figures",
            "--only",
            "13",
            "--scenario",
            long.to_str().unwrap(),
            "--out",
            "f",
        ],
        Duration::from_millis(1500),
        "INT",
    );
    assert!(
        err.contains("interrupted by a signal; the figures of the finished stages"),
        "{err}"
    );
    assert!(!err.contains("stop requested"), "{err}");
}

/// `biped emulate --serve` serves host after host on one port, each meeting the robot as it
/// boots: two evaluations and a learning run one after another, as the README runs them.
#[test]
fn a_serving_emulator_serves_the_readme_sequence() {
    let dir = scratch("serve");
    let checkpoint = quick_checkpoint();
    let checkpoint = checkpoint.to_str().unwrap();
    let (mut emulator, port) = spawn_emulator(&dir, &["--serve", "--seed", "2"]);
    for out in ["e1", "e2"] {
        let o = run(
            &dir,
            &[
                "eval",
                "--checkpoint",
                checkpoint,
                "--hw",
                &port,
                "--no-pacing",
                "--auto-reset",
                "--duration",
                "2",
                "--out",
                out,
            ],
        );
        assert_finished(&o);
    }
    assert_eq!(
        json(&dir.join("e1/summary.json"))["walks_s"],
        json(&dir.join("e2/summary.json"))["walks_s"],
        "the second host met the robot as the first did"
    );
    let o = run(
        &dir,
        &[
            "learn",
            "--hw",
            &port,
            "--from",
            checkpoint,
            "--auto-reset",
            "--no-pacing",
            "--max-hours",
            "0.001",
            "--out",
            "l",
        ],
    );
    assert_finished(&o);
    assert!(
        emulator.try_wait().unwrap().is_none(),
        "still serving after three hosts"
    );
    signal(&emulator, "TERM");
    assert_eq!(
        exit_within(&mut emulator, Duration::from_secs(10), "emulate --serve"),
        Some(130)
    );
}

/// The robot's link hanging up in the middle of a run: exit 3, a message saying what became of
/// torque, and a summary with the failure (and `learn --hw`'s checkpoint).
#[test]
fn a_robot_that_hangs_up_mid_run_ends_it_with_its_summary_and_the_torque_said() {
    let dir = scratch("hang-up");
    let checkpoint = quick_checkpoint();
    let checkpoint = checkpoint.to_str().unwrap();
    for (out, command) in [
        (
            "e",
            vec!["eval", "--checkpoint", checkpoint, "--episodes", "10000"],
        ),
        (
            "l",
            vec!["learn", "--from", checkpoint, "--max-hours", "1000"],
        ),
    ] {
        let (mut emulator, port) = spawn_emulator(&dir, &[]);
        let mut args = command.clone();
        args.extend(["--hw", &port, "--no-pacing", "--auto-reset", "--out", out]);
        let mut host = spawn(&dir, &args);
        // scenario.json is written once the robot has answered the handshake.
        wait_for_file(&mut host, &dir.join(out).join("scenario.json"));
        std::thread::sleep(Duration::from_millis(300));
        emulator.kill().unwrap();
        emulator.wait().unwrap();
        let (code, err) = finish_within(&mut host, Duration::from_secs(20), out);
        assert_eq!(code, Some(3), "{command:?}: {err}");
        assert!(err.contains("hung up") && err.contains("torque"), "{err}");
        let s = json(&dir.join(out).join("summary.json"));
        assert!(s["failure"].as_str().unwrap().contains("hung up"), "{s}");
        assert_eq!(s["interrupted"], false);
        assert!(s["torque_off"].is_boolean());
        if out == "l" {
            assert!(dir.join("l/checkpoint.json").exists());
        }
    }
}

/// `learn --hw` without `--auto-reset` and with no one at standard input says so and what to
/// do, instead of claiming a signal.
#[test]
fn learning_on_a_robot_with_no_operator_says_so() {
    let dir = scratch("no-operator");
    let checkpoint = quick_checkpoint();
    let (mut emulator, port) = spawn_emulator(&dir, &[]);
    let o = run(
        &dir,
        &[
            "learn",
            "--hw",
            &port,
            "--from",
            checkpoint.to_str().unwrap(),
            "--no-pacing",
            "--out",
            "l",
        ],
    );
    let _ = emulator.kill();
    let _ = emulator.wait();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains(
            "standard input closed: no operator to stand the robot up (use --auto-reset with an \
             emulator)"
        ),
        "{err}"
    );
    assert!(!err.contains("signal"), "{err}");
    let s = json(&dir.join("l/summary.json"));
    assert!(
        s["failure"].as_str().unwrap().contains("no operator"),
        "{s}"
    );
}
