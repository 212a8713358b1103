use bevy::math::Vec3;
use soccer_engine::robot::Robot;
use soccer_engine::sim::{GoalGeometry, MassMatrix, SimParams, SimWorld};

fn r1() -> Robot {
    Robot::load("assets/robots/r1/r1.ron".as_ref()).unwrap_or_else(|e| panic!("{e}"))
}

fn goal() -> GoalGeometry {
    GoalGeometry {
        centre: Vec3::new(7.0, 0.0, 0.0),
        facing_rad: std::f32::consts::PI,
        width: 2.6,
        height: 1.2,
        depth: 0.6,
    }
}

fn world(n: usize) -> SimWorld {
    // The r1.md gains: the robot is not asked to stand here, only to be present.
    SimWorld::new(&r1(), goal(), SimParams::default(), n)
}

/// Steps a lone robot held at the nominal pose for 10 s; returns the largest change of base height
/// and the largest tilt (degrees).
fn stand(robot: &Robot) -> (f32, f32) {
    let mut w = SimWorld::new(robot, goal(), SimParams::default(), 1);
    let h0 = w.states.base_height[0];
    let mut worst = (0.0f32, 0.0f32);
    for _ in 0..1000 {
        w.step();
        worst.0 = worst.0.max((w.states.base_height[0] - h0).abs());
        worst.1 = worst.1.max(w.states.tilt[0].to_degrees());
    }
    worst
}

#[test]
fn the_robot_stands_for_10_s_on_pd_drives_with_stiff_ankles() {
    // With r1.md's ankle gain (Kp 40) the PD-held robot topples forward within 2 s: two ankles
    // give 80 N·m/rad against a gravity toppling stiffness of m·g·h ≈ 185 N·m/rad. With the
    // ankles at Kp 300 it stands (the other joints keep r1.md's gains).
    let r = r1().with_ankle_kp(300.0);
    let (height, tilt) = stand(&r);
    assert!(height < 0.03, "base height moved {height} m");
    assert!(tilt < 5.0, "tilt reached {tilt}°");
}

#[test]
fn at_the_r1_md_ankle_gain_the_pd_held_robot_topples() {
    let (_, tilt) = stand(&r1());
    assert!(
        tilt > 45.0,
        "tilt only reached {tilt}°: the robot should fall without balance feedback"
    );
}

/// Moves the robot of `env` out of the ball's way (it stands at the start, near the field centre).
fn ball_world() -> SimWorld {
    world(2)
}

#[test]
fn a_ball_rolling_at_3_m_s_stops_within_8_to_12_m() {
    let mut w = ball_world();
    w.reset(0, (-5.0, 3.0), Vec3::new(3.0, 0.0, 0.0));
    let start = w.states.ball_pos[0];
    let mut t = 0.0;
    loop {
        w.step();
        t += 0.01;
        let v = Vec3::from_array(w.states.ball_vel[0]);
        if (v.length() < 0.05 && t > 0.5) || t > 60.0 {
            break;
        }
    }
    let end = w.states.ball_pos[0];
    let d = Vec3::from_array(end)
        .truncate()
        .distance(Vec3::from_array(start).truncate());
    assert!((8.0..=12.0).contains(&d), "rolled {d} m in {t} s");
}

/// Shoots a ball from `from` with velocity `v` and reports whether it scores within 3 s, and
/// its final position.
fn shoot(from: (f32, f32), v: Vec3) -> (bool, Vec3) {
    let mut w = ball_world();
    w.reset(0, from, v);
    let mut scored = false;
    for _ in 0..300 {
        w.step();
        scored |= w.states.goal[0];
    }
    (scored, Vec3::from_array(w.states.ball_pos[0]))
}

#[test]
fn shots_into_the_mouth_score_and_shots_wide_or_over_do_not() {
    assert!(
        shoot((5.0, 0.0), Vec3::new(6.0, 0.0, 0.0)).0,
        "straight into the mouth"
    );
    assert!(
        !shoot((5.0, 0.0), Vec3::new(6.0, 5.0, 0.0)).0,
        "wide of the post"
    );
    assert!(
        !shoot((5.0, 0.0), Vec3::new(6.0, 0.0, 5.0)).0,
        "over the bar"
    );
    // A goal is counted once the ball's centre is past the line, under the bar, between the posts.
    let g = goal();
    assert!(g.is_goal(Vec3::new(7.2, 0.5, 0.11)));
    assert!(!g.is_goal(Vec3::new(6.9, 0.5, 0.11)));
    assert!(!g.is_goal(Vec3::new(7.2, 1.4, 0.11)));
    assert!(!g.is_goal(Vec3::new(7.2, 0.0, 1.3)));
}

