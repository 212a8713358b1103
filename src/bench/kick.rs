//! `engine bench kick`: a controller's shot measured on its own. Each kick puts the ball at a
//! position drawn from the scenario's distribution and the robot on its behind-ball point p_k
//! (Eq. 3) or a set distance behind it, facing the goal within a seeded small error, so the
//! phase machine goes straight to FaceGoal and KickTrain (or walks up to p_k first); from the first effective touch it reads the ball's speed, the
//! direction it goes against the line to the goal centre, whether that line enters the goal
//! mouth, the distance it rolls, goals, and falls within two seconds of the touch.
//!
//! Kicks run side by side in waves of environments, each wave in a fresh world (as evaluation
//! trials do, [`crate::eval`]), so every kick depends only on its draw and the controller.

use crate::config::Scenario;
use crate::config::scenario::RobotOffset;
use crate::eval::{Actor, Controller, controller_env, over_threads};
use crate::geometry::{Mouth, Point, wrap_angle};
use crate::robot::Robot;
use crate::task::phases::Aim;
use crate::task::rewards::End;
use crate::task::{KickStartSpread, kick_start};

/// The name of the random stream the kicks are drawn from.
pub const KICK_STREAM: &str = "kick";

/// Ball speed under which a kicked ball counts as at rest, m/s (the phase machine's
/// `rest_speed_m_s` of the shipped scenarios).
const REST_SPEED: f64 = 0.05;

/// Seconds after the touch within which the ball's top speed is read.
const SPEED_WINDOW_S: f64 = 0.5;

/// Seconds after the touch within which a fall counts as the kick's (the shooting issue's
/// "falls within 2 s of a kick").
pub const FALL_WINDOW_S: f64 = 2.0;

/// How the kicks are set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KickSetup {
    /// Kicks.
    pub kicks: usize,
    /// Seed of the ball positions and the start errors.
    pub seed: u64,
    /// How far the robot's start lies from p_k.
    pub spread: KickStartSpread,
    /// Seconds a kick may take to touch the ball before it counts as no kick.
    pub deadline_s: f64,
    /// Most seconds the ball is followed after the touch, until it rests, scores, leaves the
    /// field or is touched again (at least [`FALL_WINDOW_S`]).
    pub follow_s: f64,
    /// Kicks side by side per wave.
    pub envs: usize,
    /// Threads the waves are shared over (results do not depend on it).
    pub threads: usize,
}

/// One kick's start: the ball, and the robot's pose as a move of the scenario's start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KickStart {
    /// The ball.
    pub ball: Point,
    /// Where the robot stands and faces.
    pub robot: Point,
    /// Its heading, radians.
    pub yaw: f64,
}

/// What one kick did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Kick {
    /// Kick index, from 0.
    pub index: usize,
    /// Where the ball started, metres.
    pub x: f64,
    /// Where the ball started, metres.
    pub y: f64,
    /// Seconds from the start to the first effective touch; `None`: no touch by the deadline.
    pub touch_s: Option<f64>,
    /// The ball's top horizontal speed within half a second of the touch, m/s.
    pub speed_m_s: f64,
    /// The angle from the line to the goal centre to the line the ball went along (from where
    /// it was at the touch to where it was last followed), degrees, counter-clockwise positive;
    /// `None` where it moved less than 5 cm.
    pub direction_error_deg: Option<f64>,
    /// Whether the line the ball went along enters the goal mouth.
    pub on_target: bool,
    /// How far the ball went from the touch to where it was last followed, metres.
    pub distance_m: f64,
    /// Whether the kick scored (before the next attempt's touch).
    pub goal: bool,
    /// Seconds from the touch to a fall, where the robot fell within [`FALL_WINDOW_S`] of it.
    pub fell_after_s: Option<f64>,
    /// Whether the robot fell before touching the ball.
    pub fell_before: bool,
}

