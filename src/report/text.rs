//! Text that goes into the engine's tables: an evaluation's rows as CSV and its summary table
//! (what `engine eval` prints and an `Evaluate` stage stores), and the escaping of free text in
//! one place: CSV fields (RFC 4180 quoting) and Markdown table cells. Labels that a config can
//! spell (names of scenarios, stages, cells, partitions, points, reward terms) are refused at load
//! unless they are plain (`partition::check_label`), so the escaping guards the free text that
//! remains: file paths, the controller's description.

use crate::config::Scenario;
use crate::eval::TrialRow;
use crate::task::rewards::End;

/// A CSV field, quoted when it holds a comma, a quote or a line break (quotes doubled).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Text for a Markdown table cell: `|` escaped, line breaks as spaces.
pub fn markdown_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// Trial rows as CSV: `index,x,y,<partition>...,outcome,time_s,attempts,touches`.
pub fn rows_csv(scenario: &Scenario, rows: &[TrialRow]) -> String {
    let mut out = String::from("index,x,y");
    for p in scenario.partitions() {
        out.push(',');
        out.push_str(p.name());
    }
    out.push_str(",outcome,time_s,attempts,touches\n");
    for r in rows {
        out.push_str(&format!("{},{:.6},{:.6}", r.index, r.x, r.y));
        for c in &r.cells {
            out.push(',');
            out.push_str(&csv_field(c));
        }
        out.push_str(&format!(
            ",{},{:.2},{},{}\n",
            r.outcome.name(),
            r.time_s,
            r.attempts,
            r.touches
        ));
    }
    out
}

impl End {
    /// The outcome as the rows write it.
    pub fn name(self) -> &'static str {
        match self {
            End::Goal => "goal",
            End::Fall => "fall",
            End::Timeout => "timeout",
            End::Failure => "failure",
        }
    }
}

/// A summary table of rows: successes with the Wilson interval, falls, timeouts, failures, mean
/// time over successes, goals from the first shot, and the rate per cell of the first partition.
pub fn summary(scenario: &Scenario, rows: &[TrialRow]) -> String {
    use crate::stats::{MeanSd, Rate};
    let count = |o: End| rows.iter().filter(|r| r.outcome == o).count();
    let all = Rate::of(rows.iter().map(TrialRow::scored));
    // Mean time over the successful rows, as text ("-" without one).
    let mean_time = |rows: &[&TrialRow]| {
        let times: Vec<f64> = rows
            .iter()
            .filter(|r| r.scored())
            .map(|r| r.time_s)
            .collect();
        MeanSd::of(&times).map_or("-".to_owned(), |t| format!("{:.1} s", t.mean))
    };
    let mean_time_all = mean_time(&rows.iter().collect::<Vec<_>>());
    let mut out = format!(
        "goals {}/{} ({:.1} %, 95 % Wilson {:.1}-{:.1} %), falls {}, timeouts {}, failures {}, mean time to goal {mean_time_all}\n",
        all.goals,
        all.trials,
        100.0 * all.rate,
        100.0 * all.wilson_lo,
        100.0 * all.wilson_hi,
        count(End::Fall),
        count(End::Timeout),
        count(End::Failure),
    );
    // A goal after one effective touch was scored by the first shot, though the ball may have
    // rolled in after the next attempt began (PostKick waits `post_kick_wait_s` at most).
    let by_first_shot = rows.iter().filter(|r| r.scored() && r.touches == 1);
    out.push_str(&format!(
        "goals from the first shot {} (one effective touch), {} of them within the first attempt\n",
        by_first_shot.clone().count(),
        by_first_shot.filter(|r| r.attempts == 1).count(),
    ));
    if let Some(positions) = crate::report::tables::positions(scenario, rows) {
        // Table V form: one line per position of the fixed set, over its rounds.
        let m = positions.len();
        out.push_str(&format!(
            "{:<8} {:>7} {:>7} {:>7} {:>6} {:>22}\n",
            "position", "x", "y", "goals", "falls", "mean successful time"
        ));
        for (k, p) in positions.iter().enumerate() {
            let mine: Vec<&TrialRow> = rows.iter().filter(|r| r.index % m == k).collect();
            let falls = mine.iter().filter(|r| r.outcome == End::Fall).count();
            let time = mean_time(&mine);
            out.push_str(&format!(
                "{:<8} {:>7.2} {:>7.2} {:>7} {:>6} {:>22}\n",
                p.label,
                p.x,
                p.y,
                format!("{}/{}", p.rate.goals, p.rate.trials),
                falls,
                time
            ));
        }
        out.push_str(&format!("total    {}/{}\n", all.goals, all.trials));
    }
    if let Some(part) = scenario.partitions().first() {
        out.push_str(&format!(
            "{:<16} {:>7} {:>7} {:>15}\n",
            part.name(),
            "goals",
            "trials",
            "Wilson 95 %"
        ));
        let cells = crate::diagnose::cell_results(scenario, rows, part.name())
            .expect("the scenario's own partition");
        for c in cells {
            out.push_str(&format!(
                "{:<16} {:>7} {:>7} {:>6.1}-{:>5.1} %\n",
                c.cell,
                c.goals,
                c.trials,
                100.0 * c.wilson.0,
                100.0 * c.wilson.1
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_and_cells_are_escaped() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(markdown_cell("a|b\nc"), "a\\|b c");
    }
}
