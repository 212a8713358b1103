//! The shooting task of paper section III: the behind-ball target (Eq. 3) and the observation
//! layout (Table I). The phase machine, the observation values and the reward terms build on
//! these.

pub mod action;
pub mod env;
pub mod episode;
pub mod layout;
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
