//! The learner: PPO (CleanRL's order, ML-Agents' semantics) over a burn actor-critic, with
//! running observation normalisation, GAE, checkpoints that resume exactly and training logs.
//!
//! - [`config`]: hyper-parameters in RON, paper Table III by default;
//! - [`net`]: the Gaussian policy and the value network;
//! - [`normalizer`], [`gae`], [`loss`]: the pieces the update is made of;
//! - [`task`]: the interface the learner trains on, and the shooting task behind it;
//! - [`toy`]: a small built-in task with a known solvable return;
//! - [`ppo`]: rollouts and updates; [`checkpoint`]: saving and resuming.

pub mod checkpoint;
pub mod config;
pub mod gae;
pub mod loss;
pub mod net;
pub mod normalizer;
pub mod ppo;
pub mod task;
pub mod toy;