#[test]
fn a_ball_that_hits_a_post_bounces_back() {
    // Aimed at the centre of the post at y = 1.35.
    let (scored, end) = shoot((5.0, 1.35), Vec3::new(5.0, 0.0, 0.0));
    assert!(!scored);
    assert!(end.x < 6.9, "bounced back into the field, ended at {end}");
}

#[test]
fn environments_do_not_interact() {
    let mut w = world(2);
    w.reset(0, (-1.0, 0.0), Vec3::new(-4.0, 0.0, 0.0)); // into environment 0's robot
    let mut quiet = world(1);
    for _ in 0..200 {
        w.step();
        quiet.step();
    }
    assert_eq!(
        w.states.ball_pos[1], quiet.states.ball_pos[0],
        "environment 1's ball did not move"
    );
    assert_eq!(
        w.states.base_pos[1], quiet.states.base_pos[0],
        "environment 1's robot did as a lone robot"
    );
}

#[test]
fn same_start_and_targets_give_bit_identical_states_in_any_slot() {
    let targets: Vec<f32> = (0..12).map(|k| 0.05 * ((k % 3) as f32 - 1.0)).collect();
    let trace = |n: usize, slot: usize| {
        let mut w = world(n);
        let nominal: Vec<f32> = r1().nominal.iter().map(|&q| q as f32).collect();
        let moved: Vec<f32> = nominal.iter().zip(&targets).map(|(a, b)| a + b).collect();
        w.reset(slot, (0.5, 0.2), Vec3::new(-1.0, 0.0, 0.0));
        let mut out = Vec::new();
        for i in 0..150 {
            w.set_targets(slot, if i < 50 { &nominal } else { &moved });
            w.step();
            out.push((
                w.states.base_pos[slot],
                w.states.q[slot * 12..(slot + 1) * 12].to_vec(),
                w.states.ball_pos[slot],
            ));
        }
        out
    };
    let reference = trace(1, 0);
    assert_eq!(reference, trace(1, 0), "same world, same result");
    assert_eq!(reference, trace(3, 2), "another slot of a larger world");
}

#[test]
fn the_scenario_gives_the_physics_and_the_start() {
    let s =
        soccer_engine::config::Scenario::load("scenarios/full_region.ron".as_ref()).expect("loads");
    let p = SimParams::from_scenario(s.spec());
    assert_eq!((p.dt, p.substeps, p.solver_iterations), (0.01, 1, 1));
    assert_eq!(
        (p.ball.radius_m, p.ball.mass_kg, p.ball.linear_damping),
        (0.11, 0.43, 0.2)
    );
    assert_eq!(p.robot_xy, (-1.3, 0.0));
    let g = GoalGeometry::from_scenario(s.spec());
    assert_eq!(g, goal());
    let w = SimWorld::new(&r1(), g, p, 1);
    assert!(
        (w.states.base_pos[0][0] + 1.3).abs() < 1e-3,
        "robot at its start: {:?}",
        w.states.base_pos[0]
    );
}

#[test]
fn targets_beyond_the_limits_leave_the_joints_inside_them() {
    let p = SimParams {
        gravity_z: 0.0,
        spawn_clearance_m: 0.5,
        ..SimParams::default()
    };
    let r = r1();
    let mut w = SimWorld::new(&r, goal(), p, 1);
    let beyond: Vec<f32> = (0..12)
        .map(|k| if k % 2 == 0 { 10.0 } else { -10.0 })
        .collect();
    w.set_targets(0, &beyond);
    for _ in 0..200 {
        w.step();
    }
    for k in 0..12 {
        let (lo, hi) = r.model.joints[r.model.actuated[k]].limits;
        let q = f64::from(w.states.q[k]);
        assert!(
            q >= lo - 0.02 && q <= hi + 0.02,
            "{}: {q} outside [{lo}, {hi}]",
            r.model.joints[r.model.actuated[k]].name
        );
        // The ankle rolls (range ±0.26 rad) are driven onto their stops.
        if k == 5 || k == 11 {
            assert!(
                (q - lo).abs() < 0.02,
                "ankle roll {k}: {q} did not reach its stop {lo}"
            );
        }
    }
}

#[test]
fn walls_keep_the_ball_on_the_field() {
    let walls = soccer_engine::sim::WallGeometry {
        x: (-8.0, 8.0),
        y: (-5.0, 5.0),
        height: 0.5,
        restitution: 0.5,
    };
    let params = SimParams {
        walls: Some(walls),
        ..SimParams::default()
    };
    let mut w = SimWorld::new(&r1(), goal(), params, 2);
    let mut open = world(2);
    // Towards the side board at y = 5; without walls the ball rolls on past it.
    for world in [&mut w, &mut open] {
        world.reset(0, (2.0, 3.0), Vec3::new(0.0, 6.0, 0.0));
    }
    let mut most = f32::MIN;
    for _ in 0..300 {
        w.step();
        open.step();
        most = most.max(w.states.ball_pos[0][1]);
    }
    let (walled, free) = (w.states.ball_pos[0], open.states.ball_pos[0]);
    assert!(
        most < 5.0,
        "the ball's centre stays inside the board: {most}"
    );
    assert!(walled[1] < 4.9, "it bounced back: {walled:?}");
    assert!(w.states.ball_vel[0][1] <= 0.0 || walled[1] < 4.0);
    assert!(free[1] > 6.0, "without walls it rolls on: {free:?}");
}

