use bevy::math::DVec3;
use soccer_engine::robot::{JointKind, Robot, RobotModel};

use crate::util::{engine, stderr, stdout};

const LEG_ORDER: [&str; 12] = [
    "left_hip_pitch_joint",
    "left_hip_roll_joint",
    "left_hip_yaw_joint",
    "left_knee_joint",
    "left_ankle_pitch_joint",
    "left_ankle_roll_joint",
    "right_hip_pitch_joint",
    "right_hip_roll_joint",
    "right_hip_yaw_joint",
    "right_knee_joint",
    "right_ankle_pitch_joint",
    "right_ankle_roll_joint",
];

fn r1() -> Robot {
    Robot::load("assets/robots/r1/r1.ron".as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

fn within(value: f64, target: f64, share: f64) -> bool {
    (value - target).abs() <= share * target.abs()
}

#[test]
fn the_shipped_r1_has_the_figures_of_r1_md() {
    let r = r1();
    let m = &r.model;
    assert_eq!(m.actuated_names(), LEG_ORDER);
    assert_eq!(
        m.bodies.len(),
        13,
        "pelvis with the fixed upper body, and 12 leg links"
    );
    assert!(
        m.joints
            .iter()
            .filter(|j| j.kind == JointKind::Fixed)
            .count()
            >= 12,
        "upper body welded"
    );
    assert!(
        within(m.total_mass(), 28.932, 0.02),
        "mass {}",
        m.total_mass()
    );
    let (lo, hi) = m.z_extent(&[0.0; 12]);
    assert!(within(hi - lo, 1.232, 0.02), "overall height {}", hi - lo);
    assert!(
        within(-lo, 0.7426, 0.02),
        "pelvis above the soles at zero pose {}",
        -lo
    );
    assert!(
        within(r.standing_root_height(), 0.734, 0.02),
        "pelvis above the soles at HOME {}",
        r.standing_root_height()
    );
    for (k, name) in LEG_ORDER.iter().enumerate() {
        let j = &m.joints[m.actuated[k]];
        assert_eq!(j.kind, JointKind::Revolute, "{name}");
        let (effort, velocity) = if name.contains("ankle") {
            (50.0, 30.0)
        } else {
            (60.0, 18.8)
        };
        assert_eq!((j.effort, j.velocity), (effort, velocity), "{name}");
    }
    let knee = &m.joints[m.actuated[3]];
    assert!((knee.limits.0 + 0.174533).abs() < 1e-6 && (knee.limits.1 - 2.426008).abs() < 1e-6);
    let roll = &m.joints[m.actuated[11]];
    assert!((roll.limits.0 + 0.261799).abs() < 1e-5 && (roll.limits.1 - 0.261799).abs() < 1e-5);
    assert_eq!(
        (r.kp[0], r.kd[0], r.kp[4], r.kd[4]),
        (100.0, 2.0, 40.0, 2.0)
    );
    assert_eq!(
        (r.nominal[0], r.nominal[3], r.nominal[4]),
        (-0.1, 0.3, -0.2)
    );
}

#[test]
fn the_hip_pitch_frames_are_rolled_25_degrees() {
    let m = r1().model;
    let poses = m.forward_kinematics(&[0.0; 12]);
    // r1.md: (0, 0.9063, -0.4226) on the left; the right leg's frame is rolled the other way,
    // and its axis (0, 1, 0) in the child frame becomes (0, 0.9063, +0.4226), the mirror line.
    for (k, side) in [(0, 1.0), (6, -1.0)] {
        let joint = &m.joints[m.actuated[k]];
        let body = m.links[joint.child].body;
        let axis = poses[body].rot * joint.axis;
        let expected = DVec3::new(0.0, 0.9063, -side * 0.4226);
        assert!((axis - expected).length() < 1e-3, "{}: {axis}", joint.name);
    }
    // The left knee joint (r1.md section 3: world (0.0147, 0.1069, 0.3616) with the pelvis at 0.74).
    let knee = &m.joints[m.actuated[3]];
    let p = poses[m.links[knee.child].body].pos;
    assert!(
        (p - DVec3::new(0.0147, 0.1069, 0.3616 - 0.74)).length() < 2e-3,
        "left knee at {p}"
    );
}

#[test]
fn engine_robot_prints_mass_height_and_joint_order() {
    let out = engine(&["robot", "assets/robots/r1/r1.urdf"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("12 actuated") && text.contains("total mass 28.932 kg"),
        "{text}"
    );
    assert!(
        text.contains("nominal pose (assets/robots/r1/r1.ron): root 0.73"),
        "{text}"
    );
    let order: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("joint order"))
        .skip(1)
        .take(12)
        .map(|l| l.split_whitespace().nth(1).unwrap_or(""))
        .collect();
    assert_eq!(order, LEG_ORDER);
}

#[test]
fn bad_urdfs_fail_with_the_link_and_the_file() {
    let e = RobotModel::load("tests/fixtures/urdf/missing_mesh.urdf".as_ref())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "tests/fixtures/urdf/missing_mesh.urdf: link `foot_link`: collision mesh `tests/fixtures/urdf/meshes/foot.stl` is missing"
    );
    let out = engine(&["robot", "tests/fixtures/urdf/malformed.urdf"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("tests/fixtures/urdf/malformed.urdf: not a valid URDF"),
        "{}",
        stderr(&out)
    );
}
