//! The walking skill's settings, read from RON (`assets/walking/r1_walk.ron`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::source::Source;
use crate::error::ConfigError;

/// The commands the skill accepts: each component is clamped to its range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandRanges {
    /// Forward speed (min, max), m/s.
    pub vx: (f64, f64),
    /// Lateral speed (min, max), m/s.
    pub vy: (f64, f64),
    /// Yaw rate (min, max), rad/s.
    pub yaw_rate: (f64, f64),
}

/// The walking controller's gains. Pairs are (on the angle, on its rate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Walk", deny_unknown_fields)]
pub struct WalkGains {
    /// The commands accepted.
    pub ranges: CommandRanges,
    /// How fast the speed command follows a new one, m/s².
    pub accel: f64,
    /// How fast the yaw-rate command follows a new one, rad/s².
    pub yaw_accel: f64,
    /// One step (half a gait cycle, T1), seconds.
    pub step_s: f64,
    /// Crouch d_0 of the stance leg while stepping (hip -d_0, knee +2 d_0, as the gait prior's
    /// resting leg, Eq. 2), degrees.
    pub crouch_deg: f64,
    /// Swing-foot landing ahead of the centre of mass per m/s of speed error, metres per m/s:
    /// (forward, lateral).
    pub place_speed: (f64, f64),
    /// Lateral distance of the landing swing foot from the centre of mass, metres.
    pub step_width_m: f64,
    /// Height the swing ankle is lifted to mid-swing, metres.
    pub lift_m: f64,
    /// Share of the swing over which the swing hip moves to its landing angle.
    pub place_share: f64,
    /// Centre of the sole ahead of the ankle, metres.
    pub sole_ahead_m: f64,
    /// Where the centre of mass is held ahead of the sole centre, metres.
    pub com_ahead_m: f64,
    /// Hip torque holding the base upright: N·m per rad, N·m per rad/s.
    pub torso: (f64, f64),
    /// Hip torque holding the base upright while standing: N·m per rad, N·m per rad/s.
    pub stand_torso: (f64, f64),
    /// Swing hip and knee PD tracking the foot path: N·m per rad, N·m per rad/s.
    pub swing: (f64, f64),
    /// Stance-knee PD while stepping: N·m per rad, N·m per rad/s.
    pub stance_knee: (f64, f64),
    /// Ankle torque on the centre of mass off the feet while standing: N·m per m, N·m per m/s.
    pub ankle: (f64, f64),
    /// Stance-ankle pitch torque while stepping: N·m per m of centre of mass ahead of the sole,
    /// N·m per m/s of speed error.
    pub stance_ankle: (f64, f64),
    /// Stance-hip yaw torque on the heading error: N·m per rad, N·m per rad/s.
    pub yaw: (f64, f64),
    /// Largest lead of the heading reference over the heading, radians.
    pub yaw_lag_max: f64,
    /// Weight shift towards the first stance foot before the first lift, metres.
    pub shift_m: f64,
    /// How long the weight shift takes, seconds.
    pub shift_s: f64,
    /// Below this speed (m/s) and ...
    pub still_speed: f64,
    /// ... this tilt rate (rad/s), the body counts as still.
    pub still_rate: f64,
    /// Centre of mass this far off the feet makes a standing robot step, metres.
    pub step_off_m: f64,
    /// Seconds of stand command with a still body before the gait stops.
    pub settle_s: f64,
    /// The swing ankle lands at least this far to its own side of the stance ankle, metres
    /// (heading frame): a push towards the stance leg then waits for the next step instead of
    /// crossing the swing foot over, or onto, the stance foot. None (the default, and every
    /// gains file before it) places the foot by the speeds alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_step_width_m: Option<crate::config::num::NonNegative>,
}

impl WalkGains {
    /// Loads a gains file; errors name the file, line and column.
    pub fn load(path: &Path) -> Result<WalkGains, ConfigError> {
        Source::read(path)?.parse()
    }

    /// The shipped gains for the R1 (`assets/walking/r1_walk.ron`, embedded).
    pub fn r1() -> WalkGains {
        ron::from_str(include_str!("../../assets/walking/r1_walk.ron"))
            .expect("the shipped walking gains parse")
    }
}
