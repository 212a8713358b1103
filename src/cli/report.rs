//! `engine report`: rebuild a run folder's report from its stored rows and logs.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine report`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Reads only what the stages stored (curriculum.ron, rows.json, scenario.ron, log.csv, the
diagnoses); the same folder always gives byte-identical files.

Example:
  engine report runs/quickstart")]
pub struct Args {
    /// The run folder.
    dir: PathBuf,
}

/// Writes the report of the run folder of `args` and prints the files written.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let dir = args.dir;
    match crate::report::write(&dir) {
        Ok(w) => {
            let mut out = io::stdout().lock();
            for f in &w.files {
                writeln!(out, "{}", dir.join(f).display())?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Err(Failure::Failed(e)),
    }
}
