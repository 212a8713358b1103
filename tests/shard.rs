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
