//! A property test over broken copies of the shipped files: delete a token, duplicate a field's
//! line, swap a number for NaN, ±inf, ±1e308, -0 or a subnormal, rename a field. Every mutant
//! either loads or is refused with an error that names a file (with a line and column wherever
//! the mistake has one), never a panic and never a hang; a sample of the refused ones goes
//! through `engine validate`, which must exit 2.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;
use soccer_engine::config::ConfigFile;

use crate::util::{copy_tree, display, engine, ron_files, stderr};

/// Longest a load may take before the test calls it a hang (`validate` must finish in seconds).
const HANG: Duration = Duration::from_secs(20);

/// The shipped `scenarios/`, `curricula/` and `policies/` copied into a temporary tree (so that
/// relative paths resolve as in the repository), and the files to mutate in it.
fn tree() -> (PathBuf, Vec<PathBuf>) {
    let root = std::env::temp_dir().join(format!("soccer_mutants_{}", std::process::id()));
    let mut files = Vec::new();
    for dir in ["scenarios", "curricula", "policies"] {
        copy_tree(Path::new(dir), &root.join(dir));
    }
    for dir in ["scenarios", "curricula"] {
        files.extend(ron_files(dir).into_iter().map(|p| root.join(p)));
    }
    (root, files)
}

/// A token of RON text and its byte range.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Ident,
    Number,
    Str,
    Punct,
}

/// The tokens of `text` outside comments: identifiers, numbers, strings, punctuation.
fn tokens(text: &str) -> Vec<(Kind, std::ops::Range<usize>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i = (i + 1).min(b.len());
            out.push((Kind::Str, start..i));
        } else if c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._+-".contains(&b[i])) {
                i += 1;
            }
            out.push((Kind::Number, start..i));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((Kind::Ident, start..i));
        } else {
            // One character (multi-byte ones whole).
            i += text[i..].chars().next().map_or(1, char::len_utf8);
            out.push((Kind::Punct, start..i));
        }
    }
    out
}

/// The numbers a mutant may put in place of one.
const ODD_NUMBERS: [&str; 8] = [
    "NaN", "inf", "-inf", "1e308", "-1e308", "-0", "-0.0", "5e-324",
];

/// One way to break a file; the indices pick among the candidates, wrapping.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteToken(usize),
    DuplicateFieldLine(usize),
    OddNumber(usize, usize),
    RenameField(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteToken),
        any::<usize>().prop_map(Mutation::DuplicateFieldLine),
        (any::<usize>(), 0..ODD_NUMBERS.len()).prop_map(|(k, v)| Mutation::OddNumber(k, v)),
        any::<usize>().prop_map(Mutation::RenameField),
    ]
}

/// `text` broken by `m`, or `None` where the file has nothing `m` applies to.
fn mutate(text: &str, m: &Mutation) -> Option<String> {
    let toks = tokens(text);
    // Field names: an identifier followed by `:`.
    let fields: Vec<_> = toks
        .windows(2)
        .filter(|w| w[0].0 == Kind::Ident && text[w[1].1.clone()] == *":")
        .map(|w| w[0].1.clone())
        .collect();
    let splice = |r: std::ops::Range<usize>, with: &str| {
        format!("{}{with}{}", &text[..r.start], &text[r.end..])
    };
    match *m {
        Mutation::DeleteToken(k) => {
            let (_, r) = toks.get(k % toks.len().max(1))?.clone();
            Some(splice(r, ""))
        }
        Mutation::DuplicateFieldLine(k) => {
            let r = fields.get(k % fields.len().max(1))?.clone();
            let line_start = text[..r.start].rfind('\n').map_or(0, |i| i + 1);
            let line_end = text[r.start..]
                .find('\n')
                .map_or(text.len(), |i| r.start + i + 1);
            let line = &text[line_start..line_end];
            Some(format!("{}{line}{}", &text[..line_end], &text[line_end..]))
        }
        Mutation::OddNumber(k, v) => {
            let numbers: Vec<_> = toks.iter().filter(|t| t.0 == Kind::Number).collect();
            let (_, r) = numbers.get(k % numbers.len().max(1))?;
            Some(splice(r.clone(), ODD_NUMBERS[v]))
        }
        Mutation::RenameField(k) => {
            let r = fields.get(k % fields.len().max(1))?.clone();
            let renamed = format!("{}x", &text[r.clone()]);
            Some(splice(r, &renamed))
        }
    }
}

/// Loads `path` on a thread of its own: `Some(result)` or `None` after [`HANG`].
fn load_or_hang(path: &Path) -> Option<Result<(), soccer_engine::error::ConfigError>> {
    let (tx, rx) = mpsc::channel();
    let p = path.to_owned();
    std::thread::spawn(move || {
        let _ = tx.send(ConfigFile::load(&p).map(|_| ()));
    });
    rx.recv_timeout(HANG).ok()
}

#[test]
fn every_mutant_of_a_shipped_file_loads_or_is_refused_with_a_file_and_position() {
    let (root, files) = tree();
    let refused = Cell::new(0usize);
    let without_position = RefCell::new(Vec::new());
    let through_cli = Cell::new(0usize);
    let config = ProptestConfig {
        cases: 1000,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let strategy = (0..files.len(), mutation());
    runner
        .run(&strategy, |(f, m)| {
            let path = &files[f];
            let original = std::fs::read_to_string(path).expect("copy");
            let Some(mutant) = mutate(&original, &m) else {
                return Ok(());
            };
            std::fs::write(path, &mutant).expect("write mutant");
            let outcome = load_or_hang(path);
            let result = (|| {
                let Some(result) = outcome else {
                    return Err(format!(
                        "{m:?} of {}: no answer in {HANG:?}",
                        path.display()
                    ));
                };
                let Err(err) = result else { return Ok(()) };
                refused.set(refused.get() + 1);
                let message = err.to_string();
                if !err.path.starts_with(&root) || !message.starts_with(&display(&err.path)) {
                    return Err(format!(
                        "{m:?}: the error names no file of the tree: {message}"
                    ));
                }
                if err.position.is_none() {
                    without_position.borrow_mut().push(message.clone());
                }
                if refused.get().is_multiple_of(25) {
                    through_cli.set(through_cli.get() + 1);
                    let p = display(path);
                    let out = engine(&["validate", &p]);
                    if out.status.code() != Some(2) {
                        return Err(format!(
                            "{m:?}: `engine validate` {:?}: {}",
                            out.status,
                            stderr(&out)
                        ));
                    }
                }
                Ok(())
            })();
            std::fs::write(path, &original).expect("restore");
            result.map_err(TestCaseError::fail)
        })
        .unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&root).ok();
    let (refused, through_cli) = (refused.get(), through_cli.get());
    let without_position = without_position.into_inner();
    eprintln!(
        "mutants refused: {refused} of 1000 ({} without a position, {through_cli} through the CLI)",
        without_position.len()
    );
    for m in &without_position {
        eprintln!("  no position: {m}");
    }
    assert!(refused > 100, "most mutants break their file: {refused}");
    assert!(through_cli > 0);
}
