//! `engine merge`: join evaluation shard files into the rows of one unsharded evaluation.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine merge`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The shards may be given in any order. The merged rows are exactly the bytes `engine eval` writes
for the whole evaluation. Shards of different scenarios, controllers, time limits or splits are
refused, as are a missing or doubled shard and a shard whose rows are not its trials.

Examples:
  engine merge shard0.csv shard1.csv shard2.csv shard3.csv --out eval.csv
  engine merge runs/eval_shards/*.csv --out eval.csv")]
pub struct Args {
    /// The shard files (`engine eval --shard`).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Write the rows here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Reads the shard files of `args`, checks them and writes the merged rows.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let mut files = Vec::with_capacity(args.shards.len());
    for path in &args.shards {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Failure::Usage(format!("{}: cannot be read: {e}", path.display())))?;
        files.push((path.display().to_string(), text));
    }
    let rows = crate::shard::merge(&files).map_err(Failure::Usage)?;
    match &args.out {
        Some(path) => {
            crate::run_folder::write_atomic(path, rows.as_bytes()).map_err(Failure::Failed)?
        }
        None => std::io::stdout().lock().write_all(rows.as_bytes())?,
    }
    eprintln!(
        "merged {} shards: {} trials",
        files.len(),
        rows.lines().count().saturating_sub(1)
    );
    Ok(ExitCode::SUCCESS)
}
