//! The baseline's walking skill and its chasing rules in the physics world.

use std::fmt::Write;

use soccer_engine::baseline::{Baseline, TIME_LIMIT_S};
use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::VecEnv;
use soccer_engine::task::rewards::End;
use soccer_engine::walk::{Segment, WalkCommand, WalkGains, walk};

fn world() -> (Scenario, Robot) {
    let scenario = Scenario::load("scenarios/fixed_positions.ron".as_ref()).expect("scenario");
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("robot");
    (scenario, robot)
}

fn command(vx: f64, vy: f64, yaw_rate: f64, seconds: f64) -> Segment {
    Segment {
        command: WalkCommand { vx, vy, yaw_rate },
        seconds,
    }
}

/// The shipped file is the one the engine embeds.
#[test]
fn the_shipped_gains_file_is_the_embedded_one() {
    let file = WalkGains::load("assets/walking/r1_walk.ron".as_ref()).expect("gains");
    assert_eq!(file, WalkGains::r1());
}

/// Standing on the robot's own drives (ankle Kp 40, which alone topples it): 10 s up.
#[test]
fn stands_for_ten_seconds() {
    let (s, r) = world();
    let w = walk(&s, &r, &WalkGains::r1(), &[command(0.0, 0.0, 0.0, 10.0)]);
    assert_eq!(w.fell_at, None);
    let (start, end) = (w.path[0], w.end());
    assert!(
        (end.x - start.x).hypot(end.y - start.y) < 0.5,
        "stays near its start: {end:?}"
    );
}

/// 2 m forward within 10 s at 0.3 m/s, then it stops and stands.
#[test]
fn walks_two_metres_forward_within_ten_seconds() {
    let (s, r) = world();
    let w = walk(
        &s,
        &r,
        &WalkGains::r1(),
        &[command(0.3, 0.0, 0.0, 10.0), command(0.0, 0.0, 0.0, 3.0)],
    );
    assert_eq!(w.fell_at, None, "stays up");
    let at = w.at(10.0);
    let ahead = at.x - w.path[0].x;
    assert!(ahead >= 2.0, "only {ahead:.2} m ahead after 10 s");
    assert!((at.y - w.path[0].y).abs() < 0.5, "keeps its line: {at:?}");
    let end = w.end();
    assert!(
        (end.x - at.x).hypot(end.y - at.y) < 0.5,
        "stops when told: {at:?} -> {end:?}"
    );
}

/// A quarter turn in place each way: 1 rad/s for 1.8 s, then standing.
#[test]
fn turns_ninety_degrees_in_place_both_ways() {
    let (s, r) = world();
    for dir in [1.0, -1.0] {
        let w = walk(
            &s,
            &r,
            &WalkGains::r1(),
            &[command(0.0, 0.0, dir, 1.8), command(0.0, 0.0, 0.0, 2.0)],
        );
        assert_eq!(w.fell_at, None, "stays up turning {dir:+}");
        let (start, end) = (w.path[0], w.end());
        let turned = dir * (end.yaw - start.yaw).to_degrees();
        assert!(
            (65.0..=115.0).contains(&turned),
            "turned {turned:.1}° towards {dir:+}"
        );
        assert!(
            (end.x - start.x).hypot(end.y - start.y) < 0.5,
            "in place: {end:?}"
        );
    }
}

/// The rule-driven baseline scores from P1 within its 80 s limit, and its phase timeline (rounded
/// to 0.1 s) is fixed.
#[test]
fn the_baseline_scores_from_p1_with_a_fixed_phase_timeline() {
    let (s, r) = world();
    let mut rng = soccer_engine::rng::stream(0, "test");
    let mut env = VecEnv::new(&s, &r, 1, &mut rng).expect("env");
    env.set_time_limit(TIME_LIMIT_S);
    env.use_baseline(&Baseline::shipped(), &r);
    env.reset_with(0, Point::new(2.2, 0.0)); // P1
    let info = loop {
        env.step(&[[0.0; 12]], &mut rng).expect("steps");
        if let Some(info) = env.infos[0].take() {
            break info;
        }
    };
    assert_eq!(info.outcome, End::Goal, "{info:?}");
    assert!(info.time_s <= TIME_LIMIT_S);
    assert!(info.touches >= 1, "the ball was pushed, not untouched");
    let mut text = format!(
        "{:?} after {:.1} s, {} attempts, {} touches\n",
        info.outcome, info.time_s, info.attempts, info.touches
    );
    for c in &info.phases {
        writeln!(text, "{:5.1} s  {:?} -> {:?}", c.t, c.from, c.to).unwrap();
    }
    insta::assert_snapshot!("baseline_phase_timeline_from_p1", text);
}
