//! One robot's walking skill in a physics world, apart from where its actions come from: the
//! action path of a locomotion layout (Eq. 1 smoothing, then joint targets about the standing
//! pose or residuals on the hand-written walker walking the command) and its observation.
//! [`super::LocoEnv`] holds one per environment and takes the actions from the learner;
//! [`SkillPlayer`] asks a trained policy for them, so that another task (the shooting task's
//! rules) can walk on the skill.

use std::sync::Arc;

use bevy::math::{Quat, Vec3};

use crate::config::locomotion::{LayoutAction, LocoLayout, LocoObs};
use crate::control::{LEG_JOINTS, smooth_actions};
use crate::rl::policy::Policy;
use crate::robot::Robot;
use crate::sim::States;
use crate::walk::{Body, WalkCommand, Walker};

/// The action path and the observation of one robot's skill.
#[derive(Clone, Debug)]
pub struct SkillBody {
    layout: LocoLayout,
    walker: Option<Walker>,
    /// Radians per unit of action, per joint.
    scale: [f32; LEG_JOINTS],
    nominal: [f32; LEG_JOINTS],
    /// The smoothed action (Eq. 1).
    u: [f32; LEG_JOINTS],
    /// The previous decision's action.
    last: [f32; LEG_JOINTS],
    /// Physics steps since the episode began (the gait clock).
    steps: u64,
    dt: f32,
    /// Whether the residuals act while the walker stands.
    stand_residuals: bool,
}

impl SkillBody {
    /// The skill of `layout` on `robot`, with physics step `dt` seconds.
    pub fn new(layout: &LocoLayout, robot: &Robot, dt: f32) -> SkillBody {
        let (scale, walker, stand_residuals) = match &layout.action {
            LayoutAction::JointTargets { scale_deg } => (
                [scale_deg.get().to_radians() as f32; LEG_JOINTS],
                None,
                true,
            ),
            LayoutAction::WalkerResiduals {
                residual_scale_deg,
                walker,
                stand_residuals,
            } => {
                let k = residual_scale_deg.radians();
                let w = Walker::new((**walker).clone(), robot, f64::from(dt));
                (std::array::from_fn(|j| k[j % 6]), Some(w), *stand_residuals)
            }
        };
        SkillBody {
            layout: layout.clone(),
            walker,
            scale,
            nominal: std::array::from_fn(|k| robot.nominal[k] as f32),
            u: [0.0; LEG_JOINTS],
            last: [0.0; LEG_JOINTS],
            steps: 0,
            dt,
            stand_residuals,
        }
    }

    /// Back to standing for a new episode: no action yet, the clock at 0.
    pub fn reset(&mut self) {
        if let Some(w) = &mut self.walker {
            w.reset();
        }
        self.u = [0.0; LEG_JOINTS];
        self.last = [0.0; LEG_JOINTS];
        self.steps = 0;
    }

    /// The layout.
    pub fn layout(&self) -> &LocoLayout {
        &self.layout
    }

    /// Takes one decision's action `a` (12 values in the action box) through Eq. 1; returns
    /// Σ (a - a_prev)², the action rate.
    pub fn act(&mut self, a: &[f32]) -> f32 {
        assert_eq!(a.len(), LEG_JOINTS, "one value per joint");
        let rate = a
            .iter()
            .zip(&self.last)
            .map(|(x, y)| (x - y) * (x - y))
            .sum();
        smooth_actions(&mut self.u, a, self.layout.smoothing_alpha.get() as f32);
        self.last.copy_from_slice(a);
        rate
    }

    /// The joint targets of this physics step for environment `i` of `s`, walking `command`
    /// (vx, vy, yaw rate); advances the clock by one step.
    pub fn targets(&mut self, s: &States, i: usize, command: [f32; 3]) -> [f32; LEG_JOINTS] {
        self.steps += 1;
        match &mut self.walker {
            None => std::array::from_fn(|k| self.nominal[k] + self.scale[k] * self.u[k]),
            Some(walker) => {
                let want = WalkCommand {
                    vx: f64::from(command[0]),
                    vy: f64::from(command[1]),
                    yaw_rate: f64::from(command[2]),
                };
                let on = if self.stand_residuals || walker.stepping() {
                    1.0
                } else {
                    0.0
                };
                let residual: [f32; LEG_JOINTS] =
                    std::array::from_fn(|k| on * self.scale[k] * self.u[k]);
                walker.targets_with(&Body::of(s, i), &want, &residual)
            }
        }
    }

    /// The gait clock's share of the cycle of the left and the right leg, in [0, 1).
    pub fn leg_shares(&self) -> [f32; 2] {
        let period = self.layout.gait_period_s.get() as f32;
        let t = self.steps as f32 * self.dt;
        let left = (t / period).fract();
        [left, (left + 0.5).fract()]
    }

