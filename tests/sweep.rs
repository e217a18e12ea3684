//! Sweeps: `bench` and `ablate` on several threads write the same tables as on one,
//! wall times aside; `--shard K/N` slices joined by `biped merge` write the unsharded sweep's
//! table, and merge refuses a set of shards it cannot join whole, naming what is wrong.

mod util;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use util::*;

/// The paper scenario with pre-training cut short and learning limited to `hours`, so that
/// a run takes a fraction of a second to a few seconds.
fn quick_scenario(dir: &Path, name: &str, hours: f64) -> String {
    edited_scenario(dir, name, |v| {
        v["pretrain"]["posture_sim_s"] = 20.0.into();
        v["pretrain"]["critic_sim_s"] = 10.0.into();
        v["learning"]["max_sim_hours"] = hours.into();
    })
    .display()
    .to_string()
}

/// The fields that measure the wall clock, the only ones allowed to differ between two runs.
const WALL: [&str; 5] = [
    "wall_seconds",
    "pretrain_wall_seconds",
    "robustness_wall_seconds",
    "median_wall_seconds_learned",
    "max_wall_seconds_learned",
];

/// A table's bytes without its wall-clock columns (CSV, markdown) or lines (pretty JSON).
fn without_wall(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.to_string_lossy();
    let keep_columns = |sep: char, wall: &dyn Fn(&str) -> bool| -> String {
        let header: Vec<&str> = text.lines().next().unwrap().split(sep).collect();
        let drop: Vec<usize> = (0..header.len()).filter(|&i| wall(header[i])).collect();
        assert!(!drop.is_empty(), "{name} has a wall-time column");
        text.lines()
            .map(|l| {
                l.split(sep)
                    .enumerate()
                    .filter(|(i, _)| !drop.contains(i))
                    .map(|(_, c)| c)
                    .collect::<Vec<_>>()
                    .join(&sep.to_string())
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    if name.ends_with(".csv") {
        keep_columns(',', &|c| WALL.contains(&c))
    } else if name.ends_with(".md") {
        keep_columns('|', &|c| c.trim() == "wall s")
    } else {
        text.lines()
            .filter(|l| !WALL.iter().any(|w| l.contains(&format!("\"{w}\""))))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Two runs' outputs are the same bytes, wall times aside (and `scenario.json` exactly).
fn assert_same_tables(a: &Path, b: &Path, table: &str, extra: &[&str]) {
    for ext in ["csv", "md", "json"] {
        let f = format!("{table}.{ext}");
        assert_eq!(
            without_wall(&a.join(&f)),
            without_wall(&b.join(&f)),
            "{f} of {} and {}",
            a.display(),
            b.display()
        );
    }
    for f in extra {
        assert_eq!(without_wall(&a.join(f)), without_wall(&b.join(f)), "{f}");
    }
    assert_eq!(
        std::fs::read(a.join("scenario.json")).unwrap(),
        std::fs::read(b.join("scenario.json")).unwrap()
    );
}

fn args<'a>(base: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(more).copied().collect()
}

#[test]
fn one_and_two_jobs_write_the_same_tables_wall_times_aside() {
    let dir = scratch("sweep-jobs");
    let scenario = quick_scenario(&dir, "quick.json", 0.002);
    let ablate = [
        "ablate",
        "--scenario",
        &scenario,
        "--variants",
        "paper,srv",
        "--seeds",
        "1-2",
        "--max-sim-hours",
        "0.002",
        "--robustness-episodes",
        "1",
    ];
    let bench = [
        "bench",
        "--scenario",
        &scenario,
        "--seeds",
        "1-2,5",
        "--robustness-episodes",
        "0",
    ];
    for jobs in ["1", "2"] {
        let o = run(
            &dir,
            &args(&ablate, &["--jobs", jobs, "--out", &format!("a{jobs}")]),
        );
        assert!(o.status.success(), "ablate --jobs {jobs}: {}", stderr(&o));
        let o = run(
            &dir,
            &args(&bench, &["--jobs", jobs, "--out", &format!("b{jobs}")]),
        );
        // No seed learns in 0.002 simulated hours: exit 1, the same for every N.
        assert_eq!(
            o.status.code(),
            Some(1),
            "bench --jobs {jobs}: {}",
            stderr(&o)
        );
    }
    assert_same_tables(&dir.join("a1"), &dir.join("a2"), "ablation", &[]);
    assert_same_tables(&dir.join("b1"), &dir.join("b2"), "bench", &["summary.json"]);
    // The tables are the sweep's, in its order, and the runs differ (a table of copies of
    // one run would be the same for every N too).
    let runs = json(&dir.join("a2/ablation.json"));
    let rows: Vec<(String, u64)> = runs
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["variant"].as_str().unwrap().to_string(),
                r["seed"].as_u64().unwrap(),
            )
        })
        .collect();
    let expected: Vec<(String, u64)> = [("paper", 1), ("paper", 2), ("srv", 1), ("srv", 2)]
        .iter()
        .map(|(v, s)| (v.to_string(), *s))
        .collect();
    assert_eq!(rows, expected);
    let walks: Vec<f64> = runs
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["sim_hours"].as_f64().unwrap())
        .collect();
    assert!(walks.iter().any(|w| *w != walks[0]), "{walks:?}");
    let seeds = json(&dir.join("b2/bench.json"));
    let seeds: Vec<u64> = seeds
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, [1, 2, 5]);
}

