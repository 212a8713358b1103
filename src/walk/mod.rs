//! The walking skill of the rule-driven baseline (paper section IV-E): a hand-written controller
//! that makes the R1 walk on a velocity command (forward and lateral speed, yaw rate), stop and
//! stand, on the robot's own PD drives.
//!
//! Legs alternate every `step_s` as in the paper's gait prior (Eq. 2), with balance feedback in
//! the style of SIMBICON (Yin et al., 2007), all computed at every physics step; where a joint
//! needs a torque, its drive's target moves by torque / Kp:
//! - standing: the ankles push the centre of mass back over the soles, the hips hold the base
//!   upright;
//! - the swing foot goes by leg inverse kinematics to a landing point relative to the centre of
//!   mass (Raibert: half a step's travel plus the speed error), lifted on a sine, kept level;
//! - the stance hip holds the base's pitch and roll, the stance knee is held stiff, the stance
//!   ankle pushes against the speed error;
//! - the stance hip yaw steers to a heading reference that turns at the commanded rate.
//!
//! Every gain lives in a RON file (`assets/walking/r1_walk.ron`); [`WalkGains`] documents each.

mod gains;
mod run;

pub use gains::{CommandRanges, WalkGains};
pub use run::{Sample, Segment, Tracking, Walk, walk};

use bevy::math::{EulerRot, Quat, Vec3};

use std::sync::Arc;

use crate::control::{LEG_JOINTS, leg};
use crate::geometry::wrap_angle_f32;
use crate::robot::{Robot, RobotModel};
use crate::sim::States;

/// A velocity command in the robot's heading frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WalkCommand {
    /// Forward speed, m/s.
    pub vx: f64,
    /// Lateral speed (to the left), m/s.
    pub vy: f64,
    /// Yaw rate (counter-clockwise), rad/s.
    pub yaw_rate: f64,
}

impl WalkCommand {
    /// Standing still.
    pub const STAND: WalkCommand = WalkCommand {
        vx: 0.0,
        vy: 0.0,
        yaw_rate: 0.0,
    };

    /// Whether this command asks for no motion.
    pub fn is_stand(&self) -> bool {
        self.vx == 0.0 && self.vy == 0.0 && self.yaw_rate == 0.0
    }
}

/// The body state the controller reads, one environment's slice of [`States`].
#[derive(Clone, Copy, Debug)]
pub struct Body<'a> {
    /// Base position.
    pub pos: Vec3,
    /// Base orientation.
    pub rot: Quat,
    /// Base angular velocity, world axes.
    pub angvel: Vec3,
    /// Base linear velocity, world axes.
    pub linvel: Vec3,
    /// Joint angles, engine order.
    pub q: &'a [f32],
    /// Joint velocities, engine order.
    pub qd: &'a [f32],
    /// Left and right foot (ankle-roll link) positions.
    pub feet: [Vec3; 2],
}

