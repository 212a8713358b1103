use std::fmt::Write;

use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::rng;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::{Controller, GaitOnly, VecEnv};
use soccer_engine::task::rewards::End;

#[test]
fn the_gait_prior_alone_from_p1_falls_and_its_episode_is_recorded() {
    let scenario = Scenario::load("scenarios/full_region.ron".as_ref()).expect("loads");
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let mut env = VecEnv::new(&scenario, &robot, 1, &mut r).expect("env");
    env.reset_with(0, Point::new(2.2, 0.0));
    let mut controller = GaitOnly;
    let mut actions = vec![[0.0; 12]; 1];
    let mut info = None;
    for _ in 0..1500 {
        controller.act(&env.obs, &mut actions);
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

#[test]
fn a_ball_outside_the_play_area_is_a_protocol_failure() {
    let dir = std::env::temp_dir().join(format!("soccer_engine_play_area_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let base = std::fs::canonicalize("scenarios/full_region.ron").expect("shipped scenario");
    let mut task = Scenario::load(&base).expect("loads").spec().task.clone();
    task.ball_out_of = Some(soccer_engine::config::scenario::PlayArea {
        x_m: soccer_engine::config::num::Bounds::new(-1.0, 1.0).unwrap(),
        y_m: soccer_engine::config::num::Bounds::new(-1.0, 1.0).unwrap(),
    });
    let text = format!(
        "Scenario(name: \"tight\", base: {:?}, task: {})",
        base.display().to_string(),
        ron::to_string(&task).expect("serialises")
    );
    let file = dir.join("tight.ron");
    std::fs::write(&file, text).expect("write");
    let scenario = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let mut env = VecEnv::new(&scenario, &robot, 1, &mut r).expect("env");
    env.reset_with(0, Point::new(2.2, 0.0)); // P1 lies outside x ∈ [-1, 1]
    env.step(&[[0.0; 12]], &mut r).expect("steps");
    let info = env.infos[0].take().expect("ended at once");
    assert_eq!(info.outcome, End::Failure);
    std::fs::remove_dir_all(&dir).ok();
}
