//! Helpers for the CLI tests: run the `biped` binary built by cargo in a fresh directory.

// Each test file uses only some of these helpers.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `biped` binary under test.
pub fn biped() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biped"))
}

/// A fresh, empty directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join("biped-cli-tests")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run `biped` with `args` in `dir`, quietly.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    biped()
        .current_dir(dir)
        .arg("--quiet")
        .args(args)
        .output()
        .expect("the biped binary runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `biped sim --out DIR/out` with `args` after it, quietly, in `dir`; the output directory too.
pub fn run_sim_into_out(dir: &Path, args: &[String]) -> (Output, PathBuf) {
    let out = dir.join("out");
    let mut all = vec!["sim".to_string(), "--out".into(), out.display().to_string()];
    all.extend(args.iter().cloned());
    let refs: Vec<&str> = all.iter().map(|s| s.as_str()).collect();
    (run(dir, &refs), out)
}

/// The run ended as a run does, walked or learned (exit 0) or fell or did not learn (exit 1),
/// not with an error (exit 2 and above) or a signal.
pub fn assert_finished(o: &Output) {
    assert!(
        matches!(o.status.code(), Some(0) | Some(1)),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
}

pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The embedded paper scenario with `edit` applied, written to `dir/name`.
pub fn edited_scenario(
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut serde_json::Value),
) -> PathBuf {
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../../scenarios/paper.json")).unwrap();
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// The names of the files in a directory (empty if it does not exist).
pub fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Send the signal `name` (`INT`, `TERM`, ...) to `child`.
pub fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

/// Wait for `child` to exit, at most `limit`; its exit code.
pub fn exit_within(child: &mut Child, limit: Duration, what: &str) -> Option<i32> {
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running {limit:?} after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Start `args` in `dir`, let it run `after`, send `sig`, and expect exit 130 within 10 s;
/// its stderr.
pub fn interrupt(dir: &Path, args: &[&str], after: Duration, sig: &str) -> String {
    let mut child = biped()
        .current_dir(dir)
        .arg("--quiet")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    assert!(
        child.try_wait().unwrap().is_none(),
        "{args:?} ended before the signal"
    );
    signal(&child, sig);
    let code = exit_within(&mut child, Duration::from_secs(10), &format!("{args:?}"));
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(code, Some(130), "{args:?} after SIG{sig}: {err}");
    err
}

/// Start `biped emulate` with `args` in `dir`; the child and the port it printed first.
pub fn spawn_emulator(dir: &Path, args: &[&str]) -> (Child, String) {
    let mut emulator = biped()
        .current_dir(dir)
        .arg("emulate")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(emulator.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    (emulator, line.trim().to_string())
}

/// The paper scenario with pre-training cut short and a 5 s target walk, for tests that need
/// a checkpoint quickly and walk it often (a robustness grid of 17 cases).
pub fn quick_scenario(dir: &Path) -> PathBuf {
    edited_scenario(dir, "quick.json", |v| {
        v["pretrain"]["posture_sim_s"] = 20.0.into();
        v["pretrain"]["critic_sim_s"] = 10.0.into();
        v["learning"]["target_walk_s"] = 5.0.into();
    })
}

/// A pre-trained checkpoint of [`quick_scenario`], made once per test binary, in the run
/// directory `pretrain` wrote (with its manifest).
pub fn quick_checkpoint() -> PathBuf {
    static MADE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    MADE.get_or_init(|| {
        let dir = scratch("quick-checkpoint");
        let scenario = quick_scenario(&dir);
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

/// Copy the files of directory `from` (hidden ones too) into a new directory `to`, as
/// `cp -r` does.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// The files a run directory's manifest lists.
pub fn manifest(dir: &Path) -> Vec<String> {
    let m = json(&dir.join(".biped-run.json"));
    m["files"]
        .as_array()
        .unwrap_or_else(|| panic!("{}: a manifest lists files: {m}", dir.display()))
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

/// Every file a run left in `dir` (all but the hidden manifest and lock) is one its manifest
/// lists: what `--force` removes is exactly what the run wrote.
pub fn assert_manifest_lists_every_file(dir: &Path) {
    let listed = manifest(dir);
    for name in files(dir) {
        if !name.starts_with('.') {
            assert!(
                listed.contains(&name),
                "{}: {name} is not in the manifest {listed:?}",
                dir.display()
            );
        }
    }
}

/// Wait until `child` holds the lock of run directory `dir` (its lock file holds the child's
/// process id), at most 60 s.
pub fn wait_for_lock(child: &mut Child, dir: &Path) {
    let started = Instant::now();
    let pid = child.id().to_string();
    loop {
        let held =
            std::fs::read_to_string(dir.join(".biped-run.lock")).is_ok_and(|t| t.trim() == pid);
        if held {
            return;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it locked {}",
            dir.display()
        );
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "{} was not locked within 60 s",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait until `path` exists (a run has got that far), at most 60 s, while `child` runs.
pub fn wait_for_file(child: &mut Child, path: &Path) {
    let started = Instant::now();
    while !path.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it wrote {}",
            path.display()
        );
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "{} was not written within 60 s",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Start `biped --quiet args` in `dir` with stderr captured (and stdin closed).
pub fn spawn(dir: &Path, args: &[&str]) -> Child {
    biped()
        .current_dir(dir)
        .arg("--quiet")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait at most `limit` for `child` to end; its exit code and stderr.
pub fn finish_within(child: &mut Child, limit: Duration, what: &str) -> (Option<i32>, String) {
    let code = exit_within(child, limit, what);
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    (code, err)
}
