//! `report.md` and the CSV tables: the same numbers, written for people and for scripts.

use std::fmt::Write as _;

use super::tables::{CompareStats, EvalStats, MeanSd, Rate, WeakCell, p_text, pct, rate_text};
use super::{Evaluation, Report};

/// The report as Markdown.
pub fn render(r: &Report) -> String {
    let mut out = String::new();
    let c = &r.curriculum;
    let _ = writeln!(out, "# Run report: `{}`\n", c.name);
    let _ = writeln!(
        out,
        "Curriculum `{}`, seed {}, SHA-256 `{}` (curriculum and scenarios). Every number below is \
         computed from the per-trial rows and training logs stored in the stage folders; \
         `engine report DIR` rebuilds this file, `report.json`, `tables/` and `plots/`.\n",
        c.name, c.seed, r.hash
    );
    stages(&mut out, r);
    training(&mut out, r);
    for cmp in &r.comparisons {
        comparison(&mut out, r, cmp);
    }
    for d in &r.diagnoses {
        out.push_str(&format!(
            "## Diagnosis `{}` (of `{}`)\n\n",
            d.stage, d.evaluation
        ));
        out.push_str(&crate::diagnose::markdown(&d.diagnosis));
        out.push('\n');
    }
    fixed_positions(&mut out, r);
    for e in &r.evaluations {
        evaluation(&mut out, e);
    }
    out
}

fn stages(out: &mut String, r: &Report) {
    out.push_str("## Stages\n\n| stage | kind | status |\n| --- | --- | --- |\n");
    for s in &r.curriculum.stages {
        let pending = r.pending.iter().any(|(n, _)| n == s.name());
        let stopped = r
            .training
            .iter()
            .find(|t| t.stage == s.name())
            .filter(|t| (t.env_steps.len() as u64) < t.total_updates);
        let status = match stopped {
            _ if pending => "not run".to_owned(),
            Some(t) => format!(
                "stopped after {} of {} updates",
                t.env_steps.len(),
                t.total_updates
            ),
            None => "done".to_owned(),
        };
        let _ = writeln!(out, "| `{}` | {} | {status} |", s.name(), s.kind());
    }
    out.push('\n');
}

fn training(out: &mut String, r: &Report) {
    if r.training.is_empty() {
        return;
    }
    out.push_str(
        "## Training\n\n| stage | updates | env steps | first mean return | last mean return | \
         last rollout success |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for t in &r.training {
        let num = |v: Option<&f64>| v.map_or("-".to_owned(), |v| format!("{v:.3}"));
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} |",
            t.stage,
            t.env_steps.len(),
            t.env_steps.last().copied().unwrap_or(0),
            num(t.mean_return.first()),
            num(t.mean_return.last()),
            t.success_rate.last().map_or("-".to_owned(), |s| pct(*s)),
        );
    }
    out.push_str("\n![training curves](plots/training.png)\n\n");
    if r.training.iter().any(|t| t.episodes.is_some()) {
        out.push_str(
            "Rollout figures come from the episodes that ended in each update's rollout, played \
             with exploration noise; the evaluations below play the mean actions.\n\n\
             ![episode length and falls](plots/training_episodes.png)\n\n",
        );
    }
    if r.training.iter().any(|t| t.evaluations.is_some()) {
        out.push_str(
            "Periodic deterministic evaluations during training (`eval_log.csv`):\n\n\
             ![periodic evaluations](plots/training_evaluations.png)\n\n",
        );
    }
    for t in r.training.iter().filter(|t| t.ball_weights.is_some()) {
        out.push_str(&format!(
            "The adaptive ball distribution of `{0}`: each cell's draw weight after each update \
             (`ball_weight_<cell>` in its log):\n\n\
             ![ball weights of {0}](plots/{0}_ball_weights.png)\n\n",
            t.stage
        ));
    }
}

fn time_text(t: Option<MeanSd>) -> String {
    t.map_or("-".to_owned(), |t| format!("{:.2} s", t.mean))
}

