//! The simulated field: N independent environments (robot, ball, goal) side by side in one
//! headless Bevy app with rapier physics, stepped manually in fixed 0.01 s steps.
//!
//! The robot is one rapier multibody per environment (reduced coordinates, like Unity's
//! ArticulationBody): the pelvis is its free-floating root and each actuated joint a revolute
//! link with its limits. The joint drives are PD controllers with the physical gains of the drive
//! file, integrated implicitly by rapier's multibody joint springs (stiffness Kp about a rest
//! angle) and joint damping (Kd), with the drive file's armature; the torque is clamped at the
//! joint's effort limit by moving the spring's rest angle no further than effort / Kp from the
//! current angle. Each environment is its own rapier world (context), so environments cannot touch and the
//! same inputs give the same bits in every slot.

mod build;
mod params;

use bevy::app::App;
use bevy::math::{DQuat, DVec3, Quat, Vec3};
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use bevy_rapier3d::rapier::dynamics::{
    ImpulseJointHandle, MassMatrixAssembly, MultibodyJointHandle, RigidBodyHandle,
};
use bevy_rapier3d::rapier::geometry::ColliderHandle;

pub use params::{BallPhysics, JointModel, MassMatrix, SimParams, WallGeometry};

use crate::config::scenario::RobotOffset;
use crate::robot::{Iso, Robot};

impl RobotOffset {
    /// `start` moved.
    fn apply(self, start: Iso) -> Iso {
        Iso {
            rot: (DQuat::from_rotation_z(self.yaw) * start.rot).normalize(),
            pos: start.pos + DVec3::new(self.dx, self.dy, 0.0),
        }
    }
}

/// Goal geometry in the field frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalGeometry {
    /// Centre of the goal line.
    pub centre: Vec3,
    /// Direction the mouth opens to (into the field), radians from +x.
    pub facing_rad: f32,
    /// Width between the posts, metres.
    pub width: f32,
    /// Height under the bar, metres.
    pub height: f32,
    /// Depth of the net, metres.
    pub depth: f32,
}

impl GoalGeometry {
    /// The goal of a scenario.
    pub fn from_scenario(s: &crate::config::ScenarioSpec) -> GoalGeometry {
        let g = &s.field.goal;
        GoalGeometry {
            centre: Vec3::new(g.x_m.get() as f32, g.y_m.get() as f32, 0.0),
            facing_rad: g.facing_deg.get().to_radians() as f32,
            width: g.mouth_width_m.get() as f32,
            height: g.mouth_height_m.get() as f32,
            depth: g.depth_m.get() as f32,
        }
    }

    /// Whether a ball centred at `p` (environment frame) is a goal: past the goal line, between
    /// the posts and under the bar.
    pub fn is_goal(&self, p: Vec3) -> bool {
        let into = -Vec3::new(self.facing_rad.cos(), self.facing_rad.sin(), 0.0);
        let side = Vec3::new(-into.y, into.x, 0.0);
        let d = p - self.centre;
        let depth = d.dot(into);
        depth > 0.0
            && depth <= self.depth
            && d.dot(side).abs() < self.width / 2.0
            && p.z < self.height
    }
}

/// Handles of one environment's bodies.
#[derive(Clone, Debug)]
struct EnvHandles {
    /// The environment's rapier world.
    context: Entity,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    /// The multibody link id of each actuated joint.
    links: Vec<usize>,
    /// The impulse joint of each actuated joint (impulse model).
    impulse: Vec<ImpulseJointHandle>,
    feet: [ColliderHandle; 2],
    ball: RigidBodyHandle,
    ball_collider: ColliderHandle,
}

