//! Building the world: the Bevy app, one rapier context per environment, each environment's
//! entities (the robot, the ball, the goal and the boards) and their rapier handles.

use std::f32::consts::PI;

use bevy::app::App;
use bevy::math::{DQuat, DVec3, Quat, Vec3};
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use bevy_rapier3d::rapier::dynamics::{ImpulseJointHandle, MultibodyJointHandle};

use super::{
    EnvHandles, GoalGeometry, JointModel, Placement, SimParams, WallGeometry, dquat, dvec,
};
use crate::robot::{Body, Geometry, Iso, Robot};

/// The entities of one environment, before rapier has made its bodies.
pub(super) struct Spawned {
    bodies: Vec<Entity>,
    joints: Vec<Entity>,
    feet: [Entity; 2],
    ball: Entity,
}

/// A headless app with rapier, stepped by hand in fixed steps of `params.dt`.
pub(super) fn app(params: &SimParams) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin));
    app.insert_resource(RapierContextInitialization::NoAutomaticRapierContext);
    app.insert_resource(TimestepMode::Fixed {
        dt: params.dt,
        substeps: params.substeps,
    });
    app.add_plugins(RapierPhysicsPlugin::<NoUserData>::default());
    app.finish();
    app.cleanup();
    app
}

/// One rapier world per environment, each at the origin with its own ground: environments
/// cannot touch, and the same inputs give bit-identical results in every slot (offset worlds
/// would lose f32 precision with the offset).
pub(super) fn contexts(app: &mut App, params: &SimParams, n: usize) -> Vec<Entity> {
    let integration = bevy_rapier3d::rapier::dynamics::IntegrationParameters {
        num_solver_iterations: params.solver_iterations,
        ..Default::default()
    };
    (0..n)
        .map(|_| {
            let mut simulation = RapierContextSimulation::default();
            simulation.integration_parameters = integration;
            // Only the ball (`Ccd::enabled()`) is swept against tunnelling. Rapier's default
            // also sweeps every robot link moving faster than half its thinnest extent per step
            // against the fixed colliders: 6 % of a step's instructions, for links that the
            // contacts already keep out of the ground at a humanoid's speeds.
            simulation.ccd_solver.set_auto_ccd(false);
            let ctx = app
                .world_mut()
                .spawn((
                    simulation,
                    RapierConfiguration {
                        gravity: Vec3::new(0.0, 0.0, params.gravity_z),
                        ..RapierConfiguration::new(1.0)
                    },
                ))
                .id();
            app.world_mut().spawn((
                RapierContextEntityLink(ctx),
                RigidBody::Fixed,
                Collider::halfspace(Vec3::Z).expect("unit normal"),
                Friction::coefficient(params.ground_friction),
                Transform::IDENTITY,
            ));
            ctx
        })
        .collect()
}

/// Spawns one environment into the rapier world `ctx`: the robot at its start, the ball, the
/// goal and the boards.
pub(super) fn spawn_env(
    app: &mut App,
    robot: &Robot,
    placement: &Placement,
    goal: &GoalGeometry,
    p: &SimParams,
    ctx: Entity,
) -> Spawned {
    let link = RapierContextEntityLink(ctx);
    let world = app.world_mut();
    let (entities, joint_entities) = spawn_robot(world, robot, placement, p, link);
    let feet = placement.feet.map(|b| entities[b]);

    // Ball.
    let ball = world
        .spawn((
            RigidBody::Dynamic,
            Transform::from_translation(Vec3::new(0.0, 0.0, p.ball.radius_m)),
            Collider::ball(p.ball.radius_m),
            ColliderMassProperties::Mass(p.ball.mass_kg),
            Friction::coefficient(p.ball.friction),
            Restitution::coefficient(p.ball.restitution),
            Damping {
                linear_damping: p.ball.linear_damping,
                angular_damping: p.ball.angular_damping,
            },
            Ccd::enabled(),
            Sleeping::disabled(),
            link,
        ))
        .id();

    // Goal: two posts, the bar, the back, side and top nets; boards around the field.
    for (pos, r, c) in goal_parts(goal, p) {
        spawn_fixed(world, link, pos, r, c, p.goal_restitution);
    }
    if let Some(w) = p.walls {
        for (pos, r, c) in boards(&w) {
            spawn_fixed(world, link, pos, r, c, w.restitution);
        }
    }
    Spawned {
        bodies: entities,
        joints: joint_entities,
        feet,
        ball,
    }
}

