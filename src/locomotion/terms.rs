//! The locomotion reward terms' values: each a rate per second, which the environment multiplies
//! by its weight and by the decision's duration ([`crate::config::locomotion::LocomotionSpec::rewards`]).

use crate::config::locomotion::LocoTerm;

/// What one decision's terms read, measured at its end (speeds in the heading frame, angular
/// rates in the base frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TermView {
    /// The command (vx, vy, yaw rate).
    pub command: [f32; 3],
    /// Base velocity in the heading frame (forward, left), m/s.
    pub velocity: [f32; 2],
    /// Base vertical speed, m/s.
    pub vertical_speed: f32,
    /// Yaw rate (world z), rad/s.
    pub yaw_rate: f32,
    /// Angular velocity about the base's x and y axes, rad/s.
    pub roll_pitch_rate: [f32; 2],
    /// Gravity's direction in the base frame, x and y.
    pub gravity_xy: [f32; 2],
    /// Base height, metres.
    pub height: f32,
    /// Air time of each foot that touched down in this decision, seconds (0 for none).
    pub touchdown_air_s: [f32; 2],
    /// Whether each foot is on the ground now.
    pub contact: [bool; 2],
    /// Whether each foot should be on the ground now by the gait clock.
    pub stance_wanted: [bool; 2],
    /// Mean squared horizontal speed of the feet on the ground over the decision, (m/s)².
    pub foot_slip: f32,
    /// Σ (a_t - a_{t-1})².
    pub action_rate: f32,
    /// Σ over joints of how far each passes its free band, radians.
    pub limit_excess: f32,
    /// Σ q̇².
    pub joint_speed_sq: f32,
    /// Σ (q - q_nominal)².
    pub pose_error_sq: f32,
    /// Whether the robot fell at this decision.
    pub fell: bool,
}

impl TermView {
    /// Whether the command asks for no motion.
    pub fn stand(&self) -> bool {
        self.command == [0.0; 3]
    }
}

/// The tracking kernel of the velocity tasks (Isaac Lab's `track_lin_vel_xy_exp`):
/// exp(-e² / σ²).
pub fn tracking_kernel(error_sq: f32, sigma: f32) -> f32 {
    (-error_sq / (sigma * sigma)).exp()
}

/// The value of `term` for `v`.
pub fn value(term: &LocoTerm, v: &TermView) -> f32 {
    let sq = |a: f32| a * a;
    match *term {
        LocoTerm::LinearVelocityTracking { sigma_m_s } => tracking_kernel(
            sq(v.velocity[0] - v.command[0]) + sq(v.velocity[1] - v.command[1]),
            sigma_m_s.get() as f32,
        ),
        LocoTerm::YawRateTracking { sigma_rad_s } => {
            tracking_kernel(sq(v.yaw_rate - v.command[2]), sigma_rad_s.get() as f32)
        }
        LocoTerm::VerticalSpeed => sq(v.vertical_speed),
        LocoTerm::RollPitchRate => sq(v.roll_pitch_rate[0]) + sq(v.roll_pitch_rate[1]),
        LocoTerm::Orientation => sq(v.gravity_xy[0]) + sq(v.gravity_xy[1]),
        LocoTerm::BaseHeight { target_m } => sq(v.height - target_m.get() as f32),
        LocoTerm::FeetAirTime { target_s } => {
            if v.stand() {
                0.0
            } else {
                v.touchdown_air_s
                    .iter()
                    .filter(|&&t| t > 0.0)
                    .map(|&t| t - target_s.get() as f32)
                    .sum()
            }
        }
        LocoTerm::GaitContact { .. } => v
            .contact
            .iter()
            .zip(&v.stance_wanted)
            .filter(|(c, w)| c == w)
            .count() as f32,
        LocoTerm::FootSlip => v.foot_slip,
        LocoTerm::ActionRate => v.action_rate,
        LocoTerm::JointLimits { .. } => v.limit_excess,
        LocoTerm::JointSpeed => v.joint_speed_sq,
        LocoTerm::StandStill => {
            if v.stand() {
                v.pose_error_sq
            } else {
                0.0
            }
        }
        LocoTerm::Alive => f32::from(u8::from(!v.fell)),
        LocoTerm::Fall => f32::from(u8::from(v.fell)),
    }
}

/// Whether a leg whose cycle is at `share` (in [0, 1)) should stand, for a stance of
/// `stance_share` of the cycle.
pub fn stance_wanted(share: f32, stance_share: f32) -> bool {
    share < stance_share
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::num::Positive;

    #[test]
    fn tracking_is_one_on_the_command_and_falls_off_with_the_error() {
        let term = LocoTerm::LinearVelocityTracking {
            sigma_m_s: Positive::new(0.5).unwrap(),
        };
        let mut v = TermView {
            command: [1.0, 0.0, 0.0],
            velocity: [1.0, 0.0],
            ..TermView::default()
        };
        assert_eq!(value(&term, &v), 1.0);
        v.velocity = [0.5, 0.0];
        assert!((value(&term, &v) - (-1.0f32).exp()).abs() < 1e-6, "e = σ");
    }

    #[test]
    fn air_time_pays_only_touchdowns_and_never_under_a_stand() {
        let term = LocoTerm::FeetAirTime {
            target_s: Positive::new(0.3).unwrap(),
        };
        let mut v = TermView {
            command: [0.5, 0.0, 0.0],
            touchdown_air_s: [0.5, 0.0],
            ..TermView::default()
        };
        assert!((value(&term, &v) - 0.2).abs() < 1e-6);
        v.command = [0.0; 3];
        assert_eq!(value(&term, &v), 0.0);
    }

    #[test]
    fn gait_contact_counts_the_feet_that_follow_the_clock() {
        let v = TermView {
            contact: [true, true],
            stance_wanted: [true, false],
            ..TermView::default()
        };
        let term = LocoTerm::GaitContact {
            stance_share: crate::config::num::Share::new(0.55).unwrap(),
        };
        assert_eq!(value(&term, &v), 1.0);
        assert!(stance_wanted(0.2, 0.55) && !stance_wanted(0.6, 0.55));
    }
}
