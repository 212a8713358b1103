//! `engine export`: a checkpoint's policy as ONNX, with its contract.

use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use crate::config::Scenario;

/// The arguments of `engine export`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
policy.onnx holds the observation normaliser, the policy network, its mean action and the
clipping to [-1, 1]: input `obs` [batch, observations] float32, output `action` [batch, actions]
float32. contract.json names every observation and action value in order (units, frames), and
gives the decision period, the smoothing, the prior, the robot's joint order and nominal angles
and the configuration hash of the run that trained the policy.

Example:
  engine export policies/walk_prior.bin --out exported/")]
pub struct Args {
    /// The checkpoint or policy file.
    checkpoint: PathBuf,
    /// The folder to write into (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// The scenario whose task the contract describes (its decision period, smoothing and
    /// residual scales; default: the checkpoint's own run configuration).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// Exports the checkpoint of `args` into the folder `--out`, naming each file written.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        checkpoint,
        out,
        scenario,
        robot,
    } = args;
    let robot = crate::robot::Robot::load(&robot)?;
    let scenario = match scenario {
        Some(p) => Some(Scenario::load(&p)?),
        None => None,
    };
    let stored = crate::rl::checkpoint::read(&checkpoint).map_err(Failure::Usage)?;
    let written = crate::export::export((&stored, &checkpoint), scenario.as_ref(), &robot, &out)
        .map_err(Failure::Failed)?;
    for (path, bytes) in written {
        eprintln!("wrote {} ({:.1} KB)", path.display(), bytes as f64 / 1024.0);
    }
    Ok(ExitCode::SUCCESS)
}
