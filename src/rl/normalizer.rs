//! Running observation normalisation, as ML-Agents' `normalize: true`: a running mean and
//! variance per observation value, updated from each rollout's observations, stored with the
//! policy and applied identically in training and evaluation.

use serde::{Deserialize, Serialize};

/// Normalised values are clipped to ±`CLIP` (ML-Agents clips at 5).
pub const CLIP: f32 = 5.0;

/// Running mean and variance per dimension (Chan et al.'s parallel update, in f64).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    /// Samples seen.
    pub count: f64,
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Sum of squared deviations from the mean, per dimension.
    pub m2: Vec<f64>,
}

impl Normalizer {
    /// A normaliser over `dim` values that has seen nothing (identity until updated).
    pub fn new(dim: usize) -> Normalizer {
        Normalizer {
            count: 0.0,
            mean: vec![0.0; dim],
            m2: vec![0.0; dim],
        }
    }

    /// Number of values per row.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Folds in `rows` (row-major, `dim` values each).
    pub fn update(&mut self, rows: &[f32]) {
        self.merge(&Moments::of(rows, self.dim()));
    }

    /// Folds in the moments of a batch (Chan et al.'s pairwise update).
    pub fn merge(&mut self, m: &Moments) {
        let (d, n) = (self.dim(), m.count);
        if d == 0 || n == 0.0 {
            return;
        }
        let total = self.count + n;
        for k in 0..d {
            let delta = m.mean[k] - self.mean[k];
            self.mean[k] += delta * n / total;
            self.m2[k] += m.m2[k] + delta * delta * self.count * n / total;
        }
        self.count = total;
    }

    /// Population variance per dimension (1 before any update).
    pub fn variance(&self, k: usize) -> f64 {
        if self.count > 0.0 {
            self.m2[k] / self.count
        } else {
            1.0
        }
    }

    /// Normalises `row` in place: (x − mean) / √(var + 1e-8), clipped to ±[`CLIP`].
    pub fn apply(&self, row: &mut [f32]) {
        if self.count == 0.0 {
            return;
        }
        for (k, x) in row.iter_mut().enumerate() {
            let z = (f64::from(*x) - self.mean[k]) / (self.variance(k) + 1e-8).sqrt();
            *x = (z as f32).clamp(-CLIP, CLIP);
        }
    }
}

/// A batch's count, mean and sum of squared deviations per dimension (two passes, in f64).
#[derive(Clone, Debug, PartialEq)]
pub struct Moments {
    /// Rows.
    pub count: f64,
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Sum of squared deviations from the mean, per dimension.
    pub m2: Vec<f64>,
}

impl Moments {
    /// The moments of `rows` (row-major, `d` values each).
    pub fn of(rows: &[f32], d: usize) -> Moments {
        if d == 0 || rows.is_empty() {
            return Moments {
                count: 0.0,
                mean: vec![0.0; d],
                m2: vec![0.0; d],
            };
        }
        let n = (rows.len() / d) as f64;
        let mut mean = vec![0.0f64; d];
        for row in rows.chunks_exact(d) {
            for (m, &x) in mean.iter_mut().zip(row) {
                *m += f64::from(x);
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut m2 = vec![0.0f64; d];
        for row in rows.chunks_exact(d) {
            for ((s, &x), m) in m2.iter_mut().zip(row).zip(&mean) {
                let e = f64::from(x) - m;
                *s += e * e;
            }
        }
        Moments { count: n, mean, m2 }
    }

    /// The moments as numbers: count, means, sums of squares.
    pub fn values(&self) -> Vec<f64> {
        let mut v = vec![self.count];
        v.extend(&self.mean);
        v.extend(&self.m2);
        v
    }

    /// The moments of [`Moments::values`].
    pub fn of_values(v: &[f64]) -> Moments {
        let d = (v.len() - 1) / 2;
        Moments {
            count: v[0],
            mean: v[1..1 + d].to_vec(),
            m2: v[1 + d..].to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn batched_updates_match_a_two_pass_computation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let d = 3;
        let rows: Vec<f32> = (0..d * 1000)
            .map(|i| rng.random_range(-1.0..1.0f32) * (i % d + 1) as f32 + (i % d) as f32 * 10.0)
            .collect();
        let mut norm = Normalizer::new(d);
        for chunk in rows.chunks(d * 137) {
            norm.update(chunk);
        }
        for k in 0..d {
            let xs: Vec<f64> = rows
                .iter()
                .skip(k)
                .step_by(d)
                .map(|&x| f64::from(x))
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
            assert!((norm.mean[k] - mean).abs() < 1e-9, "mean {k}");
            assert!((norm.variance(k) - var).abs() < 1e-9, "variance {k}");
        }
        assert_eq!(norm.count, 1000.0);
    }

    #[test]
    fn merging_batch_moments_in_order_equals_updating_with_the_batches() {
        let rows: Vec<f32> = (0..60)
            .map(|k| (k as f32 * 0.37).sin() * 3.0 + 1.0)
            .collect();
        let (mut a, mut b) = (Normalizer::new(3), Normalizer::new(3));
        for chunk in rows.chunks(21) {
            a.update(chunk);
            let m = Moments::of(chunk, 3);
            b.merge(&Moments::of_values(&m.values()));
        }
        assert_eq!(a, b, "bit for bit");
        b.merge(&Moments::of(&[], 3));
        assert_eq!(a, b, "an empty batch changes nothing");
    }

    #[test]
    fn applies_and_clips() {
        let mut norm = Normalizer::new(1);
        norm.update(&[1.0, 3.0]); // mean 2, variance 1
        let mut x = [4.0];
        norm.apply(&mut x);
        assert!((x[0] - 2.0).abs() < 1e-6);
        let mut far = [1000.0];
        norm.apply(&mut far);
        assert_eq!(far[0], CLIP);
        let mut fresh = [7.0];
        Normalizer::new(1).apply(&mut fresh);
        assert_eq!(fresh[0], 7.0, "identity before any update");
    }
}
