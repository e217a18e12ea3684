//! Where a command's outputs go: a directory holding `scenario.json` (the scenario as run,
//! seed included), `summary.json`, figure CSVs with plots beside them, and checkpoints. Every
//! file is written atomically by `biped_report`, so an interrupted run never leaves half a
//! file, and a failing run leaves what it had completed.
//!
//! One directory holds one run, and a run knows what it wrote. Its manifest,
//! [`MANIFEST_FILE`], lists every file the run writes: a name is added, and the manifest
//! rewritten, before the file itself is written, so a run killed at any moment leaves a
//! manifest naming everything it left. A directory is used if it is new or empty, or if it
//! holds a run's manifest:
//! - without `--force`, it is refused while a file its manifest lists is still there, so a
//!   rerun never replaces a learned checkpoint or leaves an old picture beside a new summary;
//! - with `--force`, the files its manifest lists are removed first, and nothing else: not
//!   a file the manifest does not list, and never a file the current command reads (its
//!   `--checkpoint`, `--from`, `--scenario`, a shard being merged), which the new run replaces
//!   only if it writes a file of that name itself (`learn --from DIR/checkpoint.json --out DIR`
//!   saves its checkpoint over the one it resumed from).
//!
//! A directory that holds anything but no manifest is refused, `--force` or not: its files
//! are not a run's, and there is no telling which of them `--force` could remove.
//!
//! A run holds a lock on its directory for its whole life, so two runs never write into one
//! directory at once: [`LOCK_FILE`], locked with `flock(2)` (which the kernel releases when
//! the process ends, however it ends) and holding the run's process id, which a second run
//! names when it is refused. A lock file left by a run that was killed is not locked and is
//! taken over; where the file system cannot lock, the process id is checked instead and the
//! lock of a process that no longer runs is taken over. Temporaries that a killed run left
//! behind are always removed.

use anyhow::{bail, Result};
use biped_control::Scenario;
use biped_report::{plot_table, PlotSpec, Table};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The run's manifest inside its directory: the files the run wrote.
pub const MANIFEST_FILE: &str = ".biped-run.json";
/// The run's lock inside its directory: locked while the run lives, with its process id.
pub const LOCK_FILE: &str = ".biped-run.lock";
/// The manifest's format; a file without it is not a manifest.
const MANIFEST_FORMAT: &str = "biped-run/1";
/// A manifest larger than this is not one of ours (a run writes some dozens of names).
const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// [`MANIFEST_FILE`]: which command ran, and every file it wrote, by name.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    /// The command, as `default_dir` names it (`sim`, `learn`, `learn-hw`, ...).
    command: String,
    /// The files the run wrote (or began to write), plain names in the directory, sorted.
    files: BTreeSet<String>,
}

pub struct OutDir {
    dir: PathBuf,
    command: String,
    /// What the manifest lists so far.
    written: Mutex<BTreeSet<String>>,
    /// The locked [`LOCK_FILE`], held until the run ends (dropping it unlocks).
    _lock: File,
    /// Whether this run created the directory.
    created: bool,
}