fn comparison(out: &mut String, r: &Report, c: &CompareStats) {
    let (Some(ea), Some(eb)) = (r.evaluation(&c.a), r.evaluation(&c.b)) else {
        return;
    };
    let _ = writeln!(
        out,
        "## Comparison `{}`: `{}` vs `{}` ({})\n",
        c.stage,
        c.a,
        c.b,
        if ea.stats.positions.is_some() {
            "paired outcomes on fixed positions, as in section IV-F"
        } else {
            "Table IV form"
        }
    );
    comparison_table(out, c, [ea, eb]);
    let p = &c.pairs;
    let _ = writeln!(
        out,
        "\n`{}`: {}; `{}`: {}. Pair counts: {} both successful, {} both failed, {} `{}`-only \
         successes, {} `{}`-only successes; two-sided exact McNemar p = {}.",
        c.a,
        rate_text(&ea.stats.overall),
        c.b,
        rate_text(&eb.stats.overall),
        p.both,
        p.neither,
        p.only_a,
        c.a,
        p.only_b,
        c.b,
        p_text(c.p)
    );
    if let Some(w) = &c.weak {
        weak_cell_text(out, c, w);
    }
    let _ = writeln!(
        out,
        "\nFalls {} → {}, timeouts {} → {}, other failures {} → {}.",
        ea.stats.falls,
        eb.stats.falls,
        ea.stats.timeouts,
        eb.stats.timeouts,
        ea.stats.failures,
        eb.stats.failures
    );
    match c.both_scored_time_s {
        Some((ta, tb)) => {
            let _ = writeln!(
                out,
                "Over the {} positions both scored, mean times were {ta:.2} s and {tb:.2} s \
                 (`{}` {:.2} s {}).",
                p.both,
                c.b,
                (ta - tb).abs(),
                if tb <= ta { "faster" } else { "slower" }
            );
        }
        None => out.push_str("No position was scored by both.\n"),
    }
    if let Some(part) = &c.partition {
        cells_table(out, c, part);
    }
    out.push('\n');
}

/// The comparison's table: each evaluation's overall rate, its rate in the weak cell, the
/// regional spread and the mean time to a goal.
fn comparison_table(out: &mut String, c: &CompareStats, evaluations: [&Evaluation; 2]) {
    let weak_head = c.weak.as_ref().map_or("Weak region".to_owned(), |w| {
        format!("Weak region (`{}`)", w.cell)
    });
    let _ = writeln!(
        out,
        "| Evaluation | Controller | Overall | {weak_head} | Reg. SD | Mean time |\n\
         | --- | --- | ---: | ---: | ---: | ---: |"
    );
    for e in evaluations {
        // The compared partition's rates, as the evaluation's own table has them.
        let part = c
            .partition
            .as_ref()
            .and_then(|name| e.stats.partitions.iter().find(|p| &p.partition == name));
        let weak = c
            .weak
            .as_ref()
            .and_then(|w| part?.cells.iter().find(|x| x.label == w.cell))
            .map_or("-".to_owned(), |x| pct(x.rate.rate));
        let sd = part
            .and_then(|p| p.sd_points)
            .map_or("-".to_owned(), |v| format!("{v:.2}"));
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {weak} | {sd} | {} |",
            e.stats.stage,
            e.stats.controller,
            pct(e.stats.overall.rate),
            time_text(e.stats.success_time_s)
        );
    }
}

/// How the diagnosed cell `w` went between the two evaluations, and what its p-value can claim.
fn weak_cell_text(out: &mut String, c: &CompareStats, w: &WeakCell) {
    let (ra, rb) = c
        .cells
        .iter()
        .find(|x| x.cell == w.cell)
        .map(|x| (x.a, x.b))
        .unwrap_or((Rate::new(0, 0), Rate::new(0, 0)));
    let _ = writeln!(
        out,
        "\nThe cell `{}` chosen by `{}` went from {}/{} ({}) to {}/{} ({}), paired p = {}. {}",
        w.cell,
        w.diagnosis,
        ra.goals,
        ra.trials,
        pct(ra.rate),
        rb.goals,
        rb.trials,
        pct(rb.rate),
        p_text(w.p),
        if w.seen_by_diagnosis {
            "The diagnosis chose it from these same outcomes, so this p-value is \
             descriptive post-selection evidence, not independent confirmation."
        } else {
            "These positions are a holdout set the diagnosis never saw: this is an \
             independent test of the chosen cell."
        }
    );
}

/// The per-cell table of the compared partition `part`.
fn cells_table(out: &mut String, c: &CompareStats, part: &str) {
    let _ = writeln!(
        out,
        "\n| {part} | `{}` | `{}` | change (points) |\n| --- | ---: | ---: | ---: |",
        c.a, c.b
    );
    for x in &c.cells {
        let _ = writeln!(
            out,
            "| {} | {}/{} ({}) | {}/{} ({}) | {:+.1} |",
            x.cell,
            x.a.goals,
            x.a.trials,
            pct(x.a.rate),
            x.b.goals,
            x.b.trials,
            pct(x.b.rate),
            100.0 * (x.b.rate - x.a.rate)
        );
    }
    let _ = writeln!(
        out,
        "\n![per-cell success before and after](plots/{}_cells.png)",
        c.stage
    );
}

