//! The learner's tasks over shards: each shard (a [`VecEnv`] of the shooting task, or a
//! [`LocoEnv`] of the locomotion task) lives on its own worker thread (the Bevy app inside cannot
//! move between threads); [`ShardedTask`] steps them at the same time over channels and is the
//! [`VecTask`] the learner sees.

use std::sync::mpsc;

use super::vec_task::{EpisodeEnd, EpisodeStats, VecTask};
use crate::config::Scenario;
use crate::config::locomotion::{CommandSpec, LocoLayout, Locomotion};
use crate::locomotion::LocoEnv;
use crate::rng::ChaCha8Rng;
use crate::robot::Robot;
use crate::task::env::{EpisodeInfo, VecEnv};
use crate::task::layout::PolicyLayout;
use crate::task::rewards::End;

/// What a shard does for its worker thread: N environments with flat buffers.
pub trait Shard {
    /// Observation values per environment.
    fn obs_len(&self) -> usize;
    /// Action values per environment.
    fn act_len(&self) -> usize;
    /// Applies one action per environment; an environment whose episode ends restarts at once,
    /// drawing from its stream.
    fn step_each(&mut self, actions: &[&[f32]], rngs: &mut [ChaCha8Rng]) -> Result<(), String>;
    /// Starts a new episode everywhere.
    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String>;
    /// Environment `k`'s observation.
    fn observation(&self, k: usize) -> &[f32];
    /// Rewards of the last step.
    fn rewards(&self) -> &[f32];
    /// Environment `k`'s episode end in the last step, once, with its final observation.
    fn take_end(&mut self, k: usize) -> Option<(EpisodeEnd, &[f32])>;
    /// Sets the cell weights of an adaptive ball distribution for the episodes that start next.
    fn set_ball_weights(&mut self, _weights: &[f64]) -> Result<(), String> {
        Err("this task draws no balls".to_owned())
    }
    /// Wall-clock seconds spent inside the physics world's steps so far (measurement only).
    fn physics_seconds(&self) -> f64;
}

impl Shard for VecEnv {
    fn obs_len(&self) -> usize {
        VecEnv::obs_len(self)
    }

    fn act_len(&self) -> usize {
        VecEnv::act_len(self)
    }

    fn step_each(&mut self, actions: &[&[f32]], rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        VecEnv::step_each(self, actions, rngs).map_err(|e| e.to_string())
    }

    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        let r = VecEnv::reset_all(self, rngs).map_err(|e| e.to_string());
        self.infos.iter_mut().for_each(|i| *i = None);
        r
    }

    fn observation(&self, k: usize) -> &[f32] {
        &self.obs[k]
    }

    fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    fn take_end(&mut self, k: usize) -> Option<(EpisodeEnd, &[f32])> {
        let info = self.infos[k].take()?;
        Some((end_of(info), &self.final_obs[k]))
    }

    fn physics_seconds(&self) -> f64 {
        self.physics_wall_seconds()
    }

    fn set_ball_weights(&mut self, weights: &[f64]) -> Result<(), String> {
        VecEnv::set_ball_weights(self, weights).map_err(|e| e.to_string())
    }
}

impl Shard for LocoEnv {
    fn obs_len(&self) -> usize {
        self.layout().observation_len()
    }

    fn act_len(&self) -> usize {
        self.layout().action_len()
    }

    fn step_each(&mut self, actions: &[&[f32]], rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        LocoEnv::step_each(self, actions, rngs);
        Ok(())
    }

    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        LocoEnv::reset_all(self, rngs);
        Ok(())
    }

    fn observation(&self, k: usize) -> &[f32] {
        LocoEnv::observation(self, k)
    }

    fn rewards(&self) -> &[f32] {
        LocoEnv::rewards(self)
    }

    fn physics_seconds(&self) -> f64 {
        self.physics_wall_seconds()
    }

    fn take_end(&mut self, k: usize) -> Option<(EpisodeEnd, &[f32])> {
        let e = self.take_episode(k)?;
        let end = EpisodeEnd {
            // A blow-up is no outcome of the policy's: cut like a timeout.
            terminal: e.fell,
            success: !e.fell && !e.physics_reset,
            term_sums: e.term_sums,
            stats: EpisodeStats {
                decisions: e.decisions,
                fell: e.fell,
                physics_reset: e.physics_reset,
                ..EpisodeStats::default()
            },
        };
        Some((end, self.final_observation(k)))
    }
}

