use crate::util::{engine, stderr, stdout};

#[test]
fn validate_prints_ok_for_every_shipped_file() {
    let mut args = vec!["validate".to_owned()];
    for dir in ["scenarios", "curricula"] {
        args.extend(
            crate::util::ron_files(dir)
                .iter()
                .map(|p| crate::util::display(p)),
        );
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = engine(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert_eq!(text.lines().count(), args.len() - 1);
    assert!(text.lines().all(|l| l.starts_with("ok ")), "{text}");
}

#[test]
fn validate_resolved_prints_ron_with_every_section() {
    let out = engine(&["validate", "--resolved", "scenarios/near_ball.ron"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.starts_with("// resolved from scenarios/near_ball.ron (sha256 "),
        "{text}"
    );
    for section in [
        "field:",
        "robot:",
        "ball:",
        "partitions:",
        "limits:",
        "protocol:",
        "rewards:",
    ] {
        assert!(text.contains(section), "missing {section} in\n{text}");
    }
    assert!(!text.contains("base:"), "the base is merged in");
    assert_eq!(stderr(&out), "ok scenarios/near_ball.ron\n");
}

fn eval_200_csv(extra: &[&str]) -> String {
    let mut args = vec!["sample", "scenarios/eval_200.ron", "--format", "csv"];
    args.extend_from_slice(extra);
    let out = engine(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("partition `quadrants`:"),
        "counts table on stderr"
    );
    stdout(&out)
}

#[test]
fn sample_eval_200_gives_the_same_200_points_inside_the_field() {
    let a = eval_200_csv(&[]);
    let mut lines = a.lines();
    assert_eq!(lines.next(), Some("x,y,quadrants,front_behind,y_bands"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 200);
    for r in &rows {
        let (x, y): (f64, f64) = (r[0].parse().unwrap(), r[1].parse().unwrap());
        assert!(
            (-5.5..=5.5).contains(&x) && (-4.0..=4.0).contains(&y),
            "{r:?}"
        );
        let quadrant = match (x >= 0.0, y >= 0.0) {
            (true, true) => "upper_left",
            (true, false) => "upper_right",
            (false, true) => "lower_left",
            (false, false) => "lower_right",
        };
        assert_eq!(r[2], quadrant, "{r:?}");
        assert_eq!(r[3], if x >= -1.3 { "front" } else { "behind" }, "{r:?}");
    }
    assert_eq!(a, eval_200_csv(&[]), "identical on every run");
    assert_ne!(
        a,
        eval_200_csv(&["--seed", "1"]),
        "another seed draws another set"
    );
    assert_eq!(
        eval_200_csv(&["--seed", "1"]),
        eval_200_csv(&["--seed", "1"])
    );
}

#[test]
fn sample_json_gives_cells_per_partition() {
    let out = engine(&[
        "sample",
        "scenarios/fixed_positions.ron",
        "-n",
        "9",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rows: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("json");
    let rows = rows.as_array().expect("array");
    assert_eq!(rows.len(), 9);
    assert_eq!(rows[0]["x"], 2.2);
    assert_eq!(rows[0]["cells"]["quadrants"], "upper_left");
    assert_eq!(rows[8], rows[0], "P1 again after P8");
}

#[test]
fn run_runs_every_stage_kind_and_resumes_without_redoing_any() {
    let dir = std::env::temp_dir().join(format!("soccer_cli_run_{}", std::process::id()));
    let out_dir = crate::util::display(&dir);
    let curriculum = "tests/fixtures/curricula/tiny.ron";
    let out = engine(&["run", curriculum, "--out", &out_dir]);
    assert!(out.status.success(), "{}", stderr(&out));
    for file in [
        "curriculum.ron",
        "curriculum.sha256",
        "first/checkpoint.bin",
        "second/log.csv",
        "eval_first/rows.csv",
        "eval_gait/summary.txt",
        "first_vs_gait/summary.txt",
        "diagnose/summary.txt",
        "weak/checkpoint.bin",
        "eval_rule/rows.csv",
    ] {
        assert!(dir.join(file).exists(), "{file}");
    }
    let rows = std::fs::read_to_string(dir.join("eval_gait/rows.csv")).expect("rows");
    assert_eq!(
        rows.lines().count(),
        1 + 6,
        "header and 3 positions x 2 rounds:\n{rows}"
    );
    let compare = std::fs::read_to_string(dir.join("first_vs_gait/summary.txt")).expect("compare");
    assert!(compare.contains("McNemar p = "), "{compare}");
    let second = std::fs::read_to_string(dir.join("second/run.json")).expect("run.json");
    assert!(
        second.contains("first/checkpoint.bin"),
        "starts from the first stage: {second}"
    );
    // Resuming a finished run redoes nothing.
    let again = engine(&["run", curriculum, "--resume", &out_dir]);
    assert!(again.status.success(), "{}", stderr(&again));
    let again_err = stderr(&again);
    assert!(
        !again_err.contains("update 1/"),
        "nothing retrained: {again_err}"
    );
    assert!(
        !again_err.contains("stage `eval_first`"),
        "nothing re-evaluated: {again_err}"
    );
    let weak = std::fs::read_to_string(dir.join("weak/scenario.ron")).expect("scenario");
    assert!(
        weak.contains("lower_left"),
        "trained on the diagnosed cell:\n{weak}"
    );
    let fresh = engine(&["run", curriculum, "--out", &out_dir]);
    assert!(stderr(&fresh).contains("--resume"), "{}", stderr(&fresh));

    // A grown Train budget: that stage trains on, the stages after it are moved aside and run
    // again. The copy sits beside the fixture so that its relative paths read the same.
    let side = std::path::PathBuf::from(format!("tests/fixtures/grown_{}", std::process::id()));
    std::fs::create_dir_all(&side).expect("dir");
    let text = std::fs::read_to_string(curriculum).expect("fixture");
    let write = |name: &str, text: String| {
        let p = side.join(name);
        std::fs::write(&p, text).expect("write");
        crate::util::display(&p)
    };
    let grown = write(
        "grown.ron",
        text.replace(
            r#"env_steps: 64, init_from: "first""#,
            r#"env_steps: 128, init_from: "first""#,
        ),
    );
    let seeded = write("seeded.ron", text.replace("seed: 3", "seed: 4"));
    let more = engine(&["run", &grown, "--resume", &out_dir]);
    assert!(more.status.success(), "{}", stderr(&more));
    let err = stderr(&more);
    assert!(
        err.contains("stage `second`: its budget grew from 64 to 128 steps"),
        "{err}"
    );
    assert!(!err.contains("stage `first`: its budget"), "{err}");
    let log_rows = |stage: &str| {
        std::fs::read_to_string(dir.join(stage).join("log.csv"))
            .expect("log")
            .lines()
            .count()
            - 1
    };
    assert_eq!(log_rows("second"), 2, "64 steps more: one more update");
    for moved in [
        "eval_first",
        "first_vs_gait",
        "diagnose",
        "weak",
        "eval_rule",
    ] {
        assert!(
            dir.join("superseded").join(moved).exists(),
            "{moved} kept aside"
        );
        assert!(
            err.contains(&format!("stage `{moved}`: its result came before")),
            "{err}"
        );
    }
    for file in [
        "eval_first/rows.csv",
        "weak/checkpoint.bin",
        "eval_rule/rows.csv",
    ] {
        assert!(dir.join(file).exists(), "{file} again");
    }
    let stored = std::fs::read_to_string(dir.join("curriculum.ron")).expect("curriculum");
    assert!(
        stored.contains("env_steps: 128"),
        "the folder holds the curriculum it ran"
    );
    // Any other change is still refused.
    let changed = engine(&["run", &seeded, "--resume", &out_dir]);
    assert!(!changed.status.success());
    assert!(
        stderr(&changed).contains("refusing to resume a changed curriculum"),
        "{}",
        stderr(&changed)
    );
    std::fs::remove_dir_all(&side).ok();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn run_refuses_an_invalid_curriculum_with_status_2() {
    let out = engine(&[
        "run",
        "tests/fixtures/invalid/curriculum_unknown_reference.ron",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[test]
fn help_explains_each_command_with_an_example() {
    for cmd in [
        "validate", "sample", "run", "report", "eval", "replay", "export",
    ] {
        let out = engine(&[cmd, "--help"]);
        assert!(out.status.success());
        assert!(
            stdout(&out).contains(&format!("engine {cmd} ")),
            "{cmd} --help has an example"
        );
    }
}

#[test]
fn training_does_not_depend_on_the_number_of_shards() {
    // Four environments on one shard and on two: the same log and the same networks.
    let base = std::env::temp_dir().join(format!("soccer_cli_blocks_{}", std::process::id()));
    let fixture = "tests/fixtures/train/tiny_adaptive.ron";
    let run = |threads: &str| {
        let dir = base.join(format!("threads_{threads}"));
        let out = engine(&[
            "train",
            fixture,
            "--threads",
            threads,
            "--out",
            &crate::util::display(&dir),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let policy = dir.join("policy.bin");
        let strip = engine(&[
            "strip",
            &crate::util::display(&dir.join("checkpoint.bin")),
            "--out",
            &crate::util::display(&policy),
        ]);
        assert!(strip.status.success(), "{}", stderr(&strip));
        let log = crate::util::log_rows_without_timing(&dir);
        (log, std::fs::read(policy).expect("policy"))
    };
    let (one_log, one_policy) = run("1");
    let (two_log, two_policy) = run("2");
    assert!(one_log.len() > 2, "several updates: {one_log:?}");
    assert_eq!(one_log, two_log);
    assert!(one_policy == two_policy, "the same networks, byte for byte");
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn train_writes_a_run_that_resumes_and_refuses_a_changed_config() {
    let dir = std::env::temp_dir().join(format!("soccer_cli_train_{}", std::process::id()));
    let out_dir = crate::util::display(&dir);
    let fixture = "tests/fixtures/train/tiny.ron";
    let out = engine(&["train", fixture, "--out", &out_dir]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("trained 2 updates"),
        "{}",
        stdout(&out)
    );
    let log = std::fs::read_to_string(dir.join("log.csv")).expect("log");
    assert_eq!(
        log.lines().count(),
        3,
        "header and one row per update:\n{log}"
    );
    assert!(log.starts_with("update,env_steps,episodes"), "{log}");
    for file in ["checkpoint.bin", "run.json", "scenario.ron"] {
        assert!(dir.join(file).exists(), "{file}");
    }
    // Plain progress lines when standard error is not a terminal.
    assert!(stderr(&out).contains("update 2/2"), "{}", stderr(&out));

    let again = engine(&["train", fixture, "--out", &out_dir]);
    assert_eq!(again.status.code(), Some(1));
    assert!(stderr(&again).contains("--resume"), "{}", stderr(&again));

    let resumed = engine(&["train", fixture, "--resume", &out_dir]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    // A finished run resumes to a larger budget and logs the new updates.
    let updates = |dir: &std::path::Path| {
        std::fs::read_to_string(dir.join("log.csv"))
            .expect("log")
            .lines()
            .count()
            - 1
    };
    let before = updates(&dir);
    let more = engine(&["train", fixture, "--resume", &out_dir, "--steps", "256"]);
    assert!(more.status.success(), "{}", stderr(&more));
    assert!(updates(&dir) > before, "more updates after a larger budget");
    // Any other change of the configuration is refused.
    let changed = engine(&["train", fixture, "--resume", &out_dir, "--seed", "99"]);
    assert_eq!(changed.status.code(), Some(1));
    assert!(
        stderr(&changed).contains("refusing to resume"),
        "{}",
        stderr(&changed)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn walk_prints_the_path_and_whether_the_robot_stayed_up() {
    let out = engine(&[
        "walk",
        "--vx",
        "0.3",
        "--yaw-rate",
        "0.1",
        "--seconds",
        "4",
        "--every",
        "1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let samples = text
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .count();
    assert_eq!(samples, 5, "t = 0, 1, 2, 3, 4 s:\n{text}");
    assert!(text.contains("stayed up for 4.00 s"), "{text}");
    assert!(text.contains("m ahead"), "{text}");
    let bad = engine(&["walk", "--seconds", "-1"]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
}

#[test]
fn training_can_evaluate_its_policy_every_few_updates() {
    let dir = std::env::temp_dir().join(format!("soccer_cli_train_eval_{}", std::process::id()));
    let out_dir = crate::util::display(&dir);
    let out = engine(&[
        "train",
        "tests/fixtures/train/tiny_evaluated.ron",
        "--out",
        &out_dir,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let log = std::fs::read_to_string(dir.join("eval_log.csv")).expect("eval log");
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines[0], soccer_engine::train::EVAL_LOG_HEADER);
    assert_eq!(lines.len(), 3, "one evaluation per update:\n{log}");
    for (k, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], (k + 1).to_string());
        assert_eq!(f[2], "6", "3 points x 2 rounds");
        let (goals, falls, timeouts): (usize, usize, usize) = (
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
            f[5].parse().unwrap(),
        );
        assert_eq!(goals + falls + timeouts, 6);
    }
    assert!(
        stderr(&out).contains("evaluation after update 2"),
        "{}",
        stderr(&out)
    );
    // A training scenario given as the evaluation is refused, naming the file.
    let train_as_eval = dir.join("bad.ron");
    let base = std::fs::canonicalize("scenarios/near_ball.ron").unwrap();
    std::fs::write(
        &train_as_eval,
        format!(
            "Scenario(name: \"bad\", base: {:?}, training: (evaluate: (every_updates: 1, \
             scenario: {:?})))",
            base.display().to_string(),
            base.display().to_string()
        ),
    )
    .unwrap();
    let refused = engine(&[
        "train",
        &crate::util::display(&train_as_eval),
        "--out",
        &out_dir,
    ]);
    assert_ne!(refused.status.code(), Some(0));
    assert!(
        stderr(&refused).contains("needs an evaluation scenario"),
        "{}",
        stderr(&refused)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn replay_writes_the_trial_and_prints_its_eval_row() {
    let dir = std::env::temp_dir().join(format!("soccer_cli_replay_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out_file = dir.join("p1.svg");
    let args = [
        "replay",
        "scenarios/fixed_positions.ron",
        "--gait-only",
        "--trial",
        "0",
        "--time-limit",
        "2",
        "--out",
    ];
    let mut all: Vec<&str> = args.to_vec();
    let path = out_file.to_string_lossy().into_owned();
    all.push(&path);
    let out = engine(&all);
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = stdout(&out);
    let eval = engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--gait-only",
        "--time-limit",
        "2",
    ]);
    let eval_rows = stdout(&eval);
    let mut lines = eval_rows.lines();
    let expected = format!("{}\n{}\n", lines.next().unwrap(), lines.next().unwrap());
    assert_eq!(rows, expected, "the replay's row is the eval row");
    let svg = std::fs::read_to_string(&out_file).expect("written");
    assert!(svg.starts_with("<svg"), "an SVG filmstrip");
    // A trial that does not exist is bad input.
    let bad = engine(&[
        "replay",
        "scenarios/fixed_positions.ron",
        "--gait-only",
        "--trial",
        "40",
        "--out",
        &path,
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("trial 40 does not exist"),
        "{}",
        stderr(&bad)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn protocol_misuse_is_bad_input_with_status_2() {
    // Training on an evaluation scenario's frozen positions.
    let out = engine(&[
        "train",
        "scenarios/eval_200.ron",
        "--out",
        "/nonexistent/never",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("an evaluation scenario"),
        "{}",
        stderr(&out)
    );
    // A checkpoint that is not there, for every command that reads one.
    for args in [
        vec![
            "eval",
            "scenarios/fixed_positions.ron",
            "--policy",
            "missing.bin",
        ],
        vec!["strip", "missing.bin", "--out", "/nonexistent/x.bin"],
        vec!["export", "missing.bin", "--out", "/nonexistent/dir"],
        vec![
            "train",
            "tests/fixtures/train/tiny.ron",
            "--init-from",
            "missing.bin",
        ],
    ] {
        let out = engine(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("missing.bin"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
    // An output folder that cannot be written, before any work.
    for args in [
        vec![
            "train",
            "tests/fixtures/train/tiny.ron",
            "--out",
            "/dev/null/run",
        ],
        vec![
            "run",
            "tests/fixtures/curricula/tiny.ron",
            "--out",
            "/dev/null/run",
        ],
    ] {
        let out = engine(&args);
        assert_ne!(out.status.code(), Some(0), "{args:?}");
        let err = stderr(&out);
        assert!(
            err.contains("cannot write the run folder") && !err.contains("update 1"),
            "{args:?}: {err}"
        );
    }
    // A run folder already in use, named without an empty stage.
    let dir = std::env::temp_dir().join(format!("soccer_cli_taken_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("curriculum.sha256"), "0\n").expect("write");
    let path = dir.to_string_lossy().into_owned();
    let out = engine(&["run", "tests/fixtures/curricula/tiny.ron", "--out", &path]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("a run is already there") && !err.contains("stage ``"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