/// The state of every environment, read back after each step into buffers allocated once.
/// Positions are in each environment's own frame (the field frame of the scenario).
#[derive(Clone, Debug, Default)]
pub struct States {
    /// Base (root body) position, `[n][3]`.
    pub base_pos: Vec<[f32; 3]>,
    /// Base orientation quaternion `(x, y, z, w)`, `[n][4]`.
    pub base_quat: Vec<[f32; 4]>,
    /// Base linear velocity (world axes), `[n][3]`.
    pub base_linvel: Vec<[f32; 3]>,
    /// Base angular velocity (world axes), `[n][3]`.
    pub base_angvel: Vec<[f32; 3]>,
    /// Actuated joint angles, `[n][joints]`, engine order.
    pub q: Vec<f32>,
    /// Actuated joint velocities, `[n][joints]`.
    pub qd: Vec<f32>,
    /// Left and right foot positions, `[n][2][3]`.
    pub feet_pos: Vec<[[f32; 3]; 2]>,
    /// Ball position, `[n][3]`.
    pub ball_pos: Vec<[f32; 3]>,
    /// Ball linear velocity, `[n][3]`.
    pub ball_vel: Vec<[f32; 3]>,
    /// Whether the left / right foot touches the ball.
    pub foot_contact: Vec<[bool; 2]>,
    /// Whether the ball is in the goal.
    pub goal: Vec<bool>,
    /// Base height above the ground, metres.
    pub base_height: Vec<f32>,
    /// Tilt of the base (angle between its z axis and the world's), radians.
    pub tilt: Vec<f32>,
}

/// Largest distance from the field's origin, metres, of a body in a sane state.
pub const MAX_SANE_DISTANCE_M: f32 = 1e3;

/// Largest linear (m/s) or angular (rad/s) speed, of a body or a joint, in a sane state: far
/// above anything a walking or falling humanoid or a kicked ball (about 30 m/s) reaches.
pub const MAX_SANE_SPEED: f32 = 200.0;

impl States {
    /// Zeroed buffers for `n` environments of `joints` actuated joints each.
    pub(crate) fn zeroed(n: usize, joints: usize) -> States {
        States {
            base_pos: vec![[0.0; 3]; n],
            base_quat: vec![[0.0; 4]; n],
            base_linvel: vec![[0.0; 3]; n],
            base_angvel: vec![[0.0; 3]; n],
            q: vec![0.0; n * joints],
            qd: vec![0.0; n * joints],
            feet_pos: vec![[[0.0; 3]; 2]; n],
            ball_pos: vec![[0.0; 3]; n],
            ball_vel: vec![[0.0; 3]; n],
            foot_contact: vec![[false; 2]; n],
            goal: vec![false; n],
            base_height: vec![0.0; n],
            tilt: vec![0.0; n],
        }
    }

    /// Whether environment `env`'s read-back is a state the physics can be trusted in: every value
    /// finite, every body within [`MAX_SANE_DISTANCE_M`] and every speed within
    /// [`MAX_SANE_SPEED`]. Anything else is a blow-up (a solver divergence), which the task
    /// resets instead of learning from.
    pub fn is_sane(&self, env: usize, joints: usize) -> bool {
        let within = |v: &[f32], limit: f32| v.iter().all(|x| x.abs() <= limit); // false for NaN
        within(&self.base_pos[env], MAX_SANE_DISTANCE_M)
            && within(&self.ball_pos[env], MAX_SANE_DISTANCE_M)
            && self.feet_pos[env]
                .iter()
                .all(|f| within(f, MAX_SANE_DISTANCE_M))
            && within(&self.base_quat[env], 1.5)
            && within(&self.base_linvel[env], MAX_SANE_SPEED)
            && within(&self.base_angvel[env], MAX_SANE_SPEED)
            && within(&self.ball_vel[env], MAX_SANE_SPEED)
            && within(
                &self.q[env * joints..(env + 1) * joints],
                MAX_SANE_DISTANCE_M,
            )
            && within(&self.qd[env * joints..(env + 1) * joints], MAX_SANE_SPEED)
            && self.tilt[env].is_finite()
    }
}

