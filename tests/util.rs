use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Every `.ron` file under `dir` (relative to the repository root), sorted, recursively.
pub fn ron_files(dir: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::from(dir)];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("read {}: {e}", d.display())) {
            let p = entry.expect("dir entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "ron") {
                out.push(p);
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no .ron files under {dir}");
    out
}

/// Copies the folder `from` with everything under it to `to`.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("folder");
    for entry in std::fs::read_dir(from).expect("folder to copy") {
        let p = entry.expect("entry").path();
        let target = to.join(p.file_name().expect("name"));
        if p.is_dir() {
            copy_tree(&p, &target);
        } else {
            std::fs::copy(&p, &target).expect("copy");
        }
    }
}

/// Runs the `engine` binary with `args` from the repository root.
pub fn engine(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_engine"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("engine runs")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("utf-8 stdout")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("utf-8 stderr")
}

/// The log's rows with the wall-clock columns left out (the only values that differ between
/// identical runs).
pub fn log_rows_without_timing(dir: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("log.csv")).expect("log");
    let timing = soccer_engine::train::WALL_CLOCK_COLUMNS;
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    text.lines()
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), header.len(), "a whole row: {l}");
            fields
                .iter()
                .zip(&header)
                .filter(|(_, h)| !timing.contains(h))
                .map(|(v, _)| *v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// A path relative to the repository root, with `/` separators, for stable snapshot names.
pub fn display(p: &Path) -> String {
    p.to_string_lossy().replace('\\', "/")
}

/// The first `n` trials of the 200-position set (`scenarios/eval_200.ron`), as a scenario of
/// their own (same seed, so the same first positions).
pub fn first_of_eval_200(n: usize) -> soccer_engine::config::Scenario {
    let dir = std::env::temp_dir().join(format!("soccer_engine_first_{}_{n}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let base = std::fs::canonicalize("scenarios/eval_200.ron").expect("shipped scenario");
    let file = dir.join("first.ron");
    let text = format!(
        "Scenario(name: \"eval_200_first\", base: {:?}, \
         protocol: Evaluation(seed: 202608, trials: Count({n})))",
        base.display().to_string()
    );
    std::fs::write(&file, text).expect("write");
    let scenario = soccer_engine::config::Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).ok();
    scenario
}
