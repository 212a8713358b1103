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
    /// Threads used (per rank).
    pub threads: usize,
    /// Ranks of a data-parallel run, each with `envs` environments (absent for one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranks: Option<usize>,
    /// The checkpoint the run started from, if any.
    pub init_from: Option<PathBuf>,
}
