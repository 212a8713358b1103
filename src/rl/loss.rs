//! The PPO losses (Schulman et al. 2017, as CleanRL and ML-Agents compute them), on tensors.

use burn::tensor::Tensor;

/// The clipped surrogate policy loss, −mean(min(ρ A, clip(ρ, 1 − ε, 1 + ε) A)) with
/// ρ = exp(log π_new − log π_old), and the ratio ρ itself. `[1]`, `[batch]`.
pub fn clipped_surrogate(
    new_log_prob: Tensor<1>,
    old_log_prob: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> (Tensor<1>, Tensor<1>) {
    let ratio = (new_log_prob - old_log_prob).exp();
    let unclipped = ratio.clone() * advantages.clone();
    let clipped = ratio.clone().clamp(1.0 - clip, 1.0 + clip) * advantages;
    (unclipped.min_pair(clipped).mean().neg(), ratio)
}

/// The value loss ½ mean((V − R)²); clipped as ML-Agents and CleanRL do when `clip` is given:
/// ½ mean(max((V − R)², (V_old + clip(V − V_old, −ε, ε) − R)²)). `[1]`.
pub fn value_loss(
    values: Tensor<1>,
    old_values: Tensor<1>,
    returns: Tensor<1>,
    clip: Option<f32>,
) -> Tensor<1> {
    let plain = (values.clone() - returns.clone()).square();
    let per = match clip {
        None => plain,
        Some(eps) => {
            let clipped = old_values.clone() + (values - old_values).clamp(-eps, eps);
            plain.max_pair((clipped - returns).square())
        }
    };
    per.mean().mul_scalar(0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::net::{gaussian_entropy, gaussian_log_prob, matrix, values_of, vector};
    use burn::tensor::Device;

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-5, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn surrogate_on_hand_computed_values() {
        let d = Device::flex();
        // ratios e^0 = 1, e^0.5 ≈ 1.6487 (clipped to 1.2 for A > 0), e^−0.5 ≈ 0.6065 (clipped to
        // 0.8, but for A < 0 min picks −0.8·... see below).
        let new = vector(vec![0.0, 0.5, -0.5], &d);
        let old = vector(vec![0.0, 0.0, 0.0], &d);
        let adv = vector(vec![1.0, 2.0, -1.0], &d);
        let (loss, ratio) = clipped_surrogate(new, old, adv, 0.2);
        close(&values_of(ratio), &[1.0, 0.5f32.exp(), (-0.5f32).exp()]);
        // per-sample objective: min(1·1, 1·1) = 1; min(1.6487·2, 1.2·2) = 2.4;
        // min(0.6065·−1, 0.8·−1) = −0.8. Loss = −(1 + 2.4 − 0.8)/3.
        close(&values_of(loss), &[-(1.0 + 2.4 - 0.8) / 3.0]);
    }

    #[test]
    fn value_loss_plain_and_clipped() {
        let d = Device::flex();
        let v = || vector(vec![1.0, 3.0], &d);
        let old = || vector(vec![0.0, 2.9], &d);
        let ret = || vector(vec![2.0, 3.0], &d);
        // plain: ½ mean(1, 0) = 0.25
        close(&values_of(value_loss(v(), old(), ret(), None)), &[0.25]);
        // clipped at 0.2: V_clip = [0.2, 3.0]; max(1, 3.24) = 3.24, max(0, 0) = 0 → ½ · 1.62
        close(
            &values_of(value_loss(v(), old(), ret(), Some(0.2))),
            &[0.81],
        );
    }

    #[test]
    fn gaussian_log_prob_and_entropy_on_hand_computed_values() {
        let d = Device::flex();
        let ln2pi = (2.0 * std::f32::consts::PI).ln();
        let mean = matrix(vec![0.0, 1.0], 1, 2, &d);
        let log_std = vector(vec![0.0, 2.0f32.ln()], &d);
        let a = matrix(vec![1.0, 1.0], 1, 2, &d);
        // dim 0: −½·1 − 0 − ½ln2π; dim 1: −0 − ln 2 − ½ln2π
        let want = -0.5 - 2.0f32.ln() - ln2pi;
        close(
            &values_of(gaussian_log_prob(mean, log_std.clone(), a)),
            &[want],
        );
        close(
            &values_of(gaussian_entropy(log_std)),
            &[2.0f32.ln() + (1.0 + ln2pi)],
        );
    }
}
