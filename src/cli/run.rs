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

A curriculum with `seeds: [..]` runs once per seed, each into seed_<S> under the run folder, and
writes there the report pooling them; --seed S runs one seed alone (an array task), and `engine
report` over the folder pools whatever seeds it holds. --until STAGE stops before that stage. With --resume and --shard I/N (or --shard slurm, or
--shards N in a Kubernetes Indexed Job), the command plays shard I of the run's next Evaluate
stage alone into that stage's shards/ folder (every stage before it must be done; shards of one
run may play at once); the next plain --resume takes the complete set of shards as the stage's
rows, the same rows as playing it whole, and runs on.

Examples:
  engine run curricula/spatial_adaptive.ron
  engine run curricula/spatial_adaptive.ron --resume runs/spatial_adaptive
  engine run curricula/spatial_adaptive.ron --out runs/sa --until eval_full
  engine run curricula/spatial_adaptive.ron --resume runs/sa --shard 0/4
  engine run curricula/spatial_adaptive.ron --out runs/sa_seeds --seed 3")]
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
    /// Stop before the stage of this name.
    #[arg(long)]
    until: Option<String>,
    /// Play shard I of N of the run's next Evaluate stage alone (`I/N`), or the shard of this
    /// Slurm array task (`slurm`).
    #[arg(long, value_parser = crate::shard::Shard::parse_source, requires = "resume", conflicts_with_all = ["shards", "until"])]
    shard: Option<crate::shard::ShardSource>,
    /// Play the shard of this Kubernetes Indexed Job pod (`JOB_COMPLETION_INDEX`) of N.
    #[arg(long, value_parser = super::num::count::<usize>, requires = "resume", conflicts_with = "until")]
    shards: Option<usize>,
    /// Run for this seed alone, into `seed_<S>` under the run folder (one array task of a run
    /// for several seeds; `engine report` over the folder pools the seeds).
    #[arg(long)]
    seed: Option<u64>,
}

/// Runs the curriculum of `args` into its run folder (or one per seed), printing the folder
/// and the report.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        curriculum: path,
        out,
        resume,
        robot,
        until,
        shard,
        shards,
        seed,
    } = args;
    let shard = crate::shard::Shard::from_flags(shard, shards).map_err(Failure::Usage)?;
    let curriculum = crate::config::Curriculum::load(&path).map_err(|e| Failure::Run(e.into()))?;
    let mut opts = pipeline::RunOptions {
        out: resume.clone().or(out),
        resume: resume.is_some(),
        robot,
        stop: crate::interrupt::Stop::ctrl_c(),
        until,
    };
    let seeds: Option<Vec<u64>> = match seed {
        Some(s) => Some(vec![s]),
        None => curriculum.seeds().map(<[u64]>::to_vec),
    };
    let mut out = io::stdout();
    if let Some(shard) = shard {
        let one = match seeds.as_deref() {
            None => curriculum,
            Some(&[s]) => {
                let parent = pipeline::seeds::parent_folder(&curriculum, &opts);
                opts.out = Some(pipeline::seeds::seed_folder(&parent, s));
                curriculum.with_seed(s)
            }
            Some(_) => {
                return Err(Failure::Usage(format!(
                    "{} runs for several seeds: --shard plays a shard of one seed's run; name it \
                     with --seed S",
                    path.display()
                )));
            }
        };
        let file = pipeline::run_shard(&one, &opts, shard).map_err(Failure::Run)?;
        writeln!(
            out,
            "shard {}/{}: {}",
            shard.index,
            shard.count,
            file.display()
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut progress = |stage: &str| -> Box<dyn crate::train::Progress> {
        eprintln!("stage `{stage}` (Train)");
        Box::new(crate::train::Console::new())
    };
    let Some(seeds) = seeds else {
        let summary =
            pipeline::run_curriculum(&curriculum, &opts, &mut progress).map_err(Failure::Run)?;
        print_done(&mut out, &summary)?;
        return Ok(ExitCode::SUCCESS);
    };
    let done = pipeline::seeds::run_seeds(&curriculum, &seeds, &opts, &mut progress)
        .map_err(Failure::Run)?;
    for summary in &done {
        print_done(&mut out, summary)?;
    }
    let parent = pipeline::seeds::parent_folder(&curriculum, &opts);
    let pooled = crate::report::seeds::write(&parent).map_err(Failure::Failed)?;
    writeln!(
        out,
        "{}: {} seeds pooled; report {}",
        parent.display(),
        pooled.seeds,
        parent.join(crate::run_folder::REPORT).display()
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The line a finished run prints.
fn print_done(out: &mut impl Write, summary: &pipeline::RunSummary) -> io::Result<()> {
    writeln!(
        out,
        "{}: {} stages done; report {}",
        summary.dir.display(),
        summary.done.len(),
        summary.report.display()
    )
}
