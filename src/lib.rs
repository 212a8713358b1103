//! A headless, config-driven scenario and curriculum engine for learning humanoid soccer
//! shooting: a simulated Unitree R1 learns, by reinforcement learning, to walk to a ball anywhere
//! on the field, line up behind it and shoot it into the goal, and the training pipeline itself
//! (which ball positions to train on, when, and how results are judged) is written in RON.
//!
//! This crate holds the foundation: the scenario and curriculum languages ([`config`]), the ball
//! distribution algebra ([`sampling`]), spatial partitions ([`partition`]), the reward-term
//! vocabulary ([`reward`]), seeded random streams ([`rng`]) and the `engine` command ([`cli`]).

pub mod baseline;
pub mod bench;
pub mod cli;
pub mod config;
pub mod control;
pub mod diagnose;
pub mod error;
pub mod eval;
pub mod export;
pub mod geometry;
pub mod interrupt;
pub mod partition;
pub mod pipeline;
pub mod replay;
pub mod report;
pub mod reward;
pub mod rl;
pub mod rng;
pub mod robot;
pub mod sampling;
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
