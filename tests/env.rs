use std::fmt::Write;

use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::rng;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::{PhysicsEdge, VecEnv};
use soccer_engine::task::phases::Phase;
use soccer_engine::task::rewards::End;

/// `n` environments of the full-region scenario with the R1, and the ball stream of seed 7.
fn full_region(n: usize) -> (Scenario, VecEnv, rng::ChaCha8Rng) {
    let scenario = Scenario::load("scenarios/full_region.ron".as_ref()).expect("loads");
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let env = VecEnv::new(&scenario, &robot, n, &mut r).expect("env");
    (scenario, env, r)
}

#[test]
fn the_gait_prior_alone_from_p1_falls_and_its_episode_is_recorded() {
    let (scenario, mut env, mut r) = full_region(1);
    env.reset_with(0, Point::new(2.2, 0.0));
    // The gait prior alone: zero residuals.
    let actions = vec![vec![0.0; env.act_len()]; 1];
    let mut info = None;
    for _ in 0..1500 {
        env.step(&actions, &mut r).expect("steps");
        assert_eq!(env.obs[0].len(), 59);
        if let Some(i) = env.infos[0].take() {
            info = Some(i);
            break;
        }
    }
    let info = info.expect("the episode ends within 30 s");
    assert_eq!(
        info.outcome,
        End::Fall,
        "zero residuals cannot balance the gait"
    );
    let mut text = format!(
        "outcome {:?} after {:.2} s, {} attempt(s), {} touch(es)\n",
        info.outcome, info.time_s, info.attempts, info.touches
    );
    for c in &info.phases {
        writeln!(text, "{:.2} s: {:?} -> {:?}", c.t, c.from, c.to).unwrap();
    }
    for (entry, sum) in scenario.spec().rewards.iter().zip(&info.term_sums) {
        writeln!(text, "{:<16} {:>9.4}", entry.name, sum).unwrap();
    }
    let fall = scenario
        .spec()
        .rewards
        .iter()
        .position(|e| e.name == "fall")
        .expect("fall term");
    assert_eq!(info.term_sums[fall], -5.5, "the fall penalty, once");
    insta::assert_snapshot!("gait_only_episode_from_p1", text);
}

/// A ball 0.75 m straight ahead: the behind-ball point lies within the switch radius, so the
/// episode passes MoveToKickPoint -> FaceGoal -> KickTrain before the gait prior topples the robot.
#[test]
fn a_ball_just_ahead_walks_the_episode_through_the_phases() {
    let (_, mut env, mut r) = full_region(1);
    env.reset_with(0, Point::new(-0.55, 0.0));
    let mut text = String::new();
    // The gait prior alone: zero residuals.
    let actions = vec![vec![0.0; env.act_len()]; 1];
    let mut info = None;
    for k in 1..=1500 {
        env.step(&actions, &mut r).expect("steps");
        if let Some(i) = env.infos[0].take() {
            info = Some(i);
            break;
        }
        if k % 10 == 0 {
            let p = env.world().states.base_pos[0];
            let sums: Vec<String> = env.term_sums(0).iter().map(|v| format!("{v:.3}")).collect();
            writeln!(
                text,
                "{:.1} s {:?} base ({:.2}, {:.2}, {:.2}) sums [{}]",
                f64::from(k) * 0.02,
                env.phase(0),
                p[0],
                p[1],
                p[2],
                sums.join(", ")
            )
            .unwrap();
        }
    }
    let info = info.expect("the episode ends");
    let visited: Vec<_> = info.phases.iter().map(|c| c.to).collect();
    assert_eq!(
        visited,
        [Phase::FaceGoal, Phase::KickTrain],
        "{:?}",
        info.phases
    );
    writeln!(
        text,
        "outcome {:?} after {:.2} s",
        info.outcome, info.time_s
    )
    .unwrap();
    for c in &info.phases {
        writeln!(text, "{:.2} s: {:?} -> {:?}", c.t, c.from, c.to).unwrap();
    }
    insta::assert_snapshot!("gait_only_episode_ball_just_ahead", text);
}

/// The task code around the physics allocates nothing per step: once an episode is under way
/// (no episode ends, no phase changes in the window), a `VecEnv` step makes no heap allocation
/// outside the physics world's own steps (rapier and the Bevy schedule allocate in there; a probe
/// around each physics step counts those apart).
#[test]
fn task_code_allocates_nothing_between_episode_ends() {
    let (_, mut env, mut r) = full_region(4);
    for (i, x) in [2.2, 3.0, 4.0, 5.0].into_iter().enumerate() {
        env.reset_with(i, Point::new(x, 1.0));
    }
    // The gait prior alone: zero residuals.
    let actions = vec![vec![0.0; env.act_len()]; 4];
    let (all, physics) = allocations_in_window(&mut env, |env| {
        env.step(&actions, &mut r).expect("steps");
    });
    assert!(
        (0..4).all(|i| env.phase(i) == Phase::MoveToKickPoint),
        "no phase change in the window"
    );
    assert!(
        physics > 0,
        "the probe sees the physics world's allocations"
    );
    assert_eq!(
        all - physics,
        0,
        "task-code allocations in 20 steps of 4 environments"
    );
}

