//! `biped merge DIR...`: the table of a sweep run as shards (`--shard K/N` on many machines or
//! processes), joined from their partial tables into the bytes the unsharded sweep writes (the
//! measured wall times aside). The checks are `crate::sweep`'s; this module only knows which
//! command's plan a partial table holds, and it is told them (`main` lists the sweep commands), so
//! that it imports no other command.

use crate::cli::MergeArgs;
use crate::sweep::{self, ShardFile};
use anyhow::{bail, Result};
use std::path::Path;
use std::process::ExitCode;

/// How one sweep command's shards are merged: `sweep::merge` with that command's `Plan`.
pub type MergeFn = fn(Vec<ShardFile>, Option<&Path>, bool) -> Result<ExitCode>;

/// Merge the shards with the function of the sweep command they hold (`sweeps`: each
/// command's name and merge function).
pub fn run(args: MergeArgs, sweeps: &[(&str, MergeFn)]) -> Result<ExitCode> {
    let shards = sweep::read_shards(&args.shards)?;
    let out = args.out.as_deref();
    let command = shards[0].command().to_string();
    match sweeps.iter().find(|(name, _)| *name == command) {
        Some((_, merge)) => merge(shards, out, args.force),
        None => bail!(
            "{} holds a sweep of `{command}`, which this biped cannot merge",
            shards[0].path().display()
        ),
    }
}
