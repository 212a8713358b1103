//! The actor-critic in burn: a Gaussian policy MLP with a learned state-independent log standard
//! deviation, and a value MLP of its own (paper Table III: 3 × 512 hidden units each).
//!
//! Weights are drawn from a seeded ChaCha stream on the CPU (not from the backend's generator), and
//! every parameter gets a fixed id, so the same seed builds the same networks on any backend and a
//! reloaded optimiser state finds its parameters.

use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::tensor::activation::{relu, silu, tanh};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, RngExt};

use super::config::{Activation, Init, NetConfig};

/// ln(2π).
const LN_2PI: f32 = 1.837_877_1;

/// An MLP: linear layers with the activation between them (none after the last).
#[derive(Module, Debug)]
pub struct Mlp {
    /// The layers, input first.
    pub layers: Vec<Linear>,
}

/// The policy and the value network, optimised together.
#[derive(Module, Debug)]
pub struct ActorCritic {
    /// Observation → action means.
    pub policy: Mlp,
    /// Log standard deviation per action.
    pub log_std: Param<Tensor<1>>,
    /// Observation → value.
    pub value: Mlp,
}

/// Parameter ids: policy layers from 0, the log std at 999, value layers from 1000; weight and
/// bias of layer `k` take `2k` and `2k + 1`.
fn param_id(base: u64, layer: usize, bias: bool) -> ParamId {
    ParamId::from(base + 2 * layer as u64 + u64::from(bias))
}

impl Mlp {
    fn new<R: Rng + ?Sized>(
        sizes: &[usize],
        init: Init,
        id_base: u64,
        rng: &mut R,
        device: &Device,
    ) -> Mlp {
        let last = sizes.len() - 2;
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let (fan_in, fan_out) = (w[0], w[1]);
                let (gain, output_gain, xavier) = match init {
                    Init::FanInUniform { gain, output_gain } => (gain, output_gain, false),
                    Init::XavierUniform { gain, output_gain } => (gain, output_gain, true),
                };
                let g = if k == last { output_gain } else { gain };
                let bound = if xavier {
                    g * (6.0 / (fan_in + fan_out) as f64).sqrt()
                } else {
                    g / (fan_in as f64).sqrt()
                };
                let mut draw = |n: usize| -> Vec<f32> {
                    (0..n)
                        .map(|_| (rng.random_range(-1.0..1.0f64) * bound) as f32)
                        .collect()
                };
                let weight = draw(fan_in * fan_out);
                let bias = if xavier {
                    vec![0.0; fan_out]
                } else {
                    draw(fan_out)
                };
                let mut w = Param::from_data(TensorData::new(weight, [fan_in, fan_out]), device);
                w.id = param_id(id_base, k, false);
                let mut b = Param::from_data(TensorData::new(bias, [fan_out]), device);
                b.id = param_id(id_base, k, true);
                Linear {
                    weight: w,
                    bias: Some(b),
                }
            })
            .collect();
        Mlp { layers }
    }

    /// The forward pass: `[batch, in]` → `[batch, out]`.
    pub fn forward(&self, mut x: Tensor<2>, activation: Activation) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if k < last {
                x = match activation {
                    Activation::Swish => silu(x),
                    Activation::Tanh => tanh(x),
                    Activation::Relu => relu(x),
                };
            }
        }
        x
    }
}

impl ActorCritic {
    /// Networks for `obs` inputs and `actions` outputs, drawn from `rng`.
    pub fn new<R: Rng + ?Sized>(
        cfg: &NetConfig,
        obs: usize,
        actions: usize,
        rng: &mut R,
        device: &Device,
    ) -> ActorCritic {
        let sizes = |out: usize| {
            let mut s = vec![obs];
            s.extend(&cfg.hidden);
            s.push(out);
            s
        };
        let policy = Mlp::new(&sizes(actions), cfg.init, 0, rng, device);
        let value = Mlp::new(&sizes(1), cfg.init, 1000, rng, device);
        let mut log_std = Param::from_data(
            TensorData::new(vec![cfg.initial_log_std as f32; actions], [actions]),
            device,
        );
        log_std.id = ParamId::from(999);
        ActorCritic {
            policy,
            log_std,
            value,
        }
    }

    /// Action means `[batch, actions]`.
    pub fn mean(&self, obs: Tensor<2>, activation: Activation) -> Tensor<2> {
        self.policy.forward(obs, activation)
    }

