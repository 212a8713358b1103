//! Weak-region diagnosis (paper section III-H): per-cell success rates of an evaluation's rows on
//! one partition, and the cell a selection rule picks.

use serde::{Deserialize, Serialize};

use crate::config::Scenario;
use crate::config::curriculum::SelectionRule;
use crate::eval::TrialRow;
use crate::sampling::{Component, Distribution, Region};
use crate::stats::Rate;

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
    /// The holdout evaluation's per-cell results, for `ConfirmedOnHoldout`.
    #[serde(default)]
    pub holdout: Option<Holdout>,
}

/// What the holdout evaluation of a `ConfirmedOnHoldout` rule found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Holdout {
    /// The holdout `Evaluate` stage.
    pub evaluation: String,
    /// Its overall success rate.
    pub overall_rate: f64,
    /// Its per-cell results, in the partition's order.
    pub cells: Vec<CellResult>,
    /// Whether the chosen cell's holdout rate is below the holdout's overall rate.
    pub confirmed: bool,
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
            let r = Rate::of(
                rows.iter()
                    .filter(|r| r.cells[index] == c.name)
                    .map(TrialRow::scored),
            );
            CellResult {
                cell: c.name.clone(),
                goals: r.goals,
                trials: r.trials,
                rate: (r.trials > 0).then_some(r.rate),
                wilson: (r.wilson_lo, r.wilson_hi),
            }
        })
        .collect())
}

/// Applies `rule` to the cells; ties go to the first cell in the partition's order.
/// `holdout` holds the holdout evaluation's cells (same partition, same order) for
/// `ConfirmedOnHoldout`; it returns the chosen cell and, for that rule, the holdout's findings.
pub fn choose(
    cells: &[CellResult],
    rule: &SelectionRule,
    holdout: Option<(&str, &[CellResult])>,
) -> Result<(String, Option<Holdout>), String> {
    let pick = |min: usize, allowed: &dyn Fn(usize) -> bool, key: &dyn Fn(&CellResult) -> f64| {
        cells
            .iter()
            .enumerate()
            .filter(|(k, c)| c.trials >= min as u64 && allowed(*k))
            .fold(None::<&CellResult>, |best, (_, c)| match best {
                Some(b) if key(b) <= key(c) => Some(b),
                _ => Some(c),
            })
            .map(|c| c.cell.clone())
    };
    let none = |min: usize| format!("no cell has at least {min} trials");
    let upper = |c: &CellResult| c.wilson.1;
    match rule {
        SelectionRule::LowestSuccessRate { min_trials } => {
            let m = min_trials.get();
            pick(m, &|_| true, &|c| c.rate.unwrap_or(f64::INFINITY))
                .map(|c| (c, None))
                .ok_or_else(|| none(m))
        }
        SelectionRule::LowestWilsonUpper { min_trials } => {
            let m = min_trials.get();
            pick(m, &|_| true, &upper)
                .map(|c| (c, None))
                .ok_or_else(|| none(m))
        }
        SelectionRule::Named(cell) => cells
            .iter()
            .find(|c| &c.cell == cell)
            .map(|c| (c.cell.clone(), None))
            .ok_or_else(|| format!("the partition has no cell `{cell}`")),
        SelectionRule::ConfirmedOnHoldout { min_trials, .. } => {
            let m = min_trials.get();
            let (name, held) =
                holdout.ok_or("the holdout rule needs the holdout evaluation's cells")?;
            let (goals, trials) = held
                .iter()
                .fold((0, 0), |(g, n), c| (g + c.goals, n + c.trials));
            let overall_rate = goals as f64 / trials.max(1) as f64;
            let weak_there = |k: usize| {
                held.get(k).is_some_and(|h| {
                    h.trials >= m as u64 && h.rate.is_some_and(|r| r < overall_rate)
                })
            };
            let (chosen, confirmed) = match pick(m, &weak_there, &upper) {
                Some(c) => (c, true),
                None => (pick(m, &|_| true, &upper).ok_or_else(|| none(m))?, false),
            };
            Ok((
                chosen,
                Some(Holdout {
                    evaluation: name.to_owned(),
                    overall_rate,
                    cells: held.to_vec(),
                    confirmed,
                }),
            ))
        }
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

/// The rule as a sentence.
pub fn rule_text(rule: &SelectionRule) -> String {
    match rule {
        SelectionRule::LowestSuccessRate { min_trials } => {
            format!("lowest success rate among cells with at least {min_trials} trials")
        }
        SelectionRule::LowestWilsonUpper { min_trials } => format!(
            "lowest upper bound of the 95% Wilson interval among cells with at least \
             {min_trials} trials"
        ),
        SelectionRule::Named(cell) => format!("cell `{cell}` named by hand"),
        SelectionRule::ConfirmedOnHoldout {
            holdout,
            min_trials,
        } => format!(
            "lowest Wilson upper bound among cells with at least {min_trials} trials that the \
             holdout `{holdout}` also finds below its overall rate"
        ),
    }
}

/// One line per cell: name, goals, trials, rate, Wilson interval, holdout rate, chosen mark.
fn cell_lines(d: &Diagnosis) -> Vec<[String; 7]> {
    d.cells
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let rate = |r: Option<f64>| r.map_or("-".to_owned(), |r| format!("{:.1}%", 100.0 * r));
            let held = d.holdout.as_ref().map_or(String::new(), |h| {
                h.cells.get(k).map_or("-".to_owned(), |x| {
                    format!("{}/{} ({})", x.goals, x.trials, rate(x.rate))
                })
            });
            [
                c.cell.clone(),
                c.goals.to_string(),
                c.trials.to_string(),
                rate(c.rate),
                format!("{:.1}-{:.1}%", 100.0 * c.wilson.0, 100.0 * c.wilson.1),
                held,
                if c.cell == d.chosen { "chosen" } else { "" }.to_owned(),
            ]
        })
        .collect()
}