/// Allocations in 20 decisions (`decide` takes one) after 10 to warm up, all and inside the
/// physics world's steps; no episode may end in the window.
fn allocations_in_window(env: &mut VecEnv, mut decide: impl FnMut(&mut VecEnv)) -> (u64, u64) {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU64, Ordering};
    let in_physics = Arc::new(AtomicU64::new(0));
    let entered = Arc::new(AtomicU64::new(0));
    let (sum, mark) = (Arc::clone(&in_physics), Arc::clone(&entered));
    env.set_physics_probe(Box::new(move |edge| {
        let now = crate::alloc::allocations();
        match edge {
            PhysicsEdge::Enter => mark.store(now, Ordering::Relaxed),
            PhysicsEdge::Leave => {
                sum.fetch_add(now - mark.load(Ordering::Relaxed), Ordering::Relaxed);
            }
        }
    }));
    for _ in 0..10 {
        decide(env);
    }
    let (before, physics_before) = (
        crate::alloc::allocations(),
        in_physics.load(Ordering::Relaxed),
    );
    for _ in 0..20 {
        decide(env);
        assert!(
            env.dones.iter().all(|d| !d),
            "no episode may end in the window"
        );
    }
    (
        crate::alloc::allocations() - before,
        in_physics.load(Ordering::Relaxed) - physics_before,
    )
}

#[test]
fn a_ball_outside_the_play_area_is_a_protocol_failure() {
    let scenario = tweaked("tight", "Training(seed: 1)", |task| {
        task.ball_out_of = Some(soccer_engine::config::scenario::PlayArea {
            // Just around the ball region (a play area must hold every start).
            x_m: soccer_engine::config::num::Bounds::new(-5.6, 5.6).unwrap(),
            y_m: soccer_engine::config::num::Bounds::new(-4.1, 4.1).unwrap(),
        });
    });
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let mut env = VecEnv::new(&scenario, &robot, 1, &mut r).expect("env");
    env.reset_with(0, Point::new(6.0, 3.0)); // outside x ∈ [-5.6, 5.6], beside the goal
    env.step(&[[0.0; 12]], &mut r).expect("steps");
    let info = env.infos[0].take().expect("ended at once");
    assert_eq!(info.outcome, End::Failure);
}

#[test]
fn the_walking_prior_with_zero_outputs_plays_exactly_the_baseline() {
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let paper = Scenario::load("scenarios/full_region.ron".as_ref()).expect("loads");
    let walk = Scenario::load("scenarios/walk_prior/full_region.ron".as_ref()).expect("loads");
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let mut prior = VecEnv::new(&walk, &robot, 2, &mut r).expect("env");
    let mut baseline = VecEnv::new(&paper, &robot, 2, &mut r).expect("env");
    baseline.use_baseline(&soccer_engine::baseline::Baseline::shipped(), &robot);
    assert_eq!((prior.act_len(), baseline.act_len()), (15, 12));
    assert_eq!(prior.obs_len(), 59 + 2 + 15 + 3);
    for env in [&mut prior, &mut baseline] {
        env.reset_with(0, Point::new(2.2, 0.0));
        env.reset_with(1, Point::new(-2.0, 1.5));
    }
    let mut moved = 0.0f32;
    for step in 0..750 {
        prior.step(&[[0.0f32; 15]; 2], &mut r).expect("steps");
        baseline.step(&[[0.0f32; 12]; 2], &mut r).expect("steps");
        let (a, b) = (&prior.world().states, &baseline.world().states);
        assert_eq!(a.base_pos, b.base_pos, "base positions at decision {step}");
        assert_eq!(a.q, b.q, "joint angles at decision {step}");
        assert_eq!(a.ball_pos, b.ball_pos, "ball at decision {step}");
        for i in 0..2 {
            assert_eq!(prior.obs[i][..59], baseline.obs[i][..59]);
            assert_eq!(prior.infos[i], baseline.infos[i], "episode ends");
            assert_eq!(prior.phase(i), baseline.phase(i));
        }
        moved = moved.max((a.base_pos[0][0] + 1.3).abs());
    }
    assert!(moved > 0.5, "the walking skill walked: {moved} m");
}