    /// Values `[batch]`.
    pub fn values(&self, obs: Tensor<2>, activation: Activation) -> Tensor<1> {
        let v = self.value.forward(obs, activation);
        let [b, _] = v.dims();
        v.reshape([b])
    }

    /// Number of action values.
    pub fn actions(&self) -> usize {
        self.log_std.dims()[0]
    }
}

/// The log-density of `actions` under N(mean, diag(exp(log_std))²), summed over the action
/// values: Σ_i [−(a_i − μ_i)² / (2σ_i²) − log σ_i − ½ ln 2π]. `[batch]`.
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<1> {
    let [b, a] = mean.dims();
    let log_std = log_std.reshape([1, a]);
    let z = (actions - mean) / log_std.clone().exp();
    let per = z.square().mul_scalar(-0.5) - log_std - LN_2PI / 2.0;
    per.sum_dim(1).reshape([b])
}

/// The entropy of the diagonal Gaussian: Σ_i (log σ_i + ½ (1 + ln 2π)). A scalar tensor `[1]`.
pub fn gaussian_entropy(log_std: Tensor<1>) -> Tensor<1> {
    log_std.add_scalar(0.5 * (1.0 + LN_2PI)).sum()
}

/// Builds a `[rows, cols]` tensor from row-major values.
pub fn matrix(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

/// Builds a `[n]` tensor.
pub fn vector(values: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = values.len();
    Tensor::from_data(TensorData::new(values, [n]), device)
}

/// A tensor's values, row-major.
pub fn values_of<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("f32 tensor")
}

#[cfg(test)]
mod tests {
    use burn::tensor::Device;
    use burn::tensor::activation::sigmoid;

    use super::{values_of, vector};

    /// The scalar sigmoid the backend had before `vendor/burn-flex` (its `sigmoid_f32`).
    fn reference(x: f32) -> f32 {
        if x >= 0.0 {
            1.0 / (1.0 + (-x).exp())
        } else {
            let e = x.exp();
            e / (1.0 + e)
        }
    }

    /// Bit patterns `start, start + stride, ..` below 2^32, through the backend's sigmoid (the
    /// vector path and, for a block with a lane out of its range, the scalar one) against the
    /// scalar reference, bit for bit.
    fn sigmoid_matches_reference(stride: u64) {
        let device = Device::flex();
        let mut bits = 0u64;
        while bits < 1 << 32 {
            let xs: Vec<f32> = (0..1 << 20)
                .map(|i| bits + i * stride)
                .take_while(|&b| b < 1 << 32)
                .map(|b| f32::from_bits(b as u32))
                .collect();
            bits += xs.len() as u64 * stride;
            let got = values_of(sigmoid(vector(xs.clone(), &device)));
            for (x, y) in xs.iter().zip(&got) {
                assert_eq!(
                    y.to_bits(),
                    reference(*x).to_bits(),
                    "sigmoid({x:e}) = {y:e}, the scalar reference {:e}",
                    reference(*x)
                );
            }
        }
    }

    /// Swish's sigmoid is the learner's costliest element-wise step, so `vendor/burn-flex` computes
    /// it four lanes at a time; every result stays the scalar path's (every pinned run too).
    #[test]
    fn the_vendored_sigmoid_gives_the_scalar_bits() {
        // 2^32 / 251 ≈ 17 M patterns: every exponent and sign, many mantissas, NaNs, infinities.
        sigmoid_matches_reference(251);
        let device = Device::flex();
        let specials = vec![
            0.0,
            -0.0,
            88.0,
            -88.0,
            87.99999,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
        ];
        let want: Vec<u32> = specials.iter().map(|&x| reference(x).to_bits()).collect();
        let got = values_of(sigmoid(vector(specials.clone(), &device)));
        assert_eq!(got.iter().map(|y| y.to_bits()).collect::<Vec<_>>(), want);
        // A tensor still held elsewhere (as Swish's `x · sigmoid(x)` holds its input) is not
        // written in place: the copy goes through the same lanes.
        let held = vector(specials.clone(), &device);
        let got = values_of(sigmoid(held.clone()));
        assert_eq!(got.iter().map(|y| y.to_bits()).collect::<Vec<_>>(), want);
        assert_eq!(values_of(held), specials);
    }

    /// Every one of the 2^32 patterns (about a minute; `cargo test --release -- --ignored
    /// every_float`).
    #[test]
    #[ignore]
    fn the_vendored_sigmoid_gives_the_scalar_bits_on_every_float() {
        sigmoid_matches_reference(1);
    }
}
