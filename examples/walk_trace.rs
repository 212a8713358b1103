//! Traces the walking skill every 0.05 s: base position and attitude, the leg joint angles and
//! the feet's heights (a tuning aid).
//!
//! ```text
//! cargo run --release --example walk_trace -- assets/walking/r1_walk.ron 0.3 0 0 5
//! ```

use bevy::math::{EulerRot, Quat, Vec3};
use soccer_engine::config::Scenario;
use soccer_engine::robot::Robot;
use soccer_engine::sim::{GoalGeometry, SimParams, SimWorld};
use soccer_engine::walk::{Body, WalkCommand, WalkGains, Walker};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let gains = WalkGains::load(a[1].as_ref())?;
    let num = |i: usize| a.get(i).map_or(0.0, |s| s.parse::<f64>().expect("number"));
    let cmd = WalkCommand {
        vx: num(2),
        vy: num(3),
        yaw_rate: num(4),
    };
    let seconds = num(5);
    let scenario = Scenario::load("scenarios/fixed_positions.ron".as_ref())?;
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref())?;
    let spec = scenario.spec();
    let params = SimParams::from_scenario(spec);
    let mut w = SimWorld::new(&robot, GoalGeometry::from_scenario(spec), params, 1);
    w.reset(0, (0.0, 1000.0), Vec3::ZERO);
    let mut walker = Walker::new(gains, &robot, 0.01);
    println!(
        "   t     x      y     z   roll  pitch   yaw |  Lhp   Lhr   Lkn   Lap   Lar |  Rhp   Rhr   Rkn   Rap   Rar | lfz  rfz"
    );
    for step in 0..(seconds * 100.0) as usize {
        let t = walker.targets(&Body::of(&w.states, 0), &cmd);
        w.set_targets(0, &t);
        w.step();
        let s = &w.states;
        let q = s.base_quat[0];
        let (yaw, pitch, roll) = Quat::from_xyzw(q[0], q[1], q[2], q[3]).to_euler(EulerRot::ZYX);
        let p = s.base_pos[0];
        let j = &s.q;
        if step % 5 == 4 {
            let d = |v: f32| v.to_degrees();
            println!(
                "{:5.2} {:5.2} {:6.3} {:5.3} {:5.1} {:5.1} {:5.1} | {:5.1} {:5.1} {:5.1} {:5.1} {:5.1} | {:5.1} {:5.1} {:5.1} {:5.1} {:5.1} | {:4.2} {:4.2}",
                (step + 1) as f32 * 0.01,
                p[0],
                p[1],
                p[2],
                d(roll),
                d(pitch),
                d(yaw),
                d(j[0]),
                d(j[1]),
                d(j[3]),
                d(j[4]),
                d(j[5]),
                d(j[6]),
                d(j[7]),
                d(j[9]),
                d(j[10]),
                d(j[11]),
                s.feet_pos[0][0][2],
                s.feet_pos[0][1][2]
            );
        }
        if s.tilt[0] > 1.0 {
            break;
        }
    }
    Ok(())
}
