//! The four phases of one shooting attempt (paper section III-E), switched by fixed rules while
//! one policy acts throughout: MoveToKickPoint → FaceGoal → KickTrain → PostKick, and back to
//! MoveToKickPoint with a new behind-ball point after a failed attempt. Also the steering command
//! w_r of Table I.

use serde::{Deserialize, Serialize};

use super::behind_ball_target;
use crate::config::num::{NonNegative, Positive};
use crate::geometry::{Point, wrap_angle};

/// The phases; their one-hot flags are Table I's 4 task-state indicators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// Walk to the behind-ball point p_k (gait on, c_g = 1).
    MoveToKickPoint,
    /// Turn to the shooting direction (gait off, c_g = 0).
    FaceGoal,
    /// Kick (gait on, residuals scaled by c_t = 1.2).
    KickTrain,
    /// Watch the ball until it rests or the wait ends.
    PostKick,
}

impl Phase {
    /// The four phases, in the order of [`Phase::index`].
    pub const ALL: [Phase; 4] = [
        Phase::MoveToKickPoint,
        Phase::FaceGoal,
        Phase::KickTrain,
        Phase::PostKick,
    ];

    /// Index of the phase's flag among the 4 indicators.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The switching thresholds (a scenario's `task.phases`; defaults in DESIGN.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// MoveToKickPoint ends when the base is this close to p_k, metres (paper: 0.30).
    pub kick_point_radius_m: Positive,
    /// FaceGoal needs a heading error below this, degrees (DESIGN.md: 10).
    pub heading_tolerance_deg: Positive,
    /// FaceGoal needs the ball within this lateral offset of the robot's axis, metres (0.15).
    pub window_half_width_m: Positive,
    /// ... and at most this far ahead of the base, metres.
    pub window_max_ahead_m: Positive,
    /// FaceGoal needs the body tilt below this, degrees (15).
    pub max_tilt_deg: Positive,
    /// KickTrain ends at most this long after it starts, seconds.
    pub kick_timeout_s: Positive,
    /// PostKick ends once the ball is slower than this, m/s (0.05).
    pub rest_speed_m_s: NonNegative,
    /// PostKick ends at the latest after this wait, seconds (3).
    pub post_kick_wait_s: Positive,
    /// Gain of the steering command w_r on the yaw error, 1/s.
    pub steering_gain_per_s: NonNegative,
    /// Largest |w_r|, rad/s.
    pub max_yaw_rate_rad_s: NonNegative,
    /// Beyond the paper: FaceGoal goes back to MoveToKickPoint, with p_k recomputed from the ball
    /// where it lies, once that point is farther than this from p_k, metres (a ball that rolled
    /// away after an attempt whose PostKick ended before it moved). None by default: FaceGoal has
    /// no such exit, as in the paper. The re-plan counts as an attempt.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replan_m: Option<Positive>,
}

/// What the phase rules look at, once per decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseInput {
    /// Base position.
    pub base: Point,
    /// Base heading, radians.
    pub yaw: f64,
    /// Body tilt, radians.
    pub tilt: f64,
    /// Ball position.
    pub ball: Point,
    /// Ball speed, m/s.
    pub ball_speed: f64,
    /// Whether a foot touches the ball.
    pub touching: bool,
}

/// The geometry the rules need: the goal and the behind-ball distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aim {
    /// Goal centre.
    pub goal: Point,
    /// Unit vector from the field into the goal.
    pub into_goal: Point,
    /// Behind-ball distance d of Eq. 3, metres.
    pub behind_ball_m: f64,
}

/// A phase change, for logs and timelines.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PhaseChange {
    /// Episode time, seconds.
    pub t: f64,
    /// Phase left.
    pub from: Phase,
    /// Phase entered.
    pub to: Phase,
}