/// Table V and VI: every evaluation of a fixed set of positions, grouped by scenario.
fn fixed_positions(out: &mut String, r: &Report) {
    let mut scenarios: Vec<&str> = Vec::new();
    for e in &r.evaluations {
        if e.stats.positions.is_some() && !scenarios.contains(&e.stats.scenario.as_str()) {
            scenarios.push(&e.stats.scenario);
        }
    }
    for name in scenarios {
        let group: Vec<&Evaluation> = r
            .evaluations
            .iter()
            .filter(|e| e.stats.scenario == name && e.stats.positions.is_some())
            .collect();
        let positions = group[0].stats.positions.as_ref().expect("filtered");
        let _ = writeln!(out, "## Fixed positions `{name}` (Table V form)\n");
        out.push_str("| Pos. | Base (x, y) |");
        for e in &group {
            let _ = write!(out, " `{}` |", e.stats.stage);
        }
        out.push_str("\n| --- | --- |");
        out.push_str(&" ---: |".repeat(group.len()));
        out.push('\n');
        for (k, p) in positions.iter().enumerate() {
            let _ = write!(out, "| {} | ({:.2}, {:.2}) |", p.label, p.x, p.y);
            for e in &group {
                let q = &e.stats.positions.as_ref().expect("filtered")[k];
                let _ = write!(out, " {}/{} |", q.rate.goals, q.rate.trials);
            }
            out.push('\n');
        }
        out.push_str(
            "\n### Overall (Table VI form)\n\n| Evaluation | Controller | Limit | Trials | Goals | \
             Rate (95% CI) | Mean successful time |\n| --- | --- | ---: | ---: | ---: | --- | ---: |\n",
        );
        for e in &group {
            let s = &e.stats;
            let _ = writeln!(
                out,
                "| `{}` | {} | {:.0} s | {} | {} | {} ({}-{}) | {} |",
                s.stage,
                s.controller,
                s.time_limit_s,
                s.overall.trials,
                s.overall.goals,
                pct(s.overall.rate),
                pct(s.overall.wilson_lo),
                pct(s.overall.wilson_hi),
                s.success_time_s
                    .map_or("-".to_owned(), |t| format!("{:.2} ± {:.2} s", t.mean, t.sd))
            );
        }
        out.push('\n');
    }
}

fn evaluation(out: &mut String, e: &Evaluation) {
    let s = &e.stats;
    let _ = writeln!(
        out,
        "## Evaluation `{}`\n\n{} on `{}`, {:.0} s per trial: {}. Falls {}, timeouts {}, other \
         failures {}. Time over successes: {}.\n",
        s.stage,
        s.controller,
        s.scenario,
        s.time_limit_s,
        rate_text(&s.overall),
        s.falls,
        s.timeouts,
        s.failures,
        s.success_time_s
            .map_or("-".to_owned(), |t| format!("{:.2} ± {:.2} s", t.mean, t.sd))
    );
    let line = |out: &mut String, label: &str, r: &Rate| {
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {} | {}-{} |",
            r.goals,
            r.trials,
            pct(r.rate),
            pct(r.wilson_lo),
            pct(r.wilson_hi)
        );
    };
    for part in &s.partitions {
        let _ = writeln!(
            out,
            "| {} | goals | trials | rate | 95% CI |\n| --- | ---: | ---: | ---: | --- |",
            part.partition
        );
        for c in &part.cells {
            line(out, &c.label, &c.rate);
        }
        let _ = writeln!(
            out,
            "\nStandard deviation of the cell rates: {}.\n",
            part.sd_points
                .map_or("-".to_owned(), |v| format!("{v:.2} points"))
        );
    }
    let _ = writeln!(
        out,
        "![outcomes of `{0}`](plots/{0}_outcomes.png)\n",
        s.stage
    );
    if !e.replays.is_empty() {
        let _ = writeln!(
            out,
            "Replays (ringed and numbered on the outcome map; `engine replay` plays any trial):\n"
        );
        for r in &e.replays {
            let row = &r.trajectory.row;
            let _ = writeln!(
                out,
                "- {}: trial {} at ({:.2}, {:.2}), {} at {:.2} s, {} touches\n\n  ![trial {}]({})\n",
                r.pick.text(),
                row.index,
                row.x,
                row.y,
                row.outcome.name(),
                row.time_s,
                row.touches,
                row.index,
                r.gif_path(&s.stage)
            );
        }
    }
}

/// The CSV tables, by file name.
pub fn csv_tables(r: &Report) -> Vec<(String, String)> {
    let (evals, cells, positions) = evaluation_csvs(r);
    vec![
        ("evaluations.csv".into(), evals),
        ("cells.csv".into(), cells),
        ("positions.csv".into(), positions),
        ("comparisons.csv".into(), comparisons_csv(r)),
        ("diagnoses.csv".into(), diagnoses_csv(r)),
        ("training.csv".into(), training_csv(r)),
        ("trials.csv".into(), trials_csv(r)),
    ]
}

