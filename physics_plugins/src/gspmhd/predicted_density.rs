//! With individual time steps, h and ρ of the particles an evaluation does not
//! solve: predicted from their last solve with the velocity divergence of
//! that evaluation, h = h₀ exp(∇·v Δt/d), ρ = ρ₀ exp(−∇·v Δt) (continuity
//! and ρh^d = const; the drift of Springel 2005, §5, Gadget-2), with Δt the
//! time since. Their Ω keeps its last value. An active particle's Newton
//! solve starts from its predicted h.
//!
//! The neighbours of active particles used to be solved afresh every step
//! (a third of the solves in the 128² blast, a fifth in the 2e4 collapse), and
//! every solve started from the h of the particle's last solve (3.3–3.9
//! Newton iterations, against 1.8 in a global step).

use super::gradients::PrimitiveField;
use crate::integrator::ParticleSteps;
use rayon::prelude::*;
use spmhd_engine::prelude::*;

spmhd_engine::particle_column!(
    /// ∇·v at the particle's last evaluation (the trace of its MUSCL gradient).
    pub struct VelocityDivergence(f64) as "density.divv"
);

/// Registers the column (restored on `--resume`, so an interrupted block
/// continues bitwise) and the system that keeps it.
pub(super) fn add_systems(app: &mut App) {
    app.add_particle_column::<VelocityDivergence>(Persistence::Restored)
        .add_systems(Step, keep_divergence.in_set(StepSet::Scatter));
}

/// Predicts h (every particle) and ρ (those not rated) from their last
/// solve; the rated ones are then solved from the predicted h.
pub(super) fn predict(sorted: &mut Sorted<&VelocityDivergence>, steps: &ParticleSteps, dim: usize) {
    let n = sorted.arrays().len();
    let mut divv = vec![0.0; n];
    sorted.for_each_mut(|_, s, d| divv[s] = d.0);
    let ParticleArrays {
        h,
        rho,
        frozen,
        rated,
        ..
    } = sorted.arrays_mut();
    h.par_iter_mut()
        .zip(rho.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(s, (h, rho))| {
            let Some(dt) = steps.since(s) else { return };
            if frozen[s] || dt == 0.0 || !dt.is_finite() || divv[s] == 0.0 {
                return;
            }
            let x = divv[s] * dt;
            *h *= (x / dim as f64).exp();
            if !rated[s] {
                *rho *= (-x).exp();
            }
        });
}

/// Keeps ∇·v of every evaluated particle.
fn keep_divergence(mut sorted: Sorted<&mut VelocityDivergence>, field: Res<PrimitiveField>) {
    sorted.for_each_mut_where(
        |a, s| a.rated[s] && !a.frozen[s],
        |_, s, mut d| {
            let g = &field.grad[s];
            d.0 = g.v[0].x + g.v[1].y + g.v[2].z;
        },
    );
}
