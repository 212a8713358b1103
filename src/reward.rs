//! The reward terms of the shooting task (paper Table II), as a scenario names them.
//!
//! A scenario lists its terms as `(name: "alive", weight: 0.002, term: Alive)`: the label is what
//! logs and reports show, the kind says what is computed. Weights are per control step and are
//! not multiplied by the time step. A weight of 0 keeps a term computed and logged; removing the
//! entry removes it.

use serde::{Deserialize, Serialize};

use crate::config::num::Finite;

/// One weighted reward term of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardEntry {
    /// Label used in logs and reports; unique within the scenario.
    pub name: String,
    /// Weight per control step (not scaled by the time step).
    pub weight: Finite,
    /// What the term computes.
    pub term: RewardTerm,
}

/// The kinds of reward term (paper Table II).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RewardTerm {
    /// r_alive: reward every control step the robot is up (base reward).
    Alive,
    /// r_time_pen: penalise every control step (base reward; give it a negative weight).
    TimePenalty,
    /// Body-posture penalty (base reward, section III-F text; not in Table II): tilt², negative
    /// weight.
    BodyPosture,
    /// r_kp: reward progress of the base towards the behind-ball point p_k (stage reward).
    KickPointProgress,
    /// Heading alignment (stage reward, section III-F text; not in Table II): decrease of the
    /// heading error in FaceGoal.
    HeadingAlignment,
    /// r_foot: reward progress of the nearer foot towards the ball (stage reward).
    FootToBallProgress,
    /// r_bal: reward an upright, steady body while kicking (stage reward).
    KickingStability,
    /// r_hit: reward the first effective foot–ball touch of an attempt (kick reward).
    FirstEffectiveTouch,
    /// r_bg: reward progress of the ball towards the goal after contact (kick reward).
    BallToGoalProgress,
    /// r_vg: reward ball velocity towards the goal (kick reward).
    BallVelocityToGoal,
    /// r_goal: reward a goal, once, at the end of the episode (terminal).
    GoalScored,
    /// r_fall: penalise a fall, once, at the end of the episode (terminal; negative weight).
    Fall,
    /// r_timeout: penalise reaching the time limit (terminal; negative weight).
    Timeout,
}

/// The four reward categories of paper Eq. (4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum RewardCategory {
    /// r_base, every control step.
    Base,
    /// r_state, by task stage.
    Stage,
    /// r_kick, during kicking interaction.
    Kick,
    /// r_terminal, once at the end of an episode.
    Terminal,
}

impl RewardTerm {
    /// Every kind, in Table II order (with the two terms the text adds after their category's).
    pub const ALL: [RewardTerm; 13] = [
        RewardTerm::Alive,
        RewardTerm::TimePenalty,
        RewardTerm::BodyPosture,
        RewardTerm::KickPointProgress,
        RewardTerm::HeadingAlignment,
        RewardTerm::FootToBallProgress,
        RewardTerm::KickingStability,
        RewardTerm::FirstEffectiveTouch,
        RewardTerm::BallToGoalProgress,
        RewardTerm::BallVelocityToGoal,
        RewardTerm::GoalScored,
        RewardTerm::Fall,
        RewardTerm::Timeout,
    ];

    /// The category the term belongs to (Table II).
    pub fn category(self) -> RewardCategory {
        use RewardTerm::*;
        match self {
            Alive | TimePenalty | BodyPosture => RewardCategory::Base,
            KickPointProgress | HeadingAlignment | FootToBallProgress | KickingStability => {
                RewardCategory::Stage
            }
            FirstEffectiveTouch | BallToGoalProgress | BallVelocityToGoal => RewardCategory::Kick,
            GoalScored | Fall | Timeout => RewardCategory::Terminal,
        }
    }

    /// The paper's symbol for the term.
    pub fn symbol(self) -> &'static str {
        use RewardTerm::*;
        match self {
            Alive => "r_alive",
            TimePenalty => "r_time_pen",
            BodyPosture => "r_posture",
            KickPointProgress => "r_kp",
            HeadingAlignment => "r_head",
            FootToBallProgress => "r_foot",
            KickingStability => "r_bal",
            FirstEffectiveTouch => "r_hit",
            BallToGoalProgress => "r_bg",
            BallVelocityToGoal => "r_vg",
            GoalScored => "r_goal",
            Fall => "r_fall",
            Timeout => "r_timeout",
        }
    }
}
