//! The learner's half of a PPO update: `epochs` passes of shuffled minibatches over a collected
//! rollout, each a gradient step of the clipped-surrogate and value losses (two graphs, one
//! Adam step). It borrows only the networks, the optimiser, the exchange with the other ranks and
//! a shuffle stream, so it can run on its own thread while the environments collect the next
//! rollout ([`super::Trainer::update`] with `overlap`).

use burn::module::ParamId;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::RngExt;

use super::ranks::{all_losses, mean_gradients};
use super::{Collected, TrainSpec};
use crate::rl::collective::Timed;
use crate::rl::config::{Activation, PpoConfig};
use crate::rl::loss::{clipped_surrogate, value_loss};
use crate::rl::net::{ActorCritic, gaussian_entropy, gaussian_log_prob, matrix, values_of, vector};
use crate::rng::ChaCha8Rng;

/// What an update's learning reads and changes, borrowed apart from the environments.
pub(crate) struct Learner<'a> {
    /// The run's settings.
    pub spec: &'a TrainSpec,
    /// The networks, updated in place.
    pub model: &'a mut ActorCritic,
    /// Adam's moments.
    pub optim: &'a mut ModuleOptimizer,
    /// Where the minibatches go.
    pub device: &'a Device,
    /// The other ranks of a data-parallel run.
    pub comm: &'a mut Timed,
    /// The minibatch shuffles' stream.
    pub rng: &'a mut ChaCha8Rng,
}

impl Learner<'_> {
    /// `epochs` passes of shuffled minibatches over the rollout; the mean loss terms.
    pub(super) fn learn(&mut self, c: &Collected, lr: f64) -> Result<LossStats, String> {
        let ppo = self.spec.ppo.clone();
        let (r, adv, returns) = (&c.rollout, &c.advantages[..], &c.returns[..]);
        let (d, a_dim) = (r.obs.len() / returns.len(), r.actions.len() / returns.len());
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
        all_losses(self.comm, sums.mean(count))
    }

    /// One gradient step on the samples `idx` (with every rank's, in a data-parallel run);
    /// returns its loss terms.
    #[allow(clippy::too_many_arguments, reason = "the rollout's columns")]
    pub(crate) fn minibatch(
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
        let dev = self.device;
        let samples = Samples {
            obs: matrix(gather(obs, d), b, d, dev),
            actions: matrix(gather(actions, a_dim), b, a_dim, dev),
            old_log_probs: vector(gather(log_probs, 1), dev),
            old_values: vector(gather(values, 1), dev),
            returns: vector(gather(returns, 1), dev),
            advantages: vector(a, dev),
        };
        let max_norm = ppo.max_grad_norm as f32;
        let (terms, mut grads) = loss_gradients(self.model, samples, ppo, self.spec.net.activation);
        mean_gradients(self.comm, self.model, &mut grads)?;
        clip_global_norm(&mut grads, self.model, max_norm);
        // The optimiser takes the model by value; the clone shares its tensors.
        *self.model = self.optim.step(lr, self.model.clone(), grads);
        Ok(LossStats::from_terms(
            terms.map(|t| f64::from(values_of(t)[0])),
        ))
    }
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
pub(super) struct Samples {
    pub obs: Tensor<2>,
    pub actions: Tensor<2>,
    pub old_log_probs: Tensor<1>,
    pub old_values: Tensor<1>,
    pub returns: Tensor<1>,
    pub advantages: Tensor<1>,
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
pub(super) fn loss_gradients(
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
pub(super) fn param_ids(model: &ActorCritic) -> Vec<(ParamId, usize)> {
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
