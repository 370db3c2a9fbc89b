//! `engine bench`: placeholder filled below.
use crate::Failure;
use clap::Args;

#[derive(Args, Debug)]
pub struct BenchArgs {}

pub fn run(_a: &BenchArgs) -> Result<(), Failure> {
    Err(Failure::run("not yet"))
}
