//! Planar geometry of the field: points, closed intervals and axis-aligned rectangles, in metres
//! in the field frame (x forward towards the goal, y to the robot's left at the start; DESIGN.md),
//! and angles in it (wrapping, the robot's heading).

use serde::{Deserialize, Serialize};

/// A planar point or vector in the field frame, in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Metres along +x (towards the goal).
    pub x: f64,
    /// Metres along +y (to the robot's left at the start).
    pub y: f64,
}

impl Point {
    /// Builds a point from its two coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`.
    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// A non-empty interval `[lo, hi]` of the real line; either end may be infinite for the outer
/// cells of a partition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// Builds the interval `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The whole real line.
    pub const ALL: Interval = Interval::new(f64::NEG_INFINITY, f64::INFINITY);

    /// Length of the interval.
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// Intersection with `other`, or `None` when they share less than a point.
    pub fn intersect(self, other: Interval) -> Option<Interval> {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        (lo < hi).then_some(Interval::new(lo, hi))
    }

    /// Whether `v` lies in the closed interval.
    pub fn contains_closed(self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// Whether `v` lies in the half-open interval `[lo, hi)`: the partition rule that puts a
    /// boundary point on the upper side (paper, section III-H).
    pub fn contains_half_open(self, v: f64) -> bool {
        self.lo <= v && v < self.hi
    }
}

/// An axis-aligned rectangle `x × y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Extent along x.
    pub x: Interval,
    /// Extent along y.
    pub y: Interval,
}

impl Rect {
    /// Builds the rectangle `x × y`.
    pub const fn new(x: Interval, y: Interval) -> Self {
        Self { x, y }
    }

    /// Area in square metres (infinite for an unbounded rectangle).
    pub fn area(&self) -> f64 {
        self.x.width() * self.y.width()
    }

    /// Intersection with `other`, or `None` when it has no area.
    pub fn intersect(&self, other: &Rect) -> Option<Rect> {
        Some(Rect::new(
            self.x.intersect(other.x)?,
            self.y.intersect(other.y)?,
        ))
    }

    /// Whether `p` lies in the closed rectangle.
    pub fn contains_closed(&self, p: Point) -> bool {
        self.x.contains_closed(p.x) && self.y.contains_closed(p.y)
    }

    /// Whether `p` lies in `[x.lo, x.hi) × [y.lo, y.hi)`.
    pub fn contains_half_open(&self, p: Point) -> bool {
        self.x.contains_half_open(p.x) && self.y.contains_half_open(p.y)
    }
}

/// Wraps an angle in radians to `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// [`wrap_angle`] in single precision (the walking skill's): to `(-π, π]`, the same steps.
pub fn wrap_angle_f32(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The robot's heading: the yaw of its base x axis, radians.
pub fn heading(rot: bevy::math::Quat) -> f32 {
    let x = rot * bevy::math::Vec3::X;
    x.y.atan2(x.x)
}

/// The goal mouth on the ground: its centre, the direction along the goal line, half its width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mouth {
    /// Centre of the goal line.
    pub centre: Point,
    /// Unit vector along the goal line.
    pub along: Point,
    /// Half the width between the posts, metres.
    pub half_width: f64,
}

impl Mouth {
    /// Whether the ray from `from` through `to` crosses the goal line between the posts, ahead
    /// of `from`.
    pub fn entered_by(&self, from: Point, to: Point) -> bool {
        let d = (to.x - from.x, to.y - from.y);
        let a = (self.along.x, self.along.y);
        let cross = |u: (f64, f64), v: (f64, f64)| u.0 * v.1 - u.1 * v.0;
        let denom = cross(d, a);
        if denom.abs() < 1e-12 {
            return false; // parallel to the goal line
        }
        // from + s·d = centre + u·a
        let w = (self.centre.x - from.x, self.centre.y - from.y);
        let s = cross(w, a) / denom;
        let u = cross(w, d) / denom;
        s > 0.0 && u.abs() <= self.half_width
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_open_interval_puts_the_boundary_on_the_upper_side() {
        let lower = Interval::new(f64::NEG_INFINITY, 0.0);
        let upper = Interval::new(0.0, f64::INFINITY);
        assert!(!lower.contains_half_open(0.0));
        assert!(upper.contains_half_open(0.0));
        assert!(lower.contains_half_open(-1e-12));
    }

    #[test]
    fn rectangles_that_only_touch_have_no_intersection() {
        let a = Rect::new(Interval::new(0.0, 1.0), Interval::new(0.0, 1.0));
        let b = Rect::new(Interval::new(1.0, 2.0), Interval::new(0.0, 1.0));
        assert_eq!(a.intersect(&b), None);
        let c = Rect::new(Interval::new(0.5, 2.0), Interval::new(-1.0, 0.5));
        assert_eq!(a.intersect(&c).map(|r| r.area()), Some(0.25));
    }

    #[test]
    fn wrap_angle_stays_in_minus_pi_to_pi() {
        use std::f64::consts::PI;
        for a in [-7.0, -PI, -1.0, 0.0, 1.0, PI, 4.0, 10.0] {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} wrapped to {w}");
            let w32 = wrap_angle_f32(a as f32);
            assert!(
                (f64::from(w32) - w).abs() < 1e-5,
                "{a}: single precision {w32}, double {w}"
            );
            assert!(
                ((a - w) / (2.0 * PI)).fract().abs() < 1e-9
                    || ((a - w) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9
            );
        }
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle_f32(-std::f32::consts::PI), std::f32::consts::PI);
    }
}
