//! The problems a run can be, one file each (as Athena++ keeps one file per
//! problem generator): a [`Problem`] declares its parameters and defaults and
//! adds a plugin that spawns the particles and measures what the problem is for.

pub mod collapse_units;
pub mod glass;
pub mod lattice;
pub mod mhd_alfven;
pub mod mhd_blast;
pub mod mhd_box;
pub mod mhd_collapse;
pub mod mhd_kh;
pub mod mhd_ot;
pub mod mhd_rotor;
pub mod mhd_rt;
pub mod mhd_shock_tube;
pub mod ohmic_decay;
pub mod user_ic;
pub mod vortex_sheet;

use spmhd_engine::params::{ParamSchema, ParamValue, declare_core_params};
use spmhd_engine::prelude::*;
use spmhd_physics::extension::PhysicsExtension;

pub trait Problem: Sync {
    /// The `--problem` name.
    fn name(&self) -> &'static str;
    /// One line for `--list-problems`.
    fn summary(&self) -> &'static str;
    /// Declares the `[Problem]` keys and overrides shared defaults.
    fn declare_params(&self, schema: &mut ParamSchema);
    /// Adds the problem's plugin (setup, extra physics, diagnostics).
    fn add_to(&self, sim: &mut Simulation);
    /// About how many particles a run with `params` makes (within a factor
    /// of 2) and the parameter that sets it, for problems that can tell
    /// before making them: checked against the machine's memory before the
    /// set-up allocates them.
    fn particle_count(&self, _params: &Params) -> Option<(f64, String)> {
        None
    }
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
    /// The same rate with compressibility kept, for problems whose theory has
    /// it (0 where that theory says stable).
    fn compressible_growth_rate(&self, _params: &Params) -> Option<f64> {
        None
    }
}

static PROBLEMS: [&dyn Problem; 11] = [
    &mhd_alfven::MhdAlfven,
    &mhd_ot::MhdOt,
    &mhd_blast::MhdBlast,
    &mhd_rotor::MhdRotor,
    &mhd_shock_tube::MhdShockTube,
    &mhd_kh::MhdKh,
    &mhd_rt::MhdRt,
    &mhd_box::MhdBox,
    &mhd_collapse::MhdCollapse,
    &ohmic_decay::OhmicDecay,
    &user_ic::UserIc,
];

/// Memory a particle needs at least (measured: 5.4–6.4 KB in 2-D runs of
/// 16 384 and 262 144 particles, peak RSS over particles).
pub const BYTES_PER_PARTICLE: f64 = 4096.0;

/// The machine's memory in bytes (`MemTotal` of /proc/meminfo), if known.
fn machine_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Refuses a run whose particles cannot fit: more than the indices hold
/// (2^32) or more memory than the machine has.
pub fn check_size(problem: &dyn Problem, params: &Params) -> Result<(), String> {
    let Some((n, key)) = problem.particle_count(params) else {
        return Ok(());
    };
    if n >= u32::MAX as f64 {
        return Err(format!(
            "{key} makes about {n:.2e} particles: more than the 2^32 one run can index"
        ));
    }
    match beyond_memory(n * BYTES_PER_PARTICLE) {
        Some(why) => Err(format!("{key} makes about {n:.2e} particles, which {why}")),
        None => Ok(()),
    }
}

/// Why `need` bytes cannot be had ("need at least … GiB: more than this
/// machine's … GiB of memory"), or `None` if they fit (or memory is unknown).
pub fn beyond_memory(need: f64) -> Option<String> {
    let gib = |b: f64| b / 2f64.powi(30);
    machine_memory().filter(|&have| need > have).map(|have| {
        format!(
            "need at least {:.1} GiB: more than this machine's {:.1} GiB of memory",
            gib(need),
            gib(have)
        )
    })
}

/// The built-in problems.
pub fn all() -> &'static [&'static dyn Problem] {
    &PROBLEMS
}

/// A built-in problem by name.
pub fn find(name: &str) -> Option<&'static dyn Problem> {
    Catalogue::builtin().find(name)
}

/// Every key a run of the built-in `problem` knows, with its defaults.
pub fn schema_for(problem: &dyn Problem) -> ParamSchema {
    Catalogue::builtin().schema_for(problem)
}

/// A run of `problem` with the Godunov SPMHD physics and the built-in
/// extensions its parameters switch on.
pub fn simulation(problem: &dyn Problem, params: Params) -> Simulation {
    Catalogue::builtin().simulation(problem, params)
}

/// What an application knows: its problems and its optional physics. The
/// `engine` binary uses [`Catalogue::builtin`]; an application built on the
/// engine library adds its own problems and extensions to it.
#[derive(Clone)]
pub struct Catalogue {
    problems: Vec<&'static dyn Problem>,
    physics: Vec<&'static dyn PhysicsExtension>,
}

impl Catalogue {
    /// The built-in problems and physics extensions.
    pub fn builtin() -> Catalogue {
        Catalogue {
            problems: all().to_vec(),
            physics: spmhd_physics::extension::builtin().to_vec(),
        }
    }

    /// Adds a problem (replacing a built-in one of the same name).
    pub fn with_problem(mut self, problem: &'static dyn Problem) -> Catalogue {
        self.problems.retain(|p| p.name() != problem.name());
        self.problems.push(problem);
        self
    }

    /// Adds an optional physics extension, declared for every problem.
    pub fn with_physics(mut self, physics: &'static dyn PhysicsExtension) -> Catalogue {
        self.physics.retain(|x| x.name() != physics.name());
        self.physics.push(physics);
        self
    }

    pub fn problems(&self) -> &[&'static dyn Problem] {
        &self.problems
    }

    pub fn physics(&self) -> &[&'static dyn PhysicsExtension] {
        &self.physics
    }

    pub fn find(&self, name: &str) -> Option<&'static dyn Problem> {
        self.problems.iter().copied().find(|p| p.name() == name)
    }

    /// Every key a run of `problem` knows: the core's, the physics plugins',
    /// the extensions' and the problem's (which may change the others' defaults).
    pub fn schema_for(&self, problem: &dyn Problem) -> ParamSchema {
        let mut s = ParamSchema::new();
        declare_core_params(&mut s);
        spmhd_physics::declare_params(&mut s);
        for x in &self.physics {
            x.declare_params(&mut s);
        }
        s.set_default(
            "IO",
            "OutDir",
            ParamValue::Str(format!("runs/{}", problem.name())),
        );
        s.set_default("IO", "RunName", ParamValue::Str(problem.name().to_string()));
        problem.declare_params(&mut s);
        s
    }

    /// A run of `problem`: its EOS, the Godunov SPMHD plugins, the problem's
    /// plugin, then each extension that `params` switch on.
    pub fn simulation(&self, problem: &dyn Problem, params: Params) -> Simulation {
        let mut sim = Simulation::new(problem.name(), params);
        problem.add_eos(&mut sim);
        sim.add_plugins(spmhd_physics::GodunovSpmhdPlugins);
        problem.add_to(&mut sim);
        for x in &self.physics {
            x.add_to(&mut sim);
        }
        sim
    }
}
