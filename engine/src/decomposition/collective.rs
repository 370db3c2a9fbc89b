//! The decomposition computed together by the ranks of a run ([`Ranks`]:
//! MPI, or threads of one process): each rank gives what it holds and every
//! rank gets the same result as one process holding everything would.

use super::halo::{DomainBox, HaloParticle, RankBoxes};
use super::split::Decomposition;
use crate::components::ParticleId;
use crate::ranks::Ranks;
use crate::recording::Snapshot;
use crate::store::transfer::{self, Part};
use bevy_ecs::prelude::*;
use glam::DVec3;

/// [`Decomposition::balanced`] over the particles of all ranks, one key range
/// per rank, from each rank's own `keys` and `work`.
pub fn decompose(ranks: &Ranks, keys: &[u64], work: &[f64]) -> Decomposition {
    let keys = ranks.gather(keys);
    let work = ranks.gather(work);
    Decomposition::balanced(&keys, &work, ranks.size())
}

/// Every rank's boxes, from each rank's own.
pub fn rank_boxes(ranks: &Ranks, own: &[DomainBox]) -> RankBoxes {
    let flat: Vec<[f64; 7]> = own
        .iter()
        .map(|b| [b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z, b.h_max])
        .collect();
    let counts = ranks.gather(&[flat.len() as u64]);
    let values: Vec<f64> = ranks.gather(flat.as_flattened());
    let mut rest = &values[..];
    let boxes = counts
        .iter()
        .map(|&n| {
            let (mine, tail) = rest.split_at(7 * n as usize);
            rest = tail;
            mine.chunks_exact(7)
                .map(|v| DomainBox {
                    lo: DVec3::new(v[0], v[1], v[2]),
                    hi: DVec3::new(v[3], v[4], v[5]),
                    h_max: v[6],
                })
                .collect()
        })
        .collect();
    RankBoxes::new(boxes)
}

/// Moves each particle of `world` to the rank `destination` gives it (one
/// entry per particle to move: (entity, rank)), with its whole state
/// ([`transfer`]: every core field and plugin column), and spawns the
/// particles the other ranks send here. Every rank must call it. The
/// arrivals are spawned by rank of origin and, from each, in particle-id
/// order; returns how many arrived. Bad input on any rank (a rank that does
/// not exist, an entity that is not a particle) is an error on every rank,
/// before anything moves.
pub fn migrate(
    ranks: &Ranks,
    world: &mut World,
    destination: &[(Entity, usize)],
) -> Result<usize, String> {
    let (me, size) = (ranks.rank(), ranks.size());
    let sorted = || -> Result<Vec<Vec<(u64, Entity)>>, String> {
        let mut leaving: Vec<Vec<(u64, Entity)>> = vec![Vec::new(); size];
        for &(e, r) in destination.iter().filter(|d| d.1 != me) {
            let id = world
                .get::<ParticleId>(e)
                .ok_or("migrate: an entity that is not a particle")?;
            leaving
                .get_mut(r)
                .ok_or_else(|| format!("migrate: rank {r} does not exist ({size} ranks)"))?
                .push((id.0, e));
        }
        leaving.iter_mut().for_each(|to| to.sort_unstable());
        Ok(leaving)
    };
    let leaving = agreed(ranks, sorted())?;
    let parcels: Vec<Vec<u8>> = leaving
        .iter()
        .map(|to| {
            let entities: Vec<Entity> = to.iter().map(|p| p.1).collect();
            if entities.is_empty() {
                Vec::new()
            } else {
                transfer::pack(world, &entities).encode()
            }
        })
        .collect();
    let received = ranks.0.all_to_all(&parcels);
    for e in leaving.iter().flatten().map(|p| p.1) {
        world.despawn(e);
    }
    let mut arrived = 0;
    for (r, parcel) in parcels_from(&received, "") {
        arrived += transfer::unpack(world, &parcel?)
            .map_err(|e| format!("from rank {r}: {e}"))?
            .len();
    }
    Ok(arrived)
}

/// `local` on every rank if it is Ok on every rank; otherwise an error on
/// every rank, naming the ranks that failed (a rank that fails alone before a
/// collective call would leave the others waiting in it for ever).
fn agreed<T>(ranks: &Ranks, local: Result<T, String>) -> Result<T, String> {
    let ok = ranks.gather(&[local.is_ok() as u8]);
    let failed: Vec<usize> = (0..ok.len()).filter(|&r| ok[r] == 0).collect();
    match local {
        Ok(v) if failed.is_empty() => Ok(v),
        Ok(_) => Err(format!("rank(s) {failed:?} failed (see their message)")),
        Err(why) => Err(format!("rank {}: {why}", ranks.rank())),
    }
}

/// The parcels that came, decoded, with the rank each came from (`what`
/// prefixes an error: "halo " or nothing).
fn parcels_from<'a>(
    received: &'a [Vec<u8>],
    what: &'a str,
) -> impl Iterator<Item = (usize, Result<Snapshot, String>)> + 'a {
    received
        .iter()
        .enumerate()
        .filter(|p| !p.1.is_empty())
        .map(move |(r, bytes)| {
            (
                r,
                Snapshot::decode(bytes).map_err(|e| format!("{what}from rank {r}: {e}")),
            )
        })
}

