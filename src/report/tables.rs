//! The numbers of a report, every one computed from stored per-trial rows (paper section IV):
//! success rates with Wilson intervals, per-cell rates and their spread on every partition of the
//! evaluation's scenario (the shipped scenarios define the paper's quadrants, its front/behind
//! split at x = -1.3 and its four equal-width y bands of section IV-D), per-position counts
//! (Table V), and paired comparisons with the exact McNemar test (Tables IV and VI).

use serde::Serialize;

use crate::config::Scenario;
use crate::diagnose::Diagnosis;
use crate::eval::TrialRow;
use crate::sampling::Distribution;
pub use crate::stats::{MeanSd, Rate};
use crate::stats::{Pairs, mcnemar_exact};
use crate::task::rewards::End;

/// One cell's rate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Labelled {
    /// The cell.
    pub label: String,
    /// Its rate.
    pub rate: Rate,
}

/// Per-cell rates of one partition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PartitionRates {
    /// The partition.
    pub partition: String,
    /// Every cell, in the partition's order.
    pub cells: Vec<Labelled>,
    /// Population standard deviation of the cell rates in percentage points, over the cells with
    /// trials (the paper's "Reg. SD"); none with fewer than two such cells.
    pub sd_points: Option<f64>,
}

/// Everything a report says of one evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalStats {
    /// The stage.
    pub stage: String,
    /// What played, as the curriculum names it.
    pub controller: String,
    /// The evaluation scenario.
    pub scenario: String,
    /// Time limit per trial, seconds.
    pub time_limit_s: f64,
    /// All trials.
    pub overall: Rate,
    /// Trials that ended in a fall.
    pub falls: u64,
    /// Trials that ran out of time.
    pub timeouts: u64,
    /// Trials that ended in another failure (ball out of play).
    pub failures: u64,
    /// Time over the successful trials, seconds.
    pub success_time_s: Option<MeanSd>,
    /// Per-cell rates, one entry per partition of the scenario.
    pub partitions: Vec<PartitionRates>,
    /// Per-position rates when the protocol repeats a finite set of positions (Table V).
    pub positions: Option<Vec<Position>>,
}

/// One position of a fixed set and its rate over the rounds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Position {
    /// Its label (`P1`), or `#k` for an unnamed one.
    pub label: String,
    /// Ball x, metres.
    pub x: f64,
    /// Ball y, metres.
    pub y: f64,
    /// Goals out of rounds.
    pub rate: Rate,
}

/// Statistics of one evaluation's rows.
pub fn eval_stats(
    stage: &str,
    controller: String,
    scenario: &Scenario,
    time_limit_s: f64,
    rows: &[TrialRow],
) -> EvalStats {
    let count = |o: End| rows.iter().filter(|r| r.outcome == o).count() as u64;
    let times: Vec<f64> = rows
        .iter()
        .filter(|r| r.scored())
        .map(|r| r.time_s)
        .collect();
    EvalStats {
        stage: stage.to_owned(),
        controller,
        scenario: scenario.name().to_owned(),
        time_limit_s,
        overall: Rate::of(rows.iter().map(TrialRow::scored)),
        falls: count(End::Fall),
        timeouts: count(End::Timeout),
        failures: count(End::Failure),
        success_time_s: MeanSd::of(&times),
        partitions: scenario
            .partitions()
            .iter()
            .enumerate()
            .map(|(k, part)| partition_rates(part.name(), &part.cell_names(), k, rows))
            .collect(),
        positions: positions(scenario, rows),
    }
}

/// Rates per cell of partition number `index` (the rows' `cells[index]`).
pub fn partition_rates(
    partition: &str,
    cell_names: &[String],
    index: usize,
    rows: &[TrialRow],
) -> PartitionRates {
    let cells: Vec<Labelled> = cell_names
        .iter()
        .map(|c| Labelled {
            label: c.clone(),
            rate: Rate::of(
                rows.iter()
                    .filter(|r| r.cells.get(index) == Some(c))
                    .map(TrialRow::scored),
            ),
        })
        .collect();
    PartitionRates {
        partition: partition.to_owned(),
        sd_points: region_sd_points(&cells),
        cells,
    }
}

/// The paper's "Reg. SD" (Table IV): the population standard deviation of the per-cell success
/// rates, in percentage points, over cells with trials (its four quadrants: 11.32 and 8.14).
pub fn region_sd_points(cells: &[Labelled]) -> Option<f64> {
    let rates: Vec<f64> = cells
        .iter()
        .filter(|c| c.rate.trials > 0)
        .map(|c| 100.0 * c.rate.rate)
        .collect();
    (rates.len() >= 2).then(|| MeanSd::of(&rates).expect("two rates").sd)
}