impl<'a> Body<'a> {
    /// Environment `i`'s body in `s`.
    pub fn of(s: &'a States, i: usize) -> Body<'a> {
        let q = s.base_quat[i];
        let n = LEG_JOINTS;
        Body {
            pos: Vec3::from_array(s.base_pos[i]),
            rot: Quat::from_xyzw(q[0], q[1], q[2], q[3]),
            angvel: Vec3::from_array(s.base_angvel[i]),
            linvel: Vec3::from_array(s.base_linvel[i]),
            q: &s.q[i * n..(i + 1) * n],
            qd: &s.qd[i * n..(i + 1) * n],
            feet: s.feet_pos[i].map(Vec3::from_array),
        }
    }
}

/// What the controller keeps of the robot: its mass distribution, for the centre of mass.
#[derive(Clone, Debug)]
struct MassModel {
    model: Arc<RobotModel>,
    total: f64,
    /// Every body's pose, reused from step to step (no allocation per physics step).
    poses: Vec<crate::robot::Iso>,
}

impl MassModel {
    /// The centre of mass in the base frame at joint angles `q`.
    fn com(&mut self, q: &[f32]) -> Vec3 {
        let mut poses = std::mem::take(&mut self.poses);
        self.model
            .forward_kinematics_into(|k| q.get(k).map(|&v| f64::from(v)), &mut poses);
        let mut sum = bevy::math::DVec3::ZERO;
        for (b, pose) in self.model.bodies.iter().zip(&poses) {
            sum += b.mass * (pose.rot * b.com + pose.pos);
        }
        self.poses = poses;
        (sum / self.total).as_vec3()
    }
}

/// The walking controller of one robot.
#[derive(Clone, Debug)]
pub struct Walker {
    gains: WalkGains,
    /// Physics steps per step of the gait.
    period: u64,
    /// The stance leg's crouch d_0 (the gait prior's offset), radians.
    crouch: f32,
    nominal: [f32; LEG_JOINTS],
    kp: [f32; LEG_JOINTS],
    mass: MassModel,
    /// Each hip-pitch joint in the base frame, metres.
    hip: [Vec3; 2],
    /// Hip-pitch joint to knee, metres.
    thigh: f32,
    /// Knee to ankle, metres.
    shank: f32,
    /// Physics steps since the gait started (its clock), or `None` while standing.
    clock: Option<u64>,
    /// The command as ramped towards the requested one.
    cmd: WalkCommand,
    /// The heading the gait steers to, radians (set when the gait starts).
    yaw_ref: Option<f32>,
    /// Physics steps into the weight shift before the first lift.
    shift: u32,
    /// Whether the right leg swings first (the gait clock's parity).
    right_first: bool,
    /// Physics steps the stand command has been held with the body slow.
    still: u32,
    /// The swing ankle's place relative to the centre of mass at lift-off (heading frame).
    lift_off: (f32, f32),
    dt: f32,
}

/// Hip pitch, hip roll and knee angles that put the ankle at `v` from the hip-pitch joint (base
/// frame): the hip roll swings the leg's plane out to `v`, a two-link leg (thigh, shank) reaches
/// the distance in that plane with the knee bent forward.
fn leg_ik(v: Vec3, thigh: f32, shank: f32) -> (f32, f32, f32) {
    let roll = v.y.atan2(-v.z);
    let down = v.y.hypot(v.z);
    let reach =
        v.x.hypot(down)
            .clamp(0.5 * (thigh + shank), 0.99 * (thigh + shank));
    let cos_inner = (thigh * thigh + shank * shank - reach * reach) / (2.0 * thigh * shank);
    let knee = std::f32::consts::PI - cos_inner.clamp(-1.0, 1.0).acos();
    let ahead = v.x.atan2(down);
    let beta = (shank * knee.sin()).atan2(thigh + shank * knee.cos());
    (-(ahead + beta), roll, knee)
}

/// The angles of the base: (roll, pitch, yaw), radians, ZYX order.
fn attitude(rot: Quat) -> (f32, f32, f32) {
    let (yaw, pitch, roll) = rot.to_euler(EulerRot::ZYX);
    (roll, pitch, yaw)
}

/// A gain as the controller computes with it.
fn f32_(v: f64) -> f32 {
    v as f32
}

/// The heading frame (x ahead, y left) of a base whose yaw has cosine `c` and sine `s`.
#[derive(Clone, Copy, Debug)]
struct Heading {
    c: f32,
    s: f32,
}

impl Heading {
    /// World vector into the heading frame.
    fn local(&self, v: Vec3) -> (f32, f32) {
        let (c, s) = (self.c, self.s);
        (c * v.x + s * v.y, -s * v.x + c * v.y)
    }

