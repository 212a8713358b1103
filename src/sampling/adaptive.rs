//! The adaptive ball distribution: cells of a partition drawn with weights that follow the
//! training rollouts' outcomes, as training goes (beyond the paper, whose targeted step is a
//! one-off 80/20 phase on the worst cell).
//!
//! ```ron
//! ball: Adaptive((
//!     partition: "quadrants",  // a partition of the scenario
//!     score: FailureRate,      // or LearningProgress
//!     temperature: 0.1,        // β of the rank prioritisation
//!     staleness: 0.3,          // ρ: share that revisits the cells not seen lately
//!     uniform_share: 0.2,      // a floor of draws uniform over the field, always
//!     smoothing: 0.5,          // weight of the newest update in each cell's running rate
//! ))
//! ```
//!
//! After every PPO update the learner hands over the episodes that ended in its rollout: the
//! cell of each one's ball start and whether it scored. Each cell keeps a running success rate
//! (an exponential average over updates, [`AdaptiveState::observe`]); its score is the failure
//! rate (1 − rate) or the learning progress (|fast − slow| of two such averages, ALP-GMM's
//! measure); the weights are Prioritized Level Replay's (Jiang et al. 2021, [`plr_weights`]),
//! mixed with a uniform floor as ALP-GMM keeps one ([`AdaptiveState::weights`]). Until every cell
//! has had an episode, the draws are uniform over the field. The next rollout's resets draw a
//! cell by these weights, then a point uniform in it. The state is stored in checkpoints, so a
//! resumed run draws the same balls; the weights are logged per update (`ball_weight_<cell>`).

use serde::{Deserialize, Serialize};

use crate::config::num::{Positive, Share};

/// The RON form of the adaptive distribution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveSpec {
    /// Name of a partition of the scenario: its cells are what is weighted.
    pub partition: String,
    /// What makes a cell worth training on.
    pub score: AdaptiveScore,
    /// β of the rank prioritisation h(rank) = (1 / rank)^(1/β): small values concentrate on the
    /// top-ranked cells (PLR's 0.1 by default).
    #[serde(default = "default_temperature")]
    pub temperature: Positive,
    /// ρ, the share of the prioritised draws that go by staleness (updates since a cell last
    /// had an episode; PLR's 0.1-0.5, 0.3 by default).
    #[serde(default = "default_staleness")]
    pub staleness: Share,
    /// Share of all draws uniform over the field, whatever the scores (ALP-GMM keeps 20 %; the
    /// default).
    #[serde(default = "default_uniform_share")]
    pub uniform_share: Share,
    /// Weight α of the newest update's success rate in a cell's running rate (0.5 by default);
    /// the learning progress's slow average takes α / 4.
    #[serde(default = "default_smoothing")]
    pub smoothing: Share,
}

fn default_temperature() -> Positive {
    Positive::new(0.1).expect("positive")
}

fn default_staleness() -> Share {
    Share::new(0.3).expect("a share")
}

fn default_uniform_share() -> Share {
    Share::new(0.2).expect("a share")
}

fn default_smoothing() -> Share {
    Share::new(0.5).expect("a share")
}

/// What a cell's score measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum AdaptiveScore {
    /// 1 − the cell's running success rate: train where the policy fails.
    FailureRate,
    /// |fast − slow| running success rates: train where the rate moves (ALP-GMM).
    LearningProgress,
}

/// What the adaptive distribution has learnt of its cells (stored in checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveState {
    /// Updates observed so far.
    pub updates: u64,
    /// Per cell: the running success rate (α); none before its first episode.
    pub fast: Vec<Option<f64>>,
    /// Per cell: the slow running success rate (α / 4); none before its first episode.
    pub slow: Vec<Option<f64>>,
    /// Per cell: the update at which it last had an episode (0 before any).
    pub last_seen: Vec<u64>,
    /// Per cell: episodes seen in all.
    pub episodes: Vec<u64>,
}

