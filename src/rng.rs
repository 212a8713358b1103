//! Named, seeded random streams.
//!
//! Every random draw in the engine comes from a [`ChaCha8Rng`] built from a seed and a stream
//! name: the seed picks the key, the name picks ChaCha's 64-bit stream (nonce). Two streams of the
//! same seed never overlap, and adding draws to one stream does not shift the others (DESIGN.md).

use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng;

/// Stream of the ball positions a scenario's distribution draws.
pub const BALL_STREAM: &str = "ball";
/// Name of the stream of evaluation trials' start perturbations.
pub const PERTURB_STREAM: &str = "start_perturbation";
/// Stream that draws a frozen dataset's points once, at load time.
pub const FROZEN_STREAM: &str = "frozen_dataset";
/// Stream of the trial draws that check, at load time, that a rejection sampler can succeed.
pub const SUPPORT_CHECK_STREAM: &str = "support_check";

/// The random stream `name` of `seed`.
pub fn stream(seed: u64, name: &str) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream_id(name));
    rng
}

/// Stream of the policy's action noise and the learner's minibatch shuffles.
pub const POLICY_STREAM: &str = "policy";
/// Stream of the networks' initial weights.
pub const INIT_STREAM: &str = "init";
/// Stream of an update's minibatch shuffles when rollouts overlap learning (`ppo.overlap`).
pub const SHUFFLE_STREAM: &str = "minibatch_order";

/// The random stream `name` of environment `env` of `seed` (`"{name}/{env}"`): each environment
/// draws on its own, so results do not depend on how environments are grouped or threaded.
pub fn env_stream(seed: u64, name: &str, env: usize) -> ChaCha8Rng {
    stream(seed, &format!("{name}/{env}"))
}

/// The random stream `name` of update `update` of `seed` (`"{name}/update/{update}"`): a
/// stream that needs no stored state to resume.
pub fn update_stream(seed: u64, name: &str, update: u64) -> ChaCha8Rng {
    stream(seed, &format!("{name}/update/{update}"))
}

/// Where a stream stands, to store in a checkpoint and restore exactly.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RngState {
    /// The key, hex.
    pub seed: String,
    /// The ChaCha stream.
    pub stream: u64,
    /// Position in the stream, in 32-bit words (decimal: it is a u128).
    pub word_pos: String,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &ChaCha8Rng) -> RngState {
        RngState {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    /// The stream at this state; `Err` says what is malformed.
    pub fn restore(&self) -> Result<ChaCha8Rng, String> {
        let bytes = self.seed.as_bytes();
        if bytes.len() != 64 {
            return Err(format!(
                "expected a 64-digit hex seed, found {:?}",
                self.seed
            ));
        }
        let mut seed = [0u8; 32];
        for (k, b) in seed.iter_mut().enumerate() {
            let pair = std::str::from_utf8(&bytes[2 * k..2 * k + 2]).map_err(|e| e.to_string())?;
            *b = u8::from_str_radix(pair, 16)
                .map_err(|_| format!("expected hex digits in the seed, found {pair:?}"))?;
        }
        let pos: u128 = self
            .word_pos
            .parse()
            .map_err(|_| format!("expected a word position, found {:?}", self.word_pos))?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(pos);
        Ok(rng)
    }
}

/// FNV-1a hash of the stream name: stable across builds and platforms, unlike `std`'s hasher.
fn stream_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn same_seed_and_name_give_the_same_draws() {
        let a: Vec<u64> = (0..8)
            .map({
                let mut r = stream(7, "ball");
                move |_| r.random()
            })
            .collect();
        let b: Vec<u64> = (0..8)
            .map({
                let mut r = stream(7, "ball");
                move |_| r.random()
            })
            .collect();
        assert_eq!(a, b);
    }

    #[test]
    fn a_stored_state_continues_the_stream_exactly() {
        let mut r = stream(7, "policy");
        let _: [u64; 5] = std::array::from_fn(|_| r.random());
        let _: u32 = r.random();
        let state = RngState::of(&r);
        let mut back = state.restore().expect("restores");
        let a: Vec<u64> = (0..8).map(|_| r.random()).collect();
        let b: Vec<u64> = (0..8).map(|_| back.random()).collect();
        assert_eq!(a, b);
        let bad = RngState {
            seed: "zz".into(),
            ..state
        };
        assert!(bad.restore().is_err());
    }

    #[test]
    fn different_names_or_seeds_give_different_draws() {
        let first = |seed, name| -> u64 { stream(seed, name).random() };
        assert_ne!(first(7, "ball"), first(7, "policy"));
        assert_ne!(first(7, "ball"), first(8, "ball"));
    }
}
