//! [`Sorted`]: a plugin's components reached by the sorted index of the
//! [`ParticleArrays`], so that no plugin maps sorted particles to entities
//! itself. A rate plugin that keeps per-particle state in a component (φ of
//! self-gravity, B after a split diffusion) writes it through this.
//!
//! ```
//! use spmhd_engine::prelude::*;
//!
//! #[derive(Component, Clone, Copy, Default)]
//! struct Potential(f64);
//!
//! /// Keeps each evaluated particle's φ (here: a made-up −m/h).
//! fn store_potential(mut sorted: Sorted<&mut Potential>) {
//!     for s in 0..sorted.arrays().len() {
//!         let a = sorted.arrays();
//!         if a.rated[s] {
//!             let phi = -a.mass[s] / a.h[s];
//!             if let Some(mut p) = sorted.row_mut(s) {
//!                 p.0 = phi;
//!             }
//!         }
//!     }
//! }
//! # let mut world = World::new();
//! # world.init_resource::<ParticleArrays>();
//! # world.run_system_cached(store_potential).unwrap();
//! ```

use crate::particles::ParticleArrays;
use bevy_ecs::component::Mutable;
use bevy_ecs::prelude::*;
use bevy_ecs::query::{IterQueryData, QueryData, QueryFilter};
use bevy_ecs::system::SystemParam;

/// The query `D` (filtered by `F`) by sorted particle index, with the arrays.
#[derive(SystemParam)]
pub struct Sorted<'w, 's, D: QueryData + 'static, F: QueryFilter + 'static = ()> {
    arrays: ResMut<'w, ParticleArrays>,
    rows: Query<'w, 's, (Entity, D), F>,
}

impl<'w, 's, D: QueryData + 'static, F: QueryFilter + 'static> Sorted<'w, 's, D, F> {
    pub fn arrays(&self) -> &ParticleArrays {
        &self.arrays
    }

    pub fn arrays_mut(&mut self) -> &mut ParticleArrays {
        &mut self.arrays
    }

    /// The row of sorted particle `s` (None if the query does not match it,
    /// e.g. a boundary particle under `Without<Frozen>`).
    pub fn row_mut(&mut self, s: usize) -> Option<D::Item<'_, 's>> {
        let e = *self.arrays.entity.get(s)?;
        self.rows.get_mut(e).ok().map(|(_, row)| row)
    }

    /// Every sorted particle's row, with the arrays (read-only) beside it, in
    /// the ECS's table order (see [`for_each_mut_where`](Self::for_each_mut_where)).
    pub fn for_each_mut(&mut self, f: impl FnMut(&ParticleArrays, usize, D::Item<'_, 's>))
    where
        D: IterQueryData,
    {
        self.for_each_mut_where(|_, _| true, f);
    }

    /// The rows of the sorted particles `s` with `wanted(arrays, s)` (with
    /// individual time steps, e.g. only the `near` ones), visited in the
    /// ECS's table order: `f` must not depend on the order of its calls.
    pub fn for_each_mut_where(
        &mut self,
        wanted: impl Fn(&ParticleArrays, usize) -> bool,
        mut f: impl FnMut(&ParticleArrays, usize, D::Item<'_, 's>),
    ) where
        D: IterQueryData,
    {
        let a = &*self.arrays;
        // In table order with the gather's entity map: no entity lookups.
        for (e, row) in self.rows.iter_mut() {
            if let Some(s) = a.sorted_index(e)
                && wanted(a, s)
            {
                f(a, s, row);
            }
        }
    }
}

impl<'w, 's, C: Component<Mutability = Mutable>> Sorted<'w, 's, &'static mut C> {
    /// For a per-particle value that only a list of all of a particle's
    /// neighbours gives afresh, with individual time steps: keeps `values[s]`
    /// of each rated fluid particle in its component (at `slot`) and gives
    /// each other fluid particle with a list ([`near`](ParticleArrays::near))
    /// its kept value.
    pub fn keep_rated_recall_near<T: Copy>(
        &mut self,
        values: &mut [T],
        slot: impl Fn(&mut C) -> &mut T,
    ) {
        self.for_each_mut_where(
            |a, s| a.near[s] && !a.frozen[s],
            |a, s, mut c| {
                let kept = slot(&mut c);
                if a.rated[s] {
                    *kept = values[s];
                } else {
                    values[s] = *kept;
                }
            },
        );
    }
}
