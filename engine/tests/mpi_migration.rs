//! Run under `mpiexec -n R` (feature `mpi`): particles moved between ranks
//! arrive whole (every core field and a plugin's column, bit for bit), each
//! rank ends with exactly the particles its key range holds, and none is lost
//! or doubled, however they start out spread over the ranks.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use spmhd_engine::decomposition::{KeyFrame, collective};
use spmhd_engine::prelude::*;
use spmhd_engine::recording::Snapshot;
use spmhd_engine::store::transfer;

spmhd_engine::particle_column!(struct Carried(f64) as "test.carried");

const N: u64 = 3000;

/// The same particle set on every rank: a third in a clump, every field set.
fn generated() -> Vec<(ParticleBundle, Carried, bool)> {
    let mut rng = Pcg64::seed_from_u64(2);
    let domain = Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE);
    let v3 = |rng: &mut Pcg64| DVec3::new(rng.random(), rng.random(), rng.random());
    (0..N)
        .map(|i| {
            let x = v3(&mut rng);
            let c = DVec3::new(0.7, 0.3, 0.6);
            let pos = domain.wrap(if i % 3 == 0 { c + 0.1 * (x - 0.5) } else { x });
            let mut b = ParticleBundle::new(
                i,
                rng.random(),
                pos,
                v3(&mut rng),
                rng.random(),
                v3(&mut rng),
                0.01 + 0.03 * rng.random::<f64>(),
            );
            b.density = Density(rng.random());
            b.grad_h = GradH(1.0 + 0.1 * rng.random::<f64>());
            b.acceleration = Acceleration(v3(&mut rng));
            b.energy_rate = EnergyRate(rng.random());
            (b, Carried(rng.random()), i % 7 == 0)
        })
        .collect()
}

fn world_with(particles: impl Iterator<Item = (ParticleBundle, Carried, bool)>) -> App {
    let mut app = App::new();
    app.add_particle_column::<Carried>(Persistence::Restored);
    for (b, c, frozen) in particles {
        let mut e = app.world_mut().spawn((b, c));
        if frozen {
            e.insert(Frozen);
        }
    }
    app
}

/// The particles of `world` as (id, entity, position), in id order.
fn held(world: &mut World) -> Vec<(u64, Entity, DVec3)> {
    let mut rows: Vec<_> = world
        .query::<(Entity, &ParticleId, &Position)>()
        .iter(world)
        .map(|(e, id, x)| (id.0, e, x.0))
        .collect();
    rows.sort_unstable_by_key(|r| r.0);
    rows
}

/// This rank's particles are exactly `want` (ids), each with the state it
/// was generated with.
fn check(world: &mut World, reference: &mut World, want: &[u64], what: &str, rank: usize) {
    let mine = held(world);
    let ids: Vec<u64> = mine.iter().map(|r| r.0).collect();
    if ids != want {
        let first = ids.iter().zip(want).position(|(a, b)| a != b);
        panic!(
            "rank {rank} {what}: holds {} particles, should hold {}; first difference at {first:?}",
            ids.len(),
            want.len()
        );
    }
    let all = held(reference);
    let theirs: Vec<Entity> = want.iter().map(|&i| all[i as usize].1).collect();
    let ours: Vec<Entity> = mine.iter().map(|r| r.1).collect();
    let (got, expected): (Snapshot, Snapshot) = (
        transfer::pack(world, &ours),
        transfer::pack(reference, &theirs),
    );
    assert_eq!(
        got, expected,
        "rank {rank} {what}: a field changed on the way"
    );
}

fn main() {
    let universe = mpi::initialize().expect("MPI is initialised once");
    collective::abort_on_panic();
    let comm = universe.world();
    use mpi::traits::Communicator;
    let (rank, size) = (comm.rank() as usize, comm.size() as usize);
    let domain = Domain::periodic_box(3, DVec3::ZERO, DVec3::ONE);
    let mut reference = world_with(generated().into_iter());
    let all = held(reference.world_mut());
    let positions: Vec<DVec3> = all.iter().map(|r| r.2).collect();
    let frame = KeyFrame::of(&domain, &positions);
    let keys = frame.keys(&positions);

    // Each rank starts with every size-th particle, unrelated to space.
    let mut app = world_with(
        generated()
            .into_iter()
            .filter(|p| p.0.id.0 % size as u64 == rank as u64),
    );
    let world = app.world_mut();
    let local = held(world);
    let local_keys: Vec<u64> = local.iter().map(|r| keys[r.0 as usize]).collect();
    let work: Vec<f64> = local
        .iter()
        .map(|r| 1.0 + 9.0 * (r.0 % 3 == 0) as u8 as f64)
        .collect();
    let d = collective::decompose(&comm, &local_keys, &work);
    let to: Vec<(Entity, usize)> = local
        .iter()
        .zip(&local_keys)
        .map(|(r, &k)| (r.1, d.rank_of(k)))
        .collect();
    let arrived = collective::migrate(&comm, world, &to).expect("the migration");
    let owned: Vec<u64> = (0..N)
        .filter(|&i| d.rank_of(keys[i as usize]) == rank)
        .collect();
    check(
        world,
        reference.world_mut(),
        &owned,
        "after the decomposition",
        rank,
    );

    // Then every rank's domain moves to the next rank: all particles move.
    let next = (rank + 1) % size;
    let to: Vec<(Entity, usize)> = held(world).iter().map(|r| (r.1, next)).collect();
    collective::migrate(&comm, world, &to).expect("the second migration");
    let prev = (rank + size - 1) % size;
    let shifted: Vec<u64> = (0..N)
        .filter(|&i| d.rank_of(keys[i as usize]) == prev)
        .collect();
    check(
        world,
        reference.world_mut(),
        &shifted,
        "after the shift",
        rank,
    );

    let total = collective::gather_all(&comm, &[held(world).len() as u64]);
    assert_eq!(total.iter().sum::<u64>(), N, "particles lost or doubled");
    println!(
        "rank {rank} of {size}: {arrived} particles arrived whole, then all moved on; holds {}",
        shifted.len()
    );
}
