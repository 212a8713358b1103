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

use super::config::{Activation, NetConfig, PpoConfig};
use super::gae::{StepEnd, advantages};
use super::loss::{clipped_surrogate, value_loss};
use super::net::{ActorCritic, gaussian_entropy, gaussian_log_prob, matrix, values_of, vector};
use super::normalizer::Normalizer;
use super::task::VecTask;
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
        let per = (self.ppo.rollout_len(envs) * envs) as u64;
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
    pub fn of(ends: &[&super::task::EpisodeStats]) -> EpisodeMeans {
        let n = ends.len() as f64;
        let mean = |f: &dyn Fn(&super::task::EpisodeStats) -> f64| {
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
}

/// The environments' ball streams of a run.
pub fn env_rngs(seed: u64, n: usize) -> Vec<ChaCha8Rng> {
    (0..n)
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
            rng: rng::stream(spec.seed, rng::POLICY_STREAM),
            env_rngs: env_rngs(spec.seed, n),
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
    ) -> Result<Trainer<T>, String> {
        let n = task.envs();
        let mut t = Trainer {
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
        self.spec.total_updates(self.task.envs())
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

    /// One PPO update: a rollout of `buffer_size / envs` steps of every environment, GAE, then
    /// `epochs` passes of shuffled minibatches. At a checkpoint boundary (every
    /// `checkpoint_every` updates) the environments start new episodes afterwards.
    pub fn update(&mut self) -> Result<UpdateRow, String> {
        let started = std::time::Instant::now();
        let ppo = self.spec.ppo.clone();
        let (n, d, a_dim) = (self.task.envs(), self.task.obs_dim(), self.task.act_dim());
        let t_len = ppo.rollout_len(n);
        let total_updates = self.total_updates();
        let lr = if ppo.linear_decay {
            ppo.learning_rate * (1.0 - self.updates as f64 / total_updates as f64)
        } else {
            ppo.learning_rate
        };
        let policy = self.policy();
        let std: Vec<f32> = values_of(policy.model.log_std.val().exp());

        // Rollout, time-major: index t * n + i.
        let mut obs = vec![0.0f32; t_len * n * d];
        let mut raw_obs = Vec::with_capacity(t_len * n * d);
        let mut actions = vec![0.0f32; t_len * n * a_dim];
        let mut log_probs = vec![0.0f32; t_len * n];
        let mut values = vec![0.0f32; t_len * n];
        let mut rewards = vec![0.0f32; t_len * n];
        let mut ends = vec![StepEnd::Continues; t_len * n];
        let mut applied = vec![0.0f32; n * a_dim];
        let (mut ep_count, mut ep_return, mut ep_wins) = (0u64, 0.0f64, 0u64);
        let mut physics_resets = 0u64;
        let mut ep_terms = vec![0.0f64; self.task.term_names().len()];
        let mut ep_stats = Vec::new();
        let (mut final_rows, mut final_at): (Vec<f32>, Vec<usize>) = (Vec::new(), Vec::new());
        self.seg_len.iter_mut().for_each(|s| *s = 0);
        let mut timing = Timing::default();
        let mut disc_returns: Vec<f32> = Vec::new();
        let ln_std: f32 = std.iter().map(|s| s.ln()).sum();
        for t in 0..t_len {
            let raw = self.task.observations();
            raw_obs.extend_from_slice(raw);
            let rows = &mut obs[t * n * d..(t + 1) * n * d];
            rows.copy_from_slice(raw);
            rows.chunks_exact_mut(d).for_each(|r| policy.normalize(r));
            let clock = std::time::Instant::now();
            let mean = policy.means(rows, n);
            timing.inference_s += clock.elapsed().as_secs_f64();
            for i in 0..n {
                let mut lp = 0.0f32;
                for k in 0..a_dim {
                    let z = standard_normal(&mut self.rng);
                    let a = mean[i * a_dim + k] + std[k] * z;
                    actions[(t * n + i) * a_dim + k] = a;
                    applied[i * a_dim + k] = a.clamp(-1.0, 1.0);
                    lp += -0.5 * z * z;
                }
                log_probs[t * n + i] = lp - ln_std - 0.5 * a_dim as f32 * 1.837_877_1;
            }
            let clock = std::time::Instant::now();
            self.task.step(&applied, &mut self.env_rngs)?;
            timing.env_s += clock.elapsed().as_secs_f64();
            let mut timeouts = Vec::new();
            for i in 0..n {
                let r = self.task.rewards()[i];
                rewards[t * n + i] = r;
                if ppo.normalize_returns {
                    let acc = &mut self.ret_acc[i];
                    *acc = ppo.gamma * *acc + f64::from(r);
                    disc_returns.push(*acc as f32);
                    if self.task.ends()[i].is_some() {
                        *acc = 0.0;
                    }
                }
                self.ep_return[i] += f64::from(r);
                self.seg_len[i] += 1;
                let k = t * n + i;
                match &self.task.ends()[i] {
                    Some(end) if end.stats.physics_reset => {
                        physics_resets += 1;
                        self.ep_return[i] = 0.0;
                        self.seg_len[i] = 0;
                        // Bootstrapped from the final (last sane) observation, like a timeout.
                        ends[k] = StepEnd::Bootstrap(0.0);
                        timeouts.push(i);
                    }
                    Some(end) => {
                        ep_count += 1;
                        ep_return += self.ep_return[i];
                        ep_wins += u64::from(end.success);
                        ep_stats.push(end.stats.clone());
                        for (s, v) in ep_terms.iter_mut().zip(&end.term_sums) {
                            *s += v;
                        }
                        self.ep_return[i] = 0.0;
                        self.seg_len[i] = 0;
                        if end.terminal {
                            ends[k] = StepEnd::Terminal;
                        } else {
                            // Filled in with the final observation's value after the rollout.
                            ends[k] = StepEnd::Bootstrap(0.0);
                            timeouts.push(i);
                        }
                    }
                    None if t + 1 == t_len => ends[k] = StepEnd::Bootstrap(f32::NAN),
                    None if self.seg_len[i] >= ppo.time_horizon => {
                        self.seg_len[i] = 0;
                        ends[k] = StepEnd::Bootstrap(f32::NAN);
                    }
                    None => {}
                }
            }
            for i in timeouts {
                let start = final_rows.len();
                final_rows.extend_from_slice(self.task.final_observation(i));
                policy.normalize(&mut final_rows[start..]);
                final_at.push(t * n + i);
            }
        }
        // Values in large batches after the rollout: every observation's, the final observations'
        // of timed-out episodes, and the observations after the rollout (for its last cut).
        let clock = std::time::Instant::now();
        policy.values_into(&obs, d, &mut values);
        let mut final_values = vec![0.0f32; final_at.len()];
        policy.values_into(&final_rows, d, &mut final_values);
        for (&k, v) in final_at.iter().zip(final_values) {
            ends[k] = StepEnd::Bootstrap(v);
        }
        let mut next_rows = self.task.observations().to_vec();
        next_rows
            .chunks_exact_mut(d)
            .for_each(|r| policy.normalize(r));
        let mut last_values = vec![0.0f32; n];
        policy.values_into(&next_rows, d, &mut last_values);
        timing.inference_s += clock.elapsed().as_secs_f64();
        // Cuts bootstrap from the value of the next observation: the next step's, or after the
        // rollout the last batch's.
        for t in 0..t_len {
            for i in 0..n {
                if let StepEnd::Bootstrap(v) = &mut ends[t * n + i]
                    && v.is_nan()
                {
                    *v = if t + 1 == t_len {
                        last_values[i]
                    } else {
                        values[(t + 1) * n + i]
                    };
                }
            }
        }
        self.steps += (t_len * n) as u64;
        self.episodes += ep_count;
        if ppo.normalize_observations {
            self.norm.update(&raw_obs);
        }

        if ppo.normalize_returns {
            self.ret_norm.update(&disc_returns);
            let scale = (1.0 / (self.ret_norm.variance(0) + 1e-8).sqrt()) as f32;
            rewards.iter_mut().for_each(|r| *r *= scale);
        }

        let learn_clock = std::time::Instant::now();
        // GAE per environment (env-major scratch).
        let mut adv = vec![0.0f32; t_len * n];
        let (mut r_e, mut v_e, mut e_e, mut a_e) = (
            vec![0.0; t_len],
            vec![0.0; t_len],
            vec![StepEnd::Continues; t_len],
            vec![0.0; t_len],
        );
        for i in 0..n {
            for t in 0..t_len {
                r_e[t] = rewards[t * n + i];
                v_e[t] = values[t * n + i];
                e_e[t] = ends[t * n + i];
            }
            let (g, l) = (ppo.gamma as f32, ppo.gae_lambda as f32);
            advantages(&r_e, &v_e, &e_e, g, l, &mut a_e);
            for t in 0..t_len {
                adv[t * n + i] = a_e[t];
            }
        }
        let returns: Vec<f32> = adv.iter().zip(&values).map(|(a, v)| a + v).collect();
        let explained_variance = explained_variance(&values, &returns);

        // Minibatch updates.
        let total = t_len * n;
        let batches = (total / ppo.batch_size).max(1);
        let mut order: Vec<usize> = (0..total).collect();
        let mut sums = [0.0f64; 5];
        let mut count = 0.0;
        for _ in 0..ppo.epochs {
            for k in (1..total).rev() {
                let j = self.rng.random_range(0..=k);
                order.swap(k, j);
            }
            for b in 0..batches {
                let idx = &order[b * ppo.batch_size..((b + 1) * ppo.batch_size).min(total)];
                let m = self.minibatch(
                    idx, &obs, &actions, &log_probs, &values, &adv, &returns, d, a_dim, lr,
                );
                for (s, x) in sums.iter_mut().zip(m) {
                    *s += x;
                }
                count += 1.0;
            }
        }
        timing.learn_s = learn_clock.elapsed().as_secs_f64();
        self.updates += 1;
        if self
            .updates
            .is_multiple_of(self.spec.checkpoint_every.max(1))
        {
            self.boundary()?;
        }
        let per_ep = |x: f64| {
            if ep_count > 0 {
                x / ep_count as f64
            } else {
                f64::NAN
            }
        };
        Ok(UpdateRow {
            update: self.updates,
            env_steps: self.steps,
            episodes: self.episodes,
            rollout_episodes: ep_count,
            mean_return: per_ep(ep_return),
            physics_resets,
            success_rate: per_ep(ep_wins as f64),
            episode: EpisodeMeans::of(&ep_stats.iter().collect::<Vec<_>>()),
            mean_terms: ep_terms.into_iter().map(per_ep).collect(),
            policy_loss: sums[0] / count,
            value_loss: sums[1] / count,
            entropy: sums[2] / count,
            approx_kl: sums[3] / count,
            clip_fraction: sums[4] / count,
            explained_variance,
            learning_rate: lr,
            steps_per_second: total as f64 / started.elapsed().as_secs_f64(),
            timing: Timing {
                total_s: started.elapsed().as_secs_f64(),
                ..timing
            },
        })
    }

    /// One gradient step on the samples `idx`; returns (policy loss, value loss, entropy,
    /// approx KL, clip fraction).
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
    ) -> [f64; 5] {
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
        let obs_t = matrix(gather(obs, d), b, d, dev);
        let act_t = matrix(gather(actions, a_dim), b, a_dim, dev);
        let old_lp = vector(gather(log_probs, 1), dev);
        let old_v = vector(gather(values, 1), dev);
        let ret = vector(gather(returns, 1), dev);
        let adv_t = vector(a, dev);

        let samples = Samples {
            obs: obs_t,
            actions: act_t,
            old_log_probs: old_lp,
            old_values: old_v,
            returns: ret,
            advantages: adv_t,
        };
        let (terms, mut grads) =
            loss_gradients(&self.model, samples, ppo, self.spec.net.activation);
        clip_global_norm(&mut grads, &self.model, ppo.max_grad_norm as f32);
        // The optimiser takes the model by value; the clone shares its tensors.
        self.model = self.optim.step(lr, self.model.clone(), grads);
        terms.map(|t| f64::from(values_of(t)[0]))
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

/// A policy for acting: the networks without gradients and the normaliser they were trained with.
#[derive(Clone, Debug)]
pub struct Policy {
    /// The networks.
    pub model: ActorCritic,
    /// Observation normalisation, applied before the networks.
    pub norm: Normalizer,
    /// Hidden activation.
    pub activation: Activation,
    device: Device,
}

impl Policy {
    /// Builds a policy from its parts.
    pub fn from_parts(model: ActorCritic, norm: Normalizer, activation: Activation) -> Policy {
        let device = model.log_std.device();
        Policy {
            model,
            norm,
            activation,
            device,
        }
    }

    /// Observation values per row.
    pub fn obs_dim(&self) -> usize {
        self.norm.dim()
    }

    /// Action values per row.
    pub fn act_dim(&self) -> usize {
        self.model.log_std.val().dims()[0]
    }

    /// Normalises one observation row in place.
    pub fn normalize(&self, row: &mut [f32]) {
        self.norm.apply(row);
    }

    /// Action means for `n` normalised rows.
    pub fn means(&self, rows: &[f32], n: usize) -> Vec<f32> {
        let d = rows.len() / n.max(1);
        values_of(
            self.model
                .mean(matrix(rows.to_vec(), n, d, &self.device), self.activation),
        )
    }

    /// Values of normalised rows of `d` values, into `out` (one per row), in batches of 4096.
    pub fn values_into(&self, rows: &[f32], d: usize, out: &mut [f32]) {
        const CHUNK: usize = 4096;
        for (src, dst) in rows.chunks(CHUNK * d).zip(out.chunks_mut(CHUNK)) {
            let n = src.len() / d;
            let x = matrix(src.to_vec(), n, d, &self.device);
            dst.copy_from_slice(&values_of(self.model.values(x, self.activation)));
        }
    }

    /// Means and values for `n` normalised rows.
    pub fn forward(&self, rows: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
        let d = rows.len() / n.max(1);
        let x = matrix(rows.to_vec(), n, d, &self.device);
        let mean = self.model.mean(x.clone(), self.activation);
        let value = self.model.values(x, self.activation);
        (values_of(mean), values_of(value))
    }

    /// The deterministic actions (the Gaussian's means, clipped to [-1, 1]) for `n` raw
    /// observation rows.
    pub fn act(&self, raw: &[f32], n: usize) -> Vec<f32> {
        let mut rows = raw.to_vec();
        let d = rows.len() / n.max(1);
        rows.chunks_exact_mut(d).for_each(|r| self.normalize(r));
        let x = matrix(rows, n, d, &self.device);
        let mut a = values_of(self.model.mean(x, self.activation));
        a.iter_mut().for_each(|v| *v = v.clamp(-1.0, 1.0));
        a
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::toy::PointReach;

    /// The minibatch step's two graphs give every parameter exactly the gradient of the summed
    /// loss in one graph.
    #[test]
    fn the_policy_and_value_graphs_give_the_summed_loss_gradients_exactly() {
        let device = Device::flex().autodiff();
        let net = NetConfig {
            hidden: vec![32, 32],
            activation: Activation::Tanh,
            ..NetConfig::default()
        };
        let (b, d, a) = (64, 7, 3);
        let mut r = rng::stream(5, "split gradients");
        let model = ActorCritic::new(&net, d, a, &mut r, &device);
        let mut col = |n: usize, lo: f32, hi: f32| -> Vec<f32> {
            (0..n).map(|_| r.random_range(lo..hi)).collect()
        };
        let (o, act) = (col(b * d, -2.0, 2.0), col(b * a, -1.0, 1.0));
        let (lp, v) = (col(b, -4.0, -2.0), col(b, -1.0, 1.0));
        let (ret, adv) = (col(b, -1.0, 1.0), col(b, -1.0, 1.0));
        let samples = || Samples {
            obs: matrix(o.clone(), b, d, &device),
            actions: matrix(act.clone(), b, a, &device),
            old_log_probs: vector(lp.clone(), &device),
            old_values: vector(v.clone(), &device),
            returns: vector(ret.clone(), &device),
            advantages: vector(adv.clone(), &device),
        };
        let ppo = PpoConfig {
            clip_value_loss: true,
            entropy_coef: 0.01,
            ..PpoConfig::default()
        };
        let (_, split) = loss_gradients(&model, samples(), &ppo, net.activation);

        let s = samples();
        let clip = ppo.clip as f32;
        let log_std = model.log_std.val();
        let new_lp = gaussian_log_prob(
            model.mean(s.obs.clone(), net.activation),
            log_std.clone(),
            s.actions,
        );
        let (pg, _) = clipped_surrogate(new_lp, s.old_log_probs, s.advantages, clip);
        let values = model.values(s.obs, net.activation);
        let vl = value_loss(values, s.old_values, s.returns, Some(clip));
        let loss = pg + vl.mul_scalar(ppo.value_coef as f32)
            - gaussian_entropy(log_std).mul_scalar(ppo.entropy_coef as f32);
        let joint = GradientsParams::from_grads(loss.backward(), &model);

        for (id, rank) in param_ids(&model) {
            let (x, y) = match rank {
                2 => (
                    split.get::<2>(id).map(values_of),
                    joint.get::<2>(id).map(values_of),
                ),
                _ => (
                    split.get::<1>(id).map(values_of),
                    joint.get::<1>(id).map(values_of),
                ),
            };
            let (x, y) = (x.expect("a split gradient"), y.expect("a joint gradient"));
            assert!(
                y.iter().any(|g| *g != 0.0),
                "parameter {id}: a zero gradient tests nothing"
            );
            assert_eq!(x, y, "parameter {id}");
        }
    }

    /// Small networks and buffers for the built-in task.
    pub(crate) fn toy_spec(total_steps: u64) -> TrainSpec {
        TrainSpec {
            ppo: PpoConfig {
                buffer_size: 2048,
                batch_size: 256,
                epochs: 4,
                learning_rate: 1e-3,
                gamma: 0.99,
                ..PpoConfig::default()
            },
            net: NetConfig {
                hidden: vec![64, 64],
                activation: Activation::Tanh,
                ..NetConfig::default()
            },
            seed: 11,
            total_steps,
            checkpoint_every: 4,
        }
    }

    pub(crate) fn toy(n: usize) -> PointReach {
        let mut rngs = env_rngs(0, n);
        PointReach::new(n, &mut rngs)
    }

    /// The rows without the wall-clock column.
    fn comparable(rows: &[UpdateRow]) -> Vec<UpdateRow> {
        rows.iter()
            .map(|r| UpdateRow {
                steps_per_second: 0.0,
                timing: Timing::default(),
                ..r.clone()
            })
            .collect()
    }

    fn run(t: &mut Trainer<PointReach>) -> Vec<UpdateRow> {
        let mut rows = Vec::new();
        while !t.finished() {
            rows.push(t.update().expect("update"));
        }
        rows
    }

    #[test]
    fn ppo_solves_the_point_task_within_24k_steps() {
        let mut t = Trainer::new(toy_spec(24_000), toy(16), &Device::flex()).expect("trainer");
        let rows = run(&mut t);
        let first = &rows[0];
        let end = rows.last().unwrap();
        assert!(
            first.success_rate < 0.3,
            "the untrained policy fails: {first:?}"
        );
        assert!(end.success_rate > 0.95, "success {}", end.success_rate);
        assert!(
            end.mean_return > 1.3,
            "return {} (the oracle earns ~1.5)",
            end.mean_return
        );
        assert!(end.explained_variance > 0.5, "{}", end.explained_variance);
    }

    /// The point task with a made-up physics reset cutting environment 0 every 7th step (where
    /// its episode does not end anyway).
    struct Blowing {
        inner: PointReach,
        steps: u64,
        ends: Vec<Option<crate::rl::task::EpisodeEnd>>,
        injected: u64,
        episodes: u64,
    }

    impl VecTask for Blowing {
        fn envs(&self) -> usize {
            self.inner.envs()
        }
        fn obs_dim(&self) -> usize {
            self.inner.obs_dim()
        }
        fn act_dim(&self) -> usize {
            self.inner.act_dim()
        }
        fn term_names(&self) -> Vec<String> {
            self.inner.term_names()
        }
        fn observations(&self) -> &[f32] {
            self.inner.observations()
        }
        fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
            self.inner.reset_all(rngs)
        }
        fn step(&mut self, actions: &[f32], rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
            self.inner.step(actions, rngs)?;
            self.steps += 1;
            self.ends = self.inner.ends().to_vec();
            if self.steps.is_multiple_of(7) && self.ends[0].is_none() {
                self.ends[0] = Some(crate::rl::task::EpisodeEnd {
                    terminal: false,
                    success: false,
                    term_sums: vec![0.0; self.term_names().len()],
                    stats: crate::rl::task::EpisodeStats {
                        physics_reset: true,
                        ..Default::default()
                    },
                });
                self.injected += 1;
            }
            let cut = self.ends.iter().filter(|e| e.is_some()).count() as u64;
            self.episodes +=
                cut - u64::from(self.ends[0].as_ref().is_some_and(|e| e.stats.physics_reset));
            Ok(())
        }
        fn rewards(&self) -> &[f32] {
            self.inner.rewards()
        }
        fn ends(&self) -> &[Option<crate::rl::task::EpisodeEnd>] {
            &self.ends
        }
        fn final_observation(&self, i: usize) -> &[f32] {
            if self.inner.ends()[i].is_some() {
                self.inner.final_observation(i)
            } else {
                let d = self.obs_dim();
                &self.inner.observations()[i * d..(i + 1) * d]
            }
        }
    }

    #[test]
    fn physics_resets_are_counted_apart_and_left_out_of_the_episode_figures() {
        let task = Blowing {
            inner: toy(16),
            steps: 0,
            ends: Vec::new(),
            injected: 0,
            episodes: 0,
        };
        let mut t = Trainer::new(toy_spec(4 * 2048), task, &Device::flex()).expect("trainer");
        let mut rows = Vec::new();
        while !t.finished() {
            rows.push(t.update().expect("update"));
        }
        let resets: u64 = rows.iter().map(|r| r.physics_resets).sum();
        let episodes: u64 = rows.iter().map(|r| r.rollout_episodes).sum();
        assert!(t.task.injected > 10, "{}", t.task.injected);
        assert_eq!(resets, t.task.injected);
        assert_eq!(episodes, t.task.episodes, "only the task's own episodes");
        for r in &rows {
            for v in [
                r.policy_loss,
                r.value_loss,
                r.entropy,
                r.explained_variance,
                r.mean_return,
            ] {
                assert!(v.is_finite(), "{r:?}");
            }
        }
    }

    #[test]
    fn stopping_at_a_checkpoint_and_resuming_equals_the_uninterrupted_run() {
        resume_equals_whole(toy_spec(10 * 2048), "plain");
    }

    #[test]
    fn with_normalised_returns_ppo_still_solves_the_point_task_and_resumes_exactly() {
        let mut spec = toy_spec(24_000);
        spec.ppo.normalize_returns = true;
        let mut t = Trainer::new(spec.clone(), toy(16), &Device::flex()).expect("trainer");
        let rows = run(&mut t);
        let end = rows.last().unwrap();
        assert!(end.success_rate > 0.95, "success {}", end.success_rate);
        // Logged returns stay in reward units (the oracle earns ~1.5).
        assert!(end.mean_return > 1.3, "return {}", end.mean_return);
        let var = t.ret_norm.variance(0);
        assert!(
            t.ret_norm.count > 0.0 && var.is_finite() && var > 0.0,
            "{var}"
        );
        let mut spec = toy_spec(10 * 2048);
        spec.ppo.normalize_returns = true;
        resume_equals_whole(spec, "returns");
    }

    /// A run stopped at a checkpoint and resumed gives the rows and policy of the whole run.
    fn resume_equals_whole(spec: TrainSpec, tag: &str) {
        let dir = std::env::temp_dir().join(format!("soccer_resume_{tag}_{}", std::process::id()));
        let path = dir.join("ckpt.bin");
        let mut whole = Trainer::new(spec.clone(), toy(16), &Device::flex()).unwrap();
        let all = run(&mut whole);

        let mut first = Trainer::new(spec.clone(), toy(16), &Device::flex()).unwrap();
        let mut rows = Vec::new();
        for _ in 0..spec.checkpoint_every {
            rows.push(first.update().unwrap());
        }
        crate::rl::checkpoint::save(&first, &path, "hash").unwrap();
        // Updates past the checkpoint are lost with the stop.
        first.update().unwrap();
        drop(first);
        let mut second =
            crate::rl::checkpoint::resume(&path, toy(16), &Device::flex(), "hash").unwrap();
        rows.extend(run(&mut second));
        assert_eq!(comparable(&rows), comparable(&all));
        let (a, b) = (whole.policy(), second.policy());
        let obs: Vec<f32> = (0..30).map(|k| (k as f32 * 0.37).sin()).collect();
        assert_eq!(a.act(&obs, 10), b.act(&obs, 10), "identical final policies");
        assert_eq!(a.norm, b.norm);
        assert_eq!(whole.ret_norm, second.ret_norm);

        let refused = crate::rl::checkpoint::resume(&path, toy(16), &Device::flex(), "other");
        let message = refused.err().expect("a changed config is refused");
        assert!(message.contains("refusing to resume"), "{message}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_checkpoint_written_and_reread_gives_identical_actions() {
        let dir = std::env::temp_dir().join(format!("soccer_reread_{}", std::process::id()));
        let path = dir.join("ckpt.bin");
        let mut t = Trainer::new(toy_spec(4096), toy(16), &Device::flex()).unwrap();
        run(&mut t);
        crate::rl::checkpoint::save(&t, &path, "hash").unwrap();
        let stored = crate::rl::checkpoint::read(&path).unwrap();
        let back = stored.policy(&Device::flex()).unwrap();
        let obs: Vec<f32> = (0..48).map(|k| (k as f32 * 0.71).cos() * 2.0).collect();
        assert_eq!(t.policy().act(&obs, 16), back.act(&obs, 16));
        assert_eq!(stored.header.counters.updates, 2);
        // The policy alone plays the same, is smaller, and cannot be resumed.
        let alone = dir.join("policy.bin");
        stored.write_policy(&alone).unwrap();
        let policy = crate::rl::checkpoint::read(&alone).unwrap();
        assert!(policy.policy_only() && !stored.policy_only());
        assert_eq!(
            t.policy().act(&obs, 16),
            policy.policy(&Device::flex()).unwrap().act(&obs, 16)
        );
        assert!(std::fs::metadata(&alone).unwrap().len() < std::fs::metadata(&path).unwrap().len());
        let refused = crate::rl::checkpoint::resume(&alone, toy(16), &Device::flex(), "hash");
        assert!(refused.err().is_some_and(|e| e.contains("policy alone")));
        let from =
            crate::rl::checkpoint::init_from(&alone, toy_spec(4096), toy(16), &Device::flex());
        assert!(from.is_ok(), "a run starts from it");
        // A damaged file is refused with its name.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let err = crate::rl::checkpoint::read(&path).err().expect("truncated");
        assert!(
            err.contains("ckpt.bin") && err.contains("truncated"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
