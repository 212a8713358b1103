//! Robots from URDF files: links, joints, inertials and collision shapes, with fixed joints
//! merged so that each rigid body of the simulation is one moving part.
//!
//! [`RobotModel::load`] reads a URDF (urdf-rs), checks it (one root, a tree, known joint kinds,
//! finite numbers, limits, mass), resolves collision meshes (STL or OBJ, kept as convex-hull
//! points) and merges every link hanging on a fixed joint into its moving parent: masses add,
//! centres of mass average and inertias combine by the parallel-axis theorem. The actuated joints
//! (revolute and continuous) keep the order they have in the file: that order is the engine's
//! joint order (actions, observations, targets).

mod config;
mod mesh;
mod pose;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use bevy::math::{DMat3, DQuat, DVec3};

pub use config::{JointDrive, Robot, RobotFile};
pub use pose::Iso;

/// Why a URDF could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct RobotError {
    /// The URDF file.
    pub path: PathBuf,
    /// What is wrong, naming the link or joint.
    pub message: String,
}

/// A joint kind the engine simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// A hinge with position limits.
    Revolute,
    /// A hinge without limits.
    Continuous,
    /// Welded: the child is merged into the parent body.
    Fixed,
}

/// One URDF joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Child frame in the parent link frame at angle 0.
    pub origin: Iso,
    /// Unit rotation axis in the child (joint) frame.
    pub axis: DVec3,
    /// Lower and upper position limits, radians (infinite for continuous and fixed joints).
    pub limits: (f64, f64),
    /// Effort limit, N·m.
    pub effort: f64,
    /// Velocity limit, rad/s.
    pub velocity: f64,
}

/// One URDF link.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// The body it belongs to after merging fixed joints.
    pub body: usize,
    /// The link frame in its body's frame.
    pub in_body: Iso,
}

/// A collision primitive, in its body's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Pose of the shape in the body frame (cylinders and capsules along the local z axis).
    pub pose: Iso,
    /// The geometry.
    pub geometry: Geometry,
}

/// Collision geometry, metres.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box of half extents.
    Cuboid(DVec3),
    /// A sphere.
    Sphere(f64),
    /// A cylinder along z: radius, half length.
    Cylinder(f64, f64),
    /// A capsule along z: radius, half length of the segment.
    Capsule(f64, f64),
    /// The convex hull of mesh vertices.
    ConvexHull(Vec<DVec3>),
}

/// A rigid body: a moving link with the fixed links merged into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the body's own (moving) link.
    pub name: String,
    /// The joint (index into [`RobotModel::joints`]) that connects it to its parent body, or
    /// `None` for the root.
    pub joint: Option<usize>,
    /// The parent body.
    pub parent: Option<usize>,
    /// The joint frame in the parent body's frame at angle 0.
    pub joint_in_parent: Iso,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: DVec3,
    /// Inertia tensor about the centre of mass, in the body frame, kg·m².
    pub inertia: DMat3,
    /// Collision shapes.
    pub shapes: Vec<Shape>,
}

/// A loaded robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    /// The robot's name.
    pub name: String,
    /// Every link, in file order.
    pub links: Vec<Link>,
    /// Every joint, in file order.
    pub joints: Vec<Joint>,
    /// The rigid bodies; `bodies[0]` is the root, parents come before children.
    pub bodies: Vec<Body>,
    /// The actuated joints (indices into `joints`), in file order: the engine's joint order.
    pub actuated: Vec<usize>,
}

impl RobotModel {
    /// Loads and checks the URDF at `path`.
    pub fn load(path: &Path) -> Result<RobotModel, RobotError> {
        let fail = |message: String| RobotError {
            path: path.to_owned(),
            message,
        };
        let bytes = crate::run_folder::read_bounded(path, crate::config::source::MAX_CONFIG_BYTES)
            .map_err(|e| fail(format!("cannot read the file: it {e}")))?;
        let text = String::from_utf8(bytes)
            .map_err(|_| fail("cannot read the file: it is not UTF-8 text".into()))?;
        let urdf =
            urdf_rs::read_from_string(&text).map_err(|e| fail(format!("not a valid URDF: {e}")))?;
        build(&urdf, path.parent().unwrap_or(Path::new(""))).map_err(fail)
    }

