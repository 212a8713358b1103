//! PPO: rollouts over a [`VecTask`] with batched inference, GAE, and clipped-surrogate updates on
//! shuffled minibatches (CleanRL's order; ML-Agents' semantics: separate policy and value
//! networks, clipped value loss, normalised observations, linear learning-rate decay).
//!
//! Every random draw comes from seeded ChaCha streams: the weights from `init`, action noise and
//! minibatch shuffles from `policy`, each environment's resets from its own `ball/{i}` stream. At
//! every checkpoint boundary every environment starts a new episode (its running one is cut and
//! bootstrapped, like any rollout end), so a run stopped at a checkpoint and resumed continues
//! exactly as the uninterrupted run, whatever the task.

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::collective::{Collective, Solo, Timed};
use super::config::{Activation, NetConfig, PpoConfig};
use super::gae::{StepEnd, advantages};
use super::net::{ActorCritic, values_of};
use super::normalizer::Normalizer;
use super::policy::{Policy, policy_edge};
use super::vec_task::VecTask;
use crate::rng::{self, ChaCha8Rng};
pub(crate) use learn::Learner;
pub use learn::LossStats;

/// One N(0, 1) draw by the Box-Muller transform (two uniforms, one normal).
fn standard_normal(rng: &mut ChaCha8Rng) -> f32 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// Everything that decides a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSpec {
    /// The PPO update.
    pub ppo: PpoConfig,
    /// The networks.
    pub net: NetConfig,
    /// Seed of every random stream.
    pub seed: u64,
    /// Environment steps (decisions of one environment) to train for.
    pub total_steps: u64,
    /// Updates between checkpoints.
    pub checkpoint_every: u64,
}

impl TrainSpec {
    /// Updates a run of `envs` environments makes in all: `total_steps` over the experiences of
    /// one rollout, rounded up.
    pub fn total_updates(&self, envs: usize) -> u64 {
        self.total_updates_over(envs, 1)
    }

    /// Updates a run of `ranks` ranks of `envs` environments each makes in all.
    pub fn total_updates_over(&self, envs: usize, ranks: usize) -> u64 {
        let per = (self.ppo.rollout_len(envs) * envs * ranks) as u64;
        self.total_steps.div_ceil(per).max(1)
    }
}

/// One row of the training log: what one update saw and did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateRow {
    /// Update number, from 1.
    pub update: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Episodes finished in this update's rollout.
    pub rollout_episodes: u64,
    /// Mean return of those episodes (NaN when none ended).
    pub mean_return: f64,
    /// Episodes a physics blow-up cut in this rollout (reset, bootstrapped from the last sane
    /// observation, and left out of every episode figure of the row).
    pub physics_resets: u64,
    /// Share of them that succeeded (NaN when none ended).
    pub success_rate: f64,
    /// What those episodes did, on average (NaN when none ended).
    pub episode: EpisodeMeans,
    /// Mean per-term reward sums of those episodes, in the task's term order.
    pub mean_terms: Vec<f64>,
    /// Mean clipped-surrogate loss over the minibatches.
    pub policy_loss: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Entropy of the policy.
    pub entropy: f64,
    /// Mean approximate KL divergence, mean((ρ − 1) − log ρ).
    pub approx_kl: f64,
    /// Share of samples whose ratio left [1 − ε, 1 + ε].
    pub clip_fraction: f64,
    /// 1 − Var(R − V) / Var(R) over the buffer.
    pub explained_variance: f64,
    /// Learning rate of this update.
    pub learning_rate: f64,
    /// Environment steps per second of wall-clock time in this update.
    pub steps_per_second: f64,
    /// Where this update's wall-clock time went (with `steps_per_second`, the only values that
    /// differ between identical runs).
    pub timing: Timing,
    /// The cell weights an adaptive ball distribution set after this update, in the order of
    /// [`VecTask::ball_cells`] (empty for other distributions).
    pub ball_weights: Vec<f64>,
}

/// Per-episode means over the episodes that ended in one rollout: the figures to watch where the
/// mean return hides progress (a fall at 1.0 s and one at 0.9 s have nearly the same return).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMeans {
    /// Decisions per episode.
    pub length: f64,
    /// Share of episodes that ended in a fall.
    pub fall_rate: f64,
    /// First effective touches per episode.
    pub touches: f64,
    /// KickTrain entries per episode.
    pub kick_entries: f64,
    /// Share of the episodes' decisions spent in each phase (MoveToKickPoint, FaceGoal,
    /// KickTrain, PostKick).
    pub phase_share: [f64; 4],
}