    /// Heading-frame vector `(x, y)` into the world, on the ground.
    fn world(&self, x: f32, y: f32) -> Vec3 {
        let (c, s) = (self.c, self.s);
        Vec3::new(c * x - s * y, s * x + c * y, 0.0)
    }
}

/// What the controller reads of the body at one physics step.
#[derive(Clone, Copy, Debug)]
struct Measured {
    /// Base roll, pitch and yaw, radians (ZYX).
    roll: f32,
    pitch: f32,
    yaw: f32,
    /// The heading frame of the yaw.
    frame: Heading,
    /// Base linear velocity, heading frame.
    vx: f32,
    vy: f32,
    /// Base angular velocity, heading frame.
    wx: f32,
    wy: f32,
    /// The centre of mass, world frame.
    com: Vec3,
    /// From each ankle to the middle of its sole, world frame.
    sole: Vec3,
    /// The centre of mass from the middle of the two soles, heading frame.
    ex: f32,
    ey: f32,
}

impl Walker {
    /// A standing walker with `gains` for `robot`, physics step `dt`.
    pub fn new(gains: WalkGains, robot: &Robot, dt: f64) -> Walker {
        let model = Arc::new(robot.model.clone());
        let poses = model.forward_kinematics(&robot.nominal);
        let at = |k: usize| {
            let j = model.actuated[k];
            let b = model
                .bodies
                .iter()
                .position(|b| b.joint == Some(j))
                .expect("every actuated joint moves a body");
            poses[b].pos.as_vec3()
        };
        let hip = [at(leg::HIP_PITCH), at(6 + leg::HIP_PITCH)];
        let thigh = hip[0].distance(at(leg::KNEE));
        let shank = at(leg::KNEE).distance(at(leg::ANKLE_PITCH));
        Walker {
            period: (gains.step_s / dt).round() as u64,
            crouch: gains.crouch_deg.to_radians() as f32,
            nominal: std::array::from_fn(|k| robot.nominal[k] as f32),
            kp: std::array::from_fn(|k| robot.kp[k] as f32),
            hip,
            thigh,
            shank,
            mass: MassModel {
                total: model.total_mass(),
                poses: Vec::with_capacity(model.bodies.len()),
                model,
            },
            clock: None,
            shift: 0,
            right_first: false,
            yaw_ref: None,
            cmd: WalkCommand::STAND,
            still: 0,
            lift_off: (0.0, 0.0),
            dt: dt as f32,
            gains,
        }
    }

    /// Whether the gait is running (false while standing).
    pub fn stepping(&self) -> bool {
        self.clock.is_some()
    }

    /// Back to standing, the gait clock stopped (a new episode).
    pub fn reset(&mut self) {
        self.clock = None;
        self.cmd = WalkCommand::STAND;
        self.still = 0;
    }

    fn ramp(&mut self, want: &WalkCommand) {
        let r = &self.gains.ranges;
        let dt = f64::from(self.dt);
        let step = |cur: f64, want: f64, (lo, hi): (f64, f64), rate: f64| {
            let want = want.clamp(lo, hi);
            cur + (want - cur).clamp(-rate * dt, rate * dt)
        };
        let a = self.gains.accel;
        self.cmd = WalkCommand {
            vx: step(self.cmd.vx, want.vx, r.vx, a),
            vy: step(self.cmd.vy, want.vy, r.vy, a),
            yaw_rate: step(
                self.cmd.yaw_rate,
                want.yaw_rate,
                r.yaw_rate,
                self.gains.yaw_accel,
            ),
        };
    }

    /// The gait cycle's angle, radians in [0, 2π): 0 where the left leg's swing starts, π
    /// where the right leg's does; `None` while standing.
    pub fn cycle_angle(&self) -> Option<f32> {
        let t = self.clock?;
        let half = (t / self.period) as usize + usize::from(self.right_first);
        let within = (t % self.period) as f32 / self.period as f32;
        Some(std::f32::consts::PI * ((half % 2) as f32 + within))
    }

    /// The 12 joint targets for this physics step, radians, engine order.
    pub fn targets(&mut self, body: &Body<'_>, want: &WalkCommand) -> [f32; LEG_JOINTS] {
        self.targets_with(body, want, &[0.0; LEG_JOINTS])
    }

    /// As [`Walker::targets`], with `residual` (radians, engine order) added inside the
    /// controller: to the desired angle of each joint it holds by its own PD this step (the swing
    /// hip and knee, the stance knee), where a residual added to the drive's target would be
    /// mostly undone by the stiffer PD; to the drive target of every other joint. Zero residuals
    /// give exactly [`Walker::targets`].
    pub fn targets_with(
        &mut self,
        body: &Body<'_>,
        want: &WalkCommand,
        residual: &[f32; LEG_JOINTS],
    ) -> [f32; LEG_JOINTS] {
        let mut held = [false; LEG_JOINTS];
        let mut out = self.plan(body, want, residual, &mut held);
        for ((o, r), held) in out.iter_mut().zip(residual).zip(held) {
            if !held {
                *o += r;
            }
        }
        out
    }

