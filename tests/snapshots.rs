use std::fmt::Write;

use soccer_engine::config::{Curriculum, Scenario};
use soccer_engine::rng;

/// Points shown per scenario snapshot.
const FIRST_POINTS: usize = 12;

#[test]
fn resolved_scenarios_and_their_first_points() {
    insta::glob!("../scenarios", "**/*.ron", |path| {
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        let mut text = s.to_ron();
        let seed = s.spec().protocol.seed();
        let n = FIRST_POINTS.min(s.evaluation_trials().unwrap_or(FIRST_POINTS));
        let points = s
            .sampler()
            .draw(n, &mut rng::stream(seed, rng::BALL_STREAM))
            .expect("draws");
        writeln!(
            text,
            "\n// first {n} points, seed {seed}: x, y, then the cell in each partition"
        )
        .unwrap();
        for p in points {
            write!(text, "{:.4}, {:.4}", p.x, p.y).unwrap();
            for part in s.partitions() {
                write!(text, ", {}", part.cell_name_of(p)).unwrap();
            }
            text.push('\n');
        }
        insta::assert_snapshot!(text);
    });
}

#[test]
fn resolved_curricula() {
    insta::glob!("../curricula", "*.ron", |path| {
        let c = Curriculum::load(path).unwrap_or_else(|e| panic!("{e}"));
        insta::assert_snapshot!(c.to_ron());
    });
}