/// The phase machine of one environment.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMachine {
    /// Current phase.
    pub phase: Phase,
    /// The current behind-ball point p_k.
    pub kick_point: Point,
    /// Seconds spent in the current phase.
    pub time_in_phase: f64,
    /// Whether the current attempt's first effective touch happened.
    pub touched: bool,
    /// Attempts started (1 at the start of an episode).
    pub attempts: u32,
    /// First effective touches, over the episode.
    pub touches: u32,
}

impl PhaseMachine {
    /// A machine at the start of an episode, aiming behind `ball`.
    pub fn new(ball: Point, aim: &Aim) -> PhaseMachine {
        PhaseMachine {
            phase: Phase::MoveToKickPoint,
            kick_point: behind_ball_target(ball, aim.goal, aim.behind_ball_m, aim.into_goal),
            time_in_phase: 0.0,
            touched: false,
            attempts: 1,
            touches: 0,
        }
    }

    /// The shooting direction (ball to goal), radians.
    fn shooting_direction(ball: Point, aim: &Aim) -> f64 {
        (aim.goal.y - ball.y).atan2(aim.goal.x - ball.x)
    }

    /// The steering command w_r (Table I): the gain times the yaw error to the current target
    /// direction (towards p_k while approaching, the shooting direction otherwise), clamped.
    pub fn steering(&self, s: &PhaseInput, aim: &Aim, spec: &PhaseSpec) -> f64 {
        let desired = match self.phase {
            Phase::MoveToKickPoint => {
                (self.kick_point.y - s.base.y).atan2(self.kick_point.x - s.base.x)
            }
            _ => Self::shooting_direction(s.ball, aim),
        };
        let max = spec.max_yaw_rate_rad_s.get();
        (spec.steering_gain_per_s.get() * wrap_angle(desired - s.yaw)).clamp(-max, max)
    }

