//! `engine eval`: play an evaluation scenario's trials; one row per trial, then a summary.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use super::num;
use super::player::Player;

/// The arguments of `engine eval`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Rows (CSV: index, x, y, the cell in every partition, outcome, time_s, attempts, touches) go to
--out or standard output; the summary (goals with the 95 % Wilson interval, falls, timeouts,
failures, mean time to goal, goals from the first shot, per-cell rates of the first partition)
to standard error. The rows do not depend on --envs or --threads.

With --shard I/N (or --shard slurm, or --shards N in a Kubernetes Indexed Job) it plays one
contiguous block of the trials; `engine merge` joins the shard files into exactly the rows one
unsharded run writes.

Examples:
  engine eval scenarios/eval_200.ron --policy runs/full_region/checkpoint.bin --out eval.csv
  engine eval scenarios/fixed_positions.ron --gait-only --time-limit 25
  engine eval scenarios/fixed_positions.ron --baseline
  engine eval scenarios/eval_200.ron --policy policies/walk_prior.bin --shard 0/4 --out shard0.csv
  engine merge shard*.csv --out eval.csv")]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The evaluation scenario.
    scenario: PathBuf,
    /// Who plays.
    #[command(flatten)]
    player: Player,
    /// Seconds per trial (default: the scenario's limit; 80 s for the baseline).
    #[arg(long, value_parser = num::positive)]
    time_limit: Option<f64>,
    /// Trials run side by side (at most) in each wave.
    #[arg(long, default_value_t = 64, value_parser = num::count::<usize>)]
    envs: usize,
    /// Worker threads the waves are shared over (default: every core).
    #[arg(long, value_parser = num::count::<usize>)]
    threads: Option<usize>,
    /// Write the rows here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
    /// Play shard I of N alone (`I/N`, 0 <= I < N: a contiguous block of the trials), or the
    /// shard of this Slurm array task (`slurm`); the rows come after a line saying what they are
    /// a shard of, for `engine merge`.
    #[arg(long, value_parser = crate::shard::Shard::parse_source, conflicts_with = "shards")]
    shard: Option<crate::shard::ShardSource>,
    /// Play the shard of this Kubernetes Indexed Job pod (`JOB_COMPLETION_INDEX`) of N.
    #[arg(long, value_parser = num::count::<usize>)]
    shards: Option<usize>,
}

/// Plays the trials of `args`, writing the rows to `--out` or standard output and the summary to
/// standard error.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        scenario,
        player,
        time_limit,
        envs,
        threads,
        out,
        robot,
        shard,
        shards,
    } = args;
    let shard = crate::shard::Shard::from_flags(shard, shards).map_err(Failure::Usage)?;
    let identity = match shard {
        Some(_) => Some(player.identity()?),
        None => None,
    };
    let stop = crate::interrupt::Stop::ctrl_c_saying(
        "stopping before the next evaluation wave; no rows are written (Ctrl-C again to stop at once)",
    );
    let (scenario, robot, controller, time_limit) =
        player.load_evaluation(&scenario, &robot, time_limit)?;
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let header = shard.zip(identity).map(|(shard, controller)| {
        crate::shard::ShardHeader::of(shard, &scenario, controller, time_limit)
    });
    let rows = crate::eval::evaluate_trials(
        &scenario,
        &robot,
        &controller,
        time_limit,
        (envs, threads),
        &stop,
        header.as_ref().map(|h| h.shard.trials(h.total)),
    )
    .map_err(|e| {
        if stop.requested() {
            Failure::Interrupted(
                "interrupted before the next evaluation wave; no rows written (an evaluation \
                 starts over when run again)"
                    .into(),
            )
        } else {
            Failure::Failed(e)
        }
    })?;
    let csv = crate::report::text::rows_csv(&scenario, &rows);
    let csv = match &header {
        Some(h) => crate::shard::shard_file(h, &csv),
        None => csv,
    };
    let printed = match out {
        Some(path) => {
            crate::run_folder::write_atomic(&path, csv.as_bytes()).map_err(Failure::Failed)?;
            Ok(())
        }
        None => io::stdout().lock().write_all(csv.as_bytes()),
    };
    // The summary even when standard output was closed early (`| head`).
    eprint!("{}", crate::report::text::summary(&scenario, &rows));
    printed?;
    Ok(ExitCode::SUCCESS)
}
