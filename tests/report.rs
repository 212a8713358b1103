use std::path::{Path, PathBuf};

use soccer_engine::interrupt::Stop;
use soccer_engine::pipeline::{self, RunError, RunOptions};
use soccer_engine::report::{self, plot};
use soccer_engine::train::{Progress, Silent};

use crate::util::copy_tree;

/// A fresh, empty folder under the system's temporary folder.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("soccer_report_{name}_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Every file the report wrote, with its bytes.
fn written(dir: &Path, files: &[PathBuf]) -> Vec<(PathBuf, Vec<u8>)> {
    files
        .iter()
        .map(|f| (f.clone(), std::fs::read(dir.join(f)).expect("written file")))
        .collect()
}

/// The PNG's width and height, decoding every pixel.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    let mut reader = png::Decoder::new(bytes).read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG pixels");
    assert!(
        buf.iter().any(|&b| b != 255) && buf.contains(&255),
        "something is drawn on white"
    );
    (info.width, info.height)
}

#[test]
fn the_report_of_the_paper_fixture_shows_its_tables_and_plots_and_rebuilds_byte_identical() {
    let dir = scratch("paper");
    copy_tree(Path::new("tests/fixtures/report_run"), &dir);
    let first = report::write(&dir).unwrap_or_else(|e| panic!("{e}"));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    // The paper's own figures, recomputed from the rows (Tables IV and VI, section IV-C).
    for expected in [
        "| `eval_full` | policy of `full_region` | 65.5% | 48.1% | 11.32 |",
        "| `eval_weak` | policy of `weak_region` | 72.5% | 76.9% | 8.14 |",
        "131/200 (65.5%, 95% CI 58.7%-71.7%)",
        "145/200 (72.5%, 95% CI 65.9%-78.2%)",
        "99 both successful, 23 both failed, 32 `eval_full`-only successes, 46 `eval_weak`-only \
         successes; two-sided exact McNemar p = 0.141",
        "from 25/52 (48.1%) to 40/52 (76.9%), paired p = 0.0026",
        "| lower_left | 40/51 (78.4%) | 30/51 (58.8%) | -19.6 |",
        "Falls 68 → 54, timeouts 1 → 1",
        "(`eval_weak` 0.43 s faster)",
        "33/40 (82.5%, 95% CI 68.1%-91.3%)",
        "18/40 (45.0%, 95% CI 30.7%-60.2%)",
        "McNemar p = 0.0015",
        "| P5 | (-1.06, 2.72) | 5/5 | 1/5 |",
        "| `outcome_map` | Evaluate | not run |",
        "| `weak_region` | Train | stopped after 3 of 4 updates |",
        "| `full_region` | Train | done |",
    ] {
        assert!(md.contains(expected), "missing `{expected}` in\n{md}");
    }
    insta::assert_snapshot!("paper_fixture_report", md);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).expect("json"))
            .expect("report.json parses");
    assert_eq!(json["comparisons"][0]["pairs"]["only_b"], 46);
    assert_eq!(json["evaluations"][0]["overall"]["goals"], 131);
    let cells = std::fs::read_to_string(dir.join("tables/cells.csv")).expect("cells.csv");
    assert!(
        cells.contains("eval_full,quadrants,lower_right,25,52,"),
        "{cells}"
    );
    // Every plot in both formats, at its size.
    let sizes = [
        ("training", plot::TRAINING_SIZE),
        ("full_vs_weak_cells", plot::CELLS_SIZE),
        ("learned_vs_rule_cells", plot::CELLS_SIZE),
        ("eval_full_outcomes", plot::MAP_SIZE),
        ("fixed_rule_outcomes", plot::MAP_SIZE),
    ];
    for (name, (w, h)) in sizes {
        let png = std::fs::read(dir.join(format!("plots/{name}.png"))).expect("png");
        assert_eq!(png_size(&png), (w, h), "{name}.png");
        let svg = std::fs::read_to_string(dir.join(format!("plots/{name}.svg"))).expect("svg");
        assert!(
            svg.contains(&format!("width=\"{w}\" height=\"{h}\"")) && svg.contains("</svg>"),
            "{name}.svg"
        );
    }
    assert!(
        !dir.join("plots/outcome_map_outcomes.png").exists(),
        "no plot for a stage not run"
    );
    // Rebuilding from the same rows gives the same bytes, file for file.
    let before = written(&dir, &first.files);
    let again = report::write(&dir).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(first.files, again.files);
    assert!(
        before == written(&dir, &again.files),
        "byte-identical rebuild"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_published_run_folder_leaves_the_checkpoints_behind_and_rebuilds_the_same_report() {
    let dir = scratch("publish_from");
    copy_tree(Path::new("tests/fixtures/report_run"), &dir);
    // What a real run also holds: checkpoints, the lock, a superseded stage.
    std::fs::write(dir.join("full_region/checkpoint.bin"), b"weights").expect("checkpoint");
    std::fs::write(dir.join(".lock"), b"").expect("lock");
    std::fs::create_dir_all(dir.join("superseded/full_region")).expect("superseded");
    std::fs::write(dir.join("superseded/full_region/log.csv"), b"old").expect("old log");
    // Stored replays (none here: an empty list) and a GIF folder, which --no-replays leaves.
    std::fs::write(dir.join("eval_full/replays.json"), b"[]").expect("replays");
    std::fs::create_dir_all(dir.join("replays")).expect("gif folder");
    std::fs::write(dir.join("replays/eval_full_trial_0.gif"), b"GIF89a").expect("gif");
    let original = report::write(&dir).unwrap_or_else(|e| panic!("{e}"));
    let out = scratch("publish_to").join("published");
    let shown = |p: &Path| p.display().to_string();
    let done = crate::util::engine(&["report", &shown(&dir), "--publish", &shown(&out)]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let mut files = Vec::new();
    let mut stack = vec![out.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("published folder") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    assert!(
        files.iter().any(|f| f.ends_with("full_region/log.csv")),
        "{files:?}"
    );
    assert!(
        files.iter().any(|f| f.ends_with("eval_full/rows.json")),
        "{files:?}"
    );
    assert!(
        !files.iter().any(|f| {
            let name = f.file_name().expect("name").to_string_lossy();
            name.ends_with(".bin") || name.starts_with('.')
        }) && !out.join("superseded").exists(),
        "no checkpoint, lock or superseded stage: {files:?}"
    );
    assert!(
        written(&dir, &original.files) == written(&out, &original.files),
        "the published folder's report is the run's, byte for byte"
    );
    // A second publish into the same folder is refused rather than mixing two runs.
    let again = crate::util::engine(&["report", &shown(&dir), "--publish", &shown(&out)]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("not empty"));
    assert!(out.join("eval_full/replays.json").is_file());
    // Without the replays: the rest is there, and the report rebuilds there as it was written.
    let bare = out.parent().expect("scratch").join("bare");
    let done = crate::util::engine(&[
        "report",
        &shown(&dir),
        "--publish",
        &shown(&bare),
        "--no-replays",
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(bare.join("eval_full/rows.json").is_file());
    assert!(!bare.join("eval_full/replays.json").exists());
    assert!(!bare.join("replays").exists());
    let first = report::write(&bare).unwrap_or_else(|e| panic!("{e}"));
    let before = written(&bare, &first.files);
    let rebuilt = report::write(&bare).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        before == written(&bare, &rebuilt.files),
        "byte-identical rebuild"
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(out.parent().expect("scratch")).ok();
}

#[test]
fn a_run_interrupted_between_stages_resumes_to_the_same_report() {
    let curriculum = Path::new("tests/fixtures/curricula/tiny.ron");
    let robot = PathBuf::from("assets/robots/r1/r1.ron");
    let opts = |dir: &Path, resume: bool, stop: Stop| RunOptions {
        out: Some(dir.to_owned()),
        resume,
        robot: robot.clone(),
        stop,
        until: None,
    };
    let silent = |_: &str| -> Box<dyn Progress> { Box::new(Silent) };
    // Uninterrupted: every stage.
    let whole = scratch("whole");
    pipeline::run(curriculum, &opts(&whole, false, Stop::new()), &mut {
        silent
    })
    .unwrap_or_else(|e| panic!("{e}"));
    // Interrupted as the second Train stage starts: it finishes, and the run stops before the
    // next stage.
    let parts = scratch("parts");
    let stop = Stop::new();
    let asked = stop.clone();
    let mut stop_at_second = move |stage: &str| -> Box<dyn Progress> {
        if stage == "second" {
            asked.request();
        }
        Box::new(Silent)
    };
    let err = pipeline::run(curriculum, &opts(&parts, false, stop), &mut stop_at_second)
        .expect_err("interrupted");
    assert!(
        matches!(&err, RunError::Interrupted { stage } if stage == "eval_first"),
        "{err}"
    );
    assert!(
        parts.join("report.md").exists(),
        "a report of the stages done"
    );
    assert!(!parts.join("eval_first").exists());
    pipeline::run(curriculum, &opts(&parts, true, Stop::new()), &mut {
        silent
    })
    .unwrap_or_else(|e| panic!("{e}"));
    // Every artefact exists and reloads, and both runs report the same bytes.
    let report = report::Report::load(&parts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.training.len(), 3);
    assert_eq!(report.evaluations.len(), 3);
    assert_eq!(report.diagnoses.len(), 1);
    assert_eq!(report.comparisons.len(), 1);
    assert!(report.pending.is_empty(), "{:?}", report.pending);
    for stage in ["first", "second", "weak"] {
        soccer_engine::rl::checkpoint::read(&parts.join(stage).join("checkpoint.bin"))
            .unwrap_or_else(|e| panic!("{stage}: {e}"));
    }
    let files = report::write(&whole).expect("report").files;
    assert!(files.len() >= 10, "{files:?}");
    // Each evaluation shows replays of picked trials, drawn from what its stage stored.
    let gifs: Vec<&PathBuf> = files.iter().filter(|f| f.starts_with("replays")).collect();
    let picked: usize = report.evaluations.iter().map(|e| e.replays.len()).sum();
    assert!(picked >= 3, "at least one replay per evaluation");
    assert_eq!(gifs.len(), picked);
    let md = std::fs::read_to_string(whole.join("report.md")).expect("report.md");
    for g in &gifs {
        assert!(md.contains(&*g.to_string_lossy()), "{} linked", g.display());
        let bytes = std::fs::read(whole.join(g)).expect("a GIF");
        assert!(bytes.starts_with(b"GIF89a"), "{} is a GIF", g.display());
    }
    let (a, b) = (written(&whole, &files), written(&parts, &files));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{} differs between the runs", name.display());
    }
    std::fs::remove_dir_all(&whole).ok();
    std::fs::remove_dir_all(&parts).ok();
}