    /// The targets before the residuals of the joints not in `held`; marks in `held` the joints
    /// held by a PD of the controller's own (their residual already added to the desired angle).
    fn plan(
        &mut self,
        body: &Body<'_>,
        want: &WalkCommand,
        residual: &[f32; LEG_JOINTS],
        held: &mut [bool; LEG_JOINTS],
    ) -> [f32; LEG_JOINTS] {
        self.ramp(want);
        let m = self.measure(body);
        let shift_steps = self.start_or_stop(want, &m);
        let mut out = self.nominal;
        let Some(t) = self.clock else {
            self.stand(&mut out, body, &m, shift_steps);
            return out;
        };
        self.clock = Some(t + 1);
        self.stride(&mut out, body, residual, held, &m, t);
        out
    }

    /// What this physics step reads of `body`.
    fn measure(&mut self, body: &Body<'_>) -> Measured {
        let g = &self.gains;
        let (roll, pitch, yaw) = attitude(body.rot);
        let frame = Heading {
            c: yaw.cos(),
            s: yaw.sin(),
        };
        let (vx, vy) = frame.local(body.linvel);
        let (wx, wy) = frame.local(body.angvel);
        let com = body.pos + body.rot * self.mass.com(body.q);
        let sole = Vec3::new(frame.c, frame.s, 0.0) * g.sole_ahead_m as f32;
        let foot = |k: usize| body.feet[k] + sole;
        let mid = (foot(0) + foot(1)) / 2.0;
        let (ex, ey) = frame.local(com - mid);
        Measured {
            roll,
            pitch,
            yaw,
            frame,
            vx,
            vy,
            wx,
            wy,
            com,
            sole,
            ex,
            ey,
        }
    }

    /// Starts or stops the gait: after a weight shift over the first stance foot when the
    /// command asks for motion or the body is off balance, back to standing at a step's end once
    /// the body has been still long enough. The weight shift's length, physics steps.
    fn start_or_stop(&mut self, want: &WalkCommand, m: &Measured) -> u32 {
        let g = &self.gains;
        let Measured {
            vx,
            vy,
            wx,
            wy,
            ex,
            ey,
            ..
        } = *m;
        let moving = vx.hypot(vy) > f32_(g.still_speed) || wx.hypot(wy) > f32_(g.still_rate);
        let off_balance = (ex - f32_(g.com_ahead_m)).hypot(ey) > f32_(g.step_off_m);
        let stand = want.is_stand() && self.cmd.is_stand();
        if stand && !moving && !off_balance {
            self.still += 1;
        } else {
            self.still = 0;
        }
        let period = self.period;
        let shift_steps = (f32_(g.shift_s) / self.dt).round().max(1.0) as u32;
        match self.clock {
            None if !stand || off_balance => {
                // The first swing leg is the one on the side the robot turns or steps to (so its
                // foot opens away from the other); before it lifts, the weight goes over the
                // other foot.
                if self.shift == 0 {
                    self.right_first =
                        want.yaw_rate < 0.0 || (want.yaw_rate == 0.0 && want.vy < 0.0);
                }
                self.shift += 1;
                if self.shift >= shift_steps {
                    self.shift = 0;
                    self.clock = Some(0);
                }
            }
            None => self.shift = 0,
            Some(t) if t % period == 0 && self.still as f32 * self.dt > f32_(g.settle_s) => {
                self.clock = None;
                self.yaw_ref = None;
            }
            _ => {}
        }
        shift_steps
    }

