//! The rule-driven baseline of paper section IV-E: the walking skill ([`crate::walk`]) steered by
//! hand-written chasing and contact rules; nothing is learned and nothing kicks.
//!
//! It plays the same task as the learned system: the same phase machine (MoveToKickPoint →
//! FaceGoal → KickTrain → PostKick, re-planned from the ball's new rest position), the same
//! outcomes, the same evaluation and reports. Per phase:
//! - **MoveToKickPoint**: walk to the behind-ball point p_k (Eq. 3): turn in place towards it when
//!   it is far off the heading, walk while steering otherwise, and step sideways and turn to the
//!   shooting direction in the last half metre. When the straight path passes the ball, a
//!   waypoint beside the ball takes its place, so the robot goes round it rather than through it.
//! - **FaceGoal**: hold the behind-ball point of the ball where it lies now while turning to the shooting direction and sliding sideways until
//!   the ball sits in front of the kicking foot.
//! - **KickTrain**: walk through the ball towards the goal, the ball in front of the kicking foot:
//!   the foot's swing pushes it.
//! - **PostKick**: keep following the ball from behind, ready for the next attempt.
//!
//! Every gain is in a RON file (`assets/walking/baseline_rules.ron`); [`Rules`] documents each.

use std::path::Path;

use crate::control::LEG_JOINTS;
use crate::geometry::{Point, wrap_angle};
use crate::robot::Robot;
use crate::sim::States;
use crate::task::behind_ball_target;
use crate::task::phases::{Aim, Phase};
use crate::walk::{Body, WalkCommand, WalkGains, Walker};

pub use crate::config::rules::Rules;

/// The default time limit of a baseline evaluation (paper section IV-E), seconds.
pub const TIME_LIMIT_S: f64 = 80.0;

/// The baseline's settings: its walking skill and its rules.
#[derive(Clone, Debug, PartialEq)]
pub struct Baseline {
    /// The hand-written walking skill (the gait clock of the walk prior's observation, and the
    /// legs unless a learned skill walks them).
    pub walk: WalkGains,
    /// The chasing and contact rules.
    pub rules: Rules,
    /// A learned walking skill that walks the rules' commands instead of the hand-written one.
    pub skill: Option<LearnedSkill>,
}

/// A learned walking skill read from a locomotion policy file.
#[derive(Clone, Debug)]
pub struct LearnedSkill {
    /// The file it was read from.
    pub path: std::path::PathBuf,
    /// The policy.
    pub policy: std::sync::Arc<crate::rl::policy::Policy>,
    /// Its layout.
    pub layout: crate::config::locomotion::LocoLayout,
    /// The commands it was trained on (forward, lateral speed, yaw rate; None where its
    /// checkpoint does not say).
    pub trained: Option<[(f64, f64); 3]>,
    /// Whether the commands it is given are clamped to `trained` (a walking prior's
    /// `clamp_command`).
    pub clamp: bool,
}

impl PartialEq for LearnedSkill {
    /// The same file of the same layout.
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path && self.layout == other.layout && self.clamp == other.clamp
    }
}

impl LearnedSkill {
    /// Refuses a world whose physics step is not the one the skill was trained at.
    pub fn check_step(&self, dt_s: f64) -> Result<(), String> {
        let trained = self.layout.dt_s.get();
        if (trained - dt_s).abs() > 1e-9 {
            return Err(format!(
                "{}: the skill was trained at a physics step of {trained} s; this world steps \
                 {dt_s} s",
                self.path.display()
            ));
        }
        Ok(())
    }

    /// Reads the skill of a locomotion checkpoint or policy file.
    pub fn load(path: &Path) -> Result<LearnedSkill, String> {
        let (skill, commands) = crate::locomotion::Skill::load(path)?;
        let range = |b: crate::config::num::Bounds| (b.lo(), b.hi());
        match skill {
            crate::locomotion::Skill::Learned(policy, layout) => Ok(LearnedSkill {
                path: path.to_owned(),
                policy: std::sync::Arc::new(*policy),
                layout: *layout,
                trained: commands
                    .map(|c| [range(c.vx_m_s), range(c.vy_m_s), range(c.yaw_rate_rad_s)]),
                clamp: false,
            }),
            crate::locomotion::Skill::Walker(_) => unreachable!("a file holds a learned skill"),
        }
    }
}

