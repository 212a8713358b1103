//! The locomotion task: the robot walks on velocity commands (forward and lateral speed, yaw
//! rate) on an empty field, pushed at intervals, as declared by a `Locomotion(..)` file
//! ([`crate::config::locomotion`]). [`LocoEnv`] holds N environments; the learner trains on them
//! through [`crate::rl::workers::ShardedTask::locomotion`].

pub mod body;
pub mod env;
pub mod replay;
pub mod skill;
pub mod terms;

pub use body::{SkillBody, SkillPlayer};
pub use env::{LocoEnv, LocoEpisode};
pub use skill::Skill;
