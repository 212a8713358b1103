//! Reading RON files: the parse options every file shares, ron's errors mapped to
//! [`ConfigError`] with file, line and column, and positions of names found after parsing.

use std::path::{Path, PathBuf};

use ron::extensions::Extensions;
use serde::de::DeserializeOwned;

use crate::error::{ConfigError, ErrorKind, Near, Position, Problem};
use crate::run_folder::read_bounded;

/// The RON options of every scenario and curriculum file: `implicit_some` is on, so an optional
/// field is written `init_from: "near_ball"` rather than `init_from: Some("near_ball")`.
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(Extensions::IMPLICIT_SOME)
}

/// The largest configuration file read (RON scenarios, curricula, drive and gains files, URDFs).
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// The text of one configuration file and the name it was given by.
#[derive(Clone, Debug)]
pub struct Source {
    /// The path as it was named (relative paths stay relative, for stable messages).
    pub path: PathBuf,
    /// The whole text of the file.
    pub text: String,
}

impl Source {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Source, ConfigError> {
        let fail = |why: String| ConfigError {
            path: path.to_owned(),
            position: None,
            kind: ErrorKind::Io(why),
            via: Vec::new(),
        };
        let bytes = read_bounded(path, MAX_CONFIG_BYTES).map_err(fail)?;
        let text = String::from_utf8(bytes).map_err(|_| fail("is not UTF-8 text".into()))?;
        Ok(Source {
            path: path.to_owned(),
            text,
        })
    }

    /// Builds a source from text in memory (tests, embedded files).
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Source {
        Source {
            path: path.into(),
            text: text.into(),
        }
    }

    /// Parses the whole text as `T`.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, ConfigError> {
        ron_options().from_str(&self.text).map_err(|e| {
            let position = Position {
                line: e.span.start.line,
                col: e.span.start.col,
            };
            let message = match self.fraction_at(position) {
                Some(number) => {
                    format!("expected an integer here, found the fractional number `{number}`")
                }
                None => e.code.to_string(),
            };
            self.error(Some(position), ErrorKind::Parse(message))
        })
    }

    /// The number written around `at` when `at` is the decimal point of a fractional number
    /// (where ron, reading an integer, stops and expects a comma).
    fn fraction_at(&self, at: Position) -> Option<String> {
        let line: Vec<char> = self
            .text
            .lines()
            .nth(at.line.checked_sub(1)?)?
            .chars()
            .collect();
        let k = at.col.checked_sub(1)?;
        let digit = |i: usize| line.get(i).is_some_and(char::is_ascii_digit);
        if line.get(k) != Some(&'.') || !digit(k.checked_sub(1)?) || !digit(k + 1) {
            return None;
        }
        let number = |c: &char| c.is_ascii_digit() || *c == '.' || *c == '-' || *c == '_';
        let start = (0..k).rev().take_while(|&i| number(&line[i])).last()?;
        let end = (k..line.len()).take_while(|&i| number(&line[i])).last()?;
        Some(line[start..=end].iter().collect())
    }

    /// An error in this file at `position`.
    pub fn error(&self, position: Option<Position>, kind: ErrorKind) -> ConfigError {
        ConfigError {
            path: self.path.clone(),
            position,
            kind,
            via: Vec::new(),
        }
    }

    /// An error located at the `nth` (from 0) quoted occurrence of `name` in the file, or at no
    /// position when the name is not written there (e.g. it came from a default).
    pub fn error_at(&self, name: &str, nth: usize, kind: ErrorKind) -> ConfigError {
        self.error(self.locate_quoted(name, nth), kind)
    }

    /// Position of the `nth` (from 0) occurrence of `"name"` outside comments.
    pub fn locate_quoted(&self, name: &str, nth: usize) -> Option<Position> {
        let needle = format!("\"{name}\"");
        self.locate(&needle, nth)
    }

    /// Position of the `nth` (from 0) occurrence of `needle` outside comments.
    pub fn locate(&self, needle: &str, nth: usize) -> Option<Position> {
        let code = mask_comments(&self.text);
        let offset = code.match_indices(needle).nth(nth)?.0;
        Some(position_of(&self.text, offset))
    }

    /// Position of the first occurrence of `needle` after the first occurrence of `anchor` (both
    /// outside comments); the anchor's own position when `needle` does not follow it.
    pub fn locate_after(&self, anchor: &str, needle: &str) -> Option<Position> {
        let code = mask_comments(&self.text);
        let start = code.find(anchor)?;
        let offset = code[start + anchor.len()..]
            .find(needle)
            .map_or(start, |i| start + anchor.len() + i);
        Some(position_of(&self.text, offset))
    }

    /// The identifier the file's top-level value starts with (`Scenario`, `Curriculum`), skipping
    /// comments and `#![enable(..)]` attributes.
    pub fn top_level_name(&self) -> Option<String> {
        let code = mask_comments(&self.text);
        let mut rest = code.trim_start();
        while let Some(after) = rest.strip_prefix("#!") {
            let end = after.find(']')?;
            rest = after[end + 1..].trim_start();
        }
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        (!name.is_empty()).then_some(name)
    }
}

