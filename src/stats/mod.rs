//! The statistics the paper reports (section IV): success rates with 95 % Wilson score intervals,
//! means with standard deviations, and the two-sided exact McNemar test on paired outcomes.

/// z for a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `successes` out of `trials` at normal quantile `z`:
/// (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n). `(0, 1)` for no trials.
pub fn wilson(successes: u64, trials: u64, z: f64) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = z * z;
    let centre = p + z2 / (2.0 * n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    let d = 1.0 + z2 / n;
    (
        ((centre - half) / d).max(0.0),
        ((centre + half) / d).min(1.0),
    )
}

/// The two-sided exact McNemar test: with `b` and `c` the two discordant pair counts (a succeeded
/// where b failed, and the reverse), p = min(1, 2 P(X ≤ min(b, c))) for X ~ Binomial(b + c, ½).
/// 1 when there are no discordant pairs.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let k = b.min(c);
    // log C(n, i) built up term by term; the sum in log space (no underflow for large n).
    let ln2n = n as f64 * std::f64::consts::LN_2;
    let mut log_c = 0.0f64;
    let mut terms = Vec::with_capacity(k as usize + 1);
    for i in 0..=k {
        if i > 0 {
            log_c += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        terms.push(log_c - ln2n);
    }
    let max = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let tail = max.exp() * terms.iter().map(|t| (t - max).exp()).sum::<f64>();
    (2.0 * tail).min(1.0)
}

/// Successes out of trials, with the 95 % Wilson interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Rate {
    /// Goals.
    pub goals: u64,
    /// Trials.
    pub trials: u64,
    /// goals / trials (0 without trials).
    pub rate: f64,
    /// Lower end of the 95 % Wilson interval.
    pub wilson_lo: f64,
    /// Upper end of the 95 % Wilson interval.
    pub wilson_hi: f64,
}

impl Rate {
    /// The rate of successes among `outcomes` (true for a success).
    pub fn of(outcomes: impl IntoIterator<Item = bool>) -> Rate {
        let (mut goals, mut trials) = (0, 0);
        for scored in outcomes {
            trials += 1;
            goals += u64::from(scored);
        }
        Rate::new(goals, trials)
    }

    /// `goals` out of `trials`.
    pub fn new(goals: u64, trials: u64) -> Rate {
        let (wilson_lo, wilson_hi) = wilson(goals, trials, Z95);
        Rate {
            goals,
            trials,
            rate: if trials == 0 {
                0.0
            } else {
                goals as f64 / trials as f64
            },
            wilson_lo,
            wilson_hi,
        }
    }
}

/// Mean and population standard deviation.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MeanSd {
    /// How many values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Their population standard deviation.
    pub sd: f64,
}

impl MeanSd {
    /// Mean and standard deviation of `values`; none when there are none.
    pub fn of(values: &[f64]) -> Option<MeanSd> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        Some(MeanSd {
            n: values.len(),
            mean,
            sd: var.sqrt(),
        })
    }
}

/// The four counts of paired outcomes (the same positions in the same order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Pairs {
    /// Both succeeded.
    pub both: u64,
    /// Only the first succeeded.
    pub only_a: u64,
    /// Only the second succeeded.
    pub only_b: u64,
    /// Neither succeeded.
    pub neither: u64,
}

impl Pairs {
    /// Counts the pairs of two equally long outcome sequences; `None` when the lengths differ.
    pub fn of(
        a: impl ExactSizeIterator<Item = bool>,
        b: impl ExactSizeIterator<Item = bool>,
    ) -> Option<Pairs> {
        if a.len() != b.len() {
            return None;
        }
        let mut p = Pairs {
            both: 0,
            only_a: 0,
            only_b: 0,
            neither: 0,
        };
        for (x, y) in a.zip(b) {
            match (x, y) {
                (true, true) => p.both += 1,
                (true, false) => p.only_a += 1,
                (false, true) => p.only_b += 1,
                (false, false) => p.neither += 1,
            }
        }
        Some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_the_paper() {
        // Table IV: 131/200 → 58.7 %-71.7 %.
        let (lo, hi) = wilson(131, 200, Z95);
        assert!(
            (lo - 0.587).abs() < 5e-4 && (hi - 0.717).abs() < 5e-4,
            "{lo} {hi}"
        );
    }

    #[test]
    fn wilson_edge_cases() {
        let (lo, hi) = wilson(0, 40, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.0876).abs() < 5e-4, "{hi}");
        let (lo, hi) = wilson(40, 40, Z95);
        assert!((lo - 0.9124).abs() < 5e-4, "{lo}");
        assert_eq!(hi, 1.0);
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn mcnemar_matches_the_paper() {
        // Section IV-C: 32 vs 46 discordant pairs → p = 0.141; Table VI: 18 vs 3 → p = 0.0015.
        assert!(
            (mcnemar_exact(32, 46) - 0.141).abs() < 5e-4,
            "{}",
            mcnemar_exact(32, 46)
        );
        assert!(
            (mcnemar_exact(18, 3) - 0.0015).abs() < 5e-5,
            "{}",
            mcnemar_exact(18, 3)
        );
        assert_eq!(mcnemar_exact(3, 18), mcnemar_exact(18, 3), "symmetric");
    }

    #[test]
    fn pairs_count_each_combination() {
        let a = [true, true, false, false, true];
        let b = [true, false, true, false, false];
        let p = Pairs::of(a.into_iter(), b.into_iter()).unwrap();
        assert_eq!((p.both, p.only_a, p.only_b, p.neither), (1, 2, 1, 1));
        assert!(Pairs::of([true].into_iter(), [].into_iter()).is_none());
    }

    #[test]
    fn mcnemar_edge_cases() {
        assert_eq!(mcnemar_exact(0, 0), 1.0, "no discordant pairs");
        assert_eq!(mcnemar_exact(5, 5), 1.0, "balanced");
        assert!((mcnemar_exact(0, 1) - 1.0).abs() < 1e-12);
        assert!((mcnemar_exact(0, 10) - 2.0 / 1024.0).abs() < 1e-12);
        let huge = mcnemar_exact(400_000, 600_000);
        assert!(huge < 1e-300 || huge == 0.0, "no NaN for large n: {huge}");
        assert!(!huge.is_nan());
    }
}

pub mod pooled;
