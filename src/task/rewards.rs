//! The reward terms of paper section III-F and Table II as small functions over plain data.
//!
//! The paper names the terms and their weights but not their formulas; the forms below are ours
//! and each function's doc gives it. Every term returns an unweighted value per control step;
//! [`reward`] multiplies by the scenario's weights (not by the time step) and sums, Eq. (4):
//! r_t = r_base + r_state + r_kick + r_terminal.
//!
//! A scenario lists its terms as `(name: "alive", weight: 0.002, term: Alive)`: the label is what
//! logs and reports show, the kind says what is computed. Weights are per control step and are
//! not multiplied by the time step. A weight of 0 keeps a term computed and logged; removing the
//! entry removes it.

use serde::{Deserialize, Serialize};

use super::phases::Phase;
use crate::config::num::Finite;
use crate::geometry::Point;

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
    /// r_aim (beyond the paper): reward a shot that leaves the foot on target, once per
    /// attempt, as the contact ends (kick reward).
    ShotOnTarget,
    /// r_strike (beyond the paper): reward the first effective touch of an attempt by how near
    /// the ball is to the striking foot's centre across the line to the goal (kick reward).
    StrikeCentring,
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
    pub const ALL: [RewardTerm; 15] = [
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
        RewardTerm::ShotOnTarget,
        RewardTerm::StrikeCentring,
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
            FirstEffectiveTouch | BallToGoalProgress | BallVelocityToGoal | ShotOnTarget
            | StrikeCentring => RewardCategory::Kick,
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
            ShotOnTarget => "r_aim",
            StrikeCentring => "r_strike",
            GoalScored => "r_goal",
            Fall => "r_fall",
            Timeout => "r_timeout",
        }
    }
}

/// What the reward terms look at for one control step of one environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepView {
    /// Phase during the step.
    pub phase: Phase,
    /// Base distance to the behind-ball point before and after the step, metres.
    pub kick_point_distance: (f64, f64),
    /// Nearer foot's distance to the ball before and after, metres.
    pub foot_ball_distance: (f64, f64),
    /// Ball's distance to the goal centre before and after, metres.
    pub ball_goal_distance: (f64, f64),
    /// Absolute heading error to the shooting direction before and after, radians.
    pub heading_error: (f64, f64),
    /// Ball velocity (planar) after the step, m/s.
    pub ball_velocity: Point,
    /// Unit vector from the ball to the goal.
    pub ball_to_goal: Point,
    /// Body tilt, radians.
    pub tilt: f64,
    /// Whether the first effective touch of the attempt happened during this step.
    pub first_touch: bool,
    /// Whether the attempt's ball has been touched (kick rewards apply after contact).
    pub touched: bool,
    /// The shot, on the step the attempt's contact ends (KickTrain left after a touch).
    pub launch: Option<Launch>,
    /// On the step of the first effective touch: the ball's offset from the nearer foot across
    /// the line from the ball to the goal centre, metres (+ to the left of the line).
    pub strike_offset_m: Option<f64>,
    /// How the episode ended during this step, if it did.
    pub end: Option<End>,
}

/// A shot as it leaves the foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Launch {
    /// Whether the line of the ball's velocity crosses the goal line between the posts.
    pub on_target: bool,
    /// The ball's planar speed, m/s.
    pub speed: f64,
}

/// How an episode ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum End {
    /// The ball went in.
    Goal,
    /// The base fell below the height limit or tilted past the tilt limit.
    Fall,
    /// The time limit passed.
    Timeout,
    /// A protocol failure (e.g. the ball left the field).
    Failure,
}

// -- base

/// Reward being up: 1 every control step (r_alive, Table II).
pub fn alive(_: &StepView) -> f64 {
    1.0
}

/// Penalise time: 1 every control step, given a negative weight (r_time_pen, Table II).
pub fn time_penalty(_: &StepView) -> f64 {
    1.0
}

