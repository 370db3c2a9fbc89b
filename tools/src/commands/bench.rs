//! `engine bench [--json FILE]`: particle-updates per CPU-second and per
//! wall-second on fixed cases, on 1 and 2 threads. A benchmark, not a test:
//! nothing here asserts a speed.
//!
//! Cases:
//! * `alfven2d`: the Alfvén wave at NParticles = 128 (32 768 particles, Gaussian kernel);
//! * `box3d`: a 3-D periodic uniform MHD box of 64³ particles, cubic spline,
//!   η = 1.2 (≈ 58 neighbours within 2h), slightly perturbed velocities.

use crate::Failure;
use crate::cli::with_threads;
use clap::Args;
use spmhd_engine::params::{ParamValue, Params};
use spmhd_engine::prelude::WorkCounters;
use spmhd_engine::run::cpu_seconds;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Also write the results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Cases to run, comma separated (alfven2d, box3d).
    #[arg(long, value_delimiter = ',', default_value = "alfven2d,box3d")]
    pub cases: Vec<String>,
    /// Thread counts, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Timed steps per case (after the untimed first rate evaluation).
    #[arg(long, default_value_t = 5)]
    pub steps: u64,
}

struct Case {
    name: &'static str,
    problem: &'static str,
    sets: &'static [&'static str],
}

const CASES: [Case; 2] = [
    Case {
        name: "alfven2d",
        problem: "mhd_alfven",
        sets: &["Mode.NParticles=128"],
    },
    Case {
        name: "box3d",
        problem: "mhd_box",
        sets: &[
            "Problem.Dim=3",
            "Mode.NParticles=64",
            "Hydro.SelectKernelType=1",
            "Problem.VelocityPerturbation=0.01",
            "Problem.FieldPerturbation=0.01",
        ],
    },
];

fn params_of(case: &Case) -> Result<Params, Failure> {
    let problem = crate::commands::run::find_problem(case.problem)?;
    let sets: Vec<String> = case.sets.iter().map(|s| s.to_string()).collect();
    Ok(spmhd_problems::schema_for(problem).resolve(None, &sets)?)
}

pub fn run(a: &BenchArgs) -> Result<(), Failure> {
    let mut results = Vec::new();
    println!(
        "{:<10} {:>7} {:>9} {:>10} {:>12} {:>16} {:>17}",
        "case", "threads", "particles", "neighbours", "updates", "updates/cpu_s", "updates/wall_s"
    );
    for name in &a.cases {
        let case = CASES.iter().find(|c| c.name == name).ok_or_else(|| {
            Failure::input(format!(
                "unknown bench case '{name}' (cases: {})",
                CASES.map(|c| c.name).join(", ")
            ))
        })?;
        for &threads in &a.threads {
            let params = params_of(case)?.with("IO", "OutputFileNumber", ParamValue::Int(1))?;
            let steps = a.steps;
            let problem = crate::commands::run::find_problem(case.problem)?;
            let r = with_threads(Some(threads), move || -> Result<_, Failure> {
                let mut sim = spmhd_problems::simulation(problem, params);
                sim.initialise()?;
                let updates0 = sim.world().resource::<WorkCounters>().particle_updates;
                let (cpu0, wall0) = (cpu_seconds(), Instant::now());
                for _ in 0..steps {
                    let dt = sim
                        .world()
                        .resource::<spmhd_engine::prelude::TimestepLimit>()
                        .get();
                    sim.step(dt);
                }
                let cpu = cpu_seconds() - cpu0;
                let wall = wall0.elapsed().as_secs_f64();
                let updates = sim.world().resource::<WorkCounters>().particle_updates - updates0;
                let arr = sim
                    .world()
                    .resource::<spmhd_engine::prelude::ParticleArrays>();
                let neighbours = arr.pairs.total_pairs() as f64 / arr.len() as f64;
                Ok((arr.len(), neighbours, updates, cpu, wall))
            })??;
            let (n, neighbours, updates, cpu, wall) = r;
            println!(
                "{:<10} {:>7} {:>9} {:>10.1} {:>12} {:>16.4e} {:>17.4e}",
                case.name,
                threads,
                n,
                neighbours,
                updates,
                updates as f64 / cpu,
                updates as f64 / wall
            );
            results.push(serde_json::json!({
                "case": case.name, "threads": threads, "particles": n,
                "neighbours_per_particle": neighbours,
                "particle_updates": updates,
                "cpu_seconds": cpu, "wall_seconds": wall,
                "particle_updates_per_cpu_second": updates as f64 / cpu,
                "particle_updates_per_wall_second": updates as f64 / wall,
            }));
        }
    }
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&results).expect("serialises");
        std::fs::write(path, text + "\n")
            .map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}