/// What a shard's worker thread is asked to do.
enum Command {
    /// Step with these actions and streams.
    Step(Vec<f32>, Vec<ChaCha8Rng>),
    /// Start new episodes everywhere from these streams, in a fresh world.
    Reset(Vec<ChaCha8Rng>),
    /// Draw the balls of the episodes that start from now on with these cell weights (kept
    /// across resets).
    BallWeights(Vec<f64>),
}

/// A shard's answer: its environments' buffers after the command, and the streams back.
struct Reply {
    /// Seconds the shard spent on the command, and of them in physics steps.
    busy: (f64, f64),
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f32>,
    ends: Vec<Option<EpisodeEnd>>,
    rngs: Vec<ChaCha8Rng>,
    error: Option<String>,
}

/// One shard on its own thread, driven over channels.
struct Worker {
    envs: usize,
    commands: Option<mpsc::Sender<Command>>,
    replies: mpsc::Receiver<Reply>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    /// Starts a thread that builds its shard of `envs` environments with `build` (and again at
    /// every reset).
    fn spawn<S, B>(build: B, envs: usize) -> Result<Worker, String>
    where
        S: Shard,
        B: Fn() -> Result<S, String> + Send + 'static,
    {
        let (cmd_tx, cmd_rx) = mpsc::channel::<Command>();
        let (reply_tx, reply_rx) = mpsc::channel::<Reply>();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), String>>();
        let thread = std::thread::Builder::new()
            .name("task-shard".into())
            .spawn(move || {
                let mut env = match build() {
                    Ok(env) => {
                        let _ = ready_tx.send(Ok(()));
                        env
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let (obs_len, act_len) = (env.obs_len(), env.act_len());
                let mut weights: Option<Vec<f64>> = None;
                for command in cmd_rx {
                    let clock = std::time::Instant::now();
                    let physics_before = env.physics_seconds();
                    let (result, mut rngs) = match command {
                        Command::Step(flat, mut rngs) => {
                            let actions: Vec<&[f32]> = flat.chunks_exact(act_len).collect();
                            (env.step_each(&actions, &mut rngs), rngs)
                        }
                        Command::Reset(mut rngs) => {
                            // A fresh physics world: rapier keeps contact and warm-start state
                            // across a reset, so only a new world makes the episodes after a
                            // checkpoint the same in a resumed run as in the run that went on.
                            let r = build().and_then(|fresh| {
                                env = fresh;
                                if let Some(w) = &weights {
                                    env.set_ball_weights(w)?;
                                }
                                env.reset_all(&mut rngs)
                            });
                            (r, rngs)
                        }
                        Command::BallWeights(w) => {
                            let r = env.set_ball_weights(&w);
                            weights = Some(w);
                            let reply = Reply {
                                busy: (0.0, 0.0),
                                obs: Vec::new(),
                                final_obs: Vec::new(),
                                rewards: Vec::new(),
                                ends: Vec::new(),
                                rngs: Vec::new(),
                                error: r.err(),
                            };
                            if reply_tx.send(reply).is_err() {
                                return;
                            }
                            continue;
                        }
                    };
                    let busy = clock.elapsed().as_secs_f64();
                    // A reset builds a fresh world, whose physics clock starts at 0.
                    let physics = (env.physics_seconds() - physics_before).max(0.0);
                    let mut reply = Reply {
                        busy: (busy, physics.min(busy)),
                        obs: (0..envs)
                            .flat_map(|k| env.observation(k).iter().copied())
                            .collect(),
                        final_obs: vec![0.0; envs * obs_len],
                        rewards: env.rewards().to_vec(),
                        ends: vec![None; envs],
                        rngs: std::mem::take(&mut rngs),
                        error: result.err(),
                    };
                    for k in 0..envs {
                        if let Some((end, fin)) = env.take_end(k) {
                            let row = k * obs_len..(k + 1) * obs_len;
                            reply.final_obs[row].copy_from_slice(fin);
                            reply.ends[k] = Some(end);
                        }
                    }
                    if reply_tx.send(reply).is_err() {
                        return;
                    }
                }
            })
            .map_err(|e| format!("cannot start a shard thread: {e}"))?;
        ready_rx
            .recv()
            .map_err(|_| "a shard thread stopped while starting".to_owned())??;
        Ok(Worker {
            envs,
            commands: Some(cmd_tx),
            replies: reply_rx,
            thread: Some(thread),
        })
    }

    fn send(&self, command: Command) -> Result<(), String> {
        self.commands
            .as_ref()
            .expect("open until drop")
            .send(command)
            .map_err(|_| "a shard thread stopped".to_owned())
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.commands.take(); // closes the channel: the thread's loop ends
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn end_of(info: EpisodeInfo) -> EpisodeEnd {
    let stats = EpisodeStats {
        decisions: info.decisions,
        fell: info.outcome == End::Fall,
        touches: info.touches,
        kick_entries: info.kick_entries() as u32,
        phase_decisions: info.phase_decisions,
        physics_reset: info.physics_reset,
        success: info.outcome == End::Goal,
        ball_start: Some([info.ball_start.x, info.ball_start.y]),
    };
    EpisodeEnd {
        // A blow-up is no outcome of the policy's: cut like a timeout, not a terminal state.
        terminal: info.outcome != End::Timeout && !info.physics_reset,
        success: info.outcome == End::Goal,
        term_sums: info.term_sums,
        stats,
    }
}

/// A task over `threads` shards, each on its own thread, stepped at the same time. Environment
/// `i` draws from `rngs[i]` whatever the sharding, and the physics of one environment does not
/// depend on its slot, so results do not depend on the number of threads.
pub struct ShardedTask {
    workers: Vec<Worker>,
    obs_len: usize,
    act_len: usize,
    layout: Option<PolicyLayout>,
    loco_layout: Option<LocoLayout>,
    loco_commands: Option<CommandSpec>,
    term_names: Vec<String>,
    /// The adaptive ball distribution, where the scenario draws its balls so.
    balls: Option<AdaptiveBalls>,
    /// Seconds the shards were busy and, of them, in physics steps, summed over the shards
    /// (measurement only).
    busy: (f64, f64),
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f32>,
    ends: Vec<Option<EpisodeEnd>>,
}

/// The shooting task as the learner sees it.
pub type ShootingTask = ShardedTask;

/// An adaptive ball distribution's settings, what it has learnt, and its cells.
struct AdaptiveBalls {
    spec: crate::sampling::adaptive::AdaptiveSpec,
    state: crate::sampling::adaptive::AdaptiveState,
    partition: std::sync::Arc<crate::partition::Partition>,
    areas: Vec<f64>,
}

impl AdaptiveBalls {
    /// The scenario's adaptive ball distribution, if it has one.
    fn of(scenario: &Scenario) -> Option<AdaptiveBalls> {
        let crate::sampling::Distribution::Adaptive(spec) = &scenario.spec().ball else {
            return None;
        };
        let (partition, areas) = scenario.sampler().adaptive_cells()?;
        Some(AdaptiveBalls {
            spec: spec.clone(),
            state: crate::sampling::adaptive::AdaptiveState::new(areas.len()),
            partition,
            areas,
        })
    }
}

/// `envs` split into at most `threads` shards of nearly equal size.
fn shard_sizes(envs: usize, threads: usize) -> Vec<usize> {
    let threads = threads.clamp(1, envs.max(1));
    let per = envs.div_ceil(threads);
    let mut sizes = Vec::with_capacity(threads);
    let mut left = envs;
    while left > 0 {
        let n = per.min(left);
        sizes.push(n);
        left -= n;
    }
    sizes
}

impl ShardedTask {
    /// `envs` environments of the shooting `scenario` over `threads` shards.
    pub fn new(
        scenario: &Scenario,
        robot: &Robot,
        envs: usize,
        threads: usize,
    ) -> Result<ShardedTask, String> {
        let mut workers = Vec::new();
        for n in shard_sizes(envs, threads) {
            let (scenario, robot) = (scenario.clone(), robot.clone());
            let build = move || {
                // The first balls are drawn again by the learner's first reset.
                let mut scratch = crate::rng::stream(0, "unused");
                VecEnv::new(&scenario, &robot, n, &mut scratch).map_err(|e| e.to_string())
            };
            workers.push(Worker::spawn(build, n)?);
        }
        let term_names = scenario
            .spec()
            .rewards
            .iter()
            .map(|e| e.name.clone())
            .collect();
        let layout = scenario.policy_layout();
        let (obs_len, act_len) = (layout.observation_len(), layout.action_len());
        let mut t = ShardedTask::of(workers, (obs_len, act_len), Some(layout), None, term_names);
        t.balls = AdaptiveBalls::of(scenario);
        Ok(t)
    }

    /// Sends every shard the ball cell weights `w` and waits for them to take them.
    fn send_ball_weights(&mut self, w: &[f64]) -> Result<(), String> {
        for worker in &self.workers {
            worker.send(Command::BallWeights(w.to_vec()))?;
        }
        let mut error = None;
        for worker in &self.workers {
            let reply = worker
                .replies
                .recv()
                .map_err(|_| "a shard thread stopped".to_owned())?;
            error = error.or(reply.error);
        }
        error.map_or(Ok(()), Err)
    }

    /// `envs` environments of the locomotion task `task` over `threads` shards.
    pub fn locomotion(
        task: &Locomotion,
        robot: &Robot,
        envs: usize,
        threads: usize,
    ) -> Result<ShardedTask, String> {
        let mut workers = Vec::new();
        for n in shard_sizes(envs, threads) {
            let (task, robot) = (task.clone(), robot.clone());
            workers.push(Worker::spawn(
                move || Ok(LocoEnv::new(&task, &robot, n)),
                n,
            )?);
        }
        let term_names = task.spec().rewards.iter().map(|e| e.name.clone()).collect();
        let layout = task.layout();
        let (obs_len, act_len) = (layout.observation_len(), layout.action_len());
        let mut t = ShardedTask::of(workers, (obs_len, act_len), None, Some(layout), term_names);
        t.loco_commands = Some(task.spec().commands.clone());
        Ok(t)
    }

    /// Seconds the shards have been busy stepping, and of them in physics steps, summed over the
    /// shards since the task was built (they run side by side, so the sums can exceed the wall
    /// clock).
    pub fn shard_seconds(&self) -> (f64, f64) {
        self.busy
    }

    fn of(
        workers: Vec<Worker>,
        (obs_len, act_len): (usize, usize),
        layout: Option<PolicyLayout>,
        loco_layout: Option<LocoLayout>,
        term_names: Vec<String>,
    ) -> ShardedTask {
        let envs: usize = workers.iter().map(|w| w.envs).sum();
        ShardedTask {
            workers,
            obs_len,
            act_len,
            layout,
            loco_layout,
            loco_commands: None,
            term_names,
            balls: None,
            busy: (0.0, 0.0),
            obs: vec![0.0; envs * obs_len],
            final_obs: vec![0.0; envs * obs_len],
            rewards: vec![0.0; envs],
            ends: vec![None; envs],
        }
    }

    /// Sends one command per shard (built from the shard's first environment and size), then
    /// gathers the replies in order.
    fn round(
        &mut self,
        rngs: &mut [ChaCha8Rng],
        command: impl Fn(usize, usize, Vec<ChaCha8Rng>) -> Command,
    ) -> Result<(), String> {
        let mut first = 0;
        for w in &self.workers {
            let mine = rngs[first..first + w.envs].to_vec();
            w.send(command(first, w.envs, mine))?;
            first += w.envs;
        }
        let mut first = 0;
        let mut error = None;
        for w in &self.workers {
            let reply = w
                .replies
                .recv()
                .map_err(|_| "a shard thread stopped".to_owned())?;
            let d = self.obs_len;
            let rows = first * d..(first + w.envs) * d;
            self.obs[rows.clone()].copy_from_slice(&reply.obs);
            self.final_obs[rows].copy_from_slice(&reply.final_obs);
            self.rewards[first..first + w.envs].copy_from_slice(&reply.rewards);
            for (e, r) in self.ends[first..first + w.envs].iter_mut().zip(reply.ends) {
                *e = r;
            }
            rngs[first..first + w.envs].clone_from_slice(&reply.rngs);
            self.busy.0 += reply.busy.0;
            self.busy.1 += reply.busy.1;
            error = error.or(reply.error);
            first += w.envs;
        }
        error.map_or(Ok(()), Err)
    }
}

impl VecTask for ShardedTask {
    fn envs(&self) -> usize {
        self.rewards.len()
    }

    fn obs_dim(&self) -> usize {
        self.obs_len
    }

    fn act_dim(&self) -> usize {
        self.act_len
    }

    fn term_names(&self) -> Vec<String> {
        self.term_names.clone()
    }

    fn observations(&self) -> &[f32] {
        &self.obs
    }

    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        self.round(rngs, |_, _, r| Command::Reset(r))?;
        self.ends.iter_mut().for_each(|e| *e = None);
        Ok(())
    }

    fn step(&mut self, actions: &[f32], rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        let a = self.act_len;
        self.round(rngs, |first, n, r| {
            Command::Step(actions[first * a..(first + n) * a].to_vec(), r)
        })
    }

    fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    fn ends(&self) -> &[Option<EpisodeEnd>] {
        &self.ends
    }

    fn final_observation(&self, i: usize) -> &[f32] {
        let d = self.obs_len;
        &self.final_obs[i * d..(i + 1) * d]
    }

    fn layout(&self) -> Option<PolicyLayout> {
        self.layout.clone()
    }

    fn locomotion_layout(&self) -> Option<LocoLayout> {
        self.loco_layout.clone()
    }

    fn ball_cells(&self) -> Vec<String> {
        self.balls
            .as_ref()
            .map(|b| b.partition.cell_names())
            .unwrap_or_default()
    }

    fn adapt_balls(&mut self, outcomes: &[([f64; 2], bool)]) -> Result<Vec<f64>, String> {
        let Some(b) = self.balls.as_mut() else {
            return Ok(Vec::new());
        };
        let cells: Vec<(usize, bool)> = outcomes
            .iter()
            .map(|&([x, y], scored)| {
                (
                    b.partition.cell_of(crate::geometry::Point::new(x, y)),
                    scored,
                )
            })
            .collect();
        b.state.observe(&b.spec, &cells);
        let w = b.state.weights(&b.spec, &b.areas);
        self.send_ball_weights(&w)?;
        Ok(w)
    }

    fn ball_state(&self) -> Option<crate::sampling::adaptive::AdaptiveState> {
        self.balls.as_ref().map(|b| b.state.clone())
    }

    fn restore_ball_state(
        &mut self,
        state: crate::sampling::adaptive::AdaptiveState,
    ) -> Result<(), String> {
        let b = self
            .balls
            .as_mut()
            .ok_or("the stored run drew its balls adaptively; this scenario does not")?;
        if state.fast.len() != b.areas.len() {
            return Err(format!(
                "the stored adaptive state has {} cells; this scenario's partition {}",
                state.fast.len(),
                b.areas.len()
            ));
        }
        b.state = state;
        let w = b.state.weights(&b.spec, &b.areas);
        self.send_ball_weights(&w)
    }

    fn locomotion_commands(&self) -> Option<CommandSpec> {
        self.loco_commands.clone()
    }
}