impl AdaptiveState {
    /// Nothing seen yet, over `cells` cells.
    pub fn new(cells: usize) -> AdaptiveState {
        AdaptiveState {
            updates: 0,
            fast: vec![None; cells],
            slow: vec![None; cells],
            last_seen: vec![0; cells],
            episodes: vec![0; cells],
        }
    }

    /// Folds in one update's ended episodes, `(cell, scored)` each.
    pub fn observe(&mut self, spec: &AdaptiveSpec, outcomes: &[(usize, bool)]) {
        self.updates += 1;
        let cells = self.fast.len();
        let (mut n, mut goals) = (vec![0u64; cells], vec![0u64; cells]);
        for &(c, scored) in outcomes {
            n[c] += 1;
            goals[c] += u64::from(scored);
        }
        let alpha = spec.smoothing.get();
        for c in 0..cells {
            if n[c] == 0 {
                continue;
            }
            let rate = goals[c] as f64 / n[c] as f64;
            self.fast[c] = Some(running(self.fast[c], rate, alpha));
            self.slow[c] = Some(running(self.slow[c], rate, alpha / 4.0));
            self.last_seen[c] = self.updates;
            self.episodes[c] += n[c];
        }
    }

    /// Each cell's score (none before its first episode).
    pub fn scores(&self, spec: &AdaptiveSpec) -> Vec<Option<f64>> {
        self.fast
            .iter()
            .zip(&self.slow)
            .map(|(f, s)| match spec.score {
                AdaptiveScore::FailureRate => Some(1.0 - (*f)?),
                AdaptiveScore::LearningProgress => Some(((*f)? - (*s)?).abs()),
            })
            .collect()
    }

    /// The cells' draw probabilities: `uniform_share` of them by `areas` (uniform over the
    /// field), the rest by [`plr_weights`]; by `areas` alone until every cell has been seen.
    pub fn weights(&self, spec: &AdaptiveSpec, areas: &[f64]) -> Vec<f64> {
        let total: f64 = areas.iter().sum();
        let uniform: Vec<f64> = areas.iter().map(|a| a / total).collect();
        let Some(scores) = self.scores(spec).into_iter().collect::<Option<Vec<f64>>>() else {
            return uniform;
        };
        let prioritised = plr_weights(
            &scores,
            &self.last_seen,
            self.updates,
            spec.temperature.get(),
            spec.staleness.get(),
        );
        let u = spec.uniform_share.get();
        uniform
            .iter()
            .zip(&prioritised)
            .map(|(a, p)| u * a + (1.0 - u) * p)
            .collect()
    }
}

/// An exponential running average: the first value as it is, then `(1 − α) · old + α · new`.
fn running(old: Option<f64>, new: f64, alpha: f64) -> f64 {
    match old {
        None => new,
        Some(old) => (1.0 - alpha) * old + alpha * new,
    }
}

