//! `engine strip`: write a checkpoint's policy alone.

use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine strip`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The file plays with `engine eval --policy` and starts runs with `engine train --init-from` or a
curriculum's `init_checkpoint`, exactly as the checkpoint would; it cannot be resumed.

Examples:
  engine strip runs/walk_prior/weak_region/checkpoint.bin --out policies/walk_prior.bin")]
pub struct Args {
    /// The checkpoint.
    checkpoint: PathBuf,
    /// Where to write the policy.
    #[arg(long)]
    out: PathBuf,
}

/// Reads the checkpoint of `args` and writes its policy to `--out`.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args { checkpoint, out } = args;
    let stored = crate::rl::checkpoint::read(&checkpoint).map_err(Failure::Usage)?;
    stored.write_policy(&out).map_err(Failure::Failed)?;
    eprintln!(
        "wrote the policy of {} ({} updates) to {}",
        checkpoint.display(),
        stored.header.counters.updates,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
