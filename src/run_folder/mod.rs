//! The run folder: what `engine train` and `engine run` leave on disk, named in one place; the
//! one way the engine writes a file (to a temporary name, then renamed) and reads one whole
//! (bounded); and who may write a run folder (one process at a time, [`hold`]).
//!
//! A training run folder (`engine train --out DIR`, and each `Train` stage's folder) holds
//! [`SCENARIO`], [`RUN_RECORD`] ([`RunRecord`]), [`CHECKPOINT`], [`LOG`] and, with a periodic
//! evaluation, [`EVAL_LOG`]. A curriculum run folder (`engine run`) holds [`CURRICULUM`],
//! [`CURRICULUM_HASH`], one folder per stage ([`stage_folder`]) and the report ([`REPORT`],
//! [`REPORT_JSON`], [`TABLES`], [`PLOTS`], [`REPLAY_GIFS`]); an `Evaluate` stage's folder holds
//! [`SCENARIO`], [`ROWS_CSV`], [`SUMMARY`], [`REPLAYS`] and, written last, [`ROWS`]; `Compare`
//! and `Diagnose` stages write [`SUMMARY`] and [`ROWS`]. Every run folder a process writes holds
//! [`LOCK`] as well.
//!
//! The checkpoint file's framing sits here too ([`checkpoint_file`]), below the learner, so that
//! a configuration can check a checkpoint it names without reaching into the learner.

pub mod checkpoint_file;
mod record;

pub use record::RunRecord;

use std::io::Write;
use std::path::{Path, PathBuf};

/// A training run's resolved scenario; also the one an `Evaluate` stage played, beside its rows.
pub const SCENARIO: &str = "scenario.ron";
/// A training run's settings ([`RunRecord`]).
pub const RUN_RECORD: &str = "run.json";
/// A training run's latest checkpoint (every `checkpoint_every` updates and at the end).
pub const CHECKPOINT: &str = "checkpoint.bin";
/// A training run's log: one row per update.
pub const LOG: &str = "log.csv";
/// A training run's periodic evaluations: one row per evaluation.
pub const EVAL_LOG: &str = "eval_log.csv";

/// The file an `Evaluate`, `Compare` or `Diagnose` stage writes last; its presence marks the
/// stage done.
pub const ROWS: &str = "rows.json";
/// An `Evaluate` stage's rows as CSV.
pub const ROWS_CSV: &str = "rows.csv";
/// A stage's summary, as it printed it.
pub const SUMMARY: &str = "summary.txt";
/// The file beside an `Evaluate` stage's rows that holds its picked replays.
pub const REPLAYS: &str = "replays.json";

/// A curriculum run's resolved curriculum.
pub const CURRICULUM: &str = "curriculum.ron";
/// The SHA-256 of a curriculum run's curriculum with its scenarios.
pub const CURRICULUM_HASH: &str = "curriculum.sha256";
/// The report.
pub const REPORT: &str = "report.md";
/// The report's numbers.
pub const REPORT_JSON: &str = "report.json";
/// The report's CSV tables.
pub const TABLES: &str = "tables";
/// The report's plots.
pub const PLOTS: &str = "plots";
/// The report's replay GIFs.
pub const REPLAY_GIFS: &str = "replays";
/// The run folder's entry that holds stage folders run again after an earlier Train stage's
/// budget grew.
pub const SUPERSEDED: &str = "superseded";

/// What a run folder holds beside its stage folders (`engine run` and `engine report` write
/// these): no stage may take one of these names.
pub const RUN_ENTRIES: [&str; 8] = [
    CURRICULUM,
    CURRICULUM_HASH,
    REPORT,
    REPORT_JSON,
    TABLES,
    PLOTS,
    REPLAY_GIFS,
    SUPERSEDED,
];

/// The file whose lock marks a run folder in use (see [`hold`]). Its name starts with a `.`, so
/// no stage folder can take it; the file stays after the run, only the lock on it counts.
pub const LOCK: &str = ".lock";

