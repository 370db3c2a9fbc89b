//! Command-line interface.

use crate::Failure;
use crate::commands;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "engine",
    version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("ENGINE_BUILD"), ")"),
    about = "Godunov SPMHD engine: runs the seed's MHD test problems.",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Options of a run (`engine --problem NAME ...`).
#[derive(Args, Debug, Default, Clone)]
pub struct RunArgs {
    /// Problem to run (see --list-problems).
    #[arg(long, value_name = "NAME")]
    pub problem: Option<String>,
    /// Parameter file (param.toml); every key is optional.
    #[arg(long, value_name = "FILE")]
    pub param: Option<PathBuf>,
    /// Override one parameter; repeatable.
    #[arg(long = "set", value_name = "Section.Key=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// List the problems and exit.
    #[arg(long)]
    pub list_problems: bool,
    /// List the optional physics (switched on from param.toml) and exit.
    #[arg(long)]
    pub list_physics: bool,
    /// Print the complete effective param.toml of the problem and exit.
    #[arg(long)]
    pub print_params: bool,
    /// With --print-params and no problem: the parameter reference of every
    /// problem as Markdown (docs/parameters.md holds it).
    #[arg(long, requires = "print_params", conflicts_with_all = ["problem", "ic", "resume"])]
    pub markdown: bool,
    /// Replace an existing recording in IO.OutDir (refused otherwise).
    #[arg(long)]
    pub overwrite: bool,
    /// Continue a run from a snapshot of its recording (see --frame).
    #[arg(long, value_name = "RUN.mcap", conflicts_with = "problem")]
    pub resume: Option<PathBuf>,
    /// Start from the particles of an .npz (problem user_ic; box in `[Domain]`).
    #[arg(long, value_name = "FILE.npz", conflicts_with_all = ["problem", "resume"])]
    pub ic: Option<PathBuf>,
    /// With --resume: the snapshot to continue from, its index or `last`.
    #[arg(long, value_name = "N|last", requires = "resume")]
    pub frame: Option<crate::recording::FrameChoice>,
    /// With --resume: read a damaged recording's intact frames, skipping the damage.
    #[arg(long, requires = "resume")]
    pub salvage: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a resolution series and tabulate the error against the exact solution.
    Convergence(commands::convergence::ConvergenceArgs),
    /// Run Alfvén, Brio–Wu and KH at several resolutions: error against CPU seconds.
    Frontier(commands::frontier::FrontierArgs),
    /// Measure particle-updates per CPU- and wall-second on fixed cases.
    Bench(commands::bench::BenchArgs),
    /// Map a recorded snapshot to a grid and write it as .npz.
    Export(commands::export::ExportArgs),
    /// Draw the seed's figures of a recorded run (PNG or SVG).
    Plot(crate::plot::PlotArgs),
    /// Fit an instability's growth rate and compare with linear theory.
    Growth(commands::growth::GrowthArgs),
    /// Run a list of field strengths B0 and tabulate and plot their growth.
    Scan(commands::scan::ScanArgs),
    /// Plot columns of a run's Energy.dat against time (or another column).
    History(commands::history::HistoryArgs),
    /// List the frames and diagnostics of a recording.
    Replay(commands::replay::ReplayArgs),
    /// Make a glass sphere of equal-mass particles (mhd_collapse's Mode.ICFFile).
    Glass(commands::glass::GlassArgs),
}

pub fn main() -> ExitCode {
    // Die quietly on a closed pipe (`engine replay RUN.mcap | head`), as Unix tools do.
    // SAFETY: setting a signal disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let _ranks = match crate::ranks::start() {
        Ok(r) => r,
        Err(f) => return fail(f),
    };
    let on_ranks = matches!(cli.command, None | Some(Command::Bench(_)));
    if crate::ranks::ranks().is_some() && !on_ranks {
        return fail(Failure::input(
            "only a run (--problem, --ic or --resume) and `engine bench` run on \
             several ranks; run the other subcommands as one process",
        ));
    }
    // SIGINT/SIGTERM, for the commands that run simulations or relax a glass:
    // finish the step, write the state and close the files; a second signal
    // ends the process at once. The readers (export, plot, replay, history,
    // growth) keep the default: a signal ends them.
    let stoppable = matches!(
        cli.command,
        None | Some(Command::Convergence(_))
            | Some(Command::Frontier(_))
            | Some(Command::Bench(_))
            | Some(Command::Scan(_))
            | Some(Command::Glass(_))
    );
    if stoppable {
        let _ = ctrlc::set_handler(|| {
            if spmhd_engine::run::stop_requested() {
                std::process::exit(130);
            }
            spmhd_engine::run::request_stop();
        });
    }
    let result = match cli.command {
        Some(Command::Convergence(a)) => commands::convergence::run(&a),
        Some(Command::Frontier(a)) => commands::frontier::run(&a),
        Some(Command::Bench(a)) => commands::bench::run(&a),
        Some(Command::Export(a)) => commands::export::run(&a),
        Some(Command::Plot(a)) => crate::plot::run(&a),
        Some(Command::Growth(a)) => commands::growth::run(&a),
        Some(Command::Scan(a)) => commands::scan::run(&a),
        Some(Command::History(a)) => commands::history::run(&a),
        Some(Command::Replay(a)) => commands::replay::run(&a),
        Some(Command::Glass(a)) => commands::glass::run(&a),
        None => commands::run::run(&cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => fail(f),
    }
}

fn fail(f: Failure) -> ExitCode {
    eprintln!("error: {}", f.message);
    ExitCode::from(f.status)
}

/// The most worker threads a command accepts: 4 per core (more only queue).
fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `f` on a pool of `threads` workers (or rayon's default).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, Failure> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(Failure::input("--threads 0: need at least 1 thread")),
        Some(n) if n > max_threads() => Err(Failure::input(format!(
            "--threads {n}: at most {} on this machine (4 per core)",
            max_threads()
        ))),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Failure::run(format!("cannot start {n} threads: {e}")))?;
            Ok(pool.install(f))
        }
    }
}