#[test]
fn a_read_back_with_a_nan_or_an_absurd_value_is_not_a_sane_state() {
    let mut w = world(2);
    w.step();
    let joints = w.joints();
    let sane = w.states.clone();
    assert!(sane.is_sane(0, joints) && sane.is_sane(1, joints));
    let spoilt = |f: &dyn Fn(&mut soccer_engine::sim::States)| {
        let mut s = sane.clone();
        f(&mut s);
        (s.is_sane(0, joints), s.is_sane(1, joints))
    };
    assert_eq!(spoilt(&|s| s.base_pos[0][2] = f32::NAN), (false, true));
    assert_eq!(spoilt(&|s| s.qd[joints + 3] = f32::INFINITY), (true, false));
    assert_eq!(spoilt(&|s| s.ball_pos[1][0] = 2e3), (true, false));
    assert_eq!(spoilt(&|s| s.base_angvel[0][1] = -500.0), (false, true));
    assert_eq!(spoilt(&|s| s.base_quat[0][3] = f32::NAN), (false, true));
    assert_eq!(spoilt(&|s| s.tilt[0] = f32::NAN), (false, true));
}

#[test]
fn the_tree_sparse_multibody_dynamics_match_the_dense_reference_on_random_states() {
    // Four robots driven to seeded random targets (they walk, stumble and fall); every 20 steps
    // each one's mass matrices, one velocity update's joint accelerations, an M⁻¹ solve and the
    // links' body Jacobians are compared with the dense assembly, LU factorisation and Jacobian
    // computation the patched rapier replaced.
    use rand::{RngExt, SeedableRng};
    let robot = r1();
    let params = SimParams {
        mass_matrix: MassMatrix::TreeSparse,
        ..SimParams::default()
    };
    let mut w = SimWorld::new(&robot, goal(), params, 4);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut worst = [0.0f32; 5];
    let mut checks = 0;
    for step in 0..400 {
        if step % 10 == 0 {
            for env in 0..4 {
                let targets: Vec<f32> = robot
                    .nominal
                    .iter()
                    .map(|&q| q as f32 + rng.random_range(-0.6..0.6))
                    .collect();
                w.set_targets(env, &targets);
            }
        }
        w.step();
        if step % 20 == 19 {
            for env in 0..4 {
                let c = w.dense_reference_check(env).expect("a multibody");
                assert_eq!(c.dim, 18, "a free base and 12 leg joints");
                for (m, e) in worst.iter_mut().zip([
                    c.mass_matrix,
                    c.velocity_update_matrix,
                    c.accelerations,
                    c.inverse_mass,
                    c.body_jacobians,
                ]) {
                    *m = m.max(e);
                }
                checks += 1;
            }
        }
    }
    assert_eq!(checks, 80);
    eprintln!(
        "largest relative errors (M, velocity update, accelerations, M⁻¹ b, body Jacobians): \
         {worst:?}"
    );
    let [mass, update, accelerations, inverse, jacobians] = worst;
    assert!(
        mass < 1e-6 && update < 1e-6 && jacobians < 1e-6,
        "matrices differ: {worst:?}"
    );
    assert!(
        accelerations < 1e-4 && inverse < 1e-4,
        "solves differ: {worst:?}"
    );
}

#[test]
fn the_tree_sparse_mass_matrix_is_used_when_asked_and_plays_like_the_dense_one() {
    // Stiff ankles, so that the robot stands under both; 2 s held at the nominal pose.
    let robot = r1().with_ankle_kp(300.0);
    let trace = |mass_matrix| {
        let params = SimParams {
            mass_matrix,
            ..SimParams::default()
        };
        let mut w = SimWorld::new(&robot, goal(), params, 1);
        (0..200)
            .map(|_| {
                w.step();
                w.states.base_pos[0]
            })
            .collect::<Vec<_>>()
    };
    let (dense, sparse) = (trace(MassMatrix::Dense), trace(MassMatrix::TreeSparse));
    assert_ne!(
        dense, sparse,
        "the setting reaches the multibody: rounding differs"
    );
    let largest = dense
        .iter()
        .zip(&sparse)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(a, b)| (a - b).abs()))
        .fold(0.0f32, f32::max);
    assert!(largest < 1e-3, "the base moved {largest} m apart in 2 s");
}