/// The full-region scenario with its task section changed by `tweak` and its protocol replaced
/// by `protocol` (RON), in a temporary file.
fn tweaked(
    name: &str,
    protocol: &str,
    tweak: impl Fn(&mut soccer_engine::config::scenario::TaskSpec),
) -> Scenario {
    let dir = std::env::temp_dir().join(format!("soccer_engine_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let base = std::fs::canonicalize("scenarios/full_region.ron").expect("shipped scenario");
    let mut task = Scenario::load(&base).expect("loads").spec().task.clone();
    tweak(&mut task);
    let text = format!(
        "Scenario(name: {name:?}, base: {:?}, task: {}, protocol: {protocol})",
        base.display().to_string(),
        ron::to_string(&task).expect("serialises")
    );
    let file = dir.join(format!("{name}.ron"));
    std::fs::write(&file, text).expect("write");
    let scenario = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).ok();
    scenario
}

#[test]
fn training_may_end_falls_earlier_and_skip_starts_near_the_kick_point() {
    use soccer_engine::config::num::{Positive, Share};
    use soccer_engine::config::scenario::FallSpec;
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let fall_time = |scenario: &Scenario| {
        let mut r = rng::stream(7, rng::BALL_STREAM);
        let mut env = VecEnv::new(scenario, &robot, 1, &mut r).expect("env");
        env.reset_with(0, Point::new(2.2, 0.0));
        (0..1500)
            .find_map(|_| {
                env.step(&[[0.0f32; 12]], &mut r).expect("steps");
                env.infos[0].take()
            })
            .map(|i| (i.outcome, i.time_s))
            .expect("the gait alone falls")
    };
    let strict = |t: &mut soccer_engine::config::scenario::TaskSpec| {
        t.training_fall = Some(FallSpec {
            height_share: Share::new(0.55).unwrap(),
            tilt_deg: Positive::new(20.0).unwrap(),
        });
    };
    let paper = fall_time(&tweaked("paper_fall", "Training(seed: 1)", |_| {}));
    let training = fall_time(&tweaked("training_fall", "Training(seed: 1)", strict));
    let evaluation = fall_time(&tweaked(
        "evaluation_fall",
        "Evaluation(seed: 1, trials: Count(1))",
        strict,
    ));
    assert_eq!((paper.0, training.0), (End::Fall, End::Fall));
    assert!(
        training.1 < paper.1,
        "20° ends sooner: {training:?} vs {paper:?}"
    );
    assert_eq!(evaluation, paper, "an evaluation keeps the fall rule");

    // Near-ball training draws: every p_k at least 0.6 m from the start.
    let near = |t: &mut soccer_engine::config::scenario::TaskSpec| {
        t.training_min_kick_point_m = Some(Positive::new(0.6).unwrap());
    };
    let base = Scenario::load("scenarios/near_ball.ron".as_ref()).expect("loads");
    let filtered = tweaked("near_filtered", "Training(seed: 2)", near)
        .with_ball(base.spec().ball.clone())
        .expect("ring");
    let start = Point::new(-1.3, 0.0);
    let closest = |scenario: &Scenario| {
        let mut r = rng::stream(7, rng::BALL_STREAM);
        let env = VecEnv::new(scenario, &robot, 64, &mut r).expect("env");
        (0..64)
            .map(|i| env.kick_point(i).distance(start))
            .fold(f64::INFINITY, f64::min)
    };
    assert!(
        closest(&base) < 0.6,
        "the ring alone puts some p_k near the start"
    );
    assert!(closest(&filtered) >= 0.6);
}

#[test]
fn a_moved_start_shifts_and_turns_the_robot() {
    use soccer_engine::config::scenario::RobotOffset;
    let (_, mut env, _) = full_region(2);
    let offset = RobotOffset {
        dx: 0.05,
        dy: -0.04,
        yaw: 0.05,
    };
    env.reset_moved(1, Point::new(2.2, 0.0), offset);
    let s = &env.world().states;
    let (a, b) = (s.base_pos[0], s.base_pos[1]);
    assert!(((b[0] - a[0]) - 0.05).abs() < 1e-5 && ((b[1] - a[1]) + 0.04).abs() < 1e-5);
    let yaw = |q: [f32; 4]| {
        soccer_engine::geometry::heading(bevy::math::Quat::from_xyzw(q[0], q[1], q[2], q[3]))
    };
    assert!((yaw(s.base_quat[1]) - yaw(s.base_quat[0]) - 0.05).abs() < 1e-5);
}

#[test]
fn perturbed_rounds_start_each_trial_a_little_differently() {
    let plain = Scenario::load("scenarios/fixed_positions.ron".as_ref()).expect("loads");
    let moved = Scenario::load("scenarios/fixed_positions_perturbed.ron".as_ref()).expect("loads");
    assert!(
        plain
            .start_offsets(40)
            .iter()
            .all(|o| *o == Default::default())
    );
    let offsets = moved.start_offsets(40);
    assert_eq!(offsets, moved.start_offsets(40), "seeded");
    assert_eq!(
        plain.evaluation_positions().unwrap().unwrap(),
        moved.evaluation_positions().unwrap().unwrap(),
        "the same positions"
    );
    for o in &offsets {
        assert!(o.ball.x.abs() <= 0.05 && o.ball.y.abs() <= 0.05);
        assert!(o.robot.dx.abs() <= 0.05 && o.robot.dy.abs() <= 0.05);
        assert!(o.robot.yaw.abs() <= 3f64.to_radians());
    }
    // P1's five rounds start five different ways.
    let p1: Vec<_> = (0..5).map(|k| offsets[8 * k]).collect();
    assert!(p1.windows(2).all(|w| w[0] != w[1]));
}

#[test]
fn a_physics_blow_up_resets_its_environment_is_counted_and_hands_on_no_bad_number() {
    // Two environments side by side, and the same two untouched as the reference.
    let (_, mut env, mut r) = full_region(2);
    let (_, mut reference, mut r_ref) = full_region(2);
    let actions = vec![[0.0f32; 12]; 2];
    for _ in 0..5 {
        env.step(&actions, &mut r).expect("steps");
        reference.step(&actions, &mut r_ref).expect("steps");
    }
    let last_sane = env.obs[0].clone();
    // An absurd ball speed in environment 0 (upwards, where no wall stops it): the next read-back
    // is no sane state.
    env.set_ball_velocity(0, bevy::math::Vec3::new(0.0, 0.0, 1e9));
    env.step(&actions, &mut r).expect("steps");
    reference.step(&actions, &mut r_ref).expect("steps");
    assert_eq!(env.physics_resets(), 1);
    assert!(env.dones[0], "the blown-up episode ends");
    let info = env.infos[0].take().expect("its outcome");
    assert!(info.physics_reset);
    assert_eq!(info.outcome, End::Failure);
    assert_eq!(env.rewards[0], 0.0, "the step earns nothing");
    assert_eq!(
        env.final_obs[0], last_sane,
        "the final observation is the last sane one"
    );
    assert!(
        env.obs[0].iter().all(|v| v.is_finite()),
        "the new episode starts from a sane state"
    );
    assert!(info.term_sums.iter().all(|v| v.is_finite()));
    // The other environment did not notice.
    assert!(!env.dones[1]);
    assert_eq!(env.obs[1], reference.obs[1]);
    assert_eq!(env.rewards[1], reference.rewards[1]);
    // Again, and the environment goes on stepping (a NaN read-back is refused the same way:
    // tests/sim.rs; rapier itself drops a NaN velocity set from outside).
    env.set_ball_velocity(0, bevy::math::Vec3::new(0.0, 0.0, 1e9));
    env.step(&actions, &mut r).expect("steps");
    assert_eq!(env.physics_resets(), 2);
    assert!(env.infos[0].take().is_some_and(|i| i.physics_reset));
    for _ in 0..20 {
        env.step(&actions, &mut r).expect("steps");
        assert!(env.obs.iter().flatten().all(|v| v.is_finite()));
        assert!(env.rewards.iter().all(|v| v.is_finite()));
    }
    assert_eq!(env.physics_resets(), 2);
}

#[test]
fn the_walking_prior_allocates_nothing_outside_the_physics_world_between_episode_ends() {
    // The second plays its episodes left of the goal's axis (all four here) mirrored.
    for file in [
        "scenarios/walk_prior/full_region.ron",
        "tests/fixtures/train/mirror_walker.ron",
    ] {
        let scenario = Scenario::load(file.as_ref()).expect("loads");
        let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
        let mut r = rng::stream(7, rng::BALL_STREAM);
        let mut env = VecEnv::new(&scenario, &robot, 4, &mut r).expect("env");
        for (i, x) in [2.2, 3.0, 4.0, 5.0].into_iter().enumerate() {
            env.reset_with(i, Point::new(x, 1.0));
        }
        let mirrored = file.contains("mirror");
        assert!((0..4).all(|i| env.mirrored(i) == mirrored), "{file}");
        let actions = vec![vec![0.0f32; env.act_len()]; 4];
        let (all, physics) = allocations_in_window(&mut env, |env| {
            env.step(&actions, &mut r).expect("steps");
        });
        assert_eq!(
            all - physics,
            0,
            "walking-skill and task-code allocations in 20 decisions of 4 environments ({file})"
        );
    }
}
