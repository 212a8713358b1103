//! A headless, config-driven scenario and curriculum engine for learning humanoid soccer
//! shooting: a simulated Unitree R1 learns, by reinforcement learning, to walk to a ball anywhere
//! on the field, line up behind it and shoot it into the goal, and the training pipeline itself
//! (which ball positions to train on, when, and how results are judged) is written in RON.
//!
//! The modules, from the bottom up:
//!
//! - the files: [`run_folder`] (what a run leaves on disk and its names, atomic writes, bounded
//!   reads, the checkpoint file's framing, one writer per folder);
//! - the languages: [`config`] (scenario and curriculum files, with errors in [`error`]),
//!   [`sampling`] (the ball distribution algebra), [`partition`] (spatial partitions), [`rng`]
//!   (seeded ChaCha streams), [`geometry`];
//! - the world: [`robot`] (the R1 from its URDF), [`sim`] (the rapier physics world, one per
//!   environment), [`walk`] (the hand-written walking skill), [`control`] (the action path's
//!   settings and the paper's Eq. 1-2);
//! - the task: [`task`] (the phase machine, observation, rewards, the action path from policy
//!   output to joint targets, and the vectorised environment), [`baseline`] (the rule-driven
//!   player);
//! - learning and judging: [`rl`] (PPO over burn), [`train`], [`eval`] (sharded by [`shard`]), [`diagnose`],
//!   [`stats`] (Wilson intervals, exact McNemar tests), [`pipeline`] (a curriculum run);
//! - output: [`report`], [`replay`], the drawing both share ([`draw`]), [`export`] (ONNX and its
//!   contract);
//! - the `engine` command: [`cli`], with [`bench`] and [`interrupt`].

pub mod baseline;
pub mod bench;
pub mod cli;
pub mod config;
pub mod control;
pub mod diagnose;
pub mod draw;
pub mod error;
pub mod eval;
pub mod export;
pub mod geometry;
pub mod interrupt;
pub mod locomotion;
pub mod partition;
pub mod pipeline;
pub mod replay;
pub mod report;
pub mod rl;
pub mod rng;
pub mod robot;
pub mod run_folder;
pub mod sampling;
pub mod shard;
pub mod sim;
pub mod stats;
pub mod task;
pub mod train;
pub mod walk;

/// The types most users of the library need.
pub mod prelude {
    pub use crate::config::{ConfigFile, Curriculum, Scenario};
    pub use crate::error::{ConfigError, ErrorKind};
    pub use crate::geometry::Point;
    pub use crate::partition::Partition;
    pub use crate::sampling::{BallSampler, Distribution, Region};
}
