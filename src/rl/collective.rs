//! What the ranks of a data-parallel run say to one another: one all-gather of bytes, in rank
//! order, with a deadline.
//!
//! Data-parallel PPO (DD-PPO's scheme, [`super::ppo`]) needs every rank to see what every other
//! rank measured: the observation and return statistics of each rollout, the gradients of each
//! minibatch, the episodes that ended. Every such exchange here is an all-gather, and every rank
//! then combines the parts **in rank order** with the same arithmetic, so all ranks hold the same
//! bits afterwards (a summing all-reduce is not bit-equal to a sum in rank order, so none is
//! used). Three implementations:
//! - [`Solo`]: one rank, nothing to exchange (every run that is not data-parallel);
//! - [`virtual_ranks`]: K ranks as threads of one process, exchanging through memory
//!   (`engine train --virtual-ranks K`);
//! - `super::mpi::MpiRanks` (cargo feature `mpi`): K processes under `mpiexec`.
//!
//! Since the arithmetic is the same, a run over `mpiexec -n K` and one over `--virtual-ranks K`
//! write the same log rows and the same networks, bit for bit.
//!
//! A rank that stops answering does not hang the others: every exchange has a deadline, and a
//! rank whose peer has gone (a thread that returned early) learns so at once.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// The default deadline of one exchange: long enough for the slowest rank's rollout and, on rank
/// 0, a periodic evaluation between two exchanges.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(900);

/// The ranks of a run, as one rank sees them.
pub trait Collective {
    /// This rank, from 0.
    fn rank(&self) -> usize;
    /// Ranks in all.
    fn size(&self) -> usize;
    /// Every rank's `data`, in rank order (this rank's own included); `Err` names the rank that
    /// did not answer in time or has gone.
    fn all_gather(&mut self, data: &[u8]) -> Result<Vec<Vec<u8>>, String>;
}

/// The processes an MPI launcher (MPICH's Hydra or Slurm's PMI, Open MPI's, PMIx's) started
/// this one among, from the environment variables they set; `None` when none did.
pub fn launched_size() -> Option<usize> {
    ["PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE"]
        .iter()
        .find_map(|k| std::env::var(k).ok()?.parse().ok())
}

/// A rank that keeps the wall-clock seconds its exchanges took (the log's `exchange_s`).
pub struct Timed {
    inner: Box<dyn Collective>,
    /// Seconds spent in exchanges since the last [`Timed::take_seconds`].
    seconds: f64,
}

impl Timed {
    /// `inner`, timed.
    pub fn new(inner: Box<dyn Collective>) -> Timed {
        Timed {
            inner,
            seconds: 0.0,
        }
    }

    /// The seconds spent in exchanges since the last call.
    pub fn take_seconds(&mut self) -> f64 {
        std::mem::take(&mut self.seconds)
    }
}

impl Collective for Timed {
    fn rank(&self) -> usize {
        self.inner.rank()
    }

    fn size(&self) -> usize {
        self.inner.size()
    }

    fn all_gather(&mut self, data: &[u8]) -> Result<Vec<Vec<u8>>, String> {
        let clock = Instant::now();
        let out = self.inner.all_gather(data);
        self.seconds += clock.elapsed().as_secs_f64();
        out
    }
}

/// The one rank of a run that is not data-parallel.
#[derive(Clone, Copy, Debug, Default)]
pub struct Solo;

impl Collective for Solo {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn all_gather(&mut self, data: &[u8]) -> Result<Vec<Vec<u8>>, String> {
        Ok(vec![data.to_vec()])
    }
}

/// The exchange the ranks of one process share.
struct Board {
    /// This round's parts, by rank.
    parts: Vec<Option<Vec<u8>>>,
    /// The last finished round's parts.
    done: Arc<Vec<Vec<u8>>>,
    /// Rounds finished.
    round: u64,
    /// Ranks whose handle was dropped (their thread returned).
    gone: Vec<bool>,
}