    /// Index of the link named `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Names of the actuated joints, in the engine's order.
    pub fn actuated_names(&self) -> Vec<&str> {
        self.actuated
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// World pose of every body with the root at the origin and the actuated joints at `angles`
    /// (radians, engine order; missing ones are 0).
    pub fn forward_kinematics(&self, angles: &[f64]) -> Vec<Iso> {
        let mut poses = Vec::with_capacity(self.bodies.len());
        self.forward_kinematics_into(|k| angles.get(k).copied(), &mut poses);
        poses
    }

    /// As [`RobotModel::forward_kinematics`], into `poses` (cleared first; no allocation once it
    /// holds every body), with actuated joint `k` at `angle(k)` (0 where `None`).
    pub fn forward_kinematics_into(
        &self,
        angle: impl Fn(usize) -> Option<f64>,
        poses: &mut Vec<Iso>,
    ) {
        poses.clear();
        for body in &self.bodies {
            let pose = match (body.parent, body.joint) {
                (Some(parent), Some(j)) => {
                    let q = self
                        .actuated
                        .iter()
                        .position(|&a| a == j)
                        .and_then(&angle)
                        .unwrap_or(0.0);
                    let joint = &self.joints[j];
                    poses[parent]
                        * body.joint_in_parent
                        * Iso::rotation(DQuat::from_axis_angle(joint.axis, q))
                }
                _ => Iso::IDENTITY,
            };
            poses.push(pose);
        }
    }

    /// Lowest and highest collision points (z) with the root at the origin and the actuated
    /// joints at `angles`.
    pub fn z_extent(&self, angles: &[f64]) -> (f64, f64) {
        let poses = self.forward_kinematics(angles);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (body, pose) in self.bodies.iter().zip(&poses) {
            for shape in &body.shapes {
                let (a, b) = shape.z_extent(*pose * shape.pose);
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        (lo, hi)
    }
}

impl Shape {
    /// Lowest and highest z of the shape placed at `world`.
    pub fn z_extent(&self, world: Iso) -> (f64, f64) {
        let c = world.pos.z;
        let axis_z = (world.rot * DVec3::Z).z.abs();
        let radial = (1.0 - axis_z * axis_z).max(0.0).sqrt();
        let half = match &self.geometry {
            Geometry::Cuboid(h) => {
                let m = DMat3::from_quat(world.rot);
                m.row(2).abs().dot(*h)
            }
            Geometry::Sphere(r) => *r,
            Geometry::Cylinder(r, h) => axis_z * h + radial * r,
            Geometry::Capsule(r, h) => axis_z * h + r,
            Geometry::ConvexHull(points) => {
                let zs = points.iter().map(|p| world.transform_point(*p).z);
                let (lo, hi) = zs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
                    (a.min(z), b.max(z))
                });
                return (lo, hi);
            }
        };
        (c - half, c + half)
    }
}

fn finite3(v: &urdf_rs::Vec3) -> Option<DVec3> {
    let d = DVec3::from_array(v.0);
    d.is_finite().then_some(d)
}

fn pose_of(p: &urdf_rs::Pose, what: &str) -> Result<Iso, String> {
    let xyz = finite3(&p.xyz).ok_or_else(|| format!("{what}: origin xyz is not finite"))?;
    let rpy = finite3(&p.rpy).ok_or_else(|| format!("{what}: origin rpy is not finite"))?;
    Ok(Iso::new(
        DQuat::from_euler(bevy::math::EulerRot::ZYX, rpy.z, rpy.y, rpy.x),
        xyz,
    ))
}

fn build(urdf: &urdf_rs::Robot, dir: &Path) -> Result<RobotModel, String> {
    if urdf.links.is_empty() {
        return Err("the robot has no links".into());
    }
    let index = link_index(urdf)?;
    let (joints, parent_joint) = joints(urdf, &index)?;
    let root = root(urdf, &parent_joint)?;
    let order = tree_order(urdf, &joints, root)?;
    let (links, mut bodies, parts) = merge_fixed(urdf, &joints, &parent_joint, &order);
    for (b, body) in bodies.iter_mut().enumerate() {
        fill_body(body, &parts[b], urdf, dir)?;
    }
    let actuated = joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind != JointKind::Fixed)
        .map(|(i, _)| i)
        .collect();
    Ok(RobotModel {
        name: urdf.name.clone(),
        links: links
            .into_iter()
            .map(|l| l.expect("every link visited"))
            .collect(),
        joints,
        bodies,
        actuated,
    })
}

/// Each link's index by name; two links of one name are refused.
fn link_index(urdf: &urdf_rs::Robot) -> Result<HashMap<&str, usize>, String> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in urdf.links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(format!("two links are named `{}`", l.name));
        }
    }
    Ok(index)
}

