//! `engine bench physics`: environment-steps per second of the physics world.
//!
//! One environment-step is one physics step (`dt`) of one environment. Two loads: the robot held
//! at its nominal pose (ankle gain raised to 300 N·m/rad so that it stands; see docs/guide/robot-and-physics.md), and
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
