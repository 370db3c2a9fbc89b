//! `engine bench [--json FILE]`: particle-updates per CPU-second and per
//! wall-second on fixed cases, on 1 and 2 threads. A benchmark, not a test:
//! nothing here asserts a speed.
//!
//! Cases:
//! * `alfven2d`: the Alfvén wave at NParticles = 128 (32 768 particles, Gaussian kernel);
//! * `box3d`: a 3-D periodic uniform MHD box of 64³ particles, cubic spline,
//!   η = 1.2 (≈ 58 neighbours within 2h), slightly perturbed velocities;
//! * `ot3d_slab`: the Orszag–Tang vortex as a 3-D periodic slab, 128 × 148 × 24
//!   particles (454 656) on a close-packed lattice, cubic spline, η = 1.2, MHD
//!   with cleaning: the 3-D Orszag–Tang of particle codes, whose order-unity
//!   gradients make every Riemann problem non-trivial (box3d's 1% ones do not);
//! * `blast_global`, `blast_individual`: a Sedov-like `mhd_blast` at 256²
//!   (B0 = 0.1, P_hot = 10⁴, so the centre's steps are ~100× shorter than the
//!   ambient gas's) run to TEnd = 0.004, where the shock is at r ≈ 0.35, with one
//!   global step and with individual steps. These run to TEnd instead of a
//!   fixed number of steps and also report `divb_mean` and the density along
//!   the diagonal (gridded 256², in the JSON), and the L1 difference of the
//!   two profiles when both ran.
//!
//! Under `mpiexec -n R engine bench …` (feature `mpi`) the fixed-step cases
//! run on R ranks × the given threads each: the updates are every rank's,
//! the wall time the slowest rank's, the CPU time every rank's (MPI's
//! waits poll, so it counts them too).

use crate::Failure;
use crate::cli::with_threads;
use crate::gridding::{GridSpec, grid_fields};
use crate::ranks::{is_first, ranks};
use clap::Args;
use spmhd_engine::params::{ParamValue, Params};
use spmhd_engine::prelude::{
    Domain, KernelChoice, Output, ParticleArrays, Silent, TimestepLimit, WorkCounters,
};
use spmhd_engine::run::cpu_seconds;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Also write the results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Cases to run, comma separated (alfven2d, box3d, ot3d_slab, blast_global,
    /// blast_individual). On 2 threads of a 2-core machine: alfven2d 1 s,
    /// box3d 12 s, ot3d_slab 23 s, blast_global 6 min, blast_individual 3 min
    /// (about twice that on 1 thread).
    #[arg(long, value_delimiter = ',', default_value = "alfven2d,box3d")]
    pub cases: Vec<String>,
    /// Thread counts, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Timed steps per case (after the untimed first rate evaluation).
    #[arg(long, default_value_t = 5)]
    pub steps: u64,
    /// Parameter overrides for every case, after the case's own (e.g. a
    /// smaller `Mode.NParticles` for a quick look; the figures are then not
    /// the benchmark's).
    #[arg(long, value_name = "Section.Key=VALUE")]
    pub set: Vec<String>,
}

struct Case {
    name: &'static str,
    problem: &'static str,
    sets: &'static [&'static str],
    /// Run to TEnd (and report the flow) instead of `--steps` steps.
    to_end: bool,
    /// Wall seconds of the case (set-up included, default steps) on 1 and
    /// 2 threads, measured on a 2-core machine (2026-12): said before it runs.
    seconds: [f64; 2],
}

impl Case {
    /// What the case should take on `threads` threads, as words.
    fn cost(&self, threads: usize) -> String {
        let s = match threads {
            1 => self.seconds[0],
            t => self.seconds[1] * 2.0 / t as f64,
        };
        if s < 90.0 {
            format!("about {s:.0} s")
        } else {
            format!("about {:.0} min", s / 60.0)
        }
    }
}

const SEDOV_BLAST: [&str; 5] = [
    "Mode.NParticles=256",
    "Problem.InitialFieldStrength=0.1",
    "Problem.PressureHot=1e4",
    "Time.TEnd=0.004",
    "IO.OutputFileNumber=1",
];

