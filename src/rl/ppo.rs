//! PPO: rollouts over a [`VecTask`] with batched inference, GAE, and clipped-surrogate updates on
//! shuffled minibatches (CleanRL's order; ML-Agents' semantics: separate policy and value
//! networks, clipped value loss, normalised observations, linear learning-rate decay).
//!
//! Every random draw comes from seeded ChaCha streams: the weights from `init`, action noise and
//! minibatch shuffles from `policy`, each environment's resets from its own `ball/{i}` stream. At
//! every checkpoint boundary every environment starts a new episode (its running one is cut and
//! bootstrapped, like any rollout end), so a run stopped at a checkpoint and resumed continues
//! exactly as the uninterrupted run, whatever the task.

use burn::module::{Module, ParamId};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::collective::{Collective, Solo, Timed};
use super::config::{Activation, NetConfig, PpoConfig};
use super::gae::{StepEnd, advantages};
use super::loss::{clipped_surrogate, value_loss};
use super::net::{ActorCritic, gaussian_entropy, gaussian_log_prob, matrix, values_of, vector};
use super::normalizer::Normalizer;
use super::policy::{Policy, policy_edge};
use super::vec_task::VecTask;
use crate::rng::{self, ChaCha8Rng};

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
        let n = task.envs();
        let mut t = Trainer {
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
    pub fn update(&mut self) -> Result<UpdateRow, String> {
        let started = std::time::Instant::now();
        self.comm.take_seconds();
        let ppo = self.spec.ppo.clone();
        let lr = self.learning_rate();
        let policy = self.policy();
        let mut r = self.rollout(&policy)?;
        self.bootstrap(&policy, &mut r);
        self.steps += (r.rewards.len() * self.ranks()) as u64;
        r.tally = self.all_episodes(std::mem::take(&mut r.tally))?;
        self.episodes += r.tally.count;
        if ppo.normalize_observations {
            self.fold_observations(&r.raw_obs)?;
        }
        if ppo.normalize_returns {
            self.fold_returns(&r.disc_returns)?;
            let scale = (1.0 / (self.ret_norm.variance(0) + 1e-8).sqrt()) as f32;
            r.rewards.iter_mut().for_each(|x| *x *= scale);
        }

        let learn_clock = std::time::Instant::now();
        let adv = self.gae(&r);
        let returns: Vec<f32> = adv.iter().zip(&r.values).map(|(a, v)| a + v).collect();
        let explained_variance = self.all_explained_variance(&r.values, &returns)?;
        let losses = self.learn(&r, &adv, &returns, lr)?;
        r.timing.learn_s = learn_clock.elapsed().as_secs_f64();
        // Every rank's episodes, so every rank's balls follow the same weights.
        let outcomes: Vec<([f64; 2], bool)> = r
            .tally
            .stats
            .iter()
            .filter_map(|s| s.ball_start.map(|b| (b, s.success)))
            .collect();
        let ball_weights = self.task.adapt_balls(&outcomes)?;
        self.updates += 1;
        if self
            .updates
            .is_multiple_of(self.spec.checkpoint_every.max(1))
        {
            self.boundary()?;
        }
        let t = &r.tally;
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
            explained_variance,
            learning_rate: lr,
            // Every rank's steps: the run's throughput.
            steps_per_second: (returns.len() * self.ranks()) as f64
                / started.elapsed().as_secs_f64(),
            timing: Timing {
                total_s: started.elapsed().as_secs_f64(),
                exchange_s: self.comm.take_seconds(),
                ..r.timing
            },
            ball_weights,
        })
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

    /// `epochs` passes of shuffled minibatches over the rollout; the mean loss terms.
    fn learn(
        &mut self,
        r: &Rollout,
        adv: &[f32],
        returns: &[f32],
        lr: f64,
    ) -> Result<LossStats, String> {
        let ppo = self.spec.ppo.clone();
        let (d, a_dim) = (self.task.obs_dim(), self.task.act_dim());
        let total = returns.len();
        let batches = (total / ppo.batch_size).max(1);
        let mut order: Vec<usize> = (0..total).collect();
        let mut sums = LossStats::default();
        let mut count = 0.0;
        for _ in 0..ppo.epochs {
            for k in (1..total).rev() {
                let j = self.rng.random_range(0..=k);
                order.swap(k, j);
            }
            for b in 0..batches {
                let idx = &order[b * ppo.batch_size..((b + 1) * ppo.batch_size).min(total)];
                let m = self.minibatch(
                    idx,
                    &r.obs,
                    &r.actions,
                    &r.log_probs,
                    &r.values,
                    adv,
                    returns,
                    d,
                    a_dim,
                    lr,
                )?;
                sums.add(&m);
                count += 1.0;
            }
        }
        self.all_losses(sums.mean(count))
    }

    /// One gradient step on the samples `idx` (with every rank's, in a data-parallel run);
    /// returns its loss terms.
    #[allow(clippy::too_many_arguments, reason = "the rollout's columns")]
    pub fn minibatch(
        &mut self,
        idx: &[usize],
        obs: &[f32],
        actions: &[f32],
        log_probs: &[f32],
        values: &[f32],
        adv: &[f32],
        returns: &[f32],
        d: usize,
        a_dim: usize,
        lr: f64,
    ) -> Result<LossStats, String> {
        let ppo = &self.spec.ppo;
        let b = idx.len();
        let gather = |src: &[f32], w: usize| -> Vec<f32> {
            let mut out = Vec::with_capacity(b * w);
            for &i in idx {
                out.extend_from_slice(&src[i * w..(i + 1) * w]);
            }
            out
        };
        let mut a = gather(adv, 1);
        if ppo.normalize_advantages && b > 1 {
            let mean = a.iter().map(|&x| f64::from(x)).sum::<f64>() / b as f64;
            let var = a
                .iter()
                .map(|&x| (f64::from(x) - mean).powi(2))
                .sum::<f64>()
                / (b - 1) as f64;
            let sd = var.sqrt() + 1e-8;
            a.iter_mut()
                .for_each(|x| *x = ((f64::from(*x) - mean) / sd) as f32);
        }
        let dev = &self.device;
        let samples = Samples {
            obs: matrix(gather(obs, d), b, d, dev),
            actions: matrix(gather(actions, a_dim), b, a_dim, dev),
            old_log_probs: vector(gather(log_probs, 1), dev),
            old_values: vector(gather(values, 1), dev),
            returns: vector(gather(returns, 1), dev),
            advantages: vector(a, dev),
        };
        let max_norm = ppo.max_grad_norm as f32;
        let (terms, mut grads) =
            loss_gradients(&self.model, samples, ppo, self.spec.net.activation);
        self.mean_gradients(&mut grads)?;
        clip_global_norm(&mut grads, &self.model, max_norm);
        // The optimiser takes the model by value; the clone shares its tensors.
        self.model = self.optim.step(lr, self.model.clone(), grads);
        Ok(LossStats::from_terms(
            terms.map(|t| f64::from(values_of(t)[0])),
        ))
    }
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