/// Per-position rates when the protocol gives a finite ordered set round after round.
pub fn positions(scenario: &Scenario, rows: &[TrialRow]) -> Option<Vec<Position>> {
    use crate::config::scenario::{Protocol, Trials};
    let spec = scenario.spec();
    if !matches!(
        spec.protocol,
        Protocol::Evaluation {
            trials: Trials::Rounds(_),
            ..
        }
    ) {
        return None;
    }
    let m = spec.ball.finite_set_len()?;
    let names: Vec<Option<String>> = match &spec.ball {
        Distribution::Points { points, .. } => points.iter().map(|p| p.name.clone()).collect(),
        _ => vec![None; m],
    };
    Some(
        (0..m)
            .filter_map(|k| {
                let mine: Vec<&TrialRow> = rows.iter().filter(|r| r.index % m == k).collect();
                let first = mine.first()?;
                Some(Position {
                    label: names[k].clone().unwrap_or_else(|| format!("#{}", k + 1)),
                    x: first.x,
                    y: first.y,
                    rate: Rate::of(mine.iter().map(|r| r.scored())),
                })
            })
            .collect(),
    )
}

/// A paired comparison of two evaluations of the same positions (Table IV, VI).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareStats {
    /// The stage.
    pub stage: String,
    /// The first evaluation (the reference).
    pub a: String,
    /// The second evaluation.
    pub b: String,
    /// The four pair counts.
    pub pairs: Pairs,
    /// Two-sided exact McNemar p over all pairs.
    pub p: f64,
    /// Mean times over the positions both scored, seconds (a, then b).
    pub both_scored_time_s: Option<(f64, f64)>,
    /// Per-cell rates of both, on the first partition or the diagnosed one.
    pub cells: Vec<CellChange>,
    /// The partition of `cells`.
    pub partition: Option<String>,
    /// The diagnosed cell, when a `Diagnose` stage chose one on a partition of these rows.
    pub weak: Option<WeakCell>,
}

/// One cell in two evaluations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellChange {
    /// The cell.
    pub cell: String,
    /// Its rate in the first evaluation.
    pub a: Rate,
    /// Its rate in the second.
    pub b: Rate,
}

/// The diagnosed cell in a comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WeakCell {
    /// The `Diagnose` stage.
    pub diagnosis: String,
    /// The chosen cell.
    pub cell: String,
    /// Whether the diagnosis saw these positions (its evaluation is `a`): the p-value is then
    /// post-selection, descriptive evidence; on a holdout set it is an independent test.
    pub seen_by_diagnosis: bool,
    /// Pair counts within the cell.
    pub pairs: Pairs,
    /// Exact McNemar p within the cell.
    pub p: f64,
}

/// The comparison of the rows `ra` and `rb` (same positions, same order; the caller checks the
/// lengths). `partitions` are the cell names of the rows' partitions in order, `diagnosis` the
/// diagnosis whose chosen cell to follow with the label of its stage and whether it diagnosed
/// `ra` itself.
pub fn compare_stats(
    (stage, a, b): (&str, &str, &str),
    ra: &[TrialRow],
    rb: &[TrialRow],
    partitions: &[(String, Vec<String>)],
    diagnosis: Option<(&str, &Diagnosis, bool)>,
) -> CompareStats {
    let pairs_of = |keep: &dyn Fn(&TrialRow) -> bool| {
        let (xa, xb): (Vec<bool>, Vec<bool>) = ra
            .iter()
            .zip(rb)
            .filter(|(x, _)| keep(x))
            .map(|(x, y)| (x.scored(), y.scored()))
            .unzip();
        Pairs::of(xa.into_iter(), xb.into_iter()).expect("equal lengths")
    };
    let pairs = pairs_of(&|_| true);
    let both: Vec<(f64, f64)> = ra
        .iter()
        .zip(rb)
        .filter(|(x, y)| x.scored() && y.scored())
        .map(|(x, y)| (x.time_s, y.time_s))
        .collect();
    let both_scored_time_s = (!both.is_empty()).then(|| {
        let n = both.len() as f64;
        (
            both.iter().map(|t| t.0).sum::<f64>() / n,
            both.iter().map(|t| t.1).sum::<f64>() / n,
        )
    });
    let index = diagnosis
        .and_then(|(_, d, _)| partitions.iter().position(|(p, _)| *p == d.partition))
        .or((!partitions.is_empty()).then_some(0));
    let cells = index.map_or_else(Vec::new, |k| {
        partitions[k]
            .1
            .iter()
            .map(|c| {
                let here = |r: &&TrialRow| r.cells.get(k) == Some(c);
                CellChange {
                    cell: c.clone(),
                    a: Rate::of(ra.iter().filter(here).map(TrialRow::scored)),
                    b: Rate::of(rb.iter().filter(here).map(TrialRow::scored)),
                }
            })
            .collect()
    });
    let weak = diagnosis.and_then(|(name, d, seen)| {
        let k = partitions.iter().position(|(p, _)| *p == d.partition)?;
        let cell_pairs = pairs_of(&|r| r.cells.get(k) == Some(&d.chosen));
        Some(WeakCell {
            diagnosis: name.to_owned(),
            cell: d.chosen.clone(),
            seen_by_diagnosis: seen,
            p: mcnemar_exact(cell_pairs.only_a, cell_pairs.only_b),
            pairs: cell_pairs,
        })
    });
    CompareStats {
        stage: stage.to_owned(),
        a: a.to_owned(),
        b: b.to_owned(),
        p: mcnemar_exact(pairs.only_a, pairs.only_b),
        pairs,
        both_scored_time_s,
        partition: index.map(|k| partitions[k].0.clone()),
        cells,
        weak,
    }
}

