//! Optional physics that any problem can switch on from `param.toml`.
//!
//! A [`PhysicsExtension`] declares its own parameter keys (usually an on/off
//! switch and its coefficients) and, when a run's parameters switch it on, adds
//! its plugin to the run. The built-in ones are [`builtin`]; an application
//! built on the engine library registers its own next to them
//! (`spmhd_tools::Engine::physics`), without editing the engine.

use spmhd_engine::params::ParamSchema;
use spmhd_engine::prelude::*;

pub trait PhysicsExtension: Sync {
    /// A short name for listings (`engine --list-physics`).
    fn name(&self) -> &'static str;
    /// One line for listings: what it adds and which key switches it on.
    fn summary(&self) -> &'static str;
    /// Declares the extension's keys, with defaults that leave it off.
    fn declare_params(&self, schema: &mut ParamSchema);
    /// Adds the extension's plugin to `sim` if the run's `Params` (a resource
    /// of `sim.world()`) switch it on; does nothing otherwise.
    fn add_to(&self, sim: &mut Simulation);
}

static BUILTIN: [&dyn PhysicsExtension; 1] = [&crate::resistivity::Ohmic];

/// The extensions every `engine` knows: Ohmic resistivity (`Physics.Ohmic`).
pub fn builtin() -> &'static [&'static dyn PhysicsExtension] {
    &BUILTIN
}
