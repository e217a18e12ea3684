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