#[test]
fn merged_shards_write_the_unsharded_table_and_bad_sets_are_refused() {
    let dir = scratch("sweep-shards");
    let scenario = quick_scenario(&dir, "quick.json", 0.002);
    let sweep = |seeds: &'static str| {
        vec![
            "ablate".to_string(),
            "--scenario".into(),
            scenario.clone(),
            "--variants".into(),
            "paper,no_step".into(),
            "--seeds".into(),
            seeds.into(),
            "--max-sim-hours".into(),
            "0.002".into(),
            // The grid's determinism across jobs is the test above's; here it only costs time.
            "--robustness-episodes".into(),
            "0".into(),
        ]
    };
    let go = |base: &[String], more: &[&str]| {
        let all: Vec<&str> = base
            .iter()
            .map(|s| s.as_str())
            .chain(more.iter().copied())
            .collect();
        run(&dir, &all)
    };
    let o = go(&sweep("1,3"), &["--jobs", "1", "--out", "whole"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Four runs in three shards: 2, 1 and 1 of them; a shard exits 0 and writes only its
    // partial table (and scenario).
    for k in 1..=3 {
        let spec = format!("{k}/3");
        let o = go(
            &sweep("1,3"),
            &["--shard", &spec, "--out", &format!("s{k}")],
        );
        assert!(o.status.success(), "--shard {spec}: {}", stderr(&o));
        let shard_dir = dir.join(format!("s{k}"));
        let visible: Vec<String> = files(&shard_dir)
            .into_iter()
            .filter(|n| !n.starts_with('.'))
            .collect();
        assert_eq!(visible, ["scenario.json", "shard.json"]);
        assert_eq!(manifest(&shard_dir), visible, "its manifest lists them");
    }
    let shards = |ks: &[&str]| -> Vec<String> { ks.iter().map(|s| s.to_string()).collect() };
    let merge = |given: Vec<String>, out: &str| {
        let mut all = vec!["merge".to_string()];
        all.extend(given);
        all.extend(["--out".to_string(), out.to_string()]);
        let refs: Vec<&str> = all.iter().map(|s| s.as_str()).collect();
        run(&dir, &refs)
    };
    let o = merge(shards(&["s2", "s3", "s1/shard.json"]), "merged");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_tables(&dir.join("whole"), &dir.join("merged"), "ablation", &[]);

    let refused = |given: Vec<String>, named: &[&str]| {
        let o = merge(given.clone(), "refused");
        assert_eq!(o.status.code(), Some(2), "{given:?}: {}", stderr(&o));
        let err = stderr(&o);
        for n in named {
            assert!(err.contains(n), "{given:?}: names {n}: {err}");
        }
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        assert!(
            files(&dir.join("refused")).is_empty(),
            "{given:?}: nothing written"
        );
    };
    refused(shards(&["s1", "s3"]), &["2/3", "missing"]);
    std::fs::create_dir_all(dir.join("again")).unwrap();
    std::fs::copy(dir.join("s3/shard.json"), dir.join("again/shard.json")).unwrap();
    refused(
        shards(&["s1", "s2", "s3", "again"]),
        &["3/3", "twice", "again"],
    );
    // Shard 3/3 of another sweep (other seeds).
    let o = go(&sweep("1,4"), &["--shard", "3/3", "--out", "other"]);
    assert!(o.status.success(), "{}", stderr(&o));
    refused(
        shards(&["s1", "s2", "other"]),
        &["other", "different sweep"],
    );
    let text = std::fs::read_to_string(dir.join("s2/shard.json")).unwrap();
    std::fs::create_dir_all(dir.join("cut")).unwrap();
    std::fs::write(dir.join("cut/shard.json"), &text[..text.len() * 2 / 3]).unwrap();
    refused(shards(&["s1", "cut", "s3"]), &["cut/shard.json", "damaged"]);
    refused(shards(&["s1", "s2", "scenario-less"]), &["scenario-less"]);
    // The merged table's directory holds a run now: refused without --force, as for any run.
    let o = merge(shards(&["s1", "s2", "s3"]), "merged");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));

    // bench: the shards exit 0, the merge exits as the unsharded bench does (no seed learns).
    let bench = [
        "bench",
        "--scenario",
        scenario.as_str(),
        "--seeds",
        "2-3",
        "--robustness-episodes",
        "0",
    ];
    let o = run(&dir, &args(&bench, &["--out", "bench"]));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    for k in ["1/2", "2/2"] {
        let out = format!("bench-{}", &k[..1]);
        let o = run(&dir, &args(&bench, &["--shard", k, "--out", &out]));
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = merge(shards(&["bench-1", "bench-2"]), "bench-merged");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_same_tables(
        &dir.join("bench"),
        &dir.join("bench-merged"),
        "bench",
        &["summary.json"],
    );
}