/// Draws the starts of `setup.kicks` kicks over `scenario`'s ball distribution: for each, a ball,
/// then the start errors, all from the seed's [`KICK_STREAM`].
pub fn draw_starts(scenario: &Scenario, setup: &KickSetup) -> Result<Vec<KickStart>, String> {
    let spec = scenario.spec();
    let facing = spec.field.goal.facing_deg.get().to_radians();
    let aim = Aim {
        goal: Point::new(spec.field.goal.x_m.get(), spec.field.goal.y_m.get()),
        into_goal: Point::new(-facing.cos(), -facing.sin()),
        behind_ball_m: spec.task.behind_ball_m.get(),
    };
    let mut rng = crate::rng::stream(setup.seed, KICK_STREAM);
    let mut sampler = scenario.sampler();
    (0..setup.kicks)
        .map(|_| {
            let ball = sampler.sample(&mut rng).map_err(|e| e.to_string())?;
            let (robot, yaw) = kick_start(ball, &aim, &setup.spread, &mut rng);
            Ok(KickStart { ball, robot, yaw })
        })
        .collect()
}

/// Plays the kicks of `starts` with `controller` on `scenario`'s world, in waves.
pub fn kicks(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    setup: &KickSetup,
    starts: &[KickStart],
) -> Result<Vec<Kick>, String> {
    let per = setup.envs.max(1);
    let waves: Vec<&[KickStart]> = starts.chunks(per).collect();
    over_threads(waves.len(), setup.threads, controller, |c, k| {
        wave(scenario, robot, c, setup, (k * per, waves[k]))
    })
}

/// One kick as it is followed.
#[derive(Clone, Debug)]
struct Follow {
    /// Time and ball position at the first touch.
    touch: Option<(f64, Point)>,
    top_speed: f64,
    done: Option<Kick>,
}

/// The kicks of one wave (numbered from `first`), side by side in a fresh world.
fn wave(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    setup: &KickSetup,
    (first, starts): (usize, &[KickStart]),
) -> Result<Vec<Kick>, String> {
    let n = starts.len();
    let follow_s = setup.follow_s.max(FALL_WINDOW_S);
    let limit = setup.deadline_s + follow_s + 1.0;
    let (mut env, played) = controller_env(scenario, robot, controller, n, limit)?;
    let spec = played.spec();
    let start = (
        Point::new(spec.robot.x_m.get(), spec.robot.y_m.get()),
        spec.robot.yaw_deg.get().to_radians(),
    );
    let mouth = spec.field.goal.mouth();
    for (i, k) in starts.iter().enumerate() {
        let robot_move = RobotOffset {
            dx: k.robot.x - start.0.x,
            dy: k.robot.y - start.0.y,
            yaw: wrap_angle(k.yaw - start.1),
        };
        env.reset_moved(i, k.ball, robot_move);
    }
    env.keep_end_snapshots();
    let mut actor = Actor::new(&env);
    let mut scratch = crate::rng::stream(0, "unused");
    let mut follows = vec![
        Follow {
            touch: None,
            top_speed: 0.0,
            done: None,
        };
        n
    ];
    while follows.iter().any(|f| f.done.is_none()) {
        let actions = actor.act(controller, &env);
        env.step(actions, &mut scratch).map_err(|e| e.to_string())?;
        for (i, f) in follows.iter_mut().enumerate() {
            if f.done.is_some() {
                continue;
            }
            let ended = env.infos[i].take();
            let state = match &ended {
                Some(_) => env.take_end_snapshot(i).unwrap_or_else(|| env.snapshot(i)),
                None => env.snapshot(i),
            };
            let ball = Point::new(f64::from(state.ball[0]), f64::from(state.ball[1]));
            let speed = f64::from(state.ball_vel[0].hypot(state.ball_vel[1]));
            let t = state.t;
            if f.touch.is_none() && state.touches > 0 {
                f.touch = Some((t, ball));
            }
            let outcome = ended.map(|e| e.outcome);
            let kick = |f: &Follow, goal: bool, fell: bool| {
                measured(first + i, &starts[i], f, (ball, t), (goal, fell), &mouth)
            };
            match f.touch {
                None => {
                    if outcome.is_some() || t >= setup.deadline_s {
                        f.done = Some(kick(f, false, outcome == Some(End::Fall)));
                    }
                }
                Some((t0, _)) => {
                    if t - t0 <= SPEED_WINDOW_S {
                        f.top_speed = f.top_speed.max(speed);
                    }
                    let since = t - t0;
                    let settled = since >= FALL_WINDOW_S && speed < REST_SPEED;
                    if outcome.is_some() || settled || since >= follow_s || state.touches > 1 {
                        let goal = outcome == Some(End::Goal);
                        f.done = Some(kick(f, goal, outcome == Some(End::Fall)));
                    }
                }
            }
        }
    }
    Ok(follows
        .into_iter()
        .map(|f| f.done.expect("every kick ended"))
        .collect())
}

