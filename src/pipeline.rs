//! Running a curriculum stage by stage.
//!
//! This build checks a whole curriculum (every stage, every scenario, every reference) and then
//! runs its stages in order. The stage kinds need parts of the engine that are not built yet
//! (the physics world, the shooting task, the PPO learner, evaluation), so each stage kind says
//! plainly what it is missing instead of pretending to run.

use std::path::Path;

use crate::config::{Curriculum, Stage};
use crate::error::ConfigError;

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
}

/// What the stage kind needs that this build does not have, or `None` when it can run.
pub fn missing_capability(stage: &Stage) -> Option<&'static str> {
    Some(match stage {
        Stage::Train { .. } => {
            "training needs the physics world, the shooting task and the PPO learner, which this build does not have yet"
        }
        Stage::Evaluate { .. } => {
            "evaluation needs the physics world, the shooting task and a controller, which this build does not have yet"
        }
        Stage::Diagnose { .. } => {
            "diagnosis needs the per-trial results of an evaluation, which this build cannot produce yet"
        }
        Stage::Compare { .. } => {
            "comparison needs the per-trial results of two evaluations, which this build cannot produce yet"
        }
    })
}

/// Loads and checks the curriculum at `path`, then runs its stages in order until one cannot
/// run. Nothing is written before the first stage that runs.
pub fn run(path: &Path) -> Result<Curriculum, RunError> {
    let curriculum = Curriculum::load(path)?;
    for stage in curriculum.stages() {
        if let Some(reason) = missing_capability(stage) {
            return Err(RunError::NotRunnable {
                stage: stage.name().to_owned(),
                kind: stage.kind(),
                reason,
            });
        }
    }
    Ok(curriculum)
}