/// Prioritized Level Replay's replay distribution (Jiang, Grefenstette, Rocktäschel 2021, eq. 1
/// and 2): P = (1 − ρ) · P_S + ρ · P_C, with the rank prioritisation P_S(i) ∝ (1 / rank(S_i))^(1/β)
/// (rank 1 the highest score; ties by cell order) and the staleness P_C(i) ∝ c − C_i (updates
/// since cell i was last seen; uniform when every cell was seen at the last update).
pub fn plr_weights(
    scores: &[f64],
    last_seen: &[u64],
    now: u64,
    temperature: f64,
    staleness: f64,
) -> Vec<f64> {
    let n = scores.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let mut h = vec![0.0; n];
    for (rank, &i) in order.iter().enumerate() {
        h[i] = (1.0 / (rank + 1) as f64).powf(1.0 / temperature);
    }
    let sum_h: f64 = h.iter().sum();
    let stale: Vec<f64> = last_seen.iter().map(|&c| (now - c) as f64).collect();
    let sum_c: f64 = stale.iter().sum();
    (0..n)
        .map(|i| {
            let p_c = if sum_c > 0.0 {
                stale[i] / sum_c
            } else {
                1.0 / n as f64
            };
            (1.0 - staleness) * h[i] / sum_h + staleness * p_c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(score: AdaptiveScore) -> AdaptiveSpec {
        AdaptiveSpec {
            partition: "quadrants".into(),
            score,
            temperature: Positive::new(0.5).expect("positive"),
            staleness: Share::new(0.2).expect("share"),
            uniform_share: Share::new(0.25).expect("share"),
            smoothing: Share::new(0.5).expect("share"),
        }
    }

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-12, "{a:?} against {b:?}");
        }
    }

    #[test]
    fn plr_ranks_by_score_and_revisits_stale_cells() {
        // Scores 0.9, 0.1, 0.5: ranks 1, 3, 2; β = 0.5 gives h = 1, 1/9, 1/4.
        let w = plr_weights(&[0.9, 0.1, 0.5], &[3, 1, 3], 3, 0.5, 0.2);
        let sum_h = 1.0 + 1.0 / 9.0 + 0.25;
        // Staleness: 0, 2, 0 updates since seen.
        let want = [
            0.8 * 1.0 / sum_h,
            0.8 * (1.0 / 9.0) / sum_h + 0.2,
            0.8 * 0.25 / sum_h,
        ];
        close(&w, &want);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Every cell seen at the last update: the staleness part is uniform.
        let fresh = plr_weights(&[0.9, 0.1, 0.5], &[3, 3, 3], 3, 0.5, 0.2);
        close(
            &fresh,
            &[
                0.8 / sum_h + 0.2 / 3.0,
                0.8 / 9.0 / sum_h + 0.2 / 3.0,
                0.8 * 0.25 / sum_h + 0.2 / 3.0,
            ],
        );
    }

    #[test]
    fn weights_follow_a_scripted_outcome_sequence() {
        let s = spec(AdaptiveScore::FailureRate);
        let areas = [1.0, 1.0, 2.0];
        let mut st = AdaptiveState::new(3);
        // Before every cell is seen: uniform over the field, by area.
        close(&st.weights(&s, &areas), &[0.25, 0.25, 0.5]);
        st.observe(&s, &[(0, true), (0, true), (1, false)]);
        close(&st.weights(&s, &areas), &[0.25, 0.25, 0.5]);
        // Update 2: cell 2 scores 1 of 2, cell 0 fails its one episode.
        st.observe(&s, &[(2, true), (2, false), (0, false)]);
        // Running rates: cell 0 1 then 0 → 0.5; cell 1 0; cell 2 0.5.
        assert_eq!(st.fast, vec![Some(0.5), Some(0.0), Some(0.5)]);
        assert_eq!(st.slow, vec![Some(1.0 - 0.125), Some(0.0), Some(0.5)]);
        assert_eq!(st.last_seen, vec![2, 1, 2]);
        assert_eq!(st.episodes, vec![3, 1, 2]);
        // Failure rates 0.5, 1, 0.5: ranks 2, 1, 3 (ties by cell order); staleness 0, 1, 0.
        let sum_h = 1.0 + 0.25 + 1.0 / 9.0;
        let p = [
            0.8 * 0.25 / sum_h,
            0.8 * 1.0 / sum_h + 0.2,
            0.8 * (1.0 / 9.0) / sum_h,
        ];
        let want: Vec<f64> = [0.25, 0.25, 0.5]
            .iter()
            .zip(p)
            .map(|(a, p)| 0.25 * a + 0.75 * p)
            .collect();
        close(&st.weights(&s, &areas), &want);
        // An update without episodes changes no rate, and ages every cell.
        let before = st.clone();
        st.observe(&s, &[]);
        assert_eq!((st.fast.clone(), st.updates), (before.fast, 3));
        // Learning progress: |fast − slow| per cell: 0.375, 0, 0 → cell 0 first.
        let lp = spec(AdaptiveScore::LearningProgress);
        let scores: Vec<f64> = st.scores(&lp).into_iter().flatten().collect();
        close(&scores, &[0.375, 0.0, 0.0]);
        let w = st.weights(&lp, &areas);
        assert!(w[0] > w[1] && w[0] > w[2], "{w:?}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