const CASES: [Case; 5] = [
    Case {
        name: "alfven2d",
        problem: "mhd_alfven",
        sets: &["Mode.NParticles=128"],
        to_end: false,
        seconds: [1.5, 0.8],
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
        to_end: false,
        seconds: [21.0, 12.0],
    },
    Case {
        name: "ot3d_slab",
        problem: "mhd_ot",
        sets: &[
            "Problem.Dim=3",
            "Mode.NParticles=128",
            "Problem.SlabLayers=24",
            "Hydro.SelectKernelType=1",
            "Hydro.KernelEta=1.2",
        ],
        to_end: false,
        seconds: [51.0, 23.0],
    },
    Case {
        name: "blast_global",
        problem: "mhd_blast",
        sets: &SEDOV_BLAST,
        to_end: true,
        seconds: [620.0, 330.0],
    },
    Case {
        name: "blast_individual",
        problem: "mhd_blast",
        sets: &[
            SEDOV_BLAST[0],
            SEDOV_BLAST[1],
            SEDOV_BLAST[2],
            SEDOV_BLAST[3],
            SEDOV_BLAST[4],
            "Time.IndividualTimeSteps=true",
        ],
        to_end: true,
        seconds: [300.0, 170.0],
    },
];

/// Cells along each axis of the gridded density whose diagonal is reported.
const PROFILE_CELLS: usize = 256;

/// The case's parameters, with the user's `--set` overrides after its own.
fn params_of(case: &Case, extra: &[String]) -> Result<Params, Failure> {
    let problem = crate::commands::run::find_problem(case.problem)?;
    let mut sets: Vec<String> = case.sets.iter().map(|s| s.to_string()).collect();
    sets.extend(extra.iter().cloned());
    Ok(crate::app::catalogue()
        .schema_for(problem)
        .resolve(None, &sets)?)
}

/// What a to-TEnd case reports of the flow.
struct Flow {
    divb_mean: f64,
    diagonal: Vec<f64>,
}

/// The density along the box diagonal (lower left to upper right), gridded.
fn diagonal_density(sim: &mut spmhd_engine::run::Simulation) -> Result<Vec<f64>, Failure> {
    let world = sim.world_mut();
    let snapshot = spmhd_engine::recording::collect_snapshot(world);
    let domain = world.resource::<Domain>().clone();
    let kernel = world.resource::<KernelChoice>().0;
    let spec = GridSpec::whole(&domain, PROFILE_CELLS, PROFILE_CELLS);
    let g = grid_fields(&snapshot, &domain, kernel, spec, &["rho".to_string()])?;
    let rho = g.field("rho").expect("gridded rho");
    Ok((0..PROFILE_CELLS)
        .map(|i| rho[i * PROFILE_CELLS + i])
        .collect())
}

/// Σ|a − b| / Σ|b|.
fn profile_l1(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum();
    d / b.iter().map(|y| y.abs()).sum::<f64>()
}

