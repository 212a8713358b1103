use soccer_engine::bench::walk::{Family, Summary, WalkSetup, draw_commands, draw_lead_ins, walk};
use soccer_engine::config::locomotion::Locomotion;
use soccer_engine::config::num::Bounds;
use soccer_engine::config::source::Source;
use soccer_engine::locomotion::{LocoEnv, Skill};
use soccer_engine::rng;
use soccer_engine::robot::Robot;
use soccer_engine::walk::WalkGains;

use crate::util::{display, engine, log_rows_without_timing, stderr, stdout};

const TINY: &str = "tests/fixtures/locomotion/tiny.ron";

fn r1() -> Robot {
    Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("robot")
}

fn tiny() -> Locomotion {
    Locomotion::load(TINY.as_ref()).expect("loads")
}

/// The fixture with `old` replaced by `new` in its text.
fn tiny_with(old: &str, new: &str) -> Locomotion {
    let text = std::fs::read_to_string(TINY).expect("fixture");
    assert!(text.contains(old), "{old}");
    Locomotion::from_source(&Source::from_text(TINY, text.replace(old, new))).expect("loads")
}

#[test]
fn a_locomotion_task_validates_trains_two_updates_and_resumes_exactly() {
    let ok = engine(&["validate", TINY]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert_eq!(stdout(&ok).trim(), format!("ok {TINY}"));
    let base = std::env::temp_dir().join(format!("soccer_loco_{}", std::process::id()));
    let (whole, split) = (base.join("whole"), base.join("split"));
    let (w, s) = (display(&whole), display(&split));
    let out = engine(&["train", TINY, "--out", &w]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("trained 2 updates"),
        "{}",
        stdout(&out)
    );
    let first = engine(&["train", TINY, "--out", &s, "--steps", "64"]);
    assert!(first.status.success(), "{}", stderr(&first));
    let rest = engine(&["train", TINY, "--resume", &s, "--steps", "128"]);
    assert!(rest.status.success(), "{}", stderr(&rest));
    let rows = log_rows_without_timing(&whole);
    assert_eq!(rows.len(), 3, "header and two updates");
    assert!(rows[0].contains("term_track_lin_vel") && rows[0].contains("term_fall"));
    assert_eq!(
        rows,
        log_rows_without_timing(&split),
        "one update, a resume and another: the log of the run that went on"
    );
    // The policy is bound to its locomotion layout: the shooting task refuses it.
    let shooting = engine(&[
        "train",
        "tests/fixtures/train/tiny.ron",
        "--init-from",
        &display(&whole.join("checkpoint.bin")),
        "--out",
        &display(&base.join("shooting")),
    ]);
    assert!(!shooting.status.success());
    assert!(
        stderr(&shooting).contains("the stored policy"),
        "{}",
        stderr(&shooting)
    );
    // It walks on command, and bench walk measures it.
    let ckpt = display(&whole.join("checkpoint.bin"));
    let walked = engine(&["walk", "--skill", &ckpt, "--vx", "0.9", "--seconds", "0.5"]);
    assert!(
        stderr(&walked).contains("--vx 0.9 lies outside the range the skill was trained on"),
        "{}",
        stderr(&walked)
    );
    assert!(stdout(&walked).contains("m ahead"), "{}", stdout(&walked));
    let bench = engine(&[
        "bench",
        "walk",
        "--skill",
        &ckpt,
        "--commands",
        "3",
        "--seconds",
        "1",
        "--settle",
        "0.5",
        "--pushes",
        "0.3,0.5",
    ]);
    assert!(bench.status.success(), "{}", stderr(&bench));
    assert!(stdout(&bench).contains("falls "), "{}", stdout(&bench));
    // An episode of it played again: its commands and pushes drawn as training draws them.
    let json = display(&base.join("episode.json"));
    let replayed = engine(&[
        "replay", TINY, "--policy", &ckpt, "--trial", "1", "--out", &json,
    ]);
    assert!(replayed.status.success(), "{}", stderr(&replayed));
    assert!(
        stdout(&replayed).contains("episode 1: "),
        "{}",
        stdout(&replayed)
    );
    let t = soccer_engine::replay::Trajectory::from_json(
        &std::fs::read_to_string(&json).expect("written"),
    )
    .expect("a trajectory");
    assert!(t.is_locomotion());
    assert!(
        t.steps.iter().filter(|s| s.push.is_some()).count() >= 5,
        "a push every 0.1 s"
    );
    let commands: std::collections::BTreeSet<String> =
        t.steps.iter().map(|s| format!("{:?}", s.command)).collect();
    assert!(commands.len() > 5, "a command every 0.1 s: {commands:?}");
    let gif = display(&base.join("episode.gif"));
    let drawn = engine(&[
        "replay", TINY, "--policy", &ckpt, "--trial", "1", "--out", &gif,
    ]);
    assert!(drawn.status.success(), "{}", stderr(&drawn));
    // The rule-driven baseline walks on it: its rules command, the skill walks.
    let rules = engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--baseline",
        "--walk-skill",
        &ckpt,
        "--time-limit",
        "0.5",
    ]);
    assert!(rules.status.success(), "{}", stderr(&rules));
    assert_eq!(stdout(&rules).lines().count(), 1 + 40, "{}", stdout(&rules));
    let not_a_skill = engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--baseline",
        "--walk-skill",
        "policies/walk_prior.bin",
    ]);
    assert_eq!(not_a_skill.status.code(), Some(2));
    assert!(
        stderr(&not_a_skill).contains("not a locomotion policy"),
        "{}",
        stderr(&not_a_skill)
    );
    // A shooter trains on it: the walk prior's agents walk on the skill, and its policy plays.
    let root = env!("CARGO_MANIFEST_DIR");
    let shooter = base.join("on_skill.ron");
    std::fs::write(
        &shooter,
        std::fs::read_to_string("tests/fixtures/train/tiny_on_skill.ron")
            .expect("fixture")
            .replace("ROOT", root)
            .replace("SKILL", &display(&whole.join("checkpoint.bin"))),
    )
    .expect("write");
    let trained = engine(&[
        "train",
        &display(&shooter),
        "--out",
        &display(&base.join("sh")),
    ]);
    assert!(trained.status.success(), "{}", stderr(&trained));
    let played = engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--policy",
        &display(&base.join("sh/checkpoint.bin")),
        "--time-limit",
        "0.5",
    ]);
    assert!(played.status.success(), "{}", stderr(&played));
    let resolved = std::fs::read_to_string(base.join("sh/scenario.ron")).expect("resolved");
    assert!(resolved.contains("skill_sha256:"), "{resolved}");
    // The shooter is bound to that very skill: another file at its path is refused.
    let skill = display(&whole.join("checkpoint.bin"));
    let stripped = engine(&["strip", &skill, "--out", &skill]);
    assert!(stripped.status.success(), "{}", stderr(&stripped));
    let changed = engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--policy",
        &display(&base.join("sh/checkpoint.bin")),
        "--time-limit",
        "0.5",
    ]);
    assert!(!changed.status.success());
    assert!(
        stderr(&changed).contains("the file changed since"),
        "{}",
        stderr(&changed)
    );
    std::fs::remove_dir_all(&base).ok();
}

