//! The learner: PPO (CleanRL's order, ML-Agents' semantics) over a burn actor-critic, with
//! running observation normalisation, GAE, checkpoints that resume exactly and training logs.
//!
//! - [`config`]: hyper-parameters in RON, paper Table III by default;
//! - [`net`]: the Gaussian policy and the value network;
//! - [`normalizer`], [`gae`], [`loss`]: the pieces the update is made of;
//! - [`vec_task`]: the interface the learner trains on; [`workers`]: the shooting task behind it,
//!   its environments stepped on worker threads;
//! - [`toy`]: a small built-in task with a known solvable return;
//! - [`policy`]: a trained policy for acting, and the policy edge where its output becomes the
//!   applied action;
//! - [`ppo`]: rollouts and updates; [`checkpoint`]: saving and resuming;
//! - [`collective`]: the exchanges of a data-parallel run's ranks (threads of one process, or MPI
//!   processes with the `mpi` feature, in `mpi`).

pub mod checkpoint;
pub mod collective;
pub mod config;
pub mod gae;
pub mod loss;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod net;
pub mod normalizer;
pub mod policy;
pub mod ppo;
pub mod toy;
pub mod vec_task;
pub mod workers;
