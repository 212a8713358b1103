//! `engine bench`: parses what to measure, asks [`crate::bench`] to measure it and prints the
//! figures.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Subcommand, ValueEnum};

use super::failure::Failure;
use super::num;
use crate::config::Scenario;

/// The arguments of `engine bench`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  engine bench physics                       # N = 1 and N = 64, one thread
  engine bench physics --envs 64 --threads 2 --seconds 5
  engine bench walk --commands 100
  engine bench train scenarios/walk_prior/full_region.ron --seconds 60
  engine bench walk --skill policies/walk_skill.bin --vx -0.5,1 --vy -0.5,0.5 --yaw -1.5,1.5 --pushes 0.5,4
  engine bench kick scenarios/skill_prior/eval_200.ron --baseline --walk-skill policies/walk_skill.bin --rules assets/walking/skill_kick_rules.ron
  engine bench kick scenarios/skill_prior/eval_200.ron --policy policies/candidates/skill_kick_control_seed1.bin
  engine bench soak --decisions 1000000      # zero non-finite values reach the learner")]
pub struct Args {
    /// What to measure.
    #[command(subcommand)]
    what: Kind,
}

/// What `engine bench` measures.
#[derive(Debug, Subcommand)]
pub enum Kind {
    /// A walking skill (the hand-written walker, or a learned one with --skill): random commands
    /// (uniform over ranges, seeded; a share of stands), each held from standing, with optional
    /// pushes; per command family the speed and yaw-rate tracking errors after the first second,
    /// the distance covered and the falls.
    Walk(WalkArgs),
    /// A controller's shot on its own: from the behind-ball point of balls drawn from the
    /// scenario's distribution (seeded start errors), the ball's speed and direction after the
    /// first touch, shots on target, goals and falls within 2 s of the touch.
    Kick(super::kick::KickArgs),
    /// The learner: a PPO gradient step on a minibatch (forward, backward, Adam) and batched
    /// inference, for the scenario's networks; then one full training update on the shooting task
    /// with its time split into environments, inference and learning.
    Ppo(PpoArgs),
    /// Environment-steps per second of the shooting environment (gait-only controller, with
    /// observations, phases and rewards), and the share of the time spent in physics.
    Env(EnvArgs),
    /// Random actions (uniform in [-1, 1], seeded) through the learner's own task interface for
    /// a number of decisions: counts episodes, falls, physics blow-ups (reset and bootstrapped)
    /// and every non-finite observation, reward or final observation the learner would be handed.
    Soak(SoakArgs),
    /// Environment-steps per second of the physics world: the robot standing, and driven by
    /// random joint targets; plus the cost of reading every environment's state back.
    Physics(PhysicsArgs),
    /// The real training loop of a scenario or locomotion task (its own training settings) for
    /// some seconds: decisions per second, and the shares of the wall clock taken by the
    /// physics, the walker and task code, inference and learning.
    Train(TrainArgs),
}