/// Penalise body tilt: tilt² in rad² (the body-posture penalty of section III-F's r_base; give
/// it a negative weight).
pub fn body_posture(s: &StepView) -> f64 {
    s.tilt * s.tilt
}

// -- stage

/// Reward progress towards the behind-ball point: the decrease of the base's distance to p_k,
/// metres, while in MoveToKickPoint (r_kp, Table II).
pub fn kick_point_progress(s: &StepView) -> f64 {
    if s.phase == Phase::MoveToKickPoint {
        s.kick_point_distance.0 - s.kick_point_distance.1
    } else {
        0.0
    }
}

/// Reward turning to the shooting direction: the decrease of the heading error, radians, while
/// in FaceGoal (the heading-alignment part of section III-F's r_state).
pub fn heading_alignment(s: &StepView) -> f64 {
    if s.phase == Phase::FaceGoal {
        s.heading_error.0 - s.heading_error.1
    } else {
        0.0
    }
}

/// Reward the nearer foot approaching the ball: the decrease of its distance, metres, while in
/// KickTrain before the touch (r_foot, Table II).
pub fn foot_to_ball_progress(s: &StepView) -> f64 {
    if s.phase == Phase::KickTrain && !s.touched {
        s.foot_ball_distance.0 - s.foot_ball_distance.1
    } else {
        0.0
    }
}

/// Reward an upright body while kicking: cos(tilt), in KickTrain (r_bal, Table II).
pub fn kicking_stability(s: &StepView) -> f64 {
    if s.phase == Phase::KickTrain {
        s.tilt.cos()
    } else {
        0.0
    }
}

// -- kick

/// Reward the first effective touch of an attempt: 1 on that step (r_hit, Table II).
pub fn first_effective_touch(s: &StepView) -> f64 {
    if s.first_touch { 1.0 } else { 0.0 }
}

/// Reward the ball approaching the goal after contact: the decrease of its distance, metres
/// (r_bg, Table II).
pub fn ball_to_goal_progress(s: &StepView) -> f64 {
    if s.touched {
        s.ball_goal_distance.0 - s.ball_goal_distance.1
    } else {
        0.0
    }
}

/// Reward ball velocity towards the goal after contact: the velocity's component along the
/// ball-to-goal direction, m/s, negative parts kept (r_vg, Table II).
pub fn ball_velocity_to_goal(s: &StepView) -> f64 {
    if s.touched {
        s.ball_velocity.x * s.ball_to_goal.x + s.ball_velocity.y * s.ball_to_goal.y
    } else {
        0.0
    }
}

/// The ball speed at which [`shot_on_target`] pays in full, m/s: about what the walking
/// skill's kick through the ball reaches.
pub const FULL_SHOT_SPEED: f64 = 2.5;

/// Reward a shot on target as the contact ends: its speed over [`FULL_SHOT_SPEED`], at most 1,
/// when the line of the ball's velocity crosses the goal line between the posts, else 0 (r_aim,
/// beyond the paper). The speed keeps a tap on target from paying as much as a shot.
pub fn shot_on_target(s: &StepView) -> f64 {
    match s.launch {
        Some(l) if l.on_target => (l.speed / FULL_SHOT_SPEED).min(1.0),
        _ => 0.0,
    }
}

/// The offset from the foot's centre at which [`strike_centring`] pays e⁻¹, metres: struck
/// within 5 cm, the fast-kick control's first shots leave within about 7° of the line to the
/// goal, and 15-28° beyond it (docs/results/learned-shooter.md).
pub const STRIKE_OFFSET_SCALE_M: f64 = 0.05;

/// Reward a centred strike: exp(-(offset / [`STRIKE_OFFSET_SCALE_M`])²) on the step of the first
/// effective touch, the offset being the ball's from the nearer foot across the line to the goal
/// (r_strike, beyond the paper).
pub fn strike_centring(s: &StepView) -> f64 {
    s.strike_offset_m
        .map_or(0.0, |d| (-(d / STRIKE_OFFSET_SCALE_M).powi(2)).exp())
}