impl EpisodeMeans {
    /// The column names, in [`EpisodeMeans::values`] order.
    pub const COLUMNS: [&'static str; 8] = [
        "mean_length",
        "fall_rate",
        "touches_per_episode",
        "kick_entries_per_episode",
        "share_move_to_kick_point",
        "share_face_goal",
        "share_kick_train",
        "share_post_kick",
    ];

    /// The means over `ends`, NaN when there are none.
    pub fn of(ends: &[&super::vec_task::EpisodeStats]) -> EpisodeMeans {
        let n = ends.len() as f64;
        let mean = |f: &dyn Fn(&super::vec_task::EpisodeStats) -> f64| {
            ends.iter().map(|e| f(e)).sum::<f64>() / n
        };
        let decisions: u64 = ends.iter().map(|e| e.decisions).sum();
        let phase_share = std::array::from_fn(|k| {
            let in_phase: u64 = ends.iter().map(|e| e.phase_decisions[k]).sum();
            in_phase as f64 / decisions as f64
        });
        EpisodeMeans {
            length: mean(&|e| e.decisions as f64),
            fall_rate: mean(&|e| f64::from(u8::from(e.fell))),
            touches: mean(&|e| f64::from(e.touches)),
            kick_entries: mean(&|e| f64::from(e.kick_entries)),
            phase_share,
        }
    }

    /// The values, in [`EpisodeMeans::COLUMNS`] order.
    pub fn values(&self) -> [f64; 8] {
        let p = self.phase_share;
        [
            self.length,
            self.fall_rate,
            self.touches,
            self.kick_entries,
            p[0],
            p[1],
            p[2],
            p[3],
        ]
    }
}

/// Wall-clock seconds of one update, by part.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Stepping the environments (physics and task code).
    pub env_s: f64,
    /// Policy and value inference during the rollout.
    pub inference_s: f64,
    /// GAE and the minibatch gradient steps.
    pub learn_s: f64,
    /// The whole update.
    pub total_s: f64,
    /// Exchanges with the other ranks of a data-parallel run (inside the parts above; 0 for
    /// one rank).
    #[serde(default)]
    pub exchange_s: f64,
}

/// The learner's state over a task.
pub struct Trainer<T: VecTask> {
    /// What decides the run.
    pub spec: TrainSpec,
    /// The environments.
    pub task: T,
    pub(super) model: ActorCritic,
    pub(super) optim: ModuleOptimizer,
    pub(super) norm: Normalizer,
    pub(super) rng: ChaCha8Rng,
    pub(super) env_rngs: Vec<ChaCha8Rng>,
    /// Environment rng states at the last checkpoint boundary, before its resets.
    pub(super) boundary_rngs: Vec<ChaCha8Rng>,
    pub(super) device: Device,
    /// Environment steps so far.
    pub steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    ep_return: Vec<f64>,
    seg_len: Vec<usize>,
    /// Running statistics of the discounted return, when `normalize_returns` is on.
    pub(super) ret_norm: Normalizer,
    /// Each environment's discounted return so far (restarted with each episode).
    ret_acc: Vec<f64>,
    /// The ranks of a data-parallel run ([`ranks`]; [`Solo`] otherwise).
    pub(super) comm: Timed,
    /// The next update's rollout, collected ahead while this one learnt (`ppo.overlap`; never
    /// across a checkpoint boundary, so never stored).
    pending: Option<Collected>,
}

/// Refuses `ppo.overlap` in a data-parallel run: its learner and its rollout would exchange
/// with the other ranks from two threads at once.
fn check_overlap(ppo: &PpoConfig, comm: &dyn Collective) -> Result<(), String> {
    if ppo.overlap && comm.size() > 1 {
        return Err(format!(
            "ppo.overlap runs on one rank only, found {} ranks: set overlap: false for a \
             data-parallel run",
            comm.size()
        ));
    }
    Ok(())
}

/// The environments' ball streams of a run.
pub fn env_rngs(seed: u64, n: usize) -> Vec<ChaCha8Rng> {
    env_rngs_from(seed, 0, n)
}

