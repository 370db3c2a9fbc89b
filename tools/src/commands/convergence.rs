//! `engine convergence`: placeholder filled below.
use crate::Failure;
use clap::Args;

#[derive(Args, Debug)]
pub struct ConvergenceArgs {}

pub fn run(_a: &ConvergenceArgs) -> Result<(), Failure> {
    Err(Failure::run("not yet"))
}