    /// Standing: the ankles push the centre of mass over the feet, the hips hold the base
    /// upright (`shift_steps` into the weight shift, the weight goes over the first stance foot).
    fn stand(&self, out: &mut [f32; LEG_JOINTS], body: &Body<'_>, m: &Measured, shift_steps: u32) {
        let g = &self.gains;
        let Measured {
            roll,
            pitch,
            frame,
            vx,
            vy,
            wx,
            wy,
            com,
            ex,
            ey,
            ..
        } = *m;
        let (kc, dc) = (f32_(g.ankle.0), f32_(g.ankle.1));
        let (p, r) = (leg::HIP_PITCH, leg::HIP_ROLL);
        let (ap, ar) = (leg::ANKLE_PITCH, leg::ANKLE_ROLL);
        let towards = if self.right_first { -1.0 } else { 1.0 };
        let shift = towards * f32_(g.shift_m) * self.shift as f32 / shift_steps as f32;
        let weight = self.mass.total as f32 * 9.81 / 2.0;
        for side in [0, 6] {
            let (ax, _) = frame.local(com - body.feet[side / 6]);
            self.torque_only(
                out,
                body,
                side + ap,
                weight * ax + kc * (ex - f32_(g.com_ahead_m)) + dc * vx,
            );
            self.torque_only(out, body, side + ar, -(kc * (ey + shift) + dc * vy));
            let (k, d) = (f32_(g.stand_torso.0), f32_(g.stand_torso.1));
            self.torque(out, side + p, k * pitch + d * wy);
            self.torque(out, side + r, k * roll + d * wx);
        }
    }