/// Every environment's base position and command after each of `decisions` decisions of zero
/// actions, environment `i` drawing from the stream of `seed` and `i`.
fn trace(task: &Locomotion, seed: u64, decisions: usize) -> Vec<([f32; 3], [f32; 3])> {
    let mut env = LocoEnv::new(task, &r1(), 2);
    let mut rngs: Vec<_> = (0..2)
        .map(|i| rng::env_stream(seed, rng::BALL_STREAM, i))
        .collect();
    env.reset_all(&mut rngs);
    let zero = [0.0f32; 12];
    let mut out = Vec::new();
    for _ in 0..decisions {
        env.step_each(&[&zero, &zero], &mut rngs);
        for i in 0..2 {
            out.push((env.world().states.base_pos[i], env.command(i)));
        }
    }
    out
}

#[test]
fn pushes_and_command_draws_are_seeded_and_reproducible() {
    let task = tiny();
    let a = trace(&task, 5, 40);
    assert_eq!(a, trace(&task, 5, 40), "the same seed, the same walk");
    assert_ne!(a, trace(&task, 6, 40), "another seed, other draws");
    // A command lasts 0.1 s (5 decisions): many commands in 0.8 s, the same in both runs.
    let commands: std::collections::BTreeSet<String> =
        a.iter().map(|(_, c)| format!("{c:?}")).collect();
    assert!(commands.len() >= 8, "{commands:?}");
    // A push of exactly 1 m/s: the base's horizontal velocity jumps by it in the step it comes.
    let pushed = tiny_with("speed_m_s: (0.2, 0.4)", "speed_m_s: (1.0, 1.0)");
    let calm = tiny_with("every_s: 0.1,", "every_s: 100.0,");
    let first_step = |task: &Locomotion| {
        let mut env = LocoEnv::new(task, &r1(), 1);
        env.script_commands();
        let mut rngs = vec![rng::env_stream(9, rng::BALL_STREAM, 0)];
        env.reset_all(&mut rngs);
        let zero = [0.0f32; 12];
        // 0.1 s is five decisions of two physics steps: the push comes after the tenth step.
        for _ in 0..5 {
            env.step_each(&[&zero], &mut rngs);
        }
        let v = env.world().states.base_linvel[0];
        (v[0], v[1])
    };
    let (p, c) = (first_step(&pushed), first_step(&calm));
    let jump = (p.0 - c.0).hypot(p.1 - c.1);
    assert!(
        (jump - 1.0).abs() < 0.05,
        "a 1 m/s push changed the speed by {jump} m/s"
    );
}