/// The joints, checked, in file order, and each link's parent joint (`None` for a root).
fn joints(
    urdf: &urdf_rs::Robot,
    index: &HashMap<&str, usize>,
) -> Result<(Vec<Joint>, Vec<Option<usize>>), String> {
    let mut joints = Vec::with_capacity(urdf.joints.len());
    let mut parent_joint: Vec<Option<usize>> = vec![None; urdf.links.len()];
    let mut names = std::collections::HashSet::new();
    for (ji, j) in urdf.joints.iter().enumerate() {
        let what = format!("joint `{}`", j.name);
        if !names.insert(j.name.as_str()) {
            return Err(format!("two joints are named `{}`", j.name));
        }
        let find = |l: &str, role: &str| {
            index
                .get(l)
                .copied()
                .ok_or_else(|| format!("{what}: its {role} link `{l}` is not defined"))
        };
        let parent = find(&j.parent.link, "parent")?;
        let child = find(&j.child.link, "child")?;
        if let Some(other) = parent_joint[child] {
            return Err(format!(
                "link `{}` is the child of two joints (`{}` and `{}`); a URDF must be a tree",
                j.child.link, urdf.joints[other].name, j.name
            ));
        }
        parent_joint[child] = Some(ji);
        joints.push(joint(j, &what, parent, child)?);
    }
    Ok((joints, parent_joint))
}

/// URDF joint `j` (`what` names it) between links `parent` and `child`: its kind, axis and
/// limits checked.
fn joint(j: &urdf_rs::Joint, what: &str, parent: usize, child: usize) -> Result<Joint, String> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(format!(
                "{what} has type `{}`, which the engine does not simulate (revolute, continuous or fixed)",
                format!("{other:?}").to_lowercase()
            ));
        }
    };
    let axis = finite3(&j.axis.xyz).ok_or_else(|| format!("{what}: axis is not finite"))?;
    if kind != JointKind::Fixed && axis.length() < 1e-9 {
        return Err(format!("{what}: axis is zero"));
    }
    let limits = match kind {
        JointKind::Revolute => {
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!(
                    "{what}: a revolute joint needs finite limits lower < upper, found {lo} and {hi}"
                ));
            }
            (lo, hi)
        }
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    };
    if kind != JointKind::Fixed && !(j.limit.effort > 0.0 && j.limit.velocity > 0.0) {
        return Err(format!(
            "{what}: effort and velocity limits must be greater than 0, found {} and {}",
            j.limit.effort, j.limit.velocity
        ));
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: pose_of(&j.origin, what)?,
        axis: if axis.length() > 0.0 {
            axis.normalize()
        } else {
            DVec3::X
        },
        limits,
        effort: j.limit.effort,
        velocity: j.limit.velocity,
    })
}

