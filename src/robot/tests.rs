use super::*;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("soccer_engine_urdf_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn link(name: &str, mass: f64, x: f64, collision: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{x} 0 0"/><mass value="{mass}"/>
           <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>{collision}</link>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="t">{body}</robot>"#)
}

const HINGE: &str = r#"<joint name="hinge" type="revolute"><origin xyz="0 0 -1"/><parent link="a"/><child link="b"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>"#;

#[test]
fn fixed_links_merge_with_parallel_axis_inertia() {
    let text = robot(&format!(
        "{}{}{}",
        link("a", 1.0, -0.5, ""),
        link(
            "c",
            1.0,
            0.5,
            r#"<collision><geometry><sphere radius="0.1"/></geometry></collision>"#
        ),
        r#"<joint name="weld" type="fixed"><parent link="a"/><child link="c"/></joint>"#
    ));
    let m = RobotModel::load(&write("merge.urdf", &text)).unwrap();
    assert_eq!(m.bodies.len(), 1);
    assert_eq!(m.actuated, Vec::<usize>::new());
    assert!((m.total_mass() - 2.0).abs() < 1e-12);
    let b = &m.bodies[0];
    assert!(b.com.length() < 1e-12);
    // Two 1 kg points at x = ±0.5: I_yy = I_zz = 2 · 1 · 0.25, I_xx = 0.
    assert!((b.inertia.y_axis.y - 0.5).abs() < 1e-12 && (b.inertia.z_axis.z - 0.5).abs() < 1e-12);
    assert!(b.inertia.x_axis.x.abs() < 1e-12);
    assert_eq!(m.links[1].body, 0);
}

#[test]
fn revolute_joints_are_actuated_in_file_order_and_move_their_child() {
    let text = robot(&format!(
        "{}{}{}",
        link("a", 1.0, 0.0, ""),
        link(
            "b",
            1.0,
            0.0,
            r#"<collision><origin xyz="0 0 -0.5"/><geometry><box size="0.2 0.2 1"/></geometry></collision>"#
        ),
        HINGE
    ));
    let m = RobotModel::load(&write("hinge.urdf", &text)).unwrap();
    assert_eq!(m.actuated_names(), ["hinge"]);
    assert_eq!(m.joints[0].limits, (-1.0, 1.0));
    let (lo, hi) = m.z_extent(&[0.0]);
    assert!(
        (lo + 2.0).abs() < 1e-9 && (hi + 1.0).abs() < 1e-9,
        "{lo} {hi}"
    );
    // Swung 90° about y, the box lies along x: its z extent is its half width.
    let (lo, hi) = m.z_extent(&[std::f64::consts::FRAC_PI_2]);
    assert!(
        (lo + 1.1).abs() < 1e-9 && (hi + 0.9).abs() < 1e-9,
        "{lo} {hi}"
    );
}

fn load_err(name: &str, text: &str) -> String {
    RobotModel::load(&write(name, text))
        .unwrap_err()
        .to_string()
}

#[test]
fn malformed_urdfs_give_clear_errors() {
    assert!(
        load_err("xml.urdf", "<robot name=\"t\"><link name=\"a\"></robot>")
            .contains("not a valid URDF")
    );
    let missing_mesh = robot(&link(
        "foot",
        1.0,
        0.0,
        r#"<collision><geometry><mesh filename="meshes/foot.stl"/></geometry></collision>"#,
    ));
    let e = load_err("mesh.urdf", &missing_mesh);
    assert!(
        e.contains("link `foot`: collision mesh `") && e.contains("meshes/foot.stl` is missing"),
        "{e}"
    );
    let slider = robot(&format!(
        "{}{}{}",
        link("a", 1.0, 0.0, ""),
        link("b", 1.0, 0.0, ""),
        r#"<joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>"#
    ));
    assert!(load_err("slide.urdf", &slider).contains("joint `slide` has type `prismatic`"));
    let two_roots = robot(&format!(
        "{}{}",
        link("a", 1.0, 0.0, ""),
        link("b", 1.0, 0.0, "")
    ));
    assert!(load_err("roots.urdf", &two_roots).contains("exactly one root link, found 2: a, b"));
    let bad_limits = robot(&format!(
        "{}{}{}",
        link("a", 1.0, 0.0, ""),
        link("b", 1.0, 0.0, ""),
        HINGE.replace("lower=\"-1\"", "lower=\"2\"")
    ));
    assert!(
        load_err("limits.urdf", &bad_limits)
            .contains("joint `hinge`: a revolute joint needs finite limits lower < upper")
    );
    let unknown = robot(&format!("{}{}", link("a", 1.0, 0.0, ""), HINGE));
    assert!(
        load_err("unknown.urdf", &unknown)
            .contains("joint `hinge`: its child link `b` is not defined")
    );
    let massless = robot(&link("a", 0.0, 0.0, ""));
    assert!(
        load_err("massless.urdf", &massless)
            .contains("body `a` (with the links fixed to it) has no mass")
    );
    assert!(
        RobotModel::load(Path::new("no/such.urdf"))
            .unwrap_err()
            .to_string()
            .contains("cannot read the file")
    );
}

#[test]
fn a_present_mesh_loads_as_hull_points() {
    let dir = write("m.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 -0.3\n")
        .parent()
        .unwrap()
        .to_owned();
    let text = robot(&link(
        "foot",
        1.0,
        0.0,
        r#"<collision><geometry><mesh filename="m.obj"/></geometry></collision>"#,
    ));
    let urdf = dir.join("meshok.urdf");
    std::fs::write(&urdf, text).unwrap();
    let m = RobotModel::load(&urdf).unwrap();
    assert!(matches!(&m.bodies[0].shapes[0].geometry, Geometry::ConvexHull(p) if p.len() == 4));
    assert!((m.z_extent(&[]).0 + 0.3).abs() < 1e-12);
}
