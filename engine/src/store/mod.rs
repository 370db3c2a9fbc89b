//! The particle store: what a particle carries, named once.
//!
//! * [`fields`]: the macro that turns the table of core fields in
//!   [`components`](crate::components) into the components, the
//!   [`ParticleBundle`](crate::components::ParticleBundle), the snapshot columns
//!   and the restore of a recorded state;
//! * [`value`]: the element types a column can hold (u64, f64, 3-vectors);
//! * [`plugin_columns`]: per-particle state of plugins (a time bin, a cooling
//!   flag, φ), registered with [`AddParticleColumn::add_particle_column`], which
//!   is attached to every particle, recorded in snapshots and restored on
//!   `--resume` without any edit of the core;
//! * [`sorted`]: components by sorted index ([`Sorted`]), for plugins that keep
//!   per-particle results in a component;
//! * [`transfer`]: particles packed whole (every core field and plugin
//!   column) to move to another process, or as much of them as another
//!   process's copy (a halo row) reads, and spawned again from the parcel.
//!
//! The sorted working copy the neighbour loops read is
//! [`ParticleArrays`](crate::particles::ParticleArrays).

pub mod fields;
pub mod plugin_columns;
pub mod sorted;
pub mod transfer;
pub mod value;

pub use plugin_columns::{AddParticleColumn, Keeping, ParticleColumn, PluginColumns};
pub use sorted::Sorted;
pub use value::ColumnValue;
