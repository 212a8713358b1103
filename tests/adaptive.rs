use std::path::Path;

use crate::util::{display, engine, log_rows_without_timing, stderr};

const TINY: &str = "tests/fixtures/train/tiny_adaptive.ron";

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The log's `ball_weight_*` columns, row by row.
fn weights(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("log.csv")).expect("log");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let at: Vec<usize> = (0..header.len())
        .filter(|&k| header[k].starts_with("ball_weight_"))
        .collect();
    let names = at.iter().map(|&k| header[k].to_owned()).collect();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            at.iter()
                .map(|&k| f[k].parse().expect("a weight"))
                .collect()
        })
        .collect();
    (names, rows)
}

#[test]
fn adaptive_weights_are_logged_follow_the_outcomes_and_resume_exactly() {
    let root = std::env::temp_dir().join(format!("soccer_adaptive_{}", std::process::id()));
    std::fs::remove_dir_all(&root).ok();
    let (whole, parts) = (root.join("whole"), root.join("parts"));
    ok(&engine(&["train", TINY, "--out", &display(&whole)]));
    let (names, rows) = weights(&whole);
    let cells = ["upper_left", "upper_right", "lower_left", "lower_right"];
    let mut want: Vec<String> = cells.iter().map(|c| format!("ball_weight_{c}")).collect();
    want.sort();
    let mut got = names.clone();
    got.sort();
    assert_eq!(got, want, "one column per quadrant");
    assert_eq!(rows.len(), 8);
    for r in &rows {
        assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{r:?}");
        // The uniform floor: every cell keeps at least 20 % of a quarter.
        assert!(r.iter().all(|&w| w >= 0.2 * 0.25 - 1e-12), "{r:?}");
    }
    // Once every quadrant has had an episode the weights leave the areas' (0.25 each).
    assert!(
        rows.iter()
            .any(|r| r.iter().any(|&w| (w - 0.25).abs() > 1e-6)),
        "{rows:?}"
    );
    // The checkpoint holds what the distribution has learnt.
    let stored = soccer_engine::rl::checkpoint::read(&whole.join("checkpoint.bin")).expect("read");
    let state = stored.header.ball_state.expect("an adaptive state");
    assert_eq!(state.updates, 8);
    assert!(state.episodes.iter().sum::<u64>() > 0);
    // Stopped at half the budget and resumed: the same balls, rows and weights.
    ok(&engine(&[
        "train",
        TINY,
        "--steps",
        "1024",
        "--out",
        &display(&parts),
    ]));
    ok(&engine(&[
        "train",
        TINY,
        "--resume",
        &display(&parts),
        "--steps",
        "2048",
    ]));
    assert_eq!(
        log_rows_without_timing(&parts),
        log_rows_without_timing(&whole)
    );
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_curriculum_stage_on_the_adaptive_distribution_plots_its_weights() {
    let out = std::env::temp_dir().join(format!("soccer_adaptive_run_{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    ok(&engine(&[
        "run",
        "tests/fixtures/curricula/tiny_adaptive.ron",
        "--out",
        &display(&out),
    ]));
    let (names, rows) = weights(&out.join("adaptive"));
    assert_eq!((names.len(), rows.len()), (4, 4));
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(
        report.contains("![ball weights of adaptive](plots/adaptive_ball_weights.png)"),
        "{report}"
    );
    for ext in ["png", "svg"] {
        let plot = out
            .join("plots")
            .join(format!("adaptive_ball_weights.{ext}"));
        assert!(
            std::fs::metadata(&plot).is_ok_and(|m| m.len() > 1000),
            "{plot:?}"
        );
    }
    // Rebuilt from the stored rows and logs, the report is the same bytes.
    ok(&engine(&["report", &display(&out)]));
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).expect("report"),
        report
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_curriculum_baseline_walks_on_the_skill_its_scenario_names_and_reports() {
    let out = std::env::temp_dir().join(format!("soccer_rules_on_skill_{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    ok(&engine(&[
        "run",
        "tests/fixtures/curricula/tiny_rules_on_skill.ron",
        "--out",
        &display(&out),
    ]));
    assert!(out.join("report.md").is_file());
    let staged = std::fs::read_to_string(out.join("rules").join("rows.csv")).expect("rows");
    let eval = |extra: &[&str], file: &Path| {
        let mut args = vec![
            "eval",
            "tests/fixtures/eval/three_points_on_skill.ron",
            "--baseline",
            "--time-limit",
            "6",
        ];
        args.extend(extra);
        let f = display(file);
        args.extend(["--out", &f]);
        ok(&engine(&args));
        std::fs::read_to_string(file).expect("rows")
    };
    let on_skill = eval(
        &[
            "--walk-skill",
            "policies/walk_skill_stepping.bin",
            "--rules",
            "assets/walking/skill_kick_rules.ron",
        ],
        &out.join("skill.csv"),
    );
    assert_eq!(staged, on_skill);
    assert_ne!(
        staged,
        eval(&[], &out.join("walker.csv")),
        "not the walker's rows"
    );
    std::fs::remove_dir_all(&out).ok();
}