/// The robot's bodies at the nominal pose, base above the start point, each joined to its
/// parent: every body's entity and every actuated joint's (engine order).
fn spawn_robot(
    world: &mut World,
    robot: &Robot,
    placement: &Placement,
    p: &SimParams,
    link: RapierContextEntityLink,
) -> (Vec<Entity>, Vec<Entity>) {
    let model = &robot.model;
    let (start, poses) = (placement.start, &placement.poses);
    let mut entities: Vec<Entity> = Vec::with_capacity(model.bodies.len());
    let mut joint_entities = vec![Entity::PLACEHOLDER; model.actuated.len()];
    for (b, body) in model.bodies.iter().enumerate() {
        let pose = start * poses[b];
        let shapes = colliders(body);
        let inertia = mass_properties(body, 1.0, 0.0);
        let mut e = world.spawn((
            RigidBody::Dynamic,
            Transform::from_translation(dvec(pose.pos)).with_rotation(dquat(pose.rot)),
            AdditionalMassProperties::MassProperties(MassProperties::from_rapier(inertia)),
            Sleeping::disabled(),
            link,
        ));
        if !shapes.is_empty() {
            e.insert((
                Collider::compound(shapes),
                ColliderMassProperties::Density(0.0),
                Friction::coefficient(p.foot_friction),
            ));
        }
        if let (Some(parent), Some(j)) = (body.parent, body.joint) {
            let generic = TypedJoint::GenericJoint(joint_to_parent(robot, body, j, p));
            match p.joint_model {
                JointModel::Multibody => {
                    e.insert(MultibodyJoint::new(entities[parent], generic));
                }
                JointModel::Impulse => {
                    e.insert(ImpulseJoint::new(entities[parent], generic));
                }
            }
            let k = model
                .actuated
                .iter()
                .position(|&a| a == j)
                .expect("non-fixed joints are actuated");
            joint_entities[k] = e.id();
        }
        entities.push(e.id());
    }
    (entities, joint_entities)
}

/// `body`'s mass properties (its colliders have none) with its mass and inertia scaled by
/// `scale` and `payload_kg` added at its centre of mass.
pub(super) fn mass_properties(
    body: &Body,
    scale: f32,
    payload_kg: f32,
) -> bevy_rapier3d::rapier::dynamics::MassProperties {
    let inertia = body.inertia.as_mat3() * scale;
    bevy_rapier3d::rapier::dynamics::MassProperties::with_inertia_matrix(
        dvec(body.com),
        body.mass as f32 * scale + payload_kg,
        inertia,
    )
}

/// The collision shapes of `body`, in its frame (a convex hull rapier cannot build is left out).
fn colliders(body: &Body) -> Vec<(Vec3, Quat, Collider)> {
    body.shapes
        .iter()
        .filter_map(|s| {
            let c = match &s.geometry {
                Geometry::Cuboid(h) => Collider::cuboid(h.x as f32, h.y as f32, h.z as f32),
                Geometry::Sphere(r) => Collider::ball(*r as f32),
                Geometry::Cylinder(r, h) => Collider::cylinder(*h as f32, *r as f32),
                Geometry::Capsule(r, h) => Collider::capsule_z(*h as f32, *r as f32),
                Geometry::ConvexHull(pts) => {
                    Collider::convex_hull(&pts.iter().map(|v| v.as_vec3()).collect::<Vec<_>>())?
                }
            };
            // URDF cylinders lie along z; rapier's along y.
            let fix = if matches!(s.geometry, Geometry::Cylinder(..)) {
                DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)
            } else {
                DQuat::IDENTITY
            };
            Some((dvec(s.pose.pos), dquat(s.pose.rot * fix), c))
        })
        .collect()
}

/// The joint that holds `body` to its parent: URDF joint `j` as a rapier revolute joint about
/// the joint's axis, within its limits, the two links not colliding; with the impulse model,
/// its PD drive as a force-based motor.
fn joint_to_parent(robot: &Robot, body: &Body, j: usize, p: &SimParams) -> GenericJoint {
    let model = &robot.model;
    let joint = &model.joints[j];
    let to_axis = DQuat::from_rotation_arc(DVec3::X, joint.axis);
    let frame1 = body.joint_in_parent * Iso::rotation(to_axis);
    let mut generic = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_anchor1(dvec(frame1.pos))
        .local_basis1(dquat(frame1.rot))
        .local_anchor2(Vec3::ZERO)
        .local_basis2(dquat(to_axis))
        .build();
    // Links joined by a joint do not collide with each other (the thigh and shank
    // shapes overlap at the knee).
    generic.set_contacts_enabled(false);
    if joint.limits.0.is_finite() {
        generic.set_limits(
            JointAxis::AngX,
            [joint.limits.0 as f32, joint.limits.1 as f32],
        );
    }
    if p.joint_model == JointModel::Impulse {
        let k = model
            .actuated
            .iter()
            .position(|&a| a == j)
            .expect("actuated");
        generic.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
        generic.set_motor_position(
            JointAxis::AngX,
            robot.nominal[k] as f32,
            robot.kp[k] as f32,
            robot.kd[k] as f32,
        );
        generic.set_motor_max_force(JointAxis::AngX, joint.effort as f32);
    }
    generic
}