/// The loss terms of a gradient step, or their means over an update's minibatches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossStats {
    /// The clipped surrogate.
    pub policy_loss: f64,
    /// The value loss.
    pub value_loss: f64,
    /// The policy's entropy.
    pub entropy: f64,
    /// Approximate KL divergence, mean((ρ − 1) − log ρ).
    pub approx_kl: f64,
    /// Share of samples whose ratio left [1 − ε, 1 + ε].
    pub clip_fraction: f64,
}

impl LossStats {
    /// From the values in [`loss_gradients`]' order.
    fn from_terms([policy_loss, value_loss, entropy, approx_kl, clip_fraction]: [f64; 5]) -> Self {
        LossStats {
            policy_loss,
            value_loss,
            entropy,
            approx_kl,
            clip_fraction,
        }
    }

    fn add(&mut self, o: &LossStats) {
        self.policy_loss += o.policy_loss;
        self.value_loss += o.value_loss;
        self.entropy += o.entropy;
        self.approx_kl += o.approx_kl;
        self.clip_fraction += o.clip_fraction;
    }

    fn mean(self, count: f64) -> LossStats {
        LossStats {
            policy_loss: self.policy_loss / count,
            value_loss: self.value_loss / count,
            entropy: self.entropy / count,
            approx_kl: self.approx_kl / count,
            clip_fraction: self.clip_fraction / count,
        }
    }
}

/// A minibatch on the learner's device.
struct Samples {
    obs: Tensor<2>,
    actions: Tensor<2>,
    old_log_probs: Tensor<1>,
    old_values: Tensor<1>,
    returns: Tensor<1>,
    advantages: Tensor<1>,
}

