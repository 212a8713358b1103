//! `engine bench physics`: environment-steps per second of the physics world.
//!
//! One environment-step is one physics step (`dt`) of one environment. Two loads: the robot held
//! at its nominal pose (ankle gain raised to 300 N·m/rad so that it stands; see the README), and
//! the robot driven by random joint targets (r1.md gains; a fallen robot is reset). With several
//! threads, each thread steps its own world of `envs / threads` environments.

use std::time::Instant;

use bevy::math::Vec3;
use rand::RngExt;

use crate::rng;
use crate::robot::Robot;
use crate::sim::{GoalGeometry, SimParams, SimWorld};

/// One measured figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// "stand" or "random".
    pub load: &'static str,
    /// Environments in all.
    pub envs: usize,
    /// Threads (one world each).
    pub threads: usize,
    /// Environment-steps per second, all threads.
    pub steps_per_s: f64,
    /// Microseconds per read-back of every environment's state (one world).
    pub readback_us: f64,
    /// Share of environments whose base is above 0.5 m at the end (for `stand`: still up).
    pub up_share: f64,
}

/// The load a benchmark world runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Load {
    /// Nominal targets, stiff ankles.
    Stand,
    /// Random targets within ±0.3 rad of nominal, new every 0.1 s.
    Random,
}

fn robot_for(robot: &Robot, load: Load) -> Robot {
    match load {
        Load::Stand => robot.with_ankle_kp(300.0),
        Load::Random => robot.clone(),
    }
}

/// Steps one world of `envs` environments for `seconds` of simulated time; returns (steps,
/// wall seconds, read-back microseconds, environments up at the end).
fn run_world(
    robot: &Robot,
    goal: GoalGeometry,
    params: SimParams,
    envs: usize,
    seconds: f32,
    load: Load,
    seed: u64,
) -> (usize, f64, f64, usize) {
    let mut w = SimWorld::new(&robot_for(robot, load), goal, params, envs);
    let mut r = rng::stream(seed, "bench");
    let nominal: Vec<f32> = robot.nominal.iter().map(|&q| q as f32).collect();
    let mut targets = nominal.clone();
    let steps = (seconds / params.dt).round() as usize;
    let start = Instant::now();
    for i in 0..steps {
        if load == Load::Random && i % 10 == 0 {
            for env in 0..envs {
                for (t, q) in targets.iter_mut().zip(&nominal) {
                    *t = q + 0.3 * (2.0 * r.random::<f32>() - 1.0);
                }
                w.set_targets(env, &targets);
                if w.states.base_height[env] < 0.4 {
                    w.reset(env, (1.0, 0.0), Vec3::ZERO);
                }
            }
        }
        w.step();
    }
    let wall = start.elapsed().as_secs_f64();
    let reads = 200;
    let t = Instant::now();
    for _ in 0..reads {
        w.read_states();
    }
    let readback = t.elapsed().as_secs_f64() * 1e6 / reads as f64;
    let up = w.states.base_height.iter().filter(|&&h| h > 0.5).count();
    (steps * envs, wall, readback, up)
}

/// Measures `load` with `envs` environments over `threads` threads.
pub fn measure(
    robot: &Robot,
    goal: GoalGeometry,
    params: SimParams,
    envs: usize,
    threads: usize,
    seconds: f32,
    load: Load,
) -> Figure {
    let threads = threads.clamp(1, envs.max(1));
    let per = envs.div_ceil(threads);
    let results: Vec<(usize, f64, f64, usize)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let n = per.min(envs - (t * per).min(envs));
                s.spawn(move || run_world(robot, goal, params, n.max(1), seconds, load, t as u64))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("bench thread"))
            .collect()
    });
    let steps: usize = results.iter().map(|r| r.0).sum();
    let wall = results.iter().map(|r| r.1).fold(0.0, f64::max);
    Figure {
        load: if load == Load::Stand {
            "stand"
        } else {
            "random"
        },
        envs,
        threads,
        steps_per_s: steps as f64 / wall,
        readback_us: results[0].2,
        up_share: results.iter().map(|r| r.3).sum::<usize>() as f64 / envs as f64,
    }
}

/// `engine bench env`: environment-steps per second of [`crate::task::env::VecEnv`] driven by the
/// gait-only controller (observations, phases and rewards included), and the share of that time
/// spent inside the physics world's steps.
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
    use crate::rl::task::VecTask;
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