/// The ball streams of environments `first .. first + n` of a run (a rank's).
pub fn env_rngs_from(seed: u64, first: usize, n: usize) -> Vec<ChaCha8Rng> {
    (first..first + n)
        .map(|i| rng::env_stream(seed, rng::BALL_STREAM, i))
        .collect()
}

/// Adam with the run's ε (the learning rate is given per step).
pub(super) fn optimizer(ppo: &PpoConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(ppo.adam_epsilon as f32)
        .init()
}

impl<T: VecTask> Trainer<T> {
    /// A fresh run: networks from the `init` stream, every environment reset from its stream.
    pub fn new(spec: TrainSpec, task: T, device: &Device) -> Result<Trainer<T>, String> {
        Trainer::new_ranked(spec, task, device, Box::new(Solo))
    }

    /// A fresh run as rank `comm.rank()` of a data-parallel run ([`ranks`]): the same networks
    /// on every rank, this rank's environments and stream.
    pub fn new_ranked(
        spec: TrainSpec,
        task: T,
        device: &Device,
        comm: Box<dyn Collective>,
    ) -> Result<Trainer<T>, String> {
        spec.ppo.check(task.envs())?;
        check_overlap(&spec.ppo, comm.as_ref())?;
        let device = device.clone().autodiff();
        let mut init = rng::stream(spec.seed, rng::INIT_STREAM);
        let model = ActorCritic::new(
            &spec.net,
            task.obs_dim(),
            task.act_dim(),
            &mut init,
            &device,
        );
        let n = task.envs();
        let optim = optimizer(&spec.ppo);
        let mut t = Trainer {
            norm: Normalizer::new(task.obs_dim()),
            rng: ranks::rank_stream(spec.seed, comm.rank()),
            env_rngs: env_rngs_from(spec.seed, comm.rank() * n, n),
            boundary_rngs: Vec::new(),
            spec,
            task,
            model,
            optim,
            device,
            steps: 0,
            updates: 0,
            episodes: 0,
            ep_return: vec![0.0; n],
            seg_len: vec![0; n],
            ret_norm: Normalizer::new(1),
            ret_acc: vec![0.0; n],
            comm: Timed::new(comm),
            pending: None,
        };
        t.boundary()?;
        Ok(t)
    }

    /// A checkpoint boundary: remember the environments' streams, then start new episodes.
    pub(super) fn boundary(&mut self) -> Result<(), String> {
        self.boundary_rngs = self.env_rngs.clone();
        self.task.reset_all(&mut self.env_rngs)?;
        self.ep_return.iter_mut().for_each(|r| *r = 0.0);
        self.ret_acc.iter_mut().for_each(|r| *r = 0.0);
        Ok(())
    }

    /// Rebuilds a trainer at a stored state (see [`super::checkpoint`]).
    #[allow(clippy::too_many_arguments, reason = "the parts of a stored state")]
    pub(super) fn restored(
        spec: TrainSpec,
        task: T,
        device: &Device,
        model: ActorCritic,
        optim: ModuleOptimizer,
        (norm, ret_norm): (Normalizer, Normalizer),
        rng: ChaCha8Rng,
        boundary_rngs: Vec<ChaCha8Rng>,
        counters: &Counters,
        comm: Box<dyn Collective>,
    ) -> Result<Trainer<T>, String> {
        check_overlap(&spec.ppo, comm.as_ref())?;
        let n = task.envs();
        let mut t = Trainer {
            pending: None,
            comm: Timed::new(comm),
            ret_norm,
            ret_acc: vec![0.0; n],
            spec,
            task,
            model,
            optim,
            norm,
            rng,
            env_rngs: boundary_rngs,
            boundary_rngs: Vec::new(),
            device: device.clone().autodiff(),
            steps: counters.steps,
            updates: counters.updates,
            episodes: counters.episodes,
            ep_return: vec![0.0; n],
            seg_len: vec![0; n],
        };
        t.boundary()?;
        Ok(t)
    }

    /// Updates the run will make in all.
    pub fn total_updates(&self) -> u64 {
        self.spec.total_updates_over(self.task.envs(), self.ranks())
    }

    /// Whether the run has made all its updates.
    pub fn finished(&self) -> bool {
        self.updates >= self.total_updates()
    }

    /// The activation of the networks.
    fn act_fn(&self) -> Activation {
        self.spec.net.activation
    }

    /// The current policy, for acting without gradients.
    pub fn policy(&self) -> Policy {
        Policy::from_parts(self.model.valid(), self.norm.clone(), self.act_fn())
    }

