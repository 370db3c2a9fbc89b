//! Per-particle components: the table of core fields, each named once here.
//! [`particle_fields!`](crate::store::fields) makes from each line the
//! component, its place in the [`ParticleBundle`] every particle entity carries
//! (so all particles share one ECS table: cheap, ordered gathers), its snapshot
//! column and its restore on `--resume`. Plugins add their own per-particle
//! state as [`ParticleColumn`](crate::store::ParticleColumn)s.
//!
//! Fields marked `owner_only` are not sent to another rank's copy of a
//! particle (its halo row): the shares give it h, ρ and Ω of the density
//! solve, the EOS computes P and c_s from them, and only the owner evaluates
//! its rates and ∇·B.
//!
//! Units are code units (seed §1.2): B carries no 4π, magnetic pressure is B²/2.

use crate::store::fields::particle_fields;
use bevy_ecs::prelude::*;
use glam::DVec3;

particle_fields! {
    /// Stable particle identity, assigned by the problem setup (0..N). Hashes,
    /// snapshots and replays are ordered by it.
    #[derive(PartialEq, Eq, PartialOrd, Ord, Hash)]
    ParticleId(u64) as id: ("id");
    Mass(f64) as mass: ("mass");
    Position(DVec3) as position: ("pos");
    Velocity(DVec3) as velocity: ("vel");
    /// Specific internal energy u = P / ((γ − 1) ρ).
    InternalEnergy(f64) as internal_energy: ("u");
    /// Magnetic field B (code units, no 4π).
    MagneticField(DVec3) as magnetic_field: ("B");
    /// Divergence-cleaning scalar ψ (same units as B·v).
    Psi(f64) as psi: ("psi");
    /// Smoothing length h. Set as a first guess by the setup; the density system
    /// solves for it together with ρ.
    SmoothingLength(f64) as smoothing_length: ("h");
    Density(f64) as density: ("rho"), owner_only;
    /// Grad-h term Ω of the last density solve (kept for particles a step does
    /// not re-solve, see [`ParticleArrays::near`](crate::particles::ParticleArrays::near)).
    /// Not recorded: the first step after a resume solves every density.
    GradH(f64) as grad_h: (unrecorded 1.0), owner_only;
    Pressure(f64) as pressure: ("P"), owner_only;
    SoundSpeed(f64) as sound_speed: ("cs"), owner_only;
    /// ∇·B at the particle (difference form), for diagnostics.
    DivergenceB(f64) as divergence_b: ("divB"), owner_only;
    /// dv/dt from the last rate evaluation.
    Acceleration(DVec3) as acceleration: ("acc"), owner_only;
    /// du/dt from the last rate evaluation.
    EnergyRate(f64) as energy_rate: ("dudt"), owner_only;
    /// dB/dt from the last rate evaluation.
    InductionRate(DVec3) as induction_rate: ("dBdt"), owner_only;
    /// dψ/dt from the last rate evaluation.
    PsiRate(f64) as psi_rate: ("dpsidt"), owner_only;
}

/// Marks a boundary particle: it is a neighbour in every sum (so walls can be
/// made of frozen layers of particles) but it never moves, its state never
/// changes, and it counts neither in the time step nor in the diagnostics.
/// Recorded as the snapshot column `frozen` (1 or 0).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Frozen;

impl ParticleBundle {
    /// A particle from its primitive state. `h_guess` only seeds the density solve.
    pub fn new(
        id: u64,
        mass: f64,
        position: DVec3,
        velocity: DVec3,
        internal_energy: f64,
        magnetic_field: DVec3,
        h_guess: f64,
    ) -> Self {
        ParticleBundle {
            id: ParticleId(id),
            mass: Mass(mass),
            position: Position(position),
            velocity: Velocity(velocity),
            internal_energy: InternalEnergy(internal_energy),
            magnetic_field: MagneticField(magnetic_field),
            smoothing_length: SmoothingLength(h_guess),
            ..Default::default()
        }
    }
}
