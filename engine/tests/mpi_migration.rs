//! Run under `mpiexec -n R` (feature `mpi`): particles moved between ranks
//! arrive whole (every core field and a plugin's column, bit for bit), each
//! rank ends with exactly the particles its key range holds, and none is lost
//! or doubled, however they start out spread over the ranks.

mod common;

use common::{N, generated, held, keys, work_of, world_with};
use spmhd_engine::decomposition::collective;
use spmhd_engine::prelude::*;
use spmhd_engine::recording::Snapshot;
use spmhd_engine::store::transfer;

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
    spmhd_engine::ranks::mpi::abort_on_panic();
    let comm = universe.world();
    use mpi::traits::Communicator;
    let (rank, size) = (comm.rank() as usize, comm.size() as usize);
    let ranks = spmhd_engine::ranks::mpi::MpiRanks::ranks(comm.duplicate());
    let mut reference = world_with(generated().into_iter());
    let keys = keys();

    // Each rank starts with every size-th particle, unrelated to space.
    let mut app = world_with(
        generated()
            .into_iter()
            .filter(|p| p.0.id.0 % size as u64 == rank as u64),
    );
    let world = app.world_mut();
    let local = held(world);
    let local_keys: Vec<u64> = local.iter().map(|r| keys[r.0 as usize]).collect();
    let work: Vec<f64> = local.iter().map(|r| work_of(r.0)).collect();
    let d = collective::decompose(&ranks, &local_keys, &work);
    let to: Vec<(Entity, usize)> = local
        .iter()
        .zip(&local_keys)
        .map(|(r, &k)| (r.1, d.rank_of(k)))
        .collect();
    let arrived = collective::migrate(&ranks, world, &to).expect("the migration");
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
    collective::migrate(&ranks, world, &to).expect("the second migration");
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

    // A bad destination on rank 0 alone is an error on every rank (none
    // waits for ever in the exchange), and nothing moves.
    let before = held(world).len();
    let to: Vec<(Entity, usize)> = held(world)
        .iter()
        .map(|r| (r.1, if rank == 0 { size } else { next }))
        .collect();
    let refused = collective::migrate(&ranks, world, &to).expect_err("a rank that does not exist");
    assert!(refused.contains("rank"), "rank {rank}: {refused}");
    assert_eq!(
        held(world).len(),
        before,
        "rank {rank}: particles moved after a refusal"
    );

    let total = ranks.gather(&[held(world).len() as u64]);
    assert_eq!(total.iter().sum::<u64>(), N, "particles lost or doubled");
    println!(
        "rank {rank} of {size}: {arrived} particles arrived whole, then all moved on; holds {}",
        shifted.len()
    );
}
