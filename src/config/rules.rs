//! The rule-driven baseline's chasing and contact rules, as a RON file
//! (`assets/walking/baseline_rules.ron`): the settings [`crate::baseline`] plays by.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::source::Source;
use crate::error::ConfigError;

/// The chasing and contact rules' settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Rules", deny_unknown_fields)]
pub struct Rules {
    /// Walking speed towards a far target, m/s.
    pub walk_speed: f64,
    /// Heading error above which the robot turns in place before walking, degrees.
    pub turn_in_place_deg: f64,
    /// Yaw rate per radian of heading error, 1/s.
    pub yaw_gain: f64,
    /// Largest yaw rate turning in place, rad/s.
    pub max_yaw_rate: f64,
    /// Largest yaw rate while walking, rad/s.
    pub walking_yaw_rate: f64,
    /// Within this distance of its target the robot steps sideways and faces the shot, metres.
    pub near_m: f64,
    /// ... and counts as near until it is this much further away, metres.
    pub leave_near_m: f64,
    /// Near the target, a heading error above this is turned away in place first, degrees.
    pub near_turn_deg: f64,
    /// Speed per metre of offset near the target (forward and sideways), 1/s.
    pub hold_gain: f64,
    /// Largest forward and sideways speeds near the target, m/s.
    pub hold_speed: (f64, f64),
    /// A path passing the ball closer than this takes a waypoint beside it, metres.
    pub clear_m: f64,
    /// How far beside the ball the waypoint is, metres.
    pub waypoint_m: f64,
    /// Walking speed through the ball, m/s.
    pub kick_speed: f64,
    /// Lateral offset of the ball from the robot's axis while kicking (negative: the right
    /// foot), metres.
    pub kick_foot_m: f64,
    /// Sideways speed per metre of the ball off the kicking line while kicking, 1/s.
    pub kick_lateral_gain: f64,
    /// Largest sideways speed while kicking, m/s.
    pub kick_slide: f64,
    /// Largest yaw rate while kicking, rad/s.
    pub kick_yaw_rate: f64,
    /// The shot is aimed this far left of the line from the ball to the goal centre, degrees
    /// (a kick's own bias to one side taken out; 0 when absent). It turns FaceGoal's and
    /// KickTrain's heading; the phase machine's heading tolerance still counts from the line.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub aim_offset_deg: f64,
    /// Time constant of the heading the rules steer by, seconds: the base sways in yaw with
    /// every step, and steering on that sway would feed it.
    pub heading_filter_s: f64,
}

/// Whether `v` is zero (a field left out of a file).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Rules {
    /// Loads a rules file; errors name the file, line and column.
    pub fn load(path: &Path) -> Result<Rules, ConfigError> {
        Source::read(path)?.parse()
    }

    /// The shipped rules (`assets/walking/baseline_rules.ron`, embedded).
    pub fn shipped() -> Rules {
        ron::from_str(include_str!("../../assets/walking/baseline_rules.ron"))
            .expect("the shipped baseline rules parse")
    }
}
