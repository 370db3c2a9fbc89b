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

/// One restored column per gradient vector: `restored!(app, (name, field), …)`.
macro_rules! restored {
    ($app:ident, $(($name:literal, $($field:tt)+)),+ $(,)?) => {
        $(
            $app.add_particle_field::<KeptGradient, DVec3>(
                $name,
                // A halo row's gradients are its owner's, shared after they are made.
                Persistence::Restored.owner_only(),
                |g| g.0.$($field)+,
                |g, v| g.0.$($field)+ = v,
            );
        )+
    };
}

/// Registers the eight vectors as restored columns (an interrupted block
/// resumes bitwise) and the system that keeps and recalls them.
pub(super) fn add_systems(app: &mut App) {
    restored!(
        app,
        ("gradients.rho", rho),
        ("gradients.p", p),
        ("gradients.vx", v[0]),
        ("gradients.vy", v[1]),
        ("gradients.vz", v[2]),
        ("gradients.bx", b[0]),
        ("gradients.by", b[1]),
        ("gradients.bz", b[2]),
    );
    app.add_systems(
        Step,
        keep_and_recall
            .in_set(StepSet::Gradients)
            .after(super::gradients::compute_gradients),
    );
}

/// Keeps the rated particles' new gradients; gives the other particles with
/// a list (the rated ones' neighbours) their kept ones.
fn keep_and_recall(mut sorted: Sorted<&mut KeptGradient>, mut field: ResMut<PrimitiveField>) {
    sorted.keep_rated_recall_near(&mut field.grad, |k| &mut k.0);
}
