//! Data-parallel PPO (DD-PPO's scheme; Wijmans et al. 2020): K ranks, each stepping its own
//! environments, one set of networks.
//!
//! Rank r steps environments r·n .. (r+1)·n of the run (their `ball/{i}` streams, so a rank's
//! episodes are those environments' whatever K is) and draws its action noise and minibatch
//! shuffles from its own stream ([`rank_stream`]; rank 0's is the single-process run's). Every
//! update, the ranks exchange ([`super::super::collective`]) and combine **in rank order**, so
//! every rank computes the same bits:
//! - the observation normaliser folds in each rank's rollout moments, rank after rank (Chan's
//!   update, as one process folds one rollout); the return normaliser likewise;
//! - each minibatch's gradients (each rank's loss is the mean over its own minibatch of
//!   `batch_size` samples, advantages normalised within it) are summed in rank order and
//!   divided by K: the gradient of the mean loss over the K minibatches. Then the global-norm
//!   clip and one Adam step, identical on every rank, so the parameters stay identical;
//! - the log row's episodes are all ranks' (rank order), its losses the mean of the ranks'
//!   means, its explained variance over all ranks' samples.
//!
//! One update thus learns from K × `buffer_size` samples in K × fewer minibatch steps of K
//! times the samples. With K = 1 nothing is exchanged and the arithmetic is the single-process
//! run's exactly.

use burn::module::ParamId;
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};

use super::{LossStats, Tally, Trainer};
use crate::rl::collective::{self, Collective, Timed, gather_f32, gather_f64};
use crate::rl::net::{ActorCritic, values_of};
use crate::rl::normalizer::{Moments, Normalizer};
use crate::rl::vec_task::{EpisodeStats, VecTask};
use crate::rng::{self, ChaCha8Rng, RngState};

/// Rank `rank`'s stream of action noise and shuffles: the run's policy stream for rank 0, a
/// stream of its own for every other.
pub fn rank_stream(seed: u64, rank: usize) -> ChaCha8Rng {
    if rank == 0 {
        rng::stream(seed, rng::POLICY_STREAM)
    } else {
        rng::stream(seed, &format!("{}/rank{rank}", rng::POLICY_STREAM))
    }
}

/// Every rank's streams at the last checkpoint boundary, as rank 0 stores them.
#[derive(Clone, Debug, PartialEq)]
pub struct Streams {
    /// Each rank's policy stream, in rank order.
    pub policy: Vec<RngState>,
    /// Every environment's stream, rank after rank.
    pub envs: Vec<RngState>,
}

/// The values of an [`EpisodeStats`] as a rank sends them.
const STATS_LEN: usize = 12;

fn stats_values(s: &EpisodeStats) -> [f64; STATS_LEN] {
    let p = s.phase_decisions;
    [
        s.decisions as f64,
        f64::from(u8::from(s.fell)),
        f64::from(s.touches),
        f64::from(s.kick_entries),
        p[0] as f64,
        p[1] as f64,
        p[2] as f64,
        p[3] as f64,
        f64::from(u8::from(s.physics_reset)),
        f64::from(u8::from(s.success)),
        s.ball_start.map_or(f64::NAN, |b| b[0]),
        s.ball_start.map_or(f64::NAN, |b| b[1]),
    ]
}

fn stats_of(v: &[f64]) -> EpisodeStats {
    EpisodeStats {
        decisions: v[0] as u64,
        fell: v[1] != 0.0,
        touches: v[2] as u32,
        kick_entries: v[3] as u32,
        phase_decisions: [v[4] as u64, v[5] as u64, v[6] as u64, v[7] as u64],
        physics_reset: v[8] != 0.0,
        success: v[9] != 0.0,
        ball_start: (!v[10].is_nan()).then(|| [v[10], v[11]]),
    }
}

impl Tally {
    /// The tally as numbers (counts are exact in f64 far past any run's).
    fn values(&self) -> Vec<f64> {
        let mut v = vec![
            self.count as f64,
            self.return_sum,
            self.wins as f64,
            self.physics_resets as f64,
        ];
        v.extend(&self.terms);
        for s in &self.stats {
            v.extend(stats_values(s));
        }
        v
    }

    /// Folds in another rank's [`Tally::values`].
    fn absorb(&mut self, v: &[f64]) {
        self.count += v[0] as u64;
        self.return_sum += v[1];
        self.wins += v[2] as u64;
        self.physics_resets += v[3] as u64;
        let t = self.terms.len();
        for (s, x) in self.terms.iter_mut().zip(&v[4..4 + t]) {
            *s += x;
        }
        self.stats
            .extend(v[4 + t..].chunks_exact(STATS_LEN).map(stats_of));
    }
}

impl Normalizer {
    /// Folds in every rank's `moments`, in rank order.
    fn merge_ranks(
        &mut self,
        c: &mut dyn collective::Collective,
        m: Moments,
    ) -> Result<(), String> {
        if c.size() == 1 {
            self.merge(&m);
            return Ok(());
        }
        for part in gather_f64(c, &m.values())? {
            self.merge(&Moments::of_values(&part));
        }
        Ok(())
    }
}

/// The ids and shapes of every parameter, in a fixed order.
fn param_shapes(model: &ActorCritic) -> Vec<(ParamId, Vec<usize>)> {
    let mut out = Vec::new();
    for mlp in [&model.policy, &model.value] {
        for l in &mlp.layers {
            out.push((l.weight.id, l.weight.val().dims().to_vec()));
            if let Some(b) = &l.bias {
                out.push((b.id, b.val().dims().to_vec()));
            }
        }
    }
    out.push((model.log_std.id, model.log_std.val().dims().to_vec()));
    out
}

