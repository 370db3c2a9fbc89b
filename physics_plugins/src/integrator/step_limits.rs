//! Per-particle step limits that rate plugins add with individual time steps
//! (a global step takes them through `TimestepLimit` instead): e.g. a diffusion
//! step C h_i²/η. Proposed in `TimestepSet::Propose`, for the active
//! particles in sorted order; the integrator takes each particle's smallest in
//! `TimestepSet::Assign` and clears them.

use spmhd_engine::prelude::*;

#[derive(Resource, Clone, Debug, Default)]
pub struct ParticleStepLimits {
    dt: Vec<f64>,
}

impl ParticleStepLimits {
    /// Particle i (sorted index) may take at most `dt`.
    pub fn propose(&mut self, i: usize, dt: f64) {
        if self.dt.len() <= i {
            self.dt.resize(i + 1, f64::INFINITY);
        }
        self.dt[i] = self.dt[i].min(dt);
    }

    /// The smallest step proposed for particle i (∞ if none).
    pub fn get(&self, i: usize) -> f64 {
        self.dt.get(i).copied().unwrap_or(f64::INFINITY)
    }

    pub(super) fn clear(&mut self) {
        self.dt.clear();
    }
}
