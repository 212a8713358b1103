//! How an episode ends: one function, [`episode_end`], asked once per environment per decision.

use super::rewards::End;
use crate::config::scenario::{FallSpec, PlayArea};
use crate::sim::States;

/// The rules an episode's end is judged by (a scenario's `task` and `limits`).
#[derive(Clone, Copy, Debug)]
pub struct EndRules<'a> {
    /// The fall rule in force (training's own where a training scenario sets one).
    pub fall: &'a FallSpec,
    /// The base height of the robot standing at the nominal pose, metres.
    pub standing_height: f32,
    /// Where the ball must stay, when the scenario bounds it.
    pub ball_out_of: Option<&'a PlayArea>,
    /// The episode's time limit, seconds.
    pub episode_s: f64,
}

/// How environment `i`'s episode ends with the world in `s` at episode time `t` seconds, if it
/// does, checked in this order: a goal; the ball out of its area (a failure); a fall (the base
/// below `height_share` of its standing height, or tilted past `tilt_deg`); the time limit.
pub fn episode_end(s: &States, i: usize, rules: &EndRules<'_>, t: f64) -> Option<End> {
    let fall = rules.fall;
    let fell = s.base_height[i] < fall.height_share.get() as f32 * rules.standing_height
        || s.tilt[i] > fall.tilt_deg.get().to_radians() as f32;
    let out = rules.ball_out_of.is_some_and(|a| {
        let b = s.ball_pos[i];
        !(a.x_m.interval().contains_closed(f64::from(b[0]))
            && a.y_m.interval().contains_closed(f64::from(b[1])))
    });
    if s.goal[i] {
        Some(End::Goal)
    } else if out {
        Some(End::Failure)
    } else if fell {
        Some(End::Fall)
    } else if t >= rules.episode_s {
        Some(End::Timeout)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;

    fn one_env_standing() -> States {
        States {
            base_pos: vec![[0.0, 0.0, 0.9]],
            base_quat: vec![[0.0, 0.0, 0.0, 1.0]],
            base_linvel: vec![[0.0; 3]],
            base_angvel: vec![[0.0; 3]],
            q: Vec::new(),
            qd: Vec::new(),
            feet_pos: vec![[[0.0; 3]; 2]],
            ball_pos: vec![[1.0, 0.0, 0.1]],
            ball_vel: vec![[0.0; 3]],
            foot_contact: vec![[true; 2]],
            goal: vec![false],
            base_height: vec![0.9],
            tilt: vec![0.0],
        }
    }

    #[test]
    fn the_rules_are_checked_goal_first_then_ball_out_then_fall_then_time() {
        let scenario =
            Scenario::load("scenarios/near_ball.ron".as_ref()).expect("the shipped scenario");
        let task = &scenario.spec().task;
        let bounds = |lo, hi| crate::config::num::Bounds::new(lo, hi).expect("a range");
        let area = PlayArea {
            x_m: bounds(-6.0, 6.0),
            y_m: bounds(-4.5, 4.5),
        };
        let rules = EndRules {
            fall: &task.fall,
            standing_height: 0.9,
            ball_out_of: Some(&area),
            episode_s: 10.0,
        };
        let mut s = one_env_standing();
        assert_eq!(
            episode_end(&s, 0, &rules, 1.0),
            None,
            "standing, ball in play"
        );
        assert_eq!(episode_end(&s, 0, &rules, 10.0), Some(End::Timeout));
        s.base_height[0] = 0.1;
        assert_eq!(
            episode_end(&s, 0, &rules, 10.0),
            Some(End::Fall),
            "a fall before time"
        );
        s.ball_pos[0] = [100.0, 0.0, 0.1];
        assert_eq!(
            episode_end(&s, 0, &rules, 10.0),
            Some(End::Failure),
            "ball out first"
        );
        s.goal[0] = true;
        assert_eq!(
            episode_end(&s, 0, &rules, 10.0),
            Some(End::Goal),
            "a goal above all"
        );
        let mut s = one_env_standing();
        s.tilt[0] = (task.fall.tilt_deg.get() + 1.0).to_radians() as f32;
        assert_eq!(
            episode_end(&s, 0, &rules, 1.0),
            Some(End::Fall),
            "tilted past the rule"
        );
    }
}
