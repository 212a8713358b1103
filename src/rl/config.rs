//! PPO and network hyper-parameters, read from RON. The defaults are paper Table III (ML-Agents'
//! PPO as the paper configured it); where the paper is silent, ML-Agents' own defaults.

use serde::{Deserialize, Serialize};

/// Hidden-layer activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Activation {
    /// x · sigmoid(x), ML-Agents' default.
    Swish,
    /// tanh, CleanRL's default.
    Tanh,
    /// max(0, x).
    Relu,
}

/// How the weights start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Init {
    /// U(-g/√fan_in, g/√fan_in) for weights and biases: PyTorch's `Linear` default at g = 1.
    FanInUniform {
        /// Gain of the hidden layers.
        gain: f64,
        /// Gain of the output layers (small: near-zero initial actions and values).
        output_gain: f64,
    },
    /// Glorot uniform weights U(-g√(6/(fan_in+fan_out)), ..), zero biases.
    XavierUniform {
        /// Gain of the hidden layers.
        gain: f64,
        /// Gain of the output layers.
        output_gain: f64,
    },
}

/// The policy and value networks (each its own MLP: ML-Agents' `shared_critic: false`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Hidden layer widths (Table III: 3 × 512).
    pub hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// Weight initialisation.
    pub init: Init,
    /// Initial log standard deviation of the Gaussian policy (state-independent, learned).
    pub initial_log_std: f64,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            hidden: vec![512, 512, 512],
            // Measured (`engine bench ppo`): Swish, ML-Agents' choice, doubles the learner's time
            // on the CPU backend (its exp is the cost); see docs/results/performance.md.
            activation: Activation::Relu,
            init: Init::FanInUniform {
                gain: 1.0,
                output_gain: 0.01,
            },
            initial_log_std: 0.0,
        }
    }
}

/// The PPO update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Experiences collected per update, over all environments (Table III: 20480).
    pub buffer_size: usize,
    /// Minibatch size (Table III: 2048).
    pub batch_size: usize,
    /// Passes over the buffer per update (Table III: 3).
    pub epochs: usize,
    /// Adam learning rate at the start (Table III: 3e-4).
    pub learning_rate: f64,
    /// Decay the learning rate linearly to zero over the run's steps (Table III: linear).
    pub linear_decay: bool,
    /// Surrogate clip ε (Table III: 0.2).
    pub clip: f64,
    /// Entropy coefficient β (Table III: 0.005).
    pub entropy_coef: f64,
    /// Value-loss coefficient (ML-Agents: 0.5).
    pub value_coef: f64,
    /// Clip the value loss around the old values by ε, as ML-Agents does.
    pub clip_value_loss: bool,
    /// GAE λ (Table III: 0.95).
    pub gae_lambda: f64,
    /// Discount γ (Table III: 0.995).
    pub gamma: f64,
    /// Longest trajectory segment before the value is bootstrapped (Table III: 1000).
    pub time_horizon: usize,
    /// Global gradient-norm clip (ML-Agents: 0.5).
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch.
    pub normalize_advantages: bool,
    /// Normalise observations with running statistics (Table III: normalized obs.).
    pub normalize_observations: bool,
    /// Beyond Table III: divide every reward by the running standard deviation of the
    /// discounted return (γ above), as Stable-Baselines3's `VecNormalize(norm_reward)` and
    /// CleanRL do, so that the critic's targets are of order one whatever the reward scale (a
    /// +30 goal beside 0.002 per step). The statistics are updated once per rollout from its
    /// returns and stored in checkpoints; logged returns stay in reward units.
    pub normalize_returns: bool,
    /// Adam ε.
    pub adam_epsilon: f64,
    /// Beyond Table III: collect the next update's rollout while this update learns, on two
    /// threads, with the policy this update starts from. Each rollout is then learnt one update
    /// after the policy that collected it (the importance ratio and its clip see that policy's
    /// probabilities, as in any PPO update), and the minibatch shuffles come from a stream per
    /// update. Never across a checkpoint boundary, so a stopped run resumes exactly; one rank
    /// only. Off by default: it changes results. Left out of written configurations when off.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub overlap: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            buffer_size: 20480,
            batch_size: 2048,
            epochs: 3,
            learning_rate: 3e-4,
            linear_decay: true,
            clip: 0.2,
            entropy_coef: 0.005,
            value_coef: 0.5,
            clip_value_loss: true,
            gae_lambda: 0.95,
            gamma: 0.995,
            time_horizon: 1000,
            max_grad_norm: 0.5,
            normalize_advantages: true,
            normalize_observations: true,
            normalize_returns: false,
            adam_epsilon: 1e-5,
            overlap: false,
        }
    }
}