/// One rank of [`virtual_ranks`].
pub struct VirtualRank {
    rank: usize,
    size: usize,
    timeout: Duration,
    shared: Arc<(Mutex<Board>, Condvar)>,
}

/// `size` ranks that exchange through memory, one handle per rank (move each to its thread);
/// an exchange waits at most `timeout` for the others.
pub fn virtual_ranks(size: usize, timeout: Duration) -> Vec<VirtualRank> {
    let board = Board {
        parts: vec![None; size],
        done: Arc::new(Vec::new()),
        round: 0,
        gone: vec![false; size],
    };
    let shared = Arc::new((Mutex::new(board), Condvar::new()));
    (0..size)
        .map(|rank| VirtualRank {
            rank,
            size,
            timeout,
            shared: Arc::clone(&shared),
        })
        .collect()
}

impl Collective for VirtualRank {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_gather(&mut self, data: &[u8]) -> Result<Vec<Vec<u8>>, String> {
        let (lock, ready) = &*self.shared;
        let mut board = lock.lock().unwrap_or_else(|e| e.into_inner());
        let round = board.round;
        board.parts[self.rank] = Some(data.to_vec());
        if board.parts.iter().all(Option::is_some) {
            let parts = board.parts.iter_mut().map(|p| p.take().unwrap_or_default());
            board.done = Arc::new(parts.collect());
            board.round += 1;
            ready.notify_all();
            return Ok(board.done.to_vec());
        }
        let deadline = Instant::now() + self.timeout;
        loop {
            if board.round > round {
                return Ok(board.done.to_vec());
            }
            let missing: Vec<usize> = (0..self.size)
                .filter(|&r| board.parts[r].is_none())
                .collect();
            if let Some(r) = missing.iter().find(|&&r| board.gone[r]) {
                return Err(format!(
                    "rank {}: rank {r} of {} has stopped (see its error)",
                    self.rank, self.size
                ));
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(stalled(self.rank, self.size, &missing, self.timeout));
            }
            board = ready
                .wait_timeout(board, deadline - now)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }
}

impl Drop for VirtualRank {
    fn drop(&mut self) {
        let (lock, ready) = &*self.shared;
        let mut board = lock.lock().unwrap_or_else(|e| e.into_inner());
        board.gone[self.rank] = true;
        ready.notify_all();
    }
}

/// The error of a rank whose exchange found `missing` silent for `timeout`.
pub fn stalled(rank: usize, size: usize, missing: &[usize], timeout: Duration) -> String {
    let who = if missing.is_empty() {
        "another rank".to_owned()
    } else {
        format!("rank(s) {missing:?}")
    };
    format!(
        "rank {rank} of {size}: {who} did not answer within {} s (stalled or dead); stopping \
         rather than waiting forever (--rank-timeout-s sets the deadline)",
        timeout.as_secs_f64()
    )
}

/// Little-endian bytes of `xs`.
pub fn f32_bytes(xs: &[f32]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The `f32`s of [`f32_bytes`].
pub fn bytes_f32(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Little-endian bytes of `xs`.
pub fn f64_bytes(xs: &[f64]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The `f64`s of [`f64_bytes`].
pub fn bytes_f64(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(std::array::from_fn(|k| c[k])))
        .collect()
}

/// Every rank's `xs`, in rank order.
pub fn gather_f64(c: &mut dyn Collective, xs: &[f64]) -> Result<Vec<Vec<f64>>, String> {
    Ok(c.all_gather(&f64_bytes(xs))?
        .iter()
        .map(|b| bytes_f64(b))
        .collect())
}

/// Every rank's `xs`, in rank order.
pub fn gather_f32(c: &mut dyn Collective, xs: &[f32]) -> Result<Vec<Vec<f32>>, String> {
    Ok(c.all_gather(&f32_bytes(xs))?
        .iter()
        .map(|b| bytes_f32(b))
        .collect())
}

/// Whether any rank says `yes`.
pub fn any(c: &mut dyn Collective, yes: bool) -> Result<bool, String> {
    Ok(c.all_gather(&[u8::from(yes)])?.iter().any(|b| b == &[1]))
}

/// Every rank's outcome of the same step: `Ok` where all succeeded, else the first failing
/// rank's error (so that no rank goes on alone into an exchange the others never reach).
pub fn agree(c: &mut dyn Collective, outcome: Result<(), String>) -> Result<(), String> {
    if c.size() == 1 {
        return outcome;
    }
    let mine = match &outcome {
        Ok(()) => Vec::new(),
        Err(e) => format!("rank {}: {e}", c.rank()).into_bytes(),
    };
    let all = c.all_gather(&mine)?;
    outcome?;
    match all.iter().find(|m| !m.is_empty()) {
        Some(m) => Err(String::from_utf8_lossy(m).into_owned()),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virtual_ranks_gather_in_rank_order_round_after_round() {
        let handles = virtual_ranks(3, Duration::from_secs(10));
        let results: Vec<Vec<Vec<Vec<u8>>>> = std::thread::scope(|s| {
            let threads: Vec<_> = handles
                .into_iter()
                .map(|mut h| {
                    s.spawn(move || {
                        (0..50u8)
                            .map(|round| {
                                // Parts of different lengths, rank after rank.
                                let part = vec![round; h.rank() + 1];
                                h.all_gather(&part).expect("gathers")
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            threads
                .into_iter()
                .map(|t| t.join().expect("joins"))
                .collect()
        });
        for rank in &results {
            for (round, parts) in rank.iter().enumerate() {
                let want: Vec<Vec<u8>> = (0..3).map(|r| vec![round as u8; r + 1]).collect();
                assert_eq!(parts, &want);
            }
        }
    }

    #[test]
    fn a_silent_rank_times_out_and_a_gone_rank_is_named_at_once() {
        let mut handles = virtual_ranks(2, Duration::from_millis(200));
        let other = handles.pop().expect("rank 1");
        let mut first = handles.pop().expect("rank 0");
        let clock = Instant::now();
        let e = first.all_gather(&[1]).expect_err("rank 1 never answers");
        assert!(clock.elapsed() >= Duration::from_millis(200));
        assert!(
            e.contains("rank 0 of 2") && e.contains("[1]") && e.contains("0.2 s"),
            "{e}"
        );
        drop(other);
        let clock = Instant::now();
        let e = first.all_gather(&[1]).expect_err("rank 1 has gone");
        assert!(clock.elapsed() < Duration::from_millis(150), "at once");
        assert!(e.contains("rank 1 of 2 has stopped"), "{e}");
    }

    #[test]
    fn agree_passes_a_failure_to_every_rank() {
        let handles = virtual_ranks(2, Duration::from_secs(10));
        let out: Vec<Result<(), String>> = std::thread::scope(|s| {
            let t: Vec<_> = handles
                .into_iter()
                .map(|mut h| {
                    s.spawn(move || {
                        let mine = if h.rank() == 1 {
                            Err("no checkpoint".to_owned())
                        } else {
                            Ok(())
                        };
                        agree(&mut h, mine)
                    })
                })
                .collect();
            t.into_iter().map(|t| t.join().expect("joins")).collect()
        });
        assert_eq!(out[0], Err("rank 1: no checkpoint".to_owned()));
        assert_eq!(out[1], Err("no checkpoint".to_owned()));
    }

    #[test]
    fn numbers_travel_exactly() {
        let xs = [1.5f32, -0.0, f32::MIN_POSITIVE, 3.0e38];
        assert_eq!(
            bytes_f32(&f32_bytes(&xs))
                .iter()
                .map(|x| x.to_bits())
                .collect::<Vec<_>>(),
            xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let ys = [0.1f64, -2.0e-300, 7.0];
        assert_eq!(bytes_f64(&f64_bytes(&ys)), ys);
    }
}
