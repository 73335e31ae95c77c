//! The `adaptone` command line: a thin layer over the library.
//!
//! Exit status: 0 ok, 1 processing error (unreadable input, failed write),
//! 2 bad configuration or arguments, 130 interrupted.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