impl NetConfig {
    /// Checks the widths and the numbers of the initialisation; `Err` says what was expected.
    pub fn check(&self) -> Result<(), String> {
        if let Some(w) = self.hidden.iter().find(|&&w| w == 0 || w > 65_536) {
            return Err(format!(
                "hidden widths must lie in 1..=65536, found {w} in {:?}",
                self.hidden
            ));
        }
        if !(self.initial_log_std.is_finite() && (-20.0..=2.0).contains(&self.initial_log_std)) {
            return Err(format!(
                "initial_log_std must be a finite number in [-20, 2], found {}",
                self.initial_log_std
            ));
        }
        let (gain, output_gain) = match self.init {
            Init::FanInUniform { gain, output_gain }
            | Init::XavierUniform { gain, output_gain } => (gain, output_gain),
        };
        for (name, g) in [("gain", gain), ("output_gain", output_gain)] {
            if !(g.is_finite() && g > 0.0 && g <= 100.0) {
                return Err(format!(
                    "init {name} must be a finite number in (0, 100], found {g}"
                ));
            }
        }
        Ok(())
    }
}

impl PpoConfig {
    /// Checks the sizes fit together and every number is finite; `Err` says what was expected.
    pub fn check(&self, envs: usize) -> Result<(), String> {
        for (name, v) in [
            ("learning_rate", self.learning_rate),
            ("clip", self.clip),
            ("entropy_coef", self.entropy_coef),
            ("value_coef", self.value_coef),
            ("gae_lambda", self.gae_lambda),
            ("gamma", self.gamma),
            ("max_grad_norm", self.max_grad_norm),
            ("adam_epsilon", self.adam_epsilon),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} must be a finite number, found {v}"));
            }
        }
        if envs == 0 {
            return Err("expected at least one environment".into());
        }
        if self.buffer_size < envs {
            return Err(format!(
                "buffer_size {} must hold at least one step of each of the {envs} environments",
                self.buffer_size
            ));
        }
        if self.batch_size == 0 || self.epochs == 0 || self.time_horizon == 0 {
            return Err("batch_size, epochs and time_horizon must be at least 1".into());
        }
        let rollout = self.rollout_len(envs) * envs;
        if self.batch_size > rollout {
            return Err(format!(
                "batch_size {} exceeds the {rollout} experiences of one rollout",
                self.batch_size
            ));
        }
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        if !(unit(self.gamma) && unit(self.gae_lambda)) {
            return Err("gamma and gae_lambda must lie in [0, 1]".into());
        }
        if !(self.learning_rate > 0.0 && self.clip > 0.0 && self.adam_epsilon > 0.0) {
            return Err("learning_rate, clip and adam_epsilon must be positive".into());
        }
        if !(self.entropy_coef >= 0.0 && self.value_coef >= 0.0 && self.max_grad_norm > 0.0) {
            return Err("entropy_coef and value_coef must be >= 0, max_grad_norm > 0".into());
        }
        Ok(())
    }

    /// Steps per environment in one rollout: the buffer split over the environments.
    pub fn rollout_len(&self, envs: usize) -> usize {
        (self.buffer_size / envs).max(1)
    }
}
