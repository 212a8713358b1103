use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util::{display, engine, log_rows_without_timing, stderr};

const TINY: &str = "tests/fixtures/train/tiny_ranks.ron";

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("soccer_ranks_{tag}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The stored policy of a run folder, as `engine strip` writes it (networks and normaliser;
/// the streams and the optimiser left out).
fn policy_bytes(dir: &Path) -> Vec<u8> {
    let out = dir.join("policy.bin");
    ok(&engine(&[
        "strip",
        &display(&dir.join("checkpoint.bin")),
        "--out",
        &display(&out),
    ]));
    std::fs::read(out).expect("policy")
}

fn train(args: &[&str]) -> Output {
    let mut all = vec!["train", TINY];
    all.extend(args);
    engine(&all)
}

#[test]
fn virtual_ranks_resume_to_the_uninterrupted_run_and_one_rank_is_a_plain_run() {
    let dir = scratch("virtual");
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    ok(&train(&["--virtual-ranks", "2", "--out", &display(&whole)]));
    // 512 steps over 2 ranks of 2 environments × 32 steps: 4 updates.
    let rows = log_rows_without_timing(&whole);
    assert_eq!(rows.len(), 1 + 4);
    let record = std::fs::read_to_string(whole.join("run.json")).expect("record");
    assert!(record.contains("\"ranks\": 2"), "{record}");
    assert!(
        rows.iter().skip(1).any(|r| !r.contains("NaN")),
        "episodes end"
    );
    // Half the budget, then resumed to the whole.
    ok(&train(&[
        "--virtual-ranks",
        "2",
        "--steps",
        "256",
        "--out",
        &display(&parts),
    ]));
    let resumed = engine(&[
        "train",
        TINY,
        "--resume",
        &display(&parts),
        "--steps",
        "512",
        "--virtual-ranks",
        "2",
    ]);
    ok(&resumed);
    assert_eq!(log_rows_without_timing(&parts), rows);
    assert_eq!(policy_bytes(&parts), policy_bytes(&whole));
    // Another number of ranks is refused, naming both.
    let other = engine(&[
        "train",
        TINY,
        "--resume",
        &display(&parts),
        "--steps",
        "1024",
    ]);
    assert!(!other.status.success());
    assert!(
        stderr(&other).contains("2 rank(s); this one has 1"),
        "{}",
        stderr(&other)
    );
    // One virtual rank is the ordinary run.
    let (one, plain) = (dir.join("one"), dir.join("plain"));
    ok(&train(&["--virtual-ranks", "1", "--out", &display(&one)]));
    ok(&train(&["--out", &display(&plain)]));
    assert_eq!(
        log_rows_without_timing(&one),
        log_rows_without_timing(&plain)
    );
    assert_eq!(policy_bytes(&one), policy_bytes(&plain));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_rank_kept_waiting_past_the_deadline_stops_the_run_with_a_clear_error() {
    let dir = scratch("stall");
    // Rank 1 stalls for 3 s before its first exchange; rank 0 waits 0.5 s.
    let o = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args([
            "train",
            TINY,
            "--virtual-ranks",
            "2",
            "--rank-timeout-s",
            "0.5",
        ])
        .args(["--out", &display(&dir)])
        .env("ENGINE_TEST_STALL_RANK", "1:3")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("engine runs");
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("rank 0 of 2: rank(s) [1] did not answer within 0.5 s"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(not(feature = "mpi"))]
#[test]
fn an_engine_without_mpi_refuses_to_train_as_one_of_several_processes() {
    let o = Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(["train", TINY, "--out", &display(&scratch("no_mpi"))])
        .env("PMI_SIZE", "2")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("engine runs");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("built without MPI"), "{}", stderr(&o));
}

/// The MPI launcher matching the library the engine was built against: `ENGINE_MPIEXEC`, else
/// MPICH's `mpiexec.mpich`, else `mpiexec`.
#[cfg(feature = "mpi")]
fn mpiexec() -> String {
    if let Ok(m) = std::env::var("ENGINE_MPIEXEC") {
        return m;
    }
    let found = |name: &str| {
        Command::new(name)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    ["mpiexec.mpich", "mpiexec"]
        .into_iter()
        .find(|m| found(m))
        .expect("an MPI launcher: .ci/run installs MPICH")
        .to_owned()
}

/// `mpiexec -n 2 engine ARGS` on loopback, without ssh (Hydra's fork launcher); one job at a
/// time.
#[cfg(feature = "mpi")]
fn mpi(args: &[&str]) -> Output {
    mpi_with(args, ("ENGINE_TEST_UNUSED", ""))
}

/// [`mpi`] with one more environment variable for every rank.
#[cfg(feature = "mpi")]
fn mpi_with(args: &[&str], (key, value): (&str, &str)) -> Output {
    static ONE_JOB: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = ONE_JOB.lock().unwrap_or_else(|e| e.into_inner());
    Command::new(mpiexec())
        .args(["-launcher", "fork", "-iface", "lo", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .env(key, value)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("mpiexec runs")
}

#[cfg(feature = "mpi")]
#[test]
fn two_mpi_processes_equal_two_virtual_ranks_bit_for_bit_and_resume() {
    let dir = scratch("mpi");
    let (virt, ranks, parts) = (dir.join("virtual"), dir.join("mpi"), dir.join("parts"));
    ok(&train(&["--virtual-ranks", "2", "--out", &display(&virt)]));
    let o = mpi(&["train", TINY, "--out", &display(&ranks)]);
    ok(&o);
    // Rank 0 alone reports.
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(out.matches("trained 4 updates").count(), 1, "{out}");
    assert_eq!(
        log_rows_without_timing(&ranks),
        log_rows_without_timing(&virt)
    );
    assert_eq!(policy_bytes(&ranks), policy_bytes(&virt));
    // Stopped at half the budget and resumed by two processes again.
    ok(&mpi(&[
        "train",
        TINY,
        "--steps",
        "256",
        "--out",
        &display(&parts),
    ]));
    ok(&mpi(&[
        "train",
        TINY,
        "--resume",
        &display(&parts),
        "--steps",
        "512",
    ]));
    assert_eq!(
        log_rows_without_timing(&parts),
        log_rows_without_timing(&virt)
    );
    assert_eq!(policy_bytes(&parts), policy_bytes(&virt));
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "mpi")]
#[test]
fn an_mpi_rank_kept_waiting_past_the_deadline_aborts_the_job_with_a_clear_error() {
    let dir = scratch("mpi_stall");
    // Rank 1 stalls for 3 s before its first exchange; rank 0 waits 0.5 s.
    let o = mpi_with(
        &[
            "train",
            TINY,
            "--rank-timeout-s",
            "0.5",
            "--out",
            &display(&dir),
        ],
        ("ENGINE_TEST_STALL_RANK", "1:3"),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("rank 0 of 2: another rank did not answer within 0.5 s")
            && e.contains("aborting"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