/// The folder of stage `stage` inside the run folder `run`: the one way a stage name becomes a
/// path. The checker refuses any stage name that is not a plain file name at load; this refuses
/// it again here, so no write can leave the run folder even if a name slipped past the checker.
pub fn stage_folder(run: &Path, stage: &str) -> PathBuf {
    let mut parts = Path::new(stage).components();
    assert!(
        matches!(
            (parts.next(), parts.next()),
            (Some(std::path::Component::Normal(_)), None)
        ) && !stage.starts_with('.')
            && !RUN_ENTRIES.iter().any(|e| e.eq_ignore_ascii_case(stage)),
        "stage name `{stage}` is not a plain name inside the run folder"
    );
    run.join(stage)
}

/// The stored result [`ROWS`] of the stage `name` in the run folder `dir`.
pub fn stage_result<T: serde::de::DeserializeOwned>(dir: &Path, name: &str) -> Result<T, String> {
    let path = stage_folder(dir, name).join(ROWS);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: malformed: {e}", path.display()))
}

/// Creates the folder `dir` if needed and checks a file can be written there, before any work
/// is done (a run that cannot save its checkpoints must not start).
pub fn check_writable(dir: &Path) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("{}: cannot write the run folder: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".write_probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file path", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    let write = || -> std::io::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: cannot write: {e}", path.display())
    })
}

/// Copies what `engine report` reads from the run folder `run` (or the parent of a run for
/// several seeds) into `out`, a folder that does not exist yet or is empty: every file but the
/// checkpoints (`*.bin`), the lock and other names starting with `.`, and the [`SUPERSEDED`]
/// stage folders; with `replays` false also the stored replays ([`REPLAYS`] and the
/// [`REPLAY_GIFS`] folder: tens of MB for a long curriculum), so that the report rebuilt there has
/// none. The copy is small enough to commit and rebuilds the same report. Returns the files
/// copied, relative to `out`, in a stable order.
pub fn publish(run: &Path, out: &Path, replays: bool) -> Result<Vec<PathBuf>, String> {
    if !run.is_dir() {
        return Err(format!("{}: not a folder", run.display()));
    }
    if let Ok(mut entries) = std::fs::read_dir(out)
        && entries.next().is_some()
    {
        return Err(format!(
            "{}: the folder to publish into is not empty; remove it or choose another (nothing \
             there is overwritten)",
            out.display()
        ));
    }
    let canonical =
        |p: &Path| std::fs::canonicalize(p).map_err(|e| format!("{}: {e}", p.display()));
    let created = !out.exists();
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create: {e}", out.display()))?;
    if canonical(out)?.starts_with(canonical(run)?) {
        if created {
            let _ = std::fs::remove_dir(out);
        }
        return Err(format!(
            "{}: the folder to publish into lies inside the run folder {}",
            out.display(),
            run.display()
        ));
    }
    let mut copied = Vec::new();
    copy_published(run, out, Path::new(""), replays, &mut copied)?;
    Ok(copied)
}

/// [`publish`] of the folder `rel` below `from`, into the same place below `to`.
fn copy_published(
    from: &Path,
    to: &Path,
    rel: &Path,
    replays: bool,
    copied: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let dir = from.join(rel);
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .map(|e| {
            e.map(|e| e.path())
                .map_err(|e| format!("{}: {e}", dir.display()))
        })
        .collect::<Result<_, _>>()?;
    entries.sort();
    for path in entries {
        let name = path.file_name().expect("a folder entry has a name");
        let text = name.to_string_lossy();
        let replay = text == REPLAYS || (text == REPLAY_GIFS && path.is_dir());
        if text.starts_with('.') || text == SUPERSEDED || (replay && !replays) {
            continue;
        }
        let rel = rel.join(name);
        if path.is_dir() {
            copy_published(from, to, &rel, replays, copied)?;
        } else if path.extension().is_none_or(|e| e != "bin") {
            let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            write_atomic(&to.join(&rel), &bytes)?;
            copied.push(rel);
        }
    }
    Ok(())
}

/// What keeps `path` from being read as a file: missing, a folder, or not a regular file (a
/// device, a FIFO, a socket); `None` when it is a regular file.
pub fn file_problem(path: &Path) -> Option<String> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Some("does not exist".into()),
        Err(e) => Some(format!("cannot be read: {e}")),
        Ok(m) if m.is_dir() => Some("is a folder, not a file".into()),
        Ok(m) if !m.is_file() => {
            Some("is not a regular file (a device, a FIFO or a socket?)".into())
        }
        Ok(_) => None,
    }
}