    /// The gait clock's angle: the walker's own cycle with walker residuals (`None` while it
    /// stands), else the left leg's share of the clock.
    fn clock_angle(&self) -> Option<f32> {
        match &self.walker {
            Some(w) => w.cycle_angle(),
            None => Some(std::f32::consts::TAU * self.leg_shares()[0]),
        }
    }

    /// Writes the observation of environment `i` of `s` under `command` into `row` (cleared
    /// first).
    pub fn observe(&self, s: &States, i: usize, command: [f32; 3], row: &mut Vec<f32>) {
        row.clear();
        let frame = Frame::of(s, i);
        let n = LEG_JOINTS;
        for block in &self.layout.observation {
            match block {
                LocoObs::BaseLinearVelocity => row.extend(frame.body_linvel.to_array()),
                LocoObs::BaseAngularVelocity => row.extend(frame.body_angvel.to_array()),
                LocoObs::ProjectedGravity => row.extend(frame.gravity.to_array()),
                LocoObs::Command => row.extend(command),
                LocoObs::JointPositions => row.extend(
                    s.q[i * n..(i + 1) * n]
                        .iter()
                        .zip(&self.nominal)
                        .map(|(q, q0)| q - q0),
                ),
                LocoObs::JointVelocities => row.extend_from_slice(&s.qd[i * n..(i + 1) * n]),
                LocoObs::LastAction => row.extend(self.last),
                LocoObs::GaitClock => {
                    let (sin, cos) = self.clock_angle().map_or((0.0, 0.0), f32::sin_cos);
                    row.extend([sin, cos]);
                }
                LocoObs::BaseHeight => row.push(s.base_height[i]),
            }
        }
    }
}

/// Environment `i`'s base motion in the frames a locomotion task reads.
pub struct Frame {
    /// Linear velocity, base frame.
    pub body_linvel: Vec3,
    /// Angular velocity, base frame.
    pub body_angvel: Vec3,
    /// Gravity's direction, base frame.
    pub gravity: Vec3,
    /// Forward and leftward speed in the heading frame.
    pub heading_velocity: [f32; 2],
}

impl Frame {
    /// The frames of environment `i` of `s`.
    pub fn of(s: &States, i: usize) -> Frame {
        let q = s.base_quat[i];
        let rot = Quat::from_xyzw(q[0], q[1], q[2], q[3]);
        let inv = rot.inverse();
        let v = Vec3::from_array(s.base_linvel[i]);
        let yaw = crate::geometry::heading(rot);
        let (sin, cos) = yaw.sin_cos();
        Frame {
            body_linvel: inv * v,
            body_angvel: inv * Vec3::from_array(s.base_angvel[i]),
            gravity: inv * Vec3::NEG_Z,
            heading_velocity: [cos * v.x + sin * v.y, -sin * v.x + cos * v.y],
        }
    }
}

/// A trained skill walking one robot on commands of another controller's: at the first physics
/// step of each of its decisions it observes, asks its policy (mean actions) and takes the action;
/// at every step it gives the targets.
#[derive(Clone, Debug)]
pub struct SkillPlayer {
    body: SkillBody,
    policy: Arc<Policy>,
    /// Physics steps taken in the episode.
    k: usize,
    obs: Vec<f32>,
}

impl SkillPlayer {
    /// `policy` of `layout` walking `robot`, physics step `dt`.
    pub fn new(policy: Arc<Policy>, layout: &LocoLayout, robot: &Robot, dt: f32) -> SkillPlayer {
        SkillPlayer {
            body: SkillBody::new(layout, robot, dt),
            policy,
            k: 0,
            obs: Vec::with_capacity(layout.observation_len()),
        }
    }

    /// Back to standing for a new episode.
    pub fn reset(&mut self) {
        self.body.reset();
        self.k = 0;
    }

    /// The gait clock's angle (the walker's, or the skill's own clock).
    pub fn cycle_angle(&self) -> Option<f32> {
        self.body.clock_angle()
    }

    /// The joint targets of this physics step for environment `i` of `s`, walking `command`.
    pub fn targets(&mut self, s: &States, i: usize, command: [f32; 3]) -> [f32; LEG_JOINTS] {
        if self
            .k
            .is_multiple_of(self.body.layout.decision_period.get())
        {
            let mut obs = std::mem::take(&mut self.obs);
            self.body.observe(s, i, command, &mut obs);
            let a = self.policy.act(&obs, 1);
            self.body.act(&a);
            self.obs = obs;
        }
        self.k += 1;
        self.body.targets(s, i, command)
    }
}
