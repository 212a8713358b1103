//! The `engine` command: a thin shell over [`soccer_engine::cli`].

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    soccer_engine::cli::main(soccer_engine::cli::Cli::parse())
}
