//! Equations of state. Each fills P and c_s from ρ and u in the `Eos` set and
//! provides the [`AdiabaticIndex`] the Riemann solver uses for wave speeds.

pub mod ideal;

use spmhd_engine::prelude::*;

/// γ used by the Riemann solver and the fast speeds.
#[derive(Resource, Clone, Copy, Debug)]
pub struct AdiabaticIndex(pub f64);
