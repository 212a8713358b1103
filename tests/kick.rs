use soccer_engine::bench::kick::{KickSetup, draw_starts};
use soccer_engine::config::Scenario;
use soccer_engine::geometry::{Point, wrap_angle};

use crate::util::{engine, stderr, stdout};

fn setup(kicks: usize) -> KickSetup {
    KickSetup {
        kicks,
        seed: 3,
        spread: soccer_engine::task::KickStartSpread {
            back_m: 0.0,
            lateral_m: 0.05,
            along_m: 0.1,
            heading_deg: 5.0,
        },
        deadline_s: 6.0,
        follow_s: 4.0,
        envs: 8,
        threads: 1,
    }
}

#[test]
fn kicks_start_on_the_behind_ball_point_facing_the_goal_within_the_drawn_errors() {
    let scenario = Scenario::load(std::path::Path::new("scenarios/eval_200.ron")).expect("loads");
    let goal = Point::new(7.0, 0.0);
    let starts = draw_starts(&scenario, &setup(50)).expect("draws");
    assert_eq!(starts.len(), 50);
    for k in &starts {
        let shot = (goal.y - k.ball.y).atan2(goal.x - k.ball.x);
        let (c, s) = (shot.cos(), shot.sin());
        let (dx, dy) = (k.ball.x - k.robot.x, k.ball.y - k.robot.y);
        let (ahead, side) = (c * dx + s * dy, -s * dx + c * dy);
        assert!(
            (ahead - 0.65).abs() <= 0.1 + 1e-9,
            "{ahead} m behind the ball"
        );
        assert!(side.abs() <= 0.05 + 1e-9, "{side} m off the line");
        assert!(wrap_angle(k.yaw - shot).abs() <= 5f64.to_radians() + 1e-9);
    }
    // Seeded: the same seed draws the same starts, another seed others.
    assert_eq!(starts, draw_starts(&scenario, &setup(50)).unwrap());
    let other = KickSetup {
        seed: 4,
        ..setup(50)
    };
    assert_ne!(starts, draw_starts(&scenario, &other).unwrap());
}

