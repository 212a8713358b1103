//! The `engine` command line: `validate`, `sample`, `layout`, `robot`, `bench`, `train`, `eval`,
//! `replay`, `export`, `strip`, `report`, `walk`, `run`.
//!
//! Exit status, the same for every command:
//!
//! - 0: success (a closed standard output, as in `engine sample ... | head`, is success too);
//! - 1: failed: the input was valid but the work could not be done (a file that cannot be
//!   written, a training run that failed, a robot that fell in `engine walk`);
//! - 2: bad input: an invalid file or flag, refused before any work where it can be (every
//!   numeric flag is checked, see [`num`]);
//! - 130: interrupted: the first Ctrl-C stops `run` and `train` at the next checkpoint (the run
//!   folder resumes with `--resume`) and `eval` before its next wave of trials, each with an
//!   `error: interrupted ...` line saying what is kept; a second Ctrl-C ends the process at once,
//!   also with 130 ([`crate::interrupt`]). The other commands end at the first Ctrl-C by the
//!   signal itself, which shells report as 130 as well.
//!
//! One file per command (cargo's `src/bin/cargo/commands/`): each holds its clap `Args` and an
//! `exec(args) -> Result<ExitCode, Failure>`; [`main`] only picks the command. The argument groups
//! `eval` and `replay` share are in [`player`]; every numeric flag parses through a checked number
//! of [`num`]; [`failure`] maps a failure to its exit status.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod bench;
pub mod eval;
pub mod export;
pub mod failure;
pub mod kick;
pub mod layout;
pub mod merge;
pub mod num;
pub mod player;
pub mod replay;
pub mod report;
pub mod robot;
pub mod run;
pub mod sample;
pub mod strip;
pub mod train;
pub mod validate;
pub mod walk;

/// Headless scenario and curriculum engine for learning humanoid soccer shooting.
#[derive(Debug, Parser)]
#[command(name = "engine", version, about, long_about = None, after_help = "\
Examples:
  engine validate scenarios/*.ron curricula/*.ron
  engine sample scenarios/eval_200.ron --format csv
  engine run curricula/spatial_adaptive.ron")]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Load and check scenario or curriculum files; print `ok FILE` or the error.
    Validate(validate::Args),
    /// Draw ball positions from a scenario's distribution, with each point's cell in every
    /// partition; a table of counts per cell goes to standard error.
    Sample(sample::Args),
    /// Print the observation and action layout: the contract a trained policy is bound to.
    Layout(layout::Args),
    /// Describe a robot: links, joints, bodies, mass, standing height and the joint order.
    Robot(robot::Args),
    /// Measure the engine's speed.
    Bench(bench::Args),
    /// Train a policy with PPO on a scenario (its `training` section gives the hyper-parameters:
    /// paper Table III by default).
    Train(train::Args),
    /// Evaluate a controller on an evaluation scenario: one row per trial, then a summary.
    Eval(eval::Args),
    /// Join evaluation shard files (`engine eval --shard`) into the rows of one unsharded
    /// evaluation, byte for byte.
    Merge(merge::Args),
    /// Play one trial of an evaluation scenario again, alone, and draw it: an animated GIF (a
    /// top-down view of the field beside a perspective view of the robot), a filmstrip of key
    /// frames (SVG or PNG), or the per-step trajectory as JSON.
    Replay(replay::Args),
    /// Export a checkpoint's policy as ONNX with its contract: `policy.onnx` maps raw
    /// observations to the actions the engine applies, `contract.json` says what they are.
    Export(export::Args),
    /// Write a checkpoint's policy alone: the networks, the normaliser and the layout, without
    /// the optimiser state and random streams (a file to ship or to start from, a third of
    /// the size).
    Strip(strip::Args),
    /// Rebuild a run folder's report (report.md, report.json, tables/, plots/) from its stored
    /// rows and logs.
    Report(report::Args),
    /// Walk the robot alone on command with the baseline's walking skill; print the path walked
    /// and whether it stayed up.
    Walk(walk::Args),
    /// Check a curriculum, then run its stages in order into a run folder.
    Run(run::Args),
}

/// Runs the command and maps the outcome to an exit status.
pub fn main(cli: Cli) -> ExitCode {
    failure::exit(match cli.command {
        Command::Validate(args) => validate::exec(args),
        Command::Sample(args) => sample::exec(args),
        Command::Layout(args) => layout::exec(args),
        Command::Robot(args) => robot::exec(args),
        Command::Bench(args) => bench::exec(args),
        Command::Train(args) => train::exec(args),
        Command::Eval(args) => eval::exec(args),
        Command::Merge(args) => merge::exec(args),
        Command::Replay(args) => replay::exec(args),
        Command::Export(args) => export::exec(args),
        Command::Strip(args) => strip::exec(args),
        Command::Report(args) => report::exec(args),
        Command::Walk(args) => walk::exec(args),
        Command::Run(args) => run::exec(args),
    })
}