// -- terminal

/// Reward a goal: 1 on the final step (r_goal, Table II).
pub fn goal_scored(s: &StepView) -> f64 {
    if s.end == Some(End::Goal) { 1.0 } else { 0.0 }
}

/// Penalise a fall: 1 on the final step, given a negative weight (r_fall, Table II).
pub fn fall(s: &StepView) -> f64 {
    if s.end == Some(End::Fall) { 1.0 } else { 0.0 }
}

/// Penalise reaching the time limit: 1 on the final step, given a negative weight (r_timeout).
pub fn timeout(s: &StepView) -> f64 {
    if s.end == Some(End::Timeout) {
        1.0
    } else {
        0.0
    }
}

/// The unweighted value of one term.
pub fn term_value(term: RewardTerm, s: &StepView) -> f64 {
    match term {
        RewardTerm::Alive => alive(s),
        RewardTerm::TimePenalty => time_penalty(s),
        RewardTerm::BodyPosture => body_posture(s),
        RewardTerm::KickPointProgress => kick_point_progress(s),
        RewardTerm::HeadingAlignment => heading_alignment(s),
        RewardTerm::FootToBallProgress => foot_to_ball_progress(s),
        RewardTerm::KickingStability => kicking_stability(s),
        RewardTerm::FirstEffectiveTouch => first_effective_touch(s),
        RewardTerm::BallToGoalProgress => ball_to_goal_progress(s),
        RewardTerm::BallVelocityToGoal => ball_velocity_to_goal(s),
        RewardTerm::ShotOnTarget => shot_on_target(s),
        RewardTerm::StrikeCentring => strike_centring(s),
        RewardTerm::GoalScored => goal_scored(s),
        RewardTerm::Fall => fall(s),
        RewardTerm::Timeout => timeout(s),
    }
}

