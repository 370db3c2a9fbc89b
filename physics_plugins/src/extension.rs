//! Optional physics that any problem can switch on from `param.toml`.
//!
//! A [`PhysicsExtension`] declares its own parameter keys (usually an on/off
//! switch and its coefficients) and, when a run's parameters switch it on, adds
//! its plugin to the run. The built-in ones are [`builtin`]; an application
//! built on the engine library registers its own next to them
//! (`spmhd_tools::Engine::physics`), without editing the engine.
//!
//! ```
//! use spmhd_engine::params::{ParamSchema, ParamSpec, ParamValue};
//! use spmhd_engine::prelude::*;
//! use spmhd_physics::extension::PhysicsExtension;
//!
//! /// A uniform external acceleration along −z, on with `Sink.Enabled`.
//! struct Sink;
//!
//! impl PhysicsExtension for Sink {
//!     fn name(&self) -> &'static str { "sink" }
//!     fn summary(&self) -> &'static str { "dv/dt -= g z-hat (Sink.Enabled = true)" }
//!     fn declare_params(&self, s: &mut ParamSchema) {
//!         s.declare(ParamSpec::new("Sink", "Enabled", ParamValue::Bool(false), "Switch."));
//!         s.declare(ParamSpec::new("Sink", "G", ParamValue::Float(1.0), "g."));
//!     }
//!     fn add_to(&self, sim: &mut Simulation) {
//!         let p = sim.world().resource::<Params>();
//!         if p.bool("Sink", "Enabled") {
//!             let g = DVec3::new(0.0, 0.0, -p.f64("Sink", "G"));
//!             sim.add_plugins(spmhd_physics::gravity::ConstantGravityPlugin { g });
//!         }
//!     }
//! }
//!
//! let mut schema = ParamSchema::new();
//! spmhd_engine::params::declare_core_params(&mut schema);
//! Sink.declare_params(&mut schema);
//! let params = schema.resolve(None, &["Sink.Enabled=true".into()]).unwrap();
//! assert!(params.bool("Sink", "Enabled"));
//! ```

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
