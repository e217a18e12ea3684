//! Sweeps: many independent runs of one command (`bench`'s seeds, `ablate`'s variants times
//! seeds, a robustness grid), on every core of one machine and across the machines of a
//! cluster.
//!
//! A command describes its sweep as a [`Plan`]: the runs' stable keys in table order, how to
//! run one of them, and how to write the table of any of them. [`run`] runs a plan's runs on a
//! rayon pool of `--jobs` threads. Each run builds its own simulator and controller from the
//! scenario and its seed and draws only from its own seeded streams; the threads share nothing
//! but the stop flag of SIGINT/SIGTERM, and the results are put back in job order before
//! anything is written. The table therefore holds the same bytes for every number of threads,
//! the measured wall times aside.
//!
//! With `--shard K/N` only the jobs whose index is K-1 modulo N run (round robin, so a slice
//! of a variants-by-seeds sweep holds every variant), and they are written as a partial table,
//! `shard.json`: the plan itself, the sweep's fingerprint (a hash of the command, this
//! program's version, the plan with its scenario and the job keys), the shard's index and
//! count, its runs with their job indices and keys, whether it finished, and a checksum of all
//! that. It is rewritten after every run, so a shard killed without warning is seen as
//! unfinished and can be rerun alone. [`merge`] checks a set of partial tables (one sweep,
//! every shard exactly once, each finished and undamaged, every run present) and writes the
//! table the unsharded sweep writes, through the same [`Plan::write_table`] and
//! [`Plan::finish`].
//!
//! A new sweep command implements [`Plan`], calls [`run`] with its `--jobs` and `--shard`
//! (`cli::SweepArgs`), and adds its plan to the one `match` in `commands/merge.rs`.

use crate::output::OutDir;
use anyhow::{bail, Context, Result};
use biped_control::Scenario;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// The partial table's file name inside a shard's output directory.
pub const SHARD_FILE: &str = "shard.json";
/// The partial table's format; a file without it is not a shard.
const FORMAT: &str = "biped-sweep-shard/1";
/// Shards written by another version may compute their runs differently: the version is part
/// of the fingerprint, so `merge` refuses to mix them.
const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A sweep as a command defines it. The plan is serialised into every partial table, so that
/// `merge` can rebuild the job list and write the outputs without the original command line:
/// whatever `write_table` and `finish` need must be in its serialised form (a plan holding a
/// large input, such as a checkpoint, may keep a digest of it there and skip the rest).
pub trait Plan: Serialize + DeserializeOwned + Sync {
    /// The command as typed (`bench`); `merge` picks the plan's type by it.
    const COMMAND: &'static str;
    /// One run's outcome, as its row of the table. It must come back from JSON exactly as it
    /// went in (a missing number is an `Option`, never a NaN, which JSON cannot hold).
    type Run: Serialize + DeserializeOwned + Clone + Send;

    /// The scenario and seed that name the default output directory and go to `scenario.json`.
    fn scenario(&self) -> (&Scenario, u64);
    /// The runs' keys, unique, in table order; job `i` is the run of key `i`.
    fn keys(&self) -> Vec<String>;
    /// Run job `i`, from any thread: everything it draws must come from its own seeded
    /// streams. It stops at the next control period once a signal sets the stop flag.
    fn run(&self, job: usize) -> Result<Self::Run>;
    /// Write the table of `runs` (in job order): after each run with those finished so far,
    /// and once more with all of them.
    fn write_table(&self, out: &OutDir, runs: &[Self::Run]) -> Result<()>;
    /// With every run in the table: the summary, the one-line result, the exit code.
    fn finish(&self, out: &OutDir, runs: &[Self::Run]) -> Result<ExitCode>;
    /// A signal stopped the (unsharded) sweep with `runs` finished, after their table was
    /// written: what the command writes to say so (its summary, marked interrupted). Nothing
    /// by default.
    fn interrupted(&self, _out: &OutDir, _runs: &[Self::Run]) -> Result<()> {
        Ok(())
    }
}

/// The K-th (1-based) of N deterministic slices of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// More slices than this is a typo, not a cluster.
const MAX_SHARDS: usize = 1_000_000;

