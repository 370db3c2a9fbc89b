//! Per-particle state of plugins, kept by the store: a plugin registers a
//! component as a [`ParticleColumn`] (or several fields of one component with
//! [`AddParticleColumn::add_particle_field`]), and the core attaches it (its
//! default) to every particle, records it in every snapshot under its name if
//! asked, and restores it on `--resume` if asked, with no edit of the core.
//!
//! ```
//! use spmhd_engine::prelude::*;
//!
//! /// Energy a particle has radiated so far (a plugin's own column).
//! #[derive(Component, Clone, Copy, Debug, Default)]
//! struct Radiated(f64);
//!
//! impl ParticleColumn for Radiated {
//!     type Value = f64;
//!     const NAME: &'static str = "cooling.radiated";
//!     fn value(&self) -> f64 {
//!         self.0
//!     }
//!     fn from_value(v: f64) -> Self {
//!         Radiated(v)
//!     }
//! }
//!
//! struct CoolingPlugin;
//!
//! impl Plugin for CoolingPlugin {
//!     fn build(&self, app: &mut App) {
//!         app.add_particle_column::<Radiated>(Persistence::Restored);
//!     }
//! }
//!
//! let mut schema = ParamSchema::new();
//! spmhd_engine::params::declare_core_params(&mut schema);
//! let mut sim = Simulation::new("example", schema.defaults());
//! sim.add_plugins(CoolingPlugin);
//! ```

use super::value::ColumnValue;
use crate::components::{ParticleBundle, ParticleId};
use crate::recording::{Column, Snapshot};
use crate::restart::{RestoreFrom, restore_particles};
use crate::run_error::SetupError;
use crate::schedule::{Setup, SetupSet};
use crate::store::transfer::Part;
use bevy_app::App;
use bevy_ecs::component::Mutable;
use bevy_ecs::prelude::*;
use std::collections::HashMap;

/// Declares a one-value component and its [`ParticleColumn`] in one line:
/// `particle_column!(pub struct Radiated(f64) as "cooling.radiated");`
/// (the crate using it needs `bevy_ecs`, as for any `#[derive(Component)]`).
#[macro_export]
macro_rules! particle_column {
    ($(#[$meta:meta])* $vis:vis struct $Name:ident($ty:ty) as $name:literal) => {
        $(#[$meta])*
        #[derive(bevy_ecs::component::Component, Clone, Copy, Debug, Default)]
        $vis struct $Name(pub $ty);

        impl $crate::store::ParticleColumn for $Name {
            type Value = $ty;
            const NAME: &'static str = $name;
            fn value(&self) -> $ty {
                self.0
            }
            fn from_value(v: $ty) -> Self {
                $Name(v)
            }
        }
    };
}

/// A plugin's per-particle component that the store keeps.
pub trait ParticleColumn: Component<Mutability = Mutable> + Copy + Default {
    type Value: ColumnValue;
    /// The column's name in snapshots: unique, best prefixed with the plugin's
    /// name (`"cooling.radiated"`).
    const NAME: &'static str;
    fn value(&self) -> Self::Value;
    fn from_value(v: Self::Value) -> Self;
}

/// What the store does with a plugin's column besides attaching it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Persistence {
    /// Attached to every particle only (scratch state rebuilt by the plugin).
    Scratch,
    /// Not recorded, but carried by a particle that moves to another rank
    /// (state a step needs from its start to its end, e.g. a half-step kick).
    Carried,
    /// Also written to every snapshot (for replay and analysis).
    Recorded,
    /// Recorded, and restored on `--resume` (state the run needs to continue
    /// bitwise). A recording without the column (made before the plugin
    /// registered it) resumes with the default and a warning.
    Restored,
}

/// How the store keeps a column: its [`Persistence`], and whether another
/// rank's copy of the particle (a halo row, held for its neighbours) is
/// sent it. A [`Persistence`] alone means sent, which is always correct.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Keeping {
    pub persistence: Persistence,
    pub on_halo: bool,
}

