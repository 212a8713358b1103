use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::task::env::VecEnv;
use soccer_engine::task::mirror;

fn env(scenario: &str) -> (VecEnv, soccer_engine::rng::ChaCha8Rng) {
    let scenario = Scenario::load(std::path::Path::new(scenario)).expect("loads");
    let robot = soccer_engine::robot::Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("r1");
    let mut r = soccer_engine::rng::stream(5, soccer_engine::rng::BALL_STREAM);
    let env = VecEnv::new(&scenario, &robot, 2, &mut r).expect("env");
    (env, r)
}

#[test]
fn a_mirrored_episode_reads_and_drives_the_reflection_of_its_mirror_image() {
    // With mirror_left the ball left of the axis is mirrored, with mirror_right the right one.
    for (fixture, mirrored_y) in [
        ("tests/fixtures/train/mirror_first_step.ron", 1.2),
        ("tests/fixtures/train/mirror_first_step_right.ron", -1.2),
    ] {
        let (mut env, r) = env(fixture);
        // Environment 0's ball on the mirrored side, environment 1's its image.
        env.reset_with(0, Point::new(1.8, mirrored_y));
        env.reset_with(1, Point::new(1.8, -mirrored_y));
        assert!(env.mirrored(0) && !env.mirrored(1), "{fixture}");
        // The policy of environment 0 reads what that of environment 1 reads, value for value.
        assert_eq!(env.obs[0], env.obs[1], "{fixture}");
        let actions = vec![vec![0.0; env.act_len()]; 2];
        let mut rs = vec![r.clone(), r.clone()];
        env.step_each(&actions, &mut rs).expect("steps");
        // From the same (reflected) start, the rules and the walking skill give environment 0
        // the reflection of environment 1's joint targets: the legs swapped, roll and yaw
        // negated.
        let (mirrored, plain) = (env.joint_targets(0), env.joint_targets(1));
        assert_eq!(mirrored, mirror::legs(&plain), "{fixture}");
        assert!(
            mirrored
                .iter()
                .zip(&plain)
                .any(|(a, b)| (a - b).abs() > 1e-3),
            "the targets differ between the sides: {mirrored:?} {plain:?}"
        );
    }
}

#[test]
fn mirroring_one_side_plays_the_other_as_before_and_strips_into_the_first_shipped_file() {
    // `engine eval` of the pair at 4 s.
    let run = |policy: &str, extra: &[&str]| {
        let mut args = vec![
            "eval",
            "tests/fixtures/eval/mirror_pair.ron",
            "--policy",
            policy,
        ];
        args.extend_from_slice(&["--time-limit", "4"]);
        args.extend_from_slice(extra);
        crate::util::engine(&args)
    };
    let eval = |policy: &str, extra: &[&str]| {
        let o = run(policy, extra);
        assert!(o.status.success(), "{}", crate::util::stderr(&o));
        crate::util::stdout(&o)
            .lines()
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let control = "policies/candidates/skill_kick_control_seed1.bin";
    let kick = ["--kick", "policies/skill_kick.bin"];
    let plain = eval(control, &kick);
    let mirrored = eval(control, &[&kick[..], &["--mirror-left"]].concat());
    assert_eq!(plain.len(), 3, "a header and two trials: {plain:?}");
    // The trial right of the axis (y < 0) is untouched, and the left one with --mirror-right.
    assert_eq!(plain[2], mirrored[2]);
    let right = eval(control, &[&kick[..], &["--mirror-right"]].concat());
    assert_eq!(plain[1], right[1]);
    // Refused with exit status 2: the stderr.
    let refused = |policy: &str, flags: &[&str]| {
        let o = run(policy, flags);
        assert_eq!(o.status.code(), Some(2), "{}", crate::util::stderr(&o));
        crate::util::stderr(&o)
    };
    refused(control, &["--mirror-left", "--mirror-right"]);
    // The first shipped file is that policy with that kick, mirrored (`engine strip --kick
    // --mirror-left`), and plays as the flags do.
    assert_eq!(
        eval("policies/candidates/skill_shooter_first.bin", &[]),
        mirrored
    );
    // A policy on the gait prior has no walk prior to mirror.
    let gait = refused("policies/cosine_prior.bin", &["--mirror-left"]);
    assert!(gait.contains("--mirror-left"), "{gait}");
}
