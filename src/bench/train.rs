//! `engine bench train`: the real training loop of a scenario or a locomotion task (its own
//! `training` settings: networks, PPO, environments, threads) for some seconds of wall clock,
//! without a run folder: decisions per second, and where the wall goes (stepping the
//! environments, of it the physics and the walker and task code, inference, learning).

use crate::rl::ppo::Trainer;
use crate::rl::workers::ShardedTask;
use crate::robot::Robot;
use crate::train::{Overrides, Target};

/// What a timed stretch of training did and where its wall clock went.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct TrainFigure {
    /// Environments and threads.
    pub envs: usize,
    /// Threads stepping them.
    pub threads: usize,
    /// Updates run.
    pub updates: u64,
    /// Decisions (environment steps) taken.
    pub decisions: u64,
    /// Physics steps per decision.
    pub decision_period: usize,
    /// Wall clock of the updates, seconds.
    pub wall_s: f64,
    /// Of it, stepping the environments (the shards' work and the wait for the slowest).
    pub env_s: f64,
    /// Of it, policy and value inference during the rollouts.
    pub inference_s: f64,
    /// Of it, GAE and the gradient steps.
    pub learn_s: f64,
    /// The shards' busy seconds, summed over the shards.
    pub shard_busy_s: f64,
    /// Of them, inside the physics world's steps.
    pub shard_physics_s: f64,
}

impl TrainFigure {
    /// Decisions per second of wall clock.
    pub fn decisions_per_s(&self) -> f64 {
        self.decisions as f64 / self.wall_s.max(1e-9)
    }

    /// The physics' share of the environments' stepping (of the shards' busy time).
    pub fn physics_share_of_stepping(&self) -> f64 {
        self.shard_physics_s / self.shard_busy_s.max(1e-9)
    }
}

/// Trains `target` with its own settings (`envs`, `threads` overriding them; `overlap` turning
/// `ppo.overlap` on) until `seconds` of wall clock have passed (at least one update). With
/// overlap the parts of an update run at the same time (their shares add up to more than the
/// wall), and the rollout the last update collected ahead is not counted.
pub fn train(
    target: Target<'_>,
    robot: &Robot,
    (envs, threads): (Option<usize>, Option<usize>),
    seconds: f64,
    overlap: bool,
) -> Result<TrainFigure, String> {
    let o = Overrides {
        steps: Some(u64::MAX / 4),
        envs,
        threads,
        seed: None,
    };
    let (mut spec, envs, threads) = crate::train::target_settings(target, &o);
    spec.ppo.overlap |= overlap;
    spec.ppo.check(envs)?;
    let (task, period) = match target {
        Target::Shooting(s) => (
            ShardedTask::new(s, robot, envs, threads)?,
            s.spec().task.actions.decision_period.get(),
        ),
        Target::Locomotion(l) => (
            ShardedTask::locomotion(l, robot, envs, threads)?,
            l.spec().actions.decision_period.get(),
        ),
    };
    let mut trainer = Trainer::new(spec, task, &burn::tensor::Device::flex())?;
    let mut f = TrainFigure {
        envs,
        threads,
        decision_period: period,
        ..TrainFigure::default()
    };
    let (busy0, physics0) = trainer.task.shard_seconds();
    let steps0 = trainer.steps;
    while f.updates == 0 || f.wall_s < seconds {
        let row = trainer.update()?;
        f.updates += 1;
        f.wall_s += row.timing.total_s;
        f.env_s += row.timing.env_s;
        f.inference_s += row.timing.inference_s;
        f.learn_s += row.timing.learn_s;
    }
    let (busy, physics) = trainer.task.shard_seconds();
    f.decisions = trainer.steps - steps0;
    f.shard_busy_s = busy - busy0;
    f.shard_physics_s = physics - physics0;
    Ok(f)
}
