//! Particles packed to go on in another process (another MPI rank), or to
//! refresh the copies another process holds of them (its halo), as the
//! columns of a [`Snapshot`] (whose [`encode`](Snapshot::encode) gives the
//! bytes to send): a particle that moves takes every core field, recorded or
//! not, the boundary flag and every plugin column that is not scratch
//! ([`Part::Whole`]); a halo row gets those of them that are not marked
//! owner-only ([`Part::Halo`]). Nothing here names a field: the store's
//! tables do, so a plugin's column travels with no code of its own.
//!
//! ```
//! use spmhd_engine::prelude::*;
//! use spmhd_engine::store::transfer;
//!
//! let mut world = World::new();
//! let e = world
//!     .spawn(ParticleBundle::new(7, 1.0, DVec3::X, DVec3::Y, 2.0, DVec3::Z, 0.1))
//!     .id();
//! let bytes = transfer::pack(&world, &[e]).encode();
//! world.despawn(e);
//! let parcel = spmhd_engine::recording::Snapshot::decode(&bytes).unwrap();
//! let back = transfer::unpack(&mut world, &parcel).unwrap();
//! assert_eq!(world.get::<InternalEnergy>(back[0]).unwrap().0, 2.0);
//! ```

use super::PluginColumns;
use crate::components::{Frozen, ParticleBundle};
use crate::recording::{Column, Snapshot};
use bevy_ecs::prelude::*;

/// The name of the boundary flag's column (1 for a [`Frozen`] particle).
const FROZEN: &str = "frozen";

/// Which of a particle's state a parcel holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// All of it: the particle goes on in another process.
    Whole,
    /// What another rank's copy of it (a halo row) reads: every field and
    /// column not marked owner-only.
    Halo,
}

impl Part {
    /// Whether a parcel of this part holds a field or column that is sent
    /// to halo rows (`on_halo`) or not.
    pub(crate) fn holds(self, on_halo: bool) -> bool {
        self == Part::Whole || on_halo
    }
}

/// The whole state of `entities` (in that order) as snapshot columns.
pub fn pack(world: &World, entities: &[Entity]) -> Snapshot {
    pack_part(world, entities, Part::Whole)
}

/// The `part` of the state of `entities` (in that order) as snapshot columns.
pub fn pack_part(world: &World, entities: &[Entity], part: Part) -> Snapshot {
    let mut columns = ParticleBundle::state_columns(world, entities, part);
    columns.push((
        FROZEN.into(),
        Column::U64(
            entities
                .iter()
                .map(|&e| world.get::<Frozen>(e).is_some() as u64)
                .collect(),
        ),
    ));
    if let Some(plugins) = world.get_resource::<PluginColumns>() {
        columns.extend(plugins.moving(world, entities, part));
    }
    Snapshot {
        time: 0.0,
        step: 0,
        dt: 0.0,
        columns,
        restart: serde_json::Value::Null,
    }
}

/// Spawns the particles of a [`pack`]ed parcel, in its order, with every
/// field and plugin column it carries; returns their entities.
pub fn unpack(world: &mut World, parcel: &Snapshot) -> Result<Vec<Entity>, String> {
    unpack_with(world, parcel, Part::Whole, ())
}

/// [`unpack`] of a parcel of [`pack_part`] with that `part`, each particle
/// spawned with `extra` too (a marker such as a halo's owner: one archetype
/// move per particle, not two).
pub fn unpack_with<X: Bundle + Clone>(
    world: &mut World,
    parcel: &Snapshot,
    part: Part,
    extra: X,
) -> Result<Vec<Entity>, String> {
    let bundles = ParticleBundle::all_of_state(parcel, part)?;
    let frozen = match parcel.column(FROZEN) {
        Some(Column::U64(f)) => f.clone(),
        _ => {
            return Err(format!(
                "the particles came without their column '{FROZEN}'"
            ));
        }
    };
    let entities: Vec<Entity> = bundles
        .into_iter()
        .zip(frozen)
        .map(|(b, f)| {
            if f != 0 {
                world.spawn((b, Frozen, extra.clone())).id()
            } else {
                world.spawn((b, extra.clone())).id()
            }
        })
        .collect();
    set_plugin_columns(world, &entities, parcel, part)?;
    Ok(entities)
}