/// The halo's parcel of `own[exports[r]]` for each rank r (none for this one).
fn export_parcels(
    ranks: &Ranks,
    world: &World,
    own: &[Entity],
    exports: &[Vec<u32>],
) -> Result<Vec<Vec<u8>>, String> {
    if exports.len() != ranks.size() {
        return Err(format!(
            "halo: {} export lists for {} ranks",
            exports.len(),
            ranks.size()
        ));
    }
    exports
        .iter()
        .map(|list| {
            let entities = list
                .iter()
                .map(|&k| own.get(k as usize).copied())
                .collect::<Option<Vec<Entity>>>()
                .ok_or("halo: an export index beyond the rank's particles")?;
            Ok(if entities.is_empty() {
                Vec::new()
            } else {
                transfer::pack_part(world, &entities, Part::Halo).encode()
            })
        })
        .collect()
}

/// Removes every [`HaloParticle`] of `world`.
pub fn despawn_halo(world: &mut World) {
    let halo: Vec<Entity> = world
        .query_filtered::<Entity, With<HaloParticle>>()
        .iter(world)
        .collect();
    // Last rows first: each leaves its table with no row moved into its place.
    for e in halo.into_iter().rev() {
        world.despawn(e);
    }
}

/// Replaces this rank's halo: removes the [`HaloParticle`]s it held, sends
/// each rank the particles of `own` that [`RankBoxes::exports`] lists for it
/// (`exports[r]`: indices into `own`; their [`Part::Halo`]), and spawns what the others send as
/// halo particles marked with their owner. Every rank must call it. Returns
/// the halo's entities: by owner rank, each owner's in its export order.
/// Bad export lists on any rank are an error on every rank.
pub fn exchange_halo(
    ranks: &Ranks,
    world: &mut World,
    own: &[Entity],
    exports: &[Vec<u32>],
) -> Result<Vec<Entity>, String> {
    despawn_halo(world);
    let parcels = agreed(ranks, export_parcels(ranks, world, own, exports))?;
    let received = ranks.0.all_to_all(&parcels);
    let mut halo = Vec::new();
    for (r, parcel) in parcels_from(&received, "halo ") {
        let owner = HaloParticle { owner: r as u32 };
        let arrived = transfer::unpack_with(world, &parcel?, Part::Halo, owner)
            .map_err(|e| format!("halo from rank {r}: {e}"))?;
        halo.extend(arrived);
    }
    Ok(halo)
}

/// Refreshes the halo in place with the owners' current state (e.g. after
/// the density loop, for the force loop): the same `own` and `exports` as
/// the [`exchange_halo`] that made `halo`, and its result.
pub fn refresh_halo(
    ranks: &Ranks,
    world: &mut World,
    own: &[Entity],
    exports: &[Vec<u32>],
    halo: &[Entity],
) -> Result<(), String> {
    let parcels = agreed(ranks, export_parcels(ranks, world, own, exports))?;
    let received = ranks.0.all_to_all(&parcels);
    let mut rest = halo;
    for (r, parcel) in parcels_from(&received, "halo ") {
        let parcel = parcel?;
        let n = parcel.n().min(rest.len());
        let (mine, tail) = rest.split_at(n);
        transfer::overwrite(world, mine, &parcel, Part::Halo)
            .map_err(|e| format!("halo from rank {r}: {e}"))?;
        rest = tail;
    }
    if !rest.is_empty() {
        return Err(format!(
            "halo: {} halo particles were not refreshed",
            rest.len()
        ));
    }
    Ok(())
}

/// The whole run's snapshot on rank 0 (None on the others): every rank's
/// [`collect_snapshot`](crate::recording::collect_snapshot), sent to rank 0
/// and merged in particle-id order. Every rank must call it.
pub fn gather_snapshot(ranks: &Ranks, world: &mut World) -> Result<Option<Snapshot>, String> {
    let own = crate::recording::collect_snapshot(world);
    let first = ranks.rank() == 0;
    // Rank 0 keeps its own part as it is (no encoding it to itself).
    let mut parcels = vec![Vec::new(); ranks.size()];
    if !first {
        parcels[0] = own.encode();
    }
    let came = ranks.0.all_to_all(&parcels);
    if !first {
        return Ok(None);
    }
    let others = came
        .iter()
        .enumerate()
        .skip(1)
        .map(|(r, b)| Snapshot::decode(b).map_err(|e| format!("snapshot from rank {r}: {e}")));
    let parts = std::iter::once(Ok(own))
        .chain(others)
        .collect::<Result<Vec<_>, _>>()?;
    Snapshot::merged(parts).map(Some)
}

/// Moves every particle to rank 0 (the end of a run: the problems' final
/// figures and the summary see the whole set there). Every rank must call it.
pub fn gather_particles_on_first(ranks: &Ranks, world: &mut World) -> Result<(), String> {
    let all: Vec<(Entity, usize)> = world
        .query_filtered::<Entity, (With<ParticleId>, Without<HaloParticle>)>()
        .iter(world)
        .map(|e| (e, 0))
        .collect();
    migrate(ranks, world, &all)?;
    if ranks.rank() == 0 {
        // Spawned again in id order, as a one-process set-up spawns them:
        // the problems' final sums then run in one process's order.
        let stored: Vec<(u64, Entity)> = world
            .query::<(Entity, &ParticleId)>()
            .iter(world)
            .map(|(e, id)| (id.0, e))
            .collect();
        let mut held = stored.clone();
        held.sort_unstable();
        let entities: Vec<Entity> = held.iter().map(|p| p.1).collect();
        let parcel = transfer::pack(world, &entities);
        // Last rows first: no row is moved into a freed place.
        for &(_, e) in stored.iter().rev() {
            world.despawn(e);
        }
        transfer::unpack(world, &parcel)?;
    }
    Ok(())
}
