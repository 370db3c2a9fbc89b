//! `engine convergence --problem mhd_alfven --n 16,32,64,128`: runs a resolution
//! series and tabulates the error against the exact solution, the observed
//! order between successive resolutions, and the cost; writes the table
//! (`convergence.csv`) and the error against CPU seconds (`cost_error.png`, or
//! `.svg`/`.pdf` with `--format`),
//! with a grid code's errors on the same axes where a table is given.

use crate::Failure;
use crate::cli::with_threads;
use crate::commands::cost_error;
use crate::commands::run::{find_problem, resolve_params};
use crate::plot::save::{Format, save};
use crate::progress::Bar;
use clap::Args;
use spmhd_engine::params::ParamValue;
use spmhd_engine::run::Output;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// Problem with an exact solution.
    #[arg(long, default_value = "mhd_alfven")]
    pub problem: String,
    /// Values of Mode.NParticles, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "16,32,64")]
    pub n: Vec<usize>,
    /// Parameter file applied to every run.
    #[arg(long, value_name = "FILE")]
    pub param: Option<PathBuf>,
    /// Parameter overrides applied to every run.
    #[arg(long = "set", value_name = "Section.Key=VALUE")]
    pub set: Vec<String>,
    /// Where the runs and the table go (default runs/convergence_PROBLEM).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[arg(long)]
    pub quiet: bool,
    /// Replace recordings left by an earlier series in the same folder.
    #[arg(long)]
    pub overwrite: bool,
    /// The figure's format.
    #[arg(long, value_enum, default_value_t = Format::Png)]
    pub format: Format,
    /// A grid code's error table to draw beside ours (Athena++'s CPAW table;
    /// used for mhd_alfven only; skipped with a note if the file is missing).
    #[arg(
        long,
        value_name = "FILE",
        default_value = "docs/reference/athena/cpaw/cpaw_errors.txt"
    )]
    pub reference: PathBuf,
}

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    pub n: usize,
    pub particles: u64,
    pub error: f64,
    pub order: Option<f64>,
    pub steps: u64,
    pub cpu_seconds: f64,
    pub updates_per_cpu_second: f64,
}

pub const HEADER: &str =
    "NParticles,particles,error,order,steps,cpu_seconds,particle_updates_per_cpu_second";

impl Row {
    pub fn csv(&self) -> String {
        format!(
            "{},{},{:.6e},{},{},{:.3},{:.4e}",
            self.n,
            self.particles,
            self.error,
            self.order.map(|o| format!("{o:.3}")).unwrap_or_default(),
            self.steps,
            self.cpu_seconds,
            self.updates_per_cpu_second
        )
    }
}

/// Writes a CSV table (its folder made if need be) and says where.
pub fn write_csv(
    path: &Path,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<(), Failure> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::run(format!("cannot create {}: {e}", dir.display())))?;
    }
    let text: String = std::iter::once(header.to_string())
        .chain(rows)
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    std::fs::write(path, text)
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))?;
    println!("# table written to {}", path.display());
    Ok(())
}

pub fn run(a: &ConvergenceArgs) -> Result<(), Failure> {
    let problem = find_problem(&a.problem)?;
    let key = problem.error_key().ok_or_else(|| {
        Failure::input(format!(
            "problem '{}' has no exact solution to converge to",
            a.problem
        ))
    })?;
    if a.n.is_empty() {
        return Err(Failure::input("--n: give at least one NParticles value"));
    }
    let base_args = crate::cli::RunArgs {
        param: a.param.clone(),
        set: a.set.clone(),
        ..Default::default()
    };
    let base = resolve_params(problem, &base_args)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/convergence_{}", a.problem)));
    // Validate every resolution before running any.
    let mut runs = Vec::new();
    for &n in &a.n {
        let p = base
            .clone()
            .with("Mode", "NParticles", ParamValue::Int(n as i64))?
            .with(
                "IO",
                "OutDir",
                ParamValue::Str(out.join(format!("N{n}")).display().to_string()),
            )?;
        runs.push((n, p));
    }
    let mut rows: Vec<Row> = Vec::new();
    println!("# {} convergence, error = {key} at TEnd", a.problem);
    println!(
        "{:>10} {:>10} {:>12} {:>7} {:>7} {:>10} {:>14}",
        "NParticles", "particles", "error", "order", "steps", "cpu_s", "updates/cpu_s"
    );
    for (n, params) in runs {
        let (quiet, overwrite) = (a.quiet, a.overwrite);
        let s = with_threads(a.threads, move || {
            let mut sim = crate::app::catalogue().simulation(problem, params);
            sim.run(Output::Files { overwrite }, &mut Bar::new(quiet))
        })??;
        let error = s.f64(key).unwrap_or(f64::NAN);
        let order = rows
            .last()
            .map(|prev| (prev.error / error).ln() / (n as f64 / prev.n as f64).ln());
        let cpu = s.f64("cpu_seconds").unwrap_or(f64::NAN);
        let updates = s.json["particle_updates"].as_u64().unwrap_or(0);
        let row = Row {
            n,
            particles: s.json["n_particles"].as_u64().unwrap_or(0),
            error,
            order,
            steps: s.json["steps"].as_u64().unwrap_or(0),
            cpu_seconds: cpu,
            updates_per_cpu_second: updates as f64 / cpu,
        };
        println!(
            "{:>10} {:>10} {:>12.4e} {:>7} {:>7} {:>10.2} {:>14.4e}",
            row.n,
            row.particles,
            row.error,
            row.order
                .map(|o| format!("{o:.2}"))
                .unwrap_or_else(|| "-".into()),
            row.steps,
            row.cpu_seconds,
            row.updates_per_cpu_second
        );
        rows.push(row);
    }
    write_csv(
        &out.join("convergence.csv"),
        HEADER,
        rows.iter().map(Row::csv),
    )?;
    let mut series = vec![cost_error::Series {
        label: format!("this engine ({})", a.problem),
        points: rows.iter().map(|r| (r.cpu_seconds, r.error, r.n)).collect(),
    }];
    if a.problem == "mhd_alfven" {
        match cost_error::read_athena_cpaw(&a.reference) {
            Ok(reference) => series.extend(reference),
            Err(e) => println!("# no grid-code line ({e}); give --reference FILE"),
        }
    }
    let figure = out.join(format!("cost_error.{}", a.format.extension()));
    let chart = cost_error::CostError {
        title: &format!("{}: error against CPU seconds", a.problem),
        error_name: key,
        series: &series,
    };
    save(&chart, &figure, cost_error::SIZE).map_err(Failure::run)?;
    println!("# error against CPU seconds: {}", figure.display());
    Ok(())
}
