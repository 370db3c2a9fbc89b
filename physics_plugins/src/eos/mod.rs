//! Equations of state. Each fills P and c_s from ρ (and u) in the `Eos` set and
//! provides the γ the Riemann solver uses for wave speeds: one
//! [`AdiabaticIndex`] (ideal gas), or with [`EffectiveGamma`] one per particle
//! (Γ₁ = d ln P / d ln ρ of a barotropic gas).

pub mod barotropic;
pub mod ideal;

use bevy_ecs::system::SystemParam;
use spmhd_engine::prelude::*;

/// γ used by the Riemann solver and the fast speeds.
#[derive(Resource, Clone, Copy, Debug)]
pub struct AdiabaticIndex(pub f64);

/// Per-particle Γ₁ = ρc²/P in the sorted order of the [`ParticleArrays`],
/// refreshed by the EOS every evaluation; present only with an EOS whose Γ₁
/// varies (then [`AdiabaticIndex`] is only its lower bound).
#[derive(Resource, Clone, Debug, Default)]
pub struct EffectiveGamma(pub Vec<f64>);

/// The γ of the run's EOS, as systems read it.
#[derive(SystemParam)]
pub struct Gamma<'w> {
    constant: Res<'w, AdiabaticIndex>,
    per_particle: Option<Res<'w, EffectiveGamma>>,
}

impl Gamma<'_> {
    pub fn get(&self) -> Gammas<'_> {
        match &self.per_particle {
            Some(g) => Gammas::PerParticle(&g.0),
            None => Gammas::Constant(self.constant.0),
        }
    }
}

/// γ by particle (sorted index).
#[derive(Clone, Copy, Debug)]
pub enum Gammas<'a> {
    Constant(f64),
    PerParticle(&'a [f64]),
}

impl Gammas<'_> {
    #[inline(always)]
    pub fn of(&self, i: usize) -> f64 {
        match self {
            Gammas::Constant(g) => *g,
            Gammas::PerParticle(g) => g[i],
        }
    }

    /// The γ of a pair's Riemann problem: the mean of the two.
    #[inline(always)]
    pub fn pair(&self, i: usize, j: usize) -> f64 {
        match self {
            Gammas::Constant(g) => *g,
            Gammas::PerParticle(g) => 0.5 * (g[i] + g[j]),
        }
    }
}

/// A pressure a set-up asks for instead of a specific energy: on the first rate
/// evaluation u is set to P/((γ − 1)ρ) with the particle's SPH density, so the
/// initial pressure is exactly the asked one even where the density estimate
/// smooths a contact discontinuity (no spurious pressure blip at t = 0).
/// A particle that moves to another rank carries it (its new rank may still
/// relax); NaN (the default, which the store attaches to the others) asks
/// for nothing.
#[derive(Component, Clone, Copy, Debug)]
pub struct InitialPressure(pub f64);

impl Default for InitialPressure {
    fn default() -> Self {
        InitialPressure(f64::NAN)
    }
}
