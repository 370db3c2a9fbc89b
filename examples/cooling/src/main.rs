//! `engine_cooling`: the `engine` command with Newtonian cooling added, e.g.
//! `engine_cooling --problem mhd_blast --set Cooling.Enabled=true`.

use std::process::ExitCode;

fn main() -> ExitCode {
    spmhd_tools::Engine::new()
        .physics(&spmhd_example_cooling::NewtonianCooling)
        .main()
}
