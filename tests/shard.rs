//! Evaluation shards: played apart (by flag, by a Slurm array's variables, by a Kubernetes
//! Indexed Job's) and merged, in any order, into the unsharded rows byte for byte.

use std::process::{Command, Output};

use crate::util::{display, engine, stderr, stdout};

/// `engine eval` of the P1..P8 set on the gait alone, 2 s a trial, with `extra` arguments and
/// environment `vars`.
fn eval(extra: &[&str], vars: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_engine"));
    c.args([
        "eval",
        "scenarios/fixed_positions.ron",
        "--gait-only",
        "--time-limit",
        "2",
    ])
    .args(extra)
    .current_dir(env!("CARGO_MANIFEST_DIR"));
    for name in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(name);
    }
    c.envs(vars.iter().copied());
    let out = c.output().expect("engine runs");
    assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
    out
}

#[test]
fn sharded_then_merged_rows_equal_the_unsharded_rows_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("soccer_shards_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let whole = stdout(&eval(&[], &[]));
    // Shard 0 by flag, shard 1 as Slurm array task 11 of 10..12, shard 2 as an Indexed Job pod.
    let shards = [
        eval(&["--shard", "0/3"], &[]),
        eval(
            &["--shard", "slurm"],
            &[
                ("SLURM_ARRAY_TASK_ID", "11"),
                ("SLURM_ARRAY_TASK_MIN", "10"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        ),
        eval(&["--shards", "3"], &[("JOB_COMPLETION_INDEX", "2")]),
    ];
    let mut files = Vec::new();
    for (i, out) in shards.iter().enumerate() {
        let text = stdout(out);
        assert!(
            text.starts_with(&format!("# soccer_engine eval shard: shard={i}/3 ")),
            "{text}"
        );
        let path = dir.join(format!("shard{i}.csv"));
        std::fs::write(&path, text).expect("writes");
        files.push(display(&path));
    }
    let merged = dir.join("merged.csv");
    let (a, b, c) = (&files[0], &files[1], &files[2]);
    let out = engine(&["merge", c, a, b, "--out", &display(&merged)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&merged).expect("merged"), whole);
    assert!(whole.lines().count() == 41, "40 trials and the header");

    // A missing shard, a doubled one, and a shard of another time limit are refused.
    let refused = |args: &[&str], says: &str| {
        let out = engine(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(stderr(&out).contains(says), "{}", stderr(&out));
    };
    refused(&["merge", a, b], "shard 2 of 3 missing");
    refused(&["merge", a, b, b, c], "are both shard 1/3");
    let other = dir.join("other.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args([
            "eval",
            "scenarios/fixed_positions.ron",
            "--gait-only",
            "--time-limit",
            "3",
        ])
        .args(["--shard", "2/3", "--out", &display(&other)])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("engine runs");
    assert!(out.status.success(), "{}", stderr(&out));
    refused(
        &["merge", a, b, &display(&other)],
        "their time limit differ",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_curriculum_evaluation_played_in_shards_gives_the_rows_of_the_whole_run() {
    let curriculum = "tests/fixtures/curricula/tiny.ron";
    let base = std::env::temp_dir().join(format!("soccer_run_shards_{}", std::process::id()));
    std::fs::remove_dir_all(&base).ok();
    let (whole, sharded, early) = (base.join("whole"), base.join("sharded"), base.join("early"));
    let run = |args: &[&str]| {
        let out = engine(&[&["run", curriculum], args].concat());
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        out
    };
    run(&["--out", &display(&whole)]);
    // Trained to the first evaluation, its two shards played apart, then the rest of the run.
    let s = display(&sharded);
    run(&["--out", &s, "--until", "eval_first"]);
    assert!(
        !sharded.join("eval_first").exists(),
        "--until stops before the stage"
    );
    for shard in ["1/2", "0/2"] {
        let out = run(&["--resume", &s, "--shard", shard]);
        assert!(
            stdout(&out).contains("eval_first/shards/"),
            "{}",
            stdout(&out)
        );
    }
    run(&["--resume", &s]);
    for file in [
        "eval_first/rows.csv",
        "eval_first/rows.json",
        "eval_first/summary.txt",
        "eval_gait/rows.csv",
        "first_vs_gait/summary.txt",
        "diagnose/rows.json",
        "eval_rule/rows.csv",
        "report.md",
    ] {
        assert_eq!(
            std::fs::read(whole.join(file)).expect(file),
            std::fs::read(sharded.join(file)).expect(file),
            "{file}"
        );
    }

    // A shard of a run whose next stage trains is refused; so is an incomplete set of shards.
    let e = display(&early);
    run(&["--out", &e, "--until", "second"]);
    let out = engine(&["run", curriculum, "--resume", &e, "--shard", "0/2"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("the run's next stage, `second`, is a Train stage"),
        "{}",
        stderr(&out)
    );
    run(&["--resume", &e, "--until", "eval_first"]);
    run(&["--resume", &e, "--shard", "0/2"]);
    let out = engine(&["run", curriculum, "--resume", &e]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("shard 1 of 2 missing"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn the_cluster_recipes_parse_and_name_files_that_exist() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cluster");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("examples/cluster") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).expect("text");
        if path.extension().is_some_and(|e| e == "sh") {
            let out = Command::new("bash")
                .arg("-n")
                .arg(&path)
                .output()
                .expect("bash");
            assert!(out.status.success(), "{}: {}", display(&path), stderr(&out));
        }
        // Every repository file a recipe names is there.
        for word in text.split(|c: char| c.is_whitespace() || "\"'=$(){}:".contains(c)) {
            let word = word.trim_start_matches('-');
            let named = ["curricula/", "scenarios/", "policies/"]
                .iter()
                .any(|d| word.starts_with(d));
            if named && word.ends_with(".ron") || named && word.ends_with(".bin") {
                let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(word);
                assert!(file.is_file(), "{} names {word}", display(&path));
                seen += 1;
            }
        }
    }
    assert!(
        seen >= 6,
        "the recipes name the repository's files ({seen})"
    );
}