    /// The learning rate of the next update: linearly decayed to 0 over the run when asked.
    fn learning_rate(&self) -> f64 {
        let ppo = &self.spec.ppo;
        if ppo.linear_decay {
            ppo.learning_rate * (1.0 - self.updates as f64 / self.total_updates() as f64)
        } else {
            ppo.learning_rate
        }
    }

    /// One PPO update: a rollout of `buffer_size / envs` steps of every environment, GAE, then
    /// `epochs` passes of shuffled minibatches. At a checkpoint boundary (every
    /// `checkpoint_every` updates) the environments start new episodes afterwards.
    ///
    /// With `ppo.overlap` the next update's rollout is collected while this one learns, with the
    /// networks this update starts from (so each rollout is learnt one update after the networks
    /// that collected it), except before a checkpoint boundary and the last update: a run
    /// stopped at a checkpoint resumes exactly.
    pub fn update(&mut self) -> Result<UpdateRow, String> {
        let started = std::time::Instant::now();
        self.comm.take_seconds();
        let lr = self.learning_rate();
        let mut c = match self.pending.take() {
            Some(c) => c,
            None => {
                let policy = self.policy();
                self.collect(&policy)?
            }
        };
        self.steps += (c.returns.len() * self.ranks()) as u64;
        self.episodes += c.rollout.tally.count;
        // Every rank's episodes, so every rank's balls follow the same weights; set before the
        // next rollout starts, overlapped or not.
        let outcomes: Vec<([f64; 2], bool)> = c
            .rollout
            .tally
            .stats
            .iter()
            .filter_map(|s| s.ball_start.map(|b| (b, s.success)))
            .collect();
        let ball_weights = self.task.adapt_balls(&outcomes)?;

        let learn_clock = std::time::Instant::now();
        let number = self.updates + 1;
        let ahead = self.spec.ppo.overlap
            && !number.is_multiple_of(self.spec.checkpoint_every.max(1))
            && number < self.total_updates();
        let losses = if ahead {
            let (losses, next) = self.learn_while_collecting(&c, lr)?;
            self.pending = Some(next);
            losses
        } else if self.spec.ppo.overlap {
            let mut shuffles = self.shuffle_stream();
            self.learner(Some(&mut shuffles)).learn(&c, lr)?
        } else {
            self.learner(None).learn(&c, lr)?
        };
        c.rollout.timing.learn_s += learn_clock.elapsed().as_secs_f64();
        self.updates += 1;
        if self
            .updates
            .is_multiple_of(self.spec.checkpoint_every.max(1))
        {
            self.boundary()?;
        }
        let t = &c.rollout.tally;
        let per_ep = |x: f64| {
            if t.count > 0 {
                x / t.count as f64
            } else {
                f64::NAN
            }
        };
        Ok(UpdateRow {
            update: self.updates,
            env_steps: self.steps,
            episodes: self.episodes,
            rollout_episodes: t.count,
            mean_return: per_ep(t.return_sum),
            physics_resets: t.physics_resets,
            success_rate: per_ep(t.wins as f64),
            episode: EpisodeMeans::of(&t.stats.iter().collect::<Vec<_>>()),
            mean_terms: t.terms.iter().copied().map(per_ep).collect(),
            policy_loss: losses.policy_loss,
            value_loss: losses.value_loss,
            entropy: losses.entropy,
            approx_kl: losses.approx_kl,
            clip_fraction: losses.clip_fraction,
            explained_variance: c.explained_variance,
            learning_rate: lr,
            // Every rank's steps: the run's throughput.
            steps_per_second: (c.returns.len() * self.ranks()) as f64
                / started.elapsed().as_secs_f64(),
            timing: Timing {
                total_s: started.elapsed().as_secs_f64(),
                exchange_s: self.comm.take_seconds(),
                ..c.rollout.timing
            },
            ball_weights,
        })
    }