impl OutDir {
    /// The requested directory, or `results/runs/<command>-<scenario>-seed<N>` (the scenario's
    /// name is checked to be a plain file name); created if missing, locked for this run, and
    /// given a fresh manifest. Refused if another run holds it, if it holds files but no
    /// manifest, or if it holds an earlier run's files, unless `force`, which removes them
    /// (all those the manifest lists, except `inputs`, the files this command reads).
    pub fn prepare(
        requested: Option<&Path>,
        command: &str,
        scenario: &str,
        seed: u64,
        force: bool,
        inputs: &[&Path],
    ) -> Result<OutDir> {
        let dir = match requested {
            Some(d) => d.to_path_buf(),
            None => default_dir(command, scenario, seed),
        };
        // Refuse a directory of foreign files before creating anything in it (a lock file
        // would be debris there).
        if dir.is_dir() {
            inspect(&dir)?;
        } else if dir.exists() {
            bail!(
                "the output directory {} exists and is not a directory; choose another --out DIR",
                dir.display()
            );
        }
        let created = !dir.exists();
        std::fs::create_dir_all(&dir).map_err(|e| {
            crate::exit::Environment(format!(
                "cannot create the output directory {}: {e}",
                dir.display()
            ))
        })?;
        let (lock, lock_created) = lock(&dir)?;
        match clear(&dir, force, inputs) {
            Ok(()) => {}
            Err(e) => {
                if lock_created {
                    // Nothing of this run may stay behind in a directory it refused.
                    let _ = std::fs::remove_file(dir.join(LOCK_FILE));
                }
                return Err(e);
            }
        }
        let out = OutDir {
            dir,
            command: command.to_string(),
            written: Mutex::new(BTreeSet::new()),
            _lock: lock,
            created,
        };
        out.write_manifest(&BTreeSet::new())?;
        Ok(out)
    }

    /// For the one-line result: where the outputs are.
    pub fn outputs_in(&self) -> String {
        format!("outputs in {}", self.dir().display())
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the file `name` of this run is, for messages. Files are written through
    /// [`OutDir::new_file`] (or `json`, `csv`, `write`), which lists them in the manifest.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The path to write the file `name` at, listed in the manifest first (so that a run
    /// stopped while writing it still owns it).
    pub fn new_file(&self, name: &str) -> Result<PathBuf> {
        let mut written = self.written.lock().unwrap_or_else(|e| e.into_inner());
        if !written.contains(name) {
            check_plain_name(name)?;
            let mut next = written.clone();
            next.insert(name.to_string());
            self.write_manifest(&next)?;
            *written = next;
        }
        Ok(self.dir.join(name))
    }

    /// Write the file `name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        biped_report::atomic_write(self.new_file(name)?, bytes)?;
        Ok(())
    }

    pub fn json<T: serde::Serialize + ?Sized>(&self, name: &str, value: &T) -> Result<()> {
        biped_report::write_json(self.new_file(name)?, value)?;
        Ok(())
    }

    /// `scenario.json`: the scenario as run, with the run's seed.
    pub fn scenario(&self, scenario: &Scenario, seed: u64) -> Result<()> {
        let mut s = scenario.clone();
        s.seed = seed;
        self.json("scenario.json", &s)
    }

    pub fn csv(&self, name: &str, table: &Table) -> Result<()> {
        biped_report::write_csv(self.new_file(name)?, table)?;
        Ok(())
    }

    /// `name.csv` with every row, and its plot `name.png` of the rows whose first column is
    /// at most `x_max` (a whole walk of dense oscillations does not read as a plot; the
    /// paper's walk figures show 18 s).
    pub fn figure_window(
        &self,
        name: &str,
        table: &Table,
        spec: &PlotSpec,
        x_max: f64,
    ) -> Result<()> {
        self.csv(&format!("{name}.csv"), table)?;
        let window = Table::new(
            table.columns.clone(),
            table
                .rows
                .iter()
                .filter(|r| r[0] <= x_max)
                .cloned()
                .collect(),
        )?;
        let png = self.new_file(&format!("{name}.png"))?;
        if let Some(warning) = plot_table(png, &window, spec)? {
            eprintln!("warning: {name}.png has no text: {warning}");
        }
        Ok(())
    }

    /// `name.csv` and its plot `name.png`. A missing font only costs the plot its text (the
    /// CSV is the data); the warning is printed once per plot.
    pub fn figure(&self, name: &str, table: &Table, spec: &PlotSpec) -> Result<()> {
        self.figure_window(name, table, spec, f64::INFINITY)
    }

    fn write_manifest(&self, files: &BTreeSet<String>) -> Result<()> {
        let manifest = Manifest {
            format: MANIFEST_FORMAT.to_string(),
            command: self.command.clone(),
            files: files.clone(),
        };
        biped_report::write_json(self.dir.join(MANIFEST_FILE), &manifest)?;
        Ok(())
    }
}