/// The arguments of `engine bench train`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct TrainArgs {
    /// A training scenario (`Scenario(..)`) or locomotion task (`Locomotion(..)`).
    scenario: PathBuf,
    /// Seconds of wall clock to train for (whole updates; at least one).
    #[arg(long, default_value_t = 60.0, value_parser = num::positive)]
    seconds: f64,
    /// Environments (default: the file's `training.envs`).
    #[arg(long, value_parser = num::count::<usize>)]
    envs: Option<usize>,
    /// Threads (default: the file's `training.threads`).
    #[arg(long, value_parser = num::count::<usize>)]
    threads: Option<usize>,
    /// Collect each next rollout while the update learns (`ppo.overlap: true`); then the parts'
    /// shares add up to more than the wall.
    #[arg(long)]
    overlap: bool,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// The arguments of `engine bench walk`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct WalkArgs {
    /// A learned walking skill (a checkpoint or policy file of a locomotion task); without it,
    /// the hand-written walker of --gains.
    #[arg(long)]
    skill: Option<PathBuf>,
    /// The hand-written walker's gains (without --skill).
    #[arg(long, default_value = "assets/walking/r1_walk.ron")]
    gains: PathBuf,
    /// With --skill, a walker's gains file to play the skill's residuals on instead of the gains
    /// it was trained on (its layout's): how a skill carries over to a changed walker.
    #[arg(long, requires = "skill")]
    walker: Option<PathBuf>,
    /// Commands.
    #[arg(long, default_value_t = 200, value_parser = num::count::<usize>)]
    commands: usize,
    /// Seconds each command is held.
    #[arg(long, default_value_t = 10.0, value_parser = num::positive)]
    seconds: f64,
    /// Seconds at the start left out of the tracking figures.
    #[arg(long, default_value_t = 1.0, value_parser = num::non_negative)]
    settle: f64,
    /// Forward speed range `min,max`, m/s (default: the range the skill was trained on, or the
    /// walker's).
    #[arg(long, allow_hyphen_values = true, value_parser = num::range)]
    vx: Option<crate::config::num::Bounds>,
    /// Lateral speed range `min,max`, m/s.
    #[arg(long, allow_hyphen_values = true, value_parser = num::range)]
    vy: Option<crate::config::num::Bounds>,
    /// Yaw-rate range `min,max`, rad/s.
    #[arg(long, allow_hyphen_values = true, value_parser = num::range)]
    yaw: Option<crate::config::num::Bounds>,
    /// Share of commands that are a stand.
    #[arg(long, default_value_t = 0.1, value_parser = num::share)]
    stand_share: f64,
    /// Pushes `speed,every`: the base's horizontal velocity kicked by `speed` m/s in a random
    /// direction every `every` seconds; `speed,every,every_max`: at gaps drawn uniformly in
    /// [every, every_max] s instead (pushes at every phase of the gait's step).
    #[arg(long, value_parser = num::push)]
    pushes: Option<crate::config::locomotion::Pushes>,
    /// Before each command, walk another random command (no stands) for this many seconds,
    /// drawn from the skill's trained ranges (or the walker's, or --vx/--vy/--yaw where it has
    /// none): the command then starts from walking, as a shooter's commands do. A fall in the
    /// lead-in counts as the command's.
    #[arg(long, value_parser = num::positive)]
    lead_in: Option<f64>,
    /// Seed of the command draws and the push directions.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads the waves of 64 commands are shared over (results do not depend on it).
    #[arg(long, default_value_t = 2, value_parser = num::count::<usize>)]
    threads: usize,
    /// Print one line per command as well.
    #[arg(long)]
    each: bool,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// The arguments of `engine bench ppo`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PpoArgs {
    /// The training scenario (its `training` section gives the networks and sizes).
    #[arg(long, default_value = "scenarios/near_ball.ron")]
    scenario: PathBuf,
    /// Environments for inference and the training update (default: the scenario's).
    #[arg(long, value_parser = num::count::<usize>)]
    envs: Option<usize>,
    /// Threads stepping the environments (default: the scenario's).
    #[arg(long, value_parser = num::count::<usize>)]
    threads: Option<usize>,
    /// Timed gradient steps.
    #[arg(long, default_value_t = 10, value_parser = num::count::<usize>)]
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
}

/// The arguments of `engine bench env`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct EnvArgs {
    /// Environments.
    #[arg(long, default_value_t = 64, value_parser = num::count::<usize>)]
    envs: usize,
    /// Simulated seconds.
    #[arg(long, default_value_t = 5.0, value_parser = num::positive_f32)]
    seconds: f32,
    /// The scenario.
    #[arg(long, default_value = "scenarios/full_region.ron")]
    scenario: PathBuf,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// The arguments of `engine bench soak`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SoakArgs {
    /// Decisions in all environments together.
    #[arg(long, default_value_t = 1_000_000, value_parser = num::count::<u64>)]
    decisions: u64,
    /// Environments.
    #[arg(long, default_value_t = 64, value_parser = num::count::<usize>)]
    envs: usize,
    /// Threads stepping them.
    #[arg(long, default_value_t = 2, value_parser = num::count::<usize>)]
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
}

