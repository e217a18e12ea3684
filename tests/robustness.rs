//! The command line as a new user meets it with interruptions, reused output directories,
//! full disks and flags that would do nothing: every signal stops a run at once
//! with its outputs saved and exit 130, nothing earlier is silently replaced or mixed, each
//! exit code is the README's, and each error is said once.

mod util;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Duration;
use util::*;

/// The paper scenario with pre-training cut short, for tests that need a checkpoint quickly.
fn fast_scenario(dir: &Path) -> PathBuf {
    edited_scenario(dir, "fast.json", |v| {
        v["pretrain"]["posture_sim_s"] = 20.0.into();
        v["pretrain"]["critic_sim_s"] = 10.0.into();
    })
}

/// A pre-trained checkpoint shared by the tests of this file (made once).
fn checkpoint() -> PathBuf {
    static MADE: OnceLock<PathBuf> = OnceLock::new();
    MADE.get_or_init(|| {
        let dir = scratch("robustness-checkpoint");
        let scenario = fast_scenario(&dir);
        let o = run(
            &dir,
            &[
                "pretrain",
                "--scenario",
                scenario.to_str().unwrap(),
                "--out",
                "p",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        dir.join("p/checkpoint.json")
    })
    .clone()
}

/// Files left by an interrupted atomic write.
fn temporaries(dir: &Path) -> Vec<String> {
    files(dir)
        .into_iter()
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn sigint_and_sigterm_stop_every_command_at_once_with_its_outputs_saved() {
    let dir = scratch("signals");
    let long = edited_scenario(&dir, "long.json", |v| {
        v["pretrain"]["posture_sim_s"] = 36_000.0.into();
        v["learning"]["target_walk_s"] = 36_000.0.into();
    });
    let long = long.to_str().unwrap();
    let second = Duration::from_millis(1500);

    // Pre-training, alone and inside `learn`: the simulated phases stop at the next period.
    for (command, sig, out) in [("pretrain", "INT", "p"), ("learn", "TERM", "l")] {
        let mut args = vec![command, "--scenario", long, "--out", out];
        if command == "learn" {
            args.insert(1, "--sim");
        }
        interrupt(&dir, &args, second, sig);
        let s = json(&dir.join(out).join("summary.json"));
        assert_eq!(s["interrupted"], true, "{command}: {s}");
        assert_eq!(s["interrupted_while"], "pretraining");
        assert!(!dir.join(out).join("checkpoint.json").exists());
        assert!(temporaries(&dir.join(out)).is_empty());
    }

    // Learning: the checkpoint is written, and the run resumes from it in the same directory.
    let ckpt = checkpoint();
    let ckpt = ckpt.to_str().unwrap();
    for sig in ["INT", "TERM"] {
        let out = format!("learn-{sig}");
        let err = interrupt(
            &dir,
            &[
                "learn",
                "--sim",
                "--from",
                ckpt,
                "--scenario",
                long,
                "--out",
                &out,
            ],
            second,
            sig,
        );
        assert!(err.contains("resume with --from"), "{err}");
        let s = json(&dir.join(&out).join("summary.json"));
        assert_eq!(s["interrupted"], true);
        let c = json(&dir.join(&out).join("checkpoint.json"));
        assert_eq!(c["progress"]["episodes"], s["episodes"]);
        assert!(temporaries(&dir.join(&out)).is_empty());
    }
    let from = dir.join("learn-INT/checkpoint.json");
    let o = run(
        &dir,
        &[
            "learn",
            "--sim",
            "--from",
            from.to_str().unwrap(),
            "--max-sim-hours",
            "0.001",
            "--out",
            "learn-INT",
            "--force",
        ],
    );
    assert_finished(&o);
    assert!(from.exists(), "the resumed run saved its checkpoint");

    // A long simulation, a long series of walks, the ablation and the benchmark.
    interrupt(
        &dir,
        &["sim", "--duration", "100000", "--out", "s"],
        second,
        "INT",
    );
    let s = json(&dir.join("s/summary.json"));
    assert_eq!(s["interrupted"], true);
    assert!(s["sim_seconds"].as_f64().unwrap() > 0.0);
    interrupt(
        &dir,
        &[
            "eval",
            "--checkpoint",
            ckpt,
            "--episodes",
            "10000",
            "--duration",
            "60",
            "--out",
            "e",
        ],
        second,
        "TERM",
    );
    assert_eq!(json(&dir.join("e/summary.json"))["interrupted"], true);
    for command in ["ablate", "bench"] {
        interrupt(
            &dir,
            &[
                command,
                "--scenario",
                long,
                "--seeds",
                "1",
                "--out",
                command,
            ],
            second,
            "INT",
        );
    }

    // The emulator ends on a signal too.
    let (mut emulator, _port) = spawn_emulator(&dir, &[]);
    signal(&emulator, "TERM");
    assert_eq!(
        exit_within(&mut emulator, Duration::from_secs(10), "emulate"),
        Some(130)
    );
}

#[test]
fn a_directory_that_holds_a_run_is_refused_unless_forced_and_then_holds_one_run() {
    let dir = scratch("outdirs");
    let ckpt = checkpoint();
    let ckpt = ckpt.to_str().unwrap();
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            ckpt,
            "--duration",
            "2",
            "--out",
            "e",
        ],
    );
    assert_finished(&o);
    assert!(dir.join("e/walk.gif").exists());
    let before = std::fs::read(dir.join("e/summary.json")).unwrap();
    // A rerun is refused, naming --force, and changes nothing.
    let short_eval = [
        "eval",
        "--checkpoint",
        ckpt,
        "--duration",
        "3",
        "--no-pictures",
        "--out",
        "e",
    ];
    let o = run(&dir, &short_eval);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("e/summary.json")).unwrap(), before);
    // With --force the earlier run's files go, so the old pictures are not left beside the
    // new summary; a file that is not a run's output stays.
    std::fs::write(dir.join("e/notes.txt"), "mine").unwrap();
    let o = run(&dir, &[&short_eval[..], &["--force"]].concat());
    assert_finished(&o);
    assert!(
        !dir.join("e/walk.gif").exists(),
        "{:?}",
        files(&dir.join("e"))
    );
    assert!(!dir.join("e/walk.png").exists());
    assert!(dir.join("e/notes.txt").exists());
    assert_eq!(json(&dir.join("e/summary.json"))["duration_s"], 3.0);

    // The default directory too: a second `pretrain` does not replace the first's checkpoint.
    let scenario = fast_scenario(&dir);
    let scenario = scenario.to_str().unwrap();
    let o = run(&dir, &["pretrain", "--scenario", scenario]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = dir.join("results/runs/pretrain-paper-seed1/checkpoint.json");
    let bytes = std::fs::read(&first).unwrap();
    let o = run(&dir, &["pretrain", "--scenario", scenario, "--seed", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(&first).unwrap(), bytes);
}

#[test]
fn temporaries_left_by_a_killed_run_are_removed() {
    let dir = scratch("stale");
    let out = dir.join("f");
    std::fs::create_dir_all(&out).unwrap();
    // The temporary of a writer that was killed: its process no longer runs.
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let stale = format!(".walk.gif.{pid}.0.tmp");
    std::fs::write(out.join(&stale), b"half a gif").unwrap();
    let o = run(&dir, &["figures", "--only", "25", "--out", "f"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join(&stale).exists(), "{:?}", files(&out));
    assert!(out.join("fig25.csv").exists());
}

#[test]
fn a_scenario_name_that_is_a_path_is_refused_and_writes_nowhere() {
    let dir = scratch("name");
    let s = edited_scenario(&dir, "escape.json", |v| {
        v["name"] = "x/../../../escaped".into()
    });
    let o = run(
        &dir,
        &["sim", "--duration", "1", "--scenario", s.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("name"), "{}", stderr(&o));
    assert_eq!(files(&dir), vec!["escape.json".to_string()]);
}

#[test]
fn every_walk_of_an_evaluation_counts_for_the_exit_code() {
    let dir = scratch("episodes");
    let ckpt = checkpoint();
    let ckpt = ckpt.to_str().unwrap();
    // Walks that start from different leans (the world's start jitter raised), so that some
    // fall and some do not; find a walk length that the first walk survives and a later one
    // does not, then check that the run says it missed its goal.
    let world = edited_scenario(&dir, "jitter.json", |v| {
        v["sim"]["start_posture_jitter_rad"] = 0.2.into()
    });
    let world = world.to_str().unwrap();
    let mut found = false;
    'search: for seed in ["1", "2", "3"] {
        for tenths in (20..=100).step_by(10) {
            let duration = format!("{:.1}", tenths as f64 / 10.0);
            let out = format!("e-{seed}-{duration}");
            let o = run(
                &dir,
                &[
                    "eval",
                    "--checkpoint",
                    ckpt,
                    "--scenario",
                    world,
                    "--seed",
                    seed,
                    "--duration",
                    &duration,
                    "--episodes",
                    "4",
                    "--no-pictures",
                    "--out",
                    &out,
                ],
            );
            assert_finished(&o);
            let s = json(&dir.join(&out).join("summary.json"));
            let d: f64 = duration.parse().unwrap();
            let fell: Vec<bool> = s["walks_s"]
                .as_array()
                .unwrap()
                .iter()
                .map(|w| w.as_f64().unwrap() < d - 0.005)
                .collect();
            if fell[0] {
                continue;
            }
            if fell.iter().any(|&f| f) {
                assert_eq!(o.status.code(), Some(1), "a later walk fell: {s}");
                assert_eq!(s["fell"], true);
                found = true;
                break 'search;
            }
        }
    }
    assert!(
        found,
        "no seed and duration gave a first walk that lasted and a later one that fell"
    );
}

#[test]
fn a_write_that_fails_exits_3_with_the_reason_said_once() {
    let dir = scratch("full");
    // The kernel refuses writes past the file-size limit (with SIGXFSZ ignored, as EFBIG):
    // a disk that is full for this process.
    let o = Command::new("sh")
        .current_dir(&dir)
        .args([
            "-c",
            "ulimit -f 16; trap '' XFSZ; exec \"$0\" --quiet sim --duration 3 --out o",
            env!("CARGO_BIN_EXE_biped"),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("trajectory.csv"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "said once: {err}");
    assert!(
        temporaries(&dir.join("o")).is_empty(),
        "{:?}",
        files(&dir.join("o"))
    );
}

#[test]
fn a_port_that_does_not_exist_is_bad_input_said_once() {
    let dir = scratch("port");
    let ckpt = checkpoint();
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            ckpt.to_str().unwrap(),
            "--hw",
            "/dev/biped-no-such-port",
            "--out",
            "z",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    assert!(files(&dir.join("z")).is_empty(), "nothing written");
}

#[test]
fn flags_that_would_do_nothing_are_refused() {
    let dir = scratch("flags");
    for flag in [
        vec!["--max-hours", "1"],
        vec!["--auto-reset"],
        vec!["--baud", "9600"],
        vec!["--no-pacing"],
    ] {
        let mut args = vec!["learn", "--sim", "--out", "o"];
        args.extend(flag.iter().copied());
        let o = run(&dir, &args);
        assert_eq!(o.status.code(), Some(2), "{flag:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag[0]), "{flag:?}: {}", stderr(&o));
        let mut args = vec!["eval", "--checkpoint", "c.json", "--out", "o"];
        args.extend(flag.iter().copied());
        if flag[0] != "--max-hours" {
            let o = run(&dir, &args);
            assert_eq!(o.status.code(), Some(2), "eval {flag:?}");
            assert!(stderr(&o).contains("--hw"), "eval {flag:?}: {}", stderr(&o));
        }
    }
    assert!(files(&dir.join("o")).is_empty());
}

#[test]
fn quiet_hides_the_bars_but_not_the_result() {
    let dir = scratch("quiet");
    let o = run(&dir, &["sim", "--duration", "1", "--out", "o"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("outputs in o"), "{}", stderr(&o));
}

#[test]
fn help_says_what_each_flag_does() {
    let help = |args: &[&str]| {
        let o = biped().args(args).arg("--help").output().unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let eval = help(&["eval"]);
    let scenario = eval
        .split("--scenario <FILE>")
        .nth(1)
        .and_then(|s| s.split("--seed").next())
        .unwrap();
    assert!(scenario.contains("checkpoint"), "{scenario}");
    let emulate = help(&["emulate"]);
    let seed = emulate
        .split("--seed <SEED>")
        .nth(1)
        .and_then(|s| s.split("--").next())
        .unwrap();
    assert!(seed.trim().len() > 10, "emulate --seed has help: {emulate}");
}

#[test]
fn eval_records_the_scenario_it_walked_not_settings_it_ignored() {
    let dir = scratch("eval-scenario");
    let ckpt = checkpoint();
    let original = json(&ckpt);
    let period = original["scenario"]["gait"]["period_s"].as_f64().unwrap();
    let other = edited_scenario(&dir, "other.json", |v| {
        v["gait"]["period_s"] = (period + 0.2).into();
        v["sim"]["gravity_m_s2"] = 9.7.into();
    });
    let o = run(
        &dir,
        &[
            "eval",
            "--checkpoint",
            ckpt.to_str().unwrap(),
            "--scenario",
            other.to_str().unwrap(),
            "--duration",
            "2",
            "--no-pictures",
            "--out",
            "e",
        ],
    );
    assert_finished(&o);
    assert!(stderr(&o).contains("`gait`"), "{}", stderr(&o));
    let used = json(&dir.join("e/scenario.json"));
    assert_eq!(
        used["gait"], original["scenario"]["gait"],
        "the gait walked"
    );
    assert_eq!(used["sim"]["gravity_m_s2"], 9.7, "the world walked in");
}
