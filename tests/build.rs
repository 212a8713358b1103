//! `cargo build` and `cargo test` share one set of compiled dependencies: the features the
//! dev-dependencies switch on are named among the engine's own dependencies (Cargo.toml,
//! "Feature alignment"), so the two commands resolve the same features for every crate both
//! build. Where they differ, the test build compiles those crates, and everything above them,
//! a second time.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// A crate of the dependency graph: name, version, and whether it is a proc-macro.
type Unit = (String, String, bool);

/// Reads one line of `cargo tree --format '{p} [{f}]' --prefix none`: `name vX (..) [f,g]`.
fn parse_line(line: &str) -> Option<(Unit, BTreeSet<String>)> {
    let line = line.trim().trim_end_matches(" (*)");
    let open = line.rfind(" [")?;
    let features = line[open + 2..].strip_suffix(']')?;
    let head = &line[..open];
    let mut words = head.split_whitespace();
    let name = words.next()?.to_owned();
    let version = words.next()?.strip_prefix('v')?.to_owned();
    let proc_macro = head.contains("(proc-macro)");
    let features = features
        .split(',')
        .filter(|f| !f.is_empty())
        .map(str::to_owned)
        .collect();
    Some(((name, version, proc_macro), features))
}

/// Every crate's features, as `cargo tree` resolves them with the edge kinds `edges`.
fn features(edges: &str) -> BTreeMap<Unit, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args(["tree", "--offline", "--locked", "--prefix", "none"])
        .args(["--format", "{p} [{f}]", "-e", edges])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree -e {edges}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<Unit, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some((unit, f)) = parse_line(line) {
            map.entry(unit).or_default().extend(f);
        }
    }
    map
}

#[test]
fn a_tree_line_gives_its_crate_and_features() {
    let (unit, f) = parse_line("half v2.7.1 [alloc,default,std] (*)").expect("a line");
    assert_eq!(unit, ("half".into(), "2.7.1".into(), false));
    assert_eq!(
        f.into_iter().collect::<Vec<_>>(),
        ["alloc", "default", "std"]
    );
    let (unit, f) = parse_line("derive-new v0.7.0 (proc-macro) []").expect("a line");
    assert!(unit.2 && f.is_empty());
    let (unit, _) = parse_line("rapier3d v0.35.0 (/src/vendor/rapier3d) [dim3]").expect("a line");
    assert_eq!(unit.1, "0.35.0");
    assert!(parse_line("").is_none());
}

#[test]
fn the_test_build_resolves_the_features_of_the_engine_build() {
    let engine = features("features,normal,build");
    let tests = features("features,normal,build,dev");
    assert!(engine.len() > 100, "a real graph: {} crates", engine.len());
    let differ: Vec<String> = engine
        .iter()
        .filter(|(unit, f)| tests.get(*unit) != Some(f))
        .map(|(unit, f)| format!("{} {}: {f:?} -> {:?}", unit.0, unit.1, tests.get(unit)))
        .collect();
    assert!(
        differ.is_empty(),
        "the dev-dependencies switch on features the engine's build lacks; name them under \
         \"Feature alignment\" in Cargo.toml:\n{}",
        differ.join("\n")
    );
}
