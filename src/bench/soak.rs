//! `engine bench soak`: random actions through the learner's own task interface, counting every
//! non-finite value the learner would be handed.

use std::time::Instant;

use rand::RngExt;

use crate::rng;
use crate::robot::Robot;

/// What `engine bench soak` saw: random actions through the learner's own task interface.
#[derive(Clone, Debug, Default)]
pub struct SoakFigure {
    /// Environments.
    pub envs: usize,
    /// Decisions stepped, all environments.
    pub decisions: u64,
    /// Episodes that ended on their own (goal, fall, timeout, failure).
    pub episodes: u64,
    /// Of those, falls.
    pub falls: u64,
    /// Episodes a physics blow-up cut (reset; the learner bootstraps them).
    pub physics_resets: u64,
    /// Non-finite values the learner would have been handed: observations, rewards, final
    /// observations of ended episodes.
    pub bad_observations: u64,
    /// Non-finite rewards.
    pub bad_rewards: u64,
    /// Non-finite values in final observations.
    pub bad_final_observations: u64,
    /// Wall-clock seconds.
    pub wall_s: f64,
}

/// Steps `envs` environments of `scenario` over `threads` shards (the learner's
/// [`crate::rl::workers::ShootingTask`]) with actions drawn uniformly from [-1, 1] (seeded) for at
/// least `decisions` decisions in all, and counts every non-finite value it hands on.
pub fn soak(
    scenario: &crate::config::Scenario,
    robot: &Robot,
    envs: usize,
    threads: usize,
    decisions: u64,
    seed: u64,
) -> Result<SoakFigure, String> {
    use crate::rl::vec_task::VecTask;
    use crate::rl::workers::ShootingTask;
    let mut task = ShootingTask::new(scenario, robot, envs, threads)?;
    let mut rngs = crate::rl::ppo::env_rngs(seed, envs);
    let mut draw = rng::stream(seed, "soak_actions");
    task.reset_all(&mut rngs)?;
    let mut actions = vec![0.0f32; envs * task.act_dim()];
    let bad = |v: &[f32]| v.iter().filter(|x| !x.is_finite()).count() as u64;
    let mut f = SoakFigure {
        envs,
        bad_observations: bad(task.observations()),
        ..SoakFigure::default()
    };
    let start = Instant::now();
    while f.decisions < decisions {
        actions
            .iter_mut()
            .for_each(|a| *a = draw.random_range(-1.0..=1.0));
        task.step(&actions, &mut rngs)?;
        f.decisions += envs as u64;
        f.bad_observations += bad(task.observations());
        f.bad_rewards += bad(task.rewards());
        for i in 0..envs {
            if let Some(end) = &task.ends()[i] {
                f.bad_final_observations += bad(task.final_observation(i));
                if end.stats.physics_reset {
                    f.physics_resets += 1;
                } else {
                    f.episodes += 1;
                    f.falls += u64::from(end.stats.fell);
                }
            }
        }
    }
    f.wall_s = start.elapsed().as_secs_f64();
    Ok(f)
}
