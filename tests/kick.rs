use soccer_engine::bench::kick::{KickSetup, draw_starts};
use soccer_engine::config::Scenario;
use soccer_engine::geometry::{Point, wrap_angle};

use crate::util::{engine, stderr, stdout};

fn setup(kicks: usize) -> KickSetup {
    KickSetup {
        kicks,
        seed: 3,
        back_m: 0.0,
        lateral_m: 0.05,
        along_m: 0.1,
        heading_deg: 5.0,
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
