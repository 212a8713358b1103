//! Loads a scenario and prints its first ball positions with their quadrant, using the library
//! directly (the same draws as `engine sample`).
//!
//! ```text
//! cargo run --release --example sample_balls -- scenarios/eval_200.ron 5
//! ```

use std::path::PathBuf;

use soccer_engine::config::Scenario;
use soccer_engine::rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "scenarios/eval_200.ron".into()),
    );
    let n: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let scenario = Scenario::load(&path)?;
    let seed = scenario.spec().protocol.seed();
    let points = scenario
        .sampler()
        .draw(n, &mut rng::stream(seed, rng::BALL_STREAM))?;
    for p in points {
        let cells: Vec<&str> = scenario
            .partitions()
            .iter()
            .map(|part| part.cell_name_of(p))
            .collect();
        println!("({:7.3}, {:7.3})  {}", p.x, p.y, cells.join(" "));
    }
    Ok(())
}
