//! Playing an episode in the mirror image (beyond the paper; a walk prior's `mirror_left` or
//! `mirror_right`): the
//! world as the controllers read it, reflected in the vertical plane through the goal's axis
//! (y = the goal centre's y, the field's x axis), and their joint targets reflected back. The
//! field, the goal and the robot are left-right symmetric, so a controller that shoots better
//! from one side of the goal can play the other side as that one.
//!
//! The reflection S = diag(1, -1, 1) maps a point's y to 2 y_m - y, a velocity's y to -y, an
//! angular velocity (a pseudovector) (x, y, z) to (-x, y, -z), a rotation R to S R S (the
//! quaternion (x, y, z, w) to (-x, y, -z, w)), and swaps the left and right legs: a joint about
//! the y axis (hip and ankle pitch, knee) keeps its angle, one about x or z (hip roll and yaw,
//! ankle roll) changes its sign (the right leg's axes and limits are the left's reflected,
//! `../shared/r1.md`).

use crate::control::LEG_JOINTS;
use crate::geometry::Point;
use crate::sim::States;
use crate::task::layout::PolicyLayout;

/// The side of the goal's axis whose episodes are played in the mirror image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Balls that start left of the axis (y above the goal centre's): `mirror_left`.
    Left,
    /// Balls that start right of it: `mirror_right`.
    Right,
}

impl Side {
    /// The side a walk prior mirrors, if any (`Err` when it asks for both).
    pub fn of(w: &crate::control::WalkPrior) -> Result<Option<Side>, String> {
        match (w.mirror_left, w.mirror_right) {
            (false, false) => Ok(None),
            (true, false) => Ok(Some(Side::Left)),
            (false, true) => Ok(Some(Side::Right)),
            (true, true) => {
                Err("a walk prior mirrors one side: mirror_left or mirror_right, not both".into())
            }
        }
    }

    /// The side two flags ask for (`--mirror-left`, `--mirror-right`; the command line lets only
    /// one be given).
    pub fn of_flags(left: bool, right: bool) -> Option<Side> {
        match (left, right) {
            (true, _) => Some(Side::Left),
            (_, true) => Some(Side::Right),
            _ => None,
        }
    }

    /// `left` or `right`, as the settings and flags name it.
    pub fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Whether a ball starting at `y` is on this side of the axis at `axis_y`.
    pub fn holds(self, y: f64, axis_y: f64) -> bool {
        match self {
            Side::Left => y > axis_y,
            Side::Right => y < axis_y,
        }
    }
}

/// `layout` played with its walk prior mirroring `side` (`mirror_left` or `mirror_right` set, the
/// other cleared: `engine eval --mirror-left`, `engine strip --mirror-right`); refused for a
/// layout without a walk prior.
pub fn mirror_side(layout: &mut PolicyLayout, side: Side) -> Result<(), String> {
    match &mut layout.actions.prior {
        crate::control::Prior::Walk(w) => {
            w.mirror_left = side == Side::Left;
            w.mirror_right = side == Side::Right;
            Ok(())
        }
        _ => Err("the policy plays the gait prior; the mirror image is a walk prior's".into()),
    }
}

/// Joints of one leg, in the engine's order: hip pitch, hip roll, hip yaw, knee, ankle pitch,
/// ankle roll.
const PER_LEG: usize = LEG_JOINTS / 2;

/// Whether joint `k` of a leg turns about an axis the reflection reverses (x or z).
const REVERSED: [bool; PER_LEG] = [false, true, true, false, false, true];

/// The legs' joint values (angles, velocities or targets, left leg then right) reflected: the
/// legs swapped, and the roll and yaw joints' signs changed.
pub fn legs(v: &[f32]) -> [f32; LEG_JOINTS] {
    assert_eq!(v.len(), LEG_JOINTS, "one value per leg joint");
    std::array::from_fn(|j| {
        let (leg, k) = (j / PER_LEG, j % PER_LEG);
        let x = v[(1 - leg) * PER_LEG + k];
        if REVERSED[k] { -x } else { x }
    })
}

/// `p` reflected in the line y = `y_m`.
pub fn point(p: Point, y_m: f64) -> Point {
    Point::new(p.x, 2.0 * y_m - p.y)
}

/// A position reflected in the plane y = `y_m`.
fn position(p: [f32; 3], y_m: f32) -> [f32; 3] {
    [p[0], 2.0 * y_m - p[1], p[2]]
}

/// A velocity (a vector) reflected.
fn vector(v: [f32; 3]) -> [f32; 3] {
    [v[0], -v[1], v[2]]
}

/// An angular velocity (a pseudovector) reflected.
fn pseudovector(w: [f32; 3]) -> [f32; 3] {
    [-w[0], w[1], -w[2]]
}

/// An orientation quaternion `(x, y, z, w)` reflected: S R S.
fn quaternion(q: [f32; 4]) -> [f32; 4] {
    [-q[0], q[1], -q[2], q[3]]
}