/// The goal's colliders, in the environment frame: the two posts and the side nets, then the
/// bar, the back net and the top net.
fn goal_parts(goal: &GoalGeometry, p: &SimParams) -> Vec<(Vec3, Quat, Collider)> {
    let post_r = p.post_radius_m;
    let into = Vec2::from_angle(goal.facing_rad + PI);
    let side = Vec2::new(-into.y, into.x);
    let centre = goal.centre.truncate();
    let rot = Quat::from_rotation_z(goal.facing_rad + PI);
    let at = |along: f32, across: f32, z: f32| {
        let xy = centre + into * along + side * across;
        Vec3::new(xy.x, xy.y, z)
    };
    let (hw, h, d, t) = (goal.width / 2.0, goal.height, goal.depth, p.net_thickness_m);
    let mut parts: Vec<(Vec3, Quat, Collider)> = Vec::new();
    for s in [-1.0, 1.0] {
        parts.push((
            at(0.0, s * (hw + post_r), h / 2.0),
            Quat::from_rotation_x(PI / 2.0),
            Collider::cylinder(h / 2.0, post_r),
        ));
        parts.push((
            at(d / 2.0, s * (hw + post_r + t), h / 2.0),
            rot,
            Collider::cuboid(d / 2.0, t, h / 2.0),
        ));
    }
    parts.push((
        at(0.0, 0.0, h + post_r),
        rot,
        Collider::cylinder(hw + 2.0 * post_r, post_r),
    ));
    parts.push((
        at(d + t, 0.0, h / 2.0),
        rot,
        Collider::cuboid(t, hw + post_r, h / 2.0),
    ));
    parts.push((
        at(d / 2.0, 0.0, h + t),
        rot,
        Collider::cuboid(d / 2.0, hw + post_r, t),
    ));
    parts
}

/// Boards 0.1 m thick, their inner faces on the walls' rectangle, overlapping at the corners:
/// the two at the ends of x, then the two at the ends of y.
fn boards(w: &WallGeometry) -> Vec<(Vec3, Quat, Collider)> {
    let t = 0.05;
    let (hx, hy) = (
        (w.x.1 - w.x.0) / 2.0 + 2.0 * t,
        (w.y.1 - w.y.0) / 2.0 + 2.0 * t,
    );
    let (cx, cy, z) = ((w.x.0 + w.x.1) / 2.0, (w.y.0 + w.y.1) / 2.0, w.height / 2.0);
    let mut boards = Vec::with_capacity(4);
    for x in [w.x.0 - t, w.x.1 + t] {
        let c = Collider::cuboid(t, hy, w.height / 2.0);
        boards.push((Vec3::new(x, cy, z), Quat::IDENTITY, c));
    }
    for y in [w.y.0 - t, w.y.1 + t] {
        let c = Collider::cuboid(hx, t, w.height / 2.0);
        boards.push((Vec3::new(cx, y, z), Quat::IDENTITY, c));
    }
    boards
}

/// A fixed body with collider `c` at `pos`, turned by `r`, in the world `link` names.
fn spawn_fixed(
    world: &mut World,
    link: RapierContextEntityLink,
    pos: Vec3,
    r: Quat,
    c: Collider,
    restitution: f32,
) {
    world.spawn((
        RigidBody::Fixed,
        Transform::from_translation(pos).with_rotation(r),
        c,
        Restitution::coefficient(restitution),
        link,
    ));
}

