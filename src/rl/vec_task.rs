//! What the learner trains on: N environments behind one small interface, with flat `f32`
//! buffers. The shooting and locomotion tasks ([`super::workers::ShardedTask`], over shards
//! stepped on their own threads) and the built-in point-mass task ([`super::toy::PointReach`])
//! implement it.

use crate::rng::ChaCha8Rng;
use crate::task::layout::PolicyLayout;

/// How an environment's episode ended in the last step.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// A terminal state (nothing to bootstrap); `false` for a time limit.
    pub terminal: bool,
    /// Whether the episode reached its goal.
    pub success: bool,
    /// Per-term reward sums, in the order of [`VecTask::term_names`] (may be empty).
    pub term_sums: Vec<f64>,
    /// What the episode did, for the training log (zeros where a task does not tell).
    pub stats: EpisodeStats,
}

/// What a finished episode did, for the training log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeStats {
    /// Decisions taken.
    pub decisions: u64,
    /// Whether it ended in a fall.
    pub fell: bool,
    /// First effective touches.
    pub touches: u32,
    /// Times KickTrain was entered.
    pub kick_entries: u32,
    /// Decisions in each phase (MoveToKickPoint, FaceGoal, KickTrain, PostKick).
    pub phase_decisions: [u64; 4],
    /// Whether a physics blow-up cut the episode: the learner bootstraps its last step from the
    /// last sane observation and leaves it out of the episode figures.
    pub physics_reset: bool,
    /// Whether it reached its goal.
    pub success: bool,
    /// Where its ball started, `(x, y)` metres (none for tasks without a ball).
    pub ball_start: Option<[f64; 2]>,
}

/// N environments for the learner.
pub trait VecTask: Send {
    /// Number of environments.
    fn envs(&self) -> usize;
    /// Observation values per environment.
    fn obs_dim(&self) -> usize;
    /// Action values per environment.
    fn act_dim(&self) -> usize;
    /// Names of the reward terms the episodes report sums of.
    fn term_names(&self) -> Vec<String>;
    /// Current observations, `envs × obs_dim`, row-major.
    fn observations(&self) -> &[f32];
    /// Starts a new episode in every environment, environment `i` drawing from `rngs[i]`.
    fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) -> Result<(), String>;
    /// Applies `actions` (`envs × act_dim`, already in range); an environment whose episode ends
    /// resets at once, drawing from `rngs[i]`.
    fn step(&mut self, actions: &[f32], rngs: &mut [ChaCha8Rng]) -> Result<(), String>;
    /// Rewards of the last step.
    fn rewards(&self) -> &[f32];
    /// Episode ends of the last step.
    fn ends(&self) -> &[Option<EpisodeEnd>];
    /// The observation at the end of environment `i`'s episode, before its reset (valid when
    /// `ends()[i]` is set).
    fn final_observation(&self, i: usize) -> &[f32];
    /// The observation and action layout a policy of this task is bound to (none for tasks
    /// other than the shooting task).
    fn layout(&self) -> Option<PolicyLayout> {
        None
    }
    /// The locomotion layout a policy of this task is bound to (none for other tasks).
    fn locomotion_layout(&self) -> Option<crate::config::locomotion::LocoLayout> {
        None
    }
    /// The commands a locomotion task draws (none for other tasks).
    fn locomotion_commands(&self) -> Option<crate::config::locomotion::CommandSpec> {
        None
    }
    /// The cells of an adaptive ball distribution, whose weights the log shows (none where the
    /// balls are not drawn adaptively).
    fn ball_cells(&self) -> Vec<String> {
        Vec::new()
    }
    /// After an update: folds its ended episodes, `(ball start, scored)` each, into an adaptive
    /// ball distribution and sets the cell weights the next episodes draw with; returns them
    /// (empty where the balls are not drawn adaptively).
    fn adapt_balls(&mut self, _outcomes: &[([f64; 2], bool)]) -> Result<Vec<f64>, String> {
        Ok(Vec::new())
    }
    /// What the adaptive ball distribution has learnt, for a checkpoint.
    fn ball_state(&self) -> Option<crate::sampling::adaptive::AdaptiveState> {
        None
    }
    /// Continues an adaptive ball distribution from a checkpoint's state.
    fn restore_ball_state(
        &mut self,
        _state: crate::sampling::adaptive::AdaptiveState,
    ) -> Result<(), String> {
        Err("this task draws no balls adaptively".to_owned())
    }
}
