//! `engine bench env`: environment-steps per second of [`crate::task::env::VecEnv`] driven by the
//! gait-only controller (observations, phases and rewards included), and the share of that time
//! spent inside the physics world's steps.

use std::time::Instant;

use crate::rng;
use crate::robot::Robot;
use crate::sim::SimParams;

/// What `engine bench env` measured.
#[derive(Clone, Debug)]
pub struct EnvFigure {
    /// Environments.
    pub envs: usize,
    /// Physics env-steps per second through `VecEnv`.
    pub steps_per_s: f64,
    /// Share of the wall time spent inside physics steps.
    pub physics_share: f64,
}

/// Measures `VecEnv` with `envs` environments over `seconds` of simulated time.
pub fn measure_env(
    scenario: &crate::config::Scenario,
    robot: &Robot,
    envs: usize,
    seconds: f32,
) -> Result<EnvFigure, crate::sampling::SampleError> {
    use crate::task::env::VecEnv;
    let spec = scenario.spec();
    let params = SimParams::from_scenario(spec);
    let period = spec.task.actions.decision_period.get();
    let decisions = (seconds / (params.dt * period as f32)).round().max(1.0) as usize;
    let mut r = rng::stream(1, rng::BALL_STREAM);
    let mut env = VecEnv::new(scenario, robot, envs, &mut r)?;
    // The prior alone: zero actions of the scenario's layout.
    let actions = vec![vec![0.0; env.act_len()]; envs];
    let start = Instant::now();
    for _ in 0..decisions {
        env.step(&actions, &mut r)?;
    }
    let env_wall = start.elapsed().as_secs_f64();
    let steps = (decisions * period * envs) as f64;
    Ok(EnvFigure {
        envs,
        steps_per_s: steps / env_wall,
        physics_share: env.physics_wall_seconds() / env_wall,
    })
}
