//! `engine validate`: load and check scenario and curriculum files.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use crate::config::ConfigFile;

/// The arguments of `engine validate`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Each file is loaded by the kind of its top-level value (`Scenario(..)` or `Curriculum(..)`),
its `base` chain and the scenarios it names are followed, and every reference, range and
region is checked. Errors name the file, line and column. Exit status 2 if any file fails.

Examples:
  engine validate scenarios/*.ron curricula/*.ron
  engine validate --resolved scenarios/near_ball.ron   # every default and base section filled in")]
pub struct Args {
    /// Files to check.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print each file fully resolved (base merged, defaults filled in) as RON on standard
    /// output; the `ok` lines go to standard error.
    #[arg(long)]
    resolved: bool,
}

/// Checks every file of `args`, printing `ok FILE` (or the resolved file) or the error.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args { files, resolved } = args;
    let mut out = io::stdout().lock();
    let mut failed = false;
    for path in &files {
        match ConfigFile::load(path) {
            Ok(file) => {
                if resolved {
                    let hash = crate::config::sha256_hex(&file.to_ron());
                    writeln!(out, "// resolved from {} (sha256 {hash})", path.display())?;
                    write!(out, "{}", file.to_ron())?;
                    eprintln!("ok {}", path.display());
                } else {
                    writeln!(out, "ok {}", path.display())?;
                }
            }
            Err(e) => {
                failed = true;
                eprintln!("error: {e}");
            }
        }
    }
    Ok(if failed {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}