/// `evaluations.csv`, `cells.csv` and `positions.csv`: one row per evaluation, per cell of each
/// of its partitions, per fixed position.
fn evaluation_csvs(r: &Report) -> (String, String, String) {
    let mut evals = String::from(
        "stage,controller,scenario,time_limit_s,trials,goals,rate,wilson_lo,wilson_hi,falls,\
         timeouts,failures,success_time_mean_s,success_time_sd_s\n",
    );
    let mut cells = String::from("stage,partition,cell,goals,trials,rate,wilson_lo,wilson_hi\n");
    let mut positions = String::from("stage,position,x,y,goals,trials\n");
    let rate_cols = |r: &Rate| {
        format!(
            "{},{},{:.6},{:.6},{:.6}",
            r.goals, r.trials, r.rate, r.wilson_lo, r.wilson_hi
        )
    };
    for e in &r.evaluations {
        let s: &EvalStats = &e.stats;
        let t = |f: fn(&MeanSd) -> f64| {
            s.success_time_s
                .as_ref()
                .map_or(String::new(), |m| format!("{:.4}", f(m)))
        };
        let _ = writeln!(
            evals,
            "{},{},{},{},{},{},{},{},{},{}",
            s.stage,
            quote(&s.controller),
            s.scenario,
            s.time_limit_s,
            rate_cols(&s.overall),
            s.falls,
            s.timeouts,
            s.failures,
            t(|m| m.mean),
            t(|m| m.sd)
        );
        for part in &s.partitions {
            for c in &part.cells {
                let _ = writeln!(
                    cells,
                    "{},{},{},{}",
                    s.stage,
                    part.partition,
                    c.label,
                    rate_cols(&c.rate)
                );
            }
        }
        for p in s.positions.iter().flatten() {
            let _ = writeln!(
                positions,
                "{},{},{:.4},{:.4},{},{}",
                s.stage, p.label, p.x, p.y, p.rate.goals, p.rate.trials
            );
        }
    }
    (evals, cells, positions)
}

/// `comparisons.csv`: one row per comparison.
fn comparisons_csv(r: &Report) -> String {
    let mut cmps = String::from(
        "stage,a,b,both,only_a,only_b,neither,mcnemar_p,weak_cell,weak_only_a,weak_only_b,\
         weak_p,weak_seen_by_diagnosis\n",
    );
    for c in &r.comparisons {
        let p = &c.pairs;
        let weak = c.weak.as_ref().map_or(",,,,".to_owned(), |w| {
            format!(
                "{},{},{},{:.6},{}",
                w.cell, w.pairs.only_a, w.pairs.only_b, w.p, w.seen_by_diagnosis
            )
        });
        let _ = writeln!(
            cmps,
            "{},{},{},{},{},{},{},{:.6},{weak}",
            c.stage, c.a, c.b, p.both, p.only_a, p.only_b, p.neither, c.p
        );
    }
    cmps
}

/// `diagnoses.csv`: one row per diagnosed cell.
fn diagnoses_csv(r: &Report) -> String {
    let mut diag =
        String::from("stage,evaluation,partition,cell,goals,trials,wilson_lo,wilson_hi,chosen\n");
    for d in &r.diagnoses {
        for cell in &d.diagnosis.cells {
            let _ = writeln!(
                diag,
                "{},{},{},{},{},{},{:.6},{:.6},{}",
                d.stage,
                d.evaluation,
                d.diagnosis.partition,
                cell.cell,
                cell.goals,
                cell.trials,
                cell.wilson.0,
                cell.wilson.1,
                cell.cell == d.diagnosis.chosen
            );
        }
    }
    diag
}

/// `training.csv`: one row per training update.
fn training_csv(r: &Report) -> String {
    let mut train = String::from("stage,update,env_steps,mean_return,success_rate\n");
    for t in &r.training {
        for k in 0..t.env_steps.len() {
            let _ = writeln!(
                train,
                "{},{},{},{},{}",
                t.stage,
                k + 1,
                t.env_steps[k],
                t.mean_return[k],
                t.success_rate[k]
            );
        }
    }
    train
}

/// `trials.csv`: one row per evaluation trial.
fn trials_csv(r: &Report) -> String {
    let mut outcomes = String::from("stage,index,x,y,outcome,time_s\n");
    for e in &r.evaluations {
        for row in &e.rows {
            let _ = writeln!(
                outcomes,
                "{},{},{:.6},{:.6},{},{:.2}",
                e.stats.stage,
                row.index,
                row.x,
                row.y,
                row.outcome.name(),
                row.time_s
            );
        }
    }
    outcomes
}

use super::text::csv_field as quote;