/// The diagnosis table as text.
pub fn table(d: &Diagnosis) -> String {
    let mut out = format!(
        "{:<16} {:>6} {:>7} {:>8} {:>13} {:>16}\n",
        d.partition,
        "goals",
        "trials",
        "rate",
        "Wilson 95 %",
        if d.holdout.is_some() { "holdout" } else { "" }
    );
    for [cell, goals, trials, rate, ci, held, chosen] in cell_lines(d) {
        let mark = if chosen.is_empty() {
            ""
        } else {
            "   <- chosen"
        };
        out.push_str(&format!(
            "{cell:<16} {goals:>6} {trials:>7} {rate:>8} {ci:>13} {held:>16}{mark}\n"
        ));
    }
    out.push_str(&format!("rule: {}\n", rule_text(&d.rule)));
    if let Some(h) = &d.holdout {
        out.push_str(&confirmation(d, h));
        out.push('\n');
    }
    out
}

/// What the holdout said of the choice.
fn confirmation(d: &Diagnosis, h: &Holdout) -> String {
    format!(
        "holdout `{}` (overall {:.1}%): {}",
        h.evaluation,
        100.0 * h.overall_rate,
        if h.confirmed {
            format!("confirms `{}` below its overall rate", d.chosen)
        } else {
            format!(
                "confirms no cell; `{}` is the diagnosed evaluation's own lowest, unconfirmed",
                d.chosen
            )
        }
    )
}

/// The diagnosis table as Markdown, with its rule.
pub fn markdown(d: &Diagnosis) -> String {
    let held = d.holdout.is_some();
    let mut out = format!(
        "| {} | goals | trials | rate | 95% Wilson |{} |\n| --- | ---: | ---: | ---: | --- |{} --- |\n",
        d.partition,
        if held { " holdout | chosen" } else { " chosen" },
        if held { " ---: |" } else { "" }
    );
    for [cell, goals, trials, rate, ci, holdout, chosen] in cell_lines(d) {
        let holdout = if held {
            format!(" {holdout} |")
        } else {
            String::new()
        };
        out.push_str(&format!(
            "| {cell} | {goals} | {trials} | {rate} | {ci} |{holdout} {chosen} |\n"
        ));
    }
    out.push_str(&format!(
        "\nRule: {}. Chosen: `{}`.\n",
        rule_text(&d.rule),
        d.chosen
    ));
    if let Some(h) = &d.holdout {
        out.push_str(&format!("\nThe {}.\n", confirmation(d, h)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::{Z95, wilson};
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
        assert_eq!(choose(&cells, &lowest, None).unwrap().0, "lower_right");
        let wilson_rule = SelectionRule::LowestWilsonUpper {
            min_trials: min(10),
        };
        assert_eq!(choose(&cells, &wilson_rule, None).unwrap().0, "lower_right");
        let named = SelectionRule::Named("lower_left".into());
        assert_eq!(choose(&cells, &named, None).unwrap().0, "lower_left");
        // A cell with too few trials is not considered, however bad.
        let few = [cell("a", 0, 3), cell("b", 5, 10)];
        let rule = SelectionRule::LowestSuccessRate { min_trials: min(5) };
        assert_eq!(choose(&few, &rule, None).unwrap().0, "b");
        let rule = SelectionRule::LowestSuccessRate {
            min_trials: min(50),
        };
        assert!(choose(&few, &rule, None).is_err());
    }

    #[test]
    fn the_holdout_rule_chooses_a_weakness_the_holdout_confirms() {
        let min = |n| NonZeroUsize::new(n).unwrap();
        let rule = SelectionRule::ConfirmedOnHoldout {
            holdout: "held".into(),
            min_trials: min(10),
        };
        // lower_right is the weakest on the diagnosed set, but the holdout (overall 60 %) finds
        // it strong there; lower_left is weak on both.
        let seen = [
            cell("upper_left", 40, 50),
            cell("upper_right", 38, 50),
            cell("lower_left", 25, 50),
            cell("lower_right", 20, 50),
        ];
        let held = [
            cell("upper_left", 30, 50),
            cell("upper_right", 32, 50),
            cell("lower_left", 18, 50),
            cell("lower_right", 40, 50),
        ];
        let (chosen, h) = choose(&seen, &rule, Some(("held", &held))).unwrap();
        assert_eq!(chosen, "lower_left");
        let h = h.unwrap();
        assert!(h.confirmed);
        assert!((h.overall_rate - 0.6).abs() < 1e-12);
        // No cell below the holdout's overall rate with enough trials: unconfirmed fallback.
        let flat = [
            cell("upper_left", 30, 50),
            cell("upper_right", 30, 50),
            cell("lower_left", 30, 50),
            cell("lower_right", 30, 50),
        ];
        let (chosen, h) = choose(&seen, &rule, Some(("held", &flat))).unwrap();
        assert_eq!(chosen, "lower_right");
        assert!(!h.unwrap().confirmed);
        assert!(
            choose(&seen, &rule, None).is_err(),
            "the rule needs its holdout"
        );
    }
}
