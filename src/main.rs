//! The `warpbench` binary: parse the command line and dispatch (see [`warpbench::cli`]).

use std::process::ExitCode;

fn main() -> ExitCode {
    warpbench::cli::main()
}
