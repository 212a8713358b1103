//! The 59-value observation of paper Table I, in the order of [`super::layout::OBSERVATION`].
//!
//! Proprioception is in the base frame; every task quantity is in the robot's yaw frame (x ahead
//! of the robot, y to its left, on the ground plane), so the same scene seen from anywhere on the
//! field gives the same values.

use bevy::math::{Quat, Vec3};

use super::layout::OBSERVATION_LEN;
use super::phases::Phase;
use crate::geometry::{Point, heading, wrap_angle};

/// What one environment's observation is made from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsInput<'a> {
    /// Base position.
    pub base_pos: Vec3,
    /// Base orientation.
    pub base_rot: Quat,
    /// Base linear velocity, world axes.
    pub base_linvel: Vec3,
    /// Base angular velocity, world axes.
    pub base_angvel: Vec3,
    /// Joint angles, engine order.
    pub q: &'a [f32],
    /// Nominal joint angles.
    pub nominal: &'a [f32],
    /// Joint velocities.
    pub qd: &'a [f32],
    /// Steering command w_r, rad/s.
    pub yaw_rate_command: f32,
    /// Ball position.
    pub ball: Vec3,
    /// Ball velocity.
    pub ball_vel: Vec3,
    /// Goal centre.
    pub goal: Point,
    /// Behind-ball point p_k.
    pub kick_point: Point,
    /// Current phase.
    pub phase: Phase,
    /// Left and right foot positions.
    pub feet: [Vec3; 2],
}

