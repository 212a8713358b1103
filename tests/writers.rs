//! One writer per run folder: a second `engine train --out DIR`, or `engine run --resume DIR`,
//! started while the first run still writes DIR exits 2 naming the folder, and the first run's
//! files come out byte for byte as a run alone would leave them; the lock a killed run leaves
//! behind does not block the next one.

use std::fs::TryLockError;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use soccer_engine::run_folder::{CHECKPOINT, LOCK, LOG, checkpoint_file};

use crate::util::{display, engine, log_rows_without_timing, stderr};

/// A fresh scratch folder for `name`.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("soccer_writers_{name}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    dir
}

/// Starts `engine` with `args` in the background, its output discarded.
fn start(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("engine starts")
}

/// Waits until `file` exists, which the run `child` writes only once it holds its folder.
fn wait_for(file: &Path, child: &mut Child) {
    let begun = Instant::now();
    while !file.exists() {
        assert!(
            child.try_wait().expect("status").is_none(),
            "the run ended before writing {}",
            file.display()
        );
        assert!(
            begun.elapsed() < Duration::from_secs(300),
            "no {} after five minutes",
            file.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Whether another process holds the run folder `dir` (its lock cannot be taken now).
fn held(dir: &Path) -> bool {
    let file = std::fs::File::open(dir.join(LOCK)).expect("a lock file");
    match file.try_lock() {
        Ok(()) => false,
        Err(TryLockError::WouldBlock) => true,
        Err(TryLockError::Error(e)) => panic!("{}: {e}", dir.display()),
    }
}

/// Every file under `dir` with what must not differ between two runs of one seed: its bytes; for
/// a training log its rows without the wall-clock columns; for a checkpoint its header and
/// networks (the optimiser block's serialised order varies from run to run); for the lock file
/// its name only (it holds its writer's process id).
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("a folder") {
            let p = entry.expect("an entry").path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let name = p.file_name().expect("a name");
            let kept = if name == LOCK {
                Vec::new()
            } else if name == CHECKPOINT {
                let blocks = checkpoint_file::read(&p).expect("a checkpoint");
                [blocks.header, blocks.model].concat()
            } else if name == LOG {
                log_rows_without_timing(p.parent().expect("a folder"))
                    .join("\n")
                    .into_bytes()
            } else {
                std::fs::read(&p).expect("a file")
            };
            out.push((p.strip_prefix(dir).expect("inside").to_owned(), kept));
        }
    }
    out.sort();
    out
}

/// Asserts that `second` (a writer started while `first` held `dir`) was refused as it should
/// be: status 2, naming the folder as in use.
fn refused(second: &std::process::Output, dir: &Path) {
    let err = stderr(second);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&display(dir)) && err.contains("in use"),
        "names the folder as in use: {err}"
    );
}

/// Runs `first` into `dir`, starts `second` once `ready` exists, and checks that the second is
/// refused and the first's files equal those of the same run alone in `dir` afterwards.
fn second_writer_is_refused(first: &[&str], second: &[&str], dir: &Path, ready: &Path) {
    let mut run = start(first);
    wait_for(ready, &mut run);
    assert!(held(dir), "the first run holds {}", dir.display());
    refused(&engine(second), dir);
    assert!(
        run.wait().expect("status").success(),
        "the first run ends well"
    );
    let contested = contents(dir);
    // The same run alone, in the same folder (paths inside the files read the same).
    std::fs::remove_dir_all(dir).expect("cleared");
    let alone = engine(first);
    assert!(alone.status.success(), "{}", stderr(&alone));
    let solo = contents(dir);
    let names = |c: &[(PathBuf, Vec<u8>)]| c.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&contested), names(&solo), "the same files");
    for ((name, a), (_, b)) in contested.iter().zip(&solo) {
        assert!(a == b, "{} differs from the run alone", name.display());
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_second_train_into_a_folder_in_use_exits_2_and_leaves_the_first_run_whole() {
    let dir = scratch("train");
    let out = display(&dir);
    let fixture = "tests/fixtures/train/tiny.ron";
    let steps = "4096"; // 64 updates: the first run outlasts the second's start
    let first = ["train", fixture, "--out", &out, "--steps", steps];
    // Started before the first checkpoint, the second would have trained from scratch.
    second_writer_is_refused(&first, &first, &dir, &dir.join(LOG));
}

#[test]
fn a_resume_of_a_curriculum_run_still_going_exits_2_and_leaves_the_first_run_whole() {
    let dir = scratch("run");
    let out = display(&dir);
    let curriculum = "tests/fixtures/curricula/tiny.ron";
    let first = ["run", curriculum, "--out", &out];
    let resume = ["run", curriculum, "--resume", &out];
    let ready = dir.join(soccer_engine::run_folder::CURRICULUM_HASH);
    second_writer_is_refused(&first, &resume, &dir, &ready);
}

#[test]
fn the_lock_of_a_killed_run_does_not_block_the_next() {
    let dir = scratch("killed");
    let out = display(&dir);
    let fixture = "tests/fixtures/train/tiny.ron";
    let mut run = start(&["train", fixture, "--out", &out, "--steps", "1024"]);
    wait_for(&dir.join(CHECKPOINT), &mut run);
    assert!(held(&dir), "the run holds its folder");
    run.kill().expect("SIGKILL"); // kill -9
    run.wait().expect("reaped");
    assert!(dir.join(LOCK).exists(), "the lock file stays behind");
    assert!(!held(&dir), "but nobody holds it");
    let resumed = engine(&["train", fixture, "--resume", &out, "--steps", "1024"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    std::fs::remove_dir_all(&dir).ok();
}