/// Gives `entities` (as many as the parcel holds, in its order) the state
/// a parcel of [`pack_part`] with that `part` carries: for particles held
/// here as copies of another process's (a halo), refreshed in place.
pub fn overwrite(
    world: &mut World,
    entities: &[Entity],
    parcel: &Snapshot,
    part: Part,
) -> Result<(), String> {
    let bundles = ParticleBundle::all_of_state(parcel, part)?;
    if bundles.len() != entities.len() {
        return Err(format!(
            "{} particles came for {} places",
            bundles.len(),
            entities.len()
        ));
    }
    for (&e, b) in entities.iter().zip(bundles) {
        world
            .get_entity_mut(e)
            .map_err(|_| "a particle to refresh is gone".to_string())?
            .insert(b);
    }
    set_plugin_columns(world, entities, parcel, part)
}

/// Every plugin column of `entities` that `part` holds from the parcel
/// (none registered: nothing).
fn set_plugin_columns(
    world: &mut World,
    entities: &[Entity],
    parcel: &Snapshot,
    part: Part,
) -> Result<(), String> {
    if !world.contains_resource::<PluginColumns>() {
        return Ok(());
    }
    world.resource_scope(|world, columns: Mut<PluginColumns>| {
        columns.attach_and_set(world, entities, parcel, part)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::*;
    use crate::store::{AddParticleColumn, plugin_columns::Persistence};
    use bevy_app::App;
    use glam::DVec3;

    crate::particle_column!(struct Carried(f64) as "test.carried");
    crate::particle_column!(struct Rebuilt(u64) as "test.rebuilt");
    crate::particle_column!(struct Booked(f64) as "test.booked");

    /// Every particle's whole state, in id order.
    fn state(world: &mut World) -> Snapshot {
        let mut rows: Vec<(u64, Entity)> = world
            .query::<(Entity, &ParticleId)>()
            .iter(world)
            .map(|(e, id)| (id.0, e))
            .collect();
        rows.sort_unstable();
        let entities: Vec<Entity> = rows.iter().map(|r| r.1).collect();
        pack(world, &entities)
    }

    #[test]
    fn particles_sent_through_bytes_come_back_whole() {
        let mut app = App::new();
        app.add_particle_column::<Carried>(Persistence::Restored)
            .add_particle_column::<Rebuilt>(Persistence::Scratch);
        let world = app.world_mut();
        for i in 0..20u64 {
            let x = i as f64;
            let mut b = ParticleBundle::new(
                i,
                1.0 + x,
                DVec3::new(x, 0.5 * x, 0.1),
                DVec3::splat(-x),
                2.0 + x,
                DVec3::new(0.3, x, 1.0 / (1.0 + x)),
                0.01 * (1.0 + x),
            );
            // Fields a snapshot does not hold must travel too (Ω) and the rates.
            b.grad_h = GradH(1.0 + 0.1 / (1.0 + x));
            b.acceleration = Acceleration(DVec3::new(1.0 / 3.0, x, -x));
            b.psi_rate = PsiRate(std::f64::consts::PI * x);
            let e = world.spawn((b, Carried(x / 7.0), Rebuilt(i + 100))).id();
            if i % 5 == 0 {
                world.entity_mut(e).insert(Frozen);
            }
        }
        let before = state(world);
        // Every other particle leaves as bytes and comes back.
        let leaving: Vec<Entity> = world
            .query::<(Entity, &ParticleId)>()
            .iter(world)
            .filter(|(_, id)| id.0 % 2 == 1)
            .map(|(e, _)| e)
            .collect();
        let bytes = pack(world, &leaving).encode();
        for &e in &leaving {
            world.despawn(e);
        }
        let back = unpack(world, &Snapshot::decode(&bytes).unwrap()).unwrap();
        assert_eq!(back.len(), 10);
        assert_eq!(state(world), before, "a field changed on the way");
        assert_eq!(
            world.query::<&Frozen>().iter(world).count(),
            4,
            "boundary particles stay boundary particles"
        );
        // Scratch columns do not travel: the arrivals get the default.
        for &e in &back {
            assert_eq!(world.get::<Rebuilt>(e).unwrap().0, 0);
        }
        assert!(pack(world, &back).column("test.rebuilt").is_none());
    }

    #[test]
    fn a_halo_parcel_leaves_the_owner_only_state_behind() {
        let mut app = App::new();
        app.add_particle_column::<Carried>(Persistence::Restored)
            .add_particle_column::<Booked>(Persistence::Restored.owner_only());
        let world = app.world_mut();
        let sent: Vec<Entity> = (0..4u64)
            .map(|i| {
                let mut b = ParticleBundle::new(i, 2.0, DVec3::X, DVec3::Y, 3.0, DVec3::Z, 0.1);
                b.density = Density(5.0);
                b.acceleration = Acceleration(DVec3::ONE);
                world.spawn((b, Carried(7.0), Booked(9.0))).id()
            })
            .collect();
        let parcel = pack_part(world, &sent, Part::Halo);
        for name in ["rho", "acc", "P", "test.booked"] {
            assert!(parcel.column(name).is_none(), "'{name}' went with the halo");
        }
        for name in ["id", "pos", "vel", "u", "B", "psi", "h", "test.carried"] {
            assert!(parcel.column(name).is_some(), "'{name}' stayed behind");
        }
        let bytes = parcel.encode();
        let back = unpack_with(world, &Snapshot::decode(&bytes).unwrap(), Part::Halo, ()).unwrap();
        for e in back {
            assert_eq!(world.get::<Velocity>(e).unwrap().0, DVec3::Y);
            assert_eq!(world.get::<Carried>(e).unwrap().0, 7.0);
            assert_eq!(world.get::<Density>(e).unwrap().0, 0.0);
            assert_eq!(world.get::<Booked>(e).unwrap().0, 0.0);
        }
        // A particle that moves takes it all.
        let whole = pack(world, &sent);
        assert!(whole.column("rho").is_some() && whole.column("test.booked").is_some());
    }

    #[test]
    fn copies_refreshed_in_place_take_the_new_state() {
        let mut app = App::new();
        app.add_particle_column::<Carried>(Persistence::Restored);
        let world = app.world_mut();
        let spawn = |world: &mut World, u: f64| {
            (0..3)
                .map(|i| {
                    let b = ParticleBundle::new(i, 1.0, DVec3::X, DVec3::ZERO, u, DVec3::Z, 0.1);
                    world.spawn((b, Carried(u))).id()
                })
                .collect::<Vec<_>>()
        };
        let (old, new) = (spawn(world, 1.0), spawn(world, 2.0));
        let parcel = pack(world, &new);
        overwrite(world, &old, &parcel, Part::Whole).unwrap();
        for e in old {
            assert_eq!(world.get::<InternalEnergy>(e).unwrap().0, 2.0);
            assert_eq!(world.get::<Carried>(e).unwrap().0, 2.0);
        }
        assert!(overwrite(world, &new[..2], &parcel, Part::Whole).is_err());
    }

    #[test]
    fn a_parcel_without_a_plugin_column_is_refused() {
        let mut app = App::new();
        app.add_particle_column::<Carried>(Persistence::Recorded);
        let mut parcel = pack(app.world(), &[]);
        parcel.columns.retain(|c| c.0 != "test.carried");
        let why = unpack(app.world_mut(), &parcel).unwrap_err();
        assert!(why.contains("test.carried"), "{why}");
    }
}