/// The arguments of `engine bench physics`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PhysicsArgs {
    /// Environments (default: N = 1, then N = 64).
    #[arg(long, value_parser = num::count::<usize>)]
    envs: Option<usize>,
    /// Simulated seconds per measurement.
    #[arg(long, default_value_t = 5.0, value_parser = num::positive_f32)]
    seconds: f32,
    /// Threads, each stepping its own world.
    #[arg(long, default_value_t = 1, value_parser = num::count::<usize>)]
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
    #[arg(long, value_parser = num::count::<usize>)]
    iterations: Option<usize>,
    /// Substeps per physics step (default: the scenario's).
    #[arg(long, value_parser = num::count::<usize>)]
    substeps: Option<usize>,
    /// The multibody's mass-matrix assembly (default: the scenario's).
    #[arg(long, value_enum)]
    mass_matrix: Option<MassMatrixArg>,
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

/// Loads a benchmark's scenario and robot.
fn load(scenario: &Path, robot: &Path) -> Result<(Scenario, crate::robot::Robot), Failure> {
    Ok((Scenario::load(scenario)?, crate::robot::Robot::load(robot)?))
}

/// Runs the benchmark of `args` and prints its figures.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    match args.what {
        Kind::Walk(a) => walk(a),
        Kind::Kick(a) => super::kick::exec(a),
        Kind::Ppo(a) => ppo(a),
        Kind::Env(a) => env(a),
        Kind::Soak(a) => soak(a),
        Kind::Physics(a) => physics(a),
        Kind::Train(a) => train(a),
    }
}