impl Persistence {
    /// This persistence, for a column that a halo row never reads, or reads
    /// only after a share has refreshed it: it stays with its owner, and a
    /// halo row holds its default.
    pub fn owner_only(self) -> Keeping {
        Keeping {
            persistence: self,
            on_halo: false,
        }
    }
}

impl From<Persistence> for Keeping {
    fn from(persistence: Persistence) -> Keeping {
        Keeping {
            persistence,
            on_halo: true,
        }
    }
}

type Collect = Box<dyn Fn(&World, &[Entity]) -> Column + Send + Sync>;
type Restore = Box<dyn Fn(&mut World, &[Entity], &Column) -> Result<(), String> + Send + Sync>;

struct Entry {
    name: &'static str,
    persistence: Persistence,
    /// Sent to another rank's copy of the particle ([`Persistence::owner_only`]).
    on_halo: bool,
    attach: fn(&mut World),
    collect: Collect,
    restore: Restore,
}

/// The registered plugin columns, in registration order.
#[derive(Resource, Default)]
pub struct PluginColumns(Vec<Entry>);

impl PluginColumns {
    /// Names of the registered columns.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.0.iter().map(|e| e.name)
    }

    /// The columns that are not scratch: carried by moving particles.
    fn carried(&self) -> impl Iterator<Item = &Entry> {
        self.0
            .iter()
            .filter(|e| e.persistence != Persistence::Scratch)
    }

    /// The carried columns that `part` holds.
    fn carried_in(&self, part: Part) -> impl Iterator<Item = &Entry> {
        self.carried().filter(move |e| part.holds(e.on_halo))
    }

    /// Attaches every column to the particles that lack it, and sets each
    /// carried one of `entities` that `part` holds from the column of that
    /// name in `s` (in the order of `entities`): the other end of
    /// [`moving`](Self::moving) for particles that move between processes.
    pub(crate) fn attach_and_set(
        &self,
        world: &mut World,
        entities: &[Entity],
        s: &Snapshot,
        part: Part,
    ) -> Result<(), String> {
        for e in &self.0 {
            (e.attach)(world);
        }
        for e in self.carried_in(part) {
            let column = s
                .column(e.name)
                .ok_or_else(|| format!("the particles came without their column '{}'", e.name))?;
            (e.restore)(world, entities, column)?;
        }
        Ok(())
    }

    /// The recorded columns of `entities` (in that order), for snapshots.
    pub(crate) fn recorded(&self, world: &World, entities: &[Entity]) -> Vec<(String, Column)> {
        self.carried()
            .filter(|e| e.persistence != Persistence::Carried)
            .map(|e| (e.name.to_string(), (e.collect)(world, entities)))
            .collect()
    }

    /// Every carried column of `entities` (in that order) that `part`
    /// holds, for particles that move between ranks or refresh their halo.
    pub(crate) fn moving(
        &self,
        world: &World,
        entities: &[Entity],
        part: Part,
    ) -> Vec<(String, Column)> {
        self.carried_in(part)
            .map(|e| (e.name.to_string(), (e.collect)(world, entities)))
            .collect()
    }
}

/// `App::add_particle_column`.
pub trait AddParticleColumn {
    /// Registers `C` as a per-particle column of the store (see the module doc).
    ///
    /// # Panics
    /// If another column already has the name `C::NAME` (a clash between plugins).
    fn add_particle_column<C: ParticleColumn>(&mut self, keeping: impl Into<Keeping>) -> &mut Self {
        self.add_particle_field::<C, C::Value>(
            C::NAME,
            keeping,
            |c| c.value(),
            |c, v| *c = C::from_value(v),
        )
    }

    /// Registers one field of component `C` as the column `name` (`get` reads
    /// it, `set` writes a restored value); a component may register several.
    ///
    /// # Panics
    /// If another column already has the name `name`.
    fn add_particle_field<C: Component<Mutability = Mutable> + Default, V: ColumnValue>(
        &mut self,
        name: &'static str,
        keeping: impl Into<Keeping>,
        get: fn(&C) -> V,
        set: fn(&mut C, V),
    ) -> &mut Self;
}

