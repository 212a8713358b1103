//! Generalised advantage estimation (Schulman et al. 2016) over a rollout of `T` steps of `N`
//! environments, with the three ways a trajectory segment can end:
//! - a terminal state (fall, goal, failure): the next value is 0;
//! - a timeout (the episode was cut by its time limit): the next value is the value of the final
//!   observation, bootstrapped;
//! - a cut without an episode end (the rollout's last step, or the time horizon): the next value is
//!   the value of the next observation, bootstrapped.
//!
//! In every case the λ-recursion stops at the boundary.

/// How step `t` of one environment's trajectory ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEnd {
    /// The episode goes on; the next step belongs to the same segment.
    Continues,
    /// A terminal state: nothing follows.
    Terminal,
    /// A bootstrapped boundary (timeout, horizon or rollout cut); the value of what follows.
    Bootstrap(f32),
}

/// The advantages of paper-standard GAE for one environment's steps in time order:
/// δ_t = r_t + γ V_next − V(s_t), A_t = δ_t + γλ A_{t+1} while the segment continues.
/// `values[t]` is V(s_t); for a continuing step, V_next is `values[t + 1]`, so the last step must
/// not be `Continues`.
///
/// # Panics
/// If the lengths differ or the last step continues.
pub fn advantages(
    rewards: &[f32],
    values: &[f32],
    ends: &[StepEnd],
    gamma: f32,
    lambda: f32,
    out: &mut [f32],
) {
    let t_len = rewards.len();
    assert!(values.len() == t_len && ends.len() == t_len && out.len() == t_len);
    assert!(
        t_len == 0 || ends[t_len - 1] != StepEnd::Continues,
        "the last step must end its segment"
    );
    let mut next_adv = 0.0;
    for t in (0..t_len).rev() {
        let (next_value, carry) = match ends[t] {
            StepEnd::Continues => (values[t + 1], 1.0),
            StepEnd::Terminal => (0.0, 0.0),
            StepEnd::Bootstrap(v) => (v, 0.0),
        };
        let delta = rewards[t] + gamma * next_value - values[t];
        next_adv = delta + gamma * lambda * carry * next_adv;
        out[t] = next_adv;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The definition, summed directly: A_t = Σ_l (γλ)^l δ_{t+l} up to the segment's end.
    fn reference(r: &[f32], v: &[f32], ends: &[StepEnd], g: f32, l: f32) -> Vec<f32> {
        let delta = |t: usize| {
            let next = match ends[t] {
                StepEnd::Continues => v[t + 1],
                StepEnd::Terminal => 0.0,
                StepEnd::Bootstrap(b) => b,
            };
            f64::from(r[t]) + f64::from(g) * f64::from(next) - f64::from(v[t])
        };
        (0..r.len())
            .map(|t| {
                let mut sum = 0.0f64;
                let mut k = t;
                let mut w = 1.0f64;
                loop {
                    sum += w * delta(k);
                    if ends[k] != StepEnd::Continues {
                        break;
                    }
                    w *= f64::from(g) * f64::from(l);
                    k += 1;
                }
                sum as f32
            })
            .collect()
    }

    #[test]
    fn matches_the_direct_sum_on_seeded_random_data_with_dones_and_timeouts() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for case in 0..50 {
            let n = 1 + case % 40;
            let r: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let v: Vec<f32> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut ends: Vec<StepEnd> = (0..n)
                .map(|_| match rng.random_range(0..10) {
                    0 => StepEnd::Terminal,
                    1 => StepEnd::Bootstrap(rng.random_range(-2.0..2.0)),
                    _ => StepEnd::Continues,
                })
                .collect();
            ends[n - 1] = StepEnd::Bootstrap(rng.random_range(-2.0..2.0));
            let mut out = vec![0.0; n];
            advantages(&r, &v, &ends, 0.995, 0.95, &mut out);
            let want = reference(&r, &v, &ends, 0.995, 0.95);
            for (a, b) in out.iter().zip(&want) {
                assert!((a - b).abs() < 1e-4, "case {case}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn hand_computed_three_steps() {
        // γ = 0.5, λ = 0.5: δ = [1 + 0.5·2 − 1, 0 + 0 − 2, 3 + 0.5·4 − 1] = [1, −2, 4].
        let r = [1.0, 0.0, 3.0];
        let v = [1.0, 2.0, 1.0];
        let ends = [
            StepEnd::Continues,
            StepEnd::Terminal,
            StepEnd::Bootstrap(4.0),
        ];
        let mut out = [0.0; 3];
        advantages(&r, &v, &ends, 0.5, 0.5, &mut out);
        // A_2 = 4; A_1 = −2 (terminal: nothing carried); A_0 = 1 + 0.25·(−2) = 0.5.
        assert_eq!(out, [0.5, -2.0, 4.0]);
    }
}