/// The gradients of the PPO loss, surrogate + c_v · value loss − c_e · entropy, and its terms
/// (policy loss, value loss, entropy, approx KL, clip fraction), detached.
///
/// The loss is a policy part (surrogate and entropy: policy layers and log std) plus a value part
/// (value layers), and the two share no parameter, so each gets its own graph and backward pass,
/// the value's on a second thread. A flex step runs its elementwise work one op at a time on the
/// calling thread (only the matrix products use both cores), so the two halves overlap. Every
/// gradient is the same sum of the same products as through the summed loss: the sum's backward
/// passes 1 to each part (a test compares the two exactly).
fn loss_gradients(
    model: &ActorCritic,
    s: Samples,
    ppo: &PpoConfig,
    act: Activation,
) -> ([Tensor<1>; 5], GradientsParams) {
    let clip_v = ppo.clip_value_loss.then_some(ppo.clip as f32);
    let Samples {
        obs,
        actions,
        old_log_probs: old_lp,
        old_values,
        returns,
        advantages,
    } = s;
    let ((pg, ent, kl, clipped, mut grads), (vl, mut value_grads)) = std::thread::scope(|scope| {
        let value_obs = obs.clone();
        let value = scope.spawn(move || {
            let v = model.values(value_obs, act);
            let vl = value_loss(v, old_values, returns, clip_v);
            let grads = vl.clone().mul_scalar(ppo.value_coef as f32).backward();
            (vl.detach(), GradientsParams::from_grads(grads, model))
        });
        let mean = model.mean(obs, act);
        let log_std = model.log_std.val();
        let new_lp = gaussian_log_prob(mean, log_std.clone(), actions);
        let (pg, ratio) =
            clipped_surrogate(new_lp.clone(), old_lp.clone(), advantages, ppo.clip as f32);
        let ent = gaussian_entropy(log_std);
        let loss = pg.clone() - ent.clone().mul_scalar(ppo.entropy_coef as f32);
        let log_ratio = (new_lp - old_lp).detach();
        let ratio = ratio.detach();
        let kl = (ratio.clone().sub_scalar(1.0) - log_ratio).mean();
        let clipped = ratio
            .sub_scalar(1.0)
            .abs()
            .greater_elem(ppo.clip as f32)
            .float()
            .mean();
        let grads = GradientsParams::from_grads(loss.backward(), model);
        let policy = (pg.detach(), ent.detach(), kl, clipped, grads);
        (
            policy,
            value.join().expect("the value network's gradient thread"),
        )
    });
    move_gradients(&mut value_grads, &mut grads, model, None);
    ([pg, vl, ent, kl, clipped], grads)
}

/// The ids and ranks of every parameter of the actor-critic.
fn param_ids(model: &ActorCritic) -> Vec<(ParamId, usize)> {
    let mut out = Vec::new();
    for mlp in [&model.policy, &model.value] {
        for l in &mlp.layers {
            out.push((l.weight.id, 2));
            if let Some(b) = &l.bias {
                out.push((b.id, 1));
            }
        }
    }
    out.push((model.log_std.id, 1));
    out
}

/// Moves every gradient of `from` into `into`, multiplied by `scale` when one is given.
fn move_gradients(
    from: &mut GradientsParams,
    into: &mut GradientsParams,
    model: &ActorCritic,
    scale: Option<f32>,
) {
    fn scaled<const D: usize>(g: Tensor<D>, scale: Option<f32>) -> Tensor<D> {
        match scale {
            Some(s) => g.mul_scalar(s),
            None => g,
        }
    }
    for (id, rank) in param_ids(model) {
        match rank {
            2 => {
                if let Some(g) = from.remove::<2>(id) {
                    into.register(id, scaled(g, scale));
                }
            }
            _ => {
                if let Some(g) = from.remove::<1>(id) {
                    into.register(id, scaled(g, scale));
                }
            }
        }
    }
}

/// Scales all gradients so that their joint L2 norm is at most `max` (PyTorch's
/// `clip_grad_norm_`, as ML-Agents and CleanRL use; burn's own clipping works per tensor).
fn clip_global_norm(grads: &mut GradientsParams, model: &ActorCritic, max: f32) {
    let ids = param_ids(model);
    let mut sq = 0.0f64;
    for &(id, rank) in &ids {
        let s = match rank {
            2 => grads.get::<2>(id).map(|g| values_of(g.square().sum())[0]),
            _ => grads.get::<1>(id).map(|g| values_of(g.square().sum())[0]),
        };
        sq += f64::from(s.unwrap_or(0.0));
    }
    let norm = sq.sqrt() as f32;
    if norm <= max {
        return;
    }
    let mut clipped = GradientsParams::new();
    move_gradients(grads, &mut clipped, model, Some(max / (norm + 1e-6)));
    *grads = clipped;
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

pub mod ranks;
#[cfg(test)]
mod ranks_tests;
#[cfg(test)]
mod tests;
