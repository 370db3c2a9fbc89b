//! The engine as a library: an `engine` of your own, with the built-in
//! problems and physics and any you add, the same command line, parameters,
//! recording and diagnostics.
//!
//! ```no_run
//! use spmhd_tools::Engine;
//! use std::process::ExitCode;
//!
//! fn main() -> ExitCode {
//!     // `my_physics::COOLING` would be a `&'static dyn PhysicsExtension`,
//!     // `my_problems::SHOCK` a `&'static dyn Problem`:
//!     Engine::new()
//!         // .physics(&my_physics::Cooling)
//!         // .problem(&my_problems::Shock)
//!         .main()
//! }
//! ```
//!
//! A run in memory, without files (what tests and scripts use):
//!
//! ```
//! let summary = spmhd_tools::Engine::new()
//!     .run_in_memory("ohmic_decay", &["Mode.NParticles=16", "Time.TEnd=0.01"])
//!     .expect("the run succeeds");
//! assert!(summary.f64("decay_rate").unwrap() > 0.0);
//! ```

use crate::Failure;
use spmhd_engine::run::{Output, RunSummary, Silent, Simulation};
use spmhd_physics::extension::PhysicsExtension;
use spmhd_problems::{Catalogue, Problem};
use std::process::ExitCode;
use std::sync::OnceLock;

/// The problems and physics the command line of this process knows.
static CATALOGUE: OnceLock<Catalogue> = OnceLock::new();

/// What the commands look problems and extensions up in: the catalogue of the
/// [`Engine`] whose [`main`](Engine::main) runs, else the built-in one.
pub fn catalogue() -> &'static Catalogue {
    CATALOGUE.get_or_init(Catalogue::builtin)
}

/// An engine application: the built-in catalogue plus the caller's problems
/// and physics extensions.
#[derive(Clone)]
pub struct Engine {
    catalogue: Catalogue,
}

impl Default for Engine {
    fn default() -> Self {
        Engine::new()
    }
}

impl Engine {
    /// The built-in problems (`--list-problems`) and extensions (`--list-physics`).
    pub fn new() -> Engine {
        Engine {
            catalogue: Catalogue::builtin(),
        }
    }

    /// Adds a problem, runnable as `--problem NAME` (a built-in one of the same
    /// name is replaced).
    pub fn problem(mut self, problem: &'static dyn Problem) -> Engine {
        self.catalogue = self.catalogue.with_problem(problem);
        self
    }

    /// Adds optional physics: its keys join every problem's parameters and it
    /// adds its plugin to every run they switch it on in.
    pub fn physics(mut self, physics: &'static dyn PhysicsExtension) -> Engine {
        self.catalogue = self.catalogue.with_physics(physics);
        self
    }

    pub fn catalogue(&self) -> &Catalogue {
        &self.catalogue
    }

    /// Parses the process's command line and runs it as `engine` does
    /// (`--problem`, `--param`, `--set`, `--resume`, the subcommands).
    pub fn main(self) -> ExitCode {
        // The first call wins; a process has one command line.
        let _ = CATALOGUE.set(self.catalogue);
        crate::cli::main()
    }

    /// The effective parameters of `problem` with `Section.Key=VALUE` overrides.
    pub fn params(
        &self,
        problem: &str,
        sets: &[&str],
    ) -> Result<spmhd_engine::params::Params, Failure> {
        Ok(self.resolve(problem, sets)?.1)
    }

    /// A configured run of `problem` (not yet set up), for stepping by hand.
    pub fn simulation(&self, problem: &str, sets: &[&str]) -> Result<Simulation, Failure> {
        let (p, params) = self.resolve(problem, sets)?;
        spmhd_problems::check_size(p, &params).map_err(Failure::input)?;
        Ok(self.catalogue.simulation(p, params))
    }

    /// The problem named `problem` and its effective parameters.
    fn resolve(
        &self,
        problem: &str,
        sets: &[&str],
    ) -> Result<(&'static dyn Problem, spmhd_engine::params::Params), Failure> {
        let p = crate::commands::run::find_problem_in(&self.catalogue, problem)?;
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Ok((p, self.catalogue.schema_for(p).resolve(None, &sets)?))
    }

    /// Runs `problem` to `Time.TEnd` in memory (no files, no progress bar).
    pub fn run_in_memory(&self, problem: &str, sets: &[&str]) -> Result<RunSummary, Failure> {
        Ok(self
            .simulation(problem, sets)?
            .run(Output::None, &mut Silent)?)
    }
}