    /// Advances the machine by `dt` seconds of episode time `t` and applies the switching rules
    /// once; returns the change, if any.
    pub fn update(
        &mut self,
        s: &PhaseInput,
        aim: &Aim,
        spec: &PhaseSpec,
        t: f64,
        dt: f64,
    ) -> Option<PhaseChange> {
        self.time_in_phase += dt;
        let next = match self.phase {
            Phase::MoveToKickPoint => (s.base.distance(self.kick_point)
                < spec.kick_point_radius_m.get())
            .then_some(Phase::FaceGoal),
            Phase::FaceGoal => {
                let heading = wrap_angle(Self::shooting_direction(s.ball, aim) - s.yaw).abs();
                let (c, n) = (s.yaw.cos(), s.yaw.sin());
                let (dx, dy) = (s.ball.x - s.base.x, s.ball.y - s.base.y);
                let (ahead, lateral) = (c * dx + n * dy, -n * dx + c * dy);
                let in_window = ahead > 0.0
                    && ahead <= spec.window_max_ahead_m.get()
                    && lateral.abs() <= spec.window_half_width_m.get();
                let aligned = heading < spec.heading_tolerance_deg.get().to_radians()
                    && in_window
                    && s.tilt < spec.max_tilt_deg.get().to_radians();
                let stale = spec.replan_m.is_some_and(|r| {
                    behind_ball_target(s.ball, aim.goal, aim.behind_ball_m, aim.into_goal)
                        .distance(self.kick_point)
                        > r.get()
                });
                if stale {
                    Some(Phase::MoveToKickPoint)
                } else {
                    aligned.then_some(Phase::KickTrain)
                }
            }
            Phase::KickTrain => {
                if s.touching && !self.touched {
                    self.touched = true;
                    self.touches += 1;
                }
                let left_foot = self.touched && !s.touching;
                (left_foot || self.time_in_phase >= spec.kick_timeout_s.get())
                    .then_some(Phase::PostKick)
            }
            Phase::PostKick => {
                let done = s.ball_speed < spec.rest_speed_m_s.get()
                    || self.time_in_phase >= spec.post_kick_wait_s.get();
                done.then_some(Phase::MoveToKickPoint)
            }
        }?;
        let from = self.phase;
        self.phase = next;
        self.time_in_phase = 0.0;
        if next == Phase::MoveToKickPoint {
            // A failed attempt: aim again from the ball's new rest position.
            self.kick_point =
                behind_ball_target(s.ball, aim.goal, aim.behind_ball_m, aim.into_goal);
            self.touched = false;
            self.attempts += 1;
        }
        Some(PhaseChange { t, from, to: next })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> PhaseSpec {
        let p = |v| Positive::new(v).unwrap();
        let n = |v| NonNegative::new(v).unwrap();
        PhaseSpec {
            kick_point_radius_m: p(0.30),
            heading_tolerance_deg: p(10.0),
            window_half_width_m: p(0.15),
            window_max_ahead_m: p(1.0),
            max_tilt_deg: p(15.0),
            kick_timeout_s: p(2.0),
            rest_speed_m_s: n(0.05),
            post_kick_wait_s: p(3.0),
            steering_gain_per_s: n(2.0),
            max_yaw_rate_rad_s: n(1.0),
            replan_m: None,
        }
    }

    fn aim() -> Aim {
        Aim {
            goal: Point::new(7.0, 0.0),
            into_goal: Point::new(1.0, 0.0),
            behind_ball_m: 0.65,
        }
    }

    /// The robot 0.1 m behind p_k for a ball at (2.2, 0), facing the goal, upright.
    fn lined_up() -> PhaseInput {
        PhaseInput {
            base: Point::new(1.45, 0.0),
            yaw: 0.0,
            tilt: 0.0,
            ball: Point::new(2.2, 0.0),
            ball_speed: 0.0,
            touching: false,
        }
    }

    fn machine_in(phase: Phase) -> PhaseMachine {
        let mut m = PhaseMachine::new(Point::new(2.2, 0.0), &aim());
        m.phase = phase;
        m
    }

    #[test]
    fn reaching_the_kick_point_starts_the_alignment() {
        let mut m = machine_in(Phase::MoveToKickPoint);
        let mut far = lined_up();
        far.base = Point::new(0.0, 0.0);
        assert_eq!(m.update(&far, &aim(), &spec(), 0.02, 0.02), None);
        let change = m.update(&lined_up(), &aim(), &spec(), 0.04, 0.02);
        assert_eq!(change.map(|c| c.to), Some(Phase::FaceGoal));
    }

    #[test]
    fn a_ball_that_rolled_away_re_plans_the_attempt_only_when_asked() {
        // The ball rolled 1 m on while the robot lines up behind where it was.
        let mut rolled = lined_up();
        rolled.ball = Point::new(3.2, 0.0);
        let mut m = machine_in(Phase::FaceGoal);
        assert_eq!(
            m.update(&rolled, &aim(), &spec(), 0.0, 0.02),
            None,
            "the paper's FaceGoal waits"
        );
        let replan = PhaseSpec {
            replan_m: Some(Positive::new(0.5).unwrap()),
            ..spec()
        };
        let change = m.update(&rolled, &aim(), &replan, 0.0, 0.02);
        assert_eq!(change.map(|c| c.to), Some(Phase::MoveToKickPoint));
        assert!(
            (m.kick_point.x - 2.55).abs() < 1e-9,
            "p_k behind the ball's place"
        );
        assert_eq!(m.attempts, 2);
        // A ball still where p_k was set keeps the phase.
        let mut m = machine_in(Phase::FaceGoal);
        let mut s = lined_up();
        s.yaw = 0.3;
        assert_eq!(m.update(&s, &aim(), &replan, 0.0, 0.02), None);
    }

    #[test]
    fn alignment_needs_heading_window_and_posture_each() {
        for (what, tweak) in [
            (
                "heading",
                Box::new(|s: &mut PhaseInput| s.yaw = 0.3) as Box<dyn Fn(&mut PhaseInput)>,
            ),
            ("window", Box::new(|s: &mut PhaseInput| s.ball.y = 0.2)),
            (
                "behind the robot",
                Box::new(|s: &mut PhaseInput| s.ball.x = 1.0),
            ),
            ("posture", Box::new(|s: &mut PhaseInput| s.tilt = 0.3)),
        ] {
            let mut m = machine_in(Phase::FaceGoal);
            let mut s = lined_up();
            tweak(&mut s);
            assert_eq!(
                m.update(&s, &aim(), &spec(), 0.0, 0.02),
                None,
                "{what} should hold the phase"
            );
        }
        let mut m = machine_in(Phase::FaceGoal);
        assert_eq!(
            m.update(&lined_up(), &aim(), &spec(), 0.0, 0.02)
                .map(|c| c.to),
            Some(Phase::KickTrain)
        );
    }

    #[test]
    fn the_kick_ends_after_the_touch_once_the_ball_leaves_the_foot_or_at_the_timeout() {
        let mut m = machine_in(Phase::KickTrain);
        let mut s = lined_up();
        s.touching = true;
        assert_eq!(
            m.update(&s, &aim(), &spec(), 0.0, 0.02),
            None,
            "still on the foot"
        );
        assert_eq!((m.touched, m.touches), (true, 1));
        s.touching = false;
        assert_eq!(
            m.update(&s, &aim(), &spec(), 0.02, 0.02).map(|c| c.to),
            Some(Phase::PostKick)
        );
        let mut m = machine_in(Phase::KickTrain);
        let quiet = lined_up();
        assert_eq!(m.update(&quiet, &aim(), &spec(), 0.0, 1.0), None);
        assert_eq!(
            m.update(&quiet, &aim(), &spec(), 2.0, 1.0).map(|c| c.to),
            Some(Phase::PostKick),
            "timeout"
        );
        assert_eq!(m.touches, 0);
    }

    #[test]
    fn after_a_miss_the_machine_aims_again_from_the_ball_at_rest() {
        let mut m = machine_in(Phase::PostKick);
        let mut s = lined_up();
        s.ball = Point::new(4.0, 1.0);
        s.ball_speed = 1.0;
        assert_eq!(
            m.update(&s, &aim(), &spec(), 0.0, 0.02),
            None,
            "ball still rolling"
        );
        s.ball_speed = 0.01;
        let change = m
            .update(&s, &aim(), &spec(), 0.02, 0.02)
            .expect("ball at rest");
        assert_eq!(
            (change.from, change.to),
            (Phase::PostKick, Phase::MoveToKickPoint)
        );
        assert_eq!(m.attempts, 2);
        let expected = behind_ball_target(s.ball, aim().goal, 0.65, aim().into_goal);
        assert_eq!(m.kick_point, expected);
        // The wait limit ends PostKick even with the ball moving.
        let mut m = machine_in(Phase::PostKick);
        s.ball_speed = 2.0;
        assert_eq!(
            m.update(&s, &aim(), &spec(), 3.0, 3.0).map(|c| c.to),
            Some(Phase::MoveToKickPoint)
        );
    }

    #[test]
    fn steering_turns_towards_the_current_target_and_saturates() {
        let m = machine_in(Phase::MoveToKickPoint);
        let mut s = lined_up();
        s.base = Point::new(0.0, -1.0); // p_k = (1.55, 0) lies ahead-left
        let w = m.steering(&s, &aim(), &spec());
        assert!(w > 0.0 && w <= 1.0, "turn left, got {w}");
        s.yaw = std::f64::consts::PI; // facing away: saturated
        assert!((m.steering(&s, &aim(), &spec()).abs() - 1.0).abs() < 1e-12);
        let m = machine_in(Phase::FaceGoal);
        assert!(
            m.steering(&lined_up(), &aim(), &spec()).abs() < 1e-12,
            "already facing the goal"
        );
    }
}
