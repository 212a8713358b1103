//! One episode of the rule-driven baseline from a ball position: phase, walking command, base
//! pose and ball every half second, then the outcome.
//!
//! ```text
//! cargo run --release --example baseline_episode -- 2.2 0.0
//! ```

use soccer_engine::baseline::{Baseline, TIME_LIMIT_S};
use soccer_engine::config::Scenario;
use soccer_engine::geometry::Point;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::VecEnv;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("a number"))
        .collect();
    let ball = Point::new(
        a.first().copied().unwrap_or(2.2),
        a.get(1).copied().unwrap_or(0.0),
    );
    let every = a.get(2).copied().unwrap_or(0.5);
    let scenario = Scenario::load("scenarios/fixed_positions.ron".as_ref())?;
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref())?;
    let mut rng = soccer_engine::rng::stream(0, "example");
    let mut env = VecEnv::new(&scenario, &robot, 1, &mut rng)?;
    env.set_time_limit(TIME_LIMIT_S);
    env.use_baseline(&Baseline::shipped(), &robot);
    env.reset_with(0, ball);
    let dt = 0.02;
    let mut t = 0.0;
    let mut next = 0.0;
    loop {
        env.step(&[[0.0; 12]], &mut rng)?;
        t += dt;
        if let Some(info) = env.infos[0].take() {
            println!(
                "{:?} after {:.2} s, {} attempts, {} touches",
                info.outcome, info.time_s, info.attempts, info.touches
            );
            for c in &info.phases {
                println!("  {:6.2} s  {:?} -> {:?}", c.t, c.from, c.to);
            }
            break;
        }
        if t + 1e-9 >= next {
            next += every;
            let s = &env.world().states;
            let (p, b) = (s.base_pos[0], s.ball_pos[0]);
            let c = env.baseline_agent(0).expect("baseline").command;
            let q = s.base_quat[0];
            let yaw = soccer_engine::geometry::heading(bevy::math::Quat::from_xyzw(
                q[0], q[1], q[2], q[3],
            ));
            println!(
                "{t:6.2} {} foot-ball {:4.2} {:>16} cmd ({:+.2} {:+.2} {:+.2})  base ({:+.2} {:+.2}) yaw {:+6.1}° tilt {:4.1}°  ball ({:+.2} {:+.2})  p_k ({:+.2} {:+.2})",
                if env.baseline_agent(0).expect("baseline").walker().stepping() {
                    "step"
                } else {
                    "stand"
                },
                s.feet_pos[0]
                    .iter()
                    .map(|f| (f[0] - b[0]).hypot(f[1] - b[1]))
                    .fold(f32::INFINITY, f32::min),
                format!("{:?}", env.phase(0)),
                c.vx,
                c.vy,
                c.yaw_rate,
                p[0],
                p[1],
                yaw.to_degrees(),
                s.tilt[0].to_degrees(),
                b[0],
                b[1],
                env.kick_point(0).x,
                env.kick_point(0).y
            );
        }
    }
    Ok(())
}
