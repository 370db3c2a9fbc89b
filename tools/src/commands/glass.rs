//! `engine glass --n N --out FILE.npz`: makes a glass sphere of about N
//! equal-mass particles (unit radius, exact mirror symmetry about the three
//! mid-planes) for `mhd_collapse` (`Mode.ICFFile = FILE.npz`); see
//! `spmhd_problems::glass` for the method.

use crate::Failure;
use clap::Args;
use spmhd_problems::glass;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct GlassArgs {
    /// About how many particles the sphere holds (the exact count is printed).
    #[arg(long, value_name = "N")]
    pub n: f64,
    /// The .npz to write (array `pos`, shape (N, 3)).
    #[arg(long, value_name = "FILE.npz")]
    pub out: PathBuf,
    /// Stop once the rms density fluctuation is below this (the method's floor is ≈ 0.0065).
    #[arg(long, default_value_t = 0.0075)]
    pub tolerance: f64,
    /// Give up after this many relaxation steps.
    #[arg(long, default_value_t = 2000)]
    pub max_steps: usize,
    /// Seed of the random start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

pub fn run(a: &GlassArgs) -> Result<(), Failure> {
    if !(a.n.is_finite() && a.n >= 100.0 && a.n <= 1e8) {
        return Err(Failure::input(format!(
            "--n {}: give a particle count from 100 to 1e8",
            a.n
        )));
    }
    if !(a.tolerance > 0.0 && a.tolerance < 1.0) {
        return Err(Failure::input(format!(
            "--tolerance {}: must lie in (0, 1)",
            a.tolerance
        )));
    }
    // A glass keeps a few arrays and one neighbour pass per particle: ~1 KiB.
    if let Some(why) = spmhd_problems::beyond_memory(a.n * 1024.0) {
        return Err(Failure::input(format!(
            "--n {}: a glass of that many particles would {why}",
            a.n
        )));
    }
    let n = a.n.round() as usize;
    let sphere = crate::cli::with_threads(a.threads, || {
        glass::make_glass_sphere(n, a.seed, a.tolerance, a.max_steps, |s, r| {
            if s % 50 == 0 {
                eprintln!("step {s}: rms density fluctuation {:.3}%", 100.0 * r);
            }
            !spmhd_engine::run::stop_requested()
        })
    })?;
    if sphere.report.interrupted {
        return Err(Failure::interrupted(format!(
            "interrupted at step {} ({:.3}% rms); {} not written",
            sphere.report.steps,
            100.0 * sphere.report.density_rms,
            a.out.display()
        )));
    }
    glass::write_npz(&sphere, &a.out).map_err(Failure::run)?;
    let r = &sphere.report;
    println!(
        "{}: {} particles; rms density fluctuation {:.3}% (max {:.2}%) after {} steps",
        a.out.display(),
        sphere.pos.len(),
        100.0 * r.density_rms,
        100.0 * r.density_max,
        r.steps
    );
    if r.density_rms >= a.tolerance {
        return Err(Failure::run(format!(
            "the relaxation stopped at {} steps above --tolerance {} (file written anyway)",
            r.steps, a.tolerance
        )));
    }
    Ok(())
}
