use std::fmt::Write;

use soccer_engine::config::locomotion::Locomotion;
use soccer_engine::config::{ConfigFile, Curriculum, Scenario};
use soccer_engine::rng;

/// Points shown per scenario snapshot.
const FIRST_POINTS: usize = 12;

#[test]
fn resolved_scenarios_and_their_first_points() {
    insta::glob!("../scenarios", "**/*.ron", |path| {
        if let ConfigFile::Locomotion(l) = ConfigFile::load(path).unwrap_or_else(|e| panic!("{e}"))
        {
            insta::assert_snapshot!(locomotion_text(&l));
            return;
        }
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

/// A locomotion task resolved, and the first commands its first environment draws.
fn locomotion_text(l: &Locomotion) -> String {
    let mut text = l.to_ron();
    let seed = l.spec().protocol.seed();
    let mut stream = rng::env_stream(seed, rng::BALL_STREAM, 0);
    writeln!(
        text,
        "\n// first {FIRST_POINTS} commands of environment 0, seed {seed}: vx, vy, yaw rate"
    )
    .unwrap();
    for _ in 0..FIRST_POINTS {
        let c = soccer_engine::locomotion::env::draw_command(&l.spec().commands, &mut stream);
        writeln!(text, "{:.4}, {:.4}, {:.4}", c[0], c[1], c[2]).unwrap();
    }
    text
}

#[test]
fn resolved_curricula() {
    insta::glob!("../curricula", "*.ron", |path| {
        let c = Curriculum::load(path).unwrap_or_else(|e| panic!("{e}"));
        insta::assert_snapshot!(c.to_ron());
    });
}