pub fn run(a: &BenchArgs) -> Result<(), Failure> {
    let mut results = Vec::new();
    let mut profiles: Vec<(&str, usize, Flow)> = Vec::new();
    let rank_count = ranks().map_or(1, |r| r.size());
    if is_first() {
        println!(
            "{:<16} {:>7} {:>9} {:>10} {:>12} {:>16} {:>17}",
            "case",
            if rank_count > 1 {
                "ranks×t"
            } else {
                "threads"
            },
            "particles",
            "neighbours",
            "updates",
            "updates/cpu_s",
            "updates/wall_s"
        );
    }
    for name in &a.cases {
        let case = CASES.iter().find(|c| c.name == name).ok_or_else(|| {
            Failure::input(format!(
                "unknown bench case '{name}' (cases: {})",
                CASES.map(|c| c.name).join(", ")
            ))
        })?;
        if case.to_end && rank_count > 1 {
            return Err(Failure::input(format!(
                "bench case '{name}' runs to TEnd and compares profiles on one process; \
                 on several ranks only the fixed-step cases run (alfven2d, box3d, ot3d_slab)"
            )));
        }
        for &threads in &a.threads {
            let cost = if a.set.is_empty() {
                format!("{} on a 2-core machine", case.cost(threads))
            } else {
                "sizes changed by --set".to_string()
            };
            if is_first() {
                eprintln!("bench: {} on {threads} thread(s), {cost}", case.name);
            }
            let params =
                params_of(case, &a.set)?.with("IO", "OutputFileNumber", ParamValue::Int(1))?;
            let steps = a.steps;
            let problem = crate::commands::run::find_problem(case.problem)?;
            let to_end = case.to_end;
            let r = with_threads(Some(threads), move || -> Result<_, Failure> {
                let sim = crate::app::catalogue().simulation(problem, params);
                let mut sim = crate::commands::run::on_ranks(sim);
                if to_end {
                    let s = sim.run(Output::None, &mut Silent)?;
                    let updates = s.json["particle_updates"].as_u64().unwrap_or(0);
                    let flow = Flow {
                        divb_mean: s.f64("divb_mean").unwrap_or(f64::NAN),
                        diagonal: diagonal_density(&mut sim)?,
                    };
                    let arr = sim.world().resource::<ParticleArrays>();
                    let neighbours = arr.pairs.total_pairs() as f64 / arr.len() as f64;
                    let (cpu, wall) = (
                        s.f64("cpu_seconds").unwrap(),
                        s.f64("wall_seconds").unwrap(),
                    );
                    return Ok((arr.len(), neighbours, updates, cpu, wall, Some(flow)));
                }
                sim.initialise()?;
                let updates0 = sim.world().resource::<WorkCounters>().particle_updates;
                let (cpu0, wall0) = (cpu_seconds(), Instant::now());
                for _ in 0..steps {
                    let dt = sim.world().resource::<TimestepLimit>().get();
                    sim.step(dt);
                }
                let cpu = cpu_seconds() - cpu0;
                let wall = wall0.elapsed().as_secs_f64();
                let updates = sim.world().resource::<WorkCounters>().particle_updates - updates0;
                let arr = sim.world().resource::<ParticleArrays>();
                // On ranks: every rank's own particles, updates and CPU, the slowest wall.
                let own = (0..arr.len()).filter(|&i| !arr.halo[i]);
                let n = own.clone().count() as u64;
                let pairs = own.map(|i| arr.pairs.range(i).len() as u64).sum::<u64>();
                let (n, pairs, updates, cpu, wall) = match ranks() {
                    Some(r) => (
                        r.total(n),
                        r.total(pairs),
                        r.total(updates),
                        r.gather(&[cpu]).iter().sum(),
                        r.max(wall),
                    ),
                    None => (n, pairs, updates, cpu, wall),
                };
                Ok((
                    n as usize,
                    pairs as f64 / n as f64,
                    updates,
                    cpu,
                    wall,
                    None,
                ))
            })??;
            let (n, neighbours, updates, cpu, wall, flow) = r;
            if !is_first() {
                continue;
            }
            let threads_shown = if rank_count > 1 {
                format!("{rank_count}×{threads}")
            } else {
                threads.to_string()
            };
            println!(
                "{:<16} {:>7} {:>9} {:>10.1} {:>12} {:>16.4e} {:>17.4e}",
                case.name,
                threads_shown,
                n,
                neighbours,
                updates,
                updates as f64 / cpu,
                updates as f64 / wall
            );
            let mut row = serde_json::json!({
                "case": case.name, "threads": threads, "ranks": rank_count, "particles": n,
                "neighbours_per_particle": neighbours,
                "particle_updates": updates,
                "cpu_seconds": cpu, "wall_seconds": wall,
                "particle_updates_per_cpu_second": updates as f64 / cpu,
                "particle_updates_per_wall_second": updates as f64 / wall,
            });
            if let Some(f) = flow {
                println!(
                    "{:<16} {:>7} to TEnd: {wall:.1} s wall, {cpu:.1} s CPU, divb_mean {:.4e}",
                    "", "", f.divb_mean
                );
                row["divb_mean"] = f.divb_mean.into();
                row["diagonal_density"] = f.diagonal.clone().into();
                profiles.push((case.name, threads, f));
            }
            results.push(row);
        }
    }
    // Individual against global steps, at the same thread count.
    for (name, threads, f) in profiles.iter().filter(|p| p.0 == "blast_individual") {
        if let Some((_, _, g)) = profiles
            .iter()
            .find(|p| p.0 == "blast_global" && p.1 == *threads)
        {
            let l1 = profile_l1(&f.diagonal, &g.diagonal);
            println!(
                "{name} vs blast_global ({threads} threads): diagonal density L1 {l1:.3e}, divb_mean ratio {:.3}",
                f.divb_mean / g.divb_mean
            );
        }
    }
    if let Some(path) = a.json.as_ref().filter(|_| is_first()) {
        let text = serde_json::to_string_pretty(&results).expect("serialises");
        std::fs::write(path, text + "\n")
            .map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}
