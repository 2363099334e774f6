//! The `kanegen` command-line program.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    kanegen::cli::run(kanegen::cli::Cli::parse())
}