impl AddParticleColumn for App {
    fn add_particle_field<C: Component<Mutability = Mutable> + Default, V: ColumnValue>(
        &mut self,
        name: &'static str,
        keeping: impl Into<Keeping>,
        get: fn(&C) -> V,
        set: fn(&mut C, V),
    ) -> &mut Self {
        if !self.world().contains_resource::<PluginColumns>() {
            self.init_resource::<PluginColumns>().add_systems(
                Setup,
                attach_and_restore
                    .in_set(SetupSet::Restore)
                    .after(restore_particles),
            );
        }
        // Every particle spawned from now on comes with the column's default
        // in one archetype move, not one per column: a distributed step spawns
        // its halo each step. (Already required, by another field of `C`: fine;
        // particles spawned before this: `attach` gives them the column.)
        let _ = self
            .world_mut()
            .try_register_required_components::<ParticleId, C>();
        let core = ParticleBundle::recorded_column_names();
        let mut columns = self.world_mut().resource_mut::<PluginColumns>();
        assert!(
            !columns.names().any(|n| n == name) && !core.contains(&name),
            "two particle columns are named '{name}'"
        );
        let Keeping {
            persistence,
            on_halo,
        } = keeping.into();
        columns.0.push(Entry {
            name,
            persistence,
            on_halo,
            attach: attach::<C>,
            collect: Box::new(move |world, entities| {
                V::column(
                    entities
                        .iter()
                        .map(|&e| world.get::<C>(e).map(get).unwrap_or_default())
                        .collect(),
                )
            }),
            restore: Box::new(move |world, entities, column| {
                let values = V::values(column)
                    .ok_or_else(|| format!("its column '{name}' holds another type of value"))?;
                for (&e, &v) in entities.iter().zip(values) {
                    if let Some(mut c) = world.get_mut::<C>(e) {
                        set(&mut c, v);
                    }
                }
                Ok(())
            }),
        });
        self
    }
}

fn attach<C: Component + Default>(world: &mut World) {
    let missing: Vec<Entity> = world
        .query_filtered::<Entity, (With<ParticleId>, Without<C>)>()
        .iter(world)
        .collect();
    for e in missing {
        world.entity_mut(e).insert(C::default());
    }
}

/// Attaches every registered column to every particle; when resuming, sets the
/// restored ones from the snapshot.
fn attach_and_restore(world: &mut World) {
    world.resource_scope(|world, columns: Mut<PluginColumns>| {
        for e in &columns.0 {
            (e.attach)(world);
        }
        if !world.contains_resource::<RestoreFrom>() {
            return;
        }
        let restored = world.resource_scope(|world, from: Mut<RestoreFrom>| {
            restore_all(world, &columns, &from.snapshot)
        });
        if let Err(why) = restored {
            world.insert_resource(SetupError(format!("cannot resume: {why}")));
        }
    });
}

fn restore_all(world: &mut World, columns: &PluginColumns, s: &Snapshot) -> Result<(), String> {
    let by_id: HashMap<u64, Entity> = world
        .query::<(Entity, &ParticleId)>()
        .iter(world)
        .map(|(e, id)| (id.0, e))
        .collect();
    let ids = u64::of_snapshot(s, "id")?;
    let entities: Vec<Entity> = ids
        .iter()
        .map(|id| by_id.get(id).copied())
        .collect::<Option<_>>()
        .ok_or("the snapshot's particles are not those restored")?;
    for e in columns
        .0
        .iter()
        .filter(|e| e.persistence == Persistence::Restored)
    {
        let Some(column) = s.column(e.name) else {
            eprintln!(
                "warning: the recording has no particle column '{}' (made without the plugin that registers it, or by an older engine): it starts from its default, so the resumed run is not bitwise the uninterrupted one",
                e.name
            );
            continue;
        };
        (e.restore)(world, &entities, column)?;
    }
    Ok(())
}
