//! Configuration files: the scenario and curriculum languages (RON), loaded in two phases:
//! parse (serde, with ron's line and column on every syntax or schema mistake), then resolve
//! (names to references, ranges, regions and stage order checked), in the manner of a compiler.

pub mod curriculum;
pub mod locomotion;
pub mod num;
pub mod rules;
pub mod scenario;
pub mod source;

use std::path::{Component, Path, PathBuf};

use serde::Serialize;
use sha2::{Digest, Sha256};

pub use curriculum::{Curriculum, CurriculumFile, Stage};
pub use scenario::{MassMatrix, Scenario, ScenarioFile, ScenarioSpec};
pub use source::Source;

use crate::error::{ConfigError, ErrorKind};

/// A loaded file of either kind.
#[derive(Clone, Debug)]
pub enum ConfigFile {
    /// A `Scenario(..)` file.
    Scenario(Box<Scenario>),
    /// A `Curriculum(..)` file.
    Curriculum(Box<Curriculum>),
    /// A `Locomotion(..)` file.
    Locomotion(Box<locomotion::Locomotion>),
}

impl ConfigFile {
    /// Loads `path` as a scenario, a curriculum or a locomotion task, by the name of its top-level
    /// value.
    pub fn load(path: &Path) -> Result<ConfigFile, ConfigError> {
        let source = Source::read(path)?;
        match source.top_level_name().as_deref() {
            Some("Scenario") => Ok(ConfigFile::Scenario(Box::new(Scenario::load(path)?))),
            Some("Curriculum") => Ok(ConfigFile::Curriculum(Box::new(Curriculum::load(path)?))),
            Some("Locomotion") => Ok(ConfigFile::Locomotion(Box::new(
                locomotion::Locomotion::from_source(&source)?,
            ))),
            found => Err(source.error(
                found
                    .and_then(|n| source.locate(n, 0))
                    .or(Some(crate::error::Position { line: 1, col: 1 })),
                ErrorKind::UnknownName {
                    what: "file kind".into(),
                    found: found.unwrap_or("(none)").to_owned(),
                    known: vec!["Scenario".into(), "Curriculum".into(), "Locomotion".into()],
                },
            )),
        }
    }

    /// The resolved file as RON.
    pub fn to_ron(&self) -> String {
        match self {
            ConfigFile::Scenario(s) => s.to_ron(),
            ConfigFile::Curriculum(c) => c.to_ron(),
            ConfigFile::Locomotion(l) => l.to_ron(),
        }
    }
}

/// `relative` read from the folder of `file` (absolute paths stay as they are), with `.` and
/// `dir/..` steps removed so messages show `scenarios/a.ron`, not `curricula/../scenarios/a.ron`.
pub fn relative_to(file: &Path, relative: &str) -> PathBuf {
    let joined = file.parent().unwrap_or(Path::new("")).join(relative);
    let mut out: Vec<Component<'_>> = Vec::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out.iter().collect()
}

/// A resolved value as pretty RON, in the same dialect the loader reads, named `top` (only the
/// top-level value carries its name, as files are written).
pub fn to_ron<T: Serialize>(top: &str, value: &T) -> String {
    let pretty = ron::ser::PrettyConfig::new().indentor("    ".to_owned());
    let body = source::ron_options()
        .to_string_pretty(value, pretty)
        .expect("resolved configs serialise");
    format!("{top}{body}\n")
}

/// SHA-256 of `text` in lowercase hex.
pub fn sha256_hex(text: &str) -> String {
    sha256_bytes_hex(text.as_bytes())
}

/// SHA-256 of `bytes` in lowercase hex.
pub fn sha256_bytes_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 of the bytes of the file at `path` in lowercase hex; the error names the file.
pub fn sha256_file_hex(path: &std::path::Path) -> Result<String, String> {
    let bytes =
        std::fs::read(path).map_err(|e| format!("{}: cannot be read: {e}", path.display()))?;
    Ok(sha256_bytes_hex(&bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_are_read_from_the_file_folder_and_normalised() {
        assert_eq!(
            relative_to(Path::new("curricula/a.ron"), "../scenarios/b.ron"),
            PathBuf::from("scenarios/b.ron")
        );
        assert_eq!(
            relative_to(Path::new("scenarios/a.ron"), "./b.ron"),
            PathBuf::from("scenarios/b.ron")
        );
        assert_eq!(
            relative_to(Path::new("a.ron"), "b.ron"),
            PathBuf::from("b.ron")
        );
        assert_eq!(
            relative_to(Path::new("x/a.ron"), "/abs/b.ron"),
            PathBuf::from("/abs/b.ron")
        );
    }
}