#[test]
fn an_interrupted_sweep_keeps_its_finished_runs_and_its_shard_is_rerun_alone() {
    let dir = scratch("sweep-interrupted");
    // Runs of a few seconds each (0.1 simulated hours), so the signal comes during the first.
    let scenario = quick_scenario(&dir, "slower.json", 0.1);
    let sweep = [
        "bench",
        "--scenario",
        scenario.as_str(),
        "--seeds",
        "1-3",
        "--robustness-episodes",
        "0",
    ];
    // Both threads stop at their next control period.
    let err = interrupt(
        &dir,
        &args(&sweep, &["--jobs", "2", "--out", "whole"]),
        Duration::from_millis(1500),
        "INT",
    );
    assert!(err.contains("0 of 3 runs finished"), "{err}");
    // A shard interrupted is recorded as unfinished, and merge refuses it naming its runs.
    let shard: PathBuf = dir.join("s1");
    interrupt(
        &dir,
        &args(&sweep, &["--jobs", "1", "--shard", "1/1", "--out", "s1"]),
        Duration::from_millis(1500),
        "INT",
    );
    let partial = json(&shard.join("shard.json"));
    assert_eq!(partial["complete"], false, "{partial}");
    let o = run(&dir, &["merge", "s1", "--out", "m"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("did not finish") && stderr(&o).contains("`seed 3`"),
        "{}",
        stderr(&o)
    );
    // Rerun alone, the same command with --force, it completes, and the merge takes it.
    let o = run(
        &dir,
        &args(
            &sweep,
            &["--jobs", "2", "--shard", "1/1", "--out", "s1", "--force"],
        ),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&dir, &["merge", "s1", "--out", "m"]);
    assert_finished(&o);
    assert_eq!(json(&dir.join("m/bench.json")).as_array().unwrap().len(), 3);
}

#[test]
fn help_lists_merge_and_the_sweep_flags() {
    let help = |a: &[&str]| {
        let o = biped().args(a).arg("--help").output().unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert!(help(&[]).contains("merge"));
    for command in ["bench", "ablate"] {
        let text = help(&[command]);
        for flag in ["--jobs <N>", "--shard <K/N>", "1-5,9"] {
            assert!(text.contains(flag), "{command} --help has {flag}: {text}");
        }
    }
}

#[test]
fn malformed_seeds_and_shards_are_bad_input() {
    let dir = scratch("sweep-bad");
    for (flag, value, named) in [
        ("--seeds", "5-1", "reversed"),
        ("--seeds", "1-3,x", "`x`"),
        ("--seeds", "1,2,2", "twice"),
        ("--shard", "0/4", "0/4"),
        ("--shard", "5/4", "5/4"),
        ("--shard", "2", "K/N"),
        ("--jobs", "0", "--jobs"),
    ] {
        for command in ["bench", "ablate"] {
            let o = run(&dir, &[command, flag, value, "--out", "o"]);
            assert_eq!(o.status.code(), Some(2), "{command} {flag} {value}");
            assert!(
                stderr(&o).contains(named),
                "{command} {flag} {value}: {}",
                stderr(&o)
            );
        }
    }
    assert!(files(&dir.join("o")).is_empty());
}

/// `scripts/slurm/sweep.sbatch` as a cluster runs it, with a stand-in for Slurm's `sbatch`
/// that runs each job at once (an array's tasks one after another, with the variables Slurm
/// sets) and records what it was asked: the merged table is the unsharded sweep's.
#[test]
fn the_slurm_script_submits_one_task_a_shard_and_a_merge_after_them() {
    let dir = scratch("sweep-slurm");
    let scenario = quick_scenario(&dir, "quick.json", 0.002);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fake = bin.join("sbatch");
    std::fs::write(
        &fake,
        r#"#!/bin/bash
# Stand-in for sbatch: runs the job now; records its flags and exit code in $SBATCH_LOG.
array= exports= depends=
while [[ $# -gt 0 ]]; do
    case $1 in
        --array=*) array=${1#--array=} ;;
        --export=*) exports=${1#--export=} ;;
        --dependency=*) depends=${1#--dependency=} ;;
        --parsable|--cpus-per-task=*|--job-name=*|--output=*) ;;
        -*) echo "stand-in sbatch: unknown flag $1" >&2; exit 1 ;;
        *) break ;;
    esac
    shift
done
script=$1
shift
for kv in ${exports//,/ }; do [[ $kv == ALL ]] || export "$kv"; done
if [[ -n $array ]]; then
    for k in $(seq "${array%-*}" "${array#*-}"); do
        SLURM_ARRAY_TASK_ID=$k SLURM_CPUS_PER_TASK=2 bash "$script" "$@"
        echo "task $k of array $array: exit $?" >> "$SBATCH_LOG"
    done
else
    bash "$script" "$@"
    echo "job after $depends: exit $?" >> "$SBATCH_LOG"
fi
echo "$RANDOM;cluster"
"#,
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/sweep.sbatch");
    let sweep = [
        "ablate",
        "--scenario",
        scenario.as_str(),
        "--variants",
        "paper,srv",
        "--seeds",
        "1-2",
        "--max-sim-hours",
        "0.002",
        "--robustness-episodes",
        "0",
    ];
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let log = dir.join("sbatch.log");
    let o = Command::new("bash")
        .arg(&script)
        .args(["3", "cluster"])
        .args(sweep)
        .current_dir(&dir)
        .env("PATH", path)
        .env("BIPED", env!("CARGO_BIN_EXE_biped"))
        .env("SBATCH_LOG", &log)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("cluster/merged"), "{said}");
    let jobs = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = jobs.lines().collect();
    assert_eq!(lines.len(), 4, "{jobs}");
    for (k, line) in lines[..3].iter().enumerate() {
        assert_eq!(*line, format!("task {} of array 1-3: exit 0", k + 1));
    }
    assert!(
        lines[3].starts_with("job after afterok:") && lines[3].ends_with("exit 0"),
        "{jobs}"
    );
    let o = run(&dir, &args(&sweep, &["--out", "whole"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_tables(
        &dir.join("whole"),
        &dir.join("cluster/merged"),
        "ablation",
        &[],
    );
    assert!(dir.join("cluster/shard-2/shard.json").exists());
}