impl Drop for OutDir {
    /// A run that wrote nothing (it failed on bad input found after the directory was
    /// prepared, a port that does not exist) leaves no manifest or lock where nothing else
    /// is, nor a directory it created: nothing of it is left behind.
    fn drop(&mut self) {
        let wrote = !self
            .written
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_empty();
        if wrote {
            return;
        }
        let only_ours = std::fs::read_dir(&self.dir).is_ok_and(|entries| {
            entries.flatten().all(|e| {
                let name = e.file_name();
                name == MANIFEST_FILE || name == LOCK_FILE
            })
        });
        if only_ours {
            let _ = std::fs::remove_file(self.dir.join(MANIFEST_FILE));
            let _ = std::fs::remove_file(self.dir.join(LOCK_FILE));
            if self.created {
                let _ = std::fs::remove_dir(&self.dir);
            }
        }
    }
}

/// `results/runs/<command>-<scenario>-seed<N>`, where a command writes without `--out`.
pub fn default_dir(command: &str, scenario: &str, seed: u64) -> PathBuf {
    PathBuf::from("results")
        .join("runs")
        .join(format!("{command}-{scenario}-seed{seed}"))
}

/// A name a manifest may list: a plain file name in the directory, not hidden (so never the
/// manifest, the lock or a temporary), never a path elsewhere.
fn check_plain_name(name: &str) -> Result<()> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && !name.contains(['/', '\\', '\0'])
        && Path::new(name).file_name() == Some(std::ffi::OsStr::new(name));
    if !plain {
        bail!("`{name}` is not a plain file name for a run's output");
    }
    Ok(())
}

/// What is in a run directory: its manifest (if any) and the names of everything else.
struct Contents {
    manifest: Option<Manifest>,
    /// Every entry but the manifest, the lock and write temporaries, sorted.
    others: Vec<String>,
}

/// Read `dir`'s contents and refuse it if it holds something but no manifest.
fn inspect(dir: &Path) -> Result<Contents> {
    let shown = dir.display();
    let entries = std::fs::read_dir(dir).map_err(|e| {
        crate::exit::Environment(format!("cannot read the output directory {shown}: {e}"))
    })?;
    let mut others = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| {
            crate::exit::Environment(format!("cannot read the output directory {shown}: {e}"))
        })?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = name == MANIFEST_FILE || name == LOCK_FILE || is_temporary(&name);
        if !ours {
            others.push(name);
        }
    }
    others.sort();
    let manifest_path = dir.join(MANIFEST_FILE);
    let manifest = if manifest_path.exists() {
        Some(read_manifest(&manifest_path)?)
    } else {
        None
    };
    if manifest.is_none() && !others.is_empty() {
        bail!(
            "the output directory {shown} holds files that no biped run wrote ({}): it has no \
             run manifest ({MANIFEST_FILE}), so biped neither writes among them nor removes \
             any with --force; choose a new or empty --out DIR",
            list(&others)
        );
    }
    Ok(Contents { manifest, others })
}

/// A write temporary of `biped_report::atomic_write` (`.NAME.PID.N.tmp`).
fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(".tmp")
}

fn read_manifest(path: &Path) -> Result<Manifest> {
    let shown = path.display();
    let damaged = |what: String| {
        anyhow::anyhow!(
            "{shown} is damaged ({what}), so there is no telling which files of its directory \
             a run wrote; remove them by hand or choose another --out DIR"
        )
    };
    let text = biped_robot::input::read_text(path, MAX_MANIFEST_BYTES, "a run manifest")
        .map_err(|e| damaged(e.problem()))?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| damaged(e.to_string()))?;
    if manifest.format != MANIFEST_FORMAT {
        return Err(damaged(format!(
            "its format is `{}`, not `{MANIFEST_FORMAT}`",
            manifest.format
        )));
    }
    for name in &manifest.files {
        check_plain_name(name).map_err(|e| damaged(e.to_string()))?;
    }
    Ok(manifest)
}

