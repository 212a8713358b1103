//! Data-parallel training runs ([`crate::rl::ppo::ranks`] has the arithmetic): K ranks, each
//! with the scenario's `envs` environments, one set of networks.
//!
//! - `engine train ... --virtual-ranks K`: the K ranks are threads of this process
//!   ([`virtual_run`]), each with its own environments and worker threads;
//! - `mpiexec -n K engine train ...` (cargo feature `mpi`): each MPI process is one rank.
//!
//! Both run the same arithmetic, so their logs and networks are the same bits. Rank 0 holds the
//! run folder, writes the log, the checkpoints (with every rank's streams) and the record, and
//! plays the periodic evaluation; the other ranks write nothing. A resume needs the same K.
//! `--steps` counts every rank's steps: K ranks make K times fewer updates.

use std::time::Duration;

use super::{Outcome, Progress, RunParts, Silent, Target, train_rank};
use crate::rl::collective::{Collective, virtual_ranks};
use crate::rl::ppo::TrainSpec;
use crate::rl::workers::ShootingTask;

/// The ranks of a training run.
pub enum Ranks {
    /// One rank: an ordinary run.
    One,
    /// K ranks as threads of this process, and the deadline of each exchange.
    Virtual(usize, Duration),
    /// This process as one rank of several (an MPI process).
    Process(Box<dyn Collective>),
}

impl Ranks {
    /// This process's rank (0 where it plays them all).
    pub fn rank(&self) -> usize {
        match self {
            Ranks::Process(c) => c.rank(),
            _ => 0,
        }
    }

    /// Ranks in all.
    pub fn count(&self) -> usize {
        match self {
            Ranks::One => 1,
            Ranks::Virtual(k, _) => *k,
            Ranks::Process(c) => c.size(),
        }
    }
}

/// The variable that makes one rank stall before its first exchange, `RANK:SECONDS` (how the
/// tests check the deadline of a stalled rank, deterministically).
pub const STALL_VARIABLE: &str = "ENGINE_TEST_STALL_RANK";

/// Sleeps here when [`STALL_VARIABLE`] names `rank`.
pub(super) fn injected_stall(rank: usize) {
    let Ok(text) = std::env::var(STALL_VARIABLE) else {
        return;
    };
    if let Some((r, s)) = text.split_once(':')
        && r.parse() == Ok(rank)
        && let Ok(seconds) = s.parse::<f64>()
    {
        std::thread::sleep(Duration::from_secs_f64(seconds));
    }
}

/// Error messages that only say another rank stopped: the rank that stopped says why.
fn echoes_another(e: &str) -> bool {
    e.contains("has stopped (see its error)")
}

/// Runs `k` ranks as threads (rank 0 on this one, reporting to `progress`), each over its own
/// task from `task`; the first real error of any rank, else rank 0's outcome.
pub(super) fn virtual_run(
    k: usize,
    timeout: Duration,
    target: Target<'_>,
    spec: TrainSpec,
    task: &(dyn Fn() -> Result<ShootingTask, String> + Sync),
    parts: &RunParts<'_>,
    progress: &mut dyn Progress,
) -> Result<Outcome, String> {
    let mut handles = virtual_ranks(k, timeout).into_iter();
    let first = handles.next().ok_or("--virtual-ranks: at least one rank")?;
    let quiet = RunParts {
        periodic: None,
        ..*parts
    };
    std::thread::scope(|s| {
        let mut others = Vec::new();
        for (r, h) in handles.enumerate() {
            let spec = spec.clone();
            let spawned = std::thread::Builder::new()
                .name(format!("rank {}", r + 1))
                .stack_size(16 << 20)
                .spawn_scoped(s, move || {
                    let own = task()?;
                    train_rank(target, spec, own, Box::new(h), &quiet, &mut Silent)
                })
                .map_err(|e| format!("cannot start rank {}: {e}", r + 1))?;
            others.push(spawned);
        }
        let lead =
            task().and_then(|own| train_rank(target, spec, own, Box::new(first), parts, progress));
        let rest: Vec<Result<Outcome, String>> = others
            .into_iter()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|_| Err("a rank's thread panicked".to_owned()))
            })
            .collect();
        let errors = std::iter::once(&lead)
            .chain(&rest)
            .filter_map(|r| r.as_ref().err());
        let mut errors: Vec<&String> = errors.collect();
        errors.sort_by_key(|e| echoes_another(e));
        match errors.first() {
            Some(e) => Err((*e).clone()),
            None => lead,
        }
    })
}
