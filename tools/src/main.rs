//! `engine`: run a problem, or one of the subcommands. See `engine --help`.

use std::process::ExitCode;

fn main() -> ExitCode {
    spmhd_tools::cli::main()
}
