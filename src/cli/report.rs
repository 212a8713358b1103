//! `engine report`: rebuild a run folder's report from its stored rows and logs.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine report`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Reads only what the stages stored (curriculum.ron, rows.json, scenario.ron, log.csv, the
diagnoses); the same folder always gives byte-identical files. Given the parent of a run for
several seeds (its seed_<S> run folders), it writes there the report pooling the seeds: each
evaluation per seed with the interquartile mean over seeds and its stratified-bootstrap 95 %
interval, and each comparison's probability of improvement beside the per-seed McNemar tests.

Example:
  engine report runs/quickstart")]
pub struct Args {
    /// The run folder, or the parent of a run for several seeds.
    dir: PathBuf,
}

/// Writes the report of the run folder of `args` (or the pooled report of a parent of seeds'
/// runs) and prints the files written.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let dir = args.dir;
    let files = if crate::report::seeds::is_parent(&dir) {
        crate::report::seeds::write(&dir).map(|w| w.files)
    } else {
        crate::report::write(&dir).map(|w| w.files)
    }
    .map_err(Failure::Failed)?;
    let mut out = io::stdout().lock();
    for f in &files {
        writeln!(out, "{}", dir.join(f).display())?;
    }
    Ok(ExitCode::SUCCESS)
}
