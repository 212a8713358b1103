//! Figures pooled over seeds, by rliable's method (Agarwal et al., "Deep Reinforcement Learning
//! at the Edge of the Statistical Precipice", NeurIPS 2021): the interquartile mean of the runs'
//! scores, the probability of improvement of one arm over another, and 95 % intervals for both
//! from the stratified bootstrap (runs resampled with replacement within each task), seeded so
//! that a report built twice is the same bytes.
//!
//! Scores are `[task][run]`: one row per task (here, per evaluation scenario), one value per run
//! (seed) in it.

use rand::RngExt;

/// Bootstrap resamples per interval (rliable's `get_interval_estimates` takes 50,000 by default;
/// 10,000 put the interval's ends within about 0.005 of their limit for success rates).
pub const BOOTSTRAP_REPS: usize = 10_000;

/// The interquartile mean of every score of `scores` (all tasks' runs together): the mean of
/// what is left after `⌊n/4⌋` scores are cut from each end of the sorted n, as
/// `scipy.stats.trim_mean(x, 0.25)` (rliable's `aggregate_iqm`). `NaN` without scores.
pub fn iqm(scores: &[Vec<f64>]) -> f64 {
    let mut all: Vec<f64> = scores.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let cut = all.len() / 4;
    let kept = &all[cut..all.len() - cut];
    kept.iter().sum::<f64>() / kept.len() as f64
}

/// The probability that a run of arm `x` scores above a run of arm `y` on the same task (ties
/// count a half), averaged over the tasks: the Mann-Whitney U statistic over `n_x · n_y` per
/// task, as rliable's `probability_of_improvement`. `x` and `y` have the same tasks.
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    assert_eq!(x.len(), y.len(), "the same tasks");
    let per_task = x.iter().zip(y).map(|(xs, ys)| {
        let wins: f64 = xs
            .iter()
            .flat_map(|a| {
                ys.iter().map(move |b| match a.total_cmp(b) {
                    std::cmp::Ordering::Greater => 1.0,
                    std::cmp::Ordering::Equal => 0.5,
                    std::cmp::Ordering::Less => 0.0,
                })
            })
            .sum();
        wins / (xs.len() * ys.len()) as f64
    });
    per_task.sum::<f64>() / x.len() as f64
}

/// `scores` resampled: within each task, as many runs drawn with replacement as it has.
fn resample(scores: &[Vec<f64>], rng: &mut crate::rng::ChaCha8Rng) -> Vec<Vec<f64>> {
    scores
        .iter()
        .map(|runs| {
            (0..runs.len())
                .map(|_| runs[rng.random_range(0..runs.len())])
                .collect()
        })
        .collect()
}

/// The 2.5th and 97.5th percentiles of `values` (linear between order statistics, as numpy's
/// default `percentile`).
fn percentile_95(mut values: Vec<f64>) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let h = q * (values.len() - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        values[lo] + (h - lo as f64) * (values[hi] - values[lo])
    };
    (at(0.025), at(0.975))
}

/// The 95 % stratified-bootstrap percentile interval of `statistic` over `scores`, from `reps`
/// resamples drawn from `rng`.
pub fn bootstrap_interval(
    scores: &[Vec<f64>],
    statistic: impl Fn(&[Vec<f64>]) -> f64,
    reps: usize,
    rng: &mut crate::rng::ChaCha8Rng,
) -> (f64, f64) {
    percentile_95(
        (0..reps)
            .map(|_| statistic(&resample(scores, rng)))
            .collect(),
    )
}