/// The figures of kick `index` from its follow `f`, ending with the ball at `ball` at `t`
/// seconds, with `goal` and `fell` as the episode ended.
fn measured(
    index: usize,
    start: &KickStart,
    f: &Follow,
    (ball, t): (Point, f64),
    (goal, fell): (bool, bool),
    mouth: &Mouth,
) -> Kick {
    let (touch_s, direction_error_deg, on_target, distance_m, fell_after_s) = match f.touch {
        None => (None, None, false, 0.0, None),
        Some((t0, b0)) => {
            let err = direction_error(b0, ball, mouth.centre);
            (
                Some(t0),
                err.map(f64::to_degrees),
                goal || mouth.entered_by(b0, ball),
                b0.distance(ball),
                (fell && t - t0 <= FALL_WINDOW_S).then_some(t - t0),
            )
        }
    };
    Kick {
        index,
        x: start.ball.x,
        y: start.ball.y,
        touch_s,
        speed_m_s: f.top_speed,
        direction_error_deg,
        on_target,
        distance_m,
        goal,
        fell_after_s,
        fell_before: f.touch.is_none() && fell,
    }
}

/// The angle, radians, from the line `from` → `target` to the line `from` → `to`,
/// counter-clockwise positive; `None` where `to` lies within 5 cm of `from`.
pub fn direction_error(from: Point, to: Point, target: Point) -> Option<f64> {
    let went = (to.x - from.x, to.y - from.y);
    if went.0.hypot(went.1) < 0.05 {
        return None;
    }
    let aim = (target.y - from.y).atan2(target.x - from.x);
    Some(wrap_angle(went.1.atan2(went.0) - aim))
}

/// The summary of a set of kicks.
#[derive(Clone, Debug, PartialEq)]
pub struct KickSummary {
    /// Kicks.
    pub kicks: usize,
    /// Kicks that touched the ball by the deadline.
    pub touched: usize,
    /// Mean seconds to the touch, over touched kicks.
    pub touch_s: f64,
    /// Mean and median top ball speed after the touch, m/s.
    pub speed: (f64, f64),
    /// Mean and median absolute direction error, degrees (kicks that moved the ball).
    pub direction_deg: (f64, f64),
    /// Kicks whose ball line enters the goal mouth.
    pub on_target: usize,
    /// Mean distance the ball went, metres.
    pub distance_m: f64,
    /// Goals.
    pub goals: usize,
    /// Falls within [`FALL_WINDOW_S`] of the touch.
    pub falls_after: usize,
    /// Falls before a touch.
    pub falls_before: usize,
}

/// The mean and median of `v` (zeros when empty).
fn mean_median(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64 + 0.0;
    let m = v.len() / 2;
    let median = if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    };
    (mean, median)
}