    /// A rollout with `policy`, made ready to learn from: values and bootstraps, every rank's
    /// episodes, the normalisers folded, GAE and the returns (timed as learning).
    fn collect(&mut self, policy: &Policy) -> Result<Collected, String> {
        let ppo = self.spec.ppo.clone();
        let mut r = self.rollout(policy)?;
        self.bootstrap(policy, &mut r);
        r.tally = self.all_episodes(std::mem::take(&mut r.tally))?;
        if ppo.normalize_observations {
            self.fold_observations(&r.raw_obs)?;
        }
        if ppo.normalize_returns {
            self.fold_returns(&r.disc_returns)?;
            let scale = (1.0 / (self.ret_norm.variance(0) + 1e-8).sqrt()) as f32;
            r.rewards.iter_mut().for_each(|x| *x *= scale);
        }
        let clock = std::time::Instant::now();
        let advantages = self.gae(&r);
        let returns: Vec<f32> = advantages
            .iter()
            .zip(&r.values)
            .map(|(a, v)| a + v)
            .collect();
        let explained_variance = self.all_explained_variance(&r.values, &returns)?;
        r.timing.learn_s = clock.elapsed().as_secs_f64();
        Ok(Collected {
            rollout: r,
            advantages,
            returns,
            explained_variance,
        })
    }

    /// The learner over this trainer's networks, shuffling from `shuffles` (the policy stream
    /// when `None`); `engine bench ppo` times its [`Learner::minibatch`].
    pub(crate) fn learner<'a>(&'a mut self, shuffles: Option<&'a mut ChaCha8Rng>) -> Learner<'a> {
        Learner {
            spec: &self.spec,
            model: &mut self.model,
            optim: &mut self.optim,
            device: &self.device,
            comm: &mut self.comm,
            rng: shuffles.unwrap_or(&mut self.rng),
        }
    }

    /// The minibatch shuffles of this update in an overlapped run: a stream of its own per
    /// update (the policy stream draws the action noise of the rollout collected meanwhile).
    fn shuffle_stream(&self) -> ChaCha8Rng {
        rng::update_stream(self.spec.seed, rng::SHUFFLE_STREAM, self.updates)
    }

    /// Learns from `c` on a second thread while this one collects the next rollout with the
    /// networks this update starts from and the normaliser of every rollout so far; the losses
    /// and that rollout. One rank only ([`PpoConfig::overlap`]).
    fn learn_while_collecting(
        &mut self,
        c: &Collected,
        lr: f64,
    ) -> Result<(LossStats, Collected), String> {
        let policy = self.policy();
        let spec = self.spec.clone();
        let device = self.device.clone();
        let mut shuffles = self.shuffle_stream();
        // The learner works on its own handles: the model's clone shares its tensors, and the
        // optimiser is lent out and given back.
        let mut model = self.model.clone();
        let mut optim = std::mem::replace(&mut self.optim, optimizer(&spec.ppo));
        let (learnt, next) = std::thread::scope(|scope| {
            let learner = scope.spawn(|| {
                let mut solo = Timed::new(Box::new(Solo));
                Learner {
                    spec: &spec,
                    model: &mut model,
                    optim: &mut optim,
                    device: &device,
                    comm: &mut solo,
                    rng: &mut shuffles,
                }
                .learn(c, lr)
            });
            let next = self.collect(&policy);
            (learner.join().expect("the learner's thread"), next)
        });
        self.model = model;
        self.optim = optim;
        Ok((learnt?, next?))
    }

    /// Steps every environment `buffer_size / envs` times with actions sampled from `policy`
    /// (the sample is stored; the task gets it at the policy edge), and records what came back.
    /// Values are filled in afterwards ([`Trainer::bootstrap`]).
    fn rollout(&mut self, policy: &Policy) -> Result<Rollout, String> {
        let (n, d, a_dim) = (self.task.envs(), self.task.obs_dim(), self.task.act_dim());
        let t_len = self.spec.ppo.rollout_len(n);
        let std: Vec<f32> = values_of(policy.model.log_std.val().exp());
        let mut r = Rollout {
            obs: vec![0.0f32; t_len * n * d],
            raw_obs: Vec::with_capacity(t_len * n * d),
            actions: vec![0.0f32; t_len * n * a_dim],
            log_probs: vec![0.0f32; t_len * n],
            values: vec![0.0f32; t_len * n],
            rewards: vec![0.0f32; t_len * n],
            ends: vec![StepEnd::Continues; t_len * n],
            final_rows: Vec::new(),
            final_at: Vec::new(),
            disc_returns: Vec::new(),
            tally: Tally {
                terms: vec![0.0f64; self.task.term_names().len()],
                ..Tally::default()
            },
            timing: Timing::default(),
        };
        let mut applied = vec![0.0f32; n * a_dim];
        self.seg_len.iter_mut().for_each(|s| *s = 0);
        let ln_std: f32 = std.iter().map(|s| s.ln()).sum();
        for t in 0..t_len {
            let raw = self.task.observations();
            r.raw_obs.extend_from_slice(raw);
            let rows = &mut r.obs[t * n * d..(t + 1) * n * d];
            rows.copy_from_slice(raw);
            rows.chunks_exact_mut(d)
                .for_each(|row| policy.normalize(row));
            let clock = std::time::Instant::now();
            let mean = policy.means(rows, n);
            r.timing.inference_s += clock.elapsed().as_secs_f64();
            for i in 0..n {
                let mut lp = 0.0f32;
                for k in 0..a_dim {
                    let z = standard_normal(&mut self.rng);
                    let a = mean[i * a_dim + k] + std[k] * z;
                    r.actions[(t * n + i) * a_dim + k] = a;
                    applied[i * a_dim + k] = policy_edge(a);
                    lp += -0.5 * z * z;
                }
                r.log_probs[t * n + i] = lp - ln_std - 0.5 * a_dim as f32 * 1.837_877_1;
            }
            let clock = std::time::Instant::now();
            self.task.step(&applied, &mut self.env_rngs)?;
            r.timing.env_s += clock.elapsed().as_secs_f64();
            self.record_step(t, &mut r, policy);
        }
        Ok(r)
    }