/// The 95 % interval of the probability of improvement of `x` over `y`: each arm's runs
/// resampled within each task, independently of the other's (rliable's
/// `StratifiedIndependentBootstrap`).
pub fn improvement_interval(
    x: &[Vec<f64>],
    y: &[Vec<f64>],
    reps: usize,
    rng: &mut crate::rng::ChaCha8Rng,
) -> (f64, f64) {
    percentile_95(
        (0..reps)
            .map(|_| {
                let (rx, ry) = (resample(x, rng), resample(y, rng));
                probability_of_improvement(&rx, &ry)
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every one of the n^n equally likely resamples of one task's `runs`, each with its
    /// statistic: the exact bootstrap distribution.
    fn exact_bootstrap(runs: &[f64], statistic: impl Fn(&[Vec<f64>]) -> f64) -> Vec<f64> {
        let n = runs.len();
        (0..n.pow(n as u32))
            .map(|mut code| {
                let pick: Vec<f64> = (0..n)
                    .map(|_| {
                        let i = code % n;
                        code /= n;
                        runs[i]
                    })
                    .collect();
                statistic(&[pick])
            })
            .collect()
    }

    #[test]
    fn the_interquartile_mean_cuts_a_quarter_from_each_end() {
        // As scipy.stats.trim_mean(x, 0.25): nothing cut from three, one from each end of four
        // and of seven.
        assert_eq!(iqm(&[vec![0.2, 0.9, 0.4]]), 0.5);
        assert_eq!(iqm(&[vec![0.1, 0.5, 0.3, 0.9]]), 0.4);
        assert!((iqm(&[vec![7.0, 1.0, 3.0], vec![2.0, 6.0, 5.0, 4.0]]) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn the_probability_of_improvement_counts_wins_and_half_ties() {
        // 2 of 4 pairs won, 1 tied: (2 + 0.5) / 4.
        assert_eq!(
            probability_of_improvement(&[vec![0.5, 0.7]], &[vec![0.5, 0.6]]),
            0.625
        );
        assert_eq!(probability_of_improvement(&[vec![0.1]], &[vec![0.9]]), 0.0);
        // Averaged over tasks.
        let p = probability_of_improvement(&[vec![1.0], vec![0.0]], &[vec![0.0], vec![0.0]]);
        assert_eq!(p, 0.75);
    }

    #[test]
    fn the_point_figures_equal_rliables_on_fixed_data() {
        // Five runs of arm x and four of arm y on three tasks; the expected values are rliable
        // 1.2's `metrics.aggregate_iqm` and `metrics.probability_of_improvement` on the same
        // (runs × tasks) matrices.
        let x = [
            vec![0.355, 0.415, 0.305, 0.44, 0.39],
            vec![0.62, 0.58, 0.71, 0.66, 0.60],
            vec![0.10, 0.12, 0.10, 0.09, 0.15],
        ];
        let y = [
            vec![0.32, 0.35, 0.335, 0.30],
            vec![0.60, 0.55, 0.64, 0.69],
            vec![0.08, 0.12, 0.07, 0.11],
        ];
        assert!((iqm(&x) - 0.37277777777777776).abs() < 1e-12, "{}", iqm(&x));
        assert!((iqm(&y) - 0.32916666666666666).abs() < 1e-12, "{}", iqm(&y));
        let p = probability_of_improvement(&x, &y);
        assert!((p - 0.7).abs() < 1e-12, "{p}");
        assert!((probability_of_improvement(&y, &x) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn the_seeded_bootstrap_interval_matches_the_exact_bootstrap_distribution() {
        let runs = [0.30, 0.42, 0.35, 0.60, 0.38];
        let exact = percentile_95(exact_bootstrap(&runs, iqm));
        let mut rng = crate::rng::stream(7, "bootstrap_test");
        let drawn = bootstrap_interval(&[runs.to_vec()], iqm, 40_000, &mut rng);
        assert!(
            (drawn.0 - exact.0).abs() < 0.004,
            "{drawn:?} against {exact:?}"
        );
        assert!(
            (drawn.1 - exact.1).abs() < 0.004,
            "{drawn:?} against {exact:?}"
        );
        let mut again = crate::rng::stream(7, "bootstrap_test");
        assert_eq!(
            bootstrap_interval(&[runs.to_vec()], iqm, 40_000, &mut again),
            drawn
        );
    }
}