fn physics(a: PhysicsArgs) -> Result<ExitCode, Failure> {
    use crate::bench::physics::{Load, measure};
    let PhysicsArgs {
        envs,
        seconds,
        threads,
        robot,
        scenario,
        joints,
        iterations,
        substeps,
        mass_matrix,
    } = a;
    let scenario = Scenario::load(&scenario)?;
    let mut params = crate::sim::SimParams::from_scenario(scenario.spec());
    params.joint_model = match joints {
        Joints::Multibody => crate::sim::JointModel::Multibody,
        Joints::Impulse => crate::sim::JointModel::Impulse,
    };
    params.solver_iterations = iterations.unwrap_or(params.solver_iterations);
    params.substeps = substeps.unwrap_or(params.substeps);
    params.mass_matrix = match mass_matrix {
        None => params.mass_matrix,
        Some(MassMatrixArg::Dense) => crate::sim::MassMatrix::Dense,
        Some(MassMatrixArg::TreeSparse) => crate::sim::MassMatrix::TreeSparse,
    };
    let goal = crate::sim::GoalGeometry::from_scenario(scenario.spec());
    let robot = crate::robot::Robot::load(&robot)?;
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

/// Command ranges (vx, vy, yaw rate) and what they are.
type Ranges = ([crate::config::num::Bounds; 3], &'static str);

fn walk(a: WalkArgs) -> Result<ExitCode, Failure> {
    use crate::bench::walk::WalkSetup;
    if a.settle >= a.seconds {
        return Err(Failure::Usage(format!(
            "--settle ({}) must lie in [0, --seconds ({}))",
            a.settle, a.seconds
        )));
    }
    let robot = crate::robot::Robot::load(&a.robot)?;
    let (skill, known) = walking_skill(&a)?;
    let default = known.as_ref().map(|t| t.0).ok_or_else(|| {
        Failure::Usage("give the command ranges with --vx, --vy and --yaw".into())
    })?;
    let ranges = [
        a.vx.unwrap_or(default[0]),
        a.vy.unwrap_or(default[1]),
        a.yaw.unwrap_or(default[2]),
    ];
    if let Some(known) = &known {
        note_outside(&ranges, known)?;
    }
    let setup = WalkSetup {
        commands: a.commands,
        seconds: a.seconds,
        settle: a.settle,
        seed: a.seed,
        ranges,
        stand_share: a.stand_share,
        pushes: a.pushes.clone(),
        lead_in: a
            .lead_in
            .map(|s| (s, known.as_ref().map_or(ranges, |k| k.0))),
    };
    let commands = crate::bench::walk::draw_commands(&setup);
    let lead_ins = crate::bench::walk::draw_lead_ins(&setup);
    let start = std::time::Instant::now();
    let trials = crate::bench::walk::walk(&skill, &robot, &setup, &commands, &lead_ins, a.threads);
    let wall = start.elapsed().as_secs_f64();
    let mut out = io::stdout().lock();
    if a.each {
        print_walk_trials(&mut out, &trials)?;
    }
    print_walk_families(&mut out, &a, &setup, &trials, wall)?;
    Ok(ExitCode::SUCCESS)
}

/// The skill `--skill` names (with the command ranges it was trained on), or the hand-written
/// walker of `--gains` (with its ranges).
fn walking_skill(a: &WalkArgs) -> Result<(crate::locomotion::Skill, Option<Ranges>), Failure> {
    use crate::locomotion::Skill;
    Ok(match &a.skill {
        Some(p) => {
            let (mut skill, commands) = Skill::load(p).map_err(Failure::Usage)?;
            if let Some(w) = &a.walker {
                skill = skill
                    .on_walker(crate::walk::WalkGains::load(w)?)
                    .map_err(Failure::Usage)?;
            }
            let trained = commands.map(|c| {
                (
                    [c.vx_m_s, c.vy_m_s, c.yaw_rate_rad_s],
                    "the range it was trained on",
                )
            });
            (skill, trained)
        }
        None => {
            let g = crate::walk::WalkGains::load(&a.gains)?;
            let b = |(lo, hi): (f64, f64)| crate::config::num::Bounds::new(lo, hi);
            let r = &g.ranges;
            let ranges = match (b(r.vx), b(r.vy), b(r.yaw_rate)) {
                (Ok(x), Ok(y), Ok(w)) => Some(([x, y, w], "the walker's range, where it clamps")),
                _ => None,
            };
            (Skill::Walker(g), ranges)
        }
    })
}

/// Says on standard error which of `ranges` reach outside the skill's `known` ones.
fn note_outside(ranges: &[crate::config::num::Bounds; 3], known: &Ranges) -> Result<(), Failure> {
    let (have, what) = known;
    let mut err = io::stderr().lock();
    for ((name, want), have) in ["--vx", "--vy", "--yaw"].iter().zip(ranges).zip(have) {
        if want.lo() < have.lo() - 1e-9 || want.hi() > have.hi() + 1e-9 {
            writeln!(
                err,
                "note: {name} {},{} reaches outside {what} ({}, {}): figures there are beyond \
                 the skill",
                want.lo(),
                want.hi(),
                have.lo(),
                have.hi()
            )?;
        }
    }
    Ok(())
}

/// One line per command walked.
fn print_walk_trials(
    out: &mut io::StdoutLock<'_>,
    trials: &[crate::bench::walk::Trial],
) -> Result<(), Failure> {
    writeln!(
        out,
        "{:>4} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} | {:>6} | {:<8} | fell",
        "#", "vx", "vy", "yaw", "got vx", "vy", "yaw", "dist", "family"
    )?;
    for (k, t) in trials.iter().enumerate() {
        let c = t.command;
        writeln!(
            out,
            "{k:>4} {:>+6.2} {:>+6.2} {:>+6.2} | {:>+6.2} {:>+6.2} {:>+6.2} | {:>6.2} | {:<8} | {}",
            c[0],
            c[1],
            c[2],
            t.speed.0,
            t.speed.1,
            t.yaw_rate,
            t.distance,
            format!("{:?}", t.family),
            t.fell_at
                .map_or("no".to_owned(), |s| format!("at {s:.2} s"))
        )?;
    }
    Ok(())
}

/// What was walked, then the figures of each command family and of all.
fn print_walk_families(
    out: &mut io::StdoutLock<'_>,
    a: &WalkArgs,
    setup: &crate::bench::walk::WalkSetup,
    trials: &[crate::bench::walk::Trial],
    wall: f64,
) -> Result<(), Failure> {
    use crate::bench::walk::{Family, Summary};
    let r = |b: crate::config::num::Bounds| format!("[{}, {}]", b.lo(), b.hi());
    let ranges = &setup.ranges;
    writeln!(
        out,
        "{} commands of {} s (seed {}): vx {} m/s, vy {} m/s, yaw rate {} rad/s, {:.0} % stands; \
         pushes {}; tracking after the first {} s",
        a.commands,
        a.seconds,
        a.seed,
        r(ranges[0]),
        r(ranges[1]),
        r(ranges[2]),
        100.0 * a.stand_share,
        a.pushes
            .as_ref()
            .map_or("none".to_owned(), |p| match p.every_max_s {
                Some(max) => format!(
                    "{} m/s at gaps of {} to {} s",
                    p.speed_m_s.lo,
                    p.every_s.get(),
                    max.get()
                ),
                None => format!("{} m/s every {} s", p.speed_m_s.lo, p.every_s.get()),
            }),
        a.settle
    )?;
    if let Some((s, lead)) = setup.lead_in {
        let fell = trials
            .iter()
            .filter(|t| t.fell_at.is_some_and(|f| f < 0.0))
            .count();
        writeln!(
            out,
            "each after a lead-in of {s} s from walking a random command (vx {} m/s, vy {} m/s, \
             yaw rate {} rad/s); falls in the lead-in {fell} (counted below)",
            r(lead[0]),
            r(lead[1]),
            r(lead[2])
        )?;
    }
    writeln!(
        out,
        "{:<9} {:>8} {:>7} {:>14} {:>16} {:>12}",
        "family", "commands", "falls", "speed err m/s", "yaw err rad/s", "distance m"
    )?;
    let row = |out: &mut io::StdoutLock<'_>, name: &str, s: Summary| {
        writeln!(
            out,
            "{name:<9} {:>8} {:>7} {:>14.3} {:>16.3} {:>12.2}",
            s.trials, s.falls, s.speed_error, s.yaw_rate_error, s.distance
        )
    };
    for f in Family::ALL {
        let s = Summary::of(trials.iter().filter(|t| t.family == f));
        if s.trials > 0 {
            row(out, &format!("{f:?}").to_lowercase(), s)?;
        }
    }
    let all = Summary::of(trials);
    row(out, "all", all)?;
    writeln!(
        out,
        "falls {}/{} ({:.1} %); {:.1} s wall, {:.0} simulated s per wall s",
        all.falls,
        all.trials,
        100.0 * all.falls as f64 / all.trials.max(1) as f64,
        wall,
        a.commands as f64 * a.seconds / wall.max(1e-9)
    )?;
    Ok(())
}

fn train(a: TrainArgs) -> Result<ExitCode, Failure> {
    use crate::config::ConfigFile;
    let robot = crate::robot::Robot::load(&a.robot)?;
    let file = ConfigFile::load(&a.scenario)?;
    let target = match &file {
        ConfigFile::Scenario(s) => crate::train::Target::Shooting(s),
        ConfigFile::Locomotion(l) => crate::train::Target::Locomotion(l),
        ConfigFile::Curriculum(_) => {
            return Err(Failure::Usage(format!(
                "{}: a curriculum; bench one of its training scenarios",
                a.scenario.display()
            )));
        }
    };
    let f = crate::bench::train::train(target, &robot, (a.envs, a.threads), a.seconds, a.overlap)
        .map_err(Failure::Failed)?;
    let share = |s: f64| 100.0 * s / f.wall_s.max(1e-9);
    let physics = f.env_s * f.physics_share_of_stepping();
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{}: {} environments on {} threads{}, {} updates in {:.1} s: {:.0} decisions/s ({:.0} \
         physics steps/s)",
        target.name(),
        f.envs,
        f.threads,
        if a.overlap {
            " (each next rollout collected while the update learns)"
        } else {
            ""
        },
        f.updates,
        f.wall_s,
        f.decisions_per_s(),
        f.decisions_per_s() * f.decision_period as f64
    )?;
    writeln!(
        out,
        "  stepping the environments {:5.1} % of the wall: physics {:.1} %, walker and task code \
         {:.1} % (the shards' busy time split {:.0} / {:.0})",
        share(f.env_s),
        share(physics),
        share(f.env_s - physics),
        100.0 * f.physics_share_of_stepping(),
        100.0 * (1.0 - f.physics_share_of_stepping())
    )?;
    writeln!(
        out,
        "                            the shards busy {:.0} % of the {} threads' stepping time",
        100.0 * f.shard_busy_s / (f.threads as f64 * f.env_s).max(1e-9),
        f.threads
    )?;
    writeln!(
        out,
        "  inference                 {:5.1} %",
        share(f.inference_s)
    )?;
    writeln!(
        out,
        "  learning                  {:5.1} %",
        share(f.learn_s)
    )?;
    writeln!(
        out,
        "  other                     {:5.1} %",
        share(f.wall_s - f.env_s - f.inference_s - f.learn_s)
    )?;
    Ok(ExitCode::SUCCESS)
}

