//! `engine --problem NAME [--param FILE] [--set K=V]...`: one run.

use crate::Failure;
use crate::cli::{RunArgs, with_threads};
use crate::progress::Bar;
use spmhd_engine::params::Params;
use spmhd_engine::run::Output;
use spmhd_problems::Problem;

/// Looks a problem up by name; unknown names get the nearest and the list.
pub fn find_problem(name: &str) -> Result<&'static dyn Problem, Failure> {
    spmhd_problems::find(name).ok_or_else(|| {
        let names: Vec<&str> = spmhd_problems::all().iter().map(|p| p.name()).collect();
        let near = names
            .iter()
            .map(|n| (strsim::levenshtein(name, n), *n))
            .min()
            .filter(|(d, _)| *d <= 4)
            .map(|(_, n)| format!("did you mean '{n}'? "))
            .unwrap_or_default();
        Failure::input(format!(
            "unknown problem '{name}'; {near}(problems: {})",
            names.join(", ")
        ))
    })
}

/// The effective parameters of a run of `problem`.
pub fn resolve_params(problem: &dyn Problem, args: &RunArgs) -> Result<Params, Failure> {
    Ok(spmhd_problems::schema_for(problem).resolve(args.param.as_deref(), &args.set)?)
}

pub fn run(args: &RunArgs) -> Result<(), Failure> {
    if args.list_problems {
        for p in spmhd_problems::all() {
            println!("{:<14} {}", p.name(), p.summary());
        }
        return Ok(());
    }
    let name = args.problem.as_deref().ok_or_else(|| {
        Failure::input("no problem given: use --problem NAME (see --list-problems)")
    })?;
    let problem = find_problem(name)?;
    let params = resolve_params(problem, args)?;
    if args.print_params {
        print!("{}", params.to_toml());
        return Ok(());
    }
    let quiet = args.quiet;
    let summary = with_threads(args.threads, move || {
        let mut sim = spmhd_problems::simulation(problem, params);
        sim.run(Output::Files, &mut Bar::new(quiet))
    })??;
    if !quiet {
        let dir = summary
            .out_dir
            .as_ref()
            .map(|d| d.display().to_string())
            .unwrap_or_default();
        eprintln!(
            "{}: {} particles, {} steps to t = {:.6}; energy error {:.2e}; outputs in {dir}",
            name,
            summary.json["n_particles"],
            summary.json["steps"],
            summary.f64("t_end").unwrap_or(0.0),
            summary.f64("energy_rel_error").unwrap_or(f64::NAN),
        );
    }
    Ok(())
}