/// The step's reward, paper Eq. (4): Σ weight × term over the scenario's entries; each weighted
/// term is added into `sums` (per-term episode sums, same order as `entries`).
pub fn reward(entries: &[RewardEntry], s: &StepView, sums: &mut [f64]) -> f64 {
    let mut total = 0.0;
    for (entry, sum) in entries.iter().zip(sums.iter_mut()) {
        let r = entry.weight.get() * term_value(entry.term, s);
        *sum += r;
        total += r;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::num::Finite;

    fn view(phase: Phase) -> StepView {
        StepView {
            phase,
            kick_point_distance: (1.0, 0.9),
            foot_ball_distance: (0.5, 0.45),
            ball_goal_distance: (4.0, 3.8),
            heading_error: (0.3, 0.25),
            ball_velocity: Point::new(2.0, 1.0),
            ball_to_goal: Point::new(1.0, 0.0),
            tilt: 0.1,
            first_touch: false,
            touched: false,
            launch: None,
            strike_offset_m: None,
            end: None,
        }
    }

    #[test]
    fn a_centred_strike_pays_one_and_an_offset_one_less() {
        let mut s = view(Phase::KickTrain);
        assert_eq!(strike_centring(&s), 0.0, "no touch this step");
        s.strike_offset_m = Some(0.0);
        assert!(close(strike_centring(&s), 1.0));
        s.strike_offset_m = Some(-STRIKE_OFFSET_SCALE_M);
        assert!(close(strike_centring(&s), (-1.0f64).exp()));
        s.strike_offset_m = Some(0.15);
        assert!(strike_centring(&s) < 1e-3);
    }

    #[test]
    fn a_shot_on_target_pays_by_its_speed_once_as_the_contact_ends() {
        let mut s = view(Phase::PostKick);
        assert_eq!(shot_on_target(&s), 0.0, "no launch this step");
        s.launch = Some(Launch {
            on_target: true,
            speed: 1.25,
        });
        assert!(close(shot_on_target(&s), 0.5));
        s.launch = Some(Launch {
            on_target: true,
            speed: 4.0,
        });
        assert!(close(shot_on_target(&s), 1.0), "capped at the full speed");
        s.launch = Some(Launch {
            on_target: false,
            speed: 4.0,
        });
        assert_eq!(shot_on_target(&s), 0.0, "wide pays nothing");
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn progress_terms_are_active_in_their_phases_only() {
        assert!(close(
            kick_point_progress(&view(Phase::MoveToKickPoint)),
            0.1
        ));
        assert_eq!(kick_point_progress(&view(Phase::FaceGoal)), 0.0);
        assert!(close(heading_alignment(&view(Phase::FaceGoal)), 0.05));
        assert_eq!(heading_alignment(&view(Phase::KickTrain)), 0.0);
        assert!(close(foot_to_ball_progress(&view(Phase::KickTrain)), 0.05));
        let mut after = view(Phase::KickTrain);
        after.touched = true;
        assert_eq!(
            foot_to_ball_progress(&after),
            0.0,
            "no foot progress after the touch"
        );
        assert!(close(
            kicking_stability(&view(Phase::KickTrain)),
            0.1f64.cos()
        ));
        assert_eq!(kicking_stability(&view(Phase::PostKick)), 0.0);
    }

    #[test]
    fn kick_terms_need_contact_and_keep_their_sign() {
        let before = view(Phase::PostKick);
        assert_eq!(ball_to_goal_progress(&before), 0.0);
        assert_eq!(ball_velocity_to_goal(&before), 0.0);
        let mut after = before;
        after.touched = true;
        assert!(close(ball_to_goal_progress(&after), 0.2));
        assert!(close(ball_velocity_to_goal(&after), 2.0));
        after.ball_velocity = Point::new(-1.0, 0.0);
        assert!(
            close(ball_velocity_to_goal(&after), -1.0),
            "away from the goal is negative"
        );
        after.ball_goal_distance = (3.8, 4.0);
        assert!(close(ball_to_goal_progress(&after), -0.2));
        let mut touch = view(Phase::KickTrain);
        assert_eq!(first_effective_touch(&touch), 0.0);
        touch.first_touch = true;
        assert_eq!(first_effective_touch(&touch), 1.0);
    }

    #[test]
    fn terminal_terms_fire_once_on_their_end() {
        let mut s = view(Phase::PostKick);
        assert_eq!((goal_scored(&s), fall(&s), timeout(&s)), (0.0, 0.0, 0.0));
        s.end = Some(End::Goal);
        assert_eq!((goal_scored(&s), fall(&s), timeout(&s)), (1.0, 0.0, 0.0));
        s.end = Some(End::Fall);
        assert_eq!((goal_scored(&s), fall(&s), timeout(&s)), (0.0, 1.0, 0.0));
        s.end = Some(End::Timeout);
        assert_eq!((goal_scored(&s), fall(&s), timeout(&s)), (0.0, 0.0, 1.0));
        assert!(close(body_posture(&s), 0.01));
    }

    #[test]
    fn the_total_is_the_weighted_sum_and_sums_accumulate() {
        let entry = |name: &str, weight: f64, term| RewardEntry {
            name: name.into(),
            weight: Finite::new(weight).unwrap(),
            term,
        };
        let entries = [
            entry("alive", 0.002, RewardTerm::Alive),
            entry("time", -0.0005, RewardTerm::TimePenalty),
            entry("kp", 1.5, RewardTerm::KickPointProgress),
            entry("fall", -5.5, RewardTerm::Fall),
        ];
        let mut sums = [0.0; 4];
        let mut s = view(Phase::MoveToKickPoint);
        let r = reward(&entries, &s, &mut sums);
        assert!(close(r, 0.002 - 0.0005 + 1.5 * 0.1));
        s.end = Some(End::Fall);
        let r2 = reward(&entries, &s, &mut sums);
        assert!(close(r2, r - 5.5));
        assert!(close(sums[3], -5.5) && close(sums[0], 0.004));
        assert_eq!(reward(&[], &s, &mut []), 0.0, "no terms, no reward");
    }
}