impl Baseline {
    /// The baseline the walking prior of `scenario` plays: the rules and the learned skill its
    /// task section's `prior: Walk(..)` names, the shipped ones where it names none.
    pub fn of_scenario(scenario: &crate::config::Scenario) -> Result<Baseline, String> {
        let mut b = Baseline::shipped();
        if let Some(f) = scenario.walk_prior_files() {
            if let Some(r) = &f.rules {
                b.rules = r.clone();
            }
            if let Some(p) = &f.skill {
                let mut skill = LearnedSkill::load(p)?;
                skill.check_step(scenario.spec().physics.dt_s.get())?;
                if let crate::control::Prior::Walk(w) = &scenario.spec().task.actions.prior {
                    skill.clamp = w.clamp_command;
                }
                if skill.clamp && skill.trained.is_none() {
                    return Err(format!(
                        "{}: clamp_command needs the commands the skill was trained on, and its \
                         checkpoint does not store them",
                        p.display()
                    ));
                }
                b.skill = Some(skill);
            }
        }
        Ok(b)
    }

    /// The shipped walking skill and rules.
    pub fn shipped() -> Baseline {
        Baseline {
            walk: WalkGains::r1(),
            rules: Rules::shipped(),
            skill: None,
        }
    }
}

/// What the rules see of one environment at one physics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// The phase.
    pub phase: Phase,
    /// The behind-ball point p_k of the attempt.
    pub kick_point: Point,
    /// Base position.
    pub base: Point,
    /// Heading, radians.
    pub yaw: f64,
    /// Ball position.
    pub ball: Point,
}

/// The baseline playing one environment.
#[derive(Clone, Debug)]
pub struct Agent {
    walker: Walker,
    /// The learned skill walking the commands, when there is one.
    skill: Option<crate::locomotion::SkillPlayer>,
    rules: Rules,
    /// The ranges the command is clamped to (forward, lateral, yaw rate), when it is.
    limits: Option<[(f64, f64); 3]>,
    /// The filtered heading, radians.
    heading: Option<f64>,
    memory: Memory,
    dt: f64,
    /// The last command, for inspection.
    pub command: WalkCommand,
}

impl Agent {
    /// An agent for `robot` with physics step `dt`.
    pub fn new(baseline: &Baseline, robot: &Robot, dt: f64) -> Agent {
        Agent {
            walker: Walker::new(baseline.walk.clone(), robot, dt),
            skill: baseline.skill.as_ref().map(|s| {
                crate::locomotion::SkillPlayer::new(s.policy.clone(), &s.layout, robot, dt as f32)
            }),
            rules: baseline.rules.clone(),
            limits: baseline
                .skill
                .as_ref()
                .filter(|s| s.clamp)
                .and_then(|s| s.trained),
            heading: None,
            memory: Memory::default(),
            dt,
            command: WalkCommand::STAND,
        }
    }

    /// The walking skill.
    pub fn walker(&self) -> &Walker {
        &self.walker
    }

    /// Back to standing for a new episode.
    pub fn reset(&mut self) {
        self.walker.reset();
        if let Some(s) = &mut self.skill {
            s.reset();
        }
        self.heading = None;
        self.memory = Memory::default();
        self.command = WalkCommand::STAND;
    }

    /// The joint targets for this physics step of environment `i` of `s`.
    pub fn targets(
        &mut self,
        (s, i): (&States, usize),
        view: &View,
        aim: &Aim,
    ) -> [f32; LEG_JOINTS] {
        self.targets_with((s, i), view, aim, [1.0; 3], &[0.0; LEG_JOINTS])
    }

    /// The gait cycle's angle of whatever walks: the learned skill's, else the walker's.
    pub fn cycle_angle(&self) -> Option<f32> {
        match &self.skill {
            Some(s) => s.cycle_angle(),
            None => self.walker.cycle_angle(),
        }
    }

    /// As [`Agent::targets`], with the rules' command scaled component by component by `scale`
    /// (forward, lateral, yaw rate) and `residual` (radians) added inside the walking skill
    /// ([`Walker::targets_with`]): the closed-loop prior of a learned policy. Unit scales and
    /// zero residuals play exactly the baseline.
    pub fn targets_with(
        &mut self,
        (s, i): (&States, usize),
        view: &View,
        aim: &Aim,
        scale: [f64; 3],
        residual: &[f32; LEG_JOINTS],
    ) -> [f32; LEG_JOINTS] {
        let k = (self.dt / self.rules.heading_filter_s.max(self.dt)).min(1.0);
        let h = self.heading.get_or_insert(view.yaw);
        *h = wrap_angle(*h + k * wrap_angle(view.yaw - *h));
        let view = View { yaw: *h, ..*view };
        let c = command(&self.rules, &view, aim, &mut self.memory);
        self.command = WalkCommand {
            vx: c.vx * scale[0],
            vy: c.vy * scale[1],
            yaw_rate: c.yaw_rate * scale[2],
        };
        if let Some(limits) = self.limits {
            self.command = clamp_command(self.command, &limits);
        }
        match &mut self.skill {
            None => self
                .walker
                .targets_with(&Body::of(s, i), &self.command, residual),
            Some(skill) => {
                let c = self.command;
                let mut t = skill.targets(s, i, [c.vx as f32, c.vy as f32, c.yaw_rate as f32]);
                for (t, r) in t.iter_mut().zip(residual) {
                    *t += r;
                }
                t
            }
        }
    }
}