/// `p` written as the paper writes p-values.
pub fn p_text(p: f64) -> String {
    if p >= 0.01 {
        format!("{p:.3}")
    } else if p >= 1e-4 {
        format!("{p:.4}")
    } else {
        format!("{p:.2e}")
    }
}

/// A rate as `65.5%`.
pub fn pct(r: f64) -> String {
    format!("{:.1}%", 100.0 * r)
}

/// A rate as `131/200 (65.5%, 95% CI 58.7%-71.7%)`.
pub fn rate_text(r: &Rate) -> String {
    format!(
        "{}/{} ({}, 95% CI {}-{})",
        r.goals,
        r.trials,
        pct(r.rate),
        pct(r.wilson_lo),
        pct(r.wilson_hi)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(index: usize, cell: &str, goal: bool, time_s: f64) -> TrialRow {
        TrialRow {
            index,
            x: 0.0,
            y: 0.0,
            cells: vec![cell.into()],
            outcome: if goal { End::Goal } else { End::Fall },
            time_s,
            attempts: 1,
            touches: u32::from(goal),
        }
    }

    #[test]
    fn region_sd_is_the_papers_population_sd() {
        // Table IV's quadrant counts (the only ones consistent with its totals, its per-region
        // changes and both standard deviations): 28/44, 38/53, 40/51, 25/52 → 11.32 points;
        // after continued training 35/44, 40/53, 30/51, 40/52 → 8.14.
        let cells = |counts: [(u64, u64); 4]| -> Vec<Labelled> {
            counts
                .iter()
                .map(|&(g, n)| Labelled {
                    label: String::new(),
                    rate: Rate::new(g, n),
                })
                .collect()
        };
        let before = region_sd_points(&cells([(28, 44), (38, 53), (40, 51), (25, 52)])).unwrap();
        let after = region_sd_points(&cells([(35, 44), (40, 53), (30, 51), (40, 52)])).unwrap();
        assert!((before - 11.32).abs() < 0.005, "{before}");
        assert!((after - 8.14).abs() < 0.005, "{after}");
        let one = cells([(1, 2), (0, 0), (0, 0), (0, 0)]);
        assert_eq!(
            region_sd_points(&one),
            None,
            "one cell with trials has no spread"
        );
    }

    #[test]
    fn per_cell_tables_and_pairs_on_hand_made_rows() {
        let a = vec![
            row(0, "left", true, 10.0),
            row(1, "left", false, 30.0),
            row(2, "right", true, 8.0),
            row(3, "right", false, 2.0),
            row(4, "right", true, 12.0),
        ];
        let b = vec![
            row(0, "left", true, 6.0),
            row(1, "left", true, 9.0),
            row(2, "right", false, 3.0),
            row(3, "right", false, 1.0),
            row(4, "right", true, 10.0),
        ];
        let names = vec!["left".to_owned(), "right".to_owned()];
        let t = partition_rates("halves", &names, 0, &a);
        assert_eq!(t.cells[0].rate.goals, 1);
        assert_eq!(t.cells[0].rate.trials, 2);
        assert_eq!(t.cells[1].rate.goals, 2);
        assert_eq!(t.cells[1].rate.trials, 3);
        // Rates 50 % and 66.7 %: population SD 8.33 points.
        assert!((t.sd_points.unwrap() - 25.0 / 3.0).abs() < 1e-9);
        let d = Diagnosis {
            partition: "halves".into(),
            rule: crate::config::curriculum::SelectionRule::Named("left".into()),
            chosen: "left".into(),
            cells: Vec::new(),
            holdout: None,
        };
        let c = compare_stats(
            ("cmp", "a", "b"),
            &a,
            &b,
            &[("halves".into(), names)],
            Some(("diag", &d, true)),
        );
        assert_eq!(
            (
                c.pairs.both,
                c.pairs.only_a,
                c.pairs.only_b,
                c.pairs.neither
            ),
            (2, 1, 1, 1)
        );
        assert_eq!(c.p, 1.0);
        assert_eq!(c.both_scored_time_s, Some((11.0, 8.0)));
        let weak = c.weak.unwrap();
        assert_eq!((weak.pairs.both, weak.pairs.only_b), (1, 1));
        assert_eq!(c.cells[1].b.goals, 1);
        let times = MeanSd::of(&[10.0, 8.0, 12.0]).unwrap();
        assert!((times.mean - 10.0).abs() < 1e-12);
        assert!((times.sd - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn text_forms() {
        assert_eq!(
            rate_text(&Rate::new(131, 200)),
            "131/200 (65.5%, 95% CI 58.7%-71.7%)"
        );
        assert_eq!(p_text(0.1410), "0.141");
        assert_eq!(p_text(0.0015), "0.0015");
        assert_eq!(p_text(2.0e-7), "2.00e-7");
    }
}
