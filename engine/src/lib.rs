//! The core of the SPMHD engine: particles as bevy_ecs entities, the ordered
//! sets of one time step, parameters, kernels, neighbour search, the gathered
//! particle arrays, the recording and the run loop. It knows no physics scheme
//! and no problem: those come as plugins (`spmhd_physics`, `spmhd_problems`).

pub mod components;
pub mod decomposition;
pub mod diagnostics;
pub mod domain;
pub mod exact_sum;
pub mod hash;
pub mod input_file;
pub mod kernels;
pub mod neighbours;
pub mod params;
pub mod particles;
pub mod plugin;
pub mod ranks;
pub mod recording;
pub mod relaxation;
pub mod restart;
pub mod run;
pub mod run_error;
pub mod run_files;
pub mod run_guards;
pub mod schedule;
pub mod step_timing;
pub mod store;
pub mod time;
pub mod units;

pub use bevy_app;
pub use bevy_ecs;
pub use glam;

pub mod prelude {
    pub use crate::components::*;
    pub use crate::diagnostics::{EnergyReport, SummaryExtras};
    pub use crate::domain::Domain;
    pub use crate::kernels::{Kernel, KernelChoice, KernelEval, KernelKind};
    pub use crate::params::{Check, ParamSchema, ParamSpec, ParamValue, Params};
    pub use crate::particles::ParticleArrays;
    pub use crate::plugin::{KernelEta, RunMetadata};
    pub use crate::restart::{RestartValues, RestoreFrom};
    pub use crate::run::{
        Output, Progress, RunError, RunSummary, SetupError, Silent, Simulation, StepFailure,
    };
    pub use crate::schedule::{
        ClosingKickSet, Finalize, GatherSet, KickSet, Measure, MeasureSet, Setup, SetupSet, Step,
        StepSet, TimestepSet,
    };
    pub use crate::store::plugin_columns::Persistence;
    pub use crate::store::{AddParticleColumn, ParticleColumn, PluginColumns, Sorted};
    pub use crate::time::{LandingTimes, SimClock, TimestepLimit, WorkCounters};
    pub use crate::units::{CodeUnits, declare_units};
    pub use crate::with_kernel;
    pub use bevy_app::{App, Plugin};
    pub use bevy_ecs::prelude::*;
    pub use glam::DVec3;
}
