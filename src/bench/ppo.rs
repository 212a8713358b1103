//! `engine bench ppo`: the learner's speed. A PPO gradient step (forward, backward and Adam on a
//! minibatch) of the configured networks, batched inference for the environments, and, with the
//! shooting task, one full training update with its time split into physics, inference and
//! learning.

use std::time::Instant;

use burn::tensor::Device;
use rand::RngExt;

use crate::config::Scenario;
use crate::rl::config::NetConfig;
use crate::rl::ppo::{TrainSpec, Trainer, UpdateRow};
use crate::rl::toy::PointReach;
use crate::rl::vec_task::{EpisodeEnd, VecTask};
use crate::rl::workers::ShootingTask;
use crate::rng;
use crate::robot::Robot;

/// Times of the learner alone.
#[derive(Clone, Debug)]
pub struct LearnerFigures {
    /// Milliseconds per gradient step of one minibatch.
    pub step_ms: f64,
    /// Samples per second of gradient steps.
    pub samples_per_s: f64,
    /// Milliseconds per batched inference (policy and value) for `envs` observations.
    pub inference_ms: f64,
}

/// Measures a gradient step on minibatches of `batch` random samples of `obs` observations and
/// `act` actions, `steps` times after one warm-up, and inference for `envs` rows.
pub fn learner(
    net: &NetConfig,
    obs: usize,
    act: usize,
    batch: usize,
    envs: usize,
    steps: usize,
) -> LearnerFigures {
    let device = Device::flex();
    // A trainer over a stand-in task of the right sizes: only its networks and optimiser are used.
    let mut spec = TrainSpec {
        ppo: Default::default(),
        net: net.clone(),
        seed: 1,
        total_steps: 1,
        checkpoint_every: 1,
    };
    spec.ppo.buffer_size = batch;
    spec.ppo.batch_size = batch;
    let task = Shaped::new(batch, obs, act);
    let mut trainer = Trainer::new(spec, task, &device).expect("bench trainer");
    let mut r = rng::stream(1, "bench");
    let mut col = |n: usize, lo: f32, hi: f32| -> Vec<f32> {
        (0..n).map(|_| r.random_range(lo..hi)).collect()
    };
    let (o, a) = (col(batch * obs, -1.0, 1.0), col(batch * act, -1.0, 1.0));
    let (lp, v) = (col(batch, -20.0, -10.0), col(batch, -1.0, 1.0));
    let (adv, ret) = (col(batch, -1.0, 1.0), col(batch, -1.0, 1.0));
    let idx: Vec<usize> = (0..batch).collect();
    let mut step = || {
        trainer
            .learner(None)
            .minibatch(&idx, &o, &a, &lp, &v, &adv, &ret, obs, act, 3e-4)
            .expect("a single-rank step exchanges nothing");
    };
    step();
    let clock = Instant::now();
    for _ in 0..steps {
        step();
    }
    let step_s = clock.elapsed().as_secs_f64() / steps as f64;
    let policy = trainer.policy();
    let rows: Vec<f32> = o[..envs.min(batch) * obs].to_vec();
    let n = rows.len() / obs;
    policy.forward(&rows, n);
    let reps = 50;
    let clock = Instant::now();
    for _ in 0..reps {
        policy.forward(&rows, n);
    }
    LearnerFigures {
        step_ms: step_s * 1e3,
        samples_per_s: batch as f64 / step_s,
        inference_ms: clock.elapsed().as_secs_f64() * 1e3 / reps as f64,
    }
}

/// One full training update on the shooting task of `scenario` with the networks `net`, `envs`
/// environments and `threads` threads (default: the scenario's); returns its log row (with the
/// time split into environments, inference and learning), the environments and the threads.
pub fn training_update(
    scenario: &Scenario,
    robot: &Robot,
    net: NetConfig,
    envs: usize,
    threads: Option<usize>,
) -> Result<(UpdateRow, usize, usize), String> {
    let o = crate::train::Overrides {
        steps: Some(1),
        envs: Some(envs),
        threads,
        seed: None,
    };
    let (mut spec, envs, threads) = crate::train::settings(scenario, &o);
    spec.net = net;
    let task = ShootingTask::new(scenario, robot, envs, threads)?;
    let mut trainer = Trainer::new(spec, task, &Device::flex())?;
    Ok((trainer.update()?, envs, threads))
}

/// A task of given sizes for the learner bench (the point task's dynamics, resized buffers).
struct Shaped {
    inner: PointReach,
    obs: Vec<f32>,
    dims: (usize, usize),
}

impl Shaped {
    fn new(n: usize, obs: usize, act: usize) -> Shaped {
        let mut rngs = crate::rl::ppo::env_rngs(0, n);
        Shaped {
            inner: PointReach::new(n, &mut rngs),
            obs: vec![0.0; n * obs],
            dims: (obs, act),
        }
    }
}

impl VecTask for Shaped {
    fn envs(&self) -> usize {
        self.inner.envs()
    }
    fn obs_dim(&self) -> usize {
        self.dims.0
    }
    fn act_dim(&self) -> usize {
        self.dims.1
    }
    fn term_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn observations(&self) -> &[f32] {
        &self.obs
    }
    fn reset_all(&mut self, rngs: &mut [rng::ChaCha8Rng]) -> Result<(), String> {
        self.inner.reset_all(rngs)
    }
    fn step(&mut self, _: &[f32], _: &mut [rng::ChaCha8Rng]) -> Result<(), String> {
        Err("the bench task does not step".into())
    }
    fn rewards(&self) -> &[f32] {
        self.inner.rewards()
    }
    fn ends(&self) -> &[Option<EpisodeEnd>] {
        self.inner.ends()
    }
    fn final_observation(&self, _: usize) -> &[f32] {
        &self.obs[..self.dims.0]
    }
}