/// The decisions (of `decisions`, one environment) after which the robot was pushed.
fn push_decisions(task: &Locomotion, seed: u64, decisions: usize) -> Vec<usize> {
    let mut env = LocoEnv::new(task, &r1(), 1);
    let mut rngs = vec![rng::env_stream(seed, rng::BALL_STREAM, 0)];
    env.reset_all(&mut rngs);
    let zero = [0.0f32; 12];
    (0..decisions)
        .filter(|_| {
            env.step_each(&[&zero], &mut rngs);
            env.last_push(0).is_some()
        })
        .collect()
}

#[test]
fn pushes_at_drawn_gaps_fall_within_their_range_at_seeded_phases() {
    let fixed = tiny();
    let drawn = tiny_with(
        "pushes: (every_s: 0.1,",
        "pushes: (every_s: 0.1, every_max_s: 0.3,",
    );
    // A decision is 0.02 s: a push every 0.1 s comes after every fifth decision (within the
    // first episode of 1 s: a new episode starts its pushes' clock again).
    let every = push_decisions(&fixed, 3, 48);
    let gaps = |d: &[usize]| d.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>();
    assert_eq!(every.first(), Some(&4));
    assert!(gaps(&every).iter().all(|&g| g == 5), "{every:?}");
    // Drawn in [0.1, 0.3] s: gaps of 5 to 15 decisions, not all alike, the same for a seed.
    let a = push_decisions(&drawn, 3, 48);
    assert!(a.len() >= 3, "{a:?}");
    let g = gaps(&a);
    assert!(g.iter().all(|&g| (5..=15).contains(&g)), "{a:?}");
    assert!(g.iter().any(|&x| x != g[0]), "{a:?}");
    assert_eq!(
        a,
        push_decisions(&drawn, 3, 48),
        "the same seed, the same pushes"
    );
    assert_ne!(a, push_decisions(&drawn, 4, 48), "another seed, other gaps");
}

