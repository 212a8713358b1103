//! Measuring the engine's speed and robustness, one file per `engine bench` benchmark; the
//! command line ([`crate::cli`]) only parses the flags and prints what these return.
//!
//! - [`physics`]: environment-steps per second of the physics world, standing and driven;
//! - [`env`]: environment-steps per second of the shooting environment, and the physics' share;
//! - [`soak`]: random actions through the learner's task interface, counting non-finite values;
//! - [`ppo`]: the learner's gradient step and inference, and one full training update;
//! - [`kick`]: a controller's shot on its own: ball speed, direction, goals, falls after it;
//! - [`walk`]: a walking skill on random commands: tracking errors, distance and falls;
//! - [`train`]: the real training loop for some seconds: decisions/s and where the wall goes.

pub mod env;
pub mod kick;
pub mod physics;
pub mod ppo;
pub mod soak;
pub mod train;
pub mod walk;
