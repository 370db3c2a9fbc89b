//! The problems a run can be, one file each (as Athena++ keeps one file per
//! problem generator): a [`Problem`] declares its parameters and defaults and
//! adds a plugin that spawns the particles and measures what the problem is for.

pub mod glass;
pub mod lattice;
pub mod mhd_alfven;
pub mod mhd_blast;
pub mod mhd_box;
pub mod mhd_collapse;
pub mod mhd_kh;
pub mod mhd_ot;
pub mod mhd_rt;
pub mod user_ic;

use spmhd_engine::params::{ParamSchema, ParamValue, declare_core_params};
use spmhd_engine::prelude::*;

pub trait Problem: Sync {
    /// The `--problem` name.
    fn name(&self) -> &'static str;
    /// One line for `--list-problems`.
    fn summary(&self) -> &'static str;
    /// Declares the `[Problem]` keys and overrides shared defaults.
    fn declare_params(&self, schema: &mut ParamSchema);
    /// Adds the problem's plugin (setup, extra physics, diagnostics).
    fn add_to(&self, sim: &mut Simulation);
    /// Adds the equation of state: an ideal gas with `Hydro.Gamma` unless the
    /// problem needs another.
    fn add_eos(&self, sim: &mut Simulation) {
        sim.add_plugins(spmhd_physics::eos::ideal::IdealGasPlugin);
    }
    /// The `summary.json` key holding the error against an exact solution,
    /// for problems that have one (used by `engine convergence`).
    fn error_key(&self) -> Option<&'static str> {
        None
    }
    /// Linear-theory growth rate Γ of the problem's instability for `params`
    /// (amplitudes grow as e^{Γt}), for problems that are instabilities.
    fn linear_growth_rate(&self, _params: &Params) -> Option<f64> {
        None
    }
}

static PROBLEMS: [&dyn Problem; 8] = [
    &mhd_alfven::MhdAlfven,
    &mhd_ot::MhdOt,
    &mhd_blast::MhdBlast,
    &mhd_kh::MhdKh,
    &mhd_rt::MhdRt,
    &mhd_box::MhdBox,
    &mhd_collapse::MhdCollapse,
    &user_ic::UserIc,
];

pub fn all() -> &'static [&'static dyn Problem] {
    &PROBLEMS
}

pub fn find(name: &str) -> Option<&'static dyn Problem> {
    all().iter().copied().find(|p| p.name() == name)
}

/// Every key a run of `problem` knows, with the problem's defaults.
pub fn schema_for(problem: &dyn Problem) -> ParamSchema {
    let mut s = ParamSchema::new();
    declare_core_params(&mut s);
    spmhd_physics::declare_params(&mut s);
    s.set_default(
        "IO",
        "OutDir",
        ParamValue::Str(format!("runs/{}", problem.name())),
    );
    s.set_default("IO", "RunName", ParamValue::Str(problem.name().to_string()));
    problem.declare_params(&mut s);
    s
}

/// A run of `problem` with the Godunov SPMHD physics.
pub fn simulation(problem: &dyn Problem, params: Params) -> Simulation {
    let mut sim = Simulation::new(problem.name(), params);
    problem.add_eos(&mut sim);
    sim.add_plugins(spmhd_physics::GodunovSpmhdPlugins);
    problem.add_to(&mut sim);
    sim
}