/// Under the lock: refuse the directory if it holds an earlier run and not `force`; with
/// `force`, remove the files the earlier run wrote, except `inputs`.
fn clear(dir: &Path, force: bool, inputs: &[&Path]) -> Result<()> {
    biped_report::remove_stale_temporaries(dir)?;
    let contents = inspect(dir)?;
    let Some(manifest) = contents.manifest else {
        return Ok(());
    };
    let earlier: Vec<&String> = manifest
        .files
        .iter()
        .filter(|name| contents.others.contains(name))
        .collect();
    if earlier.is_empty() {
        return Ok(());
    }
    if !force {
        let names: Vec<String> = earlier.iter().map(|n| n.to_string()).collect();
        bail!(
            "the output directory {} holds an earlier `{}` run ({}); choose another --out DIR, \
             or pass --force to replace that run's files",
            dir.display(),
            manifest.command,
            list(&names)
        );
    }
    let inputs: Vec<Identity> = inputs.iter().filter_map(|p| identity(p)).collect();
    for name in earlier {
        let path = dir.join(name);
        if identity(&path).is_some_and(|id| inputs.contains(&id)) {
            continue;
        }
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(crate::exit::Environment(format!(
                    "--force: cannot remove {}: {e}",
                    path.display()
                ))
                .into())
            }
        }
    }
    Ok(())
}

/// Which file a path is, whatever the path says (symbolic links followed, hard links seen
/// as one): the device and inode on Unix, the canonical path elsewhere.
#[derive(Debug, PartialEq)]
struct Identity(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

#[cfg(unix)]
fn identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some(Identity((m.dev(), m.ino())))
}

#[cfg(not(unix))]
fn identity(path: &Path) -> Option<Identity> {
    path.canonicalize().ok().map(Identity)
}

/// Lock `dir` for this run: its [`LOCK_FILE`], locked and holding this process's id; and
/// whether this run created the file.
fn lock(dir: &Path) -> Result<(File, bool)> {
    let path = dir.join(LOCK_FILE);
    let environment = |what: &str, e: std::io::Error| {
        anyhow::Error::from(crate::exit::Environment(format!(
            "cannot {what} the lock {}: {e}",
            path.display()
        )))
    };
    let created = !path.exists();
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| environment("open", e))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = holder_pid(&mut file);
            refuse_held(dir, &path, holder)?;
        }
        // A file system without locks: the process id in the file decides.
        Err(std::fs::TryLockError::Error(_)) => {
            if let Some(pid) = holder_pid(&mut file) {
                if pid != std::process::id() && process_runs(pid) {
                    refuse_held(dir, &path, Some(pid))?;
                }
            }
        }
    }
    file.set_len(0).map_err(|e| environment("write", e))?;
    file.rewind().map_err(|e| environment("write", e))?;
    writeln!(file, "{}", std::process::id()).map_err(|e| environment("write", e))?;
    Ok((file, created))
}

fn refuse_held(dir: &Path, lock: &Path, holder: Option<u32>) -> Result<()> {
    let who = holder.map_or_else(
        || "whose process id is not yet written".to_string(),
        |p| format!("PID {p}"),
    );
    bail!(
        "the output directory {} is in use by another biped run ({who}; its lock is {}); wait \
         for that run to end, or choose another --out DIR",
        dir.display(),
        lock.display()
    )
}

/// The process id a lock file holds, if it holds one.
fn holder_pid(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.rewind().ok()?;
    file.take(64).read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
}

/// Whether process `pid` runs (on a system without `/proc`, every process is taken to run).
fn process_runs(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// `a`, `b`, `c`, ...
fn list(names: &[String]) -> String {
    let mut shown = names.iter().take(3).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > 3 {
        shown.push_str(", ...");
    }
    shown
}