fn env(a: EnvArgs) -> Result<ExitCode, Failure> {
    let (scenario, robot) = load(&a.scenario, &a.robot)?;
    let seconds = a.seconds;
    let f = crate::bench::env::measure_env(&scenario, &robot, a.envs, seconds)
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

fn soak(a: SoakArgs) -> Result<ExitCode, Failure> {
    let SoakArgs {
        decisions,
        envs,
        threads,
        seed,
        scenario: path,
        robot,
    } = a;
    let (scenario, robot) = load(&path, &robot)?;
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

fn ppo(a: PpoArgs) -> Result<ExitCode, Failure> {
    use crate::rl::config::Activation;
    let PpoArgs {
        scenario,
        envs,
        threads,
        steps,
        activation,
        learner_only,
        robot,
    } = a;
    let (scenario, robot) = load(&scenario, &robot)?;
    let t = &scenario.spec().training;
    let mut net = t.net.clone();
    if let Some(a) = activation {
        net.activation = match a {
            ActivationArg::Swish => Activation::Swish,
            ActivationArg::Tanh => Activation::Tanh,
            ActivationArg::Relu => Activation::Relu,
        };
    }
    if let Some(n) = envs {
        t.ppo
            .check(n)
            .map_err(|why| Failure::Usage(format!("--envs {n}: {why}")))?;
    }
    let envs = envs.unwrap_or(t.envs);
    // The networks' sizes are the scenario's layout: 59 / 12 for the paper's, 79 / 15 for the
    // walking prior's.
    let layout = scenario.policy_layout();
    let (obs, act) = (layout.observation_len(), layout.action_len());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "ppo: policy and value MLPs {obs} -> {:?} -> {act} / 1, {:?}, burn flex backend, {cores} cores",
        net.hidden, net.activation
    )?;
    let f = crate::bench::ppo::learner(&net, obs, act, t.ppo.batch_size, envs, steps);
    writeln!(
        out,
        "  gradient step, minibatch {:>5}   {:>8.1} ms   {:>8.0} samples/s",
        t.ppo.batch_size, f.step_ms, f.samples_per_s
    )?;
    writeln!(
        out,
        "  inference, {envs:>3} observations     {:>8.2} ms",
        f.inference_ms
    )?;
    if learner_only {
        return Ok(ExitCode::SUCCESS);
    }
    let (row, envs, threads) =
        crate::bench::ppo::training_update(&scenario, &robot, net, envs, threads)
            .map_err(Failure::Failed)?;
    let tm = &row.timing;
    let period = scenario.spec().task.actions.decision_period.get() as f64;
    let share = |x: f64| 100.0 * x / tm.total_s;
    writeln!(
        out,
        "  training update, {envs} environments on {threads} threads, buffer {}:",
        row.env_steps
    )?;
    writeln!(
        out,
        "    {:>8.0} env-steps/s ({:.0} physics steps/s), {:.1} s in all",
        row.steps_per_second,
        row.steps_per_second * period,
        tm.total_s
    )?;
    writeln!(
        out,
        "    environments {:>5.1} %   inference {:>5.1} %   learning {:>5.1} %   other {:>5.1} %",
        share(tm.env_s),
        share(tm.inference_s),
        share(tm.learn_s),
        share(tm.total_s - tm.env_s - tm.inference_s - tm.learn_s)
    )?;
    Ok(ExitCode::SUCCESS)
}