    /// Records the rewards and episode ends of rollout step `t`: finished episodes into the
    /// tally, and how each step's return is cut (a terminal, or a bootstrap whose value comes
    /// later).
    fn record_step(&mut self, t: usize, r: &mut Rollout, policy: &Policy) {
        let ppo = &self.spec.ppo;
        let n = self.task.envs();
        let t_len = ppo.rollout_len(n);
        let mut timeouts = Vec::new();
        for i in 0..n {
            let reward = self.task.rewards()[i];
            r.rewards[t * n + i] = reward;
            if ppo.normalize_returns {
                let acc = &mut self.ret_acc[i];
                *acc = ppo.gamma * *acc + f64::from(reward);
                r.disc_returns.push(*acc as f32);
                if self.task.ends()[i].is_some() {
                    *acc = 0.0;
                }
            }
            self.ep_return[i] += f64::from(reward);
            self.seg_len[i] += 1;
            let k = t * n + i;
            match &self.task.ends()[i] {
                Some(end) if end.stats.physics_reset => {
                    r.tally.physics_resets += 1;
                    self.ep_return[i] = 0.0;
                    self.seg_len[i] = 0;
                    // Bootstrapped from the final (last sane) observation, like a timeout.
                    r.ends[k] = StepEnd::Bootstrap(0.0);
                    timeouts.push(i);
                }
                Some(end) => {
                    let tally = &mut r.tally;
                    tally.count += 1;
                    tally.return_sum += self.ep_return[i];
                    tally.wins += u64::from(end.success);
                    tally.stats.push(end.stats.clone());
                    for (s, v) in tally.terms.iter_mut().zip(&end.term_sums) {
                        *s += v;
                    }
                    self.ep_return[i] = 0.0;
                    self.seg_len[i] = 0;
                    if end.terminal {
                        r.ends[k] = StepEnd::Terminal;
                    } else {
                        // Filled in with the final observation's value after the rollout.
                        r.ends[k] = StepEnd::Bootstrap(0.0);
                        timeouts.push(i);
                    }
                }
                None if t + 1 == t_len => r.ends[k] = StepEnd::Bootstrap(f32::NAN),
                None if self.seg_len[i] >= ppo.time_horizon => {
                    self.seg_len[i] = 0;
                    r.ends[k] = StepEnd::Bootstrap(f32::NAN);
                }
                None => {}
            }
        }
        for i in timeouts {
            let start = r.final_rows.len();
            r.final_rows
                .extend_from_slice(self.task.final_observation(i));
            policy.normalize(&mut r.final_rows[start..]);
            r.final_at.push(t * n + i);
        }
    }

