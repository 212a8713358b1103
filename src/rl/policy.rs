//! A trained policy for acting (the networks without gradients and their observation
//! normaliser), and the policy edge where its output becomes the action a task applies.

use burn::tensor::Device;

use super::config::Activation;
use super::net::{ActorCritic, matrix, values_of};
use super::normalizer::Normalizer;

/// The action box: every policy's actions are applied as values in [-ACTION_LIMIT,
/// ACTION_LIMIT]. The ONNX export writes the same bound into its graph.
pub const ACTION_LIMIT: f32 = 1.0;

/// The policy edge, where a policy's output becomes the action a task applies: the Gaussian's
/// sample (in a rollout) or its mean (deterministic play) clipped to the action box. The only
/// clip of the action path ([`crate::task::action`]); the log-probability is taken of the sample
/// before the clip.
pub fn policy_edge(a: f32) -> f32 {
    a.clamp(-ACTION_LIMIT, ACTION_LIMIT)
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

    /// The deterministic actions (the Gaussian's means at the policy edge, [`policy_edge`])
    /// for `n` raw observation rows.
    pub fn act(&self, raw: &[f32], n: usize) -> Vec<f32> {
        let mut rows = raw.to_vec();
        let d = rows.len() / n.max(1);
        rows.chunks_exact_mut(d).for_each(|r| self.normalize(r));
        let x = matrix(rows, n, d, &self.device);
        let mut a = values_of(self.model.mean(x, self.activation));
        a.iter_mut().for_each(|v| *v = policy_edge(*v));
        a
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_policy_edge_clips_to_the_action_box_and_keeps_what_is_inside() {
        assert_eq!(super::policy_edge(-3.0), -1.0);
        assert_eq!(super::policy_edge(1.5), 1.0);
        assert_eq!(super::policy_edge(0.25), 0.25);
        assert_eq!(super::policy_edge(-1.0), -1.0);
    }
}
