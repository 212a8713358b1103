//! `engine train`: train a policy with PPO on a scenario into a run folder.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use super::num;
use crate::config::Scenario;
use crate::rl::ppo::UpdateRow;
use crate::train::Progress;
use crate::train::Target;

/// The arguments of `engine train`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The run folder holds scenario.ron (resolved), run.json (settings and config hash),
checkpoint.bin (every checkpoint_every updates and at the end) and log.csv (one row per update).
A stopped run resumes from its last checkpoint with --resume; resuming with a changed
configuration is refused. Progress goes to standard error: a bar on a terminal, lines otherwise.

Data-parallel runs (DD-PPO): K ranks each step the scenario's `envs` environments and combine
every minibatch's gradients, so an update learns from K times the samples; --steps counts all
ranks' steps. `--virtual-ranks K` runs the ranks as threads of one process; `mpiexec -n K
engine train ...` (an engine built with `--features mpi`) runs them as MPI processes, with the
same results bit for bit. Rank 0 writes the folder; a resume needs the same K.

Examples:
  engine train scenarios/near_ball.ron --steps 300000 --out runs/near_ball
  engine train scenarios/near_ball.ron --resume runs/near_ball
  engine train scenarios/full_region.ron --init-from runs/near_ball/checkpoint.bin --out runs/full
  engine train scenarios/near_ball.ron --virtual-ranks 2 --threads 1 --out runs/two_ranks
  mpiexec -n 2 engine train scenarios/near_ball.ron --threads 1 --out runs/two_ranks")]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The training scenario (a shooting `Scenario(..)` or a `Locomotion(..)` task).
    scenario: PathBuf,
    /// Environment steps (default: the scenario's `training.steps`).
    #[arg(long, value_parser = num::count::<u64>)]
    steps: Option<u64>,
    /// Environments (default: the scenario's `training.envs`).
    #[arg(long, value_parser = num::count::<usize>)]
    envs: Option<usize>,
    /// Threads stepping the environments (results do not depend on it).
    #[arg(long, value_parser = num::count::<usize>)]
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
    /// Train as K data-parallel ranks, threads of this process (each with `envs` environments
    /// and --threads worker threads).
    #[arg(long, value_parser = num::count::<usize>)]
    virtual_ranks: Option<usize>,
    /// Seconds a rank waits for the others at an exchange before it stops the run (a stalled or
    /// dead rank).
    #[arg(long, default_value_t = 900.0, value_parser = num::positive)]
    rank_timeout_s: f64,
}

/// Trains (or resumes) the run of `args`, printing the updates, the checkpoint and the log.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        scenario,
        steps,
        envs,
        threads,
        seed,
        out,
        init_from,
        resume,
        robot,
        virtual_ranks,
        rank_timeout_s,
    } = args;
    let timeout = std::time::Duration::from_secs_f64(rank_timeout_s);
    let (ranks, session) = ranks(virtual_ranks, timeout)?;
    let lead = ranks.rank() == 0;
    let file = match crate::config::ConfigFile::load(&scenario)? {
        crate::config::ConfigFile::Scenario(s) => Loaded::Shooting(*s),
        crate::config::ConfigFile::Locomotion(l) => Loaded::Locomotion(*l),
        crate::config::ConfigFile::Curriculum(_) => {
            return Err(Failure::Usage(format!(
                "{}: a curriculum: run it with `engine run`",
                scenario.display()
            )));
        }
    };
    let robot = crate::robot::Robot::load(&robot)?;
    let target = file.target();
    let evaluation = match target {
        Target::Shooting(s) => s.evaluation_trials().is_some(),
        Target::Locomotion(l) => matches!(
            l.spec().protocol,
            crate::config::scenario::Protocol::Evaluation { .. }
        ),
    };
    if evaluation {
        return Err(Failure::Usage(format!(
            "{}: an evaluation scenario (its protocol is Evaluation): train on a training \
             scenario, and play this one with `engine eval`",
            target.name()
        )));
    }
    if let Some(p) = &init_from {
        crate::rl::checkpoint::read(p).map_err(Failure::Usage)?;
    }
    if let Some(n) = envs {
        // As many environments as the buffer holds steps of, and a rollout fills a minibatch.
        let ppo = &target.training().ppo;
        ppo.check(n)
            .map_err(|why| Failure::Usage(format!("--envs {n}: {why}")))?;
    }
    if let Some(n) = steps
        && lead
    {
        note_rounding(target, n, envs, ranks.count());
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
        PathBuf::from("runs").join(target.name())
    } else {
        out
    };
    crate::interrupt::Stop::ctrl_c();
    let mut progress = Counted {
        console: crate::train::Console::new(),
        total: 0,
    };
    let done = crate::train::run_ranked(target, &robot, &o, &start, &out, &mut progress, ranks);
    let done = done.map_err(|e| session.failed(Failure::from(e)))?;
    if !lead {
        return Ok(ExitCode::SUCCESS);
    }
    if done.updates < progress.total {
        // Only a stop ends training before its updates: Ctrl-C, at a checkpoint.
        return Err(Failure::Interrupted(format!(
            "interrupted after update {} of {}; the run resumes with --resume {}",
            done.updates,
            progress.total,
            out.display()
        )));
    }
    writeln!(
        io::stdout(),
        "trained {} updates; checkpoint {}, log {}",
        done.updates,
        done.checkpoint.display(),
        done.log.display()
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The MPI session of a rank launched by `mpiexec`, held until the run ends.
#[derive(Default)]
struct Session {
    #[cfg(feature = "mpi")]
    mpi: Option<crate::rl::mpi::MpiSession>,
}

impl Session {
    /// A failed rank's error: under MPI, printed before the whole job is aborted (the other
    /// ranks would wait for this one); otherwise returned.
    fn failed(&self, f: Failure) -> Failure {
        #[cfg(feature = "mpi")]
        if let Some(s) = &self.mpi {
            eprintln!("error: {f}; aborting every rank");
            s.abort(1);
        }
        f
    }
}

/// The ranks of this run: `--virtual-ranks K`, this process's place under an MPI launcher, or
/// one.
fn ranks(
    virtual_ranks: Option<usize>,
    timeout: std::time::Duration,
) -> Result<(crate::train::Ranks, Session), Failure> {
    use crate::train::Ranks;
    let launched = crate::rl::collective::launched_size();
    if let (Some(k), Some(n)) = (virtual_ranks, launched)
        && n > 1
    {
        return Err(Failure::Usage(format!(
            "--virtual-ranks {k} under an MPI launcher of {n} processes: use one or the other"
        )));
    }
    if let Some(k) = virtual_ranks {
        let ranks = match k {
            1 => Ranks::One,
            k => Ranks::Virtual(k, timeout),
        };
        return Ok((ranks, Session::default()));
    }
    match launched {
        Some(n) if n > 1 => launched_ranks(n, timeout),
        _ => Ok((Ranks::One, Session::default())),
    }
}

#[cfg(feature = "mpi")]
fn launched_ranks(
    _n: usize,
    timeout: std::time::Duration,
) -> Result<(crate::train::Ranks, Session), Failure> {
    let mpi = crate::rl::mpi::MpiSession::init().map_err(Failure::Usage)?;
    let comm = mpi.ranks(timeout);
    let session = Session { mpi: Some(mpi) };
    Ok((crate::train::Ranks::Process(Box::new(comm)), session))
}

#[cfg(not(feature = "mpi"))]
fn launched_ranks(
    n: usize,
    _timeout: std::time::Duration,
) -> Result<(crate::train::Ranks, Session), Failure> {
    Err(Failure::Usage(format!(
        "started by an MPI launcher as one of {n} processes, but this engine was built without \
         MPI: rebuild with `cargo build --release --features mpi` (or train in one process with \
         --virtual-ranks {n})"
    )))
}

/// Training runs whole updates: says so on standard error when `--steps n` is rounded up.
fn note_rounding(target: Target<'_>, n: u64, envs: Option<usize>, ranks: usize) {
    let t = target.training();
    let envs = envs.unwrap_or(t.envs).max(1);
    let per = (t.ppo.rollout_len(envs) * envs * ranks) as u64;
    if n % per != 0 {
        eprintln!(
            "note: --steps {n} is rounded up to {} updates of {per} experiences \
             ({} steps; buffer_size {} over {envs} environments, {ranks} rank(s))",
            n.div_ceil(per),
            n.div_ceil(per) * per,
            t.ppo.buffer_size
        );
    }
}

/// The file `engine train` was given.
enum Loaded {
    Shooting(Scenario),
    Locomotion(crate::config::locomotion::Locomotion),
}

impl Loaded {
    fn target(&self) -> Target<'_> {
        match self {
            Loaded::Shooting(s) => Target::Shooting(s),
            Loaded::Locomotion(l) => Target::Locomotion(l),
        }
    }
}

/// The console's progress, keeping the run's number of updates, so that a run Ctrl-C stopped at
/// a checkpoint is told from a finished one.
struct Counted {
    console: crate::train::Console,
    total: u64,
}

impl Progress for Counted {
    fn start(&mut self, done: u64, total: u64, steps: u64) {
        self.total = total;
        self.console.start(done, total, steps);
    }

    fn update(&mut self, row: &UpdateRow, total: u64) {
        self.console.update(row, total);
    }

    fn finish(&mut self) {
        self.console.finish();
    }

    fn note(&mut self, text: &str) {
        self.console.note(text);
    }

    fn should_stop(&self) -> bool {
        self.console.should_stop()
    }
}