impl<T: VecTask> Trainer<T> {
    /// Ranks of the run.
    pub fn ranks(&self) -> usize {
        self.comm.size()
    }

    /// This trainer's rank.
    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    /// Folds this rank's rollout observations, and every other rank's, into the normaliser.
    pub(super) fn fold_observations(&mut self, raw: &[f32]) -> Result<(), String> {
        let m = Moments::of(raw, self.norm.dim());
        self.norm.merge_ranks(&mut self.comm, m)
    }

    /// Folds every rank's discounted returns into the return normaliser.
    pub(super) fn fold_returns(&mut self, returns: &[f32]) -> Result<(), String> {
        let m = Moments::of(returns, 1);
        self.ret_norm.merge_ranks(&mut self.comm, m)
    }

    /// This rollout's finished episodes over all ranks (rank order).
    pub(super) fn all_episodes(&mut self, mine: Tally) -> Result<Tally, String> {
        if self.ranks() == 1 {
            return Ok(mine);
        }
        let parts = gather_f64(&mut self.comm, &mine.values())?;
        let mut all = Tally {
            terms: vec![0.0; mine.terms.len()],
            ..Tally::default()
        };
        for p in &parts {
            all.absorb(p);
        }
        Ok(all)
    }

    /// The explained variance over every rank's samples.
    pub(super) fn all_explained_variance(
        &mut self,
        values: &[f32],
        returns: &[f32],
    ) -> Result<f64, String> {
        if self.ranks() == 1 {
            return Ok(super::explained_variance(values, returns));
        }
        let v = gather_f32(&mut self.comm, values)?.concat();
        let r = gather_f32(&mut self.comm, returns)?.concat();
        Ok(super::explained_variance(&v, &r))
    }

    /// Whether any rank asks to stop (every rank must stop at the same checkpoint).
    pub fn any_rank(&mut self, yes: bool) -> Result<bool, String> {
        if self.ranks() == 1 {
            return Ok(yes);
        }
        collective::any(&mut self.comm, yes)
    }

    /// Every rank's streams at the last checkpoint boundary (the same on every rank).
    pub fn all_streams(&mut self) -> Result<Streams, String> {
        let mut mine = vec![RngState::of(&self.rng)];
        mine.extend(self.boundary_rngs.iter().map(RngState::of));
        if self.ranks() == 1 {
            let envs = mine.split_off(1);
            return Ok(Streams { policy: mine, envs });
        }
        let json = serde_json::to_vec(&mine).map_err(|e| e.to_string())?;
        let mut out = Streams {
            policy: Vec::new(),
            envs: Vec::new(),
        };
        for part in self.comm.all_gather(&json)? {
            let mut states: Vec<RngState> =
                serde_json::from_slice(&part).map_err(|e| format!("a rank's streams: {e}"))?;
            let envs = states.split_off(1);
            out.policy.extend(states);
            out.envs.extend(envs);
        }
        Ok(out)
    }
}

/// The mean over ranks of each rank's mean loss terms.
pub(super) fn all_losses(comm: &mut Timed, mine: LossStats) -> Result<LossStats, String> {
    if comm.size() == 1 {
        return Ok(mine);
    }
    let m = [
        mine.policy_loss,
        mine.value_loss,
        mine.entropy,
        mine.approx_kl,
        mine.clip_fraction,
    ];
    let parts = gather_f64(comm, &m)?;
    let k = parts.len() as f64;
    let sum = |j: usize| parts[1..].iter().fold(parts[0][j], |s, p| s + p[j]) / k;
    Ok(LossStats {
        policy_loss: sum(0),
        value_loss: sum(1),
        entropy: sum(2),
        approx_kl: sum(3),
        clip_fraction: sum(4),
    })
}

/// Replaces this rank's minibatch gradients by the mean of every rank's (summed in rank
/// order, then divided by the ranks).
pub(super) fn mean_gradients(
    comm: &mut Timed,
    model: &ActorCritic,
    grads: &mut GradientsParams,
) -> Result<(), String> {
    if comm.size() == 1 {
        return Ok(());
    }
    let shapes = param_shapes(model);
    let mut flat = Vec::new();
    let mut device = None;
    for (id, dims) in &shapes {
        let n: usize = dims.iter().product();
        let g = match dims.len() {
            2 => grads.remove::<2>(*id).map(|g| {
                device.get_or_insert_with(|| g.device());
                values_of(g)
            }),
            _ => grads.remove::<1>(*id).map(|g| {
                device.get_or_insert_with(|| g.device());
                values_of(g)
            }),
        };
        // A parameter the loss does not reach has a zero gradient.
        flat.extend(g.unwrap_or_else(|| vec![0.0; n]));
    }
    let parts = gather_f32(comm, &flat)?;
    let k = parts.len() as f32;
    let mut sum = parts[0].clone();
    for p in &parts[1..] {
        for (s, x) in sum.iter_mut().zip(p) {
            *s += x;
        }
    }
    sum.iter_mut().for_each(|s| *s /= k);
    let device = device.ok_or("no gradients to exchange")?;
    let mut at = 0;
    for (id, dims) in shapes {
        let n: usize = dims.iter().product();
        let data = TensorData::new(sum[at..at + n].to_vec(), dims.clone());
        at += n;
        match dims.len() {
            2 => grads.register(id, Tensor::<2>::from_data(data, &device)),
            _ => grads.register(id, Tensor::<1>::from_data(data, &device)),
        }
    }
    Ok(())
}
