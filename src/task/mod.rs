//! The shooting task of paper section III: the behind-ball target (Eq. 3) and the observation
//! layout (Table I). The phase machine, the observation values and the reward terms build on
//! these.

pub mod action;
pub mod env;
pub mod episode;
pub mod kick;
pub mod layout;
pub mod mirror;
pub mod observe;
pub mod phases;
pub mod rewards;

use crate::geometry::Point;

/// The behind-ball target point of paper Eq. (3): p_k = p_b - d (p_g - p_b) / |p_g - p_b|, the
/// point `d` metres behind the ball on the line from the goal through the ball.
///
/// When the ball lies on the goal centre the direction is undefined; `fallback` (a unit vector
/// pointing from the field into the goal) takes its place.
pub fn behind_ball_target(ball: Point, goal: Point, d: f64, fallback: Point) -> Point {
    let (dx, dy) = (goal.x - ball.x, goal.y - ball.y);
    let len = dx.hypot(dy);
    let (ux, uy) = if len > 1e-9 {
        (dx / len, dy / len)
    } else {
        (fallback.x, fallback.y)
    };
    Point::new(ball.x - d * ux, ball.y - d * uy)
}

/// How far a kick's start may lie from the behind-ball point p_k (`engine bench kick`, and a
/// scenario's `kick_drill`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KickStartSpread {
    /// How far behind p_k, on the line from the goal through the ball, the robot starts, metres
    /// (0: on p_k; further back it walks up to p_k first, as in an episode).
    pub back_m: f64,
    /// Largest sideways error from p_k, metres (uniform in ±).
    pub lateral_m: f64,
    /// Largest error along the line through the ball, metres (uniform in ±).
    pub along_m: f64,
    /// Largest heading error from the shot direction, degrees (uniform in ±).
    pub heading_deg: f64,
}

impl KickStartSpread {
    /// Refuses a negative or non-finite value, naming it.
    pub fn check(&self) -> Result<(), String> {
        let named = [
            ("back_m", self.back_m),
            ("lateral_m", self.lateral_m),
            ("along_m", self.along_m),
            ("heading_deg", self.heading_deg),
        ];
        match named.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            Some((name, v)) => Err(format!("{name} must be a finite value >= 0, found {v}")),
            None => Ok(()),
        }
    }
}

/// A kick's start for the ball at `ball`: where the robot stands and its heading (radians),
/// near the behind-ball point of Eq. (3) facing the ball along the line from it to the goal,
/// with the errors of `spread` drawn from `rng` (sideways, along, heading, in that order).
pub fn kick_start<R: rand::Rng + ?Sized>(
    ball: Point,
    aim: &phases::Aim,
    spread: &KickStartSpread,
    rng: &mut R,
) -> (Point, f64) {
    let p_k = behind_ball_target(ball, aim.goal, aim.behind_ball_m, aim.into_goal);
    let shot = (ball.y - p_k.y).atan2(ball.x - p_k.x);
    let (side, along) = (
        symmetric(rng, spread.lateral_m),
        symmetric(rng, spread.along_m),
    );
    let turn = symmetric(rng, spread.heading_deg).to_radians();
    let (c, s) = (shot.cos(), shot.sin());
    let along = along - spread.back_m;
    (
        Point::new(p_k.x + along * c - side * s, p_k.y + along * s + side * c),
        crate::geometry::wrap_angle(shot + turn),
    )
}

/// Uniform in [-max, max]; 0 (and no draw) for max 0.
fn symmetric<R: rand::Rng + ?Sized>(rng: &mut R, max: f64) -> f64 {
    use rand::RngExt;
    if max > 0.0 {
        rng.random_range(-max..=max)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq3_puts_the_target_behind_the_ball_away_from_the_goal() {
        let goal = Point::new(7.0, 0.0);
        let into_goal = Point::new(1.0, 0.0);
        let p = behind_ball_target(Point::new(2.2, 0.0), goal, 0.65, into_goal);
        assert!((p.x - 1.55).abs() < 1e-12 && p.y.abs() < 1e-12);
        // P2 (3.39, 2.23): the target lies 0.65 m from the ball, on the goal-ball line.
        let b = Point::new(3.39, 2.23);
        let p = behind_ball_target(b, goal, 0.65, into_goal);
        assert!((p.distance(b) - 0.65).abs() < 1e-12);
        assert!(
            (p.distance(goal) - (b.distance(goal) + 0.65)).abs() < 1e-12,
            "collinear, behind"
        );
        // Ball on the goal centre: the fallback direction.
        let p = behind_ball_target(goal, goal, 0.65, into_goal);
        assert!((p.x - 6.35).abs() < 1e-12);
    }
}