/// Writes the observation into `out` (59 values).
pub fn observe(s: &ObsInput<'_>, out: &mut [f32; OBSERVATION_LEN]) {
    let inv = s.base_rot.inverse();
    let yaw = heading(s.base_rot);
    let (c, n) = (yaw.cos(), yaw.sin());
    // World planar vector into the yaw frame.
    let local = |x: f32, y: f32| (c * x + n * y, -n * x + c * y);
    let mut i = 0;
    let mut put = |v: f32| {
        out[i] = v;
        i += 1;
    };
    // -- proprioceptive state (base frame)
    for v in [inv * Vec3::NEG_Z, inv * s.base_angvel, inv * s.base_linvel] {
        put(v.x);
        put(v.y);
        put(v.z);
    }
    // -- joint state
    for (q, q0) in s.q.iter().zip(s.nominal) {
        put(q - q0);
    }
    for qd in s.qd {
        put(*qd);
    }
    // -- steering command
    put(s.yaw_rate_command);
    // -- soccer task information (yaw frame)
    let (bx, by) = (s.base_pos.x, s.base_pos.y);
    let rel = |x: f32, y: f32| {
        let (lx, ly) = local(x - bx, y - by);
        (lx, ly, lx.hypot(ly))
    };
    let (gx, gy) = (s.goal.x as f32, s.goal.y as f32);
    let (kx, ky) = (s.kick_point.x as f32, s.kick_point.y as f32);
    for (x, y) in [(s.ball.x, s.ball.y), (gx, gy), (kx, ky)] {
        let (lx, ly, d) = rel(x, y);
        put(lx);
        put(ly);
        put(d);
    }
    let (dx, dy) = (gx - s.ball.x, gy - s.ball.y);
    let len = dx.hypot(dy).max(1e-6);
    let (ux, uy) = local(dx / len, dy / len);
    put(ux);
    put(uy);
    put(wrap_angle(f64::from((ky - by).atan2(kx - bx) - yaw)) as f32);
    put(wrap_angle(f64::from(dy.atan2(dx) - yaw)) as f32);
    for phase in [
        Phase::MoveToKickPoint,
        Phase::FaceGoal,
        Phase::KickTrain,
        Phase::PostKick,
    ] {
        put(if s.phase == phase { 1.0 } else { 0.0 });
    }
    // -- kicking enhancement features: right foot, then left foot, relative to the ball
    for foot in [s.feet[1], s.feet[0]] {
        let (lx, ly) = local(foot.x - s.ball.x, foot.y - s.ball.y);
        put(lx);
        put(ly);
        put(lx.hypot(ly));
    }
    let (vx, vy) = local(s.ball_vel.x, s.ball_vel.y);
    put(vx);
    put(vy);
    debug_assert_eq!(i, OBSERVATION_LEN);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::layout::observation_ranges;

    fn range(name: &str) -> std::ops::Range<usize> {
        observation_ranges()
            .into_iter()
            .find(|(p, _)| p.name == name)
            .expect("part")
            .1
    }

    fn scene(base: Vec3, yaw: f32) -> [f32; OBSERVATION_LEN] {
        let rot = Quat::from_rotation_z(yaw);
        let ahead = rot * Vec3::X;
        let zeros = [0.0; 12];
        let input = ObsInput {
            base_pos: base,
            base_rot: rot,
            base_linvel: ahead * 0.5,
            base_angvel: Vec3::new(0.0, 0.0, 0.2),
            q: &zeros,
            nominal: &zeros,
            qd: &zeros,
            yaw_rate_command: 0.1,
            ball: base + ahead * 2.0 + Vec3::new(0.0, 0.0, -base.z + 0.11),
            ball_vel: ahead,
            goal: Point::new(
                f64::from(base.x + ahead.x * 5.0),
                f64::from(base.y + ahead.y * 5.0),
            ),
            kick_point: Point::new(
                f64::from(base.x + ahead.x * 1.35),
                f64::from(base.y + ahead.y * 1.35),
            ),
            phase: Phase::FaceGoal,
            feet: [
                base + ahead * 0.05 + Vec3::new(0.0, 0.0, -0.7),
                base + ahead * 0.05 + Vec3::new(0.0, 0.0, -0.7),
            ],
        };
        let mut out = [0.0; OBSERVATION_LEN];
        observe(&input, &mut out);
        out
    }

    #[test]
    fn a_ball_straight_ahead_is_at_positive_local_x_and_zero_local_y_anywhere() {
        for (base, yaw) in [
            (Vec3::new(-1.3, 0.0, 0.73), 0.0),
            (Vec3::new(3.0, -2.0, 0.73), 2.0),
            (Vec3::new(-4.0, 3.5, 0.73), -2.5),
        ] {
            let o = scene(base, yaw);
            let ball = range("ball_position_and_distance");
            assert!(
                (o[ball.start] - 2.0).abs() < 1e-4,
                "local x {} at {base} yaw {yaw}",
                o[ball.start]
            );
            assert!(
                o[ball.start + 1].abs() < 1e-4,
                "local y {}",
                o[ball.start + 1]
            );
            assert!((o[ball.start + 2] - 2.0).abs() < 1e-4);
            let dir = range("ball_to_goal_direction");
            assert!((o[dir.start] - 1.0).abs() < 1e-4 && o[dir.start + 1].abs() < 1e-4);
            assert!(o[range("shooting_direction_error").start].abs() < 1e-4);
            assert!((o[range("ball_planar_velocity").start] - 1.0).abs() < 1e-4);
            let g = range("gravity_direction");
            assert!(
                (o[g.start + 2] + 1.0).abs() < 1e-5,
                "upright: gravity along -z of the base"
            );
            let v = range("base_linear_velocity");
            assert!(
                (o[v.start] - 0.5).abs() < 1e-5,
                "walking forward is +x in the base frame"
            );
            let phases = range("phase_move_to_kick_point").start..range("phase_post_kick").end;
            assert_eq!(&o[phases], &[0.0, 1.0, 0.0, 0.0]);
            let right = range("right_foot_to_ball_and_distance");
            assert!(
                (o[right.start] + 1.95).abs() < 1e-4,
                "the foot is behind the ball"
            );
        }
    }

    #[test]
    fn the_same_scene_gives_the_same_task_values_from_anywhere() {
        let a = scene(Vec3::new(-1.3, 0.0, 0.73), 0.0);
        let b = scene(Vec3::new(2.0, 3.0, 0.73), 1.2);
        let task = range("target_yaw_rate").start..OBSERVATION_LEN;
        for i in task {
            assert!(
                (a[i] - b[i]).abs() < 1e-4,
                "value {i}: {} vs {}",
                a[i],
                b[i]
            );
        }
    }
}