impl KickSummary {
    /// The summary of `kicks`.
    pub fn of(kicks: &[Kick]) -> KickSummary {
        let touched: Vec<&Kick> = kicks.iter().filter(|k| k.touch_s.is_some()).collect();
        let n = touched.len().max(1) as f64;
        KickSummary {
            kicks: kicks.len(),
            touched: touched.len(),
            touch_s: touched.iter().filter_map(|k| k.touch_s).sum::<f64>() / n + 0.0,
            speed: mean_median(touched.iter().map(|k| k.speed_m_s).collect()),
            direction_deg: mean_median(
                touched
                    .iter()
                    .filter_map(|k| k.direction_error_deg.map(f64::abs))
                    .collect(),
            ),
            on_target: touched.iter().filter(|k| k.on_target).count(),
            distance_m: touched.iter().map(|k| k.distance_m).sum::<f64>() / n + 0.0,
            goals: kicks.iter().filter(|k| k.goal).count(),
            falls_after: kicks.iter().filter(|k| k.fell_after_s.is_some()).count(),
            falls_before: kicks.iter().filter(|k| k.fell_before).count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mouth() -> Mouth {
        // The shipped goal: centre (7, 0), opening towards -x, 2.6 m wide.
        Mouth {
            centre: Point::new(7.0, 0.0),
            along: Point::new(0.0, -1.0),
            half_width: 1.3,
        }
    }

    #[test]
    fn the_direction_error_is_the_signed_angle_from_the_goal_line_of_sight() {
        let goal = Point::new(7.0, 0.0);
        let from = Point::new(1.0, 0.0);
        let e = direction_error(from, Point::new(2.0, 1.0), goal).unwrap();
        assert!((e - std::f64::consts::FRAC_PI_4).abs() < 1e-12, "{e}");
        let e = direction_error(from, Point::new(2.0, -1.0), goal).unwrap();
        assert!((e + std::f64::consts::FRAC_PI_4).abs() < 1e-12, "{e}");
        assert_eq!(direction_error(from, Point::new(1.01, 0.02), goal), None);
        // Backwards is ±π, never more.
        let e = direction_error(from, Point::new(0.0, 0.0), goal).unwrap();
        assert!((e.abs() - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn a_ball_line_is_on_target_only_between_the_posts_and_ahead() {
        let m = mouth();
        let from = Point::new(1.0, 0.0);
        assert!(
            m.entered_by(from, Point::new(2.0, 0.2)),
            "1.2 m off at the line"
        );
        assert!(!m.entered_by(from, Point::new(2.0, 0.3)), "1.8 m off: wide");
        assert!(
            !m.entered_by(from, Point::new(0.0, 0.0)),
            "away from the goal"
        );
        assert!(
            !m.entered_by(from, Point::new(1.0, 1.0)),
            "parallel to the line"
        );
        // Past the goal line already, coming back: the crossing lies behind.
        assert!(!m.entered_by(Point::new(8.0, 0.0), Point::new(9.0, 0.0)));
    }

    #[test]
    fn the_summary_counts_touched_kicks_only_in_the_shot_figures() {
        let kick = |touch: Option<f64>, speed: f64, err: Option<f64>| Kick {
            index: 0,
            x: 0.0,
            y: 0.0,
            touch_s: touch,
            speed_m_s: speed,
            direction_error_deg: err,
            on_target: err.is_some_and(|e| e.abs() < 5.0),
            distance_m: speed,
            goal: false,
            fell_after_s: None,
            fell_before: touch.is_none(),
        };
        let s = KickSummary::of(&[
            kick(Some(1.0), 1.0, Some(-2.0)),
            kick(Some(3.0), 3.0, Some(10.0)),
            kick(Some(2.0), 2.0, Some(4.0)),
            kick(None, 0.0, None),
        ]);
        assert_eq!(
            (s.kicks, s.touched, s.on_target, s.falls_before),
            (4, 3, 2, 1)
        );
        assert_eq!(s.speed, (2.0, 2.0));
        assert!((s.direction_deg.0 - 16.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.direction_deg.1, 4.0);
        assert_eq!(s.touch_s, 2.0);
    }
}
