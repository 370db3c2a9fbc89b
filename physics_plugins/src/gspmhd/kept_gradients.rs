//! With individual time steps, the MUSCL gradients of the particles an
//! evaluation does not rate: those of their last evaluation, as inactive
//! cells keep theirs in AREPO (Springel 2010, MNRAS 401, 791, §7). An
//! inactive neighbour of an active particle reconstructs its side of their
//! pair from its predicted state and this gradient, so its own neighbours
//! need no list ([`PairList::rebuild_around`](spmhd_engine::neighbours::PairList::rebuild_around)).
//!
//! Before, the neighbours' gradients were summed afresh every step from
//! lists of all their neighbours: a third of the pair-list entries of the
//! 128² blast's steps.

use super::gradients::PrimitiveField;
use super::reconstruction::PrimitiveGradient;
use spmhd_engine::prelude::*;

/// A particle's gradients at its last evaluation.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct KeptGradient(PrimitiveGradient);

/// Registers the eight vectors as restored columns (an interrupted block
/// resumes bitwise) and the system that keeps and recalls them.
pub(super) fn add_systems(app: &mut App) {
    use Persistence::Restored;
    app.add_particle_field::<KeptGradient, DVec3>(
        "gradients.rho",
        Restored,
        |g| g.0.rho,
        |g, v| g.0.rho = v,
    )
    .add_particle_field::<KeptGradient, DVec3>("gradients.p", Restored, |g| g.0.p, |g, v| g.0.p = v)
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.vx",
        Restored,
        |g| g.0.v[0],
        |g, v| g.0.v[0] = v,
    )
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.vy",
        Restored,
        |g| g.0.v[1],
        |g, v| g.0.v[1] = v,
    )
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.vz",
        Restored,
        |g| g.0.v[2],
        |g, v| g.0.v[2] = v,
    )
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.bx",
        Restored,
        |g| g.0.b[0],
        |g, v| g.0.b[0] = v,
    )
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.by",
        Restored,
        |g| g.0.b[1],
        |g, v| g.0.b[1] = v,
    )
    .add_particle_field::<KeptGradient, DVec3>(
        "gradients.bz",
        Restored,
        |g| g.0.b[2],
        |g, v| g.0.b[2] = v,
    )
    .add_systems(
        Step,
        keep_and_recall
            .in_set(StepSet::Gradients)
            .after(super::gradients::compute_gradients),
    );
}

/// Keeps the rated particles' new gradients; gives the other particles with
/// a list (the rated ones' neighbours) their kept ones.
fn keep_and_recall(mut sorted: Sorted<&mut KeptGradient>, mut field: ResMut<PrimitiveField>) {
    let field = &mut *field;
    sorted.for_each_mut_where(
        |a, s| a.near[s] && !a.frozen[s],
        |a, s, mut kept| {
            if a.rated[s] {
                kept.0 = field.grad[s];
            } else {
                field.grad[s] = kept.0;
            }
        },
    );
}
