//! Errors of loading and validating scenario and curriculum files.
//!
//! Every error names the file and, where the mistake has one, the line and column, and says what
//! was found and what was expected. The command line prints them as `file:line:col: message` and
//! exits with status 2.

use std::fmt;
use std::path::PathBuf;

/// A line and column in a file, both counted from 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub col: usize,
}

/// A mistake in a configuration file.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// The file the mistake is in, as it was named to the engine.
    pub path: PathBuf,
    /// Where in the file, when the mistake has a position.
    pub position: Option<Position>,
    /// What is wrong.
    pub kind: ErrorKind,
    /// How the engine came to read this file when it was not the one named to it, nearest
    /// referrer first (e.g. "base of `near_ball.ron`", "scenario of curriculum `c.ron`").
    pub via: Vec<String>,
}

/// What is wrong with a configuration file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    /// Occurs when the file cannot be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// Occurs when the text is not valid RON for the schema: a syntax error, an unknown field or
    /// variant, a wrong type, or a value that is out of range for its field.
    #[error("{0}")]
    Parse(String),
    /// Occurs when a name refers to nothing: an unknown partition, cell, stage or file kind.
    #[error("unknown {what}: `{found}`; expected one of: {}", list(.known))]
    UnknownName {
        /// What kind of name (e.g. "partition").
        what: String,
        /// The name found.
        found: String,
        /// The names that would have been accepted.
        known: Vec<String>,
    },
    /// Occurs when two entries of one list carry the same label.
    #[error("duplicate {what} `{name}`: labels must be unique")]
    Duplicate {
        /// What kind of label (e.g. "reward term label").
        what: String,
        /// The repeated label.
        name: String,
    },
    /// Occurs when a value is well-formed but does not make sense: an empty region, a split line
    /// outside the field, a reference to a stage of the wrong kind or a later stage.
    #[error("{0}")]
    Invalid(String),
    /// Occurs when a scenario's `base` chain comes back to a file already in it.
    #[error("the `base` chain loops: {}", .0.join(" -> "))]
    BaseCycle(Vec<String>),
    /// Occurs when a field without default is absent and no `base` scenario supplies it.
    #[error("missing field `{0}` (required when the scenario has no `base` that gives it)")]
    Missing(String),
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "(none defined)".to_owned()
    } else {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(p) = self.position {
            write!(f, ":{}:{}", p.line, p.col)?;
        }
        write!(f, ": {}", self.kind)?;
        if !self.via.is_empty() {
            write!(f, " ({})", self.via.join(", "))?;
        }
        Ok(())
    }
}

impl ConfigError {
    /// This error, noting that `referrer` led to its file as `how` (e.g. "base", "scenario of
    /// curriculum"), unless the error is in `referrer` itself.
    pub fn reached_from(mut self, how: &str, referrer: &std::path::Path) -> ConfigError {
        if self.path != referrer {
            self.via.push(format!("{how} `{}`", referrer.display()));
        }
        self
    }
}

impl std::error::Error for ConfigError {}

/// A mistake found while resolving a value that does not know its file: the kind, and a name
/// written in the file near the mistake (located later, by [`Problem::locate`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// What is wrong.
    pub kind: ErrorKind,
    /// Where in the file to report it, when known.
    pub near: Option<Near>,
}

/// Text in a file to report the position of.
#[derive(Clone, Debug, PartialEq)]
pub enum Near {
    /// The `nth` occurrence (from 0) of the text (a quoted name, or a key such as `ball:`).
    Text(String, usize),
    /// The first occurrence of `text` after the first occurrence of `anchor` (a reference inside
    /// the stage whose quoted name is `anchor`).
    After {
        /// Text that comes first (e.g. a stage's quoted name).
        anchor: String,
        /// The text to locate.
        text: String,
    },
}

impl Problem {
    /// A problem of no known position.
    pub fn new(kind: ErrorKind) -> Problem {
        Problem { kind, near: None }
    }

    /// A problem located at the first quoted occurrence of `name`.
    pub fn at(name: &str, kind: ErrorKind) -> Problem {
        Problem::at_nth(name, 0, kind)
    }

    /// A problem located at the `nth` quoted occurrence of `name`.
    pub fn at_nth(name: &str, nth: usize, kind: ErrorKind) -> Problem {
        Problem {
            kind,
            near: Some(Near::Text(format!("\"{name}\""), nth)),
        }
    }

    /// A problem located at the quoted `name` inside the stage (or entry) whose quoted name is
    /// `owner`.
    pub fn in_owner(owner: &str, name: &str, kind: ErrorKind) -> Problem {
        Problem {
            kind,
            near: Some(Near::After {
                anchor: format!("\"{owner}\""),
                text: format!("\"{name}\""),
            }),
        }
    }

    /// An invalid value near `name`.
    pub fn invalid(name: &str, message: impl Into<String>) -> Problem {
        Problem::at(name, ErrorKind::Invalid(message.into()))
    }

    /// Locates a problem that has no position yet at the first occurrence of `text`.
    pub fn or_near(mut self, text: &str) -> Problem {
        if self.near.is_none() {
            self.near = Some(Near::Text(text.to_owned(), 0));
        }
        self
    }
}
