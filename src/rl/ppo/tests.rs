//! The learner's tests: the two-graph gradient step, the built-in task solved, resumes.

use super::learn::{Samples, loss_gradients, param_ids};
use super::*;
use crate::rl::loss::{clipped_surrogate, value_loss};
use crate::rl::net::{gaussian_entropy, gaussian_log_prob, matrix, vector};
use crate::rl::toy::PointReach;
use burn::optim::GradientsParams;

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

/// The rows without the wall-clock columns.
pub(super) fn comparable(rows: &[UpdateRow]) -> Vec<UpdateRow> {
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
    ends: Vec<Option<crate::rl::vec_task::EpisodeEnd>>,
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
            self.ends[0] = Some(crate::rl::vec_task::EpisodeEnd {
                terminal: false,
                success: false,
                term_sums: vec![0.0; self.term_names().len()],
                stats: crate::rl::vec_task::EpisodeStats {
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
    fn ends(&self) -> &[Option<crate::rl::vec_task::EpisodeEnd>] {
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

/// `toy_spec` with the next rollout collected while each update learns.
fn overlapped(total_steps: u64) -> TrainSpec {
    let mut spec = toy_spec(total_steps);
    spec.ppo.overlap = true;
    spec
}

#[test]
fn with_overlap_ppo_still_solves_the_point_task_and_resumes_exactly() {
    let mut t = Trainer::new(overlapped(24_000), toy(16), &Device::flex()).expect("trainer");
    let rows = run(&mut t);
    let end = rows.last().unwrap();
    assert!(end.success_rate > 0.95, "success {}", end.success_rate);
    assert!(end.mean_return > 1.3, "return {}", end.mean_return);
    resume_equals_whole(overlapped(10 * 2048), "overlap");
}

/// An overlapped run's second rollout is collected, during the first update, with the first
/// networks and the normaliser of the first rollout: exactly the second rollout of a trainer
/// that collects without learning. Its third, collected during the second update, comes from
/// the networks of one update (the same noise, other actions).
#[test]
fn an_overlapped_run_collects_each_rollout_with_the_networks_one_update_back() {
    let trainer = || Trainer::new(overlapped(4 * 2048), toy(16), &Device::flex()).unwrap();
    let mut o = trainer();
    o.update().unwrap();
    let second = o.pending.take().expect("collected during the first update");

    let mut unlearnt = trainer();
    let mut collect = || {
        let policy = unlearnt.policy();
        unlearnt.collect(&policy).unwrap()
    };
    let _first = collect();
    let also_second = collect();
    let (a, b) = (&second.rollout, &also_second.rollout);
    assert_eq!(a.obs, b.obs);
    assert_eq!(a.actions, b.actions);
    assert_eq!(a.log_probs, b.log_probs);
    assert_eq!(second.returns, also_second.returns);

    o.pending = Some(second);
    o.update().unwrap();
    let third = o
        .pending
        .take()
        .expect("collected during the second update");
    let unlearnt_third = collect();
    assert_ne!(third.rollout.actions, unlearnt_third.rollout.actions);
    assert_eq!(
        third.rollout.actions.len(),
        unlearnt_third.rollout.actions.len()
    );
}

#[test]
fn overlap_is_refused_in_a_data_parallel_run() {
    let handles = crate::rl::collective::virtual_ranks(2, std::time::Duration::from_secs(5));
    let errors: Vec<String> = std::thread::scope(|s| {
        let threads: Vec<_> = handles
            .into_iter()
            .map(|h| {
                s.spawn(move || {
                    Trainer::new_ranked(overlapped(2048), toy(4), &Device::flex(), Box::new(h))
                        .err()
                        .expect("refused")
                })
            })
            .collect();
        threads.into_iter().map(|t| t.join().unwrap()).collect()
    });
    for e in errors {
        assert!(e.contains("ppo.overlap") && e.contains("2 ranks"), "{e}");
    }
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
    let from = crate::rl::checkpoint::init_from(&alone, toy_spec(4096), toy(16), &Device::flex());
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
