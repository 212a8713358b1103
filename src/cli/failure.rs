//! Why a command failed, and the exit status each reason gives (see [`crate::cli`]).

use std::io;
use std::process::ExitCode;

use crate::error::ConfigError;
use crate::pipeline::RunError;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// An invalid scenario, curriculum or gains file (exit status 2).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A curriculum run stopped (2, 1 or 130 by its reason).
    #[error(transparent)]
    Run(RunError),
    /// An invalid robot file (2).
    #[error(transparent)]
    Robot(#[from] crate::robot::RobotError),
    /// Valid files asked for something impossible, or a flag was out of range (2).
    #[error("{0}")]
    Usage(String),
    /// The work itself failed (1).
    #[error("{0}")]
    Failed(String),
    /// Ctrl-C stopped the command cleanly (130); the message says where and what is kept.
    #[error("{0}")]
    Interrupted(String),
    /// Reading or writing the standard streams failed (1; a closed pipe is success).
    #[error("{0}")]
    Io(#[from] io::Error),
}

/// A run folder in use exits 2, as `engine run`'s does; any other failure of training exits 1.
impl From<crate::train::TrainError> for Failure {
    fn from(e: crate::train::TrainError) -> Failure {
        match e {
            crate::train::TrainError::Folder(m) => Failure::Usage(m),
            crate::train::TrainError::Failed(m) => Failure::Failed(m),
        }
    }
}

impl Failure {
    /// The exit status.
    pub fn status(&self) -> u8 {
        match self {
            Failure::Config(_)
            | Failure::Usage(_)
            | Failure::Robot(_)
            | Failure::Run(RunError::Config(_) | RunError::Folder(_)) => 2,
            Failure::Run(RunError::Interrupted { .. }) | Failure::Interrupted(_) => 130,
            Failure::Run(RunError::Stage { .. }) | Failure::Io(_) | Failure::Failed(_) => 1,
        }
    }
}

/// The exit status of a command's outcome; a failure is printed as `error: ...` first. A closed
/// standard output (`engine sample ... | head`) is success.
pub fn exit(result: Result<ExitCode, Failure>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(Failure::Io(e)) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {failure}");
            ExitCode::from(failure.status())
        }
    }
}