/// Environment `i` of `s`, reflected in the plane y = `y_m`, as the only environment of a new
/// [`States`] (index 0): what the controllers of a mirrored episode read.
pub fn states(s: &States, i: usize, y_m: f32) -> States {
    let mut out = States::zeroed(1, LEG_JOINTS);
    states_into(s, i, y_m, &mut out);
    out
}

/// [`states`] written into `out`, a [`States`] of one environment (`States::zeroed(1, ..)`), in
/// place: a step of a mirrored episode allocates nothing.
pub fn states_into(s: &States, i: usize, y_m: f32, out: &mut States) {
    let n = LEG_JOINTS;
    let [left, right] = s.feet_pos[i];
    let [left_touch, right_touch] = s.foot_contact[i];
    out.base_pos[0] = position(s.base_pos[i], y_m);
    out.base_quat[0] = quaternion(s.base_quat[i]);
    out.base_linvel[0] = vector(s.base_linvel[i]);
    out.base_angvel[0] = pseudovector(s.base_angvel[i]);
    out.q.copy_from_slice(&legs(&s.q[i * n..(i + 1) * n]));
    out.qd.copy_from_slice(&legs(&s.qd[i * n..(i + 1) * n]));
    out.feet_pos[0] = [position(right, y_m), position(left, y_m)];
    out.ball_pos[0] = position(s.ball_pos[i], y_m);
    out.ball_vel[0] = vector(s.ball_vel[i]);
    out.foot_contact[0] = [right_touch, left_touch];
    out.goal[0] = s.goal[i];
    out.base_height[0] = s.base_height[i];
    out.tilt[0] = s.tilt[i];
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::{Quat, Vec3};

    #[test]
    fn reflecting_twice_gives_back_what_was_reflected() {
        let v: Vec<f32> = (0..LEG_JOINTS).map(|k| k as f32 * 0.1 - 0.5).collect();
        assert_eq!(legs(&legs(&v)).to_vec(), v);
        let p = Point::new(1.5, -2.25);
        assert_eq!(point(point(p, 0.3), 0.3), p);
    }

    #[test]
    fn the_legs_swap_and_the_roll_and_yaw_joints_change_sign() {
        let mut v = [0.0f32; LEG_JOINTS];
        // The left leg: hip pitch 0.1, hip roll 0.2, hip yaw 0.3, knee 0.4, ankle pitch 0.5,
        // ankle roll 0.6.
        v[..PER_LEG].copy_from_slice(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
        let m = legs(&v);
        assert_eq!(m[..PER_LEG], [0.0; PER_LEG]);
        assert_eq!(m[PER_LEG..], [0.1, -0.2, -0.3, 0.4, 0.5, -0.6]);
    }

    #[test]
    fn a_reflected_rotation_turns_a_reflected_vector_to_the_reflected_result() {
        let r = Quat::from_euler(bevy::math::EulerRot::ZYX, 0.7, -0.2, 0.35);
        let q = quaternion(r.to_array());
        let m = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
        let v = Vec3::new(0.3, -1.1, 0.6);
        let reflect = |v: Vec3| Vec3::from_array(vector(v.to_array()));
        let (a, b) = (m * reflect(v), reflect(r * v));
        assert!((a - b).length() < 1e-6, "{a} against {b}");
        // A heading of +0.7 rad reads -0.7 in the mirror.
        let yaw = crate::geometry::heading(m);
        assert!((yaw + 0.7).abs() < 1e-5, "{yaw}");
    }

    #[test]
    fn the_robots_standing_pose_is_its_own_mirror_image() {
        let robot = crate::robot::Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
        let nominal: Vec<f32> = robot.nominal[..LEG_JOINTS]
            .iter()
            .map(|&q| q as f32)
            .collect();
        let m = legs(&nominal);
        for (a, b) in m.iter().zip(&nominal) {
            assert!((a - b).abs() < 1e-6, "{m:?} against {nominal:?}");
        }
    }

    #[test]
    fn an_environment_reflects_with_its_feet_swapped() {
        let mut s = States::zeroed(2, LEG_JOINTS);
        s.base_pos[1] = [1.0, 0.5, 0.8];
        s.feet_pos[1] = [[1.0, 0.6, 0.0], [1.0, 0.4, 0.0]];
        s.foot_contact[1] = [true, false];
        s.ball_pos[1] = [2.0, 1.0, 0.11];
        s.base_angvel[1] = [0.1, 0.2, 0.3];
        let m = states(&s, 1, 0.0);
        assert_eq!(m.base_pos[0], [1.0, -0.5, 0.8]);
        assert_eq!(m.feet_pos[0], [[1.0, -0.4, 0.0], [1.0, -0.6, 0.0]]);
        assert_eq!(m.foot_contact[0], [false, true]);
        assert_eq!(m.ball_pos[0], [2.0, -1.0, 0.11]);
        assert_eq!(m.base_angvel[0], [-0.1, 0.2, -0.3]);
    }
}
