//! A curriculum's `Evaluate` stage played in shards: `engine run --resume DIR --shard I/N` plays
//! shard I of the run's next evaluation (every stage before it done) into
//! `STAGE/shards/I-of-N.json`, each shard in its own process and none holding the run folder;
//! the next unsharded `engine run --resume DIR` takes the complete set of shards as the stage's
//! rows (the same rows, byte for byte, as playing it whole) and runs on.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{RunError, RunOptions, StagePlayer};
use crate::config::{Curriculum, Stage};
use crate::eval::TrialRow;
use crate::run_folder::{ROWS, stage_folder, write_atomic};
use crate::shard::{Shard, ShardHeader};

/// The folder of an `Evaluate` stage's shards.
pub const SHARDS: &str = "shards";

/// One shard of an `Evaluate` stage, as stored.
#[derive(Serialize, Deserialize)]
struct StoredShard {
    /// What it is a shard of.
    header: ShardHeader,
    /// Its trials' rows, in trial order.
    rows: Vec<TrialRow>,
}

/// The file of shard `shard` in the stage folder `stage_dir`.
fn shard_file(stage_dir: &Path, shard: Shard) -> PathBuf {
    stage_dir
        .join(SHARDS)
        .join(format!("{}-of-{}.json", shard.index, shard.count))
}

/// Plays shard `shard` of the first `Evaluate` stage of `curriculum` without its rows in `dir`,
/// every stage before it being done; returns the shard's file.
pub(super) fn play(
    curriculum: &Curriculum,
    dir: &Path,
    opts: &RunOptions,
    robot: &crate::robot::Robot,
    shard: Shard,
) -> Result<PathBuf, RunError> {
    let stage = next_stage(curriculum, dir)?;
    let Stage::Evaluate {
        name,
        scenario,
        controller,
        time_limit_s,
    } = stage
    else {
        return Err(RunError::Folder(format!(
            "{}: the run's next stage, `{}`, is a {} stage, not an evaluation, so there is \
             nothing to shard: run it first (`engine run --resume {} --until STAGE` stops \
             before the stage named)",
            dir.display(),
            stage.name(),
            stage.kind(),
            dir.display()
        )));
    };
    let failed = |message: String| RunError::Stage {
        stage: name.clone(),
        message,
    };
    let scenario = curriculum
        .scenario(scenario)
        .expect("the checker loaded every scenario");
    let player = StagePlayer::new(
        curriculum,
        dir,
        (scenario, controller),
        time_limit_s.map(|t| t.get()),
    )
    .map_err(failed)?;
    let header = player
        .shard_of(scenario, shard.index, shard.count)
        .map_err(failed)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows = crate::eval::evaluate_trials(
        scenario,
        robot,
        &player.controller,
        player.limit,
        (64, threads),
        &opts.stop,
        Some(shard.trials(header.total)),
    )
    .map_err(|message| {
        if opts.stop.requested() {
            RunError::Interrupted {
                stage: name.clone(),
            }
        } else {
            failed(message)
        }
    })?;
    let stage_dir = stage_folder(dir, name);
    let path = shard_file(&stage_dir, shard);
    let parent = path.parent().expect("in the shards folder");
    std::fs::create_dir_all(parent).map_err(|e| failed(format!("{}: {e}", parent.display())))?;
    let json = serde_json::to_string(&StoredShard { header, rows }).expect("serialises");
    write_atomic(&path, json.as_bytes()).map_err(failed)?;
    Ok(path)
}

/// The first stage of `curriculum` not done in `dir`.
fn next_stage<'c>(curriculum: &'c Curriculum, dir: &Path) -> Result<&'c Stage, RunError> {
    for (index, stage) in curriculum.stages().iter().enumerate() {
        let done = match stage {
            Stage::Train { .. } => super::train_done(curriculum, index, dir)?,
            _ => stage_folder(dir, stage.name()).join(ROWS).exists(),
        };
        if !done {
            return Ok(stage);
        }
    }
    Err(RunError::Folder(format!(
        "{}: every stage is done; there is no evaluation left to shard",
        dir.display()
    )))
}

/// The rows of the stage in `stage_dir` from its stored shards, when it has any: the complete
/// set of one evaluation, the one the stage plays (`expected`, its shard index aside), each
/// shard holding its trials. `None` without a shards folder.
pub(super) fn merged(
    stage_dir: &Path,
    expected: &ShardHeader,
) -> Result<Option<Vec<TrialRow>>, String> {
    let folder = stage_dir.join(SHARDS);
    if !folder.is_dir() {
        return Ok(None);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .map_err(|e| format!("{}: {e}", folder.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut stored = Vec::with_capacity(files.len());
    for path in &files {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let shard: StoredShard = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a stored shard: {e}", path.display()))?;
        stored.push((path.display().to_string(), shard));
    }
    let redo = format!(
        "; play what is missing with `engine run --resume DIR --shard I/N`, or remove {} to \
         play the stage whole",
        folder.display()
    );
    let headers: Vec<(&str, &ShardHeader)> = stored
        .iter()
        .map(|(n, s)| (n.as_str(), &s.header))
        .collect();
    let order = crate::shard::order(&headers).map_err(|e| e + &redo)?;
    let (name, first) = &stored[order[0]];
    if let Some(what) = crate::shard::difference(
        &first.header,
        &ShardHeader {
            shard: first.header.shard,
            ..expected.clone()
        },
    ) {
        return Err(format!(
            "{name} is a shard of another evaluation than this stage plays: its {what} differs{redo}"
        ));
    }
    let mut rows = Vec::with_capacity(expected.total);
    for k in order {
        let (name, s) = &stored[k];
        crate::shard::check_rows(name, &s.header, s.rows.iter().map(|r| Some(r.index)))?;
        rows.extend(s.rows.iter().cloned());
    }
    eprintln!(
        "{}: the rows of {} shards",
        stage_dir.display(),
        files.len()
    );
    Ok(Some(rows))
}