/// The one link that is no joint's child.
fn root(urdf: &urdf_rs::Robot, parent_joint: &[Option<usize>]) -> Result<usize, String> {
    let roots: Vec<usize> = (0..urdf.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let [root] = roots[..] else {
        let names: Vec<&str> = roots.iter().map(|&l| urdf.links[l].name.as_str()).collect();
        return Err(format!(
            "a URDF must have exactly one root link, found {}: {}",
            names.len(),
            names.join(", ")
        ));
    };
    Ok(root)
}

/// The links from the root, parents first; links never reached sit on a cycle.
fn tree_order(urdf: &urdf_rs::Robot, joints: &[Joint], root: usize) -> Result<Vec<usize>, String> {
    let mut order = vec![root];
    let mut k = 0;
    while k < order.len() {
        let l = order[k];
        order.extend(joints.iter().filter(|j| j.parent == l).map(|j| j.child));
        k += 1;
    }
    if order.len() != urdf.links.len() {
        return Err("the joints form a cycle: some links are not reachable from the root".into());
    }
    Ok(order)
}

/// Every link hung on a fixed joint merged into its moving parent's body, visiting links in
/// `order`: the links, the bodies (mass properties still empty) and each body's links with their
/// frames in the body.
fn merge_fixed(
    urdf: &urdf_rs::Robot,
    joints: &[Joint],
    parent_joint: &[Option<usize>],
    order: &[usize],
) -> (Vec<Option<Link>>, Vec<Body>, Vec<Vec<(usize, Iso)>>) {
    let mut links: Vec<Option<Link>> = vec![None; urdf.links.len()];
    let mut bodies: Vec<Body> = Vec::new();
    let mut parts: Vec<Vec<(usize, Iso)>> = Vec::new(); // per body: (link, link frame in body)
    for &l in order {
        let (body, in_body) = match parent_joint[l].map(|j| &joints[j]) {
            Some(j) if j.kind == JointKind::Fixed => {
                let parent = links[j.parent].as_ref().expect("parents come first");
                (parent.body, parent.in_body * j.origin)
            }
            joint => {
                let (parent, joint_in_parent, jindex) = match joint {
                    Some(j) => {
                        let p = links[j.parent].as_ref().expect("parents come first");
                        (Some(p.body), p.in_body * j.origin, parent_joint[l])
                    }
                    None => (None, Iso::IDENTITY, None),
                };
                bodies.push(Body {
                    name: urdf.links[l].name.clone(),
                    joint: jindex,
                    parent,
                    joint_in_parent,
                    mass: 0.0,
                    com: DVec3::ZERO,
                    inertia: DMat3::ZERO,
                    shapes: Vec::new(),
                });
                parts.push(Vec::new());
                (bodies.len() - 1, Iso::IDENTITY)
            }
        };
        parts[body].push((l, in_body));
        links[l] = Some(Link {
            name: urdf.links[l].name.clone(),
            body,
            in_body,
        });
    }
    (links, bodies, parts)
}

/// The mass, centre of mass, inertia and collision shapes of `body` from its links `parts`
/// (each with its frame in the body): masses add, centres of mass average and inertias combine
/// by the parallel-axis theorem.
fn fill_body(
    body: &mut Body,
    parts: &[(usize, Iso)],
    urdf: &urdf_rs::Robot,
    dir: &Path,
) -> Result<(), String> {
    let mut pieces = Vec::new();
    for &(l, in_body) in parts {
        let link = &urdf.links[l];
        let what = format!("link `{}`", link.name);
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(format!(
                "{what}: mass must be finite and 0 or more, found {m}"
            ));
        }
        let i = &inertial.inertia;
        let tensor = DMat3::from_cols_array(&[
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        ]);
        if !tensor.is_finite() || (m > 0.0 && (i.ixx < 0.0 || i.iyy < 0.0 || i.izz < 0.0)) {
            return Err(format!(
                "{what}: the inertia must be finite with non-negative diagonal"
            ));
        }
        let frame = in_body * pose_of(&inertial.origin, &what)?;
        pieces.push((m, frame, tensor));
        for c in &link.collision {
            let pose = in_body * pose_of(&c.origin, &what)?;
            body.shapes.push(Shape {
                pose,
                geometry: geometry(&c.geometry, &what, dir)?,
            });
        }
    }
    let mass: f64 = pieces.iter().map(|p| p.0).sum();
    if mass <= 0.0 {
        return Err(format!(
            "body `{}` (with the links fixed to it) has no mass",
            body.name
        ));
    }
    let com = pieces.iter().map(|(m, f, _)| *m * f.pos).sum::<DVec3>() / mass;
    let mut inertia = DMat3::ZERO;
    for (m, f, tensor) in &pieces {
        let r = DMat3::from_quat(f.rot);
        let d = f.pos - com;
        // Rotate into the body frame, then move to the common centre (parallel axis).
        inertia += r * *tensor * r.transpose()
            + *m * (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer(d, d));
    }
    body.mass = mass;
    body.com = com;
    body.inertia = inertia;
    Ok(())
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

fn geometry(g: &urdf_rs::Geometry, what: &str, dir: &Path) -> Result<Geometry, String> {
    let positive = |v: f64, name: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "{what}: collision {name} must be greater than 0, found {v}"
            ))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            let s = finite3(size).ok_or_else(|| format!("{what}: box size is not finite"))?;
            if s.min_element() <= 0.0 {
                return Err(format!(
                    "{what}: box size must be greater than 0 on every axis, found {s}"
                ));
            }
            Geometry::Cuboid(s / 2.0)
        }
        urdf_rs::Geometry::Sphere { radius } => {
            Geometry::Sphere(positive(*radius, "sphere radius")?)
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder(
            positive(*radius, "cylinder radius")?,
            positive(*length, "cylinder length")? / 2.0,
        ),
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule(
            positive(*radius, "capsule radius")?,
            positive(*length, "capsule length")? / 2.0,
        ),
        urdf_rs::Geometry::Mesh { filename, scale } => {
            if filename.starts_with("package://") {
                return Err(format!(
                    "{what}: collision mesh `{filename}` uses a ROS package path; give a path relative to the URDF file"
                ));
            }
            let file = dir.join(filename.strip_prefix("file://").unwrap_or(filename));
            if !file.is_file() {
                return Err(format!(
                    "{what}: collision mesh `{}` is missing",
                    file.display()
                ));
            }
            let scale = scale
                .as_ref()
                .map_or(Some(DVec3::ONE), finite3)
                .ok_or_else(|| format!("{what}: mesh scale is not finite"))?;
            let points = mesh::read_vertices(&file, scale)
                .map_err(|e| format!("{what}: collision mesh `{}`: {e}", file.display()))?;
            Geometry::ConvexHull(points)
        }
    })
}

#[cfg(test)]
mod tests;