/// `c` with each component clamped to its range of `limits` (forward, lateral, yaw rate).
fn clamp_command(c: WalkCommand, limits: &[(f64, f64); 3]) -> WalkCommand {
    let [vx, vy, yaw] = limits;
    WalkCommand {
        vx: c.vx.clamp(vx.0, vx.1),
        vy: c.vy.clamp(vy.0, vy.1),
        yaw_rate: c.yaw_rate.clamp(yaw.0, yaw.1),
    }
}

/// What the rules remember from one physics step to the next.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Memory {
    /// Turning in place: the direction (+1 left, -1 right), kept until the turn is done, so a
    /// heading error near 180° does not flip it back and forth.
    pub turn: Option<f64>,
    /// Whether the robot is near its target (stepping to it rather than walking).
    pub near: bool,
    /// Going round the ball: the side (+1 left of the line from the ball to the target).
    pub side: Option<f64>,
}

/// The walking command the rules give in `view`.
pub fn command(r: &Rules, v: &View, aim: &Aim, m: &mut Memory) -> WalkCommand {
    let c = plan(r, v, aim, m);
    // A turn in place keeps its direction while it lasts (the command saturated).
    let pure_turn = c.vx == 0.0 && c.vy == 0.0 && c.yaw_rate.abs() >= r.max_yaw_rate;
    match (pure_turn, m.turn) {
        (true, Some(dir)) => WalkCommand {
            yaw_rate: dir * c.yaw_rate.abs(),
            ..c
        },
        (true, None) => {
            m.turn = Some(c.yaw_rate.signum());
            c
        }
        (false, _) => {
            m.turn = None;
            c
        }
    }
}

/// The command of the phase's rule, before [`command`] keeps turns going one way.
fn plan(r: &Rules, v: &View, aim: &Aim, m: &mut Memory) -> WalkCommand {
    let shot = (aim.goal.y - v.ball.y).atan2(aim.goal.x - v.ball.x) + r.aim_offset_deg.to_radians();
    match v.phase {
        Phase::MoveToKickPoint => {
            let target = around_ball(r, v, v.kick_point, &mut m.side);
            go_to(r, v, target, shot, &mut m.near, false)
        }
        Phase::PostKick => {
            let p_k = behind_ball_target(v.ball, aim.goal, aim.behind_ball_m, aim.into_goal);
            let target = around_ball(r, v, p_k, &mut m.side);
            go_to(r, v, target, shot, &mut m.near, false)
        }
        Phase::FaceGoal => {
            // Behind the ball where it lies now (it may have rolled since p_k was set).
            let p_k = behind_ball_target(v.ball, aim.goal, aim.behind_ball_m, aim.into_goal);
            let target = around_ball(r, v, p_k, &mut m.side);
            let mut c = go_to(r, v, target, shot, &mut m.near, true);
            // Once facing the shot, slide until the ball is in front of the kicking foot.
            if c.yaw_rate.abs() < r.max_yaw_rate && v.base.distance(p_k) <= r.near_m {
                let (_, lateral) = local(v, v.ball);
                c.vy = (r.kick_lateral_gain * (lateral - r.kick_foot_m))
                    .clamp(-r.hold_speed.1, r.hold_speed.1);
            }
            c
        }
        Phase::KickTrain => {
            let (_, lateral) = local(v, v.ball);
            WalkCommand {
                vx: r.kick_speed,
                vy: (r.kick_lateral_gain * (lateral - r.kick_foot_m))
                    .clamp(-r.kick_slide, r.kick_slide),
                yaw_rate: (r.yaw_gain * wrap_angle(shot - v.yaw))
                    .clamp(-r.kick_yaw_rate, r.kick_yaw_rate),
            }
        }
    }
}