    /// Values in large batches after the rollout: every observation's, the final observations'
    /// of timed-out episodes, and the observations after the rollout (for its last cut). Each
    /// cut bootstraps from the value of the next observation: the next step's, or after the
    /// rollout the last batch's.
    fn bootstrap(&self, policy: &Policy, r: &mut Rollout) {
        let (n, d) = (self.task.envs(), self.task.obs_dim());
        let t_len = r.rewards.len() / n;
        let clock = std::time::Instant::now();
        policy.values_into(&r.obs, d, &mut r.values);
        let mut final_values = vec![0.0f32; r.final_at.len()];
        policy.values_into(&r.final_rows, d, &mut final_values);
        for (&k, v) in r.final_at.iter().zip(final_values) {
            r.ends[k] = StepEnd::Bootstrap(v);
        }
        let mut next_rows = self.task.observations().to_vec();
        next_rows
            .chunks_exact_mut(d)
            .for_each(|row| policy.normalize(row));
        let mut last_values = vec![0.0f32; n];
        policy.values_into(&next_rows, d, &mut last_values);
        r.timing.inference_s += clock.elapsed().as_secs_f64();
        for t in 0..t_len {
            for i in 0..n {
                if let StepEnd::Bootstrap(v) = &mut r.ends[t * n + i]
                    && v.is_nan()
                {
                    *v = if t + 1 == t_len {
                        last_values[i]
                    } else {
                        r.values[(t + 1) * n + i]
                    };
                }
            }
        }
    }

    /// GAE per environment (env-major scratch), time-major out.
    fn gae(&self, r: &Rollout) -> Vec<f32> {
        let ppo = &self.spec.ppo;
        let n = self.task.envs();
        let t_len = r.rewards.len() / n;
        let mut adv = vec![0.0f32; t_len * n];
        let (mut r_e, mut v_e, mut e_e, mut a_e) = (
            vec![0.0; t_len],
            vec![0.0; t_len],
            vec![StepEnd::Continues; t_len],
            vec![0.0; t_len],
        );
        for i in 0..n {
            for t in 0..t_len {
                r_e[t] = r.rewards[t * n + i];
                v_e[t] = r.values[t * n + i];
                e_e[t] = r.ends[t * n + i];
            }
            let (g, l) = (ppo.gamma as f32, ppo.gae_lambda as f32);
            advantages(&r_e, &v_e, &e_e, g, l, &mut a_e);
            for t in 0..t_len {
                adv[t * n + i] = a_e[t];
            }
        }
        adv
    }
}

/// A rollout made ready to learn from.
pub(super) struct Collected {
    rollout: Rollout,
    /// GAE advantages, time-major like the rollout.
    advantages: Vec<f32>,
    /// Advantages plus values: the critic's targets.
    returns: Vec<f32>,
    /// 1 − Var(R − V) / Var(R) over every rank's samples.
    explained_variance: f64,
}

/// One rollout, time-major: index t * n + i.
struct Rollout {
    /// Normalised observations.
    obs: Vec<f32>,
    /// The same observations before normalisation (for the normaliser's update).
    raw_obs: Vec<f32>,
    /// The sampled actions, before the policy edge.
    actions: Vec<f32>,
    log_probs: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    ends: Vec<StepEnd>,
    /// Normalised final observations of episodes that were cut, and their indices.
    final_rows: Vec<f32>,
    final_at: Vec<usize>,
    /// Each step's discounted return so far (for return normalisation).
    disc_returns: Vec<f32>,
    tally: Tally,
    timing: Timing,
}

/// The episodes that ended in a rollout.
#[derive(Default)]
pub(super) struct Tally {
    count: u64,
    return_sum: f64,
    wins: u64,
    physics_resets: u64,
    terms: Vec<f64>,
    stats: Vec<super::vec_task::EpisodeStats>,
}

/// 1 − Var(R − V) / Var(R) (NaN when the returns do not vary).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = returns.len() as f64;
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let m = v.iter().sum::<f64>() / n;
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n
    };
    let vr = var(&mut returns.iter().map(|&r| f64::from(r)));
    let vd = var(&mut returns.iter().zip(values).map(|(&r, &v)| f64::from(r - v)));
    if vr > 0.0 { 1.0 - vd / vr } else { f64::NAN }
}

/// The learner state that is not tensors, as a checkpoint stores it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Environment steps.
    pub steps: u64,
    /// Updates.
    pub updates: u64,
    /// Episodes.
    pub episodes: u64,
}

/// Network configuration of a stored policy (what a checkpoint needs to rebuild it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// The networks.
    pub net: NetConfig,
    /// Observation values.
    pub obs_dim: usize,
    /// Action values.
    pub act_dim: usize,
}

mod learn;
pub mod ranks;
#[cfg(test)]
mod ranks_tests;
#[cfg(test)]
mod tests;