/// The rapier handles of environment `s`'s entities in its world `ctx`, once the app has made
/// its bodies, colliders and joints.
pub(super) fn handles(world: &World, s: &Spawned, ctx: Entity, params: &SimParams) -> EnvHandles {
    let bodies = world.get::<RapierRigidBodySet>(ctx).expect("body set");
    let colliders = world
        .get::<RapierContextColliders>(ctx)
        .expect("collider set");
    let joints = world.get::<RapierContextJoints>(ctx).expect("joint set");
    let multibody = params.joint_model == JointModel::Multibody;
    let joint_handles: Vec<MultibodyJointHandle> = if multibody {
        s.joints
            .iter()
            .map(|e| joints.entity2multibody_joint()[e])
            .collect()
    } else {
        Vec::new()
    };
    let impulse: Vec<ImpulseJointHandle> = if multibody {
        Vec::new()
    } else {
        s.joints
            .iter()
            .map(|e| joints.entity2impulse_joint()[e])
            .collect()
    };
    EnvHandles {
        context: ctx,
        bodies: s.bodies.iter().map(|e| bodies.entity2body()[e]).collect(),
        links: joint_handles
            .iter()
            .map(|h| joints.multibody_joints.get(*h).expect("link").1)
            .collect(),
        joints: joint_handles,
        impulse,
        feet: [
            colliders.entity2collider()[&s.feet[0]],
            colliders.entity2collider()[&s.feet[1]],
        ],
        ball: bodies.entity2body()[&s.ball],
        ball_collider: colliders.entity2collider()[&s.ball],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimWorld;

    fn goal() -> GoalGeometry {
        GoalGeometry {
            centre: Vec3::new(7.0, 0.0, 0.0),
            facing_rad: PI,
            width: 2.6,
            height: 1.2,
            depth: 0.6,
        }
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn the_posts_bound_the_mouth_and_the_nets_stand_behind_the_line() {
        let (g, p) = (goal(), SimParams::default());
        let parts = goal_parts(&g, &p);
        assert_eq!(parts.len(), 7);
        // A goal at +x facing -x: the posts on the line, their inner faces `width` apart.
        let posts: Vec<Vec3> = [0, 2].map(|i| parts[i].0).to_vec();
        for post in &posts {
            assert!(close(post.x, 7.0), "{post}");
            let r = parts[0].2.as_cylinder().expect("a post").radius();
            assert!(close(post.y.abs() - r, g.width / 2.0), "{post}");
        }
        assert!(posts[0].y < 0.0 && posts[1].y > 0.0);
        // The back net's inner face lies `depth` behind the line, the bar's underside at
        // `height`.
        let (back, back_c) = (parts[5].0, &parts[5].2);
        let half = back_c.as_cuboid().expect("the back net").half_extents();
        assert!(close(back.x - half.x, 7.0 + g.depth), "{back} {half}");
        let (bar, bar_c) = (parts[4].0, &parts[4].2);
        let r = bar_c.as_cylinder().expect("the bar").radius();
        assert!(close(bar.z - r, g.height), "{bar}");
    }

    #[test]
    fn the_boards_inner_faces_lie_on_the_walls_rectangle_and_close_the_corners() {
        let w = WallGeometry {
            x: (-6.0, 8.0),
            y: (-4.5, 4.0),
            height: 0.3,
            restitution: 0.5,
        };
        let b = boards(&w);
        assert_eq!(b.len(), 4);
        let half = |i: usize| b[i].2.as_cuboid().expect("a board").half_extents();
        assert!(close(b[0].0.x + half(0).x, w.x.0) && close(b[1].0.x - half(1).x, w.x.1));
        assert!(close(b[2].0.y + half(2).y, w.y.0) && close(b[3].0.y - half(3).y, w.y.1));
        // Each board reaches the others' outer faces, and stands on the ground.
        let reaches = |a: f32, b: f32| a <= b + 1e-5;
        for i in 0..2 {
            assert!(reaches(b[i].0.y - half(i).y, b[2].0.y - half(2).y));
            assert!(reaches(b[3].0.y + half(3).y, b[i].0.y + half(i).y));
            assert!(reaches(b[2 + i].0.x - half(2 + i).x, b[0].0.x - half(0).x));
            assert!(reaches(b[1].0.x + half(1).x, b[2 + i].0.x + half(2 + i).x));
        }
        assert!(b.iter().all(|(p, _, c)| {
            let h = c.as_cuboid().expect("a board").half_extents();
            close(p.z - h.z, 0.0) && close(p.z + h.z, w.height)
        }));
    }

    #[test]
    fn every_environment_is_its_own_world_with_the_same_handles_for_either_joint_model() {
        let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).unwrap();
        for model in [JointModel::Multibody, JointModel::Impulse] {
            let params = SimParams {
                joint_model: model,
                ..SimParams::default()
            };
            let w = SimWorld::new(&robot, goal(), params, 2);
            let (a, b) = (&w.envs[0], &w.envs[1]);
            assert_ne!(a.context, b.context);
            assert_eq!(a.bodies, b.bodies);
            assert_eq!(a.bodies.len(), robot.model.bodies.len());
            assert_eq!((a.ball, a.feet), (b.ball, b.feet));
            let joints = robot.model.actuated.len();
            let (multibody, impulse) = match model {
                JointModel::Multibody => (joints, 0),
                JointModel::Impulse => (0, joints),
            };
            assert_eq!((a.joints.len(), a.links.len()), (multibody, multibody));
            assert_eq!(a.impulse.len(), impulse);
            assert_eq!(a.links, b.links);
        }
    }
}
