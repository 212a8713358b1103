//! Stopping the long commands: killed at random moments, a run resumes to exactly what the
//! uninterrupted run writes; Ctrl-C stops every long command with status 130.

use crate::util::{display, engine, log_rows_without_timing, stderr, stdout};

/// The window of kill moments for a job whose uninterrupted run took `whole`: its first third.
/// Two kills then leave at least a third of the work, so the first two land before the end, on
/// a fast machine and on a slow one alike (a fixed window let an idle machine finish first).
fn kill_window_ms(whole: std::time::Duration) -> u64 {
    (whole.as_millis() as u64 / 3).clamp(50, 5_000)
}

/// Starts `engine` with `first`, kills it with SIGKILL at a seeded random moment (within
/// `max_ms` of its start; the first run only once `ready` exists), and again with `resume` after
/// each kill, up to six kills or until a run finishes first; `after_kill` sees each kill's number.
/// Returns the number of kills.
fn kill_repeatedly(
    first: &[&str],
    resume: &[&str],
    ready: &std::path::Path,
    seed: u64,
    max_ms: u64,
    mut after_kill: impl FnMut(usize),
) -> usize {
    use rand::RngExt;
    let mut r = soccer_engine::rng::stream(seed, "kill_moments");
    let mut kills = 0;
    for attempt in 0..6 {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_engine"))
            .args(if attempt == 0 { first } else { resume })
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("engine starts");
        while attempt == 0 && !ready.exists() {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        std::thread::sleep(std::time::Duration::from_millis(r.random_range(0..max_ms)));
        if child.try_wait().expect("status").is_some() {
            break; // it finished before the kill
        }
        child.kill().expect("SIGKILL"); // kill -9
        child.wait().expect("reaped");
        kills += 1;
        after_kill(kills);
    }
    kills
}

#[test]
fn train_killed_at_random_moments_resumes_to_the_uninterrupted_run() {
    let root = std::env::temp_dir().join(format!("soccer_cli_kill_{}", std::process::id()));
    let (whole, killed) = (root.join("whole"), root.join("killed"));
    let fixture = "tests/fixtures/train/tiny.ron";
    let steps = "4096"; // 64 updates, a checkpoint after each
    let started = std::time::Instant::now();
    let out = engine(&[
        "train",
        fixture,
        "--out",
        &display(&whole),
        "--steps",
        steps,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let max_ms = kill_window_ms(started.elapsed());

    let dir = display(&killed);
    let first = ["train", fixture, "--out", &dir, "--steps", steps];
    let resume = ["train", fixture, "--resume", &dir, "--steps", steps];
    // The first run writes its first checkpoint before it may be killed.
    let kills = kill_repeatedly(
        &first,
        &resume,
        &killed.join("checkpoint.bin"),
        5,
        max_ms,
        |k| {
            // Nothing half-written: the checkpoint reads, every log row is whole, and the log holds
            // at most one checkpoint interval (1 update) more than the checkpoint.
            let stored = soccer_engine::rl::checkpoint::read(&killed.join("checkpoint.bin"))
                .unwrap_or_else(|e| panic!("after kill {k}: {e}"));
            let rows = log_rows_without_timing(&killed).len() as u64 - 1;
            let saved = stored.header.counters.updates;
            assert!(
                rows == saved || rows == saved + 1,
                "after kill {k}: {rows} log rows, checkpoint at update {saved}"
            );
        },
    );
    let last = engine(&["train", fixture, "--resume", &dir, "--steps", steps]);
    assert!(last.status.success(), "{}", stderr(&last));
    assert!(kills >= 2, "killed {kills} times");
    assert_eq!(
        log_rows_without_timing(&killed),
        log_rows_without_timing(&whole),
        "killed {kills} times and resumed: the same log as the run never stopped"
    );
    // The same final state: header (counters, normaliser, streams) and policy.
    let read = |dir: &std::path::Path| {
        soccer_engine::rl::checkpoint::read(&dir.join("checkpoint.bin")).expect("checkpoint")
    };
    let (a, b) = (read(&whole), read(&killed));
    assert_eq!(a.header, b.header);
    let device = burn::tensor::Device::flex();
    let (pa, pb) = (
        a.policy(&device).expect("policy"),
        b.policy(&device).expect("policy"),
    );
    let obs: Vec<f32> = (0..pa.obs_dim() * 8)
        .map(|k| (k as f32 * 0.37).sin())
        .collect();
    assert_eq!(pa.act(&obs, 8), pb.act(&obs, 8), "identical final policies");
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn run_killed_at_random_moments_resumes_to_the_uninterrupted_run() {
    let root = std::env::temp_dir().join(format!("soccer_cli_run_kill_{}", std::process::id()));
    let (whole, killed) = (root.join("whole"), root.join("killed"));
    let curriculum = "tests/fixtures/curricula/tiny.ron";
    let started = std::time::Instant::now();
    let out = engine(&["run", curriculum, "--out", &display(&whole)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let max_ms = kill_window_ms(started.elapsed());

    let dir = display(&killed);
    let first = ["run", curriculum, "--out", &dir];
    let resume = ["run", curriculum, "--resume", &dir];
    // The first run gets as far as its hash file, or there is no run to resume.
    let ready = killed.join("curriculum.sha256");
    let kills = kill_repeatedly(&first, &resume, &ready, 6, max_ms, |_| ());
    let last = engine(&["run", curriculum, "--resume", &dir]);
    assert!(last.status.success(), "{}", stderr(&last));
    assert!(kills >= 2, "killed {kills} times");
    // Every stage's result as in the run never stopped.
    for stage in ["first", "second", "weak"] {
        assert_eq!(
            log_rows_without_timing(&killed.join(stage)),
            log_rows_without_timing(&whole.join(stage)),
            "{stage} after {kills} kills"
        );
    }
    for stage in [
        "eval_first",
        "eval_gait",
        "first_vs_gait",
        "diagnose",
        "eval_rule",
    ] {
        let rows =
            |d: &std::path::Path| std::fs::read(d.join(stage).join("rows.json")).expect("rows");
        assert_eq!(rows(&killed), rows(&whole), "{stage} after {kills} kills");
    }
    assert!(killed.join("report.md").exists());
    std::fs::remove_dir_all(&root).ok();
}

/// Waits until the process `pid` catches SIGINT (its Ctrl-C handler is installed): on Linux as
/// `/proc/PID/status` says, elsewhere after a second.
#[cfg(unix)]
fn wait_for_ctrl_c_handler(pid: u32) {
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(20) {
        let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) else {
            std::thread::sleep(std::time::Duration::from_secs(1));
            return;
        };
        let caught = status
            .lines()
            .find_map(|l| l.strip_prefix("SigCgt:"))
            .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
            .unwrap_or(0);
        if caught & (1 << (2 - 1)) != 0 {
            return; // SIGINT is signal 2
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the engine never installed its Ctrl-C handler");
}

/// Starts `engine` with `args`, presses Ctrl-C once `ready` exists (when given) and the handler is
/// in place, and returns what it printed and its status.
#[cfg(unix)]
fn ctrl_c(args: &[&str], ready: Option<&std::path::Path>) -> std::process::Output {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("engine starts");
    wait_for_ctrl_c_handler(child.id());
    while ready.is_some_and(|p| !p.exists()) {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success(), "SIGINT sent");
    child.wait_with_output().expect("engine ends")
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_every_long_command_with_status_130() {
    let dir = std::env::temp_dir().join(format!("soccer_cli_ctrl_c_{}", std::process::id()));
    let run_dir = display(&dir.join("train"));
    // Training stops at its next checkpoint, which resumes.
    let out = ctrl_c(
        &[
            "train",
            "tests/fixtures/train/tiny.ron",
            "--steps",
            "640000",
            "--out",
            &run_dir,
        ],
        Some(&dir.join("train").join("checkpoint.bin")),
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("error: interrupted after update ")
            && err.contains(&format!("the run resumes with --resume {run_dir}")),
        "{err}"
    );
    assert!(
        stdout(&out).is_empty(),
        "no `trained` line: {}",
        stdout(&out)
    );
    soccer_engine::rl::checkpoint::read(&dir.join("train").join("checkpoint.bin"))
        .expect("a checkpoint that resumes");
    // An evaluation stops before its next wave (one trial each here) and writes no rows.
    let rows = dir.join("rows.csv");
    let out = ctrl_c(
        &[
            "eval",
            "scenarios/fixed_positions.ron",
            "--baseline",
            "--envs",
            "1",
            "--threads",
            "1",
            "--out",
            &display(&rows),
        ],
        None,
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("error: interrupted "), "{err}");
    assert!(!rows.exists(), "no rows written");
    std::fs::remove_dir_all(&dir).ok();
}
