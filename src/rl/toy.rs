//! A small built-in task for testing the learner without the physics: a point on the plane that
//! must reach the origin.
//!
//! State: the point p ∈ [-1, 1]², drawn uniformly at every reset. Action a ∈ [-1, 1]²: p moves by
//! 0.1 a. Reward per step: the progress |p_before| − |p_after|, minus 0.01; reaching |p| < 0.1
//! adds 1 and ends the episode (terminal); after 50 steps the episode times out (bootstrapped).
//! Observation: p and the distance |p| (3 values).
//!
//! The return of a solved task is known: heading straight for the origin at full speed earns
//! |p₀| − 0.1 + 1 − 0.01 · steps, about 1.5 on average ([`PointReach::oracle_actions`] does it);
//! a random policy earns about −0.4.

use rand::RngExt;

use super::vec_task::{EpisodeEnd, VecTask};
use crate::rng::ChaCha8Rng;

/// Steps before a timeout.
pub const LIMIT: u32 = 50;
/// Radius of the target, around the origin.
pub const RADIUS: f32 = 0.1;

/// N point-mass environments.
#[derive(Clone, Debug)]
pub struct PointReach {
    pos: Vec<[f32; 2]>,
    steps: Vec<u32>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f32>,
    ends: Vec<Option<EpisodeEnd>>,
    sums: Vec<[f64; 3]>,
}

impl PointReach {
    /// `n` environments, each starting from `rngs[i]`.
    pub fn new(n: usize, rngs: &mut [ChaCha8Rng]) -> PointReach {
        let mut t = PointReach {
            pos: vec![[0.0; 2]; n],
            steps: vec![0; n],
            obs: vec![0.0; 3 * n],
            final_obs: vec![0.0; 3 * n],
            rewards: vec![0.0; n],
            ends: vec![None; n],
            sums: vec![[0.0; 3]; n],
        };
        t.reset_all(rngs).expect("infallible");
        t
    }

    fn place(&mut self, i: usize, rng: &mut ChaCha8Rng) {
        self.pos[i] = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        self.steps[i] = 0;
        self.sums[i] = [0.0; 3];
        self.write_obs(i);
    }

    fn write_obs(&mut self, i: usize) {
        let [x, y] = self.pos[i];
        self.obs[3 * i..3 * i + 3].copy_from_slice(&[x, y, x.hypot(y)]);
    }

    /// The optimal actions for the current observations: full speed straight at the origin.
    pub fn oracle_actions(&self) -> Vec<f32> {
        self.pos
            .iter()
            .flat_map(|&[x, y]| {
                let m = x.abs().max(y.abs()).max(1e-9);
                [-x / m, -y / m]
            })
            .collect()
    }
}

impl VecTask for PointReach {
    fn envs(&self) -> usize {
        self.pos.len()
    }

    fn obs_dim(&self) -> usize {
        3
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn term_names(&self) -> Vec<String> {
        vec!["progress".into(), "time".into(), "reach".into()]
    }

    fn observations(&self) -> &[f32] {
        &self.obs
    }

    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        for (i, rng) in rngs.iter_mut().enumerate().take(self.envs()) {
            self.place(i, rng);
            self.ends[i] = None;
        }
        Ok(())
    }

    fn step(&mut self, actions: &[f32], rngs: &mut [ChaCha8Rng]) -> Result<(), String> {
        for i in 0..self.envs() {
            let [x, y] = self.pos[i];
            let before = x.hypot(y);
            let (ax, ay) = (
                actions[2 * i].clamp(-1.0, 1.0),
                actions[2 * i + 1].clamp(-1.0, 1.0),
            );
            self.pos[i] = [x + 0.1 * ax, y + 0.1 * ay];
            let after = self.pos[i][0].hypot(self.pos[i][1]);
            self.steps[i] += 1;
            let reached = after < RADIUS;
            let terms = [
                f64::from(before - after),
                -0.01,
                if reached { 1.0 } else { 0.0 },
            ];
            self.rewards[i] = terms.iter().sum::<f64>() as f32;
            for (s, t) in self.sums[i].iter_mut().zip(terms) {
                *s += t;
            }
            self.write_obs(i);
            self.ends[i] = if reached || self.steps[i] >= LIMIT {
                Some(EpisodeEnd {
                    terminal: reached,
                    success: reached,
                    term_sums: self.sums[i].to_vec(),
                    stats: super::vec_task::EpisodeStats {
                        decisions: u64::from(self.steps[i]),
                        ..Default::default()
                    },
                })
            } else {
                None
            };
            if self.ends[i].is_some() {
                let (o, f) = (
                    &self.obs[3 * i..3 * i + 3],
                    &mut self.final_obs[3 * i..3 * i + 3],
                );
                f.copy_from_slice(o);
                self.place(i, &mut rngs[i]);
            }
        }
        Ok(())
    }

    fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    fn ends(&self) -> &[Option<EpisodeEnd>] {
        &self.ends
    }

    fn final_observation(&self, i: usize) -> &[f32] {
        &self.final_obs[3 * i..3 * i + 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;

    fn returns(task: &mut PointReach, rngs: &mut [ChaCha8Rng], oracle: bool) -> (f64, f64) {
        let n = task.envs();
        let mut ret = vec![0.0f64; n];
        let (mut total, mut wins, mut episodes) = (0.0, 0.0, 0.0);
        let mut noise = rng::stream(1, "noise");
        for _ in 0..400 {
            let a: Vec<f32> = if oracle {
                task.oracle_actions()
            } else {
                (0..2 * n).map(|_| noise.random_range(-1.0..1.0)).collect()
            };
            task.step(&a, rngs).unwrap();
            for (i, r) in ret.iter_mut().enumerate() {
                *r += f64::from(task.rewards()[i]);
                if let Some(e) = &task.ends()[i] {
                    total += *r;
                    wins += f64::from(u8::from(e.success));
                    episodes += 1.0;
                    *r = 0.0;
                }
            }
        }
        (total / episodes, wins / episodes)
    }

    #[test]
    fn the_oracle_solves_it_and_random_actions_do_not() {
        let mut rngs: Vec<_> = (0..16).map(|i| rng::env_stream(3, "toy", i)).collect();
        let mut task = PointReach::new(16, &mut rngs);
        let (oracle, won) = returns(&mut task, &mut rngs, true);
        assert_eq!(won, 1.0);
        assert!((1.3..1.8).contains(&oracle), "oracle return {oracle}");
        let (random, won) = returns(&mut task, &mut rngs, false);
        assert!(
            random < 0.0 && won < 0.2,
            "random return {random}, success {won}"
        );
    }

    #[test]
    fn a_timeout_is_not_terminal_and_keeps_its_final_observation() {
        let mut rngs: Vec<_> = (0..1).map(|i| rng::env_stream(3, "toy", i)).collect();
        let mut task = PointReach::new(1, &mut rngs);
        let start = task.observations().to_vec();
        // Moving away from the origin never reaches it: the 50th step times out.
        for k in 1..=LIMIT {
            let away = [start[0].signum(), start[1].signum()];
            task.step(&away, &mut rngs).unwrap();
            assert_eq!(task.ends()[0].is_some(), k == LIMIT, "step {k}");
        }
        let end = task.ends()[0].clone().unwrap();
        assert!(!end.terminal && !end.success);
        assert!(
            task.final_observation(0)[2] > start[2] + 1.0,
            "the final point lies far out"
        );
        assert_ne!(
            task.observations(),
            task.final_observation(0),
            "a new episode began"
        );
    }
}
