//! `biped figures`: every data figure of the paper from one scenario and seed,
//! into one directory with an index.md; `--only` picks some and runs only what they need;
//! the same seed gives the same CSV bytes; bad figure numbers are refused.

mod util;

use std::path::Path;
use util::*;

/// Every data figure of the paper: 11 and 13-27 (12 is a diagram), and ours beside them, 28
/// (the frozen walk's posture on a +2 degree slope).
const ALL: [u32; 17] = [
    11, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28,
];

/// The CSV files of a figures directory, by name, with their bytes.
fn csvs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files(dir)
        .into_iter()
        .filter(|f| f.ends_with(".csv"))
        .map(|f| {
            let bytes = std::fs::read(dir.join(&f)).unwrap();
            (f, bytes)
        })
        .collect()
}

fn index(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("index.md")).unwrap()
}

#[test]
fn only_the_figures_asked_for_and_the_same_bytes_twice() {
    let dir = scratch("figures-only");
    for out in ["a", "b"] {
        let o = run(&dir, &["figures", "--only", "27,11,25,26", "--out", out]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = dir.join("a");
    let names: Vec<String> = files(&a)
        .into_iter()
        .filter(|f| f.starts_with("fig"))
        .collect();
    let mut expected = Vec::new();
    for n in [11, 25, 26, 27] {
        expected.push(format!("fig{n}.csv"));
        expected.push(format!("fig{n}.png"));
    }
    assert_eq!(names, expected, "only the figures asked for");
    assert_eq!(csvs(&a), csvs(&dir.join("b")), "same seed, same CSV bytes");
    let text = index(&a);
    for n in [11, 25, 26, 27] {
        assert!(
            text.contains(&format!("## Figure {n}: ")),
            "index.md has {n}"
        );
        assert!(text.contains(&format!("![Figure {n}](fig{n}.png)")));
    }
    assert!(text.contains("SSR convergence"), "the paper's caption");
    // What ours shows is computed: Figure 26's range shrinks and no reward is outside it.
    assert!(text.contains("0 of the rewards r"), "{text}");
    // Another seed draws other rewards for Figure 26.
    let o = run(
        &dir,
        &["figures", "--only", "26", "--seed", "9", "--out", "c"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(
        std::fs::read(dir.join("c/fig26.csv")).unwrap(),
        std::fs::read(a.join("fig26.csv")).unwrap()
    );
}

/// The whole pipeline (pre-training, learning in simulation, the frozen walk, the hardware
/// phase on the in-process emulator), on a scenario whose learning stops after 0.02 hours so
/// that the test takes seconds: every figure, twice, the same bytes.
#[test]
fn every_figure_from_one_command_deterministic() {
    let dir = scratch("figures-all");
    let scenario = edited_scenario(&dir, "short.json", |v| {
        v["learning"]["max_sim_hours"] = 0.02.into();
    });
    let scenario = scenario.to_str().unwrap();
    for out in ["a", "b"] {
        let o = run(&dir, &["figures", "--scenario", scenario, "--out", out]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = dir.join("a");
    let names = files(&a);
    for n in ALL {
        for ext in ["csv", "png"] {
            let f = format!("fig{n}.{ext}");
            assert!(names.contains(&f), "{f} in {names:?}");
        }
    }
    assert!(!names.iter().any(|f| f.starts_with("fig12")));
    assert_eq!(csvs(&a), csvs(&dir.join("b")), "same seed, same CSV bytes");
    let text = index(&a);
    assert_eq!(text.matches("\n## Figure ").count(), ALL.len());
    assert!(text.contains("Figure 12 is not here: it is a block diagram"));
    // Figure 14 is the hardware phase: its restarts cost operator dead time.
    let fig14 = std::fs::read_to_string(a.join("fig14.csv")).unwrap();
    let mut lines = fig14.lines();
    assert_eq!(
        lines.next().unwrap(),
        "walking_time_h,average_walk_s,longest_walk_s,dead_time_h"
    );
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(last[3] > 0.0, "dead time after restarts: {fig14}");
    // Figures 19-21 carry the pre-trained CPG beside the learned commands.
    let fig19 = std::fs::read_to_string(a.join("fig19.csv")).unwrap();
    assert!(fig19
        .lines()
        .next()
        .unwrap()
        .ends_with("pretrained_cpg_hip_rad"));
    // Figure 28: the paper's controller has no feedback to switch off, so one walk.
    let fig28 = std::fs::read_to_string(a.join("fig28.csv")).unwrap();
    assert_eq!(
        fig28.lines().next().unwrap(),
        "t_s,posture_as_learned_rad,threshold_rad,minus_threshold_rad"
    );
    assert!(text.contains("Figure 28 is ours, not the paper's"));
}

/// Figures of a controller with foot placement: 28 walks the slope twice, with the feedback
/// and without it (the same controller with the option off), and Figure 24's entry says what
/// the feedback does in the frozen walk. The scenario is an overlay of the shipped one.
#[test]
fn figures_24_and_28_of_a_foot_placement_controller() {
    let dir = scratch("figures-slope");
    let scenario = dir.join("fp.json");
    std::fs::write(
        &scenario,
        r#"{"extends": "foot-placement", "learning": {"max_sim_hours": 0.02}}"#,
    )
    .unwrap();
    let o = run(
        &dir,
        &[
            "figures",
            "--only",
            "23,24,28",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            "f",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let fig28 = std::fs::read_to_string(dir.join("f/fig28.csv")).unwrap();
    let mut lines = fig28.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,posture_as_learned_rad,posture_without_foot_placement_rad,threshold_rad,minus_threshold_rad"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10, "{fig28}");
    // The two walks start alike (the feedback is zero until the posture moves) and part.
    assert_eq!(rows[0][1], rows[0][2]);
    assert!(rows
        .iter()
        .any(|r| r[1] != r[2] && r[1].is_finite() && r[2].is_finite()));
    let text = std::fs::read_to_string(dir.join("f/index.md")).unwrap();
    assert!(
        text.contains("`posture_without_foot_placement_rad`"),
        "{text}"
    );
    assert!(
        text.contains("In the frozen walk of Figures 15-23"),
        "{text}"
    );
}

/// Figure 14 made in-process is the run `learn --hw` makes over a pseudo-terminal against
/// `biped emulate` (same seed, same emulated robot), byte for byte; and Figure 13 is the
/// run of `learn --sim`.
#[test]
fn figure_14_is_the_run_of_learn_hw_against_emulate() {
    let dir = scratch("figures-hw");
    let scenario = edited_scenario(&dir, "short.json", |v| {
        v["learning"]["max_sim_hours"] = 0.02.into();
    });
    let scenario = scenario.to_str().unwrap();
    let seed = ["--seed", "3"];
    let o = run(
        &dir,
        &[
            &[
                "figures",
                "--only",
                "14,13",
                "--scenario",
                scenario,
                "--out",
                "f",
            ][..],
            &seed,
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        &dir,
        &[
            &["learn", "--sim", "--scenario", scenario, "--out", "l"][..],
            &seed,
        ]
        .concat(),
    );
    assert_finished(&o);
    let (mut emulator, port) = spawn_emulator(&dir, &["--seed", "3"]);
    let o = run(
        &dir,
        &[
            &[
                "learn",
                "--hw",
                &port,
                "--from",
                "l/checkpoint.json",
                "--auto-reset",
                "--no-pacing",
                "--out",
                "h",
            ][..],
            &seed,
        ]
        .concat(),
    );
    let _ = emulator.kill();
    let _ = emulator.wait();
    assert_finished(&o);
    let bytes = |p: &str| std::fs::read(dir.join(p)).unwrap();
    assert_eq!(bytes("f/fig13.csv"), bytes("l/fig13.csv"));
    assert_eq!(bytes("f/fig14.csv"), bytes("h/fig14.csv"));
}

#[test]
fn bad_figure_numbers_are_refused() {
    let dir = scratch("figures-bad");
    for (only, named) in [
        ("12", "block diagram"),
        ("29", "no data figure 29"),
        ("11,0", "no data figure 0"),
        ("x", "invalid digit"),
    ] {
        let out = dir.join("o");
        let o = run(
            &dir,
            &["figures", "--only", only, "--out", out.to_str().unwrap()],
        );
        assert_eq!(o.status.code(), Some(2), "--only {only}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(named), "--only {only}: {err}");
        assert!(files(&out).is_empty(), "--only {only}: nothing written");
    }
}