/// The bytes of the regular file `path`, at most `limit` of them: anything else (a folder, a
/// device, a FIFO, a larger file) is refused before reading, with a message saying what it is.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    if let Some(problem) = file_problem(path) {
        return Err(problem);
    }
    let len = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    if len > limit {
        return Err(format!("is {len} bytes; expected at most {limit}"));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(format!("grew past {limit} bytes while being read"));
    }
    Ok(bytes)
}

/// A run folder held for writing by this process, for as long as this value lives: an exclusive
/// advisory lock (`flock` on Linux) on the folder's [`LOCK`] file. The kernel releases it when
/// the process ends, however it ends, so a `kill -9` leaves nothing stale behind.
#[derive(Debug)]
pub struct Held {
    /// The open lock file; closing it releases the lock.
    _file: std::fs::File,
}

/// Why a run folder cannot be held.
#[derive(Debug, thiserror::Error)]
pub enum HoldError {
    /// Occurs when another process holds the folder: a run is writing there now.
    #[error(
        "{}: the run folder is in use by another run{}; wait for it to end, or choose another \
         folder",
        .dir.display(),
        .holder.map_or(String::new(), |pid| format!(" (process {pid})"))
    )]
    InUse {
        /// The folder.
        dir: PathBuf,
        /// The holder's process id, when its lock file says.
        holder: Option<u32>,
    },
    /// Occurs when the lock file cannot be opened or locked.
    #[error("{}: cannot lock the run folder: {message}", .dir.display())]
    Io {
        /// The folder.
        dir: PathBuf,
        /// What failed.
        message: String,
    },
}

/// Holds the existing folder `dir` for writing (see [`Held`]), or says that another process
/// does. The lock file records the holder's process id, for the message a second writer gets.
pub fn hold(dir: &Path) -> Result<Held, HoldError> {
    let mut file = lock(dir, std::fs::File::try_lock)?;
    let io = |e: std::io::Error| HoldError::Io {
        dir: dir.to_owned(),
        message: e.to_string(),
    };
    file.set_len(0).map_err(io)?;
    writeln!(file, "{}", std::process::id()).map_err(io)?;
    Ok(Held { _file: file })
}

/// The lock file of `dir`, opened (created if need be) and locked by `try_lock`; a lock held
/// elsewhere is [`HoldError::InUse`], naming the holder the file records.
fn lock(
    dir: &Path,
    try_lock: fn(&std::fs::File) -> Result<(), std::fs::TryLockError>,
) -> Result<std::fs::File, HoldError> {
    let path = dir.join(LOCK);
    let io = |e: std::io::Error| HoldError::Io {
        dir: dir.to_owned(),
        message: e.to_string(),
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io)?;
    match try_lock(&file) {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(HoldError::InUse {
            dir: dir.to_owned(),
            holder: std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| t.trim().parse().ok()),
        }),
        Err(std::fs::TryLockError::Error(e)) => Err(io(e)),
    }
}

/// Holds the existing folder `dir` shared with other readers that write only files of their
/// own in it (evaluation shards): no process holds it for writing meanwhile.
pub fn hold_shared(dir: &Path) -> Result<Held, HoldError> {
    Ok(Held {
        _file: lock(dir, std::fs::File::try_lock_shared)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stage_folder_is_a_direct_child_of_the_run_folder() {
        let run = Path::new("runs/r");
        assert_eq!(stage_folder(run, "near_ball"), run.join("near_ball"));
        for bad in ["..", ".", "a/b", "/etc", "../x", "report.md", ".hidden", ""] {
            let caught = std::panic::catch_unwind(|| stage_folder(run, bad));
            assert!(caught.is_err(), "`{bad}` must not become a path");
        }
    }

    #[test]
    fn a_held_folder_is_refused_to_a_second_writer_until_it_is_let_go() {
        let dir = std::env::temp_dir().join(format!("soccer_hold_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = hold(&dir).expect("a free folder");
        let second = hold(&dir).expect_err("held by the first");
        assert!(
            matches!(&second, HoldError::InUse { holder: Some(pid), .. } if *pid == std::process::id()),
            "{second}"
        );
        let text = second.to_string();
        assert!(
            text.contains(&dir.display().to_string()) && text.contains("in use"),
            "{text}"
        );
        drop(first);
        let again = hold(&dir).expect("let go");
        drop(again);
        assert!(
            dir.join(LOCK).exists(),
            "the lock file stays; only its lock counts"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