#[test]
fn bench_kick_measures_the_shot_and_does_not_depend_on_waves_or_threads() {
    let dir = std::env::temp_dir().join(format!("soccer_bench_kick_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let run = |name: &str, envs: &str, threads: &str| {
        let out = dir.join(name);
        let o = engine(&[
            "bench",
            "kick",
            "scenarios/eval_200.ron",
            "--baseline",
            "--kicks",
            "4",
            "--envs",
            envs,
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        (stdout(&o), std::fs::read_to_string(out).expect("rows"))
    };
    let (text, rows) = run("a.csv", "4", "1");
    for line in [
        "touched",
        "ball speed",
        "direction",
        "on target",
        "goals",
        "falls",
    ] {
        assert!(text.contains(line), "`{line}` in\n{text}");
    }
    let lines: Vec<&str> = rows.lines().collect();
    assert_eq!(lines.len(), 5, "a header and a row per kick:\n{rows}");
    assert!(lines[0].starts_with("index,x,y,touch_s,speed_m_s,direction_error_deg"));
    // The walker, started 0.65 m behind the ball and facing the goal, walks into it.
    let touched: Vec<Vec<&str>> = lines[1..]
        .iter()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| !f[3].is_empty())
        .collect();
    assert!(!touched.is_empty(), "no kick touched the ball:\n{rows}");
    for f in &touched {
        let speed: f64 = f[4].parse().expect("a speed");
        assert!(speed > 0.2, "a touched ball moves: {speed} m/s");
    }
    // Kicks in other waves and threads: the same rows.
    let (_, again) = run("b.csv", "1", "2");
    assert_eq!(rows, again);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_kick_refuses_a_bad_count() {
    let o = engine(&[
        "bench",
        "kick",
        "scenarios/eval_200.ron",
        "--baseline",
        "--kicks",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--kicks"), "{}", stderr(&o));
}

/// `n` environments of `scenario` with the R1, drawing from seed 5's ball stream.
fn drill_env(
    scenario: &str,
    n: usize,
) -> (
    soccer_engine::task::env::VecEnv,
    soccer_engine::rng::ChaCha8Rng,
) {
    let scenario = Scenario::load(std::path::Path::new(scenario)).expect("loads");
    let robot = soccer_engine::robot::Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("r1");
    let mut r = soccer_engine::rng::stream(5, soccer_engine::rng::BALL_STREAM);
    let env = soccer_engine::task::env::VecEnv::new(&scenario, &robot, n, &mut r).expect("env");
    (env, r)
}

#[test]
fn a_kick_drill_starts_near_the_behind_ball_point_and_ends_with_the_first_attempt() {
    use soccer_engine::task::rewards::End;
    let (mut env, mut r) = drill_env("scenarios/skill_prior/kick_drill.ron", 4);
    let goal = Point::new(7.0, 0.0);
    let check_start = |env: &soccer_engine::task::env::VecEnv, i: usize| {
        let s = &env.world().states;
        let (b, p) = (s.ball_pos[i], s.base_pos[i]);
        let ball = Point::new(f64::from(b[0]), f64::from(b[1]));
        let shot = (goal.y - ball.y).atan2(goal.x - ball.x);
        let (c, n) = (shot.cos(), shot.sin());
        let (dx, dy) = (ball.x - f64::from(p[0]), ball.y - f64::from(p[1]));
        let (behind, side) = (c * dx + n * dy, -n * dx + c * dy);
        // 0.65 m (Eq. 3) and 0.2 m back, ±0.15 m along, ±0.12 m sideways (kick_drill.ron); a
        // few centimetres for the base's origin against the robot's placement.
        assert!(
            (behind - 0.85).abs() <= 0.15 + 0.03,
            "{behind} m behind the ball"
        );
        assert!(side.abs() <= 0.12 + 0.03, "{side} m off the shot line");
    };
    for i in 0..env.len() {
        check_start(&env, i);
    }
    let actions = vec![vec![0.0; env.act_len()]; env.len()];
    let (mut ended, mut touched) = (0, 0);
    for _ in 0..2000 {
        env.step(&actions, &mut r).expect("steps");
        for i in 0..env.len() {
            if let Some(info) = env.infos[i].take() {
                // The episode ends as its second attempt would begin, or before.
                assert!(info.attempts <= 2, "{} attempts", info.attempts);
                assert_eq!(info.outcome == End::Failure, info.attempts == 2, "{info:?}");
                assert!(info.time_s <= 8.0 + 1e-9);
                ended += 1;
                touched += usize::from(info.touches > 0);
                check_start(&env, i);
            }
        }
        if ended >= 8 {
            break;
        }
    }
    assert!(ended >= 8, "{ended} drill episodes ended");
    assert!(
        touched >= 4,
        "the rules kick in most drills: {touched} of {ended}"
    );
}

#[test]
fn kick_and_approach_policies_play_their_phases_in_place_of_the_actions_given() {
    use soccer_engine::task::kick::kick_phase;
    let (mut played, mut ra) = drill_env("tests/fixtures/kick_policy_drill.ron", 2);
    let (mut plain, mut rb) = drill_env("scenarios/skill_prior/kick_drill.ron", 2);
    let read = |path: &str| {
        soccer_engine::rl::checkpoint::read(path.as_ref())
            .expect("reads")
            .policy(&burn::tensor::Device::flex())
            .expect("a policy")
    };
    let kick = read("policies/candidates/kick_drill_seed1.bin");
    let approach = read("policies/candidates/skill_kick_control_seed1.bin");
    let given = vec![vec![0.3; played.act_len()]; 2];
    let (mut kicked, mut approached) = (0, 0);
    for _ in 0..600 {
        // What the two policies do, done by hand: the actions given are never played.
        let by_hand: Vec<Vec<f32>> = (0..2)
            .map(|i| {
                if kick_phase(plain.phase(i)) {
                    kicked += 1;
                    kick.act(&plain.obs[i], 1)
                } else {
                    approached += 1;
                    approach.act(&plain.obs[i], 1)
                }
            })
            .collect();
        played.step(&given, &mut ra).expect("steps");
        plain.step(&by_hand, &mut rb).expect("steps");
        assert_eq!(played.obs, plain.obs);
        assert_eq!(played.rewards, plain.rewards);
    }
    assert!(
        kicked > 50 && approached > 50,
        "{kicked} kick and {approached} other decisions"
    );
}

#[test]
fn eval_kick_plays_a_kick_policy_and_refuses_one_of_another_layout() {
    let policy = "policies/candidates/skill_kick_control_seed1.bin";
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "scenarios/fixed_positions.ron",
            "--policy",
            policy,
            "--time-limit",
            "8",
        ];
        args.extend_from_slice(extra);
        engine(&args)
    };
    let alone = eval(&[]);
    assert!(alone.status.success(), "{}", stderr(&alone));
    // The policy kicking for itself plays its own mean actions: the very same trials.
    let itself = eval(&["--kick", policy]);
    assert!(itself.status.success(), "{}", stderr(&itself));
    assert_eq!(stdout(&alone), stdout(&itself));
    assert!(
        stdout(&alone).lines().skip(1).any(|r| r.ends_with(",1")),
        "some trials reach a kick: {}",
        stdout(&alone)
    );
    // A shooting policy of another layout cannot kick for it.
    let other = eval(&["--kick", "policies/walk_prior.bin"]);
    assert_eq!(other.status.code(), Some(2), "{}", stderr(&other));
    assert!(
        stderr(&other).contains("trained on another layout"),
        "{}",
        stderr(&other)
    );
}

#[test]
fn strip_kick_writes_a_policy_that_plays_as_eval_kick_does_and_refuses_another_layout() {
    let dir = std::env::temp_dir().join(format!("soccer_strip_kick_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let control = "policies/candidates/skill_kick_control_seed1.bin";
    let kick = "policies/skill_kick.bin";
    let bundled = dir.join("bundled.bin");
    let bundled_s = bundled.to_string_lossy().into_owned();
    let o = engine(&["strip", control, "--kick", kick, "--out", &bundled_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", "scenarios/fixed_positions.ron", "--time-limit", "8"];
        args.extend_from_slice(extra);
        engine(&args)
    };
    let alone = eval(&["--policy", &bundled_s]);
    let by_flag = eval(&["--policy", control, "--kick", kick]);
    assert!(alone.status.success(), "{}", stderr(&alone));
    assert!(by_flag.status.success(), "{}", stderr(&by_flag));
    assert_eq!(stdout(&alone), stdout(&by_flag));
    let stored = soccer_engine::rl::checkpoint::read(&bundled).expect("reads");
    let layout = stored.header.layout.expect("a shooting layout");
    let soccer_engine::control::Prior::Walk(w) = &layout.actions.prior else {
        panic!("a walk prior: {layout:?}");
    };
    assert_eq!(w.kick.as_deref(), Some(kick));
    // A kick of another layout is refused, and nothing is written.
    let refused = dir.join("refused.bin");
    let refused_s = refused.to_string_lossy().into_owned();
    let o = engine(&[
        "strip",
        control,
        "--kick",
        "policies/walk_prior.bin",
        "--out",
        &refused_s,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("trained on another layout"),
        "{}",
        stderr(&o)
    );
    assert!(!refused.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_curriculum_stage_kicks_with_an_earlier_stage_and_resumes_to_the_same_run() {
    let dir = std::env::temp_dir().join(format!("soccer_tiny_kick_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let out_dir = dir.to_string_lossy().into_owned();
    let curriculum = "tests/fixtures/curricula/tiny_kick.ron";
    let out = engine(&["run", curriculum, "--out", &out_dir]);
    assert!(out.status.success(), "{}", stderr(&out));
    let drill = dir.join("drill/checkpoint.bin");
    let stored = soccer_engine::rl::checkpoint::read(&dir.join("shooter/checkpoint.bin"))
        .expect("the shooter's checkpoint");
    let layout = stored.header.layout.expect("a shooting layout");
    let soccer_engine::control::Prior::Walk(w) = &layout.actions.prior else {
        panic!("a walk prior: {layout:?}");
    };
    assert_eq!(w.kick.as_deref(), Some(drill.to_string_lossy().as_ref()));
    assert_eq!(
        w.kick_sha256,
        Some(soccer_engine::config::sha256_file_hex(&drill).expect("reads"))
    );
    assert!(
        dir.join("eval/rows.csv").is_file(),
        "the kicking shooter was evaluated"
    );
    // The stage's settings name the drill's checkpoint by its digest: a resume finds them the same.
    let again = engine(&["run", curriculum, "--resume", &out_dir]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(!stderr(&again).contains("update 1/"), "{}", stderr(&again));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_kick_drill_with_a_hold_runs_that_long_into_the_second_attempt() {
    use soccer_engine::task::phases::Phase;
    use soccer_engine::task::rewards::End;
    let (mut env, mut r) = drill_env("scenarios/skill_prior/kick_drill_hold.ron", 4);
    let actions = vec![vec![0.0; env.act_len()]; env.len()];
    let mut held = 0;
    for _ in 0..4000 {
        env.step(&actions, &mut r).expect("steps");
        for i in 0..env.len() {
            let Some(info) = env.infos[i].take() else {
                continue;
            };
            if info.outcome != End::Failure {
                continue;
            }
            // It ended 3 s (kick_drill_hold.ron) into its second attempt, not as it began.
            let second = info
                .phases
                .iter()
                .find(|c| c.to == Phase::MoveToKickPoint)
                .expect("a second attempt");
            assert_eq!(info.attempts, 2, "{info:?}");
            let into = info.time_s - second.t;
            assert!((3.0..3.0 + 0.021).contains(&into), "{into} s into it");
            held += 1;
        }
        if held >= 2 {
            break;
        }
    }
    assert!(held >= 2, "{held} drills ended after their hold");
}
