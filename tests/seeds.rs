//! A curriculum run for several seeds: one run folder per seed under one parent, a pooled report
//! there that is rebuilt byte for byte, and a seed added alone (an array task) pooled with the
//! others.

use crate::util::{display, engine, stderr, stdout};

const CURRICULUM: &str = "tests/fixtures/curricula/tiny_seeds.ron";

#[test]
fn three_seed_runs_pool_into_a_report_rebuilt_byte_for_byte() {
    let parent = std::env::temp_dir().join(format!("soccer_seeds_{}", std::process::id()));
    std::fs::remove_dir_all(&parent).ok();
    let p = display(&parent);
    let out = engine(&["run", CURRICULUM, "--out", &p]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("3 seeds pooled"), "{}", stdout(&out));
    // Each seed's folder is a run of the curriculum with that seed and no list of seeds.
    for seed in [1, 2, 3] {
        let text = std::fs::read_to_string(parent.join(format!("seed_{seed}/curriculum.ron")))
            .expect("the seed's curriculum");
        assert!(text.contains(&format!("seed: {seed},")), "{text}");
        assert!(!text.contains("seeds:"), "{text}");
    }
    let files = ["report.md", "report.json", "tables/per_seed.csv"];
    let first: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(parent.join(f)).expect(f))
        .collect();
    let md = String::from_utf8(first[0].clone()).expect("utf-8");
    assert!(
        md.contains("| eval_first | policy of `first` | three_points |"),
        "{md}"
    );
    assert!(
        md.contains("| first_vs_gait | eval_first | eval_gait |"),
        "{md}"
    );
    let csv = String::from_utf8(first[2].clone()).expect("utf-8");
    assert_eq!(csv.lines().count(), 1 + 2 * 3, "{csv}");
    let rebuilt = engine(&["report", &p]);
    assert!(rebuilt.status.success(), "{}", stderr(&rebuilt));
    for (f, bytes) in files.iter().zip(&first) {
        assert_eq!(&std::fs::read(parent.join(f)).expect(f), bytes, "{f}");
    }
    // Published without the replays, every seed's report is rebuilt from what was published and
    // names no replay; the pooled report is the run's.
    let bare = parent.with_file_name(format!("soccer_seeds_bare_{}", std::process::id()));
    std::fs::remove_dir_all(&bare).ok();
    let done = engine(&["report", &p, "--publish", &display(&bare), "--no-replays"]);
    assert!(done.status.success(), "{}", stderr(&done));
    for seed in [1, 2, 3] {
        let had = std::fs::read_to_string(parent.join(format!("seed_{seed}/report.md")))
            .expect("the run's seed report");
        let md = std::fs::read_to_string(bare.join(format!("seed_{seed}/report.md")))
            .expect("the published seed report");
        assert!(
            had.contains("replays/"),
            "the run's report shows replays: {had}"
        );
        assert!(!md.contains("replays/"), "{md}");
        assert!(!bare.join(format!("seed_{seed}/replays")).exists());
    }
    assert_eq!(
        std::fs::read(bare.join("report.md")).expect("pooled"),
        first[0]
    );
    std::fs::remove_dir_all(&bare).ok();

    // A fourth seed run alone into the same parent joins the pool.
    let out = engine(&["run", CURRICULUM, "--out", &p, "--seed", "4"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("4 seeds pooled"), "{}", stdout(&out));
    let md = std::fs::read_to_string(parent.join("report.md")).expect("report");
    assert!(
        md.contains("over 4 seeds") && md.contains("| seed 4 |"),
        "{md}"
    );
    // A run of another curriculum among the seeds is refused.
    crate::util::copy_tree(&parent.join("seed_4"), &parent.join("seed_9"));
    let out = engine(&["report", &p]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("the run in seed_9 has seed 4"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&parent).ok();
}
