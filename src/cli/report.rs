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

With --publish OUT it first copies the run folder into OUT without its checkpoints (`*.bin`),
lock and superseded stages, then writes the report there: a folder to commit under docs/ that
`engine report OUT` rebuilds byte for byte. With --no-replays the stored replays stay behind too
(each stage's replays.json and the GIFs: tens of MB for a long curriculum), and the published
report has none.

Examples:
  engine report runs/quickstart
  engine report runs/skill_shooter --publish docs/skill_shooter_run --no-replays")]
pub struct Args {
    /// The run folder, or the parent of a run for several seeds.
    dir: PathBuf,
    /// Copy what the report reads into this new (or empty) folder and write the report there.
    #[arg(long)]
    publish: Option<PathBuf>,
    /// With --publish: leave the stored replays behind (the published report has none).
    #[arg(long, requires = "publish")]
    no_replays: bool,
}

/// Writes the report of the run folder of `args` (or the pooled report of a parent of seeds'
/// runs) and prints the files written.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let dir = match &args.publish {
        Some(out) => {
            if !args.dir.join(crate::run_folder::CURRICULUM).is_file()
                && !crate::report::seeds::is_parent(&args.dir)
            {
                return Err(Failure::Usage(format!(
                    "{}: neither a run folder (no {}) nor the parent of a run for several seeds",
                    args.dir.display(),
                    crate::run_folder::CURRICULUM
                )));
            }
            crate::run_folder::publish(&args.dir, out, !args.no_replays)
                .map_err(Failure::Failed)?;
            // Each seed's own report, rebuilt from what was published (without the replays,
            // its copy from the run would name files left behind).
            for (_, seed) in crate::report::seeds::seed_dirs(out) {
                crate::report::write(&seed).map_err(Failure::Failed)?;
            }
            out.clone()
        }
        None => args.dir,
    };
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