/// N environments in one headless Bevy + rapier world.
pub struct SimWorld {
    app: App,
    envs: Vec<EnvHandles>,
    robot: Robot,
    goal: GoalGeometry,
    params: SimParams,
    targets: Vec<f32>,
    /// The state after the last step or reset.
    pub states: States,
    joints: usize,
    placement: Placement,
    /// Lower and upper limit of each actuated joint, radians.
    limits: Vec<(f32, f32)>,
    /// Largest spring deflection of each drive: effort limit / Kp (the torque clamp).
    reach: Vec<f32>,
}

/// Where a robot starts: the root pose above the start point and every body's pose at the
/// nominal angles, computed once per world.
#[derive(Clone, Debug)]
struct Placement {
    start: Iso,
    /// Body poses relative to the root at the nominal angles.
    poses: Vec<Iso>,
    /// Body indices of the left and right foot (the ankle-roll links).
    feet: [usize; 2],
}

impl Placement {
    fn new(robot: &Robot, p: &SimParams) -> Placement {
        let model = &robot.model;
        let foot = |side: &str| {
            model
                .bodies
                .iter()
                .position(|b| b.name.contains(side) && b.name.contains("ankle_roll"))
                .unwrap_or(0)
        };
        Placement {
            start: Iso::new(
                DQuat::from_rotation_z(p.robot_yaw_rad),
                DVec3::new(
                    p.robot_xy.0,
                    p.robot_xy.1,
                    robot.standing_root_height() + p.spawn_clearance_m,
                ),
            ),
            poses: model.forward_kinematics(&robot.nominal),
            feet: [foot("left"), foot("right")],
        }
    }
}

fn dvec(v: DVec3) -> Vec3 {
    v.as_vec3()
}

fn dquat(q: DQuat) -> Quat {
    q.as_quat()
}