impl Shard {
    /// `K/N`, with 1 <= K <= N (the flag's parser: the message names the value).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let not_k_of_n = || {
            format!("`{s}` is not K/N (run the K-th of N slices of the sweep, e.g. --shard 2/8)")
        };
        let (k, n) = s.trim().split_once('/').ok_or_else(not_k_of_n)?;
        let k: usize = k.trim().parse().map_err(|_| not_k_of_n())?;
        let n: usize = n.trim().parse().map_err(|_| not_k_of_n())?;
        if n == 0 || n > MAX_SHARDS {
            return Err(format!(
                "`{s}`: the number of shards N must be from 1 to {MAX_SHARDS}"
            ));
        }
        if k == 0 || k > n {
            return Err(format!("`{s}`: the shard K must be from 1 to N = {n}"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// The job indices of this slice of a sweep of `total` jobs, ascending.
    pub fn jobs(&self, total: usize) -> Vec<usize> {
        (self.index - 1..total).step_by(self.count).collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How to run a sweep: threads, and which slice.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Runs at once (at least 1; more than there are runs starts no idle threads).
    pub jobs: usize,
    pub shard: Option<Shard>,
    pub quiet: bool,
}

impl Options {
    /// `--jobs` defaults to the cores this process may use.
    pub fn new(jobs: Option<usize>, shard: Option<Shard>, quiet: bool) -> Options {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Options {
            jobs: jobs.unwrap_or(cores).max(1),
            shard,
            quiet,
        }
    }
}

/// One run in a partial table.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry<R> {
    job: usize,
    key: String,
    run: R,
}

/// `shard.json`. Generic over references too, so that writing needs no copies.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Partial<P, R> {
    format: String,
    command: String,
    version: String,
    fingerprint: String,
    shard: Shard,
    runs_in_sweep: usize,
    runs_in_shard: usize,
    /// False until every run of the shard is in `runs`: an interrupted or killed shard.
    complete: bool,
    runs: Vec<Entry<R>>,
    plan: P,
    /// FNV-1a of the canonical JSON of everything else.
    checksum: String,
}

/// The fields `merge` compares across files before it knows the plan's type.
#[derive(Deserialize)]
struct Header {
    command: String,
    version: String,
    fingerprint: String,
    shard: Shard,
}

/// FNV-1a, 64 bits: a stable hash of our own (std's hasher may change between releases, and
/// a fingerprint must not), for telling sweeps apart and damage from intact files; nothing
/// here defends against a forger.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The fingerprint of a sweep: its command, this program's version, the plan (scenario
/// included) and the job keys.
fn fingerprint<P: Plan>(plan: &P, keys: &[String]) -> Result<String> {
    let identity = serde_json::json!({
        "command": P::COMMAND,
        "version": VERSION,
        "plan": serde_json::to_value(plan).context("cannot serialise the sweep's plan")?,
        "keys": keys,
    });
    Ok(format!("{:016x}", fnv1a64(identity.to_string().as_bytes())))
}

/// The checksum of a partial table held as JSON: of its compact form without the checksum
/// field. The same for the value that was written and the one read back, since every f64
/// comes back bit for bit (serde_json's `float_roundtrip`) and keys keep one order.
fn checksum_of(value: &Value) -> String {
    let mut body = value.clone();
    if let Some(map) = body.as_object_mut() {
        map.remove("checksum");
    }
    format!("fnv1a64:{:016x}", fnv1a64(body.to_string().as_bytes()))
}

/// Check that the keys are unique: a key twice would be one run twice in the table.
fn check_unique(keys: &[String]) -> Result<()> {
    let mut seen = std::collections::BTreeSet::new();
    for k in keys {
        if !seen.insert(k.as_str()) {
            bail!("the sweep lists the run `{k}` twice");
        }
    }
    Ok(())
}

/// The output directory for a sweep's table or one of its shards, with `scenario.json`;
/// `inputs` are the files the command reads (never removed by `force`).
fn prepare_out<P: Plan>(
    plan: &P,
    requested: Option<&Path>,
    force: bool,
    shard: Option<Shard>,
    inputs: &[&Path],
) -> Result<OutDir> {
    let (scenario, seed) = plan.scenario();
    // By default each shard gets its own directory beside the sweep's, so shards run on one
    // machine (GNU parallel) do not refuse each other and the merged table can go where the
    // unsharded one would.
    let default_shard_dir = shard.map(|s| {
        let dir = crate::output::default_dir(P::COMMAND, &scenario.name, seed);
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        dir.with_file_name(format!("{name}-shard{}of{}", s.index, s.count))
    });
    let requested = requested.or(default_shard_dir.as_deref());
    let out = OutDir::prepare(requested, P::COMMAND, &scenario.name, seed, force, inputs)?;
    out.scenario(scenario, seed)?;
    Ok(out)
}

/// Write a shard's partial table with the runs finished so far.
fn write_partial<P: Plan>(
    plan: &P,
    out: &OutDir,
    keys: &[String],
    fingerprint: &str,
    shard: Shard,
    finished: &BTreeMap<usize, P::Run>,
    complete: bool,
) -> Result<()> {
    let mut partial = Partial {
        format: FORMAT.to_string(),
        command: P::COMMAND.to_string(),
        version: VERSION.to_string(),
        fingerprint: fingerprint.to_string(),
        shard,
        runs_in_sweep: keys.len(),
        runs_in_shard: shard.jobs(keys.len()).len(),
        complete,
        runs: finished
            .iter()
            .map(|(&job, run)| Entry {
                job,
                key: keys[job].clone(),
                run,
            })
            .collect(),
        plan,
        checksum: String::new(),
    };
    let value = serde_json::to_value(&partial).context("cannot serialise the partial table")?;
    partial.checksum = checksum_of(&value);
    out.json(SHARD_FILE, &partial)
}

/// Records the runs finished so far (in job order), from the collecting thread only.
type Record<'a, R> = dyn FnMut(&BTreeMap<usize, R>) -> Result<()> + 'a;

/// What the pool brought back.
struct Outcome<R> {
    finished: BTreeMap<usize, R>,
    /// Runs that failed, in the order they failed.
    failures: Vec<(usize, anyhow::Error)>,
    /// Recording a finished run failed (a full disk, say): the sweep stopped.
    record_error: Option<anyhow::Error>,
}

/// Run `selected` jobs on `jobs` threads. Workers take the next job in order, so the runs
/// start in table order whatever the number of threads; each result goes to this thread,
/// which alone counts it on the bar and records it, so nothing is printed or written from two
/// threads at once. After a failure, a failed record or a signal no further job starts; the
/// runs under way end (at the next control period, after a signal).
fn execute<P: Plan>(
    plan: &P,
    selected: &[usize],
    jobs: usize,
    bar: &indicatif::ProgressBar,
    record: &mut Record<'_, P::Run>,
) -> Result<Outcome<P::Run>> {
    let threads = jobs.clamp(1, selected.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("biped-sweep-{i}"))
        .build()
        .map_err(|e| {
            crate::exit::Environment(format!("cannot start {threads} worker threads: {e}"))
        })?;
    let next = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let mut outcome = Outcome {
        finished: BTreeMap::new(),
        failures: Vec::new(),
        record_error: None,
    };
    let (tx, rx) = mpsc::channel::<(usize, Result<P::Run>)>();
    // In place: this thread receives while the pool's threads run (a blocking receive inside
    // the pool would take one of its threads).
    pool.in_place_scope(|scope| {
        for _ in 0..threads {
            let tx = tx.clone();
            let (next, abort) = (&next, &abort);
            scope.spawn(move |_| loop {
                if abort.load(Ordering::SeqCst) || crate::signal::stop_requested() {
                    break;
                }
                let Some(&job) = selected.get(next.fetch_add(1, Ordering::SeqCst)) else {
                    break;
                };
                if tx.send((job, plan.run(job))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (job, result) in rx {
            match result {
                Ok(run) => {
                    outcome.finished.insert(job, run);
                    bar.inc(1);
                    if outcome.record_error.is_none() {
                        if let Err(e) = record(&outcome.finished) {
                            abort.store(true, Ordering::SeqCst);
                            outcome.record_error = Some(e);
                        }
                    }
                }
                Err(e) => {
                    abort.store(true, Ordering::SeqCst);
                    outcome.failures.push((job, e));
                }
            }
        }
    });
    Ok(outcome)
}

/// Run a sweep (or the slice `options.shard` of it) into `out` (default: the command's
/// directory, or a shard's own beside it) and write its table, or the shard's partial table.
/// A complete shard exits 0 whatever its runs did: the sweep's goal is judged by `merge`.
/// `inputs` are the files the command reads (its scenario, its checkpoint), which `force`
/// never removes.
pub fn run<P: Plan>(
    plan: &P,
    out: Option<&Path>,
    force: bool,
    options: &Options,
    inputs: &[&Path],
) -> Result<ExitCode> {
    let keys = plan.keys();
    if keys.is_empty() {
        bail!("the {} sweep has no runs", P::COMMAND);
    }
    check_unique(&keys)?;
    let fingerprint = fingerprint(plan, &keys)?;
    let out = prepare_out(plan, out, force, options.shard, inputs)?;
    let selected = match options.shard {
        Some(s) => s.jobs(keys.len()),
        None => (0..keys.len()).collect(),
    };
    let label = match options.shard {
        Some(s) => format!("{} shard {s}", P::COMMAND),
        None => P::COMMAND.to_string(),
    };
    let bar = crate::progress::bar(
        selected.len() as u64,
        &format!(
            "{label} [{{bar:30}}] {{pos}}/{{len}} runs, {{elapsed}} so far, about {{eta}} to go"
        ),
        options.quiet,
    );
    let mut record = |finished: &BTreeMap<usize, P::Run>| -> Result<()> {
        match options.shard {
            Some(s) => write_partial(plan, &out, &keys, &fingerprint, s, finished, false),
            None => plan.write_table(&out, &finished.values().cloned().collect::<Vec<_>>()),
        }
    };
    if options.shard.is_some() {
        // From the start, so that a shard killed before its first run ends is seen unfinished.
        record(&BTreeMap::new())?;
    }
    let outcome = execute(plan, &selected, options.jobs, &bar, &mut record)?;
    bar.finish_and_clear();
    if let Some(e) = outcome.record_error {
        return Err(e);
    }
    let Outcome {
        finished, failures, ..
    } = outcome;
    if finished.len() < selected.len() {
        let runs: Vec<P::Run> = finished.values().cloned().collect();
        let error =
            unfinished_error::<P>(&keys, &selected, &finished, failures, options.shard, &out);
        if options.shard.is_none() && crate::exit::code_for(&error) == crate::exit::INTERRUPTED {
            plan.interrupted(&out, &runs)?;
        }
        return Err(error);
    }
    match options.shard {
        Some(s) => {
            write_partial(plan, &out, &keys, &fingerprint, s, &finished, true)?;
            eprintln!(
                "shard {s}: {} of the sweep's {} runs in {}; join every shard with `biped merge`",
                finished.len(),
                keys.len(),
                out.path(SHARD_FILE).display()
            );
            Ok(ExitCode::SUCCESS)
        }
        None => {
            let runs: Vec<P::Run> = finished.into_values().collect();
            plan.write_table(&out, &runs)?;
            plan.finish(&out, &runs)
        }
    }
}

/// Why a sweep did not finish every selected run: a run's own error if one failed (bad input
/// found late, a full disk), else an interruption saying what was kept and where.
fn unfinished_error<P: Plan>(
    keys: &[String],
    selected: &[usize],
    finished: &BTreeMap<usize, P::Run>,
    mut failures: Vec<(usize, anyhow::Error)>,
    shard: Option<Shard>,
    out: &OutDir,
) -> anyhow::Error {
    // A run's own error (bad input found late, a full disk) wins over interruptions; of
    // several, the lowest job's is reported, as a serial sweep would have met it first.
    failures.sort_by_key(|(job, _)| *job);
    let interrupted = |e: &anyhow::Error| crate::exit::code_for(e) == crate::exit::INTERRUPTED;
    if let Some((job, e)) = failures.into_iter().find(|(_, e)| !interrupted(e)) {
        return e.context(format!("{} run `{}`", P::COMMAND, keys[job]));
    }
    let missing: Vec<&str> = selected
        .iter()
        .filter(|j| !finished.contains_key(j))
        .map(|&j| keys[j].as_str())
        .collect();
    let outputs = match shard {
        Some(s) => format!(
            "shard {s}: {} of {} runs finished, recorded as unfinished in {}; `biped merge` \
             refuses the shard until it is rerun (the same command with --force)",
            finished.len(),
            selected.len(),
            out.path(SHARD_FILE).display()
        ),
        None => format!(
            "{} of {} runs finished and are in the table in {}; not run or not finished: {}",
            finished.len(),
            selected.len(),
            out.dir().display(),
            list(&missing)
        ),
    };
    crate::exit::Interrupted { outputs }.into()
}

/// `a`, `b`, `c` and 2 more.
fn list(names: &[&str]) -> String {
    let shown: Vec<String> = names.iter().take(3).map(|n| format!("`{n}`")).collect();
    match names.len() {
        0 => "none".to_string(),
        n if n > 3 => format!("{} and {} more", shown.join(", "), n - 3),
        _ => shown.join(", "),
    }
}

/// A partial table as read, checked for damage but not yet against the others.
pub struct ShardFile {
    path: PathBuf,
    value: Value,
    header: Header,
}

impl ShardFile {
    /// The command whose sweep this is, to pick the plan's type.
    pub fn command(&self) -> &str {
        &self.header.command
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Read one partial table: a shard's output directory, or its `shard.json` itself.
fn read_shard(given: &Path) -> Result<ShardFile> {
    let path = if given.is_dir() {
        given.join(SHARD_FILE)
    } else {
        given.to_path_buf()
    };
    let shown = path.display();
    use biped_robot::input::{read_text, InputError, MAX_CHECKPOINT_BYTES};
    let text = match read_text(&path, MAX_CHECKPOINT_BYTES, "a partial table") {
        Ok(t) => t,
        Err(InputError::Read { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
            bail!(
                "{shown} does not exist; merge takes the output directories of `--shard K/N` \
                 runs (or their {SHARD_FILE})"
            )
        }
        Err(InputError::NotText { .. }) => bail!("{shown} is damaged: not text"),
        Err(e @ InputError::Read { .. }) => {
            return Err(crate::exit::Environment(e.to_string()).into())
        }
        Err(e) => bail!("{e}"),
    };
    let value: Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{shown} is damaged: not complete JSON ({e})"))?;
    if value.get("format").and_then(Value::as_str) != Some(FORMAT) {
        bail!("{shown} is not a sweep shard's partial table (it has no format `{FORMAT}`)");
    }
    if value.get("checksum").and_then(Value::as_str) != Some(checksum_of(&value).as_str()) {
        bail!(
            "{shown} is damaged: its contents do not match its checksum (cut, corrupted or \
             edited); rerun that shard"
        );
    }
    let header: Header = serde_json::from_value(value.clone())
        .map_err(|e| anyhow::anyhow!("{shown} is damaged: {e}"))?;
    Ok(ShardFile {
        path,
        value,
        header,
    })
}

/// Read every partial table and check that they are the shards of one sweep, each once, none
/// missing; ordered by shard index.
pub fn read_shards(given: &[PathBuf]) -> Result<Vec<ShardFile>> {
    if given.is_empty() {
        bail!("merge needs the partial tables of every shard of a sweep");
    }
    let mut shards = given
        .iter()
        .map(|p| read_shard(p))
        .collect::<Result<Vec<_>>>()?;
    let first = &shards[0];
    for s in &shards[1..] {
        let (a, b) = (&first.header, &s.header);
        if a.command != b.command || a.fingerprint != b.fingerprint {
            bail!(
                "{} is a shard of a different sweep than {} ({} sweep {} of biped {}, against \
                 {} sweep {} of biped {}); merge joins the shards of one sweep",
                s.path.display(),
                first.path.display(),
                b.command,
                b.fingerprint,
                b.version,
                a.command,
                a.fingerprint,
                a.version
            );
        }
        if a.shard.count != b.shard.count {
            bail!(
                "{} is shard {} but {} is shard {} of the same sweep: the shards must come from \
                 one --shard K/N slicing",
                s.path.display(),
                b.shard,
                first.path.display(),
                a.shard
            );
        }
    }
    let count = first.header.shard.count;
    let mut by_index: BTreeMap<usize, &Path> = BTreeMap::new();
    for s in &shards {
        if let Some(earlier) = by_index.insert(s.header.shard.index, &s.path) {
            bail!(
                "shard {} is given twice: {} and {}",
                s.header.shard,
                earlier.display(),
                s.path.display()
            );
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !by_index.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} of the sweep's {count} shards missing: {}; run them with --shard K/{count} and \
             give every shard's directory",
            missing.len(),
            missing.join(", ")
        );
    }
    shards.sort_by_key(|s| s.header.shard.index);
    Ok(shards)
}

/// One shard file, read and checked whole: its plan, the sweep's run keys, its runs by job,
/// and the directory it is in.
struct CheckedShard<P: Plan> {
    plan: P,
    keys: Vec<String>,
    runs: Vec<(usize, P::Run)>,
    dir: PathBuf,
    shard: Shard,
}

/// Read one shard and refuse it, naming the file, if it is damaged, was written by another
/// version, or did not finish.
fn check_shard<P: Plan>(file: ShardFile) -> Result<CheckedShard<P>> {
    let shown = file.path.display().to_string();
    let damaged = |what: String| anyhow::anyhow!("{shown} is damaged: {what}");
    let partial: Partial<P, P::Run> =
        serde_json::from_value(file.value).map_err(|e| damaged(e.to_string()))?;
    let these_keys = partial.plan.keys();
    if fingerprint(&partial.plan, &these_keys)? != partial.fingerprint {
        bail!(
            "{shown}: its plan does not give its fingerprint {}: it was written by another \
             version of biped ({}) or edited; rerun that shard with this one ({VERSION})",
            partial.fingerprint,
            partial.version
        );
    }
    if partial.runs_in_sweep != these_keys.len() {
        return Err(damaged(format!(
            "it counts {} runs in the sweep, its plan {}",
            partial.runs_in_sweep,
            these_keys.len()
        )));
    }
    let expected = partial.shard.jobs(these_keys.len());
    let mut present = std::collections::BTreeSet::new();
    let mut runs = Vec::new();
    for e in partial.runs {
        if !expected.contains(&e.job) || these_keys[e.job] != e.key || !present.insert(e.job) {
            return Err(damaged(format!(
                "its run {} `{}` is not one of shard {}'s runs, or is there twice",
                e.job, e.key, partial.shard
            )));
        }
        runs.push((e.job, e.run));
    }
    let missing: Vec<&str> = expected
        .iter()
        .filter(|j| !present.contains(j))
        .map(|&j| these_keys[j].as_str())
        .collect();
    if !missing.is_empty() || !partial.complete {
        bail!(
            "{shown} holds shard {} of a run that did not finish ({} of its {} runs; \
             missing {}): rerun that shard (the same command with --shard {} and --force), \
             then merge again",
            partial.shard,
            present.len(),
            expected.len(),
            list(&missing),
            partial.shard
        );
    }
    let dir = file
        .path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    Ok(CheckedShard {
        plan: partial.plan,
        keys: these_keys,
        runs,
        dir,
        shard: partial.shard,
    })
}

/// Join the partial tables of a sweep of `P` (as `read_shards` returned them) and write the
/// outputs the unsharded sweep writes into `out` (default: the unsharded sweep's directory).
/// Every run of the sweep must be there, from a finished shard; anything else is refused.
pub fn merge<P: Plan>(shards: Vec<ShardFile>, out: Option<&Path>, force: bool) -> Result<ExitCode> {
    let mut plan: Option<P> = None;
    let mut keys: Vec<String> = Vec::new();
    let mut runs: BTreeMap<usize, P::Run> = BTreeMap::new();
    let mut shard_dirs: Vec<(PathBuf, Shard)> = Vec::new();
    let mut shard_files: Vec<PathBuf> = Vec::new();
    for file in shards {
        shard_files.push(file.path.clone());
        let checked = check_shard::<P>(file)?;
        runs.extend(checked.runs);
        shard_dirs.push((checked.dir, checked.shard));
        if plan.is_none() {
            plan = Some(checked.plan);
            keys = checked.keys;
        }
    }
    let plan = plan.context("merge needs at least one shard")?;
    // `read_shards` saw every shard once and each shard every run of its slice, so this holds;
    // checked all the same, as merge must never drop a run.
    if runs.len() != keys.len() {
        bail!(
            "the shards hold {} of the sweep's {} runs",
            runs.len(),
            keys.len()
        );
    }
    // Never write over a shard being merged (with --force that would remove its table).
    let (scenario, seed) = plan.scenario();
    let target = out.map_or_else(
        || crate::output::default_dir(P::COMMAND, &scenario.name, seed),
        Path::to_path_buf,
    );
    if let Ok(target) = target.canonicalize() {
        for (dir, shard) in &shard_dirs {
            if dir.canonicalize().ok().as_ref() == Some(&target) {
                bail!(
                    "the output directory {} holds shard {shard} being merged; merge into another \
                     directory (--out DIR)",
                    target.display()
                );
            }
        }
    }
    let inputs: Vec<&Path> = shard_files.iter().map(PathBuf::as_path).collect();
    let out = prepare_out(&plan, Some(&target), force, None, &inputs)?;
    let runs: Vec<P::Run> = runs.into_values().collect();
    plan.write_table(&out, &runs)?;
    plan.finish(&out, &runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sweep of cheap runs, for the machinery alone: job `i`'s run is a pure function of
    /// its seed; `interrupt_at` makes that job stop as a signal would stop it.
    #[derive(Serialize, Deserialize)]
    struct Toy {
        scenario: Scenario,
        seeds: Vec<u64>,
        interrupt_at: Option<usize>,
    }

    #[derive(Serialize, Deserialize, Clone)]
    struct ToyRun {
        seed: u64,
        value: f64,
        missing: Option<f64>,
    }

    impl Plan for Toy {
        const COMMAND: &'static str = "toy";
        type Run = ToyRun;
        fn scenario(&self) -> (&Scenario, u64) {
            (&self.scenario, 7)
        }
        fn keys(&self) -> Vec<String> {
            self.seeds.iter().map(|s| format!("seed {s}")).collect()
        }
        fn run(&self, job: usize) -> Result<ToyRun> {
            if self.interrupt_at == Some(job) {
                return Err(biped_robot::RobotError::Interrupted("stop requested".into()).into());
            }
            let seed = self.seeds[job];
            // Later jobs finish first on several threads, so order is restored, not kept.
            std::thread::sleep(std::time::Duration::from_millis(
                5 * (self.seeds.len() - job) as u64,
            ));
            Ok(ToyRun {
                seed,
                // Values whose shortest decimal form is long: they must come back exactly.
                value: (seed as f64).sqrt() / 3.0 + 1e-300 * seed as f64,
                missing: seed.is_multiple_of(2).then_some(0.1 + 0.2),
            })
        }
        fn write_table(&self, out: &OutDir, runs: &[ToyRun]) -> Result<()> {
            let mut text = String::new();
            for r in runs {
                text.push_str(&format!("{} {:?} {:?}\n", r.seed, r.value, r.missing));
            }
            out.write("toy.md", text.as_bytes())?;
            Ok(())
        }
        fn finish(&self, out: &OutDir, runs: &[ToyRun]) -> Result<ExitCode> {
            out.json("summary.json", &serde_json::json!({ "runs": runs.len() }))?;
            Ok(ExitCode::SUCCESS)
        }
    }

    fn toy(seeds: &[u64]) -> Toy {
        Toy {
            scenario: Scenario::paper(),
            seeds: seeds.to_vec(),
            interrupt_at: None,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join("biped-sweep-tests")
            .join(format!("{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn options(jobs: usize, shard: Option<&str>) -> Options {
        Options::new(Some(jobs), shard.map(|s| Shard::parse(s).unwrap()), true)
    }

    fn read(path: PathBuf) -> Vec<u8> {
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    fn merge_dirs(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
        merge::<Toy>(read_shards(dirs)?, Some(out), false)
    }

    #[test]
    fn fnv1a64_gives_the_published_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn shard_specs_are_k_of_n() {
        assert_eq!(Shard::parse("2/8").unwrap(), Shard { index: 2, count: 8 });
        assert_eq!(Shard::parse(" 1 / 1 ").unwrap().to_string(), "1/1");
        for bad in [
            "0/3",
            "4/3",
            "3",
            "a/b",
            "1/0",
            "-1/3",
            "1/3/5",
            "",
            "1/2000000",
        ] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains(&format!("`{bad}`")), "{bad}: {e}");
        }
    }

    #[test]
    fn the_slices_of_a_sweep_hold_every_job_once_round_robin() {
        for total in [0, 1, 5, 12, 13] {
            for count in 1..=7 {
                let mut all: Vec<usize> = (1..=count)
                    .flat_map(|k| Shard { index: k, count }.jobs(total))
                    .collect();
                all.sort();
                assert_eq!(all, (0..total).collect::<Vec<_>>(), "{total} in {count}");
            }
        }
        assert_eq!(Shard { index: 2, count: 3 }.jobs(8), vec![1, 4, 7]);
    }

    #[test]
    fn every_number_of_threads_writes_the_same_table_and_merged_shards_write_it_too() {
        let dir = scratch("threads");
        let plan = toy(&[3, 1, 4, 10, 5, 9, 2]);
        for jobs in [1, 3] {
            let out = dir.join(format!("j{jobs}"));
            run(&plan, Some(&out), false, &options(jobs, None), &[]).unwrap();
        }
        let one = read(dir.join("j1/toy.md"));
        assert_eq!(one, read(dir.join("j3/toy.md")));
        assert_eq!(String::from_utf8_lossy(&one).lines().count(), 7);
        assert!(String::from_utf8_lossy(&one).starts_with("3 "), "job order");

        let shards: Vec<PathBuf> = (1..=3).map(|k| dir.join(format!("s{k}"))).collect();
        for (k, s) in shards.iter().enumerate() {
            let spec = format!("{}/3", k + 1);
            run(&plan, Some(s), false, &options(2, Some(&spec)), &[]).unwrap();
            assert!(
                !s.join("toy.md").exists(),
                "a shard writes only its partial table"
            );
        }
        // Given in any order.
        let given = [
            shards[2].clone(),
            shards[0].clone(),
            shards[1].join(SHARD_FILE),
        ];
        merge_dirs(&given, &dir.join("m")).unwrap();
        for f in ["toy.md", "summary.json", "scenario.json"] {
            assert_eq!(
                read(dir.join("m").join(f)),
                read(dir.join("j1").join(f)),
                "{f}"
            );
        }
    }

    #[test]
    fn merge_refuses_a_missing_duplicated_foreign_damaged_or_unfinished_shard() {
        let dir = scratch("refusals");
        let plan = toy(&[1, 2, 3, 4, 5]);
        let s: Vec<PathBuf> = (1..=3).map(|k| dir.join(format!("s{k}"))).collect();
        for (k, d) in s.iter().enumerate() {
            let spec = format!("{}/3", k + 1);
            run(&plan, Some(d), false, &options(1, Some(&spec)), &[]).unwrap();
        }
        let refused = |dirs: &[PathBuf], named: &[&str]| {
            let e = format!("{:#}", merge_dirs(dirs, &dir.join("m")).unwrap_err());
            for n in named {
                assert!(e.contains(n), "names {n}: {e}");
            }
            assert!(!dir.join("m").exists(), "nothing written: {e}");
        };
        refused(&s[..2], &["missing: 3/3"]);
        std::fs::create_dir_all(dir.join("copy")).unwrap();
        std::fs::copy(s[1].join(SHARD_FILE), dir.join("copy").join(SHARD_FILE)).unwrap();
        refused(
            &[s[0].clone(), s[1].clone(), dir.join("copy"), s[2].clone()],
            &["shard 2/3 is given twice", "s2", "copy"],
        );
        // A shard of another sweep: the same count, other seeds.
        let other = dir.join("other");
        run(
            &toy(&[1, 2, 3, 4, 6]),
            Some(&other),
            false,
            &options(1, Some("3/3")),
            &[],
        )
        .unwrap();
        refused(
            &[s[0].clone(), s[1].clone(), other.clone()],
            &["other", "different sweep"],
        );
        // Cut short, and one digit changed.
        let text = std::fs::read_to_string(s[1].join(SHARD_FILE)).unwrap();
        let cut = dir.join("cut.json");
        std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
        refused(&[s[0].clone(), cut, s[2].clone()], &["cut.json", "damaged"]);
        let edited = dir.join("edited.json");
        std::fs::write(&edited, text.replacen("\"seed\": 2", "\"seed\": 8", 1)).unwrap();
        assert_ne!(std::fs::read_to_string(&edited).unwrap(), text);
        refused(
            &[s[0].clone(), edited, s[2].clone()],
            &["edited.json", "checksum"],
        );
        refused(
            &[s[0].clone(), dir.join("nowhere"), s[2].clone()],
            &["nowhere"],
        );
        // Merging into a shard's own directory.
        let e = merge::<Toy>(read_shards(&s).unwrap(), Some(&s[0]), true).unwrap_err();
        assert!(e.to_string().contains("holds shard 1/3"), "{e}");
        assert!(s[0].join(SHARD_FILE).exists());

        // Shard 2/3 (jobs 1 and 4) stopped by a signal at its second run: it records its
        // first, exits as interrupted, and merge refuses it naming the run missing.
        let mut stopped = toy(&[1, 2, 3, 4, 5]);
        stopped.interrupt_at = Some(4);
        let e = run(&stopped, Some(&s[1]), true, &options(1, Some("2/3")), &[]).unwrap_err();
        assert_eq!(crate::exit::code_for(&e), crate::exit::INTERRUPTED, "{e}");
        let partial: Value = serde_json::from_slice(&read(s[1].join(SHARD_FILE))).unwrap();
        assert_eq!(partial["complete"], false);
        assert_eq!(partial["runs"].as_array().unwrap().len(), 1);
        // (A different plan, so a different fingerprint; the same plan stopped by a real
        // signal is what the CLI test interrupts.) Rerun the real plan's shard alone.
        refused(&s, &["s2", "different sweep"]);
        run(&plan, Some(&s[1]), true, &options(1, Some("2/3")), &[]).unwrap();
        merge_dirs(&s, &dir.join("m")).unwrap();
        let table = String::from_utf8(read(dir.join("m/toy.md"))).unwrap();
        assert_eq!(table.lines().count(), 5, "{table}");
    }

    #[test]
    fn an_unfinished_shard_of_the_same_sweep_is_refused_naming_its_missing_runs() {
        let dir = scratch("unfinished");
        let plan = toy(&[1, 2, 3, 4]);
        let s: Vec<PathBuf> = (1..=2).map(|k| dir.join(format!("s{k}"))).collect();
        run(&plan, Some(&s[0]), false, &options(1, Some("1/2")), &[]).unwrap();
        // Shard 2/2 as a killed process leaves it: its partial table as rewritten after its
        // first run, before the second ended.
        let keys = plan.keys();
        let out = prepare_out(&plan, Some(&s[1]), false, None, &[]).unwrap();
        let mut finished = BTreeMap::new();
        finished.insert(1, plan.run(1).unwrap());
        let fp = fingerprint(&plan, &keys).unwrap();
        let shard = Shard { index: 2, count: 2 };
        write_partial(&plan, &out, &keys, &fp, shard, &finished, false).unwrap();
        let e = format!("{:#}", merge_dirs(&s, &dir.join("m")).unwrap_err());
        assert!(
            e.contains("did not finish") && e.contains("`seed 4`") && e.contains("s2"),
            "{e}"
        );
        assert!(!dir.join("m").exists());
    }
}
