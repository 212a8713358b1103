//! The ranks of a data-parallel run as MPI processes (`mpiexec -n K engine train ...`; cargo
//! feature `mpi`).
//!
//! Every exchange is a non-blocking all-gather (`MPI_Iallgather` of the parts' lengths, then
//! `MPI_Iallgatherv` of the parts), polled until it completes or its deadline passes. A rank
//! that misses the deadline prints which exchange stalled and aborts the whole job
//! (`MPI_Abort`): a collective cannot be cancelled, and no rank is left waiting forever. A rank
//! that fails aborts the job too (`engine train` does, after printing its error), and a rank
//! that dies is ended by `mpiexec`, which stops the others.

use std::time::{Duration, Instant};

use mpi::Count;
use mpi::datatype::PartitionMut;
use mpi::environment::Universe;
use mpi::request::{Request, Scope};
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives};

use super::collective::{Collective, stalled};

/// MPI, initialised while this lives (dropping it finalises MPI).
pub struct MpiSession {
    universe: Universe,
}

impl MpiSession {
    /// Initialises MPI (only the calling thread makes MPI calls; the engine's other threads
    /// step environments and compute gradients).
    pub fn init() -> Result<MpiSession, String> {
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .ok_or("MPI is already initialised in this process")?;
        Ok(MpiSession { universe })
    }

    /// This process's rank among `MPI_COMM_WORLD`'s, each exchange waiting at most `timeout`.
    pub fn ranks(&self, timeout: Duration) -> MpiRanks {
        MpiRanks {
            world: self.universe.world(),
            timeout,
            exchanges: 0,
        }
    }

    /// Ends every rank of the job at once (a rank that failed: the others would wait for it),
    /// after the launcher has had time to forward what this rank printed ([`abort_job`]).
    pub fn abort(&self, code: i32) -> ! {
        abort_job(&self.universe.world(), code)
    }
}

/// How long a rank that aborts the job waits first, so that the launcher forwards the error it
/// has just printed: `MPI_Abort` makes Hydra kill every process at once, and output still in a
/// rank's pipe is lost with it (seen on a loaded 2-core machine: the stall's message missing).
const ABORT_GRACE: Duration = Duration::from_secs(1);

/// Aborts every rank of `world` with `code`, [`ABORT_GRACE`] after flushing this rank's output.
fn abort_job(world: &SimpleCommunicator, code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    std::thread::sleep(ABORT_GRACE);
    world.abort(code)
}

/// This process's rank among `MPI_COMM_WORLD`'s.
pub struct MpiRanks {
    world: SimpleCommunicator,
    timeout: Duration,
    /// Exchanges so far (named in a stall's message).
    exchanges: u64,
}

impl MpiRanks {
    /// Waits for `req` to complete; past the deadline, says which exchange stalled and aborts
    /// every rank.
    fn finish<'a, D: ?Sized, S: Scope<'a>>(
        &self,
        started: Instant,
        what: &str,
        mut req: Request<'a, D, S>,
    ) {
        loop {
            match req.test() {
                Ok(_) => return,
                Err(pending) => req = pending,
            }
            if started.elapsed() > self.timeout {
                eprintln!(
                    "error: {} (exchange {}, {what}); aborting every rank",
                    stalled(self.rank(), self.size(), &[], self.timeout),
                    self.exchanges
                );
                abort_job(&self.world, 3);
            }
            std::thread::sleep(Duration::from_micros(20));
        }
    }
}

impl Collective for MpiRanks {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn all_gather(&mut self, data: &[u8]) -> Result<Vec<Vec<u8>>, String> {
        self.exchanges += 1;
        let started = Instant::now();
        let size = self.size();
        let mine = [Count::try_from(data.len()).map_err(|_| "a part over 2 GiB")?];
        let mut counts: Vec<Count> = vec![0; size];
        mpi::request::scope(|scope| {
            let req = self
                .world
                .immediate_all_gather_into(scope, &mine[..], &mut counts[..]);
            self.finish(started, "the parts' lengths", req);
        });
        let displs: Vec<Count> = counts
            .iter()
            .scan(0, |at, &c| {
                let here = *at;
                *at += c;
                Some(here)
            })
            .collect();
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total];
        {
            let mut partition = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            mpi::request::scope(|scope| {
                let req =
                    self.world
                        .immediate_all_gather_varcount_into(scope, data, &mut partition);
                self.finish(started, "the parts", req);
            });
        }
        Ok(displs
            .iter()
            .zip(&counts)
            .map(|(&at, &n)| buf[at as usize..(at + n) as usize].to_vec())
            .collect())
    }
}
