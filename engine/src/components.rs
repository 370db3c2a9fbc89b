//! Per-particle components. Every particle entity carries the whole [`ParticleBundle`],
//! so all particles share one ECS table (cheap, ordered gathers).
//!
//! Units are code units (seed §1.2): B carries no 4π, magnetic pressure is B²/2.

use bevy_ecs::prelude::*;
use glam::DVec3;

/// Stable particle identity, assigned by the problem setup (0..N). Hashes,
/// snapshots and replays are ordered by it.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ParticleId(pub u64);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Mass(pub f64);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Position(pub DVec3);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Velocity(pub DVec3);

/// Specific internal energy u = P / ((γ − 1) ρ).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct InternalEnergy(pub f64);

/// Magnetic field B (code units, no 4π).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct MagneticField(pub DVec3);

/// Divergence-cleaning scalar ψ (same units as B·v).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Psi(pub f64);

/// Smoothing length h. Set as a first guess by the setup; the density system
/// solves for it together with ρ.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct SmoothingLength(pub f64);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Density(pub f64);

/// Grad-h term Ω of the last density solve (kept for particles a step does
/// not re-solve, see [`ParticleArrays::near`](crate::particles::ParticleArrays::near)).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct GradH(pub f64);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Pressure(pub f64);

#[derive(Component, Clone, Copy, Debug, Default)]
pub struct SoundSpeed(pub f64);

/// dv/dt from the last rate evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Acceleration(pub DVec3);

/// du/dt from the last rate evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct EnergyRate(pub f64);

/// dB/dt from the last rate evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct InductionRate(pub DVec3);

/// dψ/dt from the last rate evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct PsiRate(pub f64);

/// ∇·B at the particle (difference form), for diagnostics.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct DivergenceB(pub f64);

/// Marks a boundary particle: it is a neighbour in every sum (so walls can be
/// made of frozen layers of particles) but it never moves, its state never
/// changes, and it counts neither in the time step nor in the diagnostics.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Frozen;

/// Everything a particle entity carries.
#[derive(Bundle, Clone, Copy, Debug, Default)]
pub struct ParticleBundle {
    pub id: ParticleId,
    pub mass: Mass,
    pub position: Position,
    pub velocity: Velocity,
    pub internal_energy: InternalEnergy,
    pub magnetic_field: MagneticField,
    pub psi: Psi,
    pub smoothing_length: SmoothingLength,
    pub density: Density,
    pub grad_h: GradH,
    pub pressure: Pressure,
    pub sound_speed: SoundSpeed,
    pub acceleration: Acceleration,
    pub energy_rate: EnergyRate,
    pub induction_rate: InductionRate,
    pub psi_rate: PsiRate,
    pub divergence_b: DivergenceB,
}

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
