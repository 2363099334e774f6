//! The `kanegen` command-line program.

use std::process::ExitCode;

fn main() -> ExitCode {
    kanegen::cli::run(kanegen::cli::parse_args())
}
