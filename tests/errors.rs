use soccer_engine::config::ConfigFile;

use crate::util::{display, engine, ron_files, stderr};

/// The `// expect: ...` line of a fixture: a piece of the message it must fail with.
fn expectation(text: &str) -> &str {
    text.lines()
        .find_map(|l| l.trim().strip_prefix("// expect: "))
        .expect("every invalid fixture says `// expect: <message part>`")
}

/// Fixtures whose mistake has no position in the file (`// at: none`).
fn has_position(text: &str) -> bool {
    !text.lines().any(|l| l.trim() == "// at: none")
}

#[test]
fn every_invalid_fixture_fails_with_its_message_file_line_and_column() {
    let mut messages = String::new();
    for path in ron_files("tests/fixtures/invalid") {
        let text = std::fs::read_to_string(&path).expect("fixture");
        let Err(err) = ConfigFile::load(&path) else {
            panic!("{} should fail", display(&path))
        };
        let message = err.to_string();
        assert!(
            message.contains(expectation(&text)),
            "{}: got `{message}`",
            display(&path)
        );
        if has_position(&text) {
            assert!(
                err.position.is_some(),
                "{}: no line and column in `{message}`",
                display(&path)
            );
        }
        messages.push_str(&display(&path));
        messages.push_str("\n  ");
        messages.push_str(&message);
        messages.push('\n');
    }
    insta::assert_snapshot!("invalid_fixture_messages", messages);
}

#[test]
fn the_command_exits_2_on_each_invalid_fixture() {
    for path in ron_files("tests/fixtures/invalid") {
        let p = display(&path);
        let out = engine(&["validate", &p]);
        assert_eq!(out.status.code(), Some(2), "{p}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.starts_with("error: ") && err.contains(&p), "{p}: {err}");
    }
}
