//! The `engine` command line: `validate`, `sample`, `train`, `run`, `robot`, `layout`, `bench`.
//!
//! Exit status: 0 on success, 2 on bad input (an invalid file or flag), 1 when valid input asks
//! for something this build cannot do.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crate::config::{ConfigFile, Scenario};
use crate::error::ConfigError;
use crate::pipeline::{self, RunError};
use crate::rng;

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
    #[command(after_help = "\
Each file is loaded by the kind of its top-level value (`Scenario(..)` or `Curriculum(..)`),
its `base` chain and the scenarios it names are followed, and every reference, range and
region is checked. Errors name the file, line and column. Exit status 2 if any file fails.

Examples:
  engine validate scenarios/*.ron curricula/*.ron
  engine validate --resolved scenarios/near_ball.ron   # every default and base section filled in")]
    Validate {
        /// Files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print each file fully resolved (base merged, defaults filled in) as RON on standard
        /// output; the `ok` lines go to standard error.
        #[arg(long)]
        resolved: bool,
    },
    /// Draw ball positions from a scenario's distribution, with each point's cell in every
    /// partition; a table of counts per cell goes to standard error.
    #[command(after_help = "\
Without --seed the scenario's protocol seed is used, so the points are exactly the positions an
evaluation of the scenario uses. A frozen dataset gives its points in order; --seed draws the
dataset anew from that seed.

Examples:
  engine sample scenarios/eval_200.ron --format csv
  engine sample scenarios/near_ball.ron -n 5 --seed 3 --format json")]
    Sample {
        /// The scenario file.
        scenario: PathBuf,
        /// Seed of the draw (default: the scenario's protocol seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Number of points (default: the evaluation's trial count, or the size of a fixed set,
        /// or 20).
        #[arg(short = 'n', long = "count")]
        count: Option<usize>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
    },
    /// Print the observation and action layout: the contract a trained policy is bound to.
    #[command(after_help = "\
Without a scenario, the paper's layout (59 observations, 12 residuals on the gait prior); with
one, that scenario's: its `task.observation_extras` after the 59 values, and its prior's command
outputs after the 12 residuals.

Examples:
  engine layout
  engine layout scenarios/walk_prior/full_region.ron")]
    Layout {
        /// A scenario whose layout to print.
        scenario: Option<PathBuf>,
    },
    /// Describe a robot: links, joints, bodies, mass, standing height and the joint order.
    #[command(after_help = "\
FILE is a URDF or a robot drive file (RON: the URDF, nominal angles and PD gains). For a URDF, a
drive file of the same name beside it (r1.urdf -> r1.ron) gives the nominal pose; without one the
nominal pose is all zeros.

Examples:
  engine robot assets/robots/r1/r1.urdf")]
    Robot {
        /// The URDF or drive file.
        file: PathBuf,
    },
    /// Measure the engine's speed.
    #[command(after_help = "\
Examples:
  engine bench physics                       # N = 1 and N = 64, one thread
  engine bench physics --envs 64 --threads 2 --seconds 5
  engine bench walk --commands 100
  engine bench soak --decisions 1000000      # zero non-finite values reach the learner")]
    Bench {
        /// What to measure.
        #[command(subcommand)]
        what: BenchKind,
    },
    /// Train a policy with PPO on a scenario (its `training` section gives the hyper-parameters:
    /// paper Table III by default).
    #[command(after_help = "\
The run folder holds scenario.ron (resolved), run.json (settings and config hash),
checkpoint.bin (every checkpoint_every updates and at the end) and log.csv (one row per update).
A stopped run resumes from its last checkpoint with --resume; resuming with a changed
configuration is refused. Progress goes to standard error: a bar on a terminal, lines otherwise.

Examples:
  engine train scenarios/near_ball.ron --steps 300000 --out runs/near_ball
  engine train scenarios/near_ball.ron --resume runs/near_ball
  engine train scenarios/full_region.ron --init-from runs/near_ball/checkpoint.bin --out runs/full")]
    Train {
        /// The training scenario.
        scenario: PathBuf,
        /// Environment steps (default: the scenario's `training.steps`).
        #[arg(long)]
        steps: Option<u64>,
        /// Environments (default: the scenario's `training.envs`).
        #[arg(long)]
        envs: Option<usize>,
        /// Threads stepping the environments (results do not depend on it).
        #[arg(long)]
        threads: Option<usize>,
        /// Seed (default: the scenario's protocol seed).
        #[arg(long)]
        seed: Option<u64>,
        /// The run folder (default: runs/<scenario name>).
        #[arg(long, conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Start from this checkpoint's policy (networks and normaliser).
        #[arg(long, conflicts_with = "resume")]
        init_from: Option<PathBuf>,
        /// Continue the run in this folder from its checkpoint.
        #[arg(long)]
        resume: Option<PathBuf>,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Evaluate a controller on an evaluation scenario: one row per trial, then a summary.
    #[command(after_help = "\
Rows (CSV: index, x, y, the cell in every partition, outcome, time_s, attempts, touches) go to
--out or standard output; the summary (goals with the 95 % Wilson interval, falls, timeouts,
failures, mean time to goal, per-cell rates of the first partition) to standard error. The rows
do not depend on --envs or --threads.

Examples:
  engine eval scenarios/eval_200.ron --policy runs/full_region/checkpoint.bin --out eval.csv
  engine eval scenarios/fixed_positions.ron --gait-only --time-limit 25
  engine eval scenarios/fixed_positions.ron --baseline")]
    Eval {
        /// The evaluation scenario.
        scenario: PathBuf,
        /// Who plays.
        #[command(flatten)]
        player: Player,
        /// Seconds per trial (default: the scenario's limit; 80 s for the baseline).
        #[arg(long)]
        time_limit: Option<f64>,
        /// Trials run side by side (at most) in each wave.
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Worker threads the waves are shared over (default: every core).
        #[arg(long)]
        threads: Option<usize>,
        /// Write the rows here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Play one trial of an evaluation scenario again, alone, and draw it: an animated GIF (a
    /// top-down view of the field beside a perspective view of the robot), a filmstrip of key
    /// frames (SVG or PNG), or the per-step trajectory as JSON.
    #[command(after_help = "\
The trial is played exactly as `engine eval` plays it (same start, same controller, same time
limit), so its row, printed to standard output in the form of `engine eval --out`, equals the
eval row of that trial. The format follows --format, or else the extension of --out.

Examples:
  engine replay scenarios/eval_200.ron --policy policies/walk_prior.bin --trial 3 --out trial3.gif
  engine replay scenarios/fixed_positions.ron --baseline --trial 0 --out p1.svg
  engine replay scenarios/eval_200.ron --policy policies/walk_prior.bin --trial 3 --out t3.json")]
    Replay {
        /// The evaluation scenario.
        scenario: PathBuf,
        /// Who plays.
        #[command(flatten)]
        player: Player,
        /// The trial (its index in `engine eval`'s rows, from 0).
        #[arg(long)]
        trial: usize,
        /// Seconds for the trial (default: the scenario's limit; 80 s for the baseline).
        #[arg(long)]
        time_limit: Option<f64>,
        /// The file to write.
        #[arg(long)]
        out: PathBuf,
        /// What to write (default: from the extension of --out; gif otherwise).
        #[arg(long, value_enum)]
        format: Option<ReplayFormat>,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Export a checkpoint's policy as ONNX with its contract: `policy.onnx` maps raw
    /// observations to the actions the engine applies, `contract.json` says what they are.
    #[command(after_help = "\
policy.onnx holds the observation normaliser, the policy network, its mean action and the
clipping to [-1, 1]: input `obs` [batch, observations] float32, output `action` [batch, actions]
float32. contract.json names every observation and action value in order (units, frames), and
gives the decision period, the smoothing, the prior, the robot's joint order and nominal angles
and the configuration hash of the run that trained the policy.

Example:
  engine export policies/walk_prior.bin --out exported/")]
    Export {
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
    },
    /// Write a checkpoint's policy alone: the networks, the normaliser and the layout, without
    /// the optimiser state and random streams (a file to ship or to start from, a third of
    /// the size).
    #[command(after_help = "\
The file plays with `engine eval --policy` and starts runs with `engine train --init-from` or a
curriculum's `init_checkpoint`, exactly as the checkpoint would; it cannot be resumed.

Examples:
  engine strip runs/walk_prior/weak_region/checkpoint.bin --out policies/walk_prior.bin")]
    Strip {
        /// The checkpoint.
        checkpoint: PathBuf,
        /// Where to write the policy.
        #[arg(long)]
        out: PathBuf,
    },
    /// Rebuild a run folder's report (report.md, report.json, tables/, plots/) from its stored
    /// rows and logs.
    #[command(after_help = "\
Reads only what the stages stored (curriculum.ron, rows.json, scenario.ron, log.csv, the
diagnoses); the same folder always gives byte-identical files.

Example:
  engine report runs/quickstart")]
    Report {
        /// The run folder.
        dir: PathBuf,
    },
    /// Walk the robot alone on command with the baseline's walking skill; print the path walked
    /// and whether it stayed up.
    #[command(after_help = "\
The robot starts standing at the scenario's start pose, holds the command for --seconds, then
stands for --stand seconds. The command is clamped to the ranges of the gains file. Exit status 1
if the robot fell.

Examples:
  engine walk --vx 0.3 --yaw-rate 0.2 --seconds 10
  engine walk --vy -0.2 --seconds 5 --every 0.5")]
    Walk {
        /// Forward speed, m/s.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        vx: f64,
        /// Lateral speed (to the left), m/s.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        vy: f64,
        /// Yaw rate (counter-clockwise), rad/s.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        yaw_rate: f64,
        /// Seconds the command is held.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Seconds of standing after the command.
        #[arg(long, default_value_t = 0.0)]
        stand: f64,
        /// Seconds between printed samples of the path.
        #[arg(long, default_value_t = 1.0)]
        every: f64,
        /// The walking skill and where it walks.
        #[command(flatten)]
        world: WalkWorld,
    },
    /// Check a curriculum, then run its stages in order into a run folder.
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
    Run {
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
    },
}

/// Who plays an evaluation's trials (`engine eval`, `engine replay`).
#[derive(Debug, clap::Args)]
pub struct Player {
    /// A checkpoint whose policy plays the trials.
    #[arg(long, required_unless_present_any = ["gait_only", "baseline"], conflicts_with_all = ["gait_only", "baseline"])]
    policy: Option<PathBuf>,
    /// The gait prior alone (zero residuals).
    #[arg(long, conflicts_with = "baseline")]
    gait_only: bool,
    /// The rule-driven baseline (walking skill plus chasing and contact rules; 80 s per trial
    /// unless --time-limit says otherwise).
    #[arg(long)]
    baseline: bool,
    /// The baseline's walking skill.
    #[arg(long, default_value = "assets/walking/r1_walk.ron")]
    walk_gains: PathBuf,
    /// The baseline's chasing and contact rules.
    #[arg(long, default_value = "assets/walking/baseline_rules.ron")]
    rules: PathBuf,
}

/// What `engine eval` and `engine replay` play: the evaluation scenario, the robot, the
/// controller and its time limit.
type Play = (
    Scenario,
    crate::robot::Robot,
    crate::eval::Controller,
    Option<f64>,
);

impl Player {
    /// Loads the evaluation scenario at `scenario` (refusing a training one), the robot and the
    /// controller.
    fn load_evaluation(
        &self,
        scenario: &std::path::Path,
        robot: &std::path::Path,
        limit: Option<f64>,
    ) -> Result<Play, Failure> {
        let scenario = Scenario::load(scenario)?;
        let robot = crate::robot::Robot::load(robot)?;
        let (controller, limit) = self.load(limit)?;
        if scenario.evaluation_trials().is_none() {
            return Err(Failure::Usage(format!(
                "{}: not an evaluation scenario (its protocol is Training)",
                scenario.spec().name
            )));
        }
        Ok((scenario, robot, controller, limit))
    }

    /// The controller and the time limit it plays with (`limit`, or the baseline's 80 s).
    fn load(&self, limit: Option<f64>) -> Result<(crate::eval::Controller, Option<f64>), Failure> {
        use crate::eval::Controller;
        Ok(match &self.policy {
            Some(path) => (
                Controller::from_checkpoint(path).map_err(Failure::Usage)?,
                limit,
            ),
            None if self.gait_only => (Controller::GaitOnly, limit),
            None if self.baseline => {
                let b = crate::baseline::Baseline {
                    walk: crate::walk::WalkGains::load(&self.walk_gains)?,
                    rules: crate::baseline::Rules::load(&self.rules)?,
                };
                (
                    Controller::Baseline(Box::new(b)),
                    Some(limit.unwrap_or(crate::baseline::TIME_LIMIT_S)),
                )
            }
            None => unreachable!("clap requires a controller"),
        })
    }
}

/// What `engine replay` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReplayFormat {
    /// An animated GIF, in real time.
    Gif,
    /// A filmstrip of key frames as SVG.
    Svg,
    /// A filmstrip of key frames as PNG.
    Png,
    /// The per-step trajectory.
    Json,
}

/// The walking skill and the world it walks in (`engine walk`, `engine bench walk`).
#[derive(Debug, clap::Args)]
pub struct WalkWorld {
    /// The walking skill's gains.
    #[arg(long, default_value = "assets/walking/r1_walk.ron")]
    gains: PathBuf,
    /// The scenario giving the field, the physics and the robot's start.
    #[arg(long, default_value = "scenarios/fixed_positions.ron")]
    scenario: PathBuf,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

impl WalkWorld {
    fn load(&self) -> Result<(Scenario, crate::robot::Robot, crate::walk::WalkGains), Failure> {
        Ok((
            Scenario::load(&self.scenario)?,
            crate::robot::Robot::load(&self.robot)?,
            crate::walk::WalkGains::load(&self.gains)?,
        ))
    }
}

/// What `engine bench` measures.
#[derive(Debug, Subcommand)]
pub enum BenchKind {
    /// The baseline's walking skill: random commands (uniform over the gains' ranges, seeded),
    /// each held from standing; speed-tracking error after the first seconds, and falls.
    Walk {
        /// Commands.
        #[arg(long, default_value_t = 100)]
        commands: usize,
        /// Seconds each command is held.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Seconds at the start left out of the tracking error (the command ramps up).
        #[arg(long, default_value_t = 2.0)]
        settle: f64,
        /// Seed of the command draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The walking skill and where it walks.
        #[command(flatten)]
        world: WalkWorld,
    },
    /// The learner: a PPO gradient step on a minibatch (forward, backward, Adam) and batched
    /// inference, for the scenario's networks; then one full training update on the shooting task
    /// with its time split into environments, inference and learning.
    Ppo {
        /// The training scenario (its `training` section gives the networks and sizes).
        #[arg(long, default_value = "scenarios/near_ball.ron")]
        scenario: PathBuf,
        /// Environments for inference and the training update (default: the scenario's).
        #[arg(long)]
        envs: Option<usize>,
        /// Threads stepping the environments (default: the scenario's).
        #[arg(long)]
        threads: Option<usize>,
        /// Timed gradient steps.
        #[arg(long, default_value_t = 10)]
        steps: usize,
        /// Hidden activation instead of the scenario's.
        #[arg(long, value_enum)]
        activation: Option<ActivationArg>,
        /// Skip the full training update.
        #[arg(long)]
        learner_only: bool,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Environment-steps per second of the shooting environment (gait-only controller, with
    /// observations, phases and rewards), and the share of the time spent in physics.
    Env {
        /// Environments.
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Simulated seconds.
        #[arg(long, default_value_t = 5.0)]
        seconds: f32,
        /// The scenario.
        #[arg(long, default_value = "scenarios/full_region.ron")]
        scenario: PathBuf,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Random actions (uniform in [-1, 1], seeded) through the learner's own task interface for
    /// a number of decisions: counts episodes, falls, physics blow-ups (reset and bootstrapped)
    /// and every non-finite observation, reward or final observation the learner would be handed.
    Soak {
        /// Decisions in all environments together.
        #[arg(long, default_value_t = 1_000_000)]
        decisions: u64,
        /// Environments.
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Threads stepping them.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Seed of the actions and the balls.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The scenario.
        #[arg(long, default_value = "scenarios/full_region.ron")]
        scenario: PathBuf,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
    },
    /// Environment-steps per second of the physics world: the robot standing, and driven by
    /// random joint targets; plus the cost of reading every environment's state back.
    Physics {
        /// Environments (default: N = 1, then N = 64).
        #[arg(long)]
        envs: Option<usize>,
        /// Simulated seconds per measurement.
        #[arg(long, default_value_t = 5.0)]
        seconds: f32,
        /// Threads, each stepping its own world.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// The robot's drive file.
        #[arg(long, default_value = "assets/robots/r1/r1.ron")]
        robot: PathBuf,
        /// The scenario giving the field, the ball and the physics settings.
        #[arg(long, default_value = "scenarios/full_region.ron")]
        scenario: PathBuf,
        /// Joint model: reduced-coordinate multibody or impulse joints.
        #[arg(long, value_enum, default_value_t = Joints::Multibody)]
        joints: Joints,
        /// Solver iterations per substep (default: the scenario's).
        #[arg(long)]
        iterations: Option<usize>,
        /// Substeps per physics step (default: the scenario's).
        #[arg(long)]
        substeps: Option<usize>,
        /// The multibody's mass-matrix assembly (default: the scenario's).
        #[arg(long, value_enum)]
        mass_matrix: Option<MassMatrixArg>,
    },
}

/// Mass-matrix assembly of `engine bench physics`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MassMatrixArg {
    /// Rapier's own: dense over every degree of freedom, LU factorisations.
    Dense,
    /// Per link on the degrees of freedom it depends on; a tree factorisation.
    TreeSparse,
}

/// Hidden activation of `engine bench ppo`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ActivationArg {
    /// x · sigmoid(x).
    Swish,
    /// tanh.
    Tanh,
    /// max(0, x).
    Relu,
}

/// Joint model of `engine bench physics`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Joints {
    /// Reduced-coordinate multibody (implicit joint springs).
    Multibody,
    /// Impulse joints with force-based motors.
    Impulse,
}

/// Output format of `engine sample`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated, with a header row `x,y,<partition>...`.
    Csv,
    /// A JSON array of `{"x", "y", "cells": {partition: cell}}`.
    Json,
}

/// Runs the command and maps the outcome to an exit status.
pub fn main(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Validate { files, resolved } => validate(&files, resolved),
        Command::Sample {
            scenario,
            seed,
            count,
            format,
        } => sample(&scenario, seed, count, format),
        Command::Robot { file } => robot(&file),
        Command::Walk {
            vx,
            vy,
            yaw_rate,
            seconds,
            stand,
            every,
            world,
        } => (|| {
            let (scenario, robot, gains) = world.load()?;
            let command = crate::walk::WalkCommand { vx, vy, yaw_rate };
            walk(&scenario, &robot, &gains, command, seconds, stand, every)
        })(),
        Command::Layout { scenario } => (|| {
            let layout = match scenario {
                Some(path) => Some(Scenario::load(&path)?.spec().task.policy_layout()),
                None => None,
            };
            layout_table(layout.as_ref())
        })(),
        Command::Bench {
            what:
                BenchKind::Walk {
                    commands,
                    seconds,
                    settle,
                    seed,
                    world,
                },
        } => (|| {
            let (scenario, robot, gains) = world.load()?;
            bench_walk(&scenario, &robot, &gains, commands, (seconds, settle), seed)
        })(),
        Command::Bench {
            what:
                BenchKind::Env {
                    envs,
                    seconds,
                    scenario,
                    robot,
                },
        } => bench_env(envs, seconds, &scenario, &robot),
        Command::Bench {
            what:
                BenchKind::Soak {
                    decisions,
                    envs,
                    threads,
                    seed,
                    scenario,
                    robot,
                },
        } => bench_soak(decisions, envs, threads, seed, &scenario, &robot),
        Command::Bench {
            what:
                BenchKind::Physics {
                    envs,
                    seconds,
                    threads,
                    robot,
                    scenario,
                    joints,
                    iterations,
                    substeps,
                    mass_matrix,
                },
        } => (|| {
            let scenario = Scenario::load(&scenario)?;
            let mut params = crate::sim::SimParams::from_scenario(scenario.spec());
            params.joint_model = match joints {
                Joints::Multibody => crate::sim::JointModel::Multibody,
                Joints::Impulse => crate::sim::JointModel::Impulse,
            };
            params.solver_iterations = iterations.unwrap_or(params.solver_iterations).max(1);
            params.substeps = substeps.unwrap_or(params.substeps).max(1);
            params.mass_matrix = match mass_matrix {
                None => params.mass_matrix,
                Some(MassMatrixArg::Dense) => crate::sim::MassMatrix::Dense,
                Some(MassMatrixArg::TreeSparse) => crate::sim::MassMatrix::TreeSparse,
            };
            let goal = crate::sim::GoalGeometry::from_scenario(scenario.spec());
            bench_physics(envs, seconds, threads, &robot, params, goal)
        })(),
        Command::Run {
            curriculum,
            out,
            resume,
            robot,
        } => run(&curriculum, out, resume, robot),
        Command::Report { dir } => match crate::report::write(&dir) {
            Ok(w) => {
                for f in &w.files {
                    println!("{}", dir.join(f).display());
                }
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => Err(Failure::Failed(e)),
        },
        Command::Bench {
            what:
                BenchKind::Ppo {
                    scenario,
                    envs,
                    threads,
                    steps,
                    activation,
                    learner_only,
                    robot,
                },
        } => (|| {
            let scenario = Scenario::load(&scenario)?;
            let robot = crate::robot::Robot::load(&robot)?;
            bench_ppo(
                &scenario,
                &robot,
                envs,
                threads,
                steps,
                activation,
                learner_only,
            )
        })(),
        Command::Replay {
            scenario,
            player,
            trial,
            time_limit,
            out,
            format,
            robot,
        } => (|| {
            let (scenario, robot, controller, time_limit) =
                player.load_evaluation(&scenario, &robot, time_limit)?;
            let format = match format {
                Some(f) => f,
                None => match out.extension().and_then(|e| e.to_str()) {
                    Some("svg") => ReplayFormat::Svg,
                    Some("png") => ReplayFormat::Png,
                    Some("json") => ReplayFormat::Json,
                    _ => ReplayFormat::Gif,
                },
            };
            let clock = std::time::Instant::now();
            let t = crate::replay::record(&scenario, &robot, &controller, time_limit, trial)
                .map_err(Failure::Usage)?;
            let played_s = clock.elapsed().as_secs_f64();
            let (bytes, what) = match format {
                ReplayFormat::Json => {
                    (t.to_json().into_bytes(), format!("{} steps", t.steps.len()))
                }
                ReplayFormat::Gif => {
                    let (bytes, frames) =
                        crate::replay::render::gif(&t).map_err(Failure::Failed)?;
                    (bytes, format!("{frames} frames"))
                }
                ReplayFormat::Svg | ReplayFormat::Png => {
                    let strip = crate::replay::render::filmstrip(&t).map_err(Failure::Failed)?;
                    let frames = t.key_times(crate::replay::render::STRIP_FRAMES).len();
                    if format == ReplayFormat::Svg {
                        (strip.svg.into_bytes(), format!("{frames} key frames"))
                    } else {
                        (strip.png, format!("{frames} key frames"))
                    }
                }
            };
            crate::rl::checkpoint::write_atomic(&out, &bytes).map_err(Failure::Failed)?;
            print!(
                "{}",
                crate::eval::rows_csv(&scenario, std::slice::from_ref(&t.row))
            );
            eprintln!(
                "trial {}: {} at {:.2} s; wrote {} ({what}, {:.1} KB): played in {played_s:.1} s, \
                 {:.1} s in all",
                t.row.index,
                crate::eval::outcome_name(t.row.outcome),
                t.row.time_s,
                out.display(),
                bytes.len() as f64 / 1024.0,
                clock.elapsed().as_secs_f64()
            );
            Ok(ExitCode::SUCCESS)
        })(),
        Command::Export {
            checkpoint,
            out,
            scenario,
            robot,
        } => (|| {
            let robot = crate::robot::Robot::load(&robot)?;
            let scenario = match scenario {
                Some(p) => Some(Scenario::load(&p)?),
                None => None,
            };
            let stored = crate::rl::checkpoint::read(&checkpoint).map_err(Failure::Usage)?;
            let written =
                crate::export::export((&stored, &checkpoint), scenario.as_ref(), &robot, &out)
                    .map_err(Failure::Failed)?;
            for (path, bytes) in written {
                eprintln!("wrote {} ({:.1} KB)", path.display(), bytes as f64 / 1024.0);
            }
            Ok(ExitCode::SUCCESS)
        })(),
        Command::Strip { checkpoint, out } => (|| {
            let stored = crate::rl::checkpoint::read(&checkpoint).map_err(Failure::Usage)?;
            stored.write_policy(&out).map_err(Failure::Failed)?;
            eprintln!(
                "wrote the policy of {} ({} updates) to {}",
                checkpoint.display(),
                stored.header.counters.updates,
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        })(),
        Command::Eval {
            scenario,
            player,
            time_limit,
            envs,
            threads,
            out,
            robot,
        } => (|| {
            let stop = crate::interrupt::Stop::ctrl_c();
            let (scenario, robot, controller, time_limit) =
                player.load_evaluation(&scenario, &robot, time_limit)?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let rows = crate::eval::evaluate(
                &scenario,
                &robot,
                &controller,
                time_limit,
                (envs, threads),
                &stop,
            )
            .map_err(Failure::Failed)?;
            let csv = crate::eval::rows_csv(&scenario, &rows);
            match out {
                Some(path) => {
                    crate::rl::checkpoint::write_atomic(&path, csv.as_bytes())
                        .map_err(Failure::Failed)?;
                }
                None => print!("{csv}"),
            }
            eprint!("{}", crate::eval::summary(&scenario, &rows));
            Ok(ExitCode::SUCCESS)
        })(),
        Command::Train {
            scenario,
            steps,
            envs,
            threads,
            seed,
            out,
            init_from,
            resume,
            robot,
        } => (|| {
            let scenario = Scenario::load(&scenario)?;
            let robot = crate::robot::Robot::load(&robot)?;
            if scenario.evaluation_trials().is_some() {
                return Err(Failure::Usage(format!(
                    "{}: an evaluation scenario (its protocol is Evaluation): train on a training \
                     scenario, and play this one with `engine eval`",
                    scenario.spec().name
                )));
            }
            if let Some(p) = &init_from {
                crate::rl::checkpoint::read(p).map_err(Failure::Usage)?;
            }
            if let Some(n) = steps {
                // Training runs whole updates: say so when the budget is rounded up.
                let t = &scenario.spec().training;
                let envs = envs.unwrap_or(t.envs).max(1);
                let per = (t.ppo.rollout_len(envs) * envs) as u64;
                if n % per != 0 {
                    eprintln!(
                        "note: --steps {n} is rounded up to {} updates of {per} experiences \
                         ({} steps; buffer_size {} over {envs} environments)",
                        n.div_ceil(per),
                        n.div_ceil(per) * per,
                        t.ppo.buffer_size
                    );
                }
            }
            let o = crate::train::Overrides {
                steps,
                envs,
                threads,
                seed,
            };
            let (start, out) = match (resume, init_from) {
                (Some(dir), _) => (crate::train::Start::Resume, dir),
                (None, Some(p)) => (crate::train::Start::InitFrom(p), out.unwrap_or_default()),
                (None, None) => (crate::train::Start::Fresh, out.unwrap_or_default()),
            };
            let out = if out.as_os_str().is_empty() {
                PathBuf::from("runs").join(&scenario.spec().name)
            } else {
                out
            };
            crate::interrupt::Stop::ctrl_c();
            let mut progress = crate::train::Console::new();
            let done = crate::train::run(&scenario, &robot, &o, &start, &out, &mut progress)
                .map_err(Failure::Failed)?;
            println!(
                "trained {} updates; checkpoint {}, log {}",
                done.updates,
                done.checkpoint.display(),
                done.log.display()
            );
            Ok(ExitCode::SUCCESS)
        })(),
    };
    match result {
        Ok(code) => code,
        Err(Failure::Io(e)) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {failure}");
            ExitCode::from(failure.status())
        }
    }
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
enum Failure {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Run(RunError),
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    #[error("{0}")]
    Usage(String),
    #[error("{0}")]
    Failed(String),
    #[error("{0}")]
    Io(#[from] io::Error),
}

impl Failure {
    fn status(&self) -> u8 {
        match self {
            Failure::Config(_)
            | Failure::Usage(_)
            | Failure::Robot(_)
            | Failure::Run(RunError::Config(_) | RunError::Folder(_)) => 2,
            Failure::Run(RunError::Interrupted { .. }) => 130,
            Failure::Run(RunError::Stage { .. }) | Failure::Io(_) | Failure::Failed(_) => 1,
        }
    }
}

fn validate(files: &[PathBuf], resolved: bool) -> Result<ExitCode, Failure> {
    let mut out = io::stdout().lock();
    let mut failed = false;
    for path in files {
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

fn sample(
    path: &std::path::Path,
    seed: Option<u64>,
    count: Option<usize>,
    format: Format,
) -> Result<ExitCode, Failure> {
    let scenario = Scenario::load(path)?;
    let spec = scenario.spec();
    let seed = seed.unwrap_or_else(|| spec.protocol.seed());
    let mut sampler = if seed == spec.protocol.seed() {
        scenario.sampler()
    } else {
        spec.ball
            .with_frozen_seed(seed)
            .resolve(&scenario.sampling_context())
            .map_err(|p| {
                Failure::Usage(format!(
                    "{}: with --seed {seed}: {}",
                    path.display(),
                    p.kind
                ))
            })?
    };
    let n = count
        .or_else(|| scenario.evaluation_trials())
        .or_else(|| spec.ball.finite_set_len())
        .unwrap_or(20);
    let mut r = rng::stream(seed, rng::BALL_STREAM);

    // Rows are written as they are drawn, so a large `-n` needs no memory.
    let partitions = scenario.partitions();
    let mut out = io::BufWriter::new(io::stdout().lock());
    let mut counts: Vec<Vec<usize>> = partitions
        .iter()
        .map(|p| vec![0; p.cells().len()])
        .collect();
    match format {
        Format::Csv => {
            let header: Vec<&str> = ["x", "y"]
                .into_iter()
                .chain(partitions.iter().map(|p| p.name()))
                .collect();
            writeln!(out, "{}", header.join(","))?;
        }
        Format::Json => write!(out, "[")?,
    }
    for i in 0..n {
        let p = sampler
            .sample(&mut r)
            .map_err(|e| Failure::Usage(e.to_string()))?;
        let cells: Vec<&str> = partitions
            .iter()
            .zip(&mut counts)
            .map(|(part, count)| {
                let c = part.cell_of(p);
                count[c] += 1;
                part.cells()[c].name.as_str()
            })
            .collect();
        match format {
            Format::Csv => writeln!(out, "{:.6},{:.6},{}", p.x, p.y, cells.join(","))?,
            Format::Json => {
                let named: serde_json::Map<String, serde_json::Value> = partitions
                    .iter()
                    .zip(&cells)
                    .map(|(part, c)| (part.name().to_owned(), (*c).into()))
                    .collect();
                let row = serde_json::json!({ "x": p.x, "y": p.y, "cells": named });
                write!(out, "{}\n  {row}", if i == 0 { "" } else { "," })?;
            }
        }
    }
    if format == Format::Json {
        writeln!(out, "{}]", if n == 0 { "" } else { "\n" })?;
    }
    out.flush()?;

    let mut err = io::stderr().lock();
    writeln!(
        err,
        "{n} points, seed {seed}, scenario `{}`",
        scenario.name()
    )?;
    for (part, count) in partitions.iter().zip(&counts) {
        writeln!(err, "partition `{}`:", part.name())?;
        for (cell, k) in part.cells().iter().zip(count) {
            writeln!(err, "  {:<16} {k:>6}", cell.name)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn run(
    path: &std::path::Path,
    out: Option<PathBuf>,
    resume: Option<PathBuf>,
    robot: PathBuf,
) -> Result<ExitCode, Failure> {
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
    match pipeline::run(path, &opts, &mut progress) {
        Ok(summary) => {
            println!(
                "{}: {} stages done; report {}",
                summary.dir.display(),
                summary.done.len(),
                summary.report.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Err(Failure::Run(e)),
    }
}

fn walk(
    scenario: &Scenario,
    robot: &crate::robot::Robot,
    gains: &crate::walk::WalkGains,
    command: crate::walk::WalkCommand,
    seconds: f64,
    stand: f64,
    every: f64,
) -> Result<ExitCode, Failure> {
    use crate::walk::{Segment, WalkCommand};
    for (name, v) in [("--seconds", seconds), ("--stand", stand)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Failure::Usage(format!(
                "{name} must be a finite number >= 0, got {v}"
            )));
        }
    }
    if !(every.is_finite() && every > 0.0) {
        return Err(Failure::Usage(format!(
            "--every must be a finite number > 0, got {every}"
        )));
    }
    let segments = [
        Segment { command, seconds },
        Segment {
            command: WalkCommand::STAND,
            seconds: stand,
        },
    ];
    let w = crate::walk::walk(scenario, robot, gains, &segments);
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{:>6} {:>8} {:>8} {:>9} {:>8} {:>8}",
        "t (s)", "x (m)", "y (m)", "yaw (°)", "height", "tilt (°)"
    )?;
    let total = seconds + stand;
    let end = w.end();
    // Sample times k·every up to the end (the physics step is an f32, so allow its rounding).
    for t in (0..)
        .map(|k| f64::from(k) * every)
        .take_while(|t| *t <= end.t + 1e-6)
    {
        let s = w.at(t);
        writeln!(
            out,
            "{:>6.2} {:>8.3} {:>8.3} {:>9.1} {:>8.3} {:>8.1}",
            s.t,
            s.x,
            s.y,
            s.yaw.to_degrees(),
            s.height,
            s.tilt.to_degrees()
        )?;
    }
    let start = w.path[0];
    let (dx, dy) = (end.x - start.x, end.y - start.y);
    let held = w.at(seconds);
    let (hx, hy) = (held.x - start.x, held.y - start.y);
    let c = start.yaw.cos();
    let s = start.yaw.sin();
    writeln!(
        out,
        "walked {:.2} m ({:+.2} m ahead, {:+.2} m left), turned {:+.1}°; mean over the command: {:+.2} m/s ahead, {:+.2} m/s left, {:+.2} rad/s",
        dx.hypot(dy),
        c * dx + s * dy,
        -s * dx + c * dy,
        (end.yaw - start.yaw).to_degrees(),
        (c * hx + s * hy) / held.t.max(1e-9),
        (-s * hx + c * hy) / held.t.max(1e-9),
        (held.yaw - start.yaw) / held.t.max(1e-9),
    )?;
    Ok(match w.fell_at {
        Some(t) => {
            writeln!(out, "fell after {t:.2} s of {total:.2} s")?;
            ExitCode::from(1)
        }
        None => {
            writeln!(out, "stayed up for {total:.2} s")?;
            ExitCode::SUCCESS
        }
    })
}

fn robot(path: &std::path::Path) -> Result<ExitCode, Failure> {
    use crate::robot::{JointKind, Robot, RobotModel};
    let is_urdf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    let sibling = path.with_extension("ron");
    let (model, drives) = if !is_urdf {
        let r = Robot::load(path)?;
        (r.model.clone(), Some((path.to_owned(), r)))
    } else if sibling.is_file() {
        let r = Robot::load(&sibling)?;
        let same = std::fs::canonicalize(&r.urdf).ok() == std::fs::canonicalize(path).ok();
        if same {
            (r.model.clone(), Some((sibling, r)))
        } else {
            (RobotModel::load(path)?, None)
        }
    } else {
        (RobotModel::load(path)?, None)
    };
    let mut out = io::BufWriter::new(io::stdout().lock());
    writeln!(out, "robot `{}` ({})", model.name, path.display())?;
    writeln!(
        out,
        "{} links, {} joints ({} actuated), {} rigid bodies after merging fixed joints, total mass {:.3} kg",
        model.links.len(),
        model.joints.len(),
        model.actuated.len(),
        model.bodies.len(),
        model.total_mass()
    )?;
    writeln!(out, "\njoints:")?;
    writeln!(
        out,
        "  {:<28} {:<10} {:<22} {:>9} {:>9} {:>7} {:>7}",
        "name", "type", "axis (child frame)", "lower", "upper", "N·m", "rad/s"
    )?;
    for j in &model.joints {
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Fixed => "fixed",
        };
        if j.kind == JointKind::Fixed {
            writeln!(
                out,
                "  {:<28} {kind:<10} {} -> {}",
                j.name, model.links[j.parent].name, model.links[j.child].name
            )?;
        } else {
            let axis = format!("({:.4}, {:.4}, {:.4})", j.axis.x, j.axis.y, j.axis.z);
            writeln!(
                out,
                "  {:<28} {kind:<10} {axis:<22} {:>9.4} {:>9.4} {:>7.1} {:>7.1}",
                j.name, j.limits.0, j.limits.1, j.effort, j.velocity
            )?;
        }
    }
    writeln!(out, "\nbodies:")?;
    for b in &model.bodies {
        let merged = model
            .links
            .iter()
            .filter(|l| model.bodies[l.body].name == b.name)
            .count()
            - 1;
        writeln!(
            out,
            "  {:<28} {:>8.4} kg  {} shapes  {merged} fixed links merged",
            b.name,
            b.mass,
            b.shapes.len()
        )?;
    }
    writeln!(out, "\njoint order (actions, observations, targets):")?;
    for (k, name) in model.actuated_names().iter().enumerate() {
        match &drives {
            Some((_, r)) => writeln!(
                out,
                "  {k:>2} {name:<28} nominal {:>7.4} rad  kp {:>6.1}  kd {:>4.1}",
                r.nominal[k], r.kp[k], r.kd[k]
            )?,
            None => writeln!(out, "  {k:>2} {name}")?,
        }
    }
    let zero = vec![0.0; model.actuated.len()];
    let describe = |angles: &[f64]| {
        let (lo, hi) = model.z_extent(angles);
        (-lo, hi - lo)
    };
    let (root0, height0) = describe(&zero);
    writeln!(
        out,
        "\nzero pose: root {root0:.4} m above the lowest point, overall height {height0:.4} m"
    )?;
    match &drives {
        Some((file, r)) => {
            let (root, height) = describe(&r.nominal);
            writeln!(
                out,
                "nominal pose ({}): root {root:.4} m above the soles, overall height {height:.4} m",
                file.display()
            )?;
        }
        None => writeln!(out, "nominal pose: no drive file, so the zero pose")?,
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

fn bench_physics(
    envs: Option<usize>,
    seconds: f32,
    threads: usize,
    robot: &std::path::Path,
    params: crate::sim::SimParams,
    goal: crate::sim::GoalGeometry,
) -> Result<ExitCode, Failure> {
    use crate::bench::physics::{Load, measure};
    if !(seconds.is_finite() && seconds > 0.0) || threads == 0 || envs == Some(0) {
        return Err(Failure::Usage(
            "--seconds must be > 0, --threads and --envs at least 1".into(),
        ));
    }
    let robot = crate::robot::Robot::load(robot)?;
    let sizes = envs.map_or_else(|| vec![1, 64], |n| vec![n]);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "physics: {:?} joints, {:?} mass matrix, dt {} s, {} substep(s), {} solver iterations, {seconds} s simulated per figure, {cores} cores",
        params.joint_model,
        params.mass_matrix,
        params.dt,
        params.substeps,
        params.solver_iterations
    )?;
    writeln!(
        out,
        "{:<7} {:>5} {:>8} {:>14} {:>12} {:>14} {:>8}",
        "load", "envs", "threads", "env-steps/s", "per thread", "read-back µs", "up"
    )?;
    for &n in &sizes {
        for load in [Load::Stand, Load::Random] {
            let f = measure(&robot, goal, params, n, threads, seconds, load);
            writeln!(
                out,
                "{:<7} {:>5} {:>8} {:>14.0} {:>12.0} {:>14.1} {:>7.0}%",
                f.load,
                f.envs,
                f.threads,
                f.steps_per_s,
                f.steps_per_s / f.threads as f64,
                f.readback_us,
                100.0 * f.up_share
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn layout_table(layout: Option<&crate::task::layout::PolicyLayout>) -> Result<ExitCode, Failure> {
    use crate::task::layout::{ACTIONS, OBSERVATION_LEN, observation_ranges};
    let mut out = io::stdout().lock();
    match layout {
        Some(l) => writeln!(
            out,
            "observation: {} values (paper Table I, then {} extra)",
            l.observation_len(),
            l.observation_len() - OBSERVATION_LEN
        )?,
        None => writeln!(out, "observation: {OBSERVATION_LEN} values (paper Table I)")?,
    }
    writeln!(
        out,
        "  {:<8} {:<33} {:<20} {:<24} group",
        "index", "name", "units", "frame"
    )?;
    for (p, r) in observation_ranges() {
        let idx = if r.len() == 1 {
            format!("{}", r.start)
        } else {
            format!("{}..{}", r.start, r.end)
        };
        writeln!(
            out,
            "  {idx:<8} {:<33} {:<20} {:<24} {}",
            p.name, p.units, p.frame, p.group
        )?;
    }
    let Some(l) = layout else {
        writeln!(
            out,
            "\nactions: {} values in [-1, 1], residuals of the leg joint targets",
            ACTIONS.len()
        )?;
        for (i, a) in ACTIONS.iter().enumerate() {
            writeln!(out, "  {i:<8} {a}")?;
        }
        return Ok(ExitCode::SUCCESS);
    };
    for (name, r, units) in l.extra_ranges() {
        let idx = format!("{}..{}", r.start, r.end);
        writeln!(out, "  {idx:<8} {name:<33} {units:<20} {:<24} extra", "-")?;
    }
    let prior = match &l.actions.prior {
        crate::control::Prior::Gait => "on the gait prior (Eq. 2)",
        crate::control::Prior::Walk(_) => {
            "on the walking-skill prior; the last 3 scale the chase rules' walking command"
        }
    };
    writeln!(
        out,
        "\nactions: {} values in [-1, 1], residuals of the leg joint targets {prior}",
        l.action_len()
    )?;
    for (i, a) in l.action_names().iter().enumerate() {
        writeln!(out, "  {i:<8} {a}")?;
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_walk(
    scenario: &Scenario,
    robot: &crate::robot::Robot,
    gains: &crate::walk::WalkGains,
    commands: usize,
    (seconds, settle): (f64, f64),
    seed: u64,
) -> Result<ExitCode, Failure> {
    use crate::bench::walk::WalkSetup;
    if !(seconds.is_finite() && settle >= 0.0 && settle < seconds) {
        return Err(Failure::Usage(format!(
            "--settle ({settle}) must lie in [0, --seconds ({seconds}))"
        )));
    }
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{:>4} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} | fell",
        "#", "vx", "vy", "yaw", "got vx", "vy", "yaw"
    )?;
    let setup = WalkSetup {
        commands,
        seconds,
        settle,
        seed,
    };
    let f = crate::bench::walk::walk(scenario, robot, gains, setup, |k, command, t| {
        writeln!(
            out,
            "{k:>4} {:>+6.2} {:>+6.2} {:>+6.2} | {:>+6.2} {:>+6.2} {:>+6.2} | {}",
            command.vx,
            command.vy,
            command.yaw_rate,
            t.speed.0,
            t.speed.1,
            t.yaw_rate,
            if t.fell { "yes" } else { "no" }
        )
    })?;
    writeln!(
        out,
        "falls {}/{commands} ({:.1} %) within {seconds} s",
        f.falls,
        100.0 * f.falls as f64 / commands.max(1) as f64
    )?;
    if f.up > 0 {
        writeln!(
            out,
            "over the {} walks that stayed up: mean speed error |v - v_cmd| {:.3} m/s, mean yaw-rate error {:.3} rad/s",
            f.up, f.speed_error, f.yaw_rate_error
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_env(
    envs: usize,
    seconds: f32,
    scenario: &std::path::Path,
    robot: &std::path::Path,
) -> Result<ExitCode, Failure> {
    if envs == 0 || !(seconds.is_finite() && seconds > 0.0) {
        return Err(Failure::Usage(
            "--envs must be at least 1 and --seconds > 0".into(),
        ));
    }
    let scenario = Scenario::load(scenario)?;
    let robot = crate::robot::Robot::load(robot)?;
    let f = crate::bench::env::measure_env(&scenario, &robot, envs, seconds)
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let share = f.physics_share;
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "env: {} envs, {seconds} s simulated, gait-only controller",
        f.envs
    )?;
    writeln!(out, "  VecEnv         {:>9.0} env-steps/s", f.steps_per_s)?;
    writeln!(
        out,
        "  time in physics {:>7.0} %, in task code {:.0} %",
        100.0 * share,
        100.0 * (1.0 - share)
    )?;
    Ok(ExitCode::SUCCESS)
}

fn bench_soak(
    decisions: u64,
    envs: usize,
    threads: usize,
    seed: u64,
    scenario: &std::path::Path,
    robot: &std::path::Path,
) -> Result<ExitCode, Failure> {
    if envs == 0 || threads == 0 || decisions == 0 {
        return Err(Failure::Usage(
            "--envs, --threads and --decisions must be at least 1".into(),
        ));
    }
    let path = scenario;
    let scenario = Scenario::load(path)?;
    let robot = crate::robot::Robot::load(robot)?;
    let f = crate::bench::soak::soak(&scenario, &robot, envs, threads, decisions, seed)
        .map_err(Failure::Usage)?;
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "soak: {} decisions of random actions, {envs} envs on {threads} threads, {}, seed {seed}",
        f.decisions,
        path.display()
    )?;
    writeln!(
        out,
        "  episodes {} ({} falls), physics resets {}",
        f.episodes, f.falls, f.physics_resets
    )?;
    writeln!(
        out,
        "  non-finite values handed to the learner: {} (observations {}, rewards {}, final observations {})",
        f.bad_observations + f.bad_rewards + f.bad_final_observations,
        f.bad_observations,
        f.bad_rewards,
        f.bad_final_observations
    )?;
    writeln!(
        out,
        "  {:.0} s wall, {:.0} decisions/s",
        f.wall_s,
        f.decisions as f64 / f.wall_s
    )?;
    Ok(ExitCode::SUCCESS)
}

fn bench_ppo(
    scenario: &Scenario,
    robot: &crate::robot::Robot,
    envs: Option<usize>,
    threads: Option<usize>,
    steps: usize,
    activation: Option<ActivationArg>,
    learner_only: bool,
) -> Result<ExitCode, Failure> {
    use crate::rl::config::Activation;
    let t = &scenario.spec().training;
    let mut net = t.net.clone();
    if let Some(a) = activation {
        net.activation = match a {
            ActivationArg::Swish => Activation::Swish,
            ActivationArg::Tanh => Activation::Tanh,
            ActivationArg::Relu => Activation::Relu,
        };
    }
    let envs = envs.unwrap_or(t.envs);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "ppo: policy and value MLPs 59 -> {:?} -> 12 / 1, {:?}, burn flex backend, {cores} cores",
        net.hidden, net.activation
    );
    let f = crate::bench::ppo::learner(&net, 59, 12, t.ppo.batch_size, envs, steps);
    println!(
        "  gradient step, minibatch {:>5}   {:>8.1} ms   {:>8.0} samples/s",
        t.ppo.batch_size, f.step_ms, f.samples_per_s
    );
    println!(
        "  inference, {envs:>3} observations     {:>8.2} ms",
        f.inference_ms
    );
    if learner_only {
        return Ok(ExitCode::SUCCESS);
    }
    let (row, envs, threads) =
        crate::bench::ppo::training_update(scenario, robot, net, envs, threads)
            .map_err(Failure::Failed)?;
    let tm = &row.timing;
    let period = scenario.spec().task.actions.decision_period.get() as f64;
    let share = |x: f64| 100.0 * x / tm.total_s;
    println!(
        "  training update, {envs} environments on {threads} threads, buffer {}:",
        row.env_steps
    );
    println!(
        "    {:>8.0} env-steps/s ({:.0} physics steps/s), {:.1} s in all",
        row.steps_per_second,
        row.steps_per_second * period,
        tm.total_s
    );
    println!(
        "    environments {:>5.1} %   inference {:>5.1} %   learning {:>5.1} %   other {:>5.1} %",
        share(tm.env_s),
        share(tm.inference_s),
        share(tm.learn_s),
        share(tm.total_s - tm.env_s - tm.inference_s - tm.learn_s)
    );
    Ok(ExitCode::SUCCESS)
}