/// `p` in the robot's heading frame: (ahead, left) of the base.
fn local(v: &View, p: Point) -> (f64, f64) {
    let (c, s) = (v.yaw.cos(), v.yaw.sin());
    let (dx, dy) = (p.x - v.base.x, p.y - v.base.y);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// The command that walks to `target`, arriving facing `face` (radians); with `turn_first`, near
/// the target it turns to `face` in place before stepping (else it steps and turns gently).
fn go_to(
    r: &Rules,
    v: &View,
    target: Point,
    face: f64,
    near: &mut bool,
    turn_first: bool,
) -> WalkCommand {
    let (ahead, left) = local(v, target);
    let dist = ahead.hypot(left);
    // Near within near_m, far again beyond near_m + leave_near_m.
    *near = dist <= r.near_m || (*near && dist <= r.near_m + r.leave_near_m);
    if !*near {
        let bearing = left.atan2(ahead);
        if bearing.abs() > r.turn_in_place_deg.to_radians() {
            return WalkCommand {
                vx: 0.0,
                vy: 0.0,
                yaw_rate: (r.yaw_gain * bearing).clamp(-r.max_yaw_rate, r.max_yaw_rate),
            };
        }
        return WalkCommand {
            vx: r.walk_speed * bearing.cos(),
            vy: 0.0,
            yaw_rate: (r.yaw_gain * bearing).clamp(-r.walking_yaw_rate, r.walking_yaw_rate),
        };
    }
    // Near the target: one motion at a time (the walking skill handles turning and stepping
    // together badly): turn to the shot first if asked, then step to the target with small
    // corrections.
    let error = wrap_angle(face - v.yaw);
    if turn_first && error.abs() > r.near_turn_deg.to_radians() {
        return WalkCommand {
            vx: 0.0,
            vy: 0.0,
            yaw_rate: (r.yaw_gain * error).clamp(-r.max_yaw_rate, r.max_yaw_rate),
        };
    }
    let (mx, my) = r.hold_speed;
    WalkCommand {
        vx: (r.hold_gain * ahead).clamp(-mx, mx),
        vy: (r.hold_gain * left).clamp(-my, my),
        yaw_rate: (r.yaw_gain * error).clamp(-r.walking_yaw_rate, r.walking_yaw_rate),
    }
}

/// `target`, or a waypoint beside the ball when the straight path from the base to `target`
/// passes the ball closer than `clear_m`. The waypoint lies `waypoint_m` beside the ball, on the
/// side the robot starts going round by (kept in `side` until the path is clear, so a robot near
/// the line does not hesitate between the two), a little towards `target`.
fn around_ball(r: &Rules, v: &View, target: Point, side: &mut Option<f64>) -> Point {
    let (px, py) = (target.x - v.base.x, target.y - v.base.y);
    let len2 = px * px + py * py;
    let (bx, by) = (v.ball.x - v.base.x, v.ball.y - v.base.y);
    let t = if len2 < 1e-12 {
        0.0
    } else {
        ((bx * px + by * py) / len2).clamp(0.0, 1.0)
    };
    let (cx, cy) = (v.base.x + t * px - v.ball.x, v.base.y + t * py - v.ball.y);
    if t <= 0.0 || t >= 1.0 || cx.hypot(cy) >= r.clear_m {
        *side = None;
        return target;
    }
    // The axis from the ball to the target, and the robot's side of it.
    let (ax, ay) = (target.x - v.ball.x, target.y - v.ball.y);
    let alen = ax.hypot(ay).max(1e-9);
    let (ux, uy) = (ax / alen, ay / alen);
    let lateral = -uy * (-bx) + ux * (-by);
    let s = *side.get_or_insert(if lateral >= 0.0 { 1.0 } else { -1.0 });
    let ahead = 0.5 * r.clear_m;
    Point::new(
        v.ball.x - s * uy * r.waypoint_m + ux * ahead,
        v.ball.y + s * ux * r.waypoint_m + uy * ahead,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clamped_command_stays_within_the_trained_ranges() {
        let limits = [(-0.5, 1.0), (-0.5, 0.5), (-1.5, 1.5)];
        let c = |vx, vy, yaw_rate| WalkCommand { vx, vy, yaw_rate };
        assert_eq!(
            clamp_command(c(1.05, -0.2, -1.8), &limits),
            c(1.0, -0.2, -1.5)
        );
        assert_eq!(clamp_command(c(-0.7, 0.6, 0.3), &limits), c(-0.5, 0.5, 0.3));
        assert_eq!(clamp_command(c(0.7, 0.0, 1.2), &limits), c(0.7, 0.0, 1.2));
    }

    fn aim() -> Aim {
        Aim {
            goal: Point::new(7.0, 0.0),
            into_goal: Point::new(1.0, 0.0),
            behind_ball_m: 0.65,
        }
    }

    fn view(phase: Phase, base: Point, yaw: f64, ball: Point) -> View {
        let a = aim();
        View {
            phase,
            kick_point: behind_ball_target(ball, a.goal, a.behind_ball_m, a.into_goal),
            base,
            yaw,
            ball,
        }
    }

    #[test]
    fn a_far_kick_point_off_the_heading_is_turned_to_first() {
        let r = Rules::shipped();
        // Ball to the robot's left: turn left in place, no walking.
        let v = view(
            Phase::MoveToKickPoint,
            Point::new(0.0, 0.0),
            0.0,
            Point::new(0.0, 3.0),
        );
        let c = command(&r, &v, &aim(), &mut Memory::default());
        assert_eq!((c.vx, c.vy), (0.0, 0.0));
        assert!(c.yaw_rate > 0.0);
        // Straight ahead: walk.
        let v = view(
            Phase::MoveToKickPoint,
            Point::new(0.0, 0.0),
            0.0,
            Point::new(3.0, 0.0),
        );
        let c = command(&r, &v, &aim(), &mut Memory::default());
        assert!(c.vx > 0.0 && c.yaw_rate.abs() < 1e-9);
    }

    #[test]
    fn a_ball_in_the_way_sends_the_robot_round_it() {
        let r = Rules::shipped();
        // Robot between the ball and the goal, facing away from the goal: p_k lies beyond the
        // ball, so the path passes through it.
        let v = view(
            Phase::MoveToKickPoint,
            Point::new(0.0, 0.05),
            std::f64::consts::PI,
            Point::new(-2.0, 0.0),
        );
        let mut side = None;
        let w = around_ball(&r, &v, v.kick_point, &mut side);
        assert!(
            (w.y).abs() > r.waypoint_m * 0.9,
            "waypoint beside the ball: {w:?}"
        );
        assert!(
            w.x < -2.0 && w.x > -2.0 - r.clear_m,
            "just past the ball: {w:?}"
        );
        assert!(w.y > 0.0, "on the robot's side (it stands at y > 0)");
        // Once chosen, the side holds when the robot crosses the line.
        let v = view(
            Phase::MoveToKickPoint,
            Point::new(0.0, -0.05),
            std::f64::consts::PI,
            Point::new(-2.0, 0.0),
        );
        assert!(around_ball(&r, &v, v.kick_point, &mut side).y > 0.0);
        // A clear path keeps its target.
        let v = view(
            Phase::MoveToKickPoint,
            Point::new(-4.0, 0.0),
            0.0,
            Point::new(-2.0, 0.0),
        );
        assert_eq!(around_ball(&r, &v, v.kick_point, &mut side), v.kick_point);
        assert_eq!(side, None, "a clear path forgets the side");
    }

    #[test]
    fn a_turn_in_place_keeps_its_direction_through_180_degrees() {
        let r = Rules::shipped();
        let mut m = Memory::default();
        // On p_k, facing away from the goal: FaceGoal turns in place to the shot. A hair past
        // 180° one way: turn right...
        let ball = Point::new(0.0, 0.0);
        let at = |yaw: f64| {
            let mut v = view(Phase::FaceGoal, Point::new(0.0, 0.0), yaw, ball);
            v.base = v.kick_point;
            v
        };
        let pi = std::f64::consts::PI;
        assert!(command(&r, &at(pi - 0.01), &aim(), &mut m).yaw_rate < 0.0);
        // ... and still right once the sway puts the heading a hair past it the other way.
        assert!(command(&r, &at(pi + 0.01), &aim(), &mut m).yaw_rate < 0.0);
        // A fresh memory would turn left there.
        assert!(command(&r, &at(pi + 0.01), &aim(), &mut Memory::default()).yaw_rate > 0.0);
    }

    #[test]
    fn kicking_walks_through_the_ball_with_it_before_the_kicking_foot() {
        let r = Rules::shipped();
        let v = view(
            Phase::KickTrain,
            Point::new(1.0, 0.0),
            0.0,
            Point::new(1.6, r.kick_foot_m),
        );
        let c = command(&r, &v, &aim(), &mut Memory::default());
        assert_eq!(c.vx, r.kick_speed);
        assert!(c.vy.abs() < 1e-9, "ball on the kicking line: no sliding");
        let v = view(
            Phase::KickTrain,
            Point::new(1.0, 0.0),
            0.0,
            Point::new(1.6, 0.2),
        );
        assert!(
            command(&r, &v, &aim(), &mut Memory::default()).vy > 0.0,
            "ball to the left: slide left"
        );
    }
}
