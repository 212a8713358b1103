//! Running a curriculum stage by stage into a run folder.
//!
//! The whole curriculum (every stage, every scenario, every reference) is checked first; then the
//! stages run in order. The run folder holds `curriculum.ron` (resolved) and `curriculum.sha256`,
//! and one folder per stage. `Train` stages run the same code as `engine train` (their folder is
//! a training run folder); a later `Train` stage's `init_from` starts from the earlier stage's
//! final checkpoint. Resuming a run skips finished `Train` stages and continues an unfinished one
//! from its last checkpoint; a changed curriculum is refused.
//!
//! Evaluation, diagnosis and comparison need parts of the engine that are not built yet, so those
//! stages say plainly what they are missing instead of pretending to run.

use std::path::{Path, PathBuf};

use crate::config::{Curriculum, Stage};
use crate::error::ConfigError;
use crate::train::{self, Overrides, Progress, Start};

/// Why a curriculum run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Occurs when the curriculum or a scenario it names is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Occurs when a stage needs a part of the engine this build does not have.
    #[error("stage `{stage}` ({kind}) cannot run yet: {reason}")]
    NotRunnable {
        /// The stage's label.
        stage: String,
        /// The stage's kind.
        kind: &'static str,
        /// What is missing.
        reason: &'static str,
    },
    /// Occurs when a stage fails while running, or the run folder cannot be used.
    #[error("stage `{stage}`: {message}")]
    Stage {
        /// The stage's label (empty for the run folder itself).
        stage: String,
        /// What went wrong.
        message: String,
    },
}

/// What the stage kind needs that this build does not have, or `None` when it can run.
pub fn missing_capability(stage: &Stage) -> Option<&'static str> {
    match stage {
        Stage::Train { ball: Some(_), .. } => Some(
            "a Train stage with its own `ball` distribution trains on a diagnosed cell, which needs \
             evaluation and diagnosis, not built yet",
        ),
        Stage::Train { .. } => None,
        Stage::Evaluate { .. } => Some(
            "evaluating a controller over a protocol (per-trial rows, statistics) is not built yet",
        ),
        Stage::Diagnose { .. } => Some(
            "diagnosis needs the per-trial results of an evaluation, which this build cannot produce yet",
        ),
        Stage::Compare { .. } => Some(
            "comparison needs the per-trial results of two evaluations, which this build cannot produce yet",
        ),
    }
}

/// How to run a curriculum.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The run folder (default `runs/<curriculum name>`).
    pub out: Option<PathBuf>,
    /// Continue the run already in the folder.
    pub resume: bool,
    /// The robot's drive file.
    pub robot: PathBuf,
}

/// The stages a run finished.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The run folder.
    pub dir: PathBuf,
    /// Labels of the stages done (run now or before a resume).
    pub done: Vec<String>,
}

/// Loads and checks the curriculum at `path`, then runs its stages in order until one cannot
/// run. `progress` makes the progress reporter of each training stage.
pub fn run(
    path: &Path,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
) -> Result<RunSummary, RunError> {
    let curriculum = Curriculum::load(path)?;
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&curriculum.file().name));
    let folder = |message: String| RunError::Stage {
        stage: String::new(),
        message,
    };
    let hash_file = dir.join("curriculum.sha256");
    let hash = curriculum.hash();
    if opts.resume {
        let stored = std::fs::read_to_string(&hash_file)
            .map_err(|e| folder(format!("{}: cannot resume: {e}", hash_file.display())))?;
        if stored.trim() != hash {
            return Err(folder(format!(
                "{}: the run was started from a curriculum (or scenarios) hashing to {}, but \
                 this one hashes to {hash}: refusing to resume a changed curriculum",
                dir.display(),
                stored.trim()
            )));
        }
    } else if hash_file.exists() {
        return Err(folder(format!(
            "{}: a run is already there; resume it with --resume, or choose another --out",
            dir.display()
        )));
    } else {
        std::fs::create_dir_all(&dir).map_err(|e| folder(format!("{}: {e}", dir.display())))?;
        crate::rl::checkpoint::write_atomic(
            &dir.join("curriculum.ron"),
            curriculum.to_ron().as_bytes(),
        )
        .map_err(folder)?;
        crate::rl::checkpoint::write_atomic(&hash_file, format!("{hash}\n").as_bytes())
            .map_err(folder)?;
    }
    let robot = crate::robot::Robot::load(&opts.robot).map_err(|e| folder(e.to_string()))?;
    let mut done = Vec::new();
    for stage in curriculum.stages() {
        if let Some(reason) = missing_capability(stage) {
            return Err(RunError::NotRunnable {
                stage: stage.name().to_owned(),
                kind: stage.kind(),
                reason,
            });
        }
        let Stage::Train {
            name,
            scenario,
            env_steps,
            init_from,
            ..
        } = stage
        else {
            unreachable!("only Train stages run in this build");
        };
        let failed = |message: String| RunError::Stage {
            stage: name.clone(),
            message,
        };
        let scenario = curriculum
            .scenario(scenario)
            .expect("the checker loaded every scenario");
        let stage_dir = dir.join(name);
        let overrides = Overrides {
            steps: Some(env_steps.get()),
            seed: Some(curriculum.file().seed),
            ..Overrides::default()
        };
        let ckpt = stage_dir.join("checkpoint.bin");
        let start = if ckpt.exists() {
            let stored = crate::rl::checkpoint::read(&ckpt).map_err(failed)?;
            let h = &stored.header;
            let (spec, envs, _) = train::settings(scenario, &overrides);
            let per = (spec.ppo.rollout_len(envs) * envs) as u64;
            if h.counters.updates >= spec.total_steps.div_ceil(per).max(1) {
                done.push(name.clone());
                continue; // finished before the resume
            }
            Start::Resume
        } else {
            match init_from {
                Some(from) => Start::InitFrom(dir.join(from).join("checkpoint.bin")),
                None => Start::Fresh,
            }
        };
        if matches!(start, Start::Resume) && !opts.resume {
            return Err(failed(format!(
                "{}: a run is already there; resume it with --resume",
                stage_dir.display()
            )));
        }
        let mut reporter = progress(name);
        train::run(
            scenario,
            &robot,
            &overrides,
            &start,
            &stage_dir,
            reporter.as_mut(),
        )
        .map_err(failed)?;
        done.push(name.clone());
    }
    Ok(RunSummary { dir, done })
}
