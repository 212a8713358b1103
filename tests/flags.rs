//! Command-line numbers are checked as carefully as the RON files' numbers: a number a flag cannot
//! take exits with status 2 and an error naming the flag, before any work; a number rounded to
//! what the engine can do says what it was rounded to.

use crate::util::{engine, stderr};

/// Runs `args` and checks that it is refused as bad input naming `flag`.
fn refused(args: &[&str], flag: &str) {
    let out = engine(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(flag), "{args:?} names {flag}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}: nothing played or written");
}

#[test]
fn a_time_limit_that_is_not_a_positive_number_is_refused() {
    // `nan` played with no limit and printed 35/40 as if it were a result.
    refused(
        &[
            "eval",
            "scenarios/fixed_positions.ron",
            "--baseline",
            "--time-limit",
            "nan",
        ],
        "--time-limit",
    );
    for bad in ["inf", "0", "-1", "ten"] {
        refused(
            &[
                "eval",
                "scenarios/fixed_positions.ron",
                "--gait-only",
                "--time-limit",
                bad,
            ],
            "--time-limit",
        );
    }
    refused(&replay("nan", "/nonexistent/t.gif"), "--time-limit");
}

/// `engine replay` of the first fixed position by the gait prior alone.
fn replay<'a>(time_limit: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "replay",
        "scenarios/fixed_positions.ron",
        "--gait-only",
        "--trial",
        "0",
        "--time-limit",
        time_limit,
        "--out",
        out,
    ]
}

#[test]
fn training_flags_take_counts_of_at_least_one() {
    // `--steps 0` trained 20,480 steps without a word. The folder cannot be written, so a flag
    // that got through would fail there instead (status 1), not train.
    let train = |flag: &str, value: &str| {
        refused(
            &[
                "train",
                "scenarios/near_ball.ron",
                flag,
                value,
                "--out",
                "/dev/null/run",
            ],
            flag,
        );
    };
    train("--steps", "0");
    train("--envs", "0");
    train("--threads", "0");
    train("--steps", "1.5");
    // More environments than the buffer holds one step of each of.
    train("--envs", "1000000");
}

#[test]
fn a_rounded_step_budget_says_what_it_was_rounded_to() {
    let dir = std::env::temp_dir().join(format!("soccer_flags_round_{}", std::process::id()));
    let out = engine(&[
        "train",
        "tests/fixtures/train/tiny.ron",
        "--steps",
        "100",
        "--out",
        &crate::util::display(&dir),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out)
            .contains("note: --steps 100 is rounded up to 2 updates of 64 experiences (128 steps;"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn evaluation_flags_take_counts_of_at_least_one() {
    for flag in ["--envs", "--threads"] {
        refused(
            &[
                "eval",
                "scenarios/fixed_positions.ron",
                "--gait-only",
                flag,
                "0",
            ],
            flag,
        );
    }
}

#[test]
fn walking_commands_and_times_are_finite() {
    // `--vx nan` walked and reported "stayed up".
    for (flag, bad) in [
        ("--vx", "nan"),
        ("--vy", "inf"),
        ("--yaw-rate", "NaN"),
        ("--seconds", "nan"),
        ("--stand", "inf"),
        ("--every", "0"),
        ("--every", "nan"),
    ] {
        refused(&["walk", flag, bad], flag);
    }
}

#[test]
fn benchmark_flags_are_checked_too() {
    for (what, flag, bad) in [
        ("walk", "--commands", "0"),
        ("walk", "--seconds", "0"),
        ("walk", "--settle", "nan"),
        ("ppo", "--envs", "0"),
        ("ppo", "--threads", "0"),
        ("ppo", "--steps", "0"),
        ("env", "--envs", "0"),
        ("env", "--seconds", "nan"),
        ("env", "--seconds", "1e39"),
        ("soak", "--envs", "0"),
        ("soak", "--threads", "0"),
        ("soak", "--decisions", "0"),
        ("physics", "--envs", "0"),
        ("physics", "--threads", "0"),
        ("physics", "--seconds", "0"),
        ("physics", "--iterations", "0"),
        ("physics", "--substeps", "0"),
    ] {
        refused(&["bench", what, flag, bad], flag);
    }
    // Both numbers fine alone, not together: the settling time must leave time to measure.
    refused(
        &["bench", "walk", "--seconds", "2", "--settle", "2"],
        "--settle",
    );
}

#[test]
fn a_replay_s_file_extension_names_its_format() {
    // `--out t.txt` wrote a GIF into t.txt.
    let dir = std::env::temp_dir().join(format!("soccer_flags_replay_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (file, format) in [
        ("t.txt", None),
        ("t.json", Some("gif")),
        ("t.GIF", Some("svg")),
    ] {
        let out = crate::util::display(&dir.join(file));
        let mut args = replay("1", &out);
        if let Some(f) = format {
            args.extend(["--format", f]);
        }
        refused(&args, "--out");
        assert!(!dir.join(file).exists(), "{file}: nothing written");
    }
    std::fs::remove_dir_all(&dir).ok();
}
