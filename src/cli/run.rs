//! `engine run`: check a curriculum, then run its stages in order into a run folder.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use crate::pipeline;

/// The arguments of `engine run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The run folder (default runs/<curriculum name>) holds curriculum.ron (resolved), its hash and one
folder per stage; a Train stage's folder is a training run (see `engine train --help`). A stopped
run continues with --resume: finished stages are skipped, an unfinished Train stage continues
from its last checkpoint, a Train stage whose env_steps grew trains on (the later stages' folders
move to superseded/ and run again), any other change of the curriculum is refused. Ctrl-C stops at the next training
checkpoint (every `checkpoint_every` updates) or before the next evaluation wave, leaving a run that resumes
(exit status 130). Evaluate stages with controller Baseline play the rule-driven baseline (80 s
per trial unless the stage sets time_limit_s). At the end, or wherever the run stopped, the report of the stages done
is written: report.md, report.json, tables/*.csv and plots/*.png|svg (see `engine report`).

Examples:
  engine run curricula/spatial_adaptive.ron
  engine run curricula/spatial_adaptive.ron --resume runs/spatial_adaptive")]
pub struct Args {
    /// The curriculum file.
    curriculum: PathBuf,
    /// The run folder.
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Continue the run in this folder.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// Runs the curriculum of `args` into its run folder, printing the folder and the report.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        curriculum: path,
        out,
        resume,
        robot,
    } = args;
    let opts = pipeline::RunOptions {
        out: resume.clone().or(out),
        resume: resume.is_some(),
        robot,
        stop: crate::interrupt::Stop::ctrl_c(),
    };
    let mut progress = |stage: &str| -> Box<dyn crate::train::Progress> {
        eprintln!("stage `{stage}` (Train)");
        Box::new(crate::train::Console::new())
    };
    match pipeline::run(&path, &opts, &mut progress) {
        Ok(summary) => {
            writeln!(
                io::stdout(),
                "{}: {} stages done; report {}",
                summary.dir.display(),
                summary.done.len(),
                summary.report.display()
            )?;
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Err(Failure::Run(e)),
    }
}
