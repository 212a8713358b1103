//! Named, seeded random streams.
//!
//! Every random draw in the engine comes from a [`ChaCha8Rng`] built from a seed and a stream
//! name: the seed picks the key, the name picks ChaCha's 64-bit stream (nonce). Two streams of the
//! same seed never overlap, and adding draws to one stream does not shift the others (DESIGN.md).

use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng;

/// Stream of the ball positions a scenario's distribution draws.
pub const BALL_STREAM: &str = "ball";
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
    fn different_names_or_seeds_give_different_draws() {
        let first = |seed, name| -> u64 { stream(seed, name).random() };
        assert_ne!(first(7, "ball"), first(7, "policy"));
        assert_ne!(first(7, "ball"), first(8, "ball"));
    }
}
