//! One scripted episode with a printed timeline: phases, base and ball, and the running sum of
//! every reward term, every 0.1 s and at each phase change.
//!
//! The ball starts 0.75 m straight ahead of the robot, so the behind-ball point lies within the
//! 0.30 m switch radius: the episode passes MoveToKickPoint → FaceGoal → KickTrain at once and the
//! gait prior (zero residuals) walks the robot into the ball until it falls.
//!
//! ```text
//! cargo run --release --example scripted_episode [-- BALL_X BALL_Y]
//! ```

use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::rng;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::VecEnv;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let ball = match args[..] {
        [] => Point::new(-0.55, 0.0),
        [x, y] => Point::new(x, y),
        _ => return Err("give no arguments or BALL_X BALL_Y".into()),
    };
    let scenario = Scenario::load("scenarios/full_region.ron".as_ref())?;
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref())?;
    let mut r = rng::stream(7, rng::BALL_STREAM);
    let mut env = VecEnv::new(&scenario, &robot, 1, &mut r)?;
    env.reset_with(0, ball);
    let names: Vec<&str> = scenario
        .spec()
        .rewards
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    let period = scenario.spec().task.actions.decision_period.get() as f64;
    let dt = scenario.spec().physics.dt_s.get() * period;

    print!(
        "{:>5} {:<16} {:>6} {:>6} {:>5} {:>6} {:>6}",
        "t s", "phase", "x", "y", "z", "ball x", "ball y"
    );
    for n in &names {
        print!(" {:>9}", shorten(n));
    }
    println!();
    // The gait prior alone: zero residuals.
    let actions = vec![vec![0.0; env.act_len()]; 1];
    let mut last_phase = env.phase(0);
    for k in 1..=1500u32 {
        env.step(&actions, &mut r)?;
        let t = f64::from(k) * dt;
        if let Some(info) = env.infos[0].take() {
            print_row(
                t,
                &format!("end: {:?}", info.outcome),
                &env,
                &info.term_sums,
                true,
            );
            println!(
                "\n{:?} after {:.2} s, {} attempt(s), {} touch(es); phase changes:",
                info.outcome, info.time_s, info.attempts, info.touches
            );
            for c in &info.phases {
                println!("  {:.2} s  {:?} -> {:?}", c.t, c.from, c.to);
            }
            return Ok(());
        }
        let phase = env.phase(0);
        if phase != last_phase || k % 5 == 0 {
            print_row(t, &format!("{phase:?}"), &env, env.term_sums(0), false);
            last_phase = phase;
        }
    }
    println!("no end within 30 s");
    Ok(())
}

fn shorten(name: &str) -> String {
    name.chars().take(9).collect()
}

fn print_row(t: f64, label: &str, env: &VecEnv, sums: &[f64], ended: bool) {
    let s = &env.world().states;
    // After an end the environment has been reset: its robot and ball are the next episode's.
    let (p, b) = if ended {
        ([f32::NAN; 3], [f32::NAN; 3])
    } else {
        (s.base_pos[0], s.ball_pos[0])
    };
    print!(
        "{t:>5.2} {label:<16} {:>6.2} {:>6.2} {:>5.2} {:>6.2} {:>6.2}",
        p[0], p[1], p[2], b[0], b[1]
    );
    for v in sums {
        print!(" {v:>9.4}");
    }
    println!();
}
