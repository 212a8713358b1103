//! A battery of random command sequences for the walking skill (the kind of use the baseline's
//! rules make of it: turns in place, walks with gentle steering, side steps, stops), seeded; prints
//! per sequence how long the robot stayed up and its speed error, then a score (a tuning aid).
//!
//! ```text
//! cargo run --release --example walk_battery -- assets/walking/r1_walk.ron [SEED] [SEQUENCES]
//! ```

use rand::RngExt;
use soccer_engine::config::Scenario;
use soccer_engine::robot::Robot;
use soccer_engine::walk::{Segment, Tracking, WalkCommand, WalkGains, walk};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let gains = WalkGains::load(a[1].as_ref())?;
    let seed: u64 = a.get(2).map_or(1, |s| s.parse().expect("seed"));
    let sequences: usize = a.get(3).map_or(12, |s| s.parse().expect("count"));
    let scenario = Scenario::load("scenarios/fixed_positions.ron".as_ref())?;
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref())?;
    let mut rng = soccer_engine::rng::stream(seed, "walk_battery");
    let (mut score, mut falls) = (0.0, 0);
    for k in 0..sequences {
        let mut segs = Vec::new();
        for _ in 0..12 {
            let u: f64 = rng.random_range(0.0..1.0);
            let sign = |r: &mut rand_chacha::ChaCha8Rng| {
                if r.random_range(0.0..1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                }
            };
            // The motions the baseline's rules ask for, one at a time, some briefly.
            let command = if u < 0.25 {
                let s = sign(&mut rng);
                WalkCommand {
                    vx: 0.0,
                    vy: 0.0,
                    yaw_rate: s * rng.random_range(0.2..0.7),
                }
            } else if u < 0.5 {
                WalkCommand {
                    vx: rng.random_range(0.15..0.35),
                    vy: 0.0,
                    yaw_rate: rng.random_range(-0.15..0.15),
                }
            } else if u < 0.65 {
                WalkCommand {
                    vx: rng.random_range(-0.15..0.15),
                    vy: rng.random_range(-0.1..0.1),
                    yaw_rate: rng.random_range(-0.15..0.15),
                }
            } else if u < 0.75 {
                WalkCommand::STAND
            } else if u < 0.85 {
                WalkCommand {
                    vx: 0.4,
                    vy: rng.random_range(-0.05..0.05),
                    yaw_rate: rng.random_range(-0.1..0.1),
                }
            } else {
                WalkCommand {
                    vx: rng.random_range(-0.2..0.45),
                    vy: rng.random_range(-0.25..0.25),
                    yaw_rate: rng.random_range(-0.9..0.9),
                }
            };
            segs.push(Segment {
                command,
                seconds: rng.random_range(0.4..3.0),
            });
        }
        let total: f64 = segs.iter().map(|s| s.seconds).sum();
        let w = walk(&scenario, &robot, &gains, &segs);
        // Speed error per segment that finished standing up.
        let (mut err, mut t0) = (0.0, 0.0);
        for s in &segs {
            let end = t0 + s.seconds;
            if w.end().t + 1e-9 < end {
                break;
            }
            let part = soccer_engine::walk::Walk {
                path: w
                    .path
                    .iter()
                    .copied()
                    .filter(|p| p.t >= t0 - 1e-9 && p.t <= end + 1e-9)
                    .collect(),
                fell_at: None,
            };
            let t = Tracking::of(&part, s.command, t0 + s.seconds.min(1.0) / 2.0);
            err += s.seconds
                * ((t.speed.0 - s.command.vx).hypot(t.speed.1 - s.command.vy)
                    + 0.2 * (t.yaw_rate - s.command.yaw_rate).abs());
            t0 = end;
        }
        let up = w.fell_at.unwrap_or(total);
        if w.fell_at.is_some() {
            falls += 1;
        }
        score += up - 3.0 * err - if w.fell_at.is_some() { 10.0 } else { 0.0 };
        println!(
            "{k:>3} up {up:5.1} of {total:5.1} s, speed error {:.3}",
            err / total
        );
    }
    println!("score {score:.2} falls {falls}");
    Ok(())
}
