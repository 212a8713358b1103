//! A training run's record of its settings, [`super::RUN_RECORD`].

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::rl::ppo::TrainSpec;

/// The record of a run's settings, `run.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Hash of what decides the run's results.
    pub config_hash: String,
    /// Scenario name.
    pub scenario: String,
    /// The training settings.
    pub spec: TrainSpec,
    /// Environments.
    pub envs: usize,
    /// Threads used.
    pub threads: usize,
    /// The checkpoint the run started from, if any.
    pub init_from: Option<PathBuf>,
}
