//! Weak-region diagnosis (paper section III-H): per-cell success rates of an evaluation's rows on
//! one partition, and the cell a selection rule picks.

use serde::{Deserialize, Serialize};

use crate::config::Scenario;
use crate::config::curriculum::SelectionRule;
use crate::eval::TrialRow;
use crate::sampling::{Component, Distribution, Region};
use crate::stats::{Z95, wilson};
use crate::task::rewards::End;

/// One cell's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// Cell name.
    pub cell: String,
    /// Goals.
    pub goals: u64,
    /// Trials.
    pub trials: u64,
    /// Success rate (none without trials).
    pub rate: Option<f64>,
    /// 95 % Wilson interval.
    pub wilson: (f64, f64),
}

/// What a `Diagnose` stage found and chose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// The partition.
    pub partition: String,
    /// The rule, as written.
    pub rule: SelectionRule,
    /// The chosen cell.
    pub chosen: String,
    /// Every cell's results, in the partition's order.
    pub cells: Vec<CellResult>,
}

/// Per-cell results of `rows` (of `scenario`) on `partition`.
pub fn cell_results(
    scenario: &Scenario,
    rows: &[TrialRow],
    partition: &str,
) -> Result<Vec<CellResult>, String> {
    let index = scenario
        .partitions()
        .iter()
        .position(|p| p.name() == partition)
        .ok_or_else(|| format!("the evaluation's scenario has no partition `{partition}`"))?;
    let part = &scenario.partitions()[index];
    Ok(part
        .cells()
        .iter()
        .map(|c| {
            let mine = rows.iter().filter(|r| r.cells[index] == c.name);
            let (mut goals, mut trials) = (0u64, 0u64);
            for r in mine {
                trials += 1;
                goals += u64::from(r.outcome == End::Goal);
            }
            CellResult {
                cell: c.name.clone(),
                goals,
                trials,
                rate: (trials > 0).then(|| goals as f64 / trials as f64),
                wilson: wilson(goals, trials, Z95),
            }
        })
        .collect())
}

/// Applies `rule` to the cells; ties go to the first cell in the partition's order.
pub fn choose(cells: &[CellResult], rule: &SelectionRule) -> Result<String, String> {
    let pick = |min: usize, key: &dyn Fn(&CellResult) -> f64| {
        cells
            .iter()
            .filter(|c| c.trials >= min as u64)
            .fold(None::<&CellResult>, |best, c| match best {
                Some(b) if key(b) <= key(c) => Some(b),
                _ => Some(c),
            })
            .map(|c| c.cell.clone())
            .ok_or_else(|| format!("no cell has at least {min} trials"))
    };
    match rule {
        SelectionRule::LowestSuccessRate { min_trials } => {
            pick(min_trials.get(), &|c| c.rate.unwrap_or(f64::INFINITY))
        }
        SelectionRule::LowestWilsonUpper { min_trials } => pick(min_trials.get(), &|c| c.wilson.1),
        SelectionRule::Named(cell) => cells
            .iter()
            .find(|c| &c.cell == cell)
            .map(|c| c.cell.clone())
            .ok_or_else(|| format!("the partition has no cell `{cell}`")),
    }
}

/// The ball distribution `Chosen(other_cells_share)` stands for: the chosen cell, uniform, with
/// `other_cells_share` of the draws from the partition's other cells.
pub fn chosen_distribution(d: &Diagnosis, other_cells_share: f64) -> Distribution {
    let cell = |cells: Vec<String>| {
        Distribution::Uniform(Region::Cells {
            partition: d.partition.clone(),
            cells,
        })
    };
    let others: Vec<String> = d
        .cells
        .iter()
        .map(|c| c.cell.clone())
        .filter(|c| *c != d.chosen)
        .collect();
    let chosen = cell(vec![d.chosen.clone()]);
    if other_cells_share <= 0.0 || others.is_empty() {
        return chosen;
    }
    let weight = |w: f64| crate::config::num::Positive::new(w).expect("a positive share");
    Distribution::Mixture(vec![
        Component {
            weight: weight(1.0 - other_cells_share.min(1.0 - 1e-9)),
            of: chosen,
        },
        Component {
            weight: weight(other_cells_share),
            of: cell(others),
        },
    ])
}

/// The diagnosis table as text.
pub fn table(d: &Diagnosis) -> String {
    let mut out = format!(
        "{:<16} {:>6} {:>7} {:>8} {:>15}\n",
        d.partition, "goals", "trials", "rate", "Wilson 95 %"
    );
    for c in &d.cells {
        let rate = c
            .rate
            .map_or("-".to_owned(), |r| format!("{:.1}%", 100.0 * r));
        out.push_str(&format!(
            "{:<16} {:>6} {:>7} {:>8} {:>6.1}-{:>5.1} %{}\n",
            c.cell,
            c.goals,
            c.trials,
            rate,
            100.0 * c.wilson.0,
            100.0 * c.wilson.1,
            if c.cell == d.chosen {
                "   <- chosen"
            } else {
                ""
            }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::num::NonZeroUsize;

    fn cell(name: &str, goals: u64, trials: u64) -> CellResult {
        CellResult {
            cell: name.into(),
            goals,
            trials,
            rate: Some(goals as f64 / trials as f64),
            wilson: wilson(goals, trials, Z95),
        }
    }

    #[test]
    fn rules_pick_the_weak_cell() {
        // The paper's Table IV counts: 53, 52, 44, 51 trials.
        let cells = [
            cell("upper_left", 38, 53),
            cell("upper_right", 36, 52),
            cell("lower_left", 29, 44),
            cell("lower_right", 28, 51),
        ];
        let min = |n| NonZeroUsize::new(n).unwrap();
        let lowest = SelectionRule::LowestSuccessRate {
            min_trials: min(10),
        };
        assert_eq!(choose(&cells, &lowest).unwrap(), "lower_right");
        let wilson_rule = SelectionRule::LowestWilsonUpper {
            min_trials: min(10),
        };
        assert_eq!(choose(&cells, &wilson_rule).unwrap(), "lower_right");
        let named = SelectionRule::Named("lower_left".into());
        assert_eq!(choose(&cells, &named).unwrap(), "lower_left");
        // A cell with too few trials is not considered, however bad.
        let few = [cell("a", 0, 3), cell("b", 5, 10)];
        let rule = SelectionRule::LowestSuccessRate { min_trials: min(5) };
        assert_eq!(choose(&few, &rule).unwrap(), "b");
        let rule = SelectionRule::LowestSuccessRate {
            min_trials: min(50),
        };
        assert!(choose(&few, &rule).is_err());
    }
}
