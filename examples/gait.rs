//! The periodic gait prior alone (zero residuals, paper Eq. 2): its joint offsets over one full
//! cycle, then what it does to the simulated R1 over 10 s (base path, height, tilt), with the
//! r1 notes' gains and with the ankles stiffened to Kp 300.
//!
//! ```text
//! cargo run --release --example gait
//! ```

use soccer_engine::config::Scenario;
use soccer_engine::control::{GaitRad, gait_offsets, joint_targets, leg};
use soccer_engine::robot::Robot;
use soccer_engine::sim::{GoalGeometry, SimParams, SimWorld};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::load("scenarios/full_region.ron".as_ref())?;
    let spec = scenario.spec();
    let gait = GaitRad::from(&spec.task.actions.gait);
    let c_g = spec.task.actions.gait.approach_scale.get() as f32;
    let period = gait.period_steps as u64;

    println!("gait offsets (degrees), c_g = {c_g}, T1 = {period} steps");
    println!(
        "{:>5} {:>10} {:>8} {:>10} {:>10} {:>8} {:>10}",
        "step", "L hip p", "L knee", "L ankle p", "R hip p", "R knee", "R ankle p"
    );
    for t in (0..=2 * period).step_by(5) {
        let g = gait_offsets(t, &gait, c_g);
        let d = |i: usize| g[i].to_degrees();
        println!(
            "{t:>5} {:>10.2} {:>8.2} {:>10.2} {:>10.2} {:>8.2} {:>10.2}",
            d(leg::HIP_PITCH),
            d(leg::KNEE),
            d(leg::ANKLE_PITCH),
            d(6 + leg::HIP_PITCH),
            d(6 + leg::KNEE),
            d(6 + leg::ANKLE_PITCH)
        );
    }

    let base = Robot::load("assets/robots/r1/r1.ron".as_ref())?;
    let stiff = base.with_ankle_kp(300.0);
    for (label, robot) in [("r1 gains", &base), ("ankles at Kp 300", &stiff)] {
        let params = SimParams::from_scenario(spec);
        let mut w = SimWorld::new(robot, GoalGeometry::from_scenario(spec), params, 1);
        let nominal: [f32; 12] = std::array::from_fn(|k| robot.nominal[k] as f32);
        println!("\ngait alone in the physics world, {label}:");
        println!(
            "{:>6} {:>9} {:>9} {:>8} {:>8}",
            "t (s)", "x (m)", "y (m)", "height", "tilt (°)"
        );
        for step in 0..1000u64 {
            let offsets = gait_offsets(step, &gait, c_g);
            let targets = joint_targets(&nominal, &offsets, &[0.0; 12]);
            w.set_targets(0, &targets);
            w.step();
            let s = &w.states;
            if (step + 1) % 50 == 0 {
                let p = s.base_pos[0];
                println!(
                    "{:>6.1} {:>9.3} {:>9.3} {:>8.3} {:>8.1}",
                    (step + 1) as f32 * params.dt,
                    p[0],
                    p[1],
                    p[2],
                    s.tilt[0].to_degrees()
                );
            }
            if s.base_height[0] < 0.4 {
                println!("fell after {:.2} s", (step + 1) as f32 * params.dt);
                break;
            }
        }
    }
    Ok(())
}