    /// Walking, `t` physics steps into the gait: the swing leg's foot placed (Raibert) and kept
    /// level, the stance leg crouched, its knee stiff, its hip holding the base upright and
    /// steering to the heading reference, its ankle pushing against the speed error. Marks in
    /// `held` the joints held by a PD of the controller's own.
    fn stride(
        &mut self,
        out: &mut [f32; LEG_JOINTS],
        body: &Body<'_>,
        residual: &[f32; LEG_JOINTS],
        held: &mut [bool; LEG_JOINTS],
        m: &Measured,
        t: u64,
    ) {
        let g = &self.gains;
        let Measured {
            roll,
            pitch,
            yaw,
            frame,
            vx,
            vy,
            wx,
            wy,
            com,
            sole,
            ..
        } = *m;
        let (kt, dt_) = (f32_(g.torso.0), f32_(g.torso.1));
        let (p, r) = (leg::HIP_PITCH, leg::HIP_ROLL);
        let (ap, ar) = (leg::ANKLE_PITCH, leg::ANKLE_ROLL);
        let period = self.period;
        let half = (t / period) as usize + usize::from(self.right_first);
        let swing = if half.is_multiple_of(2) { 0 } else { 6 };
        let stance = 6 - swing;
        // Share of the swing done, 0..1.
        let share = (t % period) as f32 / period as f32;
        let (cvx, cvy, cyaw) = (
            self.cmd.vx as f32,
            self.cmd.vy as f32,
            self.cmd.yaw_rate as f32,
        );
        let side_sign = if swing == 0 { 1.0f32 } else { -1.0 };
        let ankle = body.feet[swing / 6];
        if t % period == 0 {
            let (x, y) = frame.local(ankle - com);
            self.lift_off = (x, y);
        }
        // The stance leg keeps the crouch of the gait prior's resting leg: hip -d_0, knee +2 d_0.
        out[stance + p] += -self.crouch;
        out[stance + leg::KNEE] += 2.0 * self.crouch;

        // Swing foot placement, relative to the centre of mass in the heading frame (Raibert):
        // half a step's travel at the present speed, plus the speed error.
        let step_t = f32_(g.step_s);
        let land_x = vx * step_t / 2.0 + f32_(g.place_speed.0) * (vx - cvx) + f32_(g.com_ahead_m)
            - f32_(g.sole_ahead_m);
        let mut land_y = vy * step_t / 2.0
            + f32_(g.place_speed.1) * (vy - cvy)
            + side_sign * f32_(g.step_width_m);
        if let Some(min) = g.min_step_width_m {
            let (_, stance_y) = frame.local(body.feet[stance / 6] - com);
            let out_by = side_sign * (land_y - stance_y);
            land_y = stance_y + side_sign * out_by.max(f32_(min.get()));
        }
        let k = (share / f32_(g.place_share)).min(1.0);
        let ease = k * k * (3.0 - 2.0 * k);
        let x = self.lift_off.0 + (land_x - self.lift_off.0) * ease;
        let y = self.lift_off.1 + (land_y - self.lift_off.1) * ease;
        let ground = body.feet[stance / 6].z;
        let lift = f32_(g.lift_m) * (std::f32::consts::PI * share).sin();
        let mut target = com + frame.world(x, y);
        target.z = ground + lift;
        let hip = body.pos + body.rot * self.hip[swing / 6];
        let v = body.rot.inverse() * (target - hip);
        let (hp, hr, kn) = leg_ik(v, self.thigh, self.shank);
        for (j, want) in [(p, hp), (r, hr), (leg::KNEE, kn)] {
            let j = swing + j;
            self.pd(out, body, j, want + residual[j], g.swing);
            held[j] = true;
        }

        // Stance knee: held stiffer than its drive (a PD torque through it).
        let j = stance + leg::KNEE;
        let knee = out[j] + residual[j];
        self.pd(out, body, j, knee, g.stance_knee);
        held[j] = true;

        // Stance hip: a torque holding the base upright (pitch and roll).
        self.torque_only(out, body, stance + p, kt * pitch + dt_ * wy);
        self.torque_only(out, body, stance + r, kt * roll + dt_ * wx);

        // Heading: the reference turns at the commanded rate; the stance hip yaws the pelvis
        // onto it (a torque), the swing foot lands pointing where the reference will be.
        let yaw_ref = self.yaw_ref.get_or_insert(yaw);
        *yaw_ref += cyaw * self.dt;
        // No wind-up: the reference stays within reach of the body.
        let lag = f32_(g.yaw_lag_max);
        *yaw_ref = yaw + wrap_angle_f32(*yaw_ref - yaw).clamp(-lag, lag);
        let yaw_err = wrap_angle_f32(yaw - *yaw_ref);
        let lead = wrap_angle_f32(*yaw_ref + cyaw * step_t / 2.0 - yaw).clamp(-0.6, 0.6);
        out[swing + leg::HIP_YAW] += lead;
        let wz = body.angvel.z;
        self.torque_only(
            out,
            body,
            stance + leg::HIP_YAW,
            f32_(g.yaw.0) * yaw_err + f32_(g.yaw.1) * (wz - cyaw),
        );

        // Swing foot level with the ground.
        out[swing + ap] = -(hp + kn) - pitch;
        out[swing + ar] = -hr - roll;
        // Stance ankle: a pitch torque on the speed error, no roll torque.
        let (sx, _) = frame.local(com - (body.feet[stance / 6] + sole));
        self.torque_only(out, body, stance + ar, 0.0);
        self.torque_only(
            out,
            body,
            stance + ap,
            f32_(g.stance_ankle.0) * (sx - f32_(g.com_ahead_m))
                + f32_(g.stance_ankle.1) * (vx - cvx),
        );
    }

    /// Adds a torque `tau` (N·m, on the child link about the joint axis) to joint `j`'s drive by
    /// moving its target by tau / Kp.
    fn torque(&self, out: &mut [f32; LEG_JOINTS], j: usize, tau: f32) {
        if self.kp[j] > 0.0 {
            out[j] += tau / self.kp[j];
        }
    }

    /// Joint `j`'s drive gives the torque `tau` alone: its target is the measured angle moved by
    /// tau / Kp, so the drive's own spring adds nothing.
    fn torque_only(&self, out: &mut [f32; LEG_JOINTS], body: &Body<'_>, j: usize, tau: f32) {
        out[j] = body.q[j];
        self.torque(out, j, tau);
    }

    /// Joint `j` held at `want` by the PD gains `(kp, kd)` (N·m per rad, N·m per rad/s) through
    /// its drive, stiffer than the drive's own.
    fn pd(
        &self,
        out: &mut [f32; LEG_JOINTS],
        body: &Body<'_>,
        j: usize,
        want: f32,
        gains: (f64, f64),
    ) {
        let tau = gains.0 as f32 * (want - body.q[j]) - gains.1 as f32 * body.qd[j];
        self.torque_only(out, body, j, tau);
    }
}
