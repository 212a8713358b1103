use soccer_engine::config::{ConfigFile, Curriculum, Scenario};

use crate::util::{display, ron_files};

#[test]
fn every_shipped_scenario_loads() {
    for path in ron_files("scenarios") {
        let rewards = match ConfigFile::load(&path).unwrap_or_else(|e| panic!("{e}")) {
            ConfigFile::Scenario(s) => s.spec().rewards.len(),
            ConfigFile::Locomotion(l) => l.spec().rewards.len(),
            ConfigFile::Curriculum(_) => panic!("{}: a curriculum", display(&path)),
        };
        assert!(rewards > 0, "{}", display(&path));
    }
}

#[test]
fn every_shipped_curriculum_loads() {
    for path in ron_files("curricula") {
        Curriculum::load(&path).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn resolved_files_parse_back_to_the_same_resolution() {
    for path in ron_files("scenarios") {
        let first = ConfigFile::load(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .to_ron();
        // Beside the original, so that the paths in it (a periodic evaluation's scenario) stay
        // relative to the same folder; not named `*.ron`, so that the tests listing the shipped
        // files never see it.
        let name = path.file_name().expect("file name").to_string_lossy();
        let copy = path.with_file_name(format!(".{name}.roundtrip{}", std::process::id()));
        std::fs::write(&copy, &first).expect("write copy");
        let second = ConfigFile::load(&copy);
        std::fs::remove_file(&copy).ok();
        let second = second
            .unwrap_or_else(|e| panic!("{}: {e}\n{first}", display(&path)))
            .to_ron();
        assert_eq!(first, second, "{}", display(&path));
    }
}

#[test]
fn the_paper_sets_have_the_paper_sizes() {
    let eval = Scenario::load("scenarios/eval_200.ron".as_ref()).expect("loads");
    let positions = eval
        .evaluation_positions()
        .expect("evaluation")
        .expect("draws");
    assert_eq!(positions.len(), 200);
    assert!(
        positions
            .iter()
            .all(|p| (-5.5..=5.5).contains(&p.x) && (-4.0..=4.0).contains(&p.y))
    );
    let fixed = Scenario::load("scenarios/fixed_positions.ron".as_ref()).expect("loads");
    let positions = fixed
        .evaluation_positions()
        .expect("evaluation")
        .expect("draws");
    assert_eq!(positions.len(), 40, "P1..P8 × 5 rounds");
    assert_eq!(positions[0], positions[8], "round two starts again at P1");
    assert_eq!((positions[7].x, positions[7].y), (-2.81, -2.88), "P8");
    let q = fixed.partition("quadrants").expect("quadrants");
    let cells: Vec<&str> = positions[..8].iter().map(|&p| q.cell_name_of(p)).collect();
    assert_eq!(
        cells,
        [
            "upper_left",
            "upper_left",
            "upper_right",
            "lower_right",
            "lower_left",
            "lower_left",
            "lower_left",
            "lower_right"
        ]
    );
}

#[test]
fn the_weak_region_stage_trains_in_the_diagnosed_partition() {
    let c = Curriculum::load("curricula/spatial_adaptive.ron".as_ref()).expect("loads");
    let names: Vec<&str> = c.stages().iter().map(|s| s.name()).collect();
    assert_eq!(
        names,
        [
            "near_ball",
            "full_region",
            "eval_full",
            "diagnose",
            "weak_region",
            "eval_weak",
            "full_vs_weak",
            "fixed_learned",
            "fixed_rule",
            "rule_vs_learned"
        ]
    );
    let total: u64 = c
        .stages()
        .iter()
        .filter_map(|s| match s {
            soccer_engine::config::Stage::Train { env_steps, .. } => Some(env_steps.get()),
            _ => None,
        })
        .sum();
    assert_eq!(total, 70_000_000, "the paper's ≈ 7.0e7 steps");
}
