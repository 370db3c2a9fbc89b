//! Equations of state. Each fills P and c_s from ρ and u in the `Eos` set and
//! provides the [`AdiabaticIndex`] the Riemann solver uses for wave speeds.

pub mod ideal;

use spmhd_engine::prelude::*;

/// γ used by the Riemann solver and the fast speeds.
#[derive(Resource, Clone, Copy, Debug)]
pub struct AdiabaticIndex(pub f64);

/// A pressure a set-up asks for instead of a specific energy: on the first rate
/// evaluation u is set to P/((γ − 1)ρ) with the particle's SPH density, so the
/// initial pressure is exactly the asked one even where the density estimate
/// smooths a contact discontinuity (no spurious pressure blip at t = 0).
#[derive(Component, Clone, Copy, Debug)]
pub struct InitialPressure(pub f64);