impl Problem {
    /// The error this problem is in `source`.
    pub fn locate(self, source: &Source) -> ConfigError {
        match self.near {
            Some(Near::Text(text, nth)) => source.error(source.locate(&text, nth), self.kind),
            Some(Near::After { anchor, text }) => {
                source.error(source.locate_after(&anchor, &text), self.kind)
            }
            None => source.error(None, self.kind),
        }
    }
}

/// The text with every comment replaced by spaces (same byte offsets), so that searching it finds
/// only code. Strings are kept, including `//` inside them.
fn mask_comments(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = bytes.to_vec();
    let mut i = 0;
    let mut in_string = false;
    while i < bytes.len() {
        if in_string {
            match bytes[i] {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
        } else if bytes[i] == b'"' {
            in_string = true;
            i += 1;
        } else if bytes[i..].starts_with(b"//") {
            while i < bytes.len() && bytes[i] != b'\n' {
                out[i] = b' ';
                i += 1;
            }
        } else if bytes[i..].starts_with(b"/*") {
            while i < bytes.len() && !bytes[i..].starts_with(b"*/") {
                if bytes[i] != b'\n' {
                    out[i] = b' ';
                }
                i += 1;
            }
            for _ in 0..2.min(bytes.len() - i) {
                out[i] = b' ';
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    // Comment bytes (whole characters) became ASCII spaces and the rest is untouched, so this
    // stays valid UTF-8, and a match outside comments starts on a character boundary.
    String::from_utf8(out).unwrap_or_else(|_| text.to_owned())
}

/// Line and column (in characters, from 1) of a byte offset.
fn position_of(text: &str, offset: usize) -> Position {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = text[line_start..offset].chars().count() + 1;
    Position { line, col }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_skips_comments_and_counts_lines_from_one() {
        let src = Source::from_text("x.ron", "// \"a\" in a comment\n(\n  name: \"a\",\n)\n");
        assert_eq!(
            src.locate_quoted("a", 0),
            Some(Position { line: 3, col: 9 })
        );
        assert_eq!(src.locate_quoted("a", 1), None);
    }

    #[test]
    fn top_level_name_skips_attributes_and_comments() {
        let src = Source::from_text(
            "x.ron",
            "/* c */ #![enable(implicit_some)]\n// hi\nScenario(",
        );
        assert_eq!(src.top_level_name().as_deref(), Some("Scenario"));
        assert_eq!(Source::from_text("x", "(a: 1)").top_level_name(), None);
    }

    #[test]
    fn parse_errors_carry_line_and_column() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct T {
            #[expect(dead_code, reason = "only parsed")]
            a: u32,
        }
        let err = Source::from_text("t.ron", "(\n  b: 1,\n)")
            .parse::<T>()
            .unwrap_err();
        assert_eq!(err.position, Some(Position { line: 2, col: 3 }));
        assert!(err.to_string().starts_with("t.ron:2:3: "), "{err}");
    }
}