#[test]
fn residuals_switched_off_while_standing_leave_the_walker_to_stand_alone() {
    const STEPPING: &str = "tests/fixtures/locomotion/tiny_stepping.ron";
    // No pushes: the walker stands still under a stand command.
    let calm = |path: &str| {
        let text = std::fs::read_to_string(path)
            .expect("fixture")
            .replace("every_s: 0.1,", "every_s: 100.0,");
        Locomotion::from_source(&Source::from_text(path, text)).expect("loads")
    };
    // Base positions over 20 decisions of a stand command, with full actions or none.
    let stand = |task: &Locomotion, action: f32| {
        let mut env = LocoEnv::new(task, &r1(), 1);
        env.script_commands();
        let mut rngs = vec![rng::env_stream(4, rng::BALL_STREAM, 0)];
        env.reset_all(&mut rngs);
        let a = [action; 12];
        (0..20)
            .map(|_| {
                env.step_each(&[&a], &mut rngs);
                env.world().states.base_pos[0]
            })
            .collect::<Vec<_>>()
    };
    let (on, off) = (calm(TINY), calm(STEPPING));
    assert_eq!(
        stand(&off, 1.0),
        stand(&off, 0.0),
        "the walker stands alone"
    );
    assert_ne!(
        stand(&on, 1.0),
        stand(&on, 0.0),
        "residuals move a standing robot"
    );

    // A policy trained with them on starts a run with them off; a resume needs the same layout.
    let base = std::env::temp_dir().join(format!("soccer_stand_res_{}", std::process::id()));
    let (first, second) = (display(&base.join("first")), display(&base.join("second")));
    let out = engine(&["train", TINY, "--out", &first]);
    assert!(out.status.success(), "{}", stderr(&out));
    let started = engine(&[
        "train",
        STEPPING,
        "--init-from",
        &display(&base.join("first/checkpoint.bin")),
        "--out",
        &second,
    ]);
    assert!(started.status.success(), "{}", stderr(&started));
    // Another walker's gains: the same networks on the same inputs, so it may start there too.
    let apart = std::fs::canonicalize("assets/walking/r1_walk_apart.ron").expect("gains");
    let other = base.join("other_walker.ron");
    let text = std::fs::read_to_string(TINY).expect("fixture");
    std::fs::write(
        &other,
        text.replace("../../../assets/walking/r1_walk.ron", &display(&apart)),
    )
    .expect("written");
    let moved = engine(&[
        "train",
        &display(&other),
        "--init-from",
        &display(&base.join("first/checkpoint.bin")),
        "--out",
        &display(&base.join("third")),
    ]);
    assert!(moved.status.success(), "{}", stderr(&moved));
    let resumed = engine(&["train", STEPPING, "--resume", &first, "--steps", "192"]);
    assert!(!resumed.status.success());
    assert!(
        stderr(&resumed).contains("refusing to resume a changed configuration"),
        "{}",
        stderr(&resumed)
    );
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn randomised_physics_is_drawn_per_episode_from_the_seed_and_changes_the_walk() {
    let pushes = "pushes: (every_s: 0.1, speed_m_s: (0.2, 0.4)),";
    let with = |r: &str| tiny_with(pushes, &format!("{pushes} randomisation: ({r}),"));
    let all =
        with("foot_friction: (0.4, 1.2), link_mass_scale: (0.8, 1.2), payload_kg: (0.0, 5.0)");
    let a = trace(&all, 5, 40);
    assert_eq!(a, trace(&all, 5, 40), "the same seed, the same robots");
    assert_ne!(
        a,
        trace(&tiny(), 5, 40),
        "randomised physics walks otherwise"
    );
    let slippery = with("foot_friction: (0.05, 0.06)");
    let grippy = with("foot_friction: (1.5, 1.6)");
    assert_ne!(
        trace(&slippery, 5, 40),
        trace(&grippy, 5, 40),
        "friction counts"
    );

    // Masses: each environment its own, within the ranges, taken at the next step.
    let model_mass: f32 = r1().model.bodies.iter().map(|b| b.mass as f32).sum();
    let masses = |task: &Locomotion, seed: u64| {
        let mut env = LocoEnv::new(task, &r1(), 2);
        let mut rngs: Vec<_> = (0..2)
            .map(|i| rng::env_stream(seed, rng::BALL_STREAM, i))
            .collect();
        env.reset_all(&mut rngs);
        env.step_each(&[&[0.0; 12], &[0.0; 12]], &mut rngs);
        [env.world().robot_mass(0), env.world().robot_mass(1)]
    };
    let nominal = masses(&tiny(), 5);
    for m in nominal {
        assert!(
            (m - model_mass).abs() < 1e-3 * model_mass,
            "{m} against {model_mass}"
        );
    }
    let heavy = with("payload_kg: (4.0, 5.0)");
    for m in masses(&heavy, 5) {
        assert!(m > model_mass + 3.99 && m < model_mass + 5.01, "{m}");
    }
    let scaled = masses(&with("link_mass_scale: (0.8, 1.2)"), 5);
    assert_ne!(scaled[0], scaled[1], "each environment draws its own");
    for m in scaled {
        assert!(
            m > 0.8 * model_mass && m < 1.2 * model_mass && m != model_mass,
            "{m}"
        );
    }
    assert_eq!(scaled, masses(&with("link_mass_scale: (0.8, 1.2)"), 5));
}

#[test]
fn a_scripted_command_sequence_is_tracked_within_its_figures() {
    // The hand-written walker on four scripted commands of 6 s, measured after 2 s: forward,
    // sideways, a turn in place and a stand.
    let gains = WalkGains::load("assets/walking/r1_walk.ron".as_ref()).expect("gains");
    let b = |lo, hi| Bounds::new(lo, hi).expect("range");
    let setup = WalkSetup {
        commands: 4,
        seconds: 6.0,
        settle: 2.0,
        seed: 1,
        ranges: [b(-0.3, 0.5), b(-0.3, 0.3), b(-1.0, 1.0)],
        stand_share: 0.0,
        pushes: None,
        lead_in: None,
    };
    let commands = [[0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.5], [0.0; 3]];
    let trials = walk(&Skill::Walker(gains), &r1(), &setup, &commands, &[], 2);
    let families: Vec<Family> = trials.iter().map(|t| t.family).collect();
    assert_eq!(
        families,
        [Family::Forward, Family::Side, Family::Turn, Family::Stand]
    );
    for t in &trials {
        assert!(t.fell_at.is_none(), "{t:?}");
        // The walker drifts on a turn in place: about 0.13 m/s.
        assert!(
            t.speed_error() < 0.15,
            "speed error {:.3} m/s: {t:?}",
            t.speed_error()
        );
        assert!(
            t.yaw_rate_error() < 0.15,
            "yaw error {:.3}: {t:?}",
            t.yaw_rate_error()
        );
    }
    assert!(trials[0].ahead > 1.3, "0.3 m/s for 6 s: {:?}", trials[0]);
    assert!(trials[2].turned > 2.0, "0.5 rad/s for 6 s: {:?}", trials[2]);
    let all = Summary::of(&trials);
    assert_eq!((all.trials, all.falls), (4, 0));
    // The same commands on one thread give the same figures.
    let gains = WalkGains::load("assets/walking/r1_walk.ron".as_ref()).expect("gains");
    assert_eq!(
        walk(&Skill::Walker(gains), &r1(), &setup, &commands, &[], 1),
        trials
    );
}

#[test]
fn a_lead_in_starts_each_command_from_walking() {
    // The hand-written walker asked for 0.3 m/s forward for 0.6 s: from standing it first
    // shifts its weight and ramps up (1 m/s²), after 4 s of walking that same command it walks
    // on at once.
    let gains = || WalkGains::load("assets/walking/r1_walk.ron".as_ref()).expect("gains");
    let b = |lo, hi| Bounds::new(lo, hi).expect("range");
    let ranges = [b(-0.3, 0.5), b(-0.3, 0.3), b(-1.0, 1.0)];
    let mut setup = WalkSetup {
        commands: 3,
        seconds: 0.6,
        settle: 0.0,
        seed: 3,
        ranges,
        stand_share: 0.5,
        pushes: None,
        lead_in: None,
    };
    assert!(draw_lead_ins(&setup).is_empty());
    let forward = [[0.3, 0.0, 0.0]];
    let still = walk(&Skill::Walker(gains()), &r1(), &setup, &forward, &[], 1)[0];
    setup.lead_in = Some((4.0, ranges));
    let moving = walk(
        &Skill::Walker(gains()),
        &r1(),
        &setup,
        &forward,
        &forward,
        1,
    )[0];
    assert!(still.fell_at.is_none() && moving.fell_at.is_none());
    assert!(
        moving.ahead > 2.0 * still.ahead.max(0.0) && moving.ahead > 0.1,
        "from walking {:.3} m ahead, from standing {:.3} m",
        moving.ahead,
        still.ahead
    );
    // The lead-ins are drawn from their own stream: one per command, never a stand, within the
    // ranges, the same for the same seed.
    let lead = draw_lead_ins(&setup);
    assert_eq!(lead.len(), 3);
    for c in &lead {
        assert!(c.iter().any(|&v| v != 0.0), "{c:?}");
        for (v, r) in c.iter().zip(&ranges) {
            assert!((r.lo()..=r.hi()).contains(&f64::from(*v)), "{c:?}");
        }
    }
    assert_eq!(lead, draw_lead_ins(&setup));
    assert_eq!(draw_commands(&setup).len(), 3);
}

#[test]
fn a_curriculum_trains_locomotion_stages_one_from_another() {
    let dir = std::env::temp_dir().join(format!("soccer_loco_run_{}", std::process::id()));
    let out = engine(&[
        "run",
        "tests/fixtures/curricula/tiny_walk.ron",
        "--out",
        &display(&dir),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for file in ["first/checkpoint.bin", "second/log.csv", "report.md"] {
        assert!(dir.join(file).exists(), "{file}");
    }
    let second = std::fs::read_to_string(dir.join("second/run.json")).expect("run.json");
    assert!(second.contains("first/checkpoint.bin"), "{second}");
    let log = std::fs::read_to_string(dir.join("second/log.csv")).expect("log");
    assert!(
        log.lines().next().unwrap_or("").contains("term_track_yaw"),
        "{log}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_train_times_the_real_loop_and_splits_its_wall() {
    for file in [TINY, "tests/fixtures/train/tiny.ron"] {
        let out = engine(&["bench", "train", file, "--seconds", "0.1"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = stdout(&out);
        assert!(
            text.contains("decisions/s") && text.contains("physics"),
            "{text}"
        );
        assert!(
            text.contains("learning") && text.contains("inference"),
            "{text}"
        );
    }
}

#[test]
fn a_walking_prior_that_clamps_its_command_clamps_it_to_the_skill_s_trained_ranges() {
    use soccer_engine::baseline::Baseline;
    use soccer_engine::config::Scenario;
    let load = |p: &str| Scenario::load(p.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let clamped = Baseline::of_scenario(&load("scenarios/skill_prior/full_region_clamped.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    let skill = clamped.skill.expect("the scenario names a skill");
    assert!(skill.clamp);
    // policies/walk_skill_stepping.bin was trained on vx -0.5..1 m/s, vy ±0.5 m/s, yaw ±1.5 rad/s.
    assert_eq!(skill.trained, Some([(-0.5, 1.0), (-0.5, 0.5), (-1.5, 1.5)]));
    let plain = Baseline::of_scenario(&load("scenarios/skill_prior/full_region.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !plain.skill.expect("a skill").clamp,
        "off unless a scenario sets it"
    );
}

#[test]
fn a_skill_rewritten_onto_a_walker_that_keeps_its_feet_apart_walks_as_played_on_it() {
    let base = std::env::temp_dir().join(format!("soccer_apart_{}", std::process::id()));
    std::fs::create_dir_all(&base).expect("a folder");
    let apart = display(&base.join("apart.bin"));
    const GAINS: &str = "assets/walking/r1_walk_apart.ron";
    let strip = engine(&[
        "strip",
        "policies/walk_skill_stepping.bin",
        "--walker",
        GAINS,
        "--out",
        &apart,
    ]);
    assert!(strip.status.success(), "{}", stderr(&strip));
    // One line per command, pushed every second (the timing line left out).
    let bench = |extra: &[&str]| {
        let mut args = vec![
            "bench",
            "walk",
            "--commands",
            "6",
            "--seconds",
            "3",
            "--pushes",
            "0.5,1",
            "--seed",
            "3",
            "--each",
        ];
        args.extend(extra);
        let out = engine(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        stdout(&out)
            .lines()
            .filter(|l| !l.contains(" s wall"))
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let written = bench(&["--skill", &apart]);
    assert_eq!(
        written,
        bench(&[
            "--skill",
            "policies/walk_skill_stepping.bin",
            "--walker",
            GAINS
        ]),
        "the written skill plays its residuals on the new walker"
    );
    assert_ne!(
        written,
        bench(&["--skill", "policies/walk_skill_stepping.bin"]),
        "the feet kept apart change the walk"
    );
    // A shooting policy has no walker to replace.
    let shooter = engine(&[
        "strip",
        "policies/skill_shooter.bin",
        "--walker",
        GAINS,
        "--out",
        &display(&base.join("no.bin")),
    ]);
    assert!(!shooter.status.success());
    assert!(
        stderr(&shooter).contains("--walker"),
        "{}",
        stderr(&shooter)
    );
    std::fs::remove_dir_all(&base).ok();
}
