//! The walking skill alone in the physics world: a robot on an empty field (the ball parked far
//! away) follows a list of timed commands; the path it walked is recorded at every step.

use bevy::math::Vec3;

use super::{Body, WalkCommand, WalkGains, Walker};
use crate::config::Scenario;
use crate::robot::Robot;
use crate::sim::{GoalGeometry, SimParams, SimWorld};

/// One command held for some seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The command.
    pub command: WalkCommand,
    /// How long it is held, seconds.
    pub seconds: f64,
}

/// The robot's pose at one instant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Sample {
    /// Seconds since the start.
    pub t: f64,
    /// Base position on the field, metres.
    pub x: f64,
    /// Base position on the field, metres.
    pub y: f64,
    /// Heading, radians (unwrapped: keeps counting past ±π).
    pub yaw: f64,
    /// Base height, metres.
    pub height: f64,
    /// Tilt of the base from upright, radians.
    pub tilt: f64,
}

/// What a walk did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Walk {
    /// The pose at every physics step, from the start (t = 0).
    pub path: Vec<Sample>,
    /// When the robot fell (the shooting task's fall rule), seconds; `None` if it stayed up.
    pub fell_at: Option<f64>,
}

impl Walk {
    /// The last pose.
    pub fn end(&self) -> Sample {
        *self.path.last().expect("a walk has its start pose")
    }

    /// The pose at time `t` (the last sample at or before it).
    pub fn at(&self, t: f64) -> Sample {
        let k = self.path.partition_point(|s| s.t <= t + 1e-6);
        self.path[k.saturating_sub(1)]
    }
}

/// Walks `robot` with `gains` through `segments` on `scenario`'s field and physics, stopping at a
/// fall.
pub fn walk(scenario: &Scenario, robot: &Robot, gains: &WalkGains, segments: &[Segment]) -> Walk {
    let spec = scenario.spec();
    let params = SimParams::from_scenario(spec);
    let dt = f64::from(params.dt);
    let mut world = SimWorld::new(robot, GoalGeometry::from_scenario(spec), params, 1);
    // The ball parked far off the field, out of the robot's way.
    world.reset(0, (0.0, 1000.0), Vec3::ZERO);
    let mut walker = Walker::new(gains.clone(), robot, dt);
    let standing = robot.standing_root_height();
    let fall = &spec.task.fall;
    let (min_height, max_tilt) = (
        fall.height_share.get() * standing,
        fall.tilt_deg.get().to_radians(),
    );
    let mut path = vec![sample(&world, 0.0, 0.0)];
    let mut fell_at = None;
    let mut step = 0u64;
    'segments: for seg in segments {
        let steps = (seg.seconds / dt).round() as u64;
        for _ in 0..steps {
            let targets = walker.targets(&Body::of(&world.states, 0), &seg.command);
            world.set_targets(0, &targets);
            world.step();
            step += 1;
            let prev = path.last().map_or(0.0, |s: &Sample| s.yaw);
            let s = sample(&world, step as f64 * dt, prev);
            path.push(s);
            if s.height < min_height || s.tilt > max_tilt {
                fell_at = Some(s.t);
                break 'segments;
            }
        }
    }
    Walk { path, fell_at }
}

fn sample(world: &SimWorld, t: f64, prev_yaw: f64) -> Sample {
    Sample::of(&world.states, 0, t, prev_yaw)
}

impl Sample {
    /// Environment `i`'s pose in `s` at time `t`, its yaw unwrapped from `prev_yaw`.
    pub fn of(s: &crate::sim::States, i: usize, t: f64, prev_yaw: f64) -> Sample {
        let q = s.base_quat[i];
        let rot = bevy::math::Quat::from_xyzw(q[0], q[1], q[2], q[3]);
        let yaw = f64::from(crate::geometry::heading(rot));
        let p = s.base_pos[i];
        Sample {
            t,
            x: f64::from(p[0]),
            y: f64::from(p[1]),
            yaw: prev_yaw + crate::geometry::wrap_angle(yaw - prev_yaw),
            height: f64::from(s.base_height[i]),
            tilt: f64::from(s.tilt[i]),
        }
    }
}

/// How well a walk followed one command, after the first `settle_s` seconds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Tracking {
    /// The command.
    pub command: WalkCommand,
    /// Mean forward and leftward speed in the robot's heading frame, m/s.
    pub speed: (f64, f64),
    /// Mean yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Whether the robot fell.
    pub fell: bool,
}

impl Tracking {
    /// The walk `w` of `command`, measured from `settle_s` seconds on.
    pub fn of(w: &Walk, command: WalkCommand, settle_s: f64) -> Tracking {
        let first = w.path.partition_point(|s| s.t < settle_s).max(1);
        let (mut fwd, mut left) = (0.0, 0.0);
        for pair in w.path[first - 1..].windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let (c, s) = (b.yaw.cos(), b.yaw.sin());
            fwd += c * dx + s * dy;
            left += -s * dx + c * dy;
        }
        let (a, b) = (w.path[first - 1], w.end());
        let t = (b.t - a.t).max(1e-9);
        Tracking {
            command,
            speed: (fwd / t, left / t),
            yaw_rate: (b.yaw - a.yaw) / t,
            fell: w.fell_at.is_some(),
        }
    }
}