impl SimWorld {
    /// Builds `n` environments of `robot`, a ball and the goal `goal`.
    pub fn new(robot: &Robot, goal: GoalGeometry, params: SimParams, n: usize) -> SimWorld {
        let mut app = build::app(&params);
        let contexts = build::contexts(&mut app, &params, n);
        let mut spawned = Vec::with_capacity(n);
        let placement = Placement::new(robot, &params);
        for &ctx in &contexts {
            spawned.push(build::spawn_env(
                &mut app, robot, &placement, &goal, &params, ctx,
            ));
        }
        app.update(); // creates the bodies, colliders and joints
        let envs = spawned
            .iter()
            .zip(&contexts)
            .map(|(s, &ctx)| build::handles(app.world(), s, ctx, &params))
            .collect();
        let joints = robot.model.actuated.len();
        let mut world = SimWorld {
            app,
            envs,
            robot: robot.clone(),
            goal,
            params,
            targets: robot
                .nominal
                .iter()
                .map(|&q| q as f32)
                .cycle()
                .take(n * joints)
                .collect(),
            states: States::default(),
            joints,
            placement,
            limits: robot
                .model
                .actuated
                .iter()
                .map(|&j| {
                    let (lo, hi) = robot.model.joints[j].limits;
                    (lo as f32, hi as f32)
                })
                .collect(),
            reach: robot
                .model
                .actuated
                .iter()
                .zip(&robot.kp)
                .map(|(&j, &kp)| {
                    if kp > 0.0 {
                        (robot.model.joints[j].effort / kp) as f32
                    } else {
                        0.0
                    }
                })
                .collect(),
        };
        world.configure_drives();
        world.states = States::zeroed(n, joints);
        for env in 0..n {
            world.reset(env, (0.0, 0.0), Vec3::ZERO);
        }
        world
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The robot every environment holds.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Number of actuated joints per environment.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Sets every drive's gains and armature, and the multibody's mass-matrix assembly (once,
    /// at build time).
    fn configure_drives(&mut self) {
        let robot = &self.robot;
        let assembly = match self.params.mass_matrix {
            MassMatrix::Dense => MassMatrixAssembly::Dense,
            MassMatrix::TreeSparse => MassMatrixAssembly::TreeSparse,
        };
        for env in &self.envs {
            let mut joints = self
                .app
                .world_mut()
                .get_mut::<RapierContextJoints>(env.context)
                .expect("joints");
            for (k, h) in env.joints.iter().enumerate() {
                // Impulse joints carry their motors from the spawn; only multibodies get here.
                let (mb, link) = joints.multibody_joints.get_mut(*h).expect("multibody link");
                mb.set_mass_matrix_assembly(assembly);
                let dof = mb.link(link).expect("link").assembly_id();
                mb.damping_mut()[dof] = robot.kd[k] as f32;
                mb.armature_mut()[dof] = robot.armature[k] as f32;
                mb.link_mut(link).expect("link").joint.set_spring(
                    3,
                    robot.kp[k] as f32,
                    robot.nominal[k] as f32,
                );
            }
        }
    }

    /// Sets the joint targets (radians, engine order) of environment `env`.
    pub fn set_targets(&mut self, env: usize, targets: &[f32]) {
        let n = self.joints;
        for ((t, &v), &(lo, hi)) in self.targets[env * n..(env + 1) * n]
            .iter_mut()
            .zip(targets)
            .zip(&self.limits)
        {
            *t = v.clamp(lo, hi);
        }
    }

    /// Places environment `env` at its start: robot at the nominal pose with zero velocity, the
    /// ball at `ball` (x, y on the ground) with velocity `ball_vel`, targets at the nominal pose.
    pub fn reset(&mut self, env: usize, ball: (f32, f32), ball_vel: Vec3) {
        self.reset_moved(env, ball, ball_vel, RobotOffset::ZERO);
    }

    /// As [`SimWorld::reset`], with the robot's start moved by `offset` on the ground.
    pub fn reset_moved(
        &mut self,
        env: usize,
        ball: (f32, f32),
        ball_vel: Vec3,
        offset: RobotOffset,
    ) {
        let n = self.joints;
        for k in 0..n {
            self.targets[env * n + k] = self.robot.nominal[k] as f32;
        }
        let robot = &self.robot;
        let start = offset.apply(self.placement.start);
        let h = &self.envs[env];
        let mut query = self
            .app
            .world_mut()
            .query::<(&mut RapierRigidBodySet, &mut RapierContextJoints)>();
        let (mut bodies, mut joints) = query
            .get_mut(self.app.world_mut(), h.context)
            .expect("context");
        let bodies = &mut bodies.bodies;
        let root = bodies.get_mut(h.bodies[0]).expect("root body");
        root.set_position(
            bevy_rapier3d::rapier::math::Pose::from_parts(dvec(start.pos), dquat(start.rot)),
            true,
        );
        if !h.impulse.is_empty() {
            for (handle, pose) in h.bodies.iter().zip(&self.placement.poses) {
                let pose = start * *pose;
                bodies.get_mut(*handle).expect("body").set_position(
                    bevy_rapier3d::rapier::math::Pose::from_parts(dvec(pose.pos), dquat(pose.rot)),
                    true,
                );
            }
        }
        if let Some(first) = h.joints.first() {
            let (mb, _) = joints.multibody_joints.get_mut(*first).expect("multibody");
            for (k, &link) in h.links.iter().enumerate() {
                let link = mb.link_mut(link).expect("link");
                // Back to 0 (q + -q is exactly 0), then to the nominal angle exactly: a reset
                // leaves no trace of the previous episode's angle.
                let q = link.joint.coords()[3];
                link.joint.apply_displacement(&[-q]);
                link.joint.apply_displacement(&[robot.nominal[k] as f32]);
                link.joint
                    .set_spring(3, robot.kp[k] as f32, robot.nominal[k] as f32);
            }
            mb.generalized_velocity_mut().fill(0.0);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, false);
        }
        for handle in &h.bodies {
            let rb = bodies.get_mut(*handle).expect("body");
            rb.set_linvel(Vec3::ZERO, true);
            rb.set_angvel(Vec3::ZERO, true);
        }
        let ball_rb = bodies.get_mut(h.ball).expect("ball");
        ball_rb.set_translation(Vec3::new(ball.0, ball.1, self.params.ball.radius_m), true);
        ball_rb.set_rotation(Quat::IDENTITY, true);
        ball_rb.set_linvel(ball_vel, true);
        ball_rb.set_angvel(Vec3::ZERO, true);
        self.read_env(env);
    }

    /// Sets the ball's velocity in environment `env` (a disturbance; a test gives an absurd one
    /// to force a blow-up).
    pub fn set_ball_velocity(&mut self, env: usize, velocity: Vec3) {
        let ball = self.envs[env].ball;
        self.context_mut::<RapierRigidBodySet>(env)
            .bodies
            .get_mut(ball)
            .expect("ball")
            .set_linvel(velocity, true);
        self.read_env(env);
    }

    /// A push: every body of environment `env`'s robot gains the velocity `dv` (m/s, field
    /// frame), as from an impulse through the centre of mass (no spin). With multibody joints
    /// the root's generalized velocity carries it to the whole tree.
    pub fn push_robot(&mut self, env: usize, dv: Vec3) {
        let h = &self.envs[env];
        let mut query = self
            .app
            .world_mut()
            .query::<(&mut RapierRigidBodySet, &mut RapierContextJoints)>();
        let (mut bodies, mut joints) = query
            .get_mut(self.app.world_mut(), h.context)
            .expect("context");
        if let Some(first) = h.joints.first() {
            let (mb, _) = joints.multibody_joints.get_mut(*first).expect("multibody");
            let mut v = mb.generalized_velocity_mut();
            for k in 0..3 {
                v[k] += dv[k];
            }
        }
        for handle in &h.bodies {
            let rb = bodies.bodies.get_mut(*handle).expect("body");
            let v = rb.linvel();
            rb.set_linvel(v + dv, true);
        }
        self.read_env(env);
    }

    /// Makes `friction` the coefficient of every contact of environment `env`'s feet with the
    /// ground: the feet take it, combined by product with the ground's 1.0 (by default a foot's
    /// 0.8 and the ground's 1.0 combine by their average, 0.9).
    pub fn set_foot_friction(&mut self, env: usize, friction: f32) {
        debug_assert_eq!(
            self.params.ground_friction, 1.0,
            "the product is the foot's"
        );
        let feet = self.envs[env].feet;
        let mut colliders = self.context_mut::<RapierContextColliders>(env);
        for foot in feet {
            let foot = colliders.colliders.get_mut(foot).expect("foot collider");
            foot.set_friction(friction);
            foot.set_friction_combine_rule(
                bevy_rapier3d::rapier::dynamics::CoefficientCombineRule::Multiply,
            );
        }
    }

    /// Scales each body's mass and inertia in environment `env` by `scales` (one per body of the
    /// robot's model, in its order) from the model's own, and puts `payload_kg` on the base at
    /// its centre of mass; the physics takes them at the next step.
    pub fn set_masses(&mut self, env: usize, scales: &[f32], payload_kg: f32) {
        let model = &self.robot.model;
        assert_eq!(scales.len(), model.bodies.len(), "one scale per body");
        let masses: Vec<_> = scales
            .iter()
            .enumerate()
            .map(|(b, &scale)| {
                let payload = if b == 0 { payload_kg } else { 0.0 };
                build::mass_properties(&model.bodies[b], scale, payload)
            })
            .collect();
        let handles = self.envs[env].bodies.clone();
        let mut bodies = self.context_mut::<RapierRigidBodySet>(env);
        for (handle, m) in handles.iter().zip(masses) {
            bodies
                .bodies
                .get_mut(*handle)
                .expect("body")
                .set_additional_mass_properties(m, true);
        }
    }

    /// The component `C` of environment `env`'s rapier world.
    fn context_mut<C>(&mut self, env: usize) -> Mut<'_, C>
    where
        C: Component<Mutability = bevy::ecs::component::Mutable>,
    {
        let context = self.envs[env].context;
        self.app
            .world_mut()
            .get_mut::<C>(context)
            .expect("every environment's world has rapier's components")
    }

    /// The robot's total mass in environment `env` as the physics has it, kg.
    pub fn robot_mass(&self, env: usize) -> f32 {
        let h = &self.envs[env];
        let bodies = self
            .app
            .world()
            .get::<RapierRigidBodySet>(h.context)
            .expect("bodies");
        h.bodies
            .iter()
            .map(|b| bodies.bodies.get(*b).expect("body").mass())
            .sum()
    }

    /// Compares environment `env`'s multibody dynamics at its current state with the dense
    /// reference the patched rapier keeps (`vendor/rapier3d`, see `vendor/README.md`): the mass
    /// matrices, the joint-space accelerations of one velocity update and an `M⁻¹` solve, as
    /// relative errors. `None` with impulse joints (no multibody). For tests; it allocates.
    pub fn dense_reference_check(
        &mut self,
        env: usize,
    ) -> Option<bevy_rapier3d::rapier::dynamics::DenseReferenceCheck> {
        let h = &self.envs[env];
        let first = *h.joints.first()?;
        let mut query = self
            .app
            .world_mut()
            .query::<(&RapierRigidBodySet, &mut RapierContextJoints)>();
        let (bodies, mut joints) = query
            .get_mut(self.app.world_mut(), h.context)
            .expect("context");
        let (mb, _) = joints.multibody_joints.get_mut(first).expect("multibody");
        Some(mb.dense_reference_check(self.params.dt, &bodies.bodies))
    }

    /// Advances every environment by one physics step (`dt`).
    pub fn step(&mut self) {
        self.apply_targets();
        self.step_contexts();
        self.read_states();
    }

    /// Steps every environment's rapier world by `dt` in `substeps`, as bevy_rapier's fixed
    /// step does, without the rest of the Bevy schedule: after the build nothing changes through
    /// Bevy components (resets, targets and pushes go to rapier's sets), and nothing reads the
    /// transforms its write-back and propagation would keep (the state is read from rapier's
    /// sets), so the results are the same bits for about 6 % less work per step.
    fn step_contexts(&mut self) {
        let mut query = self.app.world_mut().query::<(
            &mut RapierContextSimulation,
            &mut RapierContextColliders,
            &mut RapierContextJoints,
            &mut RapierRigidBodySet,
            &RapierConfiguration,
        )>();
        let substeps = self.params.substeps;
        for h in &self.envs {
            let (mut sim, mut colliders, mut joints, mut bodies, config) = query
                .get_mut(self.app.world_mut(), h.context)
                .expect("context");
            let (sim, joints) = (&mut *sim, &mut *joints);
            sim.integration_parameters.dt = self.params.dt;
            let mut substep = sim.integration_parameters;
            substep.dt = self.params.dt / substeps as f32;
            for _ in 0..substeps {
                sim.pipeline.step(
                    config.gravity,
                    &substep,
                    &mut sim.islands,
                    &mut sim.broad_phase,
                    &mut sim.narrow_phase,
                    &mut bodies.bodies,
                    &mut colliders.colliders,
                    &mut joints.impulse_joints,
                    &mut joints.multibody_joints,
                    &mut sim.ccd_solver,
                    &(),
                    &(),
                );
            }
        }
    }

    /// Moves each drive's spring rest angle to its target, no further than effort / Kp from the
    /// current angle (the torque clamp at the effort limit).
    fn apply_targets(&mut self) {
        let n = self.joints;
        let robot = &self.robot;
        for (env, h) in self.envs.iter().enumerate() {
            let mut joints = self
                .app
                .world_mut()
                .get_mut::<RapierContextJoints>(h.context)
                .expect("joints");
            for (k, jh) in h.impulse.iter().enumerate() {
                let joint = joints
                    .impulse_joints
                    .get_mut(*jh, false)
                    .expect("impulse joint");
                joint.data.set_motor_position(
                    JointAxis::AngX,
                    self.targets[env * n + k],
                    robot.kp[k] as f32,
                    robot.kd[k] as f32,
                );
            }
            for (k, jh) in h.joints.iter().enumerate() {
                let (mb, link) = joints
                    .multibody_joints
                    .get_mut(*jh)
                    .expect("multibody link");
                let l = mb.link_mut(link).expect("link");
                let q = l.joint.coords()[3];
                let (kp, reach) = (robot.kp[k] as f32, self.reach[k]);
                let target = self.targets[env * n + k];
                l.joint
                    .set_spring(3, kp, q + (target - q).clamp(-reach, reach));
            }
        }
    }

    /// Reads every environment's state into [`SimWorld::states`] (done by every step; public so
    /// that its cost can be measured alone).
    pub fn read_states(&mut self) {
        for env in 0..self.envs.len() {
            self.read_env(env);
        }
    }

    /// Reads environment `env`'s state into [`SimWorld::states`].
    fn read_env(&mut self, env: usize) {
        let world = self.app.world();
        let s = &mut self.states;
        let n = self.joints;
        let h = &self.envs[env];
        let bodies = &world
            .get::<RapierRigidBodySet>(h.context)
            .expect("bodies")
            .bodies;
        let joints = world.get::<RapierContextJoints>(h.context).expect("joints");
        let sim = world
            .get::<RapierContextSimulation>(h.context)
            .expect("simulation");
        let base = &bodies[h.bodies[0]];
        let p = base.translation();
        let r = *base.rotation();
        s.base_pos[env] = p.to_array();
        s.base_quat[env] = [r.x, r.y, r.z, r.w];
        s.base_linvel[env] = base.linvel().to_array();
        s.base_angvel[env] = base.angvel().to_array();
        s.base_height[env] = p.z;
        s.tilt[env] = (r * Vec3::Z).z.clamp(-1.0, 1.0).acos();
        for (k, jh) in h.joints.iter().enumerate() {
            let (mb, link) = joints.multibody_joints.get(*jh).expect("multibody link");
            let l = mb.link(link).expect("link");
            s.q[env * n + k] = l.joint.coords()[3];
            s.qd[env * n + k] = mb.joint_velocity(l)[0];
        }
        for (k, jh) in h.impulse.iter().enumerate() {
            let joint = joints.impulse_joints.get(*jh).expect("impulse joint");
            let (b1, b2) = (&bodies[joint.body1()], &bodies[joint.body2()]);
            let f1 = *b1.rotation() * joint.data.local_frame1.rotation;
            let f2 = *b2.rotation() * joint.data.local_frame2.rotation;
            let rel = f1.inverse() * f2;
            s.q[env * n + k] = 2.0 * rel.x.atan2(rel.w);
            s.qd[env * n + k] = (b2.angvel() - b1.angvel()).dot(f1 * Vec3::X);
        }
        for (f, &c) in h.feet.iter().enumerate() {
            let foot = &bodies[h.bodies[self.placement.feet[f]]];
            s.feet_pos[env][f] = foot.translation().to_array();
            s.foot_contact[env][f] = sim
                .narrow_phase
                .contact_pair(c, h.ball_collider)
                .is_some_and(|pair| pair.has_any_active_contact());
        }
        let ball = &bodies[h.ball];
        let bp = ball.translation();
        s.ball_pos[env] = bp.to_array();
        s.ball_vel[env] = ball.linvel().to_array();
        s.goal[env] = self.goal.is_goal(bp);
    }
}
