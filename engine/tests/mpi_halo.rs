//! Run under `mpiexec -n R` (feature `mpi`): with its halo, a rank sees every
//! neighbour of its own particles with the owner's state, bit for bit, so a
//! sum over neighbours in a fixed order (here: by particle id) gives what one
//! process holding everything gives; a refresh brings the owners' new values.

mod common;

use common::{N, domain, generated, held, keys, work_of, world_with};
use spmhd_engine::decomposition::{Decomposition, HaloParticle, collective, domain_boxes};
use spmhd_engine::prelude::*;

const SUPPORT: f64 = 2.0;
const LEVEL: u32 = 3;

/// A particle as the sum below reads it.
#[derive(Clone, Copy)]
struct Seen {
    id: u64,
    x: DVec3,
    h: f64,
    m: f64,
    u: f64,
}

fn seen(world: &mut World, entities: &[Entity]) -> Vec<Seen> {
    entities
        .iter()
        .map(|&e| {
            let w = world.entity(e);
            Seen {
                id: w.get::<ParticleId>().unwrap().0,
                x: w.get::<Position>().unwrap().0,
                h: w.get::<SmoothingLength>().unwrap().0,
                m: w.get::<Mass>().unwrap().0,
                u: w.get::<InternalEnergy>().unwrap().0,
            }
        })
        .collect()
}

/// Periodic separation in the unit box.
fn separation(a: DVec3, b: DVec3) -> f64 {
    let d = a - b;
    let wrap = |v: f64| v - v.round();
    DVec3::new(wrap(d.x), wrap(d.y), wrap(d.z)).length()
}

/// Σ_j m_j u_j (1 − r/R) over the partners j of i (r < R = SUPPORT·max(h_i, h_j)),
/// in id order, from `all` (which must hold them), and the partners' ids.
fn pair_sum(i: &Seen, all: &[Seen]) -> (f64, Vec<u64>) {
    let mut partners: Vec<(u64, f64)> = all
        .iter()
        .filter(|j| j.id != i.id)
        .filter_map(|j| {
            let reach = SUPPORT * i.h.max(j.h);
            let r = separation(i.x, j.x);
            (r < reach).then(|| (j.id, j.m * j.u * (1.0 - r / reach)))
        })
        .collect();
    partners.sort_unstable_by_key(|p| p.0);
    let sum = partners.iter().fold(0.0, |s, p| s + p.1);
    (sum, partners.into_iter().map(|p| p.0).collect())
}

fn main() {
    let universe = mpi::initialize().expect("MPI is initialised once");
    spmhd_engine::ranks::mpi::abort_on_panic();
    let comm = universe.world();
    use mpi::traits::Communicator;
    let (rank, size) = (comm.rank() as usize, comm.size() as usize);
    let ranks = spmhd_engine::ranks::mpi::MpiRanks::ranks(comm.duplicate());
    let domain = domain();

    // What one process holding everything sums: (sum, partners) by id.
    let mut reference = world_with(generated().into_iter());
    let everyone: Vec<Entity> = held(reference.world_mut()).iter().map(|r| r.1).collect();
    let all = seen(reference.world_mut(), &everyone);
    let keys = keys();
    let work: Vec<f64> = (0..N).map(work_of).collect();
    let d = Decomposition::balanced(&keys, &work, size);
    let serial: Vec<(f64, Vec<u64>)> = all.iter().map(|p| pair_sum(p, &all)).collect();

    // This rank holds its own particles and gets its halo.
    let mut app = world_with(
        generated()
            .into_iter()
            .filter(|p| d.rank_of(keys[p.0.id.0 as usize]) == rank),
    );
    let world = app.world_mut();
    let own: Vec<Entity> = held(world).iter().map(|r| r.1).collect();
    let mine = seen(world, &own);
    let own_keys: Vec<u64> = mine.iter().map(|p| keys[p.id as usize]).collect();
    let own_x: Vec<DVec3> = mine.iter().map(|p| p.x).collect();
    let own_h: Vec<f64> = mine.iter().map(|p| p.h).collect();
    let mut boxes = domain_boxes(&d, &own_keys, &own_x, &own_h, LEVEL);
    let all_boxes = collective::rank_boxes(&ranks, &boxes.swap_remove(rank));
    let exports = all_boxes.exports(&vec![rank; own.len()], &own_x, &own_h, SUPPORT, &domain);
    let halo = collective::exchange_halo(&ranks, world, &own, &exports).expect("the halo");

    // Halo particles belong to other ranks, and say which.
    let ghosts = seen(world, &halo);
    for (g, &e) in ghosts.iter().zip(&halo) {
        let owner = world.get::<HaloParticle>(e).unwrap().owner as usize;
        assert_ne!(
            owner, rank,
            "rank {rank} holds its own particle {} as halo",
            g.id
        );
        assert_eq!(
            owner,
            d.rank_of(keys[g.id as usize]),
            "particle {}'s owner",
            g.id
        );
    }
    let local: Vec<Seen> = mine.iter().chain(&ghosts).copied().collect();
    for p in &mine {
        let (sum, partners) = pair_sum(p, &local);
        let (expected, expected_partners) = &serial[p.id as usize];
        assert_eq!(
            &partners, expected_partners,
            "rank {rank}: partners of {}",
            p.id
        );
        assert_eq!(
            sum.to_bits(),
            expected.to_bits(),
            "rank {rank}: sum of {}",
            p.id
        );
    }

    // The owners store the sums (in u: a field the halo reads); a refresh
    // brings them to the halos.
    for (&e, p) in own.iter().zip(&mine) {
        world.get_mut::<InternalEnergy>(e).unwrap().0 = serial[p.id as usize].0;
    }
    collective::refresh_halo(&ranks, world, &own, &exports, &halo).expect("the refresh");
    for (&e, g) in halo.iter().zip(&ghosts) {
        let u = world.get::<InternalEnergy>(e).unwrap().0;
        assert_eq!(
            u.to_bits(),
            serial[g.id as usize].0.to_bits(),
            "refreshed {}",
            g.id
        );
    }
    // A second exchange replaces the halo (none doubled).
    let again = collective::exchange_halo(&ranks, world, &own, &exports).expect("the halo again");
    let count = world.query::<&HaloParticle>().iter(world).count();
    assert_eq!(
        (again.len(), count),
        (halo.len(), halo.len()),
        "rank {rank}: halo doubled"
    );
    println!(
        "rank {rank} of {size}: {} own particles see the same partners and sums as one process, \
         through a halo of {}",
        own.len(),
        halo.len()
    );
}
