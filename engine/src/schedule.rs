//! The schedules of a run and the ordered system sets of one step.
//!
//! One call of the [`Step`] schedule advances the state by `SimClock::dt` with
//! kick–drift–kick leap-frog; a step with dt = 0 (the first one) only evaluates
//! the rates. Systems order themselves with `.in_set(StepSet::…)`; the sets run
//! in the order below, single-threaded, and parallelise inside with rayon.
//!
//! | set | what is valid on entry | what it produces |
//! |---|---|---|
//! | `OpeningKick` | components at time t, rates from the last evaluation | half-step velocities etc. (integrator state) |
//! | `Drift` | half-step state | positions at t + dt, predicted v, u, B, ψ in the components |
//! | `Gather` | components at t + dt | [`ParticleArrays`](crate::particles::ParticleArrays): sorted copies, cell grid; rates zeroed |
//! | `Density` | arrays: pos, mass, h guess | arrays: ρ, h, Ω |
//! | `ShareDensity` | arrays: own ρ, h, Ω | on several ranks: the halo rows' from their owners |
//! | `PairList` | arrays: h | arrays: the pair list |
//! | `Eos` | arrays: ρ, u | arrays: P, c_s |
//! | `Gradients` | arrays: primitives, pairs | scheme-private gradients |
//! | `ShareGradients` | own gradients | on several ranks: the halo rows' (the scheme calls `share_rows`) |
//! | `Force` | all of the above | arrays: dv/dt, du/dt, dB/dt, local dt |
//! | `Cleaning` | forces | arrays: dψ/dt, cleaning part of dB/dt, ∇·B |
//! | `Sources` | arrays | extra terms added to the rates (gravity, …) |
//! | `Timestep` | arrays with rates | `TimestepLimit` proposals (with individual steps: the particles' new steps) |
//! | `Kick` | arrays, new steps | with individual steps only: each pair's kick, weighted by the pair's steps |
//! | `Scatter` | arrays complete | components: ρ, h, P, c_s, rates and ∇·B of the evaluated particles |
//! | `ClosingKick` | components with new rates | the state at t + dt |
//!
//! Inside some sets, public sub-sets fix the order plugins need without naming
//! each other's systems: [`GatherSet`], [`TimestepSet`], [`KickSet`] and
//! [`ClosingKickSet`].
//!
//! After every step (and whenever the run loop needs figures, e.g. on resume)
//! the [`Measure`] schedule fills the `EnergyReport`: the core's
//! `measure_energies` in [`MeasureSet::Core`], then plugins' extra terms in
//! the later [`MeasureSet`]s.
//!
//! A rate plugin adds to the arrays' rates in `Sources` (here a uniform heating
//! rate; with global time steps the integrator's kicks apply it, with individual
//! ones a plugin also adds its kicks in `Kick`, see `spmhd_physics::integrator`):
//!
//! ```
//! use spmhd_engine::prelude::*;
//!
//! #[derive(Resource)]
//! struct Heating(f64);
//!
//! struct HeatingPlugin(f64);
//!
//! impl Plugin for HeatingPlugin {
//!     fn build(&self, app: &mut App) {
//!         app.insert_resource(Heating(self.0))
//!             .add_systems(Step, heat.in_set(StepSet::Sources));
//!     }
//! }
//!
//! fn heat(mut arr: ResMut<ParticleArrays>, rate: Res<Heating>) {
//!     let a = &mut *arr;
//!     for (du, &frozen) in a.dudt.iter_mut().zip(&a.frozen) {
//!         if !frozen {
//!             *du += rate.0;
//!         }
//!     }
//! }
//!
//! // The core alone; a run adds the physics and a problem plugin (see
//! // `spmhd_problems::Catalogue::simulation`).
//! let mut schema = ParamSchema::new();
//! spmhd_engine::params::declare_core_params(&mut schema);
//! let mut sim = Simulation::new("example", schema.defaults());
//! sim.add_plugins(HeatingPlugin(0.1));
//! ```

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

/// Runs once before the first step: problems spawn particles and set the `Domain`.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Setup;

/// Sets of the `Setup` schedule: problems spawn (skipped when a run resumes
/// from a recording, whose particles are restored instead), on several ranks
/// each keeps the particles of its own key range, then plugins attach their
/// per-particle state.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SetupSet {
    Spawn,
    Restore,
    Distribute,
    Prepare,
}

/// One time step.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Step;

/// Global diagnostics of the current state (`EnergyReport`).
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Measure;

/// Runs once after the last step: problems add their figures to the summary.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Finalize;

#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StepSet {
    OpeningKick,
    Drift,
    Gather,
    Density,
    ShareDensity,
    PairList,
    Eos,
    Gradients,
    ShareGradients,
    Force,
    Cleaning,
    Sources,
    Timestep,
    Kick,
    Scatter,
    ClosingKick,
}

/// Sub-sets of [`StepSet::Gather`]: on several ranks the particles and
/// halos are exchanged, then the core fills the arrays, then an integrator
/// marks which particles this step evaluates.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GatherSet {
    Exchange,
    Build,
    Select,
}

/// Sub-sets of [`StepSet::Timestep`]: plugins propose their limits (global or
/// per particle), then the integrator assigns the steps, then (on several
/// ranks) the ranks agree on the step.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TimestepSet {
    Propose,
    Assign,
    Agree,
}

/// Sub-sets of [`StepSet::Kick`] (individual time steps), in this order, so
/// that the kicks are summed in a fixed order: the hydrodynamic pair kicks,
/// divergence cleaning, then source terms (gravity, resistivity, cooling, …).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KickSet {
    Hydro,
    Cleaning,
    Sources,
}

/// Sub-sets of [`StepSet::ClosingKick`]: the integrator's closing kick, then
/// operator-split updates of the kicked state (e.g. super-time-stepped diffusion).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClosingKickSet {
    Kick,
    Split,
}

/// Sets of the [`Measure`] schedule, in this order: the core's energies, the
/// gravitational energy, the problem's own figures, the energy booked by
/// cleaning, then every other plugin's terms. The order in which they report
/// is the order of their `Energy.dat` columns, so it is fixed here.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeasureSet {
    Core,
    Gravity,
    Problem,
    Cleaning,
    Extra,
}

impl StepSet {
    pub const ORDER: [StepSet; 16] = [
        StepSet::OpeningKick,
        StepSet::Drift,
        StepSet::Gather,
        StepSet::Density,
        StepSet::ShareDensity,
        StepSet::PairList,
        StepSet::Eos,
        StepSet::Gradients,
        StepSet::ShareGradients,
        StepSet::Force,
        StepSet::Cleaning,
        StepSet::Sources,
        StepSet::Timestep,
        StepSet::Kick,
        StepSet::Scatter,
        StepSet::ClosingKick,
    ];
}
